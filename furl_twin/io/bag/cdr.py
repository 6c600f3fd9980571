"""CDR (XCDR1, little endian, as rmw_fastrtps writes it) for the project's message types.

Messages are plain mappings (or objects with attributes) using the ROS field names, e.g.
``{"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "world"}, "vector": {"x": 1.0, ...}}``;
decoders return the same nesting as dicts (float arrays as lists).

Single messages (:func:`encode` / :func:`decode`) go through rosbags' type store: this module
only maps between the project's dicts and rosbags' message classes (:func:`to_message`,
:func:`to_dict`, any store, so bags' own definitions work too). Whole trajectories go through the
row packer: the ``*_rows`` helpers encode them at once into an ``(N, L)`` uint8 array (one
fixed-length message per row) and :func:`decode_rows` turns a list of same-layout messages back
into numpy columns; both rest on the field offsets that :class:`_Builder` records while writing a
template message (alignment relative to the end of the 4-byte encapsulation header; an empty
sequence is not aligned for its elements, as Fast-CDR). ``test/test_bag_cdr.py`` holds the rows
to rosbags' bytes.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from furl_twin.errors import BagError
from furl_twin.io.bag import msgdefs

ENCAPSULATION = b"\x00\x01\x00\x00"

_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")


def _get(msg: Any, name: str, default: Any = None) -> Any:
    if isinstance(msg, Mapping):
        return msg.get(name, default)
    return getattr(msg, name, default)


def stamp_of(time_ns: int) -> dict[str, int]:
    """ROS ``builtin_interfaces/Time`` of an integer time in ns (nanosec always in [0, 1e9))."""
    sec, nanosec = divmod(int(time_ns), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def header_of(time_ns: int, frame_id: str = "") -> dict[str, Any]:
    """A ``std_msgs/Header`` mapping for an integer time in ns."""
    return {"stamp": stamp_of(time_ns), "frame_id": frame_id}


class _Builder:
    """Append-only CDR buffer; with ``record=True`` it notes where values and structure bytes sit."""

    __slots__ = ("buf", "slots", "fixed")

    def __init__(self, record: bool = False) -> None:
        self.buf = bytearray(ENCAPSULATION)
        self.slots: dict[str, tuple[int, str, int]] | None = {} if record else None
        self.fixed: list[tuple[int, int]] | None = [] if record else None

    def align(self, n: int) -> None:
        pad = (4 - len(self.buf)) % n
        if pad:
            self.buf += b"\x00" * pad

    def _mark(self, slot: str | None, dtype: str, count: int, size: int) -> None:
        start = len(self.buf) - size
        if slot is not None and self.slots is not None:
            self.slots[slot] = (start, dtype, count)
        elif self.fixed is not None:
            self.fixed.append((start, len(self.buf)))

    def time(self, stamp: Any, slot: str | None = None) -> None:
        self.align(4)
        self.buf += _TIME.pack(int(_get(stamp, "sec", 0)), int(_get(stamp, "nanosec", 0)))
        if self.slots is not None and slot is not None:
            start = len(self.buf) - 8
            self.slots[slot + ".sec"] = (start, "<i4", 1)
            self.slots[slot + ".nanosec"] = (start + 4, "<u4", 1)

    def u32(self, value: int, slot: str | None = None) -> None:
        self.align(4)
        self.buf += _U32.pack(int(value))
        if self.slots is not None:
            self._mark(slot, "<u4", 1, 4)

    def vec(self, values: Sequence[float], slot: str | None = None) -> None:
        """Fixed group of float64 (a Vector3 or a Wrench/Twist pair) written as one slot."""
        self.align(8)
        n = len(values)
        self.buf += struct.pack(f"<{n}d", *values)
        if self.slots is not None:
            self._mark(slot, "<f8", n, 8 * n)

    def string(self, value: str) -> None:
        data = value.encode("utf-8")
        self.u32(len(data) + 1)
        self.buf += data + b"\x00"
        if self.fixed is not None:
            self.fixed.append((len(self.buf) - len(data) - 1, len(self.buf)))

    def strings(self, values: Sequence[str]) -> None:
        self.u32(len(values))
        for value in values:
            self.string(value)

    def f64s(self, values: Any, slot: str | None = None) -> None:
        if values is None:
            values = ()
        if isinstance(values, np.ndarray):
            n = values.size
            data = np.ascontiguousarray(values, dtype="<f8").tobytes()
        else:
            floats = [float(v) for v in values]
            n = len(floats)
            data = struct.pack(f"<{n}d", *floats)
        self.u32(n)
        if n:
            self.align(8)
            self.buf += data
            if self.slots is not None:
                self._mark(slot, "<f8", n, 8 * n)


def _vector3(v: Any) -> tuple[float, float, float]:
    return (float(_get(v, "x", 0.0)), float(_get(v, "y", 0.0)), float(_get(v, "z", 0.0)))


def _header(b: _Builder, msg: Any) -> None:
    h = _get(msg, "header", {}) or {}
    b.time(_get(h, "stamp", {}) or {}, "header.stamp")
    b.string(str(_get(h, "frame_id", "") or ""))


def _enc_joint_state(b: _Builder, msg: Any) -> None:
    _header(b, msg)
    b.strings(list(_get(msg, "name", ()) or ()))
    b.f64s(_get(msg, "position"), "position")
    b.f64s(_get(msg, "velocity"), "velocity")
    b.f64s(_get(msg, "effort"), "effort")


def _enc_vector3_stamped(b: _Builder, msg: Any) -> None:
    _header(b, msg)
    b.vec(_vector3(_get(msg, "vector", {})), "vector")


def _enc_wrench_stamped(b: _Builder, msg: Any) -> None:
    _header(b, msg)
    w = _get(msg, "wrench", {}) or {}
    b.vec(_vector3(_get(w, "force", {})) + _vector3(_get(w, "torque", {})), "wrench")


def _enc_twist_stamped(b: _Builder, msg: Any) -> None:
    _header(b, msg)
    t = _get(msg, "twist", {}) or {}
    b.vec(_vector3(_get(t, "linear", {})) + _vector3(_get(t, "angular", {})), "twist")


_ENCODERS: dict[str, Callable[[_Builder, Any], None]] = {
    "sensor_msgs/msg/JointState": _enc_joint_state,
    "geometry_msgs/msg/Vector3Stamped": _enc_vector3_stamped,
    "geometry_msgs/msg/WrenchStamped": _enc_wrench_stamped,
    "geometry_msgs/msg/TwistStamped": _enc_twist_stamped,
}

#: The types :func:`encode` and :func:`decode` take (the bundled ones, see ``msgdefs``).
FAST_TYPES = frozenset(msgdefs.BUNDLED_TYPES)

#: Python value of a missing base field, per ROS primitive type.
_ZERO: dict[str, Any] = {"bool": False, "string": ""}
_FLOATS = frozenset(("float32", "float64"))


def _base(typ: str, value: Any) -> Any:
    if value is None:
        return _ZERO.get(typ, 0.0 if typ in _FLOATS else 0)
    if typ == "string":
        return str(value)
    if typ == "bool":
        return bool(value)
    if typ in _FLOATS:
        return float(value)
    if isinstance(value, (bytes, bytearray)):
        return value[0] if value else 0
    return int(value)


def _field(store: Any, node: int, desc: Any, value: Any) -> Any:
    if node == Nodetype.BASE:
        return _base(desc[0], value)
    if node == Nodetype.NAME:
        return to_message(store, desc, {} if value is None else value)
    (sub_node, sub_desc), count = desc
    items = [] if value is None else value
    if sub_node == Nodetype.BASE and sub_desc[0] != "string":
        typ = sub_desc[0]
        dtype = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8}.get(typ) or np.dtype(typ)
        raw = isinstance(items, (bytes, bytearray))
        arr = np.frombuffer(bytes(items), dtype=np.uint8) if raw else np.asarray(items)
        if node == Nodetype.ARRAY and arr.size == 0:
            arr = np.zeros(count)
        return np.ascontiguousarray(arr, dtype=dtype).reshape(-1)
    out = [_field(store, sub_node, sub_desc, item) for item in items]
    if node == Nodetype.ARRAY and not out:
        out = [_field(store, sub_node, sub_desc, None) for _ in range(count)]
    return out


def to_message(store: Any, msgtype: str, msg: Any) -> Any:
    """rosbags message object of ``msgtype`` from a mapping or attribute object (missing fields: zero)."""
    _, fields = store.fielddefs[msgtype]
    values = {name: _field(store, node, desc, _get(msg, name)) for name, (node, desc) in fields}
    return store.types[msgtype](**values)


def to_dict(store: Any, msgtype: str, obj: Any) -> dict[str, Any]:
    """Nested dicts (arrays as lists) of a rosbags message object of ``msgtype``."""
    _, fields = store.fielddefs[msgtype]
    out: dict[str, Any] = {}
    for name, (node, desc) in fields:
        value = getattr(obj, name)
        if node == Nodetype.NAME:
            out[name] = to_dict(store, desc, value)
        elif node == Nodetype.BASE:
            out[name] = value
        elif isinstance(value, np.ndarray):
            out[name] = value.tolist()
        elif desc[0][0] == Nodetype.NAME:
            out[name] = [to_dict(store, desc[0][1], v) for v in value]
        else:
            out[name] = list(value)
    return out


def encode_with(store: Any, msgtype: str, msg: Any) -> bytes:
    """CDR bytes of ``msg`` of ``msgtype`` by rosbags ``store`` (``msg``: mapping or attribute object)."""
    try:
        return bytes(store.serialize_cdr(to_message(store, msgtype, msg), msgtype))
    except Exception as exc:  # rosbags and numpy raise several types on a value that does not fit
        raise BagError(f"cannot encode {msgtype} message: {_one_line(exc)}") from None


def decode_with(store: Any, msgtype: str, data: bytes | memoryview) -> Any:
    """rosbags message object of ``msgtype`` from little-endian CDR ``data``; BagError when it is not one.

    Bytes after the message are allowed: rclpy's serialized buffers and DDS samples carry up to a
    few words of padding there, which ``Typestore.deserialize_cdr`` refuses beyond three bytes.
    """
    if len(data) < 4 or data[1] != 1:
        raise BagError("not a little-endian CDR message (bad encapsulation header)")
    try:
        msgdef = store.get_msgdef(msgtype)
        message, _ = msgdef.deserialize_cdr_le(bytes(data)[4:], 0, msgdef.cls, store)
    except Exception as exc:  # struct.error, UnicodeDecodeError, ValueError ... on a cut or bad message
        raise BagError(f"truncated or corrupt {msgtype} message ({len(data)} bytes): {_one_line(exc)}") from None
    return message


def store_from_definition(msgtype: str, text: str, where: str) -> Any:
    """A rosbags type store holding ``msgtype`` as the ``ros2msg`` definition ``text`` gives it."""
    store = get_typestore(Stores.EMPTY)
    try:
        store.register(get_types_from_msg(text, msgtype))
        store.fielddefs[msgtype]
    except Exception as exc:  # the parser raises several types on a bad definition
        raise BagError(f"{where}: cannot parse the definition of {msgtype}: {_one_line(exc)}") from None
    return store


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:200] or type(exc).__name__


def _fast(msgtype: str) -> None:
    if msgtype not in FAST_TYPES:
        raise BagError(f"no CDR codec for {msgtype!r} (have: {', '.join(sorted(FAST_TYPES))})")


def encode(msgtype: str, msg: Any) -> bytes:
    """CDR bytes of ``msg`` (mapping or attribute object with ROS field names) of type ``msgtype``."""
    _fast(msgtype)
    return encode_with(msgdefs.typestore(), msgtype, msg)


def layout(msgtype: str, msg: Any) -> tuple[bytes, dict[str, tuple[int, str, int]], list[tuple[int, int]]]:
    """Template bytes of ``msg`` plus its value slots ``{name: (offset, dtype, count)}`` and structure ranges."""
    try:
        enc = _ENCODERS[msgtype]
    except KeyError:
        raise BagError(f"no row layout for {msgtype!r} (have: {', '.join(sorted(_ENCODERS))})") from None
    b = _Builder(record=True)
    enc(b, msg)
    assert b.slots is not None and b.fixed is not None
    return bytes(b.buf), b.slots, b.fixed


def decode(msgtype: str, data: bytes | memoryview) -> dict[str, Any]:
    """Decode CDR ``data`` of ``msgtype`` into nested dicts; raises BagError on a short or bad message."""
    _fast(msgtype)
    store = msgdefs.typestore()
    return to_dict(store, msgtype, decode_with(store, msgtype, data))


# ---------------------------------------------------------------- whole trajectories at once


def split_stamps(stamp_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integer ns times -> (sec int32, nanosec uint32) arrays as in ``builtin_interfaces/Time``."""
    ns = np.asarray(stamp_ns, dtype=np.int64)
    sec, nanosec = np.divmod(ns, 1_000_000_000)
    if sec.size and (sec.min() < -(2**31) or sec.max() >= 2**31):
        raise BagError("a time stamp is outside the int32 seconds range of builtin_interfaces/Time")
    return sec.astype(np.int32), nanosec.astype(np.uint32)


def _fill(rows: np.ndarray, slot: tuple[int, str, int], values: np.ndarray) -> None:
    off, dtype, count = slot
    size = np.dtype(dtype).itemsize
    view = rows[:, off : off + size * count].view(dtype)
    view[...] = np.asarray(values, dtype=dtype).reshape(view.shape)


def _rows(msgtype: str, template_msg: Any, columns: dict[str, np.ndarray], n: int) -> np.ndarray:
    template, slots, _ = layout(msgtype, template_msg)
    rows = np.empty((n, len(template)), dtype=np.uint8)
    rows[:] = np.frombuffer(template, dtype=np.uint8)
    for name, values in columns.items():
        _fill(rows, slots[name], values)
    return rows


def _stamp_columns(stamp_ns: np.ndarray, slot: str) -> dict[str, np.ndarray]:
    sec, nanosec = split_stamps(stamp_ns)
    return {slot + ".sec": sec, slot + ".nanosec": nanosec}


def joint_state_rows(
    stamp_ns: np.ndarray,
    names: Sequence[str],
    position: np.ndarray,
    velocity: np.ndarray | None = None,
    effort: np.ndarray | None = None,
    frame_id: str = "",
) -> np.ndarray:
    """``(N, L)`` uint8 rows of ``sensor_msgs/msg/JointState``; value arrays are ``(N, len(names))``."""
    n, k = len(stamp_ns), len(names)
    cols = _stamp_columns(stamp_ns, "header.stamp")
    tmpl: dict[str, Any] = {"header": {"frame_id": frame_id}, "name": list(names)}
    for field, values in (("position", position), ("velocity", velocity), ("effort", effort)):
        if values is None:
            tmpl[field] = []
            continue
        arr = np.asarray(values, dtype=np.float64).reshape(n, -1)
        if arr.shape[1] != k:
            raise BagError(f"joint_states {field} has {arr.shape[1]} columns for {k} joints {list(names)}")
        tmpl[field] = np.zeros(k)
        if k:
            cols[field] = arr
    return _rows("sensor_msgs/msg/JointState", tmpl, cols, n)


def vector3_stamped_rows(stamp_ns: np.ndarray, xyz: np.ndarray, frame_id: str = "") -> np.ndarray:
    """``(N, L)`` uint8 rows of ``geometry_msgs/msg/Vector3Stamped`` from ``(N, 3)`` vectors."""
    cols = _stamp_columns(stamp_ns, "header.stamp")
    cols["vector"] = np.asarray(xyz, dtype=np.float64).reshape(len(stamp_ns), 3)
    return _rows("geometry_msgs/msg/Vector3Stamped", {"header": {"frame_id": frame_id}}, cols, len(stamp_ns))


def wrench_stamped_rows(
    stamp_ns: np.ndarray, force: np.ndarray, torque: np.ndarray | None = None, frame_id: str = ""
) -> np.ndarray:
    """``(N, L)`` uint8 rows of ``geometry_msgs/msg/WrenchStamped`` from ``(N, 3)`` force and torque."""
    n = len(stamp_ns)
    f = np.asarray(force, dtype=np.float64).reshape(n, 3)
    t = np.zeros((n, 3)) if torque is None else np.asarray(torque, dtype=np.float64).reshape(n, 3)
    cols = _stamp_columns(stamp_ns, "header.stamp")
    cols["wrench"] = np.hstack([f, t])
    return _rows("geometry_msgs/msg/WrenchStamped", {"header": {"frame_id": frame_id}}, cols, n)


def twist_stamped_rows(
    stamp_ns: np.ndarray, linear: np.ndarray, angular: np.ndarray | None = None, frame_id: str = ""
) -> np.ndarray:
    """``(N, L)`` uint8 rows of ``geometry_msgs/msg/TwistStamped`` from ``(N, 3)`` linear and angular."""
    n = len(stamp_ns)
    lin = np.asarray(linear, dtype=np.float64).reshape(n, 3)
    ang = np.zeros((n, 3)) if angular is None else np.asarray(angular, dtype=np.float64).reshape(n, 3)
    cols = _stamp_columns(stamp_ns, "header.stamp")
    cols["twist"] = np.hstack([lin, ang])
    return _rows("geometry_msgs/msg/TwistStamped", {"header": {"frame_id": frame_id}}, cols, n)


def decode_rows(msgtype: str, raws: Sequence[bytes]) -> tuple[dict[str, Any], dict[str, np.ndarray]] | None:
    """Vectorised decode of many messages that share one layout (same lengths, names and frame).

    Returns ``(first_message, columns)`` with one ``(N, count)`` array per value slot, or
    None when the messages differ in layout (the caller then decodes them one by one). Padding bytes
    are ignored, since DDS leaves them uninitialised.
    """
    if not raws:
        return None
    size = len(raws[0])
    if any(len(r) != size for r in raws):
        return None
    first = decode(msgtype, raws[0])
    template, slots, fixed = layout(msgtype, first)
    if len(template) > size:
        return None
    rows = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), size)
    if fixed:
        idx = np.concatenate([np.arange(a, b) for a, b in fixed])
        if not (rows[:, idx] == np.frombuffer(template, dtype=np.uint8)[idx]).all():
            return None
    cols: dict[str, np.ndarray] = {}
    for name, (off, dtype, count) in slots.items():
        width = np.dtype(dtype).itemsize * count
        block = np.ascontiguousarray(rows[:, off : off + width]).view(dtype)
        cols[name] = block
    return first, cols
