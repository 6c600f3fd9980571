"""open_bag on rosbag2's own bags (all three storage forms), on our bags, and on things that are not bags."""

from __future__ import annotations


import numpy as np
import pytest
from mcap.reader import make_reader
from rclpy.serialization import serialize_message

from furl_twin.errors import BagError, FurlTwinError
from furl_twin.io.bag import BagWriter, open_bag, write_run_bag
from paths import ROSBAG2

REF = ROSBAG2
TS = REF / "topics_and_services"
REF_FORMS = [TS / "topics_and_services.mcap", TS / "topics_and_services.db3", REF / "talker"]
TS_TOPICS = {
    "/add_two_ints/_service_event": "example_interfaces/srv/AddTwoInts_Event",
    "/add_two_ints2/_service_event": "example_interfaces/srv/AddTwoInts_Event",
    "/events/write_split": "rosbag2_interfaces/msg/WriteSplitEvent",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
    "/rosout": "rcl_interfaces/msg/Log",
}


@pytest.mark.parametrize("path", REF_FORMS[:2], ids=["mcap", "db3"])
def test_reference_topics_and_services(path):
    with open_bag(path) as b:
        assert b.topics() == TS_TOPICS
        assert b.message_count("/parameter_events") == 7
        assert b.message_count("/add_two_ints/_service_event") == 6
        events = list(b.messages("/parameter_events"))
        assert len(events) == 7
        assert [t for t, _ in events] == sorted(t for t, _ in events)
        assert events[0][1].node == "/introspection_client"
        assert events[0][1].new_parameters[0].name == "use_sim_time"


def test_reference_talker_directory():
    with open_bag(REF / "talker") as b:
        assert b.topics() == {
            "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
            "/rosout": "rcl_interfaces/msg/Log",
            "/topic": "std_msgs/msg/String",
        }
        assert [m["data"] for _, m in b.messages("/topic")] == [f"Hello, world! {i}" for i in range(10)]
        logs = [m for _, m in b.messages("/rosout")]
        assert len(logs) == 10 and logs[0]["name"] == "minimal_publisher" and logs[0]["level"] == 20
        assert b.files == [REF / "talker" / "talker.mcap"]


@pytest.mark.parametrize("path", REF_FORMS, ids=["mcap", "db3", "dir"])
def test_missing_topic_names_what_the_bag_has(path):
    with open_bag(path) as b:
        with pytest.raises(BagError) as err:
            b.read_wind()
    listing = ", ".join(f"{t} [{m}]" for t, m in b.topics().items())
    assert str(err.value) == f"bag {path} has no topic /wind (topics: {listing})"
    assert "/rosout [rcl_interfaces/msg/Log]" in str(err.value)
    with open_bag(path) as b, pytest.raises(BagError, match="has no topic /joint_states"):
        b.read_joint_states()


def test_wrong_type_and_missing_joint(tmp_path):
    n = 10
    z = np.zeros(n)
    path = tmp_path / "run.mcap"
    write_run_bag(path, np.arange(n) / 10, np.zeros((n, 2)), z, z, z, z, z, z, np.zeros((n, 3)))
    with open_bag(path) as b:
        with pytest.raises(BagError, match=r"topic /wind is geometry_msgs/msg/Vector3Stamped, expected sensor_msgs"):
            b.read_joint_states("/wind")
        with pytest.raises(BagError) as err:
            b.read_joint_states(joints=("yaw", "rotor"))
        assert str(err.value) == f"bag {path} topic /joint_states has no joint rotor (joints: yaw, furl)"
        with pytest.raises(BagError, match="time must be"):
            b.read_wind(time="wall")


def test_twist_wind_and_header_versus_log_time(tmp_path):
    path = tmp_path / "twist.mcap"
    with BagWriter(path) as w:
        for i in range(5):
            stamp = 1_000_000_000 + i * 100_000_000
            w.write("/wind", "geometry_msgs/msg/TwistStamped",
                    {"header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": "world"},
                     "twist": {"linear": {"x": 5.0 + i, "y": -1.0, "z": 9.0}, "angular": {"z": 3.0}}},
                    stamp + 5_000_000)
    with open_bag(path) as b:
        t, vx, vy = b.read_wind()
        tl, _, _ = b.read_wind(time="log")
    assert np.allclose(t, 1.0 + np.arange(5) * 0.1, rtol=0, atol=1e-12)
    assert np.allclose(tl - t, 0.005, rtol=0, atol=1e-9)
    assert vx.tolist() == [5, 6, 7, 8, 9] and vy.tolist() == [-1] * 5


def test_mixed_joint_layouts_and_dds_padding(tmp_path):
    """Messages from rclpy (garbage padding), varying joint order and missing arrays decode correctly."""
    from sensor_msgs.msg import JointState

    def js(names, pos, vel=(), eff=(), sec=0):
        m = JointState()
        m.header.stamp.sec = sec
        m.name, m.position, m.velocity, m.effort = list(names), list(pos), list(vel), list(eff)
        return serialize_message(m)

    uniform = tmp_path / "uniform.mcap"
    with BagWriter(uniform) as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for i in range(20):
            w.write_raw("/joint_states", js(["furl", "yaw"], [i, -i], [1, 2], [3, 4], sec=i), i * 10**9)
    with open_bag(uniform) as b:
        t, p, v, e = b.read_joint_states()
    assert t.tolist() == list(range(20))
    assert np.array_equal(p, np.column_stack([-np.arange(20), np.arange(20)]))
    assert np.array_equal(v, np.tile([2.0, 1.0], (20, 1))) and np.array_equal(e, np.tile([4.0, 3.0], (20, 1)))

    mixed = tmp_path / "mixed.mcap"
    with BagWriter(mixed) as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        w.write_raw("/joint_states", js(["yaw", "furl"], [1, 2], [3, 4], sec=1), 1)
        w.write_raw("/joint_states", js(["furl", "yaw", "rotor"], [5, 6, 7], [], [8, 9, 10], sec=2), 2)
        w.write_raw("/joint_states", js(["rotor"], [11], sec=3), 3)
    with open_bag(mixed) as b:
        t, p, v, e = b.read_joint_states(joints=("yaw", "furl"))
        with pytest.raises(BagError, match="no joint pitch .joints: furl, rotor, yaw."):
            b.read_joint_states(joints=("yaw", "pitch"))
    assert t.tolist() == [1, 2, 3]
    nan = np.nan
    np.testing.assert_array_equal(p, [[1, 2], [6, 5], [nan, nan]])
    np.testing.assert_array_equal(v, [[3, 4], [nan, nan], [nan, nan]])
    np.testing.assert_array_equal(e, [[nan, nan], [9, 8], [nan, nan]])


def test_thrust_and_rotor_joint(tmp_path):
    n = 30
    t = np.arange(n) / 10
    thrust = np.column_stack([np.arange(n), 2 * np.arange(n), -np.arange(n)]).astype(float)
    z = np.zeros(n)
    path = tmp_path / "rotor.mcap"
    write_run_bag(path, t, np.zeros((n, 2)), z, z, z, z, z, z, thrust, rotor_angle=t * 3, rotor_speed=np.full(n, 3.0),
                  start_time_ns=5 * 10**9)
    with open_bag(path) as b:
        tt, force, torque = b.read_thrust()
        tj, p, v, e = b.read_joint_states(joints=("rotor",))
    assert np.array_equal(tt, 5 + t) and np.array_equal(force, thrust) and not torque.any()
    assert np.allclose(p[:, 0], t * 3) and np.all(v == 3.0) and np.all(np.isnan(e))


def test_split_files_given_as_a_list_and_empty_topic(tmp_path):
    files = []
    for k in range(3):
        f = tmp_path / f"part_{k}.mcap"
        with BagWriter(f) as w:
            w.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
            for i in range(4):
                stamp = (k * 4 + i) * 10**8
                w.write("/wind", "geometry_msgs/msg/Vector3Stamped",
                        {"header": {"stamp": {"sec": 0, "nanosec": stamp}, "frame_id": "world"},
                         "vector": {"x": k * 4 + i, "y": 0, "z": 0}}, stamp)
        files.append(f)
    with open_bag(files[::-1]) as b:
        t, vx, _ = b.read_wind()
        assert b.message_count("/diagnostics") == 0
        assert list(b.messages("/diagnostics")) == []
    assert vx.tolist() == list(range(12)) and np.all(np.diff(t) > 0)


def test_folder_of_split_files_without_metadata(tmp_path):
    bag = tmp_path / "bag"
    write_run_bag(bag, np.arange(100) / 10, np.zeros((100, 2)), *([np.arange(100.0)] * 6), np.zeros((100, 3)),
                  split_duration_s=2.0)
    (bag / "metadata.yaml").unlink()
    with open_bag(bag) as b:
        _, p, _, _ = b.read_joint_states()
        assert len(b.files) == 5
    assert p[:, 0].tolist() == list(range(100))


def _one_line_error(path) -> str:
    with pytest.raises(BagError) as err:
        open_bag(path).close()
    text = str(err.value)
    assert "\n" not in text and isinstance(err.value, FurlTwinError)
    return text


def test_not_a_bag_is_one_clear_line(tmp_path):
    assert "does not exist" in _one_line_error(tmp_path / "nope.mcap")
    txt = tmp_path / "notes.txt"
    txt.write_text("hello")
    assert "is not a bag" in _one_line_error(txt)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00" * 100)
    assert str(junk) in _one_line_error(junk)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    assert str(empty) in _one_line_error(empty)
    db = tmp_path / "junk.db3"
    db.write_bytes(b"SQLite format 3\x00" + b"\x01" * 200)
    assert str(db) in _one_line_error(db)
    folder = tmp_path / "folder"
    folder.mkdir()
    assert "is not a bag" in _one_line_error(folder)
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: 9\n")
    assert "metadata.yaml" in _one_line_error(folder)
    (folder / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  relative_file_paths:\n    - gone_0.mcap\n  storage_identifier: mcap\n"
    )
    assert "missing files: gone_0.mcap" in _one_line_error(folder)
    good = tmp_path / "good.mcap"
    write_run_bag(good, np.arange(3) / 10, np.zeros((3, 2)), *([np.zeros(3)] * 6), np.zeros((3, 3)))
    with good.open("rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[0]
    data = bytearray(good.read_bytes())
    at = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[at : at + 40] = b"\xff" * 40
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(BagError) as err:
        with open_bag(bad) as b:
            b.read_joint_states()
    assert "\n" not in str(err.value) and str(bad) in str(err.value)
