"""`furl-twin bag play`: a bag's messages published at their recorded timing (what `ros2 bag play`
does; the PyPI ROS has no rosbag2).

Reads any bag `furl_twin.io.bag.open_bag` opens (the project's MCAP, rosbag2's .mcap, .db3 and
bag folders, split bags, a bag cut short), streams its topics merged in log-time order
(`Bag.stream`: a chunk at a time, so memory stays bounded whatever the bag's size) and publishes
each message's recorded CDR bytes as they are, on a publisher of the recorded type, at log
time / `rate` after the start; `clock` also publishes /clock with the log times (for nodes on
sim time), `loop` plays it again, `start_s` skips that much of its beginning, `delay_s` waits
before each pass (for subscribers to connect). Each topic is offered the QoS its recorded
publishers agree on (`offered_qos_profiles`: reliability, durability, history, deadline, lifespan,
liveliness and its lease; `qos.playback`), else layout.PLAYBACK_QOS, and said; `qos_overrides`
(topic -> offer, `qos.overrides`) replace those of their topics. Topics whose message type is not installed are left out, and
said. When the last pass ends the player asks the process to stop
(`furl_twin.signals.requested`), as a signal would.
"""
from __future__ import annotations

import importlib
import threading
import time
from pathlib import Path

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from furl_twin import signals
from furl_twin.errors import BagError
from furl_twin.io.bag import layout
from furl_twin.io.bag.qos import duration_ns, playback
from furl_twin.ros.topics import profile as qos_profile

_POLICY = {"history": HistoryPolicy, "reliability": ReliabilityPolicy, "durability": DurabilityPolicy,
           "liveliness": LivelinessPolicy}


def offer_profile(offer: dict) -> QoSProfile:
    """The rclpy profile of an offer in `qos.normalize` form (policies by name, {sec, nsec} durations)."""
    kw = {k: _POLICY[k].get_from_short_key(offer[k]) for k in _POLICY}
    kw.update({k: Duration(nanoseconds=duration_ns(offer[k])) for k in ("deadline", "lifespan", "liveliness_lease_duration")})
    return QoSProfile(depth=int(offer["depth"]), avoid_ros_namespace_conventions=bool(offer["avoid_ros_namespace_conventions"]), **kw)


def message_class(msgtype: str):
    """The installed rclpy class of 'pkg/msg/Name', or None."""
    parts = msgtype.split("/")
    if len(parts) != 3:
        return None
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        return None


class _Outlet:
    def __init__(self, pub):
        self.pub = pub


class BagPlayer(Node):
    """Plays one bag (see the module docstring); `done` is set when the last pass ends."""

    def __init__(self, path: str | Path, *, rate: float = 1.0, clock: bool = False, loop: bool = False,
                 start_s: float = 0.0, delay_s: float = 0.0, topics: list[str] | None = None,
                 qos_overrides: dict[str, dict] | None = None):
        super().__init__("furl_twin_bag_play")
        from furl_twin.io.bag import open_bag

        if not rate > 0:
            raise BagError(f"--rate: {rate} must be > 0")
        bag = open_bag(path)
        try:
            types = bag.topics()
            qos_overrides = dict(qos_overrides or {})
            stray = [t for t in qos_overrides if t not in types]
            if stray:
                raise BagError(f"QoS overrides: {stray[0]}: bag {path} has no such topic (topics: {', '.join(types)})")
            if topics:
                unknown = [t for t in topics if t not in types]
                if unknown:
                    raise BagError(f"bag {path} has no topic {unknown[0]} (topics: {', '.join(types)})")
                types = {t: types[t] for t in topics}
            self.skipped = {t: m for t, m in types.items() if message_class(m) is None}
            self.played = [t for t in types if t not in self.skipped]
            self.message_count = sum(bag.message_count(t) for t in self.played)
            head = bag.stream(self.played)
            first = next(head, None)
            head.close()
            if first is None:
                raise BagError(f"bag {path}: no messages to play")
            self.qos = {t: (qos_overrides[t], "override") if t in qos_overrides
                        else playback(bag.offered_qos(t), layout.PLAYBACK_QOS) for t in self.played}
        except BaseException:
            bag.close()
            raise
        self.bag = bag
        self.pubs = {t: self.create_publisher(message_class(types[t]), t, offer_profile(self.qos[t][0])) for t in self.played}
        self.clock_pub = self.create_publisher(Clock, layout.CLOCK, qos_profile(layout.CLOCK_QOS)) if clock else None
        self.rate, self.loop, self.delay_s = float(rate), bool(loop), float(delay_s)
        self.first_ns = first[0] + int(round(start_s * 1e9))
        self.error = ""  # what went wrong while playing (a bag damaged past its start), for the CLI's one line
        self.published = 0
        self.passes = 0
        self.done = threading.Event()
        for t, m in self.skipped.items():
            self.get_logger().warning(f"{t}: message type {m} is not installed; not played")
        d = layout.PLAYBACK_QOS
        for t, (_, why) in self.qos.items():
            if why and why != "override":
                self.get_logger().warning(f"{t}: {why}; offered reliable, volatile, keep last {d.depth} (the default)")
        self._stop = signals.requested  # a stop request (Ctrl-C, SIGTERM) ends the playback
        self._thread = threading.Thread(target=self._play, daemon=True)
        self._thread.start()

    def outlets(self) -> list:
        return [_Outlet(p) for p in self.pubs.values()]

    def join(self, timeout: float = 2.0) -> None:
        self._thread.join(timeout=timeout)

    def _play(self) -> None:
        try:
            while not self._stop.is_set():
                if self._stop.wait(self.delay_s):
                    return
                t0 = time.monotonic()
                last_clock = None
                for log, topic, raw in self.bag.stream(self.played, start_ns=self.first_ns):
                    wait = t0 + (log - self.first_ns) * 1e-9 / self.rate - time.monotonic()
                    if wait > 0 and self._stop.wait(wait):
                        return
                    if self.clock_pub is not None and log != last_clock:
                        msg = Clock()
                        msg.clock.sec, msg.clock.nanosec = divmod(log, 1_000_000_000)
                        self.clock_pub.publish(msg)
                        last_clock = log
                    self.pubs[topic].publish(bytes(raw))
                    self.published += 1
                self.passes += 1
                if not self.loop:
                    return
        except BagError as e:
            self.error = str(e)
        finally:
            self.bag.close()
            self.done.set()
            signals.requested.set()  # the graph's spin loop ends as on a stop request
