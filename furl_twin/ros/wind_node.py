"""`furl_twin_wind`: publishes /wind (geometry_msgs/Vector3Stamped, ENU m/s, frame `world`) from a WIND SPEC.

z is the source's vertical wind (`WindSource.velocity3`: a log's vertical column, else 0).

Parameters: `spec` (any WIND SPEC of the CLI, a log's options in its `?key=value&...` query),
`from` / `to` (a log's window, strings: seconds or time stamps, as the CLI's --from/--to), `rate_hz`, `loop` (repeat a source of finite
length, e.g. a log, instead of holding its last value), `time_offset_s` (the source is read at
t + time_offset_s), `fleet` / `fleet_offset_s` (/turbine_001/wind ... from `WindSource.variant(i)`).

Time: with `use_sim_time` false, t is the time since the node started and a timer publishes at
`rate_hz`, stamped on the exact grid start + k/rate_hz (the sample of the tick nearest the call). With `use_sim_time` true the node follows /clock: for every /clock tick T it publishes
one sample stamped T holding the source's value at its own grid time floor(T·rate_hz)/rate_hz,
so a sim in fast lockstep mode gets exactly the wind an offline run at the same rate samples.
"""
from __future__ import annotations

import math
import threading

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from furl_twin.io.bag import layout
from furl_twin.ros import messages as M
from furl_twin.ros import params as RP
from furl_twin.ros.sim_node import fleet_namespace

NODE_NAME = "furl_twin_wind"
FRAME = layout.WIND_FRAME


def _d(kind, text, lo=None, hi=None) -> ParameterDescriptor:
    d = ParameterDescriptor(type=kind, description=text, read_only=True)
    if lo is not None and kind == ParameterType.PARAMETER_DOUBLE:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    if lo is not None and kind == ParameterType.PARAMETER_INTEGER:
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return d


_D, _I, _S, _B = (ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER,
                  ParameterType.PARAMETER_STRING, ParameterType.PARAMETER_BOOL)
NODE_PARAMS = {
    "spec": ("sine:10,3,50", _d(_S, "WIND SPEC: constant:V[,DIR] sine:V0,DV,T ramp:... updown:... gust:V turbulent:V,TI[,SEED] log:PATH")),
    "from": ("", _d(_S, "Start of a log: wind (seconds on its time axis or a time stamp); empty: its start")),
    "to": ("", _d(_S, "End of a log: wind (seconds on its time axis or a time stamp); empty: its end")),
    "rate_hz": (100.0, _d(_D, "Publish rate (sample grid with use_sim_time) [Hz]", 0.1, 10000.0)),
    "loop": (False, _d(_B, "Repeat a source of finite length (a log) instead of holding its last value")),
    "time_offset_s": (0.0, _d(_D, "Read the source at t + time_offset_s [s]", -1e9, 1e9)),
    "fleet": (1, _d(_I, "Publish /turbine_001/wind ... for this many turbines (1: just /wind)", 1, 999)),
    "fleet_offset_s": (0.0, _d(_D, "Turbine i reads the spec shifted by i times this (turbulent: own realisation) [s]",
                               -1e6, 1e6)),
    "wait_subscribers": (0, _d(_I, "Without use_sim_time: publish only once every wind topic has this many subscribers "
                                   "(the source's time starts then)", 0, 1000)),
}


class WindNode(Node):
    """Publishes the wind of a WindSource, on its own timer or following /clock."""

    def __init__(self, *, node_name: str = NODE_NAME, namespace: str | None = None,
                 parameter_overrides: list | None = None, context=None, linked: bool = False, tap=None):
        """`linked`: an in-process sim drives the node through `sample` (no timer, no /clock);
        `tap(outlet, bytes, time_ns)` also receives every message published."""
        super().__init__(node_name, namespace=namespace, context=context, parameter_overrides=parameter_overrides)
        from furl_twin.io.wind_spec import parse_wind_spec

        own = RP.declare_own(self, NODE_PARAMS)
        self.spec = own["spec"]
        self.rate_hz = float(own["rate_hz"])
        self.loop = bool(own["loop"])
        self.time_offset_s = float(own["time_offset_s"])
        self.n = int(own["fleet"])
        self.wait_subscribers = int(own["wait_subscribers"])
        self._waiting = self.wait_subscribers > 0
        self.first_stamp: int | None = None
        self.last_stamp: int | None = None
        base = parse_wind_spec(self.spec, variant_offset_s=float(own["fleet_offset_s"]),
                               t_from=own["from"] or None, t_to=own["to"] or None)
        self.sources = [base.variant(i) for i in range(self.n)]
        self.duration = base.duration
        name = layout.relative(layout.WIND)
        topics = [name] if self.n == 1 else [f"{fleet_namespace(i)}/{name}" for i in range(self.n)]
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(100, int(2 * self.rate_hz)),
                         reliability=ReliabilityPolicy.RELIABLE)  # two seconds of history
        self._pubs = [M.Outlet(self, Vector3Stamped, M.VECTOR3_STAMPED, t, qos, tap, self.n > 1) for t in topics]
        self._pack = M.vector3_packer([FRAME] * self.n)
        self._vec = self._pack.view("vector")
        self._vec[...] = 0.0
        self._lock = threading.Lock()
        self.published = 0
        self._last_clock: int | None = None
        RP.check_unknown(self)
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
        return list(self._pubs)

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

    def _publish(self, stamp_ns: int, t: float) -> np.ndarray:
        v3 = self.velocity3(t)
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
        """(n, 3) wind (z up) at node time t, published stamped stamp_ns (the linked sim's tick)."""
        with self._lock:
            return self._publish(stamp_ns, t)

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
