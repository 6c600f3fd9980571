"""`furl_twin_wind`: publishes /wind (geometry_msgs/Vector3Stamped, ENU m/s, frame `world`) from a WIND SPEC.

z is the source's vertical wind (`WindSource.velocity3`: a log's vertical column, else 0).

Parameters: `spec` (any WIND SPEC of the CLI, a log's options in its `?key=value&...` query),
`rotor_diameter_m` / `hub_height_m` (the turbine's, for a gust's and a turbulence's defaults; `up` sets
them from the config), `from` / `to` (a log's window, strings: seconds or time stamps, as the CLI's --from/--to), `rate_hz`, `loop` (repeat a source of finite
length, e.g. a log, instead of holding its last value), `time_offset_s` (the source is read at
t + time_offset_s), `fleet` / `fleet_offset_s` (/turbine_001/wind ... from `WindSource.variant(i)`).
`spec` may change live: the new source is built off the parameter callback within a memory and
time budget (`furl_twin.ros.wind_swap.WindFeed`, the sim's own wind's path too); a refused one keeps the old source, is logged, reported
on `diagnostics` (WARN) and the parameter reverts.

Time: with `use_sim_time` false, t is the time since the node started and a timer publishes at
`rate_hz`, stamped on the exact grid start + k/rate_hz (the sample of the tick nearest the call). With `use_sim_time` true the node follows /clock: for every /clock tick T it publishes
one sample stamped T holding the source's value at its own grid time floor(T·rate_hz)/rate_hz,
so a sim in fast lockstep mode gets exactly the wind an offline run at the same rate samples.
"""
from __future__ import annotations

import math
import threading

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from furl_twin.errors import FurlTwinError
from furl_twin.io.bag import layout
from furl_twin.wind.spec import SPEC_SUMMARY, TURBINE_KEYS, turbine_options
from furl_twin.ros import messages as M
from furl_twin.ros import params as RP
from furl_twin.ros import topics
from furl_twin.ros.wind_swap import WindFeed

NODE_NAME = "furl_twin_wind"


def _table() -> RP.Table:
    """The node's own parameters: the spec and its reading, then the turbine's defaults (TURBINE_KEYS)."""
    t = (RP.Table(NODE_NAME, {"use_sim_time": RP.Flag("sim_time")})
         .add("spec", "sine:10,3,50", SPEC_SUMMARY + " (furl-twin run --help; a live change is built off the "
                                                     "callback within a budget)", live=True, flag="wind")
         .add("from", "", "Start of a log: wind (seconds on its time axis or a time stamp); empty: its start",
              flag="t_from")
         .add("to", "", "End of a log: wind (seconds on its time axis or a time stamp); empty: its end", flag="t_to")
         .add("rate_hz", 100.0, "Publish rate (sample grid with use_sim_time)", unit="Hz", lo=0.1, hi=10000.0,
              flag="rate")
         .add("loop", False, "Repeat a source of finite length (a log) instead of holding its last value", flag="loop")
         .add("time_offset_s", 0.0, "Read the source at t + time_offset_s", unit="s", lo=-1e9, hi=1e9,
              flag="time_offset")
         .add("fleet", 1, "Publish /turbine_001/wind ... for this many turbines (1: just /wind)", lo=1, hi=999,
              flag="fleet")
         .add("fleet_offset_s", 0.0, "Turbine i reads the spec shifted by i times this (turbulent: own realisation)",
              unit="s", lo=-1e6, hi=1e6, flag="fleet_offset"))
    for key, (unit, default, text) in TURBINE_KEYS.items():
        t.add(key, default, f"The turbine's {text}: the default of {turbine_options(key)}", unit=unit, lo=0.01, hi=1000.0)
    return t.add("wait_subscribers", 0, "Without use_sim_time: publish only once every wind topic has this many "
                                        "subscribers (the source's time starts then)", lo=0, hi=1000)


#: The wind node's parameters and the `furl-twin wind` (and `up`) arguments that set them.
NODE_PARAMS = _table()


class WindNode(Node):
    """Publishes the wind of a WindFeed, on its own timer or following /clock."""

    def __init__(self, *, node_name: str = NODE_NAME, namespace: str | None = None,
                 parameter_overrides: list | None = None, context=None, linked: bool = False, tap=None):
        """`linked`: an in-process sim drives the node through `sample` (no timer, no /clock);
        `tap(outlet, bytes, time_ns)` also receives every message published."""
        super().__init__(node_name, namespace=namespace, context=context, parameter_overrides=parameter_overrides,
                         **RP.NODE_OPTIONS)
        own = RP.declare_own(self, NODE_PARAMS)
        self.rate_hz = float(own["rate_hz"])
        self.n = int(own["fleet"])
        self.wait_subscribers = int(own["wait_subscribers"])
        self._waiting = self.wait_subscribers > 0
        self.first_stamp: int | None = None
        self.last_stamp: int | None = None
        self._lock = threading.Lock()
        self.feed = WindFeed(own["spec"], n=self.n, fleet_offset_s=float(own["fleet_offset_s"]),
                             turbine={key: float(own[key]) for key in TURBINE_KEYS},
                             window={"t_from": own["from"] or None, "t_to": own["to"] or None}, loop=bool(own["loop"]),
                             time_offset_s=float(own["time_offset_s"]), lock=self._lock, on_change=self._changed,
                             optional=False)
        self._out = topics.WindOutlets(self, self.n, self.rate_hz, tap)
        self._pubs = self._out.outlets
        self._tap = tap
        self._pub_diag = None  # diagnostics, made at the first refused live change
        self.refused_changes = 0
        self.published = 0
        self._last_clock: int | None = None
        RP.check_unknown(self)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.linked = linked
        if self.sim_time and not linked:
            self._clock_sub = self.create_subscription(Clock, layout.CLOCK, self._on_clock,
                                                       topics.profile(layout.CLOCK_IN_QOS))
        elif not linked:
            self._t0 = self.get_clock().now().nanoseconds
            self._last_k = -1
            self._timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.get_logger().info(f"{self.feed.base.describe()} at {self.rate_hz:g} Hz on {len(self._pubs)} topic(s)"
                               f"{' driven by the sim' if linked else ' following /clock' if self.sim_time else ''}")

    @property
    def spec(self) -> str:
        return self.feed.spec

    def outlets(self) -> list:
        """Every topic this node publishes (messages.Outlet)."""
        return list(self._pubs) + ([self._pub_diag] if self._pub_diag else [])

    def _on_set_parameters(self, params) -> SetParametersResult:
        """A new `spec`: answered now, built off this callback (refused: the old source stays)."""
        try:
            RP.check_declared(self, params)
            for p in params:
                if p.name == "spec":
                    self.feed.request(p.value)
        except FurlTwinError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _changed(self, spec: str, reason: str | None) -> None:
        """The feed's answer: the new source is published from the next sample, or the old one stays:
        say why (log line and a WARN status on diagnostics) and revert the parameter."""
        if reason is None:
            self.get_logger().info(f"spec {spec!r}: now {self.feed.base.describe()}")
            return
        self.refused_changes += 1
        text = f"refused live change: {reason}; kept {self.spec}"
        self.get_logger().error(text)
        if self._pub_diag is None:
            self._pub_diag = M.Outlet(self, DiagnosticArray, M.DIAGNOSTIC_ARRAY, layout.relative(layout.DIAGNOSTICS),
                                      topics.profile(layout.DIAGNOSTICS_QOS), self._tap, True)
        stamp = self.get_clock().now().nanoseconds
        self._pub_diag.send(M.diagnostics_bytes(stamp, [{
            "level": 1, "name": f"{self.get_fully_qualified_name()}: wind source", "message": text,
            "hardware_id": "wind", "values": {"spec": self.spec, "refused_changes": str(self.refused_changes)}}]), stamp)
        RP.revert(self, "spec", spec, self.spec)

    def velocity(self, t: float) -> np.ndarray:
        """(n, 2) ENU wind of every turbine at node time t (s)."""
        return self.feed.velocity3(t)[:, :2]

    def velocity3(self, t: float) -> np.ndarray:
        """(n, 3) ENU wind (z up: a log's vertical wind, else 0) of every turbine at node time t (s)."""
        return self.feed.velocity3(t)

    def _publish(self, stamp_ns: int, v3: np.ndarray) -> None:
        """Publish the wind `v3` (n, 3) stamped stamp_ns."""
        self._out.send(stamp_ns, v3)
        self.published += 1
        if self.first_stamp is None:
            self.first_stamp = stamp_ns
        self.last_stamp = stamp_ns

    def status(self) -> dict:
        """Samples published (each on every wind topic) and their first and last stamps."""
        with self._lock:
            return {"published": self.published, "topics": len(self._pubs), "first_stamp_ns": self.first_stamp,
                    "last_stamp_ns": self.last_stamp}

    def sample(self, t: float, stamp_ns: int) -> np.ndarray:
        """(n, 3) wind (z up) at node time t, for the linked sim to hold over the tick at stamp_ns.

        What is published stamped stamp_ns is the wind the sim held over the interval that ends
        there (the previous sample; the first one at the first tick), as an offline run's bag has
        it: a sample stamped t describes the interval ending at t, so `compare` replays a recorded
        `up` exactly (docs/compare.md)."""
        with self._lock:
            v3, held = self.feed.sample(t)
            self._publish(stamp_ns, held)
            return v3

    def _on_timer(self) -> None:
        """Publish the sample of the grid tick nearest now (stamps on the exact 1/rate_hz grid)."""
        if self._waiting:
            if any(p.get_subscription_count() < self.wait_subscribers for p in self._pubs):
                return
            self._waiting = False
            self._t0 = self.get_clock().now().nanoseconds
        k = round((self.get_clock().now().nanoseconds - self._t0) * self.rate_hz / 1e9)
        if k <= self._last_k:
            return
        self._last_k = k
        with self._lock:
            self._publish(self._t0 + int(round(k * 1e9 / self.rate_hz)), self.feed.velocity3(k / self.rate_hz))

    def _on_clock(self, msg: Clock) -> None:
        stamp = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        with self._lock:
            if self._last_clock is not None and stamp <= self._last_clock:
                return
            self._last_clock = stamp
            grid = math.floor(stamp * self.rate_hz / 1e9 + 1e-6)
            self._publish(stamp, self.feed.velocity3(grid / self.rate_hz))
