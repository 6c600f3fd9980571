"""`furl_twin_monitor`: the twin beside a real turbine, live. Wiring only: the observer, the health
detectors and the alarms are furl_twin.analysis.monitor's, given to the node as `make_core`.

Subscribes to the measured joint states and wind (topic names, types and joint names are
parameters; the project's layout by default, or an anemometer's speed and direction as two
std_msgs/Float64 topics, `wind_type` 'speed_direction'). Runs in step with the measurement
stamps: a joint state at stamp t is processed once a wind at or after t has arrived (so the
wind used is the one a bag of both holds at t, as `monitor --bag` uses it), or at once when the
wind has no stamps or is stale. Publishes under /twin/: `joint_states` (the tracked twin),
`thrust` (WrenchStamped, frame rotor), `residual` (JointState: position = measured − twin yaw
and furl, velocity = measured − twin rotor speed; published first), `wind` (Vector3Stamped, the
estimated rotor-effective wind), `tail_hinge_moment` (std_msgs/Float64, N·m),
`horizontal_shear` (std_msgs/Float64, 1/s, the estimated ∂V/∂l across the disk); health on /diagnostics:
an alarm status the moment one is raised and a health status every `diagnostics_period_s`.
Bad input never stops it: a message without the joints, stamps going backwards or frozen, a
silent topic each give a diagnostic.
"""
from __future__ import annotations

import gc
import math
import threading
import time
from array import array
from collections import deque
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from furl_twin.io.bag import layout
from furl_twin.ros import topics

LEVEL = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}
WIND_TYPES = {"vector3": Vector3Stamped, "twist": TwistStamped, "speed_direction": None}
NAME = "furl_twin monitor"
SHEAR_TOPIC = "/twin/horizontal_shear"  # std_msgs/Float64, 1/s
DEFAULTS = {"config": "", "thresholds": "", "joints_topic": layout.JOINT_STATES, "wind_topic": layout.WIND,
            "wind_type": "vector3", "wind_speed_topic": "/wind/speed", "wind_direction_topic": "/wind/direction",
            "yaw_joint": layout.JOINTS[0], "furl_joint": layout.JOINTS[1], "rotor_joint": layout.JOINTS[2],
            "stale_s": 1.0, "diagnostics_period_s": 1.0}


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _kv(values: dict[str, Any]) -> list[KeyValue]:
    return [KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in values.items()]


class MonitorNode(Node):
    """The monitor node; `make_core(config, thresholds)` builds the analysis core (Monitor-like:
    track(t, wind3, yaw, furl, rotor_speed) -> step (its `innovation` the residual) or None,
    assess(step) -> sample, `alarms`, `observer.direction`)."""

    def __init__(self, make_core: Callable[[str, str], Any], **overrides: Any):
        super().__init__("furl_twin_monitor")
        p = {k: self.declare_parameter(k, overrides.get(k, v)).value for k, v in DEFAULTS.items()}
        self.p = p
        if p["wind_type"] not in WIND_TYPES:
            from furl_twin.errors import ConfigError

            raise ConfigError(f"wind_type: {p['wind_type']!r} must be one of {', '.join(WIND_TYPES)}")
        self.core = make_core(p["config"], p["thresholds"])
        self.lock = threading.Lock()
        reliable = topics.profile(layout.PLAYBACK_QOS)
        self.pub_js = self.create_publisher(JointState, layout.twin_topic(layout.JOINT_STATES), reliable)
        self.pub_thrust = self.create_publisher(WrenchStamped, "/twin/thrust", reliable)
        self.pub_res = self.create_publisher(JointState, "/twin/residual", reliable)
        self.pub_wind = self.create_publisher(Vector3Stamped, layout.twin_topic(layout.WIND), reliable)
        self.pub_hinge = self.create_publisher(Float64, "/twin/tail_hinge_moment", reliable)
        self.pub_shear = self.create_publisher(Float64, SHEAR_TOPIC, reliable)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", reliable)
        self.create_subscription(JointState, p["joints_topic"], self._on_joints, reliable)
        if p["wind_type"] == "speed_direction":
            self._speed = self._dir = math.nan
            self.create_subscription(Float64, p["wind_speed_topic"], self._on_speed, reliable)
            self.create_subscription(Float64, p["wind_direction_topic"], self._on_direction, reliable)
        else:
            self.create_subscription(WIND_TYPES[p["wind_type"]], p["wind_topic"], self._on_wind, reliable)
        self.first_ns: int | None = None
        self.last_joint_ns: int | None = None
        self.wind_stamps: deque = deque()  # (stamp ns, (x, y, z)) not yet superseded
        self.wind_now: tuple | None = None
        self.wind_seen_ns: int | None = None
        self.queue: deque = deque()
        self.heard = {"joints": time.monotonic(), "wind": time.monotonic()}
        self.problem: tuple[str, str] | None = None  # (level, text) of bad input, shown until good input
        self.n_alarms = 0
        self.samples = 0
        self.last_sample = None
        self._joints = list(layout.JOINTS)
        self.create_timer(float(p["diagnostics_period_s"]), self._health)
        gc.freeze()  # what start-up built (the twin, its tables, rclpy) stays out of every later collection
        self.get_logger().info(f"monitoring {p['joints_topic']} and "
                               f"{p['wind_topic'] if p['wind_type'] != 'speed_direction' else p['wind_speed_topic']}")

    # ------------------------------------------------------------------ input
    def _on_wind(self, msg) -> None:
        v = msg.vector if isinstance(msg, Vector3Stamped) else msg.twist.linear
        with self.lock:
            self.heard["wind"] = time.monotonic()
            self.wind_stamps.append((_ns(msg.header.stamp), (v.x, v.y, v.z)))
            self._drain()

    def _on_speed(self, msg) -> None:
        with self.lock:
            self._speed = float(msg.data)
            self._set_speed_direction()

    def _on_direction(self, msg) -> None:
        with self.lock:
            self._dir = float(msg.data)
            self._set_speed_direction()

    def _set_speed_direction(self) -> None:
        if math.isfinite(self._speed) and math.isfinite(self._dir):
            self.heard["wind"] = time.monotonic()
            towards = math.radians(270.0 - self._dir)  # meteorological (from, clockwise from north) -> ENU heading
            self.wind_now = (self._speed * math.cos(towards), self._speed * math.sin(towards), 0.0)

    def _on_joints(self, msg: JointState) -> None:
        p = self.p
        names = list(msg.name)
        missing = [j for j in (p["yaw_joint"], p["furl_joint"]) if j not in names]
        with self.lock:
            self.heard["joints"] = time.monotonic()
            if missing:
                self._bad("ERROR", f"{p['joints_topic']}: no joint {', '.join(missing)} (joints: {', '.join(names) or 'none'})")
                return
            stamp = _ns(msg.header.stamp)
            if self.last_joint_ns is not None and stamp <= self.last_joint_ns:
                what = "repeat the previous one (a frozen clock)" if stamp == self.last_joint_ns else "go backwards"
                self._bad("WARN", f"{p['joints_topic']}: header stamps {what}; message skipped")
                return
            self.last_joint_ns = stamp
            iy, ifu = names.index(p["yaw_joint"]), names.index(p["furl_joint"])
            rot = math.nan
            if p["rotor_joint"] in names and len(msg.velocity) == len(names):
                rot = float(msg.velocity[names.index(p["rotor_joint"])])
            if len(msg.position) != len(names):
                self._bad("ERROR", f"{p['joints_topic']}: {len(msg.position)} positions for {len(names)} joints")
                return
            self.queue.append((stamp, float(msg.position[iy]), float(msg.position[ifu]), rot))
            self._drain()

    def _drain(self, force: bool = False) -> None:
        """Process the queued joint states whose wind is known: the latest wind stamped at or before
        each (its stamp reached by the wind), or the wind now when it has no stamps or `force`."""
        stamped = self.p["wind_type"] != "speed_direction"
        while self.queue:
            t = self.queue[0][0]
            if stamped:
                while len(self.wind_stamps) > 1 and self.wind_stamps[1][0] <= t:
                    self.wind_stamps.popleft()
                if not self.wind_stamps or (self.wind_stamps[-1][0] < t and not force):
                    return
                w = self.wind_stamps[0][1]  # the first wind also serves joint states stamped before it
            else:
                if self.wind_now is None:
                    return
                w = self.wind_now
            self._process(*self.queue.popleft(), w)

    def _bad(self, level: str, text: str) -> None:
        if self.problem != (level, text):
            self.problem = (level, text)
            self.get_logger().warning(text)
            self._send([self._status(level, text, {})])

    # ------------------------------------------------------------------ one measurement
    def _process(self, stamp: int, yaw: float, furl: float, rot: float, wind: tuple) -> None:
        """The residual first (the filter's step, then /twin/residual), then the health detectors, the
        loads and the other topics: the latency that matters is a measurement's to its residual."""
        if self.first_ns is None:
            self.first_ns = stamp
        t = (stamp - self.first_ns) * 1e-9
        n0 = len(self.core.alarms)
        st = self.core.track(t, wind, yaw, furl, rot)
        self.problem = None
        if st is None:
            return
        sec, nsec = divmod(stamp, 1_000_000_000)
        res = JointState()
        res.header.stamp.sec, res.header.stamp.nanosec = int(sec), int(nsec)
        res.name = self._joints
        r = st.innovation
        res.position = array("d", (r[0], r[1], math.nan))
        res.velocity = array("d", (math.nan, math.nan, r[2]))
        self.pub_res.publish(res)
        s = self.core.assess(st)
        self.samples += 1
        self.last_sample = s
        self._publish(res.header, s)
        new = self.core.alarms[n0:]
        if new:
            self._send([self._status(a.level, f"{a.code}: {a.message}",
                                     {"code": a.code, "t_s": float(a.t_s), "level": a.level}, alarm=True) for a in new])

    def _publish(self, header, s) -> None:
        """The tracked twin and the estimates of sample `s`, stamped as its measurement."""
        js = JointState()
        js.header = header
        js.name = self._joints
        x = s.state
        js.position = array("d", (x[0], x[1], x[5]))
        js.velocity = array("d", (x[2], x[3], x[4]))
        self.pub_js.publish(js)
        th = WrenchStamped()
        th.header.stamp = js.header.stamp
        th.header.frame_id = layout.THRUST_FRAME
        th.wrench.force.x = float(s.thrust)
        self.pub_thrust.publish(th)
        w = Vector3Stamped()
        w.header.stamp = js.header.stamp
        w.header.frame_id = layout.WIND_FRAME
        d = self.core.observer.direction
        w.vector.x, w.vector.y = float(s.wind_speed * d[0]), float(s.wind_speed * d[1])
        self.pub_wind.publish(w)
        self.pub_hinge.publish(Float64(data=float(s.hinge_moment)))
        self.pub_shear.publish(Float64(data=float(s.shear)))

    # ------------------------------------------------------------------ health
    def _status(self, level: str, text: str, values: dict, alarm: bool = False) -> DiagnosticStatus:
        return DiagnosticStatus(level=LEVEL[level], name=f"{NAME}: {'alarm' if alarm else 'health'}",
                                message=text, hardware_id=str(self.p["config"] or "paper"), values=_kv(values))

    def _send(self, statuses: list) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = statuses
        self.pub_diag.publish(arr)

    def _health(self) -> None:
        with self.lock:
            now = time.monotonic()
            silent = [(k, now - v) for k, v in self.heard.items() if now - v > float(self.p["stale_s"])]
            topic = {"joints": self.p["joints_topic"],
                     "wind": self.p["wind_topic"] if self.p["wind_type"] != "speed_direction" else self.p["wind_speed_topic"]}
            if any(k == "wind" for k, _ in silent):
                self._drain(force=True)  # the twin holds the last wind
            values: dict[str, Any] = {"samples": self.samples}
            s = self.last_sample
            if s is not None:
                values.update(residual_yaw_deg=math.degrees(s.residual[0]), residual_furl_deg=math.degrees(s.residual[1]),
                              wind_speed_mps=s.wind_speed, thrust_n=s.thrust, tail_hinge_moment_nm=s.hinge_moment,
                              horizontal_shear_per_s=s.shear)
            if silent:
                text = "stale: " + "; ".join(f"no {topic[k]} for {age:.1f} s" for k, age in silent)
                level = "WARN"
            elif self.problem is not None:
                level, text = self.problem
            else:
                active = [a for a in self.core.alarms if a.level != "OK"]
                level = s.level if s is not None else "OK"
                text = f"{active[-1].code}: {active[-1].message}" if active and level != "OK" else "healthy"
            self._send([self._status(level, text, values)])
