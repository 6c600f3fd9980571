"""Wind replay end to end in sim time: wind node -> sim (fast, lockstep on /clock) -> recorder -> bag.

Three processes over DDS. The bag, read back by rosbags and by mcap, must hold the yaw and furl of
an offline `furl-twin run` of the same config, wind spec and rate to 1e-9 rad, at the same times.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.slow]

from mcap.reader import make_reader  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from furl_twin.wind.spec import parse_wind_spec  # noqa: E402
from ros_helpers import Proc, isolated_env, pick_domain_id  # noqa: E402
from furl_twin.sim.runner import run  # noqa: E402
from furl_twin.sim.twin import Twin  # noqa: E402

from paths import SWRT  # noqa: E402

# a sine, and a wind file with 8° upflow: its vertical wind must cross DDS to the kernel too
SPECS = ["sine:11,4,6", f"log:{SWRT / 'SWRT' / 'Wind' / 'EOG_01_R.wnd'}"]
RATE = 100.0
DURATION = 12.0


@pytest.fixture(scope="module", params=SPECS, ids=["sine", "wnd_upflow"])
def spec(request):
    return request.param


@pytest.fixture(scope="module")
def replay(tmp_path_factory, spec):
    SPEC = spec
    tmp = tmp_path_factory.mktemp("replay")
    env = isolated_env(tmp, pick_domain_id())
    bag = tmp / "replay.mcap"
    rec = Proc(["record", "-o", str(bag), "--sim-time"], env, tmp / "rec.log")
    wind = Proc(["wind", "--wind", SPEC, "--rate", str(RATE), "--sim-time"], env, tmp / "wind.log")
    try:
        assert rec.wait_for_output("recording /wind", timeout=30), rec.output() + wind.output()
        sim = Proc(["sim", "--fast", "--rate", str(RATE), "--duration", str(DURATION),
                    "--ros-args", "-p", "wait_subscribers:=1"], env, tmp / "sim.log")
        code = sim.wait(timeout=60)
        assert code == 0, sim.output()
    finally:
        codes = [wind.stop(), rec.stop()]
    assert codes == [0, 0], rec.output() + wind.output()
    return bag, sim.output()


@pytest.fixture(scope="module")
def offline(spec, paper_spec):
    """The offline run in the wind that crosses DDS: the source's hub point (a sheared file's shear
    stays with the wind node, which publishes /wind at the hub)."""
    source = parse_wind_spec(spec)
    source.spatial = False
    return run(Twin(paper_spec), source, DURATION, rate_hz=RATE).out


def read_rosbags(bag):
    got = {}
    with AnyReader([bag]) as r:
        for conn, ts, raw in r.messages():
            got.setdefault(conn.topic, []).append((ts, r.deserialize(raw, conn.msgtype), bytes(raw)))
    return got


def test_replay_matches_offline_run(replay, offline):
    bag, log = replay
    got = read_rosbags(bag)
    js = got["/joint_states"]
    n = int(round(DURATION * RATE))
    assert len(js) == n + 1, log
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m, _ in js])
    assert np.array_equal(stamps, np.rint(offline.t * 1e9).astype(np.int64))
    yaw = np.array([m.position[0] for _, m, _ in js])
    furl = np.array([m.position[1] for _, m, _ in js])
    assert np.max(np.abs(yaw - offline.yaw[:, 0])) <= 1e-9
    assert np.max(np.abs(furl - offline.furl[:, 0])) <= 1e-9
    assert np.ptp(offline.yaw[:, 0]) > 0.05  # the wind moved the turbine: the comparison means something
    # the wind the sim held over each interval is the one the bag recorded at its start
    wind = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: (m.vector.x, m.vector.y, m.vector.z)
            for _, m, _ in got["/wind"]}
    w = np.array([wind[s] for s in stamps[:-1]])
    assert np.max(np.abs(w[:, :2] - offline.wind[1:, 0])) <= 1e-12
    assert np.max(np.abs(w[:, 2] - offline.wind_z[1:, 0])) <= 1e-12
    assert np.max(np.abs(offline.wind_z)) > 1.0 or np.all(offline.wind_z == 0.0)  # the upflow file has ~1.7 m/s
    # sim time: log times come from /clock, which the bag holds too
    clock = [m.clock.sec * 10**9 + m.clock.nanosec for _, m, _ in got["/clock"]]
    assert sorted(set(clock)) == stamps.tolist()
    th = got["/rotor/thrust"]
    assert len(th) == n + 1 and all(m.header.frame_id == "rotor" for _, m, _ in th)
    assert "lockstep" not in log or "timeout" not in log


def test_mcap_reads_the_same_messages(replay):
    bag, _ = replay
    ours = read_rosbags(bag)
    seen = {}
    with bag.open("rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            seen.setdefault(channel.topic, []).append(bytes(message.data))
        names = [m.name for m in reader.iter_metadata()]
    assert names and set(names) == {"rosbag2"}
    assert summary.statistics.message_count == sum(len(v) for v in seen.values())
    for topic, msgs in ours.items():
        assert sorted(raw for _, _, raw in msgs) == sorted(seen[topic]), topic
