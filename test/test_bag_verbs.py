"""`furl-twin bag info` and `bag play`: the project's bags and rosbag2's (reference/rosbag2), read back
by rosbags; play over real DDS at the recorded timing, with --rate, --clock, --start and --loop."""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from paths import REPO, ROSBAG2

TALKER = ROSBAG2 / "talker"
TALKER_FILE = TALKER / "talker.mcap"  # rosbags reads the folder's metadata as holding no messages: the file itself


def _bag(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "furl_twin", "bag", *args], capture_output=True, text=True, cwd=REPO)


def _talker():
    with AnyReader([TALKER_FILE]) as r:
        return [(ts, r.deserialize(raw, c.msgtype).data) for c, ts, raw in r.messages() if c.topic == "/topic"]


@pytest.mark.parametrize("path", [TALKER, ROSBAG2 / "topics_and_services" / "topics_and_services.db3",
                                  ROSBAG2 / "topics_and_services" / "topics_and_services.mcap"])
def test_info_matches_rosbags(path):
    r = _bag("info", str(path), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    with Reader(TALKER_FILE if path == TALKER else path) as rd:
        counts = {c.topic: 0 for c in rd.connections}
        types = {c.topic: c.msgtype for c in rd.connections}
        for c, _, _ in rd.messages():
            counts[c.topic] += 1
        start, end = rd.start_time, rd.end_time
    assert {t["name"]: t["messages"] for t in s["topics"]} == counts
    assert {t["name"]: t["type"] for t in s["topics"]} == types
    assert s["messages"] == sum(counts.values()) and s["start_ns"] == start and s["end_ns"] == end - 1
    text = _bag("info", str(path))
    assert text.returncode == 0 and f"{s['messages']} messages" in text.stdout


def test_info_bad_bag_one_line(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not a bag")
    r = _bag("info", str(bad))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


@pytest.mark.ros
@pytest.mark.slow
def test_play_rosbag2_at_its_timing_with_clock_rate_start_and_loop(tmp_path):
    pytest.importorskip("rclpy")
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id

    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    want = _talker()
    probe = Probe()
    try:
        got = probe.collect(String, "/topic")
        clock = probe.collect(Clock, "/clock")
        p = Proc(["bag", "play", str(TALKER), "--rate", "2", "--clock", "--delay", "4"], env, tmp_path / "p1.log")
        assert p.wait(timeout=60) == 0, p.output()
        assert probe.wait_until(lambda: len(got) >= len(want), timeout=10), p.output()
        assert [m.data for _, m in got] == [d for _, d in want]
        arrive = [t for t, _ in got]
        recorded = (want[-1][0] - want[0][0]) * 1e-9 / 2.0
        assert abs((arrive[-1] - arrive[0]) - recorded) < 0.25 * recorded, (arrive[-1] - arrive[0], recorded)
        stamps = {m.clock.sec * 10**9 + m.clock.nanosec for _, m in clock}
        assert {ts for ts, _ in want} <= stamps
        got.clear()
        start = (want[4][0] - want[0][0]) * 1e-9 - 0.01
        p = Proc(["bag", "play", str(TALKER), "--rate", "4", "--start", f"{start:.3f}", "--delay", "4",
                  "--topics", "/topic"], env, tmp_path / "p2.log")
        assert p.wait(timeout=60) == 0, p.output()
        assert probe.wait_until(lambda: len(got) >= 6, timeout=10)
        time.sleep(0.3)
        assert [m.data for _, m in got] == [d for _, d in want[4:]]
        got.clear()
        p = Proc(["bag", "play", str(TALKER), "--rate", "8", "--loop", "--delay", "3", "--topics", "/topic"], env, tmp_path / "p3.log")
        assert probe.wait_until(lambda: len(got) >= 2 * len(want) + 1, timeout=60), p.output()
        p.signal(signal.SIGINT)
        assert p.wait(timeout=20) == 0, p.output()
        assert [m.data for _, m in got[:2 * len(want)]] == [d for _, d in want] * 2
    finally:
        probe.close()
