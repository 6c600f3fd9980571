"""The live monitor over real DDS, three processes: `furl-twin bag play` of a fault bag into
`furl-twin monitor` gives the alarms `monitor --bag` gives; the twin's topics; bad input and a
silent topic are diagnostics, not a crash; SIGINT stops it cleanly."""
from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.slow]

from furl_twin.analysis.monitor_synth import make_turbine, write_bag  # noqa: E402
from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402

from paths import PAPER_CONFIG, REPO  # noqa: E402


@pytest.fixture(scope="module")
def fault_bag(tmp_path_factory, paper_spec):
    """40 s of a turbine whose tail locks at 5 s, the wind rising to furling from 8 s."""
    s = make_turbine(paper_spec, "tail_locked", duration_s=40.0, seed=7, fault_s=5.0, rise_start_s=8.0, rise_s=8.0,
                     high=13.0)
    return write_bag(tmp_path_factory.mktemp("live") / "locked.mcap", s), s


@pytest.fixture(scope="module")
def offline(fault_bag):
    r = subprocess.run([sys.executable, "-m", "furl_twin", "monitor", "--config", str(PAPER_CONFIG), "--bag",
                        str(fault_bag[0]), "--json"], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def live(tmp_path_factory, fault_bag):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    tmp = tmp_path_factory.mktemp("live_run")
    env = isolated_env(tmp, pick_domain_id())
    apply_env(env)
    probe = Probe()
    got = {"residual": probe.collect(JointState, "/twin/residual", depth=5000),
           "twin": probe.collect(JointState, "/twin/joint_states", depth=5000),
           "diag": probe.collect(DiagnosticArray, "/diagnostics", depth=5000)}
    mon = Proc(["monitor", "--config", str(PAPER_CONFIG), "--ros-args", "-p", "stale_s:=1.0"], env, tmp / "mon.log")
    try:
        assert mon.wait_for_output("monitoring", timeout=60), mon.output()
        play = Proc(["bag", "play", str(fault_bag[0]), "--rate", "2", "--delay", "4"], env, tmp / "play.log")
        assert play.wait(timeout=90) == 0, play.output()
        n = len(fault_bag[1].t) - 1
        assert probe.wait_until(lambda: len(got["residual"]) >= n, timeout=60), (len(got["residual"]), mon.output())
        assert probe.wait_until(lambda: any("stale" in st.message for _, m in got["diag"] for st in m.status),
                                timeout=10), mon.output()
        bad = probe.node.create_publisher(JointState, "/joint_states", 10)
        msg = JointState(name=["yaw"], position=[0.0])
        msg.header.stamp.sec = 100
        assert probe.wait_until(lambda: bad.get_subscription_count() > 0, timeout=10)
        bad.publish(msg)
        assert probe.wait_until(lambda: any("no joint furl" in st.message for _, m in got["diag"] for st in m.status),
                                timeout=10), mon.output()
        mon.signal(signal.SIGINT)
        code = mon.wait(timeout=30)
    finally:
        mon.stop()
        probe.close()
    return got, code, mon.output(), play.output()


def _alarms(got) -> list[tuple]:
    out = []
    for _, m in got["diag"]:
        for st in m.status:
            if st.name.endswith("alarm"):
                v = {kv.key: kv.value for kv in st.values}
                out.append((round(float(v["t_s"]), 3), v["level"], v["code"]))
    return out


def test_bag_play_into_monitor_gives_the_offline_alarms(live, offline):
    got, code, log, play_log = live
    assert code == 0, log
    assert "published 2403 messages in 1 pass" in play_log, play_log
    want = [(a["t_s"], a["level"], a["code"]) for a in offline["alarms"]]
    assert want and want[0][2] == "TAIL_SEIZED"
    assert _alarms(got) == want


def test_twin_topics(live, fault_bag):
    got, _, _, _ = live
    s = fault_bag[1]
    res = [m for _, m in got["residual"]]
    assert list(res[0].name) == ["yaw", "furl", "rotor"]
    assert all(math.isfinite(m.position[0]) and math.isfinite(m.position[1]) and math.isfinite(m.velocity[2])
               for m in res)
    twin = [m for _, m in got["twin"]]
    # the tracked twin's furl follows the measured one within a few sensor noises
    k = len(twin) // 2
    assert abs(twin[k].position[1] - s.furl[k + 1]) < math.radians(3.0)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in twin[:3]]
    assert stamps == [round(t * 1e9) for t in s.t[1:4]]


def test_health_status_levels(live):
    got, _, _, _ = live
    def level(st) -> int:
        return st.level[0] if isinstance(st.level, bytes) else int(st.level)

    health = [st for _, m in got["diag"] for st in m.status if st.name.endswith("health")]
    assert {level(st) for st in health if st.message.startswith("stale")} == {1}  # before and after the bag: WARN
    levels = [level(st) for st in health if not st.message.startswith("stale")]
    assert levels[0] == 0 and 2 in levels  # OK before the tail locks, ERROR once the alarm is raised


def test_anemometer_speed_and_direction_pair(tmp_path, fault_bag):
    """wind_type speed_direction: the wind from an anemometer's two Float64 topics (m/s; meteorological
    deg), the joint states from other topic and joint names; the twin's wind blows where it says."""
    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    s = fault_bag[1]
    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    probe = Probe()
    wind = probe.collect(Vector3Stamped, "/twin/wind")
    res = probe.collect(JointState, "/twin/residual")
    mon = Proc(["monitor", "--config", str(PAPER_CONFIG), "--wind-type", "speed_direction", "--wind-speed-topic",
                "/mast/speed", "--wind-direction-topic", "/mast/direction", "--joints-topic", "/encoders",
                "--yaw-joint", "nacelle", "--furl-joint", "tail"], env, tmp_path / "mon.log")
    try:
        assert mon.wait_for_output("monitoring /encoders and /mast/speed", timeout=60), mon.output()
        ps = probe.node.create_publisher(Float64, "/mast/speed", 10)
        pd = probe.node.create_publisher(Float64, "/mast/direction", 10)
        pj = probe.node.create_publisher(JointState, "/encoders", 100)
        assert probe.wait_until(lambda: min(p.get_subscription_count() for p in (ps, pd, pj)) > 0, timeout=20)
        for k in range(100):
            ps.publish(Float64(data=8.0))
            pd.publish(Float64(data=180.0))  # from the south: blows towards +y
            msg = JointState(name=["tail", "nacelle"], position=[float(s.furl[k]), math.pi / 2 + float(s.yaw[k])])
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(s.t[k] * 1e9)), 1_000_000_000)
            pj.publish(msg)
            time.sleep(0.01)
        assert probe.wait_until(lambda: len(res) >= 99, timeout=30), mon.output()
        w = wind[-1][1].vector
        assert abs(w.x) < 0.05 * abs(w.y) and 6.0 < w.y < 10.0
        assert mon.stop() == 0
    finally:
        mon.stop()
        probe.close()


def test_up_monitor(tmp_path):
    """`furl-twin up --monitor`: the monitor beside the sim in one process tracks the twin, raising nothing."""
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    probe = Probe()
    res = probe.collect(JointState, "/twin/residual")
    diag = probe.collect(DiagnosticArray, "/diagnostics")
    try:
        up = Proc(["up", "--monitor", "--rate", "20", "--wind", "turbulent:8,0.1,3", "--duration", "12"], env, tmp_path / "up.log")
        assert up.wait(timeout=120) == 0, up.output()
    finally:
        probe.close()
    assert len(res) > 100, up.output()
    assert max(abs(m.position[1]) for _, m in res[20:]) < math.radians(3.0)
    alarms = [st.message for _, m in diag for st in m.status if st.name.endswith("monitor: alarm")]
    assert not alarms, alarms


def test_realtime_priority(tmp_path):
    """`--realtime-priority`: every thread of the node's process (DDS's included) on SCHED_FIFO at that
    priority; SIGTERM still stops it cleanly. Where SCHED_FIFO is not permitted: one line, exit code 2."""
    import os

    env = isolated_env(tmp_path, pick_domain_id())
    mon = Proc(["monitor", "--config", str(PAPER_CONFIG), "--realtime-priority", "3"], env, tmp_path / "mon.log")

    def policies() -> set:
        out = set()
        try:
            tids = os.listdir(f"/proc/{mon.p.pid}/task")
        except FileNotFoundError:  # it exited
            return out
        for tid in tids:
            try:
                out.add((os.sched_getscheduler(int(tid)), os.sched_getparam(int(tid)).sched_priority))
            except (ProcessLookupError, FileNotFoundError):
                continue
        return out

    try:
        assert mon.wait_for_output("monitoring", timeout=60), mon.output()
        end = time.monotonic() + 10
        while mon.p.poll() is None and policies() != {(os.SCHED_FIFO, 3)} and time.monotonic() < end:
            time.sleep(0.05)
        if mon.p.poll() == 2 and "not permitted" in mon.output():
            pytest.skip("SCHED_FIFO not permitted here")
        assert policies() == {(os.SCHED_FIFO, 3)}, mon.output()
        assert len(os.listdir(f"/proc/{mon.p.pid}/task")) > 1
        mon.signal(signal.SIGTERM)
        assert mon.wait(timeout=30) == 0, mon.output()
    finally:
        mon.stop()
