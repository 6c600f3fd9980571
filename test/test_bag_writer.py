"""BagWriter / write_run_bag produce real rosbag2-compatible MCAP, read back by rosbags and by mcap."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as Rosbag2Reader

from furl_twin.errors import BagError
from furl_twin.io.bag import DEFAULT_QOS_YAML, BagWriter, msgdefs, open_bag, write_run_bag
from furl_twin.io.bag._mcapfile import salvage
from furl_twin.io.bag.yamlout import dump
from paths import ROSBAG2

REF_DIR = ROSBAG2
REF_MCAP = REF_DIR / "topics_and_services" / "topics_and_services.mcap"


def run_arrays(n=400, dt=0.02, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    return dict(
        t_s=t,
        wind_xy=rng.normal(8, 1, (n, 2)),
        yaw=rng.normal(size=n),
        furl=rng.normal(size=n),
        yaw_rate=rng.normal(size=n),
        furl_rate=rng.normal(size=n),
        yaw_effort=rng.normal(size=n),
        furl_effort=rng.normal(size=n),
        thrust_xyz=rng.normal(size=(n, 3)),
        rotor_angle=rng.normal(size=n),
        rotor_speed=rng.normal(size=n),
    )


START = 1_700_000_000_123_456_789


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory):
    a = run_arrays()
    path = tmp_path_factory.mktemp("run") / "run.mcap"
    write_run_bag(path, **a, start_time_ns=START, chunk_size=4096)
    return path, a


def _expected_stamps(a):
    return START + np.rint(a["t_s"] * 1e9).astype(np.int64)


def test_rosbags_reads_every_message(run_bag):
    path, a = run_bag
    stamps = _expected_stamps(a)
    with AnyReader([path]) as r:
        assert {t: i.msgtype for t, i in r.topics.items()} == {
            "/joint_states": "sensor_msgs/msg/JointState",
            "/wind": "geometry_msgs/msg/Vector3Stamped",
            "/rotor/thrust": "geometry_msgs/msg/WrenchStamped",
        }
        got = {"/joint_states": [], "/wind": [], "/rotor/thrust": []}
        for conn, ts, raw in r.messages():
            got[conn.topic].append((ts, r.deserialize(raw, conn.msgtype)))
    for topic, msgs in got.items():
        assert [ts for ts, _ in msgs] == stamps.tolist(), topic
        for (ts, m) in msgs:
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == ts
    for i, (_, m) in enumerate(got["/joint_states"]):
        assert list(m.name) == ["yaw", "furl", "rotor"]
        assert m.header.frame_id == ""
        assert list(m.position) == [a["yaw"][i], a["furl"][i], a["rotor_angle"][i]]
        assert list(m.velocity) == [a["yaw_rate"][i], a["furl_rate"][i], a["rotor_speed"][i]]
        assert m.effort[:2].tolist() == [a["yaw_effort"][i], a["furl_effort"][i]]
        assert np.isnan(m.effort[2])
    for i, (_, m) in enumerate(got["/wind"]):
        assert m.header.frame_id == "world"
        assert (m.vector.x, m.vector.y, m.vector.z) == (a["wind_xy"][i, 0], a["wind_xy"][i, 1], 0.0)
    for i, (_, m) in enumerate(got["/rotor/thrust"]):
        assert m.header.frame_id == "rotor"
        assert [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] == a["thrust_xyz"][i].tolist()
        assert [m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z] == [0.0, 0.0, 0.0]


def test_mcap_reads_every_message(run_bag):
    path, a = run_bag
    stamps = _expected_stamps(a)
    seen = {"/joint_states": 0, "/wind": 0, "/rotor/thrust": 0}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            i = seen[channel.topic]
            assert message.log_time == message.publish_time == stamps[i]
            assert decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec == stamps[i]
            if channel.topic == "/wind":
                assert (decoded.vector.x, decoded.vector.y) == tuple(a["wind_xy"][i])
            elif channel.topic == "/joint_states":
                assert list(decoded.position) == [a["yaw"][i], a["furl"][i], a["rotor_angle"][i]]
            else:
                assert decoded.wrench.force.z == a["thrust_xyz"][i, 2]
            seen[channel.topic] += 1
    assert seen == {k: len(stamps) for k in seen}


def _structure(path):
    with path.open("rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        metas = list(reader.iter_metadata())
    return header, summary, metas


def test_structure_matches_rosbag2(run_bag):
    path, _ = run_bag
    ref_header, ref_summary, ref_metas = _structure(REF_MCAP)
    header, summary, metas = _structure(path)
    assert header.profile == ref_header.profile == "ros2"
    assert {s.encoding for s in summary.schemas.values()} == {s.encoding for s in ref_summary.schemas.values()}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    ref_keys = {frozenset(c.metadata) for c in ref_summary.channels.values()}
    assert {frozenset(c.metadata) for c in summary.channels.values()} == ref_keys
    for c in summary.channels.values():
        schema = summary.schemas[c.schema_id]
        assert schema.data.decode() == msgdefs.schema_text(schema.name)
        assert c.metadata["topic_type_hash"] == msgdefs.type_hash(schema.name)
        profiles = yaml.safe_load(c.metadata["offered_qos_profiles"])
        ref_profile = yaml.safe_load(next(iter(ref_summary.channels.values())).metadata["offered_qos_profiles"])[0]
        assert [set(p) for p in profiles] == [set(ref_profile)]
        assert profiles[0]["reliability"] == "reliable" and profiles[0]["durability"] == "volatile"
    assert {m.name for m in metas} == {m.name for m in ref_metas} == {"rosbag2"}
    assert [set(m.metadata) for m in metas] == [set(ref_metas[-1].metadata)]
    ours = yaml.safe_load(metas[-1].metadata["serialized_metadata"])
    ref = yaml.safe_load(ref_metas[-1].metadata["serialized_metadata"])
    assert set(ours) == set(ref)
    assert ours["version"] == 9 and ours["ros_distro"] == "kilted" and ours["storage_identifier"] == "mcap"
    assert set(ours["topics_with_message_count"][0]) == set(ref["topics_with_message_count"][0])
    assert set(ours["topics_with_message_count"][0]["topic_metadata"]) == set(
        ref["topics_with_message_count"][0]["topic_metadata"]
    )
    assert set(ours["files"][0]) == set(ref["files"][0])
    assert ours["relative_file_paths"] == [path.name]
    assert ours["message_count"] == summary.statistics.message_count == 3 * 400
    assert ours["starting_time"]["nanoseconds_since_epoch"] == START
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in ours["topics_with_message_count"]} == {
        "/joint_states": 400, "/wind": 400, "/rotor/thrust": 400,
    }
    assert summary.statistics.chunk_count > 1
    assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}


def test_uncompressed_and_crcs_valid(tmp_path):
    a = run_arrays(50)
    path = tmp_path / "plain.mcap"
    write_run_bag(path, **a, compression=None)
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert {ci.compression for ci in reader.get_summary().chunk_indexes} == {""}
        assert sum(1 for _ in reader.iter_messages()) == 150
    from mcap.stream_reader import StreamReader

    with path.open("rb") as f:
        records = list(StreamReader(f, validate_crcs=True).records)
    assert type(records[-1]).__name__ == "Footer"


def test_writer_api_raw_and_dict_messages(tmp_path):
    path = tmp_path / "api.mcap"
    with BagWriter(path) as w:
        cid = w.add_topic("/wind", "geometry_msgs/msg/TwistStamped")
        assert w.add_topic("/wind", "geometry_msgs/msg/TwistStamped") == cid
        with pytest.raises(BagError, match="already geometry_msgs/msg/TwistStamped"):
            w.add_topic("/wind", "geometry_msgs/msg/Vector3Stamped")
        with pytest.raises(BagError, match="was not added"):
            w.write_raw("/nope", b"\x00\x01\x00\x00", 0)
        with pytest.raises(BagError, match="starting with '/'"):
            w.add_topic("wind", "geometry_msgs/msg/TwistStamped")
        for i in range(3):
            w.write("/wind", "geometry_msgs/msg/TwistStamped",
                    {"header": {"stamp": {"sec": i, "nanosec": 0}, "frame_id": "world"},
                     "twist": {"linear": {"x": i, "y": -i, "z": 0}, "angular": {}}}, i * 10**9)
        w.write("/clock", "rosgraph_msgs/msg/Clock", {"clock": {"sec": 5, "nanosec": 6}}, 5_000_000_006, 7)
        w.add_topic("/pair", "my_pkg/msg/Pair", msgdef="float64 a\nint32 b\n", type_hash="")
        w.write("/pair", "my_pkg/msg/Pair", {"a": 1.5, "b": -3}, 10)
        with pytest.raises(BagError, match="no bundled definition"):
            w.add_topic("/odom", "nav_msgs/msg/Odometry")
    with pytest.raises(BagError, match="already closed"):
        w.write_raw("/wind", b"", 0)
    with open_bag(path) as b:
        t, vx, vy = b.read_wind()
        assert t.tolist() == [0.0, 1.0, 2.0] and vx.tolist() == [0, 1, 2] and vy.tolist() == [0, -1, -2]
        assert list(b.messages("/clock")) == [(5_000_000_006, {"clock": {"sec": 5, "nanosec": 6}})]
        [(_, pair)] = list(b.messages("/pair"))
        assert (pair.a, pair.b) == (1.5, -3)
    with path.open("rb") as f:
        msgs = {ch.topic: m for _, ch, m in make_reader(f).iter_messages()}
    assert msgs["/clock"].publish_time == 7 and msgs["/clock"].log_time == 5_000_000_006


def test_passed_qos_is_kept_in_rosbag2_form(tmp_path):
    legacy = (REF_DIR / "talker" / "metadata.yaml").read_text()
    text = yaml.safe_load(legacy)["rosbag2_bagfile_information"]["topics_with_message_count"][1]["topic_metadata"][
        "offered_qos_profiles"
    ]
    path = tmp_path / "qos.mcap"
    with BagWriter(path) as w:
        w.add_topic("/rosout", "rcl_interfaces/msg/Log", text)
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock", [{
            "history": "keep_last", "depth": 1, "reliability": "best_effort", "durability": "volatile",
            "deadline": {"sec": 0, "nsec": 0}, "lifespan": {"sec": 0, "nsec": 0}, "liveliness": "automatic",
            "liveliness_lease_duration": {"sec": 0, "nsec": 0}, "avoid_ros_namespace_conventions": False}])
        with pytest.raises(BagError, match="reliability 'sometimes' is unknown"):
            w.add_topic("/x", "std_msgs/msg/String", DEFAULT_QOS_YAML.replace("reliable", "sometimes"))
        with pytest.raises(BagError, match="QoS profile lacks depth"):
            w.add_topic("/x", "std_msgs/msg/String", "- history: keep_last\n  reliability: reliable\n")
    with path.open("rb") as f:
        chans = {c.topic: c for c in make_reader(f).get_summary().channels.values()}
    rosout = yaml.safe_load(chans["/rosout"].metadata["offered_qos_profiles"])[0]
    assert (rosout["history"], rosout["durability"], rosout["lifespan"]) == ("unknown", "transient_local", {"sec": 10, "nsec": 0})
    clock = yaml.safe_load(chans["/clock"].metadata["offered_qos_profiles"])[0]
    assert (clock["history"], clock["depth"], clock["reliability"]) == ("keep_last", 1, "best_effort")


def test_never_overwrites(tmp_path):
    f = tmp_path / "x.mcap"
    f.write_bytes(b"precious")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(f)
    with pytest.raises(BagError, match="already exists"):
        write_run_bag(f, **run_arrays(5))
    assert f.read_bytes() == b"precious"
    d = tmp_path / "dir_bag"
    d.mkdir()
    with pytest.raises(BagError, match="already exists"):
        BagWriter(d)
    assert list(d.iterdir()) == []
    with pytest.raises(BagError, match="does not exist"):
        BagWriter(tmp_path / "missing" / "y.mcap")


def test_bad_arguments(tmp_path):
    with pytest.raises(BagError, match="splitting writes a bag directory"):
        BagWriter(tmp_path / "s.mcap", split_duration_s=1)
    with pytest.raises(BagError, match="compression"):
        BagWriter(tmp_path / "c.mcap", compression="lz5")
    with pytest.raises(BagError, match="chunk_size must be a positive integer"):
        BagWriter(tmp_path / "k.mcap", chunk_size=0)
    with pytest.raises(BagError, match="flush_period_s"):
        BagWriter(tmp_path / "k.mcap", flush_period_s=-1)
    a = run_arrays(5)
    with pytest.raises(BagError, match="wind_xy must have shape"):
        write_run_bag(tmp_path / "w.mcap", **{**a, "wind_xy": np.zeros((5, 4))})
    with pytest.raises(BagError, match="yaw must be of length 5"):
        write_run_bag(tmp_path / "w.mcap", **{**a, "yaw": np.zeros(4)})
    with pytest.raises(BagError, match="must not decrease"):
        write_run_bag(tmp_path / "w.mcap", **{**a, "t_s": a["t_s"][::-1]})
    with pytest.raises(BagError, match="finite"):
        write_run_bag(tmp_path / "w2.mcap", **{**a, "t_s": np.full(5, np.nan)})
    with BagWriter(tmp_path / "neg.mcap") as w:
        w.add_topic("/s", "std_msgs/msg/String")
        with pytest.raises(BagError, match="negative"):
            w.write("/s", "std_msgs/msg/String", {"data": "x"}, -1)


def test_flush_puts_the_chunk_on_disk(tmp_path):
    path = tmp_path / "f.mcap"
    w = BagWriter(path, flush_period_s=None)
    w.add_topic("/s", "std_msgs/msg/String")
    for i in range(5):
        w.write("/s", "std_msgs/msg/String", {"data": str(i)}, i)
    assert salvage(path).messages == []
    w.flush()
    assert [m[4][8:9] for m in salvage(path).messages] == [b"0", b"1", b"2", b"3", b"4"]
    w.close()
    assert salvage(path).complete


def test_writer_flushes_on_its_own_from_write_calls(tmp_path):
    path = tmp_path / "auto.mcap"
    w = BagWriter(path, flush_period_s=0.05)
    w.add_topic("/s", "std_msgs/msg/String")
    w.write("/s", "std_msgs/msg/String", {"data": "a"}, 1)
    assert len(salvage(path).messages) == 0
    time.sleep(0.1)
    w.write("/s", "std_msgs/msg/String", {"data": "b"}, 2)
    assert len(salvage(path).messages) == 2
    w.close()


def test_split_by_duration_reads_back_as_one(tmp_path):
    a = run_arrays(3000, dt=0.02)
    bag = tmp_path / "split"
    write_run_bag(bag, **a, start_time_ns=START, split_duration_s=10.0, chunk_size=20000)
    files = sorted(p.name for p in bag.glob("*.mcap"))
    assert files == [f"split_{i}.mcap" for i in range(6)]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    talker = yaml.safe_load((REF_DIR / "talker" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert set(talker) <= set(meta)
    assert meta["version"] == 9 and meta["relative_file_paths"] == [f"split_{i}.mcap" for i in range(6)]
    assert [f["message_count"] for f in meta["files"]] == [1500] * 6
    assert meta["message_count"] == 9000
    assert all(f["duration"]["nanoseconds"] < 10 * 10**9 for f in meta["files"])
    with AnyReader([bag]) as r:
        times = [ts for _, ts, _ in r.messages()]
        assert r.message_count == 9000
    expect = np.repeat(_expected_stamps(a), 3)
    assert times == expect.tolist()
    with open_bag(bag) as b:
        t, pos, _, _ = b.read_joint_states(joints=("furl", "yaw"))
        assert np.array_equal(pos, np.column_stack([a["furl"], a["yaw"]]))
        assert len(b.files) == 6
    with open_bag(sorted(bag.glob("*.mcap"))) as b:
        t2, vx, vy = b.read_wind()
        assert np.array_equal(t2, t) and np.array_equal(vx, a["wind_xy"][:, 0])


def test_split_by_size(tmp_path):
    bag = tmp_path / "sized"
    limit = 40_000
    with BagWriter(bag, split_size_bytes=limit, chunk_size=8000, compression=None) as w:
        w.add_topic("/s", "std_msgs/msg/String")
        for i in range(2000):
            w.write("/s", "std_msgs/msg/String", {"data": f"message {i:05d}" * 3}, i * 1000)
    files = sorted(bag.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert len(files) > 3
    assert all(limit * 0.8 < p.stat().st_size <= limit for p in files[:-1])
    with open_bag(bag) as b:
        got = [m["data"] for _, m in b.messages("/s")]
    assert got == [f"message {i:05d}" * 3 for i in range(2000)]
    with AnyReader([bag]) as r:
        assert r.message_count == 2000


def test_directory_bag_without_split(tmp_path):
    bag = tmp_path / "plain_dir"
    write_run_bag(bag, **run_arrays(20))
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "plain_dir_0.mcap"]
    with AnyReader([bag]) as r:
        assert r.message_count == 60


_YAML_SCALARS = (
    st.none() | st.booleans() | st.integers(-(2**63), 2**64) | st.floats(allow_nan=False)
    | st.text(max_size=12) | st.sampled_from([".5", "yes", "no", "~", "null", ".inf", "-.nan", "1e3", "0x1f", "", " a", "a: b", "- x", "#c"])
)
_YAML_VALUES = st.recursive(
    _YAML_SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=4),
    max_leaves=20,
)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.text(min_size=1, max_size=8), _YAML_VALUES, max_size=5))
def test_metadata_yaml_reads_back_equal(value):
    """What the emitter writes, yaml.safe_load gives back: strings that look like numbers stay strings."""
    assert yaml.safe_load(dump(value) + "\n") == value


def test_metadata_yaml_non_finite_floats_stay_floats():
    back = yaml.safe_load(dump({"a": float("inf"), "b": -float("inf"), "c": float("nan"), "d": 0.5}))
    assert back["a"] == float("inf") and back["b"] == -float("inf") and back["c"] != back["c"] and back["d"] == 0.5


def test_metadata_yaml_as_rosbag2_writes_it(tmp_path):
    """Field order and types as rosbag2's own metadata; rosbags opens the directory and reads it back."""
    bag = tmp_path / "odd"
    custom = {"note": ".5", "flag": "yes", "limit": "inf", "empty": ""}
    write_run_bag(bag, **run_arrays(20), custom_data=custom)
    text = (bag / "metadata.yaml").read_text(encoding="utf-8")
    ours = yaml.safe_load(text)["rosbag2_bagfile_information"]
    for ref_text, in_order in _reference_metadata_texts():
        ref = yaml.safe_load(ref_text)
        ref = ref.get("rosbag2_bagfile_information", ref)
        common = [k for k in ref if k in ours]
        if in_order:
            assert common == [k for k in ours if k in ref]
        for key in common:
            if ref[key] is not None:
                assert type(ours[key]) is type(ref[key]), key
    assert ours["custom_data"] == custom
    entry = ours["topics_with_message_count"][0]
    assert list(entry) == ["topic_metadata", "message_count"]
    assert list(entry["topic_metadata"]) == ["name", "type", "serialization_format", "offered_qos_profiles",
                                             "type_description_hash"]
    assert isinstance(entry["topic_metadata"]["offered_qos_profiles"][0]["depth"], int)
    with Rosbag2Reader(bag) as r:
        assert r.message_count == 60 and r.ros_distro == "kilted"
        assert {c.topic: c.msgtype for c in r.connections} == {
            "/joint_states": "sensor_msgs/msg/JointState", "/wind": "geometry_msgs/msg/Vector3Stamped",
            "/rotor/thrust": "geometry_msgs/msg/WrenchStamped"}
        assert {c.topic: c.msgcount for c in r.connections} == {"/joint_states": 20, "/wind": 20, "/rotor/thrust": 20}


def _reference_metadata_texts():
    """rosbag2's metadata texts: the talker's (an old Python-era file, keys sorted) and the C++ recorder's."""
    texts = [((REF_DIR / "talker" / "metadata.yaml").read_text(encoding="utf-8"), False)]
    with open(REF_MCAP, "rb") as f:
        texts += [(m.metadata["serialized_metadata"], True) for m in make_reader(f).iter_metadata()]
    return texts
