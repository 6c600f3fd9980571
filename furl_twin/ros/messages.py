"""Wire messages of the twin's topics, packed for a whole fleet at once.

The sim publishes serialized CDR (`Publisher.publish(bytes)`): one fixed-layout template per
turbine and topic, built once with furl_twin.io.bag.cdr, and per tick only the value slots are
filled for all turbines in one numpy operation. This keeps a 100-turbine fleet cheap and the bytes
identical to what rclpy would serialize (the tests decode them with rclpy).
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from furl_twin.io.bag import cdr, layout
from furl_twin.model.frames import rotor_frame

JOINT_STATE = layout.JOINT_STATE_TYPE
VECTOR3_STAMPED = layout.VECTOR3_STAMPED_TYPE
WRENCH_STAMPED = layout.WRENCH_STAMPED_TYPE
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
JOINT_NAMES = layout.JOINTS


class RowPacker:
    """Fixed-layout CDR messages for n publishers: per-row templates whose value slots are written
    in place through `view` and `stamp`.

    `templates` are one message (mapping with ROS field names) per row; they must serialize to the
    same length with the same slot offsets (e.g. frame ids of equal length).
    """

    def __init__(self, msgtype: str, templates: Sequence[Any]):
        layouts = [cdr.layout(msgtype, t) for t in templates]
        first_bytes, self.slots, _ = layouts[0]
        if any(len(b) != len(first_bytes) or s != self.slots for b, s, _ in layouts):
            raise ValueError(f"{msgtype}: templates differ in layout")
        self.rows = np.stack([np.frombuffer(b, dtype=np.uint8) for b, _, _ in layouts]).copy()

    def view(self, slot: str) -> np.ndarray:
        """A writable (n, count) view of one value slot of every row."""
        off, dtype, count = self.slots[slot]
        return self.rows[:, off:off + np.dtype(dtype).itemsize * count].view(dtype)

    def stamp(self, stamp_ns: int, slot: str = "header.stamp") -> None:
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        off = self.slots[slot + ".sec"][0]
        self.rows[:, off:off + 4].view("<i4")[:] = sec
        self.rows[:, off + 4:off + 8].view("<u4")[:] = nanosec


def joint_state_packer(n: int) -> RowPacker:
    tmpl = {"header": {"frame_id": ""}, "name": list(JOINT_NAMES), "position": np.zeros(3),
            "velocity": np.zeros(3), "effort": np.zeros(3)}
    return RowPacker(JOINT_STATE, [tmpl] * n)


def wrench_packer(frame_ids: Sequence[str]) -> RowPacker:
    return RowPacker(WRENCH_STAMPED, [{"header": {"frame_id": f}} for f in frame_ids])


def vector3_packer(frame_ids: Sequence[str]) -> RowPacker:
    return RowPacker(VECTOR3_STAMPED, [{"header": {"frame_id": f}} for f in frame_ids])


def clock_bytes(stamp_ns: int) -> bytes:
    return cdr.encode(CLOCK, {"clock": cdr.stamp_of(stamp_ns)})


def rotor_frames(axis_n: np.ndarray) -> np.ndarray:
    """(n, 3, 3) axes of frame `rotor` in the nacelle frame, one turbine per row (frames.rotor_frame)."""
    return np.ascontiguousarray(rotor_frame(np.asarray(axis_n, dtype=float).reshape(-1, 3)))


class Outlet:
    """A publisher of serialized messages that can also hand each message to a local tap.

    `furl-twin up` taps the outlets into its recorder, so topics published in the process are
    recorded from the publisher side (the same bytes, no loopback through DDS).
    """

    def __init__(self, node, msg_cls, msgtype: str, topic: str, qos, tap=None, quiet: bool = False):
        """`quiet`: no QoS event handlers (rclpy's default logs incompatible subscribers). A fleet
        has hundreds of publishers and each handler is a waitable the executor would rebuild its
        wait set with on every wake-up, stalling the step thread for milliseconds."""
        from rclpy.event_handler import PublisherEventCallbacks

        events = PublisherEventCallbacks(use_default_callbacks=False) if quiet else None
        self.pub = node.create_publisher(msg_cls, topic, qos, event_callbacks=events)
        self.topic = self.pub.topic_name
        self.msgtype = msgtype
        self.qos = qos
        self.tap = tap
        self._context = node.context

    def send(self, data: bytes, time_ns: int) -> None:
        """Publish (and tap) `data`; after the context is shut down, a message is dropped silently."""
        try:
            self.pub.publish(data)
        except Exception:
            if self._context.ok():
                raise
            return
        if self.tap is not None:
            self.tap(self, data, time_ns)

    def get_subscription_count(self) -> int:
        return self.pub.get_subscription_count()


def diagnostics_bytes(stamp_ns: int, statuses: Sequence[dict]) -> bytes:
    """A DiagnosticArray of status mappings (level int, name, message, hardware_id, values {key: value})."""
    msg = {"header": cdr.header_of(stamp_ns), "status": [
        {"level": s["level"], "name": s["name"], "message": s["message"], "hardware_id": s["hardware_id"],
         "values": [{"key": k, "value": v} for k, v in s["values"].items()]} for s in statuses]}
    return cdr.encode(DIAGNOSTIC_ARRAY, msg)
