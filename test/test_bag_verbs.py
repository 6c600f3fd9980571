"""`furl-twin bag info` and `bag play`: the project's bags and rosbag2's (reference/rosbag2), read back
by rosbags; play over real DDS at the recorded timing, with --rate, --clock, --start and --loop, the
recorded QoS and --qos-profile-overrides-path."""
from __future__ import annotations

import json
import signal
import struct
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


# ------------------------------------------------------------------ the recorded QoS, streaming
_BEST_EFFORT = [{"history": "unknown", "depth": 0, "reliability": "best_effort", "durability": "volatile",
                 "deadline": {"sec": 0, "nsec": 0}, "lifespan": {"sec": 0, "nsec": 0}, "liveliness": "automatic",
                 "liveliness_lease_duration": {"sec": 0, "nsec": 0}, "avoid_ros_namespace_conventions": False}]
_LATCHED = [dict(_BEST_EFFORT[0], reliability="reliable", durability="transient_local")]


def _qos_bag(path, n: int = 20, *, size: int = 8, dt_ns: int = 20_000_000, topics=("/be", "/tl", "/unknown"),
             offered=None) -> list[str]:
    """A bag of std_msgs/String on /be (recorded best effort), /tl (reliable, transient local) and /unknown
    (no offered QoS recorded), or as `offered` says, `n` messages of `size` bytes each on each
    (uncompressed); the strings."""
    import string

    import numpy as np

    from furl_twin.io.bag import BagWriter

    offered = {"/be": _BEST_EFFORT, "/tl": _LATCHED, "/unknown": "", **(offered or {})}
    letters = np.frombuffer(string.ascii_letters.encode(), dtype=np.uint8)
    rng = np.random.default_rng(0)
    texts = [f"{k:06d}" + letters[rng.integers(0, letters.size, size - 6)].tobytes().decode() for k in range(n)]
    with BagWriter(path, compression=None) as w:
        for t in topics:
            w.add_topic(t, "std_msgs/msg/String", offered[t])
        for k, text in enumerate(texts):
            for t in topics:
                w.write(t, "std_msgs/msg/String", {"data": text}, 1_000_000_000 + k * dt_ns)
    return texts


@pytest.mark.parametrize("path, topic, want", [
    (TALKER, "/rosout", ("reliable", "transient_local")), (TALKER, "/topic", ("reliable", "volatile")),
    (ROSBAG2 / "topics_and_services" / "topics_and_services.db3", "/add_two_ints/_service_event", ("reliable", "transient_local")),
    (ROSBAG2 / "topics_and_services" / "topics_and_services.mcap", "/parameter_events", ("reliable", "volatile"))])
def test_recorded_qos_of_rosbag2_bags(path, topic, want):
    """rosbag2's own bags (metadata.yaml, a .db3's topics table, MCAP channel metadata): the offers read as
    rosbags reads them, and played with that reliability and durability."""
    from furl_twin.io.bag import layout, open_bag
    from furl_twin.io.bag.qos import playback

    with open_bag(path) as b:
        offered = b.offered_qos(topic)
    assert offered and {(p["reliability"], p["durability"]) for p in offered} == {want}
    q, why = playback(offered, layout.PLAYBACK_QOS)
    assert why is None and (q["reliability"], q["durability"]) == want
    assert (q["history"], q["depth"]) == ("keep_last", layout.PLAYBACK_QOS.depth)  # the graph records no history


def test_playback_qos_falls_back_to_the_default_and_says_why(tmp_path):
    from furl_twin.io.bag import layout, open_bag
    from furl_twin.io.bag.qos import default_offer, playback

    default = default_offer(layout.PLAYBACK_QOS)
    _qos_bag(tmp_path / "q.mcap", n=2)
    with open_bag(tmp_path / "q.mcap") as b:
        assert playback(b.offered_qos("/unknown"), layout.PLAYBACK_QOS) == (default, "no offered QoS recorded")
        q = playback(b.offered_qos("/be"), layout.PLAYBACK_QOS)[0]
        assert (q["reliability"], q["durability"], q["depth"]) == ("best_effort", "volatile", layout.PLAYBACK_QOS.depth)
    mixed = _BEST_EFFORT + _LATCHED
    q, why = playback(mixed, layout.PLAYBACK_QOS)
    assert q == default and "different reliability" in why
    q, why = playback([dict(_BEST_EFFORT[0], durability="system_default")], layout.PLAYBACK_QOS)
    assert q == default and "durability is system_default" in why
    q, why = playback(_LATCHED + [dict(_LATCHED[0], deadline={"sec": 1, "nsec": 0})], layout.PLAYBACK_QOS)
    assert q == default and why == "its 2 recorded publishers offered different deadline (0 s, 1 s)"
    q, why = playback([dict(_LATCHED[0], liveliness="unknown")], layout.PLAYBACK_QOS)
    assert q == default and "liveliness is unknown" in why


def test_playback_applies_the_recorded_policies_as_rosbag2_adapts_them():
    """Every offer agreeing on reliability, durability, deadline, liveliness and lease: the first offer's
    policies, lifespan included (rosbag2 leaves lifespan and history out of the agreement), with Foxy's
    middleware infinities read as rmw's; a history all offers agree on is kept, else the default's."""
    from furl_twin.io.bag import layout, open_bag
    from furl_twin.io.bag.qos import INFINITE, playback

    with open_bag(TALKER) as b:
        rosout = b.offered_qos("/rosout")
    assert rosout[0]["lifespan"] == {"sec": 10, "nsec": 0} and rosout[0]["deadline"] == {"sec": 2147483647, "nsec": 4294967295}
    q, why = playback(rosout, layout.PLAYBACK_QOS)
    assert why is None and q["lifespan"] == {"sec": 10, "nsec": 0}
    assert q["deadline"] == q["liveliness_lease_duration"] == INFINITE and q["liveliness"] == "automatic"
    timed = dict(_LATCHED[0], history="keep_last", depth=7, deadline={"sec": 0, "nsec": 500_000_000},
                 lifespan={"sec": 10, "nsec": 0}, liveliness="manual_by_topic", liveliness_lease_duration={"sec": 3, "nsec": 0})
    q, why = playback([timed, dict(timed, lifespan={"sec": 4, "nsec": 0})], layout.PLAYBACK_QOS)
    assert why is None and q == timed
    q, why = playback([timed, dict(timed, depth=9)], layout.PLAYBACK_QOS)
    assert why is None and (q["history"], q["depth"]) == ("keep_last", layout.PLAYBACK_QOS.depth)
    q, _ = playback([dict(timed, history="keep_all", depth=0)], layout.PLAYBACK_QOS)
    assert (q["history"], q["depth"]) == ("keep_all", layout.PLAYBACK_QOS.depth)


def test_qos_overrides_read_as_ros2_bag_reads_them(tmp_path):
    """rosbag2's format: the named policies over rmw's default profile (not over the recorded offer),
    short keys in any case, an empty duration unspecified, the infinite one as rosbag2 writes it."""
    from furl_twin.cli.cmd_bag import read_qos_overrides
    from furl_twin.io.bag.qos import INFINITE, UNSPECIFIED

    f = tmp_path / "o.yaml"
    f.write_text("/be:\n  reliability: RELIABLE\n  depth: 5\n  deadline:\n    sec: 1\n    nsec: 500000000\n"
                 "  lifespan: {}\n  liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}\n"
                 "/tl:\n  history: keep_all\n  durability: transient_local\n")
    got = read_qos_overrides(str(f))
    assert got["/be"] == {"history": "keep_last", "depth": 5, "reliability": "reliable", "durability": "volatile",
                          "deadline": {"sec": 1, "nsec": 500_000_000}, "lifespan": UNSPECIFIED, "liveliness": "system_default",
                          "liveliness_lease_duration": INFINITE, "avoid_ros_namespace_conventions": False}
    assert (got["/tl"]["history"], got["/tl"]["durability"], got["/tl"]["reliability"]) == ("keep_all", "transient_local", "reliable")


@pytest.mark.parametrize("text, says", [
    ("/be:\n  reliablity: reliable\n  depth: 5\n", "/be: reliablity: unknown QoS policy"),
    ("/be:\n  reliability: sometimes\n  depth: 5\n", "/be: reliability: 'sometimes' is not one of"),
    ("/be:\n  reliability: unknown\n  depth: 5\n", "/be: reliability: 'unknown' is not one of"),
    ("/be:\n  depth: -1\n", "/be: depth: -1 is not an integer >= 0"),
    ("/be:\n  depth: 5\n  deadline: {sec: 1}\n", "/be: deadline: a duration is a mapping of both sec and nsec"),
    ("/be:\n  depth: 5\n  lifespan: {sec: 1.5, nsec: 0}\n", "/be: lifespan: sec and nsec must be integers"),
    ("/be:\n  depth: 5\n  lifespan: {sec: -2, nsec: 0}\n", "/be: lifespan: a duration may not be negative"),
    ("/be:\n  durability: transient_local\n", "/be: names neither history nor depth"),
    ("/be:\n  history: keep_last\n", "/be: history keep_last needs a depth"),
    ("/be: reliable\n", "/be: expected a mapping of QoS policies"),
    ("- /be\n", "expected a mapping of topic names"),
    ("/be:\n  depth: 5\n/be:\n  depth: 6\n", "duplicate key '/be'"),
    ("be:\n  depth: 5\n", "'be' is not a topic name"),
])
def test_bad_qos_override_files_are_refused_with_one_line(tmp_path, text, says):
    f = tmp_path / "o.yaml"
    f.write_text(text)
    _qos_bag(tmp_path / "q.mcap", n=2)
    r = _bag("play", str(tmp_path / "q.mcap"), "--qos-profile-overrides-path", str(f))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert says in r.stderr and str(f) in r.stderr, r.stderr


def test_stream_merges_topics_in_log_time_from_a_start(tmp_path):
    from furl_twin.io.bag import open_bag

    texts = _qos_bag(tmp_path / "s.mcap", n=30)
    with open_bag(tmp_path / "s.mcap") as b:
        got = list(b.stream(["/be", "/tl"]))
        late = list(b.stream(["/tl"], start_ns=1_000_000_000 + 10 * 20_000_000))
    assert [t for t, _, _ in got] == sorted(t for t, _, _ in got) and len(got) == 60
    assert {topic for _, topic, _ in got} == {"/be", "/tl"}
    assert len(late) == 20 and texts[10].encode() in bytes(late[0][2])


@pytest.mark.ros
@pytest.mark.slow
def test_play_offers_each_topic_its_recorded_qos(tmp_path):
    """Over DDS: a best-effort subscriber gets the topic recorded best effort and a reliable one nothing
    (a best-effort offer cannot serve it); a transient-local subscriber gets the topic recorded transient
    local (a volatile offer cannot serve it); the publishers' offers in the graph are the recorded ones;
    a topic with no recorded QoS is played with the default, and said."""
    pytest.importorskip("rclpy")
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from std_msgs.msg import String

    from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id

    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    texts = _qos_bag(tmp_path / "q.mcap")
    probe = Probe()
    try:
        be = probe.collect(String, "/be", reliable=False)
        be_reliable = probe.collect(String, "/be", reliable=True)
        tl = probe.collect(String, "/tl", transient_local=True)
        unknown = probe.collect(String, "/unknown")
        p = Proc(["bag", "play", str(tmp_path / "q.mcap"), "--delay", "4"], env, tmp_path / "play.log")
        topics = ("/be", "/tl", "/unknown")
        assert probe.wait_until(lambda: all(probe.node.get_publishers_info_by_topic(t) for t in topics), timeout=20), p.output()
        offers = {t: [i.qos_profile for i in probe.node.get_publishers_info_by_topic(t)] for t in topics}
        assert [q.reliability for q in offers["/be"]] == [ReliabilityPolicy.BEST_EFFORT]
        assert [(q.reliability, q.durability) for q in offers["/tl"]] == [(ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)]
        assert [(q.reliability, q.durability) for q in offers["/unknown"]] == [(ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)]
        assert p.wait(timeout=60) == 0, p.output()
        assert probe.wait_until(lambda: len(tl) >= len(texts) and len(unknown) >= len(texts), timeout=10), p.output()
        time.sleep(0.3)
        assert [m.data for _, m in tl] == texts and [m.data for _, m in unknown] == texts
        assert len(be) >= len(texts) - 2 and {m.data for _, m in be} <= set(texts)  # best effort over loopback: all, as a rule
        assert be_reliable == []
        out = p.output()
        assert "/be: best effort, volatile, keep last 1000 (as recorded)" in out
        assert "/tl: reliable, transient local, keep last 1000 (as recorded)" in out
        assert "/unknown: no offered QoS recorded; offered reliable, volatile, keep last 1000 (the default)" in out
    finally:
        probe.close()


@pytest.mark.ros
@pytest.mark.slow
def test_play_applies_recorded_timing_policies_and_the_override_file(tmp_path):
    """Over DDS: the graph shows the recorded deadline, lifespan and liveliness lease of /tl; an
    override file makes /be (recorded best effort) reliable, so a reliable subscriber gets it all, and
    /unknown transient local keep-last 5, so a subscriber that joins after the pass gets its last 5;
    a topic the bag lacks in the file is refused with one line."""
    pytest.importorskip("rclpy")
    from rclpy.qos import DurabilityPolicy, LivelinessPolicy, ReliabilityPolicy
    from std_msgs.msg import String

    from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id

    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    timed = [dict(_LATCHED[0], deadline={"sec": 0, "nsec": 500_000_000}, lifespan={"sec": 10, "nsec": 0},
                  liveliness_lease_duration={"sec": 3, "nsec": 0})]
    texts = _qos_bag(tmp_path / "q.mcap", offered={"/tl": timed})
    overrides = tmp_path / "overrides.yaml"
    overrides.write_text("/be:\n  reliability: reliable\n  depth: 100\n"
                         "/unknown:\n  history: keep_last\n  depth: 5\n  durability: transient_local\n")
    probe = Probe()
    try:
        be = probe.collect(String, "/be", reliable=True)
        early = probe.collect(String, "/unknown")
        tl = probe.collect(String, "/tl", transient_local=True)
        p = Proc(["bag", "play", str(tmp_path / "q.mcap"), "--loop", "--delay", "6", "--qos-profile-overrides-path",
                  str(overrides)], env, tmp_path / "play.log")
        topics = ("/be", "/tl", "/unknown")
        assert probe.wait_until(lambda: all(probe.node.get_publishers_info_by_topic(t) for t in topics), timeout=20), p.output()
        offers = {t: probe.node.get_publishers_info_by_topic(t)[0].qos_profile for t in topics}
        q = offers["/tl"]
        assert (q.reliability, q.durability, q.liveliness) == (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL,
                                                               LivelinessPolicy.AUTOMATIC)
        assert (q.deadline.nanoseconds, q.lifespan.nanoseconds, q.liveliness_lease_duration.nanoseconds) == (
            500_000_000, 10 * 10**9, 3 * 10**9)
        assert offers["/be"].reliability == ReliabilityPolicy.RELIABLE
        assert offers["/unknown"].durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert probe.wait_until(lambda: len(be) >= len(texts) and len(early) >= len(texts) and len(tl) >= len(texts),
                                timeout=20), p.output()
        late = probe.collect(String, "/unknown", transient_local=True)  # the pass is over, the next 6 s away
        assert probe.wait_until(lambda: len(late) >= 5, timeout=4), (len(late), p.output())
        time.sleep(0.3)
        assert [m.data for _, m in late] == texts[-5:]
        assert [m.data for _, m in be[:len(texts)]] == texts
        p.signal(signal.SIGINT)
        assert p.wait(timeout=20) == 0, p.output()
        out = p.output()
        assert "/be: reliable, volatile, keep last 100 (override)" in out
        assert "/unknown: reliable, transient local, keep last 5 (override)" in out
        assert "/tl: reliable, transient local, keep last 1000, deadline 0.5 s, lifespan 10 s, liveliness automatic lease 3 s (as recorded)" in out
    finally:
        probe.close()
    overrides.write_text("/nowhere:\n  depth: 5\n")
    p = Proc(["bag", "play", str(tmp_path / "q.mcap"), "--qos-profile-overrides-path", str(overrides)], env, tmp_path / "bad.log")
    assert p.wait(timeout=30) == 2
    lines = [x for x in p.output().splitlines() if "/nowhere" in x]
    assert len(lines) == 1 and "has no such topic" in lines[0] and "Traceback" not in p.output(), p.output()


def _peak_rss(p) -> int:
    """The largest resident set (VmHWM, bytes) of process `p` until it exits."""
    peak = 0
    while p.p.poll() is None:
        try:
            with open(f"/proc/{p.p.pid}/status") as f:
                peak = max(peak, next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:")))
        except (OSError, StopIteration):
            break
        time.sleep(0.02)
    return peak


@pytest.mark.ros
@pytest.mark.slow
def test_play_streams_a_bag_larger_than_its_memory(tmp_path):
    """A bag of 160 MB of messages plays with the player's peak memory less than a 48 MB budget above that
    of playing 5 of the same messages (the messages are read a chunk at a time, not held), and a
    subscriber gets the messages in order."""
    pytest.importorskip("rclpy")
    from std_msgs.msg import String

    from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id

    budget, size, n = 48 * 2**20, 256 * 1024, 640
    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    small, big = tmp_path / "small.mcap", tmp_path / "big.mcap"
    _qos_bag(small, n=5, size=size, dt_ns=5_000_000, topics=("/be",))
    _qos_bag(big, n=n, size=size, dt_ns=5_000_000, topics=("/be",))
    assert big.stat().st_size > 3 * budget
    probe = Probe()
    try:
        got = probe.collect(String, "/be", reliable=False, depth=10)
        peaks = {}
        for bag in (small, big):
            got.clear()
            p = Proc(["bag", "play", str(bag), "--delay", "3"], env, tmp_path / f"{bag.stem}.log")
            peaks[bag.stem] = _peak_rss(p)
            assert p.wait(timeout=60) == 0, p.output()
        assert peaks["big"] - peaks["small"] < budget, {k: v / 2**20 for k, v in peaks.items()}
        assert probe.wait_until(lambda: len(got) >= 0.9 * n, timeout=10), len(got)  # best effort: nearly all
        assert [m.data[:6] for _, m in got] == sorted(m.data[:6] for _, m in got)
        assert f"published {n} messages" in p.output()
    finally:
        probe.close()


@pytest.mark.ros
def test_play_a_bag_damaged_part_way_ends_with_one_line(tmp_path):
    """A bag whose summary is intact but a chunk half-way is not: what comes before it plays, then one
    line naming the bag and exit code 2."""
    pytest.importorskip("rclpy")
    from furl_twin.io.bag import BagWriter

    from ros_helpers import Proc, isolated_env, pick_domain_id

    env = isolated_env(tmp_path, pick_domain_id())
    bag = tmp_path / "damaged.mcap"
    with BagWriter(bag, chunk_size=4096) as w:
        w.add_topic("/be", "std_msgs/msg/String", _BEST_EFFORT)
        for k in range(400):
            w.write("/be", "std_msgs/msg/String", {"data": f"{k:06d} " + "abc" * (k % 50)}, 1_000_000_000 + k * 1_000_000)
    data = bytearray(bag.read_bytes())
    pos, chunks = 8, []  # the data section's records after the magic: opcode u8, length u64, body
    while data[pos] != 0x0F:  # up to DataEnd
        op, n = struct.unpack_from("<BQ", data, pos)
        if op == 0x06:
            chunks.append(pos + 9)
        pos += 9 + n
    body = chunks[len(chunks) // 2]  # a chunk half-way: its times, sizes, crc, compression name, records
    start = body + 28 + 4 + struct.unpack_from("<I", data, body + 28)[0] + 8
    data[start:start + 4] = b"\0\0\0\0"  # its zstd frame's magic gone
    bag.write_bytes(bytes(data))
    p = Proc(["bag", "play", str(bag), "--rate", "10"], env, tmp_path / "play.log")
    assert p.wait(timeout=60) == 2, p.output()
    out = p.output()
    lines = [x for x in out.splitlines() if "is damaged" in x]
    assert len(lines) == 1 and str(bag) in lines[0] and "Traceback" not in out, out
