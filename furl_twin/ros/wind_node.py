"""`furl_twin_wind`: publishes /wind (geometry_msgs/Vector3Stamped, ENU m/s, frame `world`) from a WIND SPEC.

z is the source's vertical wind (`WindSource.velocity3`: a log's vertical column, else 0).

Parameters: `spec` (any WIND SPEC of the CLI, a log's options in its `?key=value&...` query),
`rotor_diameter_m` / `hub_height_m` (the turbine's, for a gust's and a turbulence's defaults; `up` sets
them from the config), `from` / `to` (a log's window, strings: seconds or time stamps, as the CLI's --from/--to), `rate_hz`, `loop` (repeat a source of finite
length, e.g. a log, instead of holding its last value), `time_offset_s` (the source is read at
t + time_offset_s), `fleet` / `fleet_offset_s` (/turbine_001/wind ... from `WindSource.variant(i)`).
`spec` may change live: the new source is built off the parameter callback within a memory and
time budget (`furl_twin.ros.wind_swap`); a refused one keeps the old source, is logged, reported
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
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from furl_twin.errors import FurlTwinError, ParameterError
from furl_twin.io.bag import layout
from furl_twin.wind.spec import SPEC_SUMMARY, TURBINE_KEYS, turbine_options
from furl_twin.ros import messages as M
from furl_twin.ros import params as RP
from furl_twin.ros.sim_node import fleet_namespace
from furl_twin.ros.wind_swap import WindSwap

NODE_NAME = "furl_twin_wind"
FRAME = layout.WIND_FRAME


def _p(name, default, text, **kw):
    return RP.node_field(NODE_NAME, name, default, text, **kw)


NODE_PARAMS = {f.name: f for f in (
    _p("spec", "sine:10,3,50", SPEC_SUMMARY + " (furl-twin run --help; a live change is built off the callback within a budget)",
       live=True),
    _p("from", "", "Start of a log: wind (seconds on its time axis or a time stamp); empty: its start"),
    _p("to", "", "End of a log: wind (seconds on its time axis or a time stamp); empty: its end"),
    _p("rate_hz", 100.0, "Publish rate (sample grid with use_sim_time)", unit="Hz", lo=0.1, hi=10000.0),
    _p("loop", False, "Repeat a source of finite length (a log) instead of holding its last value"),
    _p("time_offset_s", 0.0, "Read the source at t + time_offset_s", unit="s", lo=-1e9, hi=1e9),
    _p("fleet", 1, "Publish /turbine_001/wind ... for this many turbines (1: just /wind)", lo=1, hi=999),
    _p("fleet_offset_s", 0.0, "Turbine i reads the spec shifted by i times this (turbulent: own realisation)",
       unit="s", lo=-1e6, hi=1e6),
    *(_p(key, default, f"The turbine's {text}: the default of {turbine_options(key)}",
         unit=unit, lo=0.01, hi=1000.0) for key, (unit, default, text) in TURBINE_KEYS.items()),
    _p("wait_subscribers", 0, "Without use_sim_time: publish only once every wind topic has this many subscribers "
                              "(the source's time starts then)", lo=0, hi=1000),
)}


class WindNode(Node):
    """Publishes the wind of a WindSource, on its own timer or following /clock."""

    def __init__(self, *, node_name: str = NODE_NAME, namespace: str | None = None,
                 parameter_overrides: list | None = None, context=None, linked: bool = False, tap=None):
        """`linked`: an in-process sim drives the node through `sample` (no timer, no /clock);
        `tap(outlet, bytes, time_ns)` also receives every message published."""
        super().__init__(node_name, namespace=namespace, context=context, parameter_overrides=parameter_overrides,
                         **RP.NODE_OPTIONS)
        from furl_twin.wind.spec import estimate_values

        own = RP.declare_own(self, NODE_PARAMS)
        self._window = {"t_from": own["from"] or None, "t_to": own["to"] or None}
        self.fleet_offset_s = float(own["fleet_offset_s"])
        self.spec = own["spec"]
        self.rate_hz = float(own["rate_hz"])
        self.loop = bool(own["loop"])
        self.time_offset_s = float(own["time_offset_s"])
        self.n = int(own["fleet"])
        self.wait_subscribers = int(own["wait_subscribers"])
        self._turbine = {key: float(own[key]) for key in TURBINE_KEYS}
        self._waiting = self.wait_subscribers > 0
        self.first_stamp: int | None = None
        self.last_stamp: int | None = None
        self._held: np.ndarray | None = None  # the linked sim's wind of the tick now running
        base, self.sources = self._make_sources(self.spec)
        self.duration = base.duration
        self._swap = WindSwap(self._make_sources, lambda spec: self.n * estimate_values(spec), self._built,
                              name="spec")
        name = layout.relative(layout.WIND)
        topics = [name] if self.n == 1 else [f"{fleet_namespace(i)}/{name}" for i in range(self.n)]
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(100, int(2 * self.rate_hz)),
                         reliability=ReliabilityPolicy.RELIABLE)  # two seconds of history
        self._pubs = [M.Outlet(self, Vector3Stamped, M.VECTOR3_STAMPED, t, qos, tap, self.n > 1) for t in topics]
        self._tap = tap
        self._pub_diag = None  # diagnostics, made at the first refused live change
        self.refused_changes = 0
        self._pack = M.vector3_packer([FRAME] * self.n)
        self._vec = self._pack.view("vector")
        self._vec[...] = 0.0
        self._lock = threading.Lock()
        self.published = 0
        self._last_clock: int | None = None
        RP.check_unknown(self)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.linked = linked
        if self.sim_time and not linked:
            self._clock_sub = self.create_subscription(
                Clock, "/clock", self._on_clock,
                QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        elif not linked:
            self._t0 = self.get_clock().now().nanoseconds
            self._last_k = -1
            self._timer = self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.get_logger().info(f"{base.describe()} at {self.rate_hz:g} Hz on {len(topics)} topic(s)"
                               f"{' driven by the sim' if linked else ' following /clock' if self.sim_time else ''}")

    def outlets(self) -> list:
        """Every topic this node publishes (messages.Outlet)."""
        return list(self._pubs) + ([self._pub_diag] if self._pub_diag else [])

    def _make_sources(self, spec: str):
        """(base source, one per turbine) of a spec."""
        from furl_twin.wind.spec import parse_wind_spec

        base = parse_wind_spec(spec, variant_offset_s=self.fleet_offset_s, turbine=self._turbine, **self._window)
        return base, [base.variant(i) for i in range(self.n)]

    def _on_set_parameters(self, params) -> SetParametersResult:
        """A new `spec`: answered now, built off this callback by WindSwap (refused: the old source stays)."""
        try:
            RP.check_declared(self, params)
        except FurlTwinError as e:
            return SetParametersResult(successful=False, reason=str(e))
        for p in params:
            if p.name == "spec" and p.value != self.spec:
                try:
                    if self._swap.busy:
                        raise ParameterError(f"spec {p.value!r}: another wind source is still being built; try again")
                    self._swap.request(p.value)
                except FurlTwinError as e:
                    return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _built(self, spec: str, made, reason: str | None) -> None:
        """WindSwap's answer: publish the new source from the next sample, or keep the old one, say
        why (log line and a WARN status on diagnostics) and revert the parameter."""
        if made is not None:
            base, sources = made
            with self._lock:
                self.sources, self.duration, self.spec = sources, base.duration, spec
            self.get_logger().info(f"spec {spec!r}: now {base.describe()}")
            return
        self.refused_changes += 1
        text = f"refused live change: {reason}; kept {self.spec}"
        self.get_logger().error(text)
        if self._pub_diag is None:
            self._pub_diag = M.Outlet(self, DiagnosticArray, M.DIAGNOSTIC_ARRAY, "diagnostics",
                                      QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                                                 reliability=ReliabilityPolicy.RELIABLE), self._tap, True)
        stamp = self.get_clock().now().nanoseconds
        self._pub_diag.send(M.diagnostics_bytes(stamp, [{
            "level": 1, "name": f"{self.get_fully_qualified_name()}: wind source", "message": text,
            "hardware_id": "wind", "values": {"spec": self.spec, "refused_changes": str(self.refused_changes)}}]), stamp)
        RP.revert(self, "spec", spec, self.spec)

    def _source_time(self, t: float) -> float:
        t = t + self.time_offset_s
        if self.loop and self.duration:
            t = math.fmod(t, self.duration)
            if t < 0:
                t += self.duration
        return t

    def velocity(self, t: float) -> np.ndarray:
        """(n, 2) ENU wind of every turbine at node time t (s)."""
        ts = self._source_time(t)
        return np.stack([np.asarray(s.velocity(ts), dtype=float).reshape(2) for s in self.sources])

    def velocity3(self, t: float) -> np.ndarray:
        """(n, 3) ENU wind (z up: a log's vertical wind, else 0) of every turbine at node time t (s)."""
        ts = self._source_time(t)
        return np.stack([np.asarray(s.velocity3(ts), dtype=float).reshape(3) for s in self.sources])

    def _publish(self, stamp_ns: int, t: float, v3: np.ndarray | None = None) -> np.ndarray:
        """Publish the wind at node time t (or `v3`) stamped stamp_ns; returns it."""
        v3 = self.velocity3(t) if v3 is None else v3
        self._pack.stamp(stamp_ns)
        self._vec[...] = v3
        rows = self._pack.rows
        for i, p in enumerate(self._pubs):
            p.send(rows[i].tobytes(), stamp_ns)
        self.published += 1
        if self.first_stamp is None:
            self.first_stamp = stamp_ns
        self.last_stamp = stamp_ns
        return v3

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
            v3 = self.velocity3(t)
            self._publish(stamp_ns, t, self._held if self._held is not None else v3)
            self._held = v3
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
            self._publish(self._t0 + int(round(k * 1e9 / self.rate_hz)), k / self.rate_hz)

    def _on_clock(self, msg: Clock) -> None:
        stamp = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        with self._lock:
            if self._last_clock is not None and stamp <= self._last_clock:
                return
            self._last_clock = stamp
            grid = math.floor(stamp * self.rate_hz / 1e9 + 1e-6)
            self._publish(stamp, grid / self.rate_hz)
