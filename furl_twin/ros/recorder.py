"""`furl_twin_recorder`: records topics as raw serialized messages into rosbag2-compatible MCAP.

Thin: bag writing is furl_twin.io.bag.BagWriter. The recorder discovers the requested topics on
the ROS graph (polling every `discovery_period_s`), subscribes with `raw=True` (the wire bytes are
stored unchanged) using a QoS compatible with every publisher (reliable unless one is best effort,
transient-local only if all are), and stores the publishers' offered QoS as the channel's
`offered_qos_profiles`. Log time: the node clock at receipt (sim time with use_sim_time); publish
time: the publisher's source timestamp.

Durability: the open chunk is flushed to the OS every `flush_period_s` (and by the writer itself
as messages arrive), and closed once it holds `chunk_size_kb`, so a recorder killed by SIGKILL, or
stopped by a full disk, loses at most that last chunk at any speed (a fast `up --fast` fills
rosbag2's 768 KiB chunk within one flush period; read the file with `open_bag` or repair it with
`furl-twin`'s bag recovery). SIGINT/SIGTERM close the file
completely. A write that fails (disk full, read-only folder, file size limit) stops recording
with one line (`failed`; exit 2), and what was written before stays readable. Split by size (`split_size_mb`) or duration (`split_duration_s`) needs a bag directory
path; an existing path is never overwritten.

Default topics (parameter `topics` empty): all of the twin's, in the root namespace or any fleet
namespace: /joint_states, /rotor/thrust, /wind, /diagnostics (and /turbine_NNN/...), and /clock.
"""
from __future__ import annotations

import importlib
import re
import threading
import time
from datetime import datetime
from pathlib import Path

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from furl_twin import signals
from furl_twin.errors import BagError
from furl_twin.io.bag import BagWriter, layout, msgdefs
from furl_twin.ros import params as RP
from furl_twin.ros import topics

NODE_NAME = "furl_twin_recorder"
_OWN = "|".join(re.escape(layout.relative(t)) for t in (layout.JOINT_STATES, layout.THRUST, layout.WIND))
TWIN_TOPICS = re.compile(rf"^(/turbine_\d{{3}})?/({_OWN}|{layout.relative(layout.DIAGNOSTICS)})$|^{layout.CLOCK}$")
INFINITE_NS = 2**63 - 1  # rmw's infinite duration, as the graph reports an unset one
_OPEN: list = []  # recorders of this process whose bag is not closed yet


#: The recorder's parameters and the `furl-twin record` arguments that set them.
NODE_PARAMS = (RP.Table(NODE_NAME, {"use_sim_time": RP.Flag("sim_time")})
    .add("path", "", "Bag to write: NAME.mcap (one file) or a bag directory NAME (split files + metadata.yaml); "
                     "empty: furl_twin_YYYYmmdd-HHMMSS in the current folder", flag=RP.Flag("out", RP.resolved_path))
    .add("topics", [""], "Topics to record; empty: all of the twin's (any fleet namespace) and /clock", flag="topics")
    .add("split_size_mb", 0.0, "Start a new file after this many MB (0: never; needs a directory path)", lo=0.0,
         hi=1e7, flag="split_size")
    .add("split_duration_s", 0.0, "Start a new file after this much time (0: never; needs a directory path)",
         unit="s", lo=0.0, hi=1e9, flag="split_duration")
    .add("flush_period_s", 0.5, "Hand the open chunk to the OS at least this often", unit="s", lo=0.01, hi=1.0)
    .add("chunk_size_kb", 128, "Close the open chunk (and hand it to the OS) once it holds this many KiB, "
                               "uncompressed: the most a crash or a full disk loses, however fast messages come",
         unit="KiB", lo=4, hi=65536)
    .add("discovery_period_s", 0.5, "How often to look for new topics on the graph", unit="s", lo=0.01, hi=60.0)
    .add("compression", "zstd", "Chunk compression: zstd or none"))


def default_bag_path() -> Path:
    return Path.cwd() / datetime.now().strftime("furl_twin_%Y%m%d-%H%M%S")


def bag_writer(path: Path, own: dict) -> BagWriter:
    """The bag writer of a recorder with these parameters (NODE_PARAMS' names)."""
    return BagWriter(path, compression=None if own["compression"] == "none" else "zstd",
                     chunk_size=own["chunk_size_kb"] * 1024, flush_period_s=own["flush_period_s"],
                     split_size_bytes=int(own["split_size_mb"] * 1e6) or None,
                     split_duration_s=own["split_duration_s"] or None)


def message_class(msgtype: str):
    """The rclpy message class of 'pkg/msg/Type'."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _duration(d) -> dict:
    ns = d.nanoseconds or INFINITE_NS
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def offered_profiles(infos) -> list[dict]:
    """The publishers' offered QoS as rosbag2 stores it (history unknown: the graph does not carry it)."""
    return [profile_of(info.qos_profile) for info in infos]


def profile_of(q: QoSProfile) -> dict:
    """A publisher's offered QoS as rosbag2 stores it: history unknown (the graph does not carry it),
    unset policies and zero durations as the graph reports rmw's defaults (reliable, volatile,
    automatic, infinite)."""
    def pick(value, default: int) -> int:
        return int(value) if int(value) != 0 else default

    return {"history": "unknown", "depth": 0, "reliability": pick(q.reliability, 1), "durability": pick(q.durability, 2),
            "deadline": _duration(q.deadline), "lifespan": _duration(q.lifespan), "liveliness": pick(q.liveliness, 1),
            "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": False}


def subscription_qos(infos) -> QoSProfile:
    """A QoS every publisher matches: reliable unless one is best effort, transient local only if all are."""
    best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
    transient = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return topics.profile(layout.Qos(layout.RECORD_DEPTH), reliable=not best_effort, volatile=not transient)


class RecorderNode(Node):
    """Records topics into one bag; call `close()` (or destroy_node) to finish the file."""

    def __init__(self, *, node_name: str = NODE_NAME, namespace: str | None = None,
                 parameter_overrides: list | None = None, context=None, local_topics=None):
        """`local_topics`: topics published in this process and recorded through `record_local`
        (never subscribed)."""
        super().__init__(node_name, namespace=namespace, context=context, parameter_overrides=parameter_overrides,
                         **RP.NODE_OPTIONS)
        own = RP.declare_own(self, NODE_PARAMS)
        RP.check_unknown(self)
        self.add_on_set_parameters_callback(RP.declared_only(self))
        topics = [t for t in own["topics"] if t]
        for t in topics:
            if not t.startswith("/"):
                raise BagError(f"parameter topics: {t!r} must be an absolute topic name starting with '/'")
        self.wanted = set(topics)
        if own["compression"] not in ("zstd", "none"):
            raise BagError(f"parameter compression: {own['compression']!r} is not one of zstd, none")
        path = Path(own["path"]).expanduser() if own["path"] else default_bag_path()
        self._lock = threading.Lock()
        self._closed = False
        self.failed: str | None = None  # why recording stopped early (a write failed)
        self.counts: dict[str, int] = {}
        signals.hold()  # from here a stop signal lets start-up finish, and the clean-up closes the bag
        try:
            self.writer = bag_writer(path, own)
        except BaseException:
            signals.release()
            raise
        _OPEN.append(self)
        self.path = self.writer.path
        self._group = MutuallyExclusiveCallbackGroup()
        self._subs: dict[str, object] = {}
        self._skipped: set[str] = set()
        self._local: set[str] = set(local_topics or ())
        self._dirty = False
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # flushing and discovery run on wall time, even in sim time
        self.create_timer(own["flush_period_s"] / 2, self._flush, callback_group=self._group, clock=steady)
        self.create_timer(own["discovery_period_s"], self._discover, callback_group=self._group, clock=steady)
        self.get_logger().info(f"recording {'all of the twin topics' if not topics else ', '.join(topics)} into {self.path}")
        self._discover()

    def _wants(self, topic: str) -> bool:
        return topic in self.wanted if self.wanted else bool(TWIN_TOPICS.match(topic))

    def record_local(self, outlet, data: bytes, time_ns: int) -> None:
        """Record a message published in this process (a tap of `furl_twin.ros.messages.Outlet`):
        the same bytes as on the wire, log and publish time `time_ns`, QoS the outlet's."""
        topic = outlet.topic
        if not self._wants(topic):
            return
        with self._lock:
            if self._closed:
                return
            try:
                if topic not in self.counts:
                    self.writer.add_topic(topic, outlet.msgtype, [profile_of(outlet.qos)])
                    self.counts[topic] = 0
                    self._local.add(topic)
                self.writer.write_raw(topic, data, time_ns, time_ns)
            except BagError as e:
                self._fail(e)
                return
            self.counts[topic] += 1
            self._dirty = True

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or topic in self._local or not self._wants(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            msgtype = types[0]
            try:
                if msgdefs.is_bundled(msgtype):
                    definition, digest = None, None
                else:
                    definition, digest = msgdefs.full_text_from_share(msgtype), msgdefs.type_hash_from_share(msgtype)
                cls = message_class(msgtype)
            except (BagError, ImportError, AttributeError, ValueError) as e:
                self._skipped.add(topic)
                self.get_logger().warn(f"not recording {topic} ({msgtype}): {e}")
                continue
            with self._lock:
                if self._closed:
                    return
                try:
                    self.writer.add_topic(topic, msgtype, offered_profiles(infos), msgdef=definition, type_hash=digest)
                except BagError as e:
                    self._skipped.add(topic)
                    self.get_logger().warn(f"not recording {topic}: {e}")
                    continue
                self.counts[topic] = 0
            self._subs[topic] = self.create_subscription(cls, topic, self._callback(topic), subscription_qos(infos),
                                                         raw=True, callback_group=self._group)
            self.get_logger().info(f"recording {topic} ({msgtype})")

    def _callback(self, topic: str):
        clock = self.get_clock()

        def cb(data: bytes, info) -> None:
            log = clock.now().nanoseconds
            with self._lock:
                if self._closed:
                    return
                try:
                    self.writer.write_raw(topic, data, log, info["source_timestamp"])
                except BagError as e:
                    self._fail(e)
                    return
                self.counts[topic] += 1
                self._dirty = True
        return cb

    def _flush(self) -> None:
        with self._lock:
            if self._dirty and not self._closed:
                try:
                    self.writer.flush()
                except BagError as e:
                    self._fail(e)
                    return
                self._dirty = False

    def _fail(self, e: BagError) -> None:
        """A write failed (disk full, read-only folder, file size limit): stop recording and keep what
        was written (the chunks flushed before stay readable; the bag is finished if the disk still
        lets it); `failed` says so in one line, which ends `furl-twin up`/`record` with exit 2 (lock held)."""
        self.failed = (f"recording stopped: {e}; the {sum(self.counts.values())} messages recorded before are in "
                       f"{self.path} (read it as it is, or repair it with `furl-twin bag recover`)")
        self._closed = True
        if self in _OPEN:
            _OPEN.remove(self)
        try:
            self.writer.close()
        except (BagError, OSError):  # the writer's abandon() may meet the same error closing the file
            pass  # the disk refuses the summary too: the bag stays cut short, readable up to its last chunk
        finally:
            signals.release()
        self.get_logger().error(self.failed)

    def status(self) -> dict:
        """Messages recorded per topic, and where."""
        with self._lock:
            return {"bag": str(self.path), "messages": sum(self.counts.values()), "topics": dict(self.counts)}

    @property
    def subscribed(self) -> list[str]:
        return sorted(self._subs)

    @staticmethod
    def open_recorders() -> list:
        """Recorders of this process whose bag is still open (also one whose node is half built)."""
        return list(_OPEN)

    def close(self) -> None:
        """Finish the bag (summary, footer, metadata.yaml); later messages are dropped."""
        if getattr(self, "writer", None) is None:
            return  # a node whose bag could not be opened (rclpy destroys it at shutdown): nothing to finish
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self in _OPEN:
                _OPEN.remove(self)
            try:
                self.writer.close()
            finally:
                signals.release()
        self.get_logger().info(f"wrote {sum(self.counts.values())} messages to {self.writer.path}")

    def destroy_node(self):
        self.close()
        return super().destroy_node()
