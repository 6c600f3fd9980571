"""The CDR codec (rosbags for single messages, the row packer for trajectories) against rclpy and rosbags."""

from __future__ import annotations

import array
import importlib
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from furl_twin.errors import BagError
from furl_twin.io.bag import cdr


def _ros_class(name: str):
    parts = name.split("/")
    pkg, typ = parts[0], parts[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), typ)


def to_dict(msg):
    """An rclpy message as the nested dicts the codec uses."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {k: to_dict(getattr(msg, k)) for k in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)) and len(msg) == 1:
        return msg[0]
    if isinstance(msg, (list, tuple, array.array, np.ndarray)):
        return [to_dict(x) for x in msg]
    if isinstance(msg, np.generic):
        return msg.item()
    return msg


def from_dict(cls, data):
    """Build an rclpy message of class ``cls`` from nested dicts."""
    msg = cls()
    for field, kind in cls.get_fields_and_field_types().items():
        value = data[field]
        current = getattr(msg, field)
        if hasattr(current, "get_fields_and_field_types"):
            setattr(msg, field, from_dict(type(current), value))
        elif kind.startswith("sequence<") and "/" in kind:
            sub = _ros_class(kind[len("sequence<") : -1])
            setattr(msg, field, [from_dict(sub, v) for v in value])
        elif kind == "octet":
            setattr(msg, field, bytes([value]))
        else:
            setattr(msg, field, value)
    return msg


def header(sec=0, nanosec=0, frame=""):
    return {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame}


def xyz(x, y, z):
    return {"x": float(x), "y": float(y), "z": float(z)}


SAMPLES = {
    "sensor_msgs/msg/JointState": [
        {"header": header(), "name": [], "position": [], "velocity": [], "effort": []},
        {"header": header(5, 7, "b"), "name": ["yaw"], "position": [], "velocity": [1.5], "effort": []},
        {
            "header": header(-3, 999_999_999, "nacelle"),
            "name": ["yaw", "furl", "rotor"],
            "position": [0.1, -0.2, 1e300],
            "velocity": [],
            "effort": [1.0, 2.0, -3.5],
        },
        {"header": header(1, 2, "ü"), "name": ["a", "bb", "ccc", "dddd", "é"], "position": [1, 2, 3, 4, 5],
         "velocity": [0, 0, 0, 0, 0], "effort": [9, 8, 7, 6, 5]},
    ],
    "geometry_msgs/msg/Vector3Stamped": [
        {"header": header(1, 0, frame), "vector": xyz(1.25, -2.5, 0)} for frame in ("", "w", "world", "abcdefgh")
    ],
    "geometry_msgs/msg/WrenchStamped": [
        {"header": header(2, 3, "rotor"), "wrench": {"force": xyz(1, 2, 3), "torque": xyz(-4, 5, -6)}},
        {"header": header(0, 0, "xyz"), "wrench": {"force": xyz(0, 0, 0), "torque": xyz(0, 0, 1)}},
    ],
    "geometry_msgs/msg/TwistStamped": [
        {"header": header(9, 1, "world"), "twist": {"linear": xyz(7, 8, 0), "angular": xyz(0, 0, 0.5)}},
    ],
    "rosgraph_msgs/msg/Clock": [{"clock": {"sec": 12, "nanosec": 345}}, {"clock": {"sec": -1, "nanosec": 0}}],
    "std_msgs/msg/String": [{"data": ""}, {"data": "x"}, {"data": "Hallo Wind ✓"}],
    "diagnostic_msgs/msg/DiagnosticArray": [
        {"header": header(4, 4, ""), "status": []},
        {
            "header": header(4, 5, "sim"),
            "status": [
                {"level": 0, "name": "a", "message": "ok", "hardware_id": "", "values": []},
                {"level": 2, "name": "twin", "message": "stalled", "hardware_id": "hw1",
                 "values": [{"key": "rtf", "value": "0.5"}, {"key": "k", "value": ""}]},
            ],
        },
    ],
    "rcl_interfaces/msg/Log": [
        {"stamp": {"sec": 1, "nanosec": 2}, "level": 20, "name": "n", "msg": "hello", "file": "f.py",
         "function": "fn", "line": 42},
    ],
}
CASES = [(t, i) for t, msgs in SAMPLES.items() for i in range(len(msgs))]


def _canon(x):
    if isinstance(x, dict):
        return {k: _canon(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_canon(v) for v in x]
    if isinstance(x, float) and x.is_integer() and abs(x) < 2**53:
        return float(x)
    return x


def _same(a, b):
    assert _canon(a) == _canon(b)


@pytest.mark.parametrize(("msgtype", "i"), CASES)
def test_ours_read_by_rclpy(msgtype, i):
    msg = SAMPLES[msgtype][i]
    _same(to_dict(deserialize_message(cdr.encode(msgtype, msg), _ros_class(msgtype))), msg)


@pytest.mark.parametrize(("msgtype", "i"), CASES)
def test_rclpy_read_by_ours(msgtype, i):
    msg = SAMPLES[msgtype][i]
    data = serialize_message(from_dict(_ros_class(msgtype), msg))
    _same(cdr.decode(msgtype, data), msg)


_text = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=9)
_float = st.floats(allow_nan=False, width=64)


@st.composite
def joint_states(draw):
    names = draw(st.lists(_text, max_size=5))
    k = len(names)

    def arr():
        return draw(st.one_of(st.just([]), st.lists(_float, min_size=k, max_size=k)))

    return {
        "header": header(draw(st.integers(-(2**31), 2**31 - 1)), draw(st.integers(0, 999_999_999)), draw(_text)),
        "name": names,
        "position": arr(),
        "velocity": arr(),
        "effort": arr(),
    }


@settings(max_examples=60, deadline=None)
@given(joint_states())
def test_joint_state_round_trips_with_rclpy(msg):
    cls = _ros_class("sensor_msgs/msg/JointState")
    _same(to_dict(deserialize_message(cdr.encode("sensor_msgs/msg/JointState", msg), cls)), msg)
    _same(cdr.decode("sensor_msgs/msg/JointState", serialize_message(from_dict(cls, msg))), msg)


def test_stamp_of_keeps_nanosec_positive():
    assert cdr.stamp_of(-1) == {"sec": -1, "nanosec": 999_999_999}
    assert cdr.stamp_of(3_000_000_007) == {"sec": 3, "nanosec": 7}


def test_joint_state_rows_equal_scalar_encoding():
    n = 7
    rng = np.random.default_rng(1)
    stamps = rng.integers(-(10**12), 10**12, n)
    pos, vel, eff = rng.normal(size=(3, n, 3))
    rows = cdr.joint_state_rows(stamps, ["yaw", "furl", "rotor"], pos, vel, eff, frame_id="base")
    cls = _ros_class("sensor_msgs/msg/JointState")
    for i in range(n):
        msg = {"header": {**cdr.header_of(int(stamps[i]), "base")}, "name": ["yaw", "furl", "rotor"],
               "position": pos[i].tolist(), "velocity": vel[i].tolist(), "effort": eff[i].tolist()}
        assert rows[i].tobytes() == cdr.encode("sensor_msgs/msg/JointState", msg)
        _same(to_dict(deserialize_message(rows[i].tobytes(), cls)), msg)


@pytest.mark.parametrize(
    ("maker", "msgtype", "key"),
    [
        (lambda s, v: cdr.vector3_stamped_rows(s, v[:, :3], "world"), "geometry_msgs/msg/Vector3Stamped", "vector"),
        (lambda s, v: cdr.wrench_stamped_rows(s, v[:, :3], v[:, 3:], "rotor"), "geometry_msgs/msg/WrenchStamped", "wrench"),
        (lambda s, v: cdr.twist_stamped_rows(s, v[:, :3], v[:, 3:], "world"), "geometry_msgs/msg/TwistStamped", "twist"),
    ],
)
def test_vector_rows_read_by_rclpy(maker, msgtype, key):
    rng = np.random.default_rng(2)
    stamps = np.arange(5, dtype=np.int64) * 1_250_000_000
    values = rng.normal(size=(5, 6))
    rows = maker(stamps, values)
    cls = _ros_class(msgtype)
    for i in range(5):
        back = to_dict(deserialize_message(rows[i].tobytes(), cls))
        assert back["header"]["stamp"] == cdr.stamp_of(int(stamps[i]))
        got = back[key]
        flat = [got["x"], got["y"], got["z"]] if "x" in got else [got[a][c] for a in got for c in "xyz"]
        assert flat == pytest.approx(values[i, : len(flat)], abs=0)


def test_decode_rows_ignores_dds_padding_garbage():
    """rclpy leaves padding bytes uninitialised; the vectorised decoder must not depend on them."""
    cls = _ros_class("sensor_msgs/msg/JointState")
    raws, expect = [], []
    for i in range(50):
        m = {"header": header(i, 10 * i, ""), "name": ["yaw", "furl"], "position": [i * 0.5, -i],
             "velocity": [1.0, 2.0], "effort": [i, i + 1]}
        raws.append(serialize_message(from_dict(cls, m)))
        expect.append(m)
    first, cols = cdr.decode_rows("sensor_msgs/msg/JointState", raws)
    assert first["name"] == ["yaw", "furl"]
    assert cols["header.stamp.sec"][:, 0].tolist() == list(range(50))
    assert cols["header.stamp.nanosec"][:, 0].tolist() == [10 * i for i in range(50)]
    assert np.array_equal(cols["position"], np.array([m["position"] for m in expect]))
    assert np.array_equal(cols["effort"], np.array([m["effort"] for m in expect], dtype=float))


def test_decode_rows_refuses_mixed_layouts():
    a = cdr.encode("sensor_msgs/msg/JointState", {"header": header(), "name": ["yaw", "furl"], "position": [1, 2]})
    b = cdr.encode("sensor_msgs/msg/JointState", {"header": header(), "name": ["furl", "yaw"], "position": [1, 2]})
    c = cdr.encode("sensor_msgs/msg/JointState", {"header": header(), "name": ["yaw"], "position": [1]})
    assert cdr.decode_rows("sensor_msgs/msg/JointState", [a, b]) is None
    assert cdr.decode_rows("sensor_msgs/msg/JointState", [a, c]) is None
    assert cdr.decode_rows("sensor_msgs/msg/JointState", [a, a]) is not None


def test_bad_input_is_a_bag_error():
    with pytest.raises(BagError, match="truncated or corrupt"):
        cdr.decode("sensor_msgs/msg/JointState", cdr.encode("sensor_msgs/msg/JointState", SAMPLES["sensor_msgs/msg/JointState"][2])[:30])
    with pytest.raises(BagError, match="encapsulation"):
        cdr.decode("std_msgs/msg/String", b"\x00\x00\x00\x00\x01\x00\x00\x00\x00")
    with pytest.raises(BagError, match="no CDR codec"):
        cdr.encode("nav_msgs/msg/Odometry", {})
    with pytest.raises(BagError, match="columns"):
        cdr.joint_state_rows(np.zeros(2, dtype=np.int64), ["yaw"], np.zeros((2, 2)))
    with pytest.raises(BagError, match="int32"):
        cdr.split_stamps(np.array([2**62]))
    assert math.isnan(cdr.decode("sensor_msgs/msg/JointState", cdr.encode(
        "sensor_msgs/msg/JointState", {"header": header(), "name": ["a"], "position": [float("nan")]}))["position"][0])


@pytest.mark.parametrize(("msgtype", "i"), CASES)
def test_rclpy_message_objects_encode_directly(msgtype, i):
    """write() may be handed the rclpy message itself (attributes instead of mapping keys)."""
    msg = SAMPLES[msgtype][i]
    obj = from_dict(_ros_class(msgtype), msg)
    assert cdr.decode(msgtype, cdr.encode(msgtype, obj)) == cdr.decode(msgtype, cdr.encode(msgtype, msg))


_STAMPS = st.integers(-(2**31) * 10**9, (2**31 - 1) * 10**9)
_F64 = st.floats(allow_nan=True, allow_infinity=True, width=64)
_FRAME = st.text(max_size=9)


def _rosbags_bytes(msgtype, msg):
    """rosbags' own serialization of a message given as the codec's dicts."""
    from furl_twin.io.bag import msgdefs

    store = msgdefs.typestore()
    return bytes(store.serialize_cdr(cdr.to_message(store, msgtype, msg), msgtype))


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 4).flatmap(lambda k: st.tuples(
        st.lists(st.text(max_size=6), min_size=k, max_size=k),
        st.lists(st.tuples(_STAMPS, st.lists(_F64, min_size=3 * k, max_size=3 * k)), min_size=1, max_size=40),
        st.sampled_from([(1, 1, 1), (1, 0, 1), (0, 0, 0), (1, 1, 0)]),
    )),
    _FRAME,
)
def test_joint_state_rows_equal_rosbags_bytes(case, frame):
    """The row packer writes, message for message, exactly rosbags' bytes (any joints, values, stamps)."""
    names, msgs, present = case
    k, n = len(names), len(msgs)
    stamps = np.array([m[0] for m in msgs], dtype=np.int64)
    vals = np.array([m[1] for m in msgs], dtype=np.float64).reshape(n, 3, k)
    fields = [vals[:, j] if present[j] else None for j in range(3)]
    rows = cdr.joint_state_rows(stamps, names, *fields, frame_id=frame)
    for i in range(n):
        msg = {"header": cdr.header_of(int(stamps[i]), frame), "name": names,
               **{f: (vals[i, j] if present[j] else []) for j, f in enumerate(("position", "velocity", "effort"))}}
        assert rows[i].tobytes() == _rosbags_bytes("sensor_msgs/msg/JointState", msg)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_STAMPS, st.lists(_F64, min_size=6, max_size=6)), min_size=1, max_size=40), _FRAME)
def test_vector_rows_equal_rosbags_bytes(msgs, frame):
    stamps = np.array([m[0] for m in msgs], dtype=np.int64)
    v = np.array([m[1] for m in msgs], dtype=np.float64).reshape(len(msgs), 6)
    xyz = lambda a: {"x": a[0], "y": a[1], "z": a[2]}  # noqa: E731
    made = [
        (cdr.vector3_stamped_rows(stamps, v[:, :3], frame), "geometry_msgs/msg/Vector3Stamped",
         lambda r: {"vector": xyz(r[:3])}),
        (cdr.wrench_stamped_rows(stamps, v[:, :3], v[:, 3:], frame), "geometry_msgs/msg/WrenchStamped",
         lambda r: {"wrench": {"force": xyz(r[:3]), "torque": xyz(r[3:])}}),
        (cdr.twist_stamped_rows(stamps, v[:, :3], v[:, 3:], frame), "geometry_msgs/msg/TwistStamped",
         lambda r: {"twist": {"linear": xyz(r[:3]), "angular": xyz(r[3:])}}),
    ]
    for rows, msgtype, body in made:
        for i in range(len(msgs)):
            msg = {"header": cdr.header_of(int(stamps[i]), frame), **body(v[i])}
            assert rows[i].tobytes() == _rosbags_bytes(msgtype, msg)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(_STAMPS, st.lists(st.floats(allow_nan=False, width=64), min_size=2, max_size=2)),
                min_size=1, max_size=30))
def test_decode_rows_of_rosbags_bytes(msgs):
    """decode_rows reads rosbags' serialization of many messages back to the values that went in."""
    raws = [_rosbags_bytes("sensor_msgs/msg/JointState", {"header": cdr.header_of(t), "name": ["yaw", "furl"],
                                                          "position": p, "velocity": p, "effort": []})
            for t, p in msgs]
    first, cols = cdr.decode_rows("sensor_msgs/msg/JointState", raws)
    assert first["name"] == ["yaw", "furl"]
    assert np.array_equal(cols["position"], np.array([p for _, p in msgs]))
    sec, nanosec = cdr.split_stamps(np.array([t for t, _ in msgs]))
    assert np.array_equal(cols["header.stamp.sec"][:, 0], sec) and np.array_equal(cols["header.stamp.nanosec"][:, 0], nanosec)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(cdr.FAST_TYPES)), st.binary(max_size=96), st.booleans())
def test_decode_of_any_bytes_is_a_dict_or_a_bag_error(msgtype, data, le_header):
    """rosbags' decoder behind cdr.decode raises only BagError, whatever the bytes."""
    raw = (b"\x00\x01\x00\x00" + data) if le_header else data
    try:
        assert isinstance(cdr.decode(msgtype, raw), dict)
    except BagError as e:
        assert "\n" not in str(e)
