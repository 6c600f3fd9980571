"""The recorder in its own process: SIGKILL loses at most the last second, SIGTERM gives a complete
bag (split by duration here), the structure is rosbag2's, and an existing bag is never overwritten."""
from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.slow]

from mcap.reader import make_reader  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from furl_twin.io.bag import is_complete_mcap, open_bag, recover  # noqa: E402
from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402
from paths import ROSBAG2  # noqa: E402

RATE = 200.0
REFERENCE = ROSBAG2 / "topics_and_services" / "topics_and_services.mcap"


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recorder")
    env = isolated_env(tmp, pick_domain_id())
    apply_env(env)
    probe = Probe()
    seen = probe.collect(JointState, "/joint_states")
    sim = Proc(["sim", "--wind", "turbulent:10,0.15,2", "--rate", str(RATE)], env, tmp / "sim.log")
    killed_bag, split_bag = tmp / "killed.mcap", tmp / "split"
    killed = Proc(["record", "-o", str(killed_bag)], env, tmp / "killed.log")
    split = Proc(["record", "-o", str(split_bag), "--split-duration", "1"], env, tmp / "split.log")
    try:
        for p in (killed, split):
            assert p.wait_for_output("recording /rotor/thrust", timeout=40), p.output() + sim.output()
        assert probe.wait_until(lambda: len(seen) > 10, timeout=20), sim.output()
        # three seconds of recording: at least three split files and 3 s of ticks seen
        n0 = len(seen)
        assert probe.wait_until(lambda: len(list(split_bag.glob("*.mcap"))) >= 3 and len(seen) >= n0 + 3 * RATE,
                                timeout=60), split.output()
        t_kill = time.time_ns()
        killed.kill()
        n_kill = len(seen)  # the other one records on for 0.6 s of ticks
        assert probe.wait_until(lambda: len(seen) >= n_kill + 0.6 * RATE, timeout=30), sim.output()
        split.signal(signal.SIGTERM)
        split_code = split.wait(timeout=20)
        again = Proc(["record", "-o", str(killed_bag)], env, tmp / "again.log")
        again_code = again.wait(timeout=30)
    finally:
        sim_code = sim.stop()
        probe.close()
    return {"tmp": tmp, "killed_bag": killed_bag, "split_bag": split_bag, "t_kill": t_kill,
            "split_code": split_code, "split_log": split.output(), "again_code": again_code,
            "again_log": again.output(), "sim_code": sim_code}


def test_sigkill_loses_at_most_the_last_second(runs):
    bag = runs["killed_bag"]
    assert not is_complete_mcap(bag)
    with open_bag(bag) as b:
        stamps = {m["header"]["stamp"]["sec"] * 1_000_000_000 + m["header"]["stamp"]["nanosec"]
                  for _, m in b.messages("/joint_states")}
    assert stamps
    # the sim stamps on an exact grid of wall-clock times: every tick from the first recorded one
    # up to one second before the kill must be in the file
    first, step = min(stamps), int(1e9 / RATE)
    old = range(first, runs["t_kill"] - 1_000_000_000, step)
    assert len(old) > 1.5 * RATE
    missing = [s for s in old if s not in stamps]
    assert not missing, f"{len(missing)} of {len(old)} messages older than 1 s lost"
    # recovery writes a complete bag that an independent reader opens
    out = runs["tmp"] / "recovered.mcap"
    report = recover(bag, out)
    assert is_complete_mcap(out) and report.topics["/joint_states"] >= len(old)
    with AnyReader([out]) as r:
        n = sum(1 for c, _, _ in r.messages() if c.topic == "/joint_states")
    assert n == report.topics["/joint_states"]


def test_sigterm_gives_complete_split_bag(runs):
    assert runs["split_code"] == 0, runs["split_log"]
    bag = runs["split_bag"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = [bag / p for p in meta["relative_file_paths"]]
    assert len(files) >= 3 and all(is_complete_mcap(f) for f in files)
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    with AnyReader([bag]) as r:
        js = [(ts, r.deserialize(raw, c.msgtype)) for c, ts, raw in r.messages() if c.topic == "/joint_states"]
        total = sum(1 for _ in r.messages())
    assert total == meta["message_count"] == sum(counts.values())
    assert len(js) == counts["/joint_states"]
    stamps = np.array(sorted(stamp_ns(m) for _, m in js))
    assert np.all(np.diff(stamps) == int(1e9 / RATE))  # nothing lost between the first and the last
    # it kept recording until the SIGTERM, 0.6 s after the other recorder was killed
    with open_bag(runs["killed_bag"]) as b:
        killed_last = max(m["header"]["stamp"]["sec"] * 1_000_000_000 + m["header"]["stamp"]["nanosec"]
                          for _, m in b.messages("/joint_states"))
    assert stamps[-1] > killed_last + 0.3e9
    assert runs["sim_code"] == 0


def _structure(path: Path) -> dict:
    with path.open("rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        meta = [m for m in r.iter_metadata()]
        return {
            "profile": r.get_header().profile,
            "schema_encodings": {s.encoding for s in summary.schemas.values()},
            "message_encodings": {c.message_encoding for c in summary.channels.values()},
            "channel_keys": {frozenset(c.metadata) for c in summary.channels.values()},
            "metadata": {(m.name, frozenset(m.metadata)) for m in meta},
            "serialized": yaml.safe_load(meta[-1].metadata["serialized_metadata"]),
            "qos": [yaml.safe_load(c.metadata["offered_qos_profiles"]) for c in summary.channels.values()],
        }


def test_structure_matches_rosbag2(runs):
    ref = _structure(REFERENCE)
    files = sorted(runs["split_bag"].glob("*.mcap"))
    ours = _structure(files[-1])
    for key in ("profile", "schema_encodings", "message_encodings", "channel_keys", "metadata"):
        assert ours[key] == ref[key], key
    assert set(ref["serialized"]) <= set(ours["serialized"])
    ref_topic = ref["serialized"]["topics_with_message_count"][0]
    our_topic = ours["serialized"]["topics_with_message_count"][0]
    assert set(ref_topic) == set(our_topic) and set(ref_topic["topic_metadata"]) <= set(our_topic["topic_metadata"])
    ref_profile = ref["qos"][0][0]
    for profiles in ours["qos"]:
        assert profiles and all(set(p) == set(ref_profile) for p in profiles)
        assert all(p["reliability"] in ("reliable", 1) for p in profiles)


def test_never_overwrites(runs):
    assert runs["again_code"] == 2
    lines = [ln for ln in runs["again_log"].splitlines() if "error" in ln]
    assert len(lines) == 1 and "already exists" in lines[0], runs["again_log"]
    assert "Traceback" not in runs["again_log"]
