"""Fast pure-Python CDR (XCDR1, little endian, as rmw_fastrtps writes it) for the project's message types.

Messages are plain mappings (or objects with attributes) using the ROS field names, e.g.
``{"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "world"}, "vector": {"x": 1.0, ...}}``;
decoders return the same nesting as dicts (float arrays as lists). Alignment is relative to the end
of the 4-byte encapsulation header; an empty sequence is not aligned for its elements (as Fast-CDR).

Besides the scalar :func:`encode` / :func:`decode`, the ``*_rows`` helpers encode whole trajectories
at once into an ``(N, L)`` uint8 array (one fixed-length message per row) and :func:`decode_rows`
turns a list of same-layout messages back into numpy columns; both rest on the field offsets that
the encoder records while writing a template message.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from furl_twin.errors import BagError

ENCAPSULATION = b"\x00\x01\x00\x00"

_U32 = struct.Struct("<I")
_U8 = struct.Struct("<B")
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

    def u8(self, value: int, slot: str | None = None) -> None:
        self.buf += _U8.pack(int(value))
        if self.slots is not None:
            self._mark(slot, "u1", 1, 1)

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


def _enc_clock(b: _Builder, msg: Any) -> None:
    b.time(_get(msg, "clock", {}) or {}, "clock")


def _enc_string(b: _Builder, msg: Any) -> None:
    b.string(str(_get(msg, "data", "") or ""))


def _enc_diagnostic_array(b: _Builder, msg: Any) -> None:
    _header(b, msg)
    status = list(_get(msg, "status", ()) or ())
    b.u32(len(status))
    for s in status:
        level = _get(s, "level", 0)
        b.u8(level[0] if isinstance(level, (bytes, bytearray)) else int(level))
        b.string(str(_get(s, "name", "") or ""))
        b.string(str(_get(s, "message", "") or ""))
        b.string(str(_get(s, "hardware_id", "") or ""))
        values = list(_get(s, "values", ()) or ())
        b.u32(len(values))
        for kv in values:
            b.string(str(_get(kv, "key", "") or ""))
            b.string(str(_get(kv, "value", "") or ""))


def _enc_log(b: _Builder, msg: Any) -> None:
    b.time(_get(msg, "stamp", {}) or {}, "stamp")
    b.u8(int(_get(msg, "level", 0)))
    for field in ("name", "msg", "file", "function"):
        b.string(str(_get(msg, field, "") or ""))
    b.u32(int(_get(msg, "line", 0)))


_ENCODERS: dict[str, Callable[[_Builder, Any], None]] = {
    "sensor_msgs/msg/JointState": _enc_joint_state,
    "geometry_msgs/msg/Vector3Stamped": _enc_vector3_stamped,
    "geometry_msgs/msg/WrenchStamped": _enc_wrench_stamped,
    "geometry_msgs/msg/TwistStamped": _enc_twist_stamped,
    "rosgraph_msgs/msg/Clock": _enc_clock,
    "std_msgs/msg/String": _enc_string,
    "diagnostic_msgs/msg/DiagnosticArray": _enc_diagnostic_array,
    "rcl_interfaces/msg/Log": _enc_log,
}

FAST_TYPES = frozenset(_ENCODERS)


def encode(msgtype: str, msg: Any) -> bytes:
    """CDR bytes of ``msg`` (mapping or attribute object with ROS field names) of type ``msgtype``."""
    try:
        enc = _ENCODERS[msgtype]
    except KeyError:
        raise BagError(f"no fast CDR encoder for {msgtype!r} (have: {', '.join(sorted(_ENCODERS))})") from None
    b = _Builder()
    try:
        enc(b, msg)
    except (TypeError, ValueError, struct.error) as exc:
        raise BagError(f"cannot encode {msgtype} message: {exc}") from None
    return bytes(b.buf)


def layout(msgtype: str, msg: Any) -> tuple[bytes, dict[str, tuple[int, str, int]], list[tuple[int, int]]]:
    """Template bytes of ``msg`` plus its value slots ``{name: (offset, dtype, count)}`` and structure ranges."""
    b = _Builder(record=True)
    _ENCODERS[msgtype](b, msg)
    assert b.slots is not None and b.fixed is not None
    return bytes(b.buf), b.slots, b.fixed


class _Cursor:
    """Sequential CDR reader over one message."""

    __slots__ = ("data", "pos")

    def __init__(self, data: bytes | memoryview) -> None:
        if len(data) < 4 or data[1] != 1:
            raise BagError("not a little-endian CDR message (bad encapsulation header)")
        self.data = data
        self.pos = 4

    def align(self, n: int) -> None:
        self.pos += (4 - self.pos) % n

    def u8(self) -> int:
        v = self.data[self.pos]
        self.pos += 1
        return v

    def u32(self) -> int:
        self.align(4)
        (v,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return v

    def time(self) -> dict[str, int]:
        self.align(4)
        sec, nanosec = _TIME.unpack_from(self.data, self.pos)
        self.pos += 8
        return {"sec": sec, "nanosec": nanosec}

    def string(self) -> str:
        n = self.u32()
        if n == 0:
            return ""
        s = bytes(self.data[self.pos : self.pos + n - 1]).decode("utf-8", errors="replace")
        self.pos += n
        return s

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def f64s(self) -> list[float]:
        n = self.u32()
        if not n:
            return []
        self.align(8)
        values = list(struct.unpack_from(f"<{n}d", self.data, self.pos))
        self.pos += 8 * n
        return values

    def vec(self, n: int) -> tuple[float, ...]:
        self.align(8)
        values = struct.unpack_from(f"<{n}d", self.data, self.pos)
        self.pos += 8 * n
        return values


def _xyz(v: Sequence[float]) -> dict[str, float]:
    return {"x": v[0], "y": v[1], "z": v[2]}


def _dec_header(c: _Cursor) -> dict[str, Any]:
    return {"stamp": c.time(), "frame_id": c.string()}


def _dec_joint_state(c: _Cursor) -> dict[str, Any]:
    return {
        "header": _dec_header(c),
        "name": c.strings(),
        "position": c.f64s(),
        "velocity": c.f64s(),
        "effort": c.f64s(),
    }


def _dec_vector3_stamped(c: _Cursor) -> dict[str, Any]:
    return {"header": _dec_header(c), "vector": _xyz(c.vec(3))}


def _dec_wrench_stamped(c: _Cursor) -> dict[str, Any]:
    h = _dec_header(c)
    v = c.vec(6)
    return {"header": h, "wrench": {"force": _xyz(v[:3]), "torque": _xyz(v[3:])}}


def _dec_twist_stamped(c: _Cursor) -> dict[str, Any]:
    h = _dec_header(c)
    v = c.vec(6)
    return {"header": h, "twist": {"linear": _xyz(v[:3]), "angular": _xyz(v[3:])}}


def _dec_clock(c: _Cursor) -> dict[str, Any]:
    return {"clock": c.time()}


def _dec_string(c: _Cursor) -> dict[str, Any]:
    return {"data": c.string()}


def _dec_diagnostic_array(c: _Cursor) -> dict[str, Any]:
    h = _dec_header(c)
    status = []
    for _ in range(c.u32()):
        level = c.u8()
        name, message, hardware_id = c.string(), c.string(), c.string()
        values = [{"key": c.string(), "value": c.string()} for _ in range(c.u32())]
        status.append(
            {"level": level, "name": name, "message": message, "hardware_id": hardware_id, "values": values}
        )
    return {"header": h, "status": status}


def _dec_log(c: _Cursor) -> dict[str, Any]:
    out: dict[str, Any] = {"stamp": c.time(), "level": c.u8()}
    for field in ("name", "msg", "file", "function"):
        out[field] = c.string()
    out["line"] = c.u32()
    return out


_DECODERS: dict[str, Callable[[_Cursor], dict[str, Any]]] = {
    "sensor_msgs/msg/JointState": _dec_joint_state,
    "geometry_msgs/msg/Vector3Stamped": _dec_vector3_stamped,
    "geometry_msgs/msg/WrenchStamped": _dec_wrench_stamped,
    "geometry_msgs/msg/TwistStamped": _dec_twist_stamped,
    "rosgraph_msgs/msg/Clock": _dec_clock,
    "std_msgs/msg/String": _dec_string,
    "diagnostic_msgs/msg/DiagnosticArray": _dec_diagnostic_array,
    "rcl_interfaces/msg/Log": _dec_log,
}


def decode(msgtype: str, data: bytes | memoryview) -> dict[str, Any]:
    """Decode CDR ``data`` of ``msgtype`` into nested dicts; raises BagError on a short or bad message."""
    try:
        dec = _DECODERS[msgtype]
    except KeyError:
        raise BagError(f"no fast CDR decoder for {msgtype!r} (have: {', '.join(sorted(_DECODERS))})") from None
    try:
        return dec(_Cursor(data))
    except (struct.error, IndexError) as exc:
        raise BagError(f"truncated or corrupt {msgtype} message ({len(data)} bytes): {exc}") from None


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
