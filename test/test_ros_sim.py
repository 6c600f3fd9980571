"""The sim node in its own process, seen over DDS from this one: topics, parameters, reset, pause, stale wind."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Vector3Stamped, WrenchStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402

RATE = 100.0


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def status_of(arr_msg) -> tuple[int, str, dict]:
    st = arr_msg.status[0]
    return st.level[0], st.message, {kv.key: kv.value for kv in st.values}


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ros_sim")
    env = isolated_env(tmp, pick_domain_id())
    apply_env(env)
    probe = Probe()
    js = probe.collect(JointState, "/joint_states")
    th = probe.collect(WrenchStamped, "/rotor/thrust")
    diag = probe.collect(DiagnosticArray, "/diagnostics")
    own = Proc(["sim", "--wind", "sine:10,3,50", "--rate", str(RATE)], env, tmp / "sim.log")
    listen = Proc(["sim", "--ros-args", "-r", "__ns:=/listen", "-p", "wind_max_age_s:=0.5",
                   "-p", "diagnostics_period_s:=0.2"], env, tmp / "listen.log")
    ljs = probe.collect(JointState, "/listen/joint_states")
    ldiag = probe.collect(DiagnosticArray, "/listen/diagnostics")
    wind_pub = probe.node.create_publisher(Vector3Stamped, "/listen/wind", 10)
    ok = probe.wait_until(lambda: len(js) > 50 and len(ljs) > 20, timeout=40)
    try:
        assert ok, f"no joint_states: {own.output()[-2000:]} {listen.output()[-2000:]}"
        yield {"probe": probe, "js": js, "th": th, "diag": diag, "ljs": ljs, "ldiag": ldiag,
               "wind_pub": wind_pub, "own": own, "listen": listen}
    finally:
        codes = (own.stop(), listen.stop())
        probe.close()
        assert codes == (0, 0), (own.output()[-2000:], listen.output()[-2000:])


def ok_but_for_overruns(level: int, text: str) -> bool:
    """Status OK, or WARN only for overruns (a loaded machine: the notes after the wind's all say so)."""
    notes = text.split("; ")[1:]
    return level == 0 or (level == 1 and bool(notes) and all("overrun" in n for n in notes))


def test_topics_rate_and_content(graph):
    js, th, diag, probe = graph["js"], graph["th"], graph["diag"], graph["probe"]
    n0 = len(js)
    assert probe.wait_until(lambda: len(js) >= n0 + 2 * RATE, timeout=30)  # two seconds of ticks
    with probe.lock:
        window = js[n0:]
        thrusts = list(th)
        diags = list(diag)
    stamps = np.array([stamp_ns(m) for _, m in window])
    # the schedule is absolute: stamps step by exactly one period (to the ns) whatever the delivery jitter
    assert np.all(np.diff(stamps) == int(1e9 / RATE))
    span = (stamps[-1] - stamps[0]) * 1e-9
    arrival = window[-1][0] - window[0][0]
    assert abs(arrival - span) < 0.25, (arrival, span)
    assert len(window) >= 0.9 * 2.0 * RATE
    m = window[-1][1]
    assert list(m.name) == ["yaw", "furl", "rotor"]
    assert all(math.isfinite(v) for v in [*m.position, *m.velocity, *m.effort])
    assert m.velocity[2] > 0  # the rotor spins
    w = thrusts[-1][1]
    assert w.header.frame_id == "rotor"
    assert w.wrench.force.x > 50.0  # ~10 m/s on a 1.1 m rotor: a few hundred N downwind
    assert abs(w.wrench.force.z) < 1e-9 * max(1.0, abs(w.wrench.force.x))
    level, text, kv = status_of(diags[-1][1])
    assert ok_but_for_overruns(level, text), text
    assert kv["wind_source"] == "wind_spec" and kv["mode"] == "realtime"
    assert float(kv["achieved_rate_hz"]) == pytest.approx(RATE, rel=0.05)
    assert {"stop_contact", "integrator", "physics_dt_s", "wind_age_s", "overruns"} <= set(kv)


def test_parameters_accepted_and_refused(graph):
    probe = graph["probe"]
    node = "/furl_twin_sim"
    (r,) = probe.set_parameters(node, {"MT": 9.5})
    assert r.successful, r.reason
    assert probe.get_parameters(node, ["MT"]) == [9.5]
    (r,) = probe.set_parameters(node, {"MT": 10})  # an integer for a float field means 10.0
    assert r.successful, r.reason
    assert probe.get_parameters(node, ["MT"]) == [10.0]
    cases = {
        "out of range": ({"MT": -1.0}, ["0.1", "1000"]),
        "not finite": ({"L3": float("nan")}, ["L3"]),
        "wrong type": ({"MT": "heavy"}, ["type"]),
        "combination": ({"furl_upper_deg": -5.0}, ["furl_lower_deg"]),
        "read-only": ({"blade_file": "x.dat"}, ["read-only"]),
        "stiffer than the step": ({"k_upper": 1e8}, ["physics step"]),
    }
    for what, (change, words) in cases.items():
        (r,) = probe.set_parameters(node, change)
        assert not r.successful, what
        for w in words:
            assert w in r.reason, (what, r.reason)
    assert probe.get_parameters(node, ["MT", "furl_upper_deg", "k_upper"])[0] == 10.0
    # still running, no NaN
    js = graph["js"]
    n = len(js)
    assert probe.wait_until(lambda: len(js) > n + 20, timeout=5)
    assert all(math.isfinite(v) for _, m in js[-20:] for v in m.position)


def test_reset_and_pause(graph):
    probe, js = graph["probe"], graph["js"]
    assert probe.wait_until(lambda: abs(js[-1][1].position[0]) > 1e-4, timeout=5)
    t_call = time.monotonic()
    res = probe.call(Trigger, "/furl_twin_sim/reset", Trigger.Request())
    assert res.success
    t_done = time.monotonic()
    assert probe.wait_until(lambda: js[-1][0] > t_done + 0.05, timeout=5)
    with probe.lock:
        before = [m for t, m in js if t < t_call][-1]
        after = [m for t, m in js if t > t_call]
    assert before.position[0] != 0.0
    # the first published state after the reset is the initial one (paper.yaml: yaw0 = furl0 = 0)
    reset_at = [i for i, m in enumerate(after) if m.position[0] == 0.0 and m.position[1] == 0.0]
    assert reset_at and reset_at[0] <= (t_done - t_call) * RATE + 3
    assert np.all(np.diff([stamp_ns(m) for m in after]) == int(1e9 / RATE))  # time does not jump
    res = probe.call(SetBool, "/furl_twin_sim/pause", SetBool.Request(data=True))
    assert res.success and "paused" in res.message
    assert probe.wait_until(lambda: time.monotonic() - js[-1][0] > 0.2, timeout=5)  # what was in flight is in
    n = len(js)
    time.sleep(0.5)  # a stretch of paused time
    assert len(js) == n  # nothing while paused
    res = probe.call(SetBool, "/furl_twin_sim/pause", SetBool.Request(data=False))
    assert res.success
    assert probe.wait_until(lambda: len(js) > n + 20, timeout=5)
    stamps = [stamp_ns(m) for _, m in js[n:]]
    assert np.all(np.diff(stamps) == int(1e9 / RATE))


def test_calm_then_wind_then_stale(graph):
    probe, ljs, ldiag, pub = graph["probe"], graph["ljs"], graph["ldiag"], graph["wind_pub"]
    level, text, kv = status_of(ldiag[-1][1])
    assert level == 1 and "calm" in text and kv["wind_source"] == "calm"
    msg = Vector3Stamped()
    msg.vector.x = 10.0
    bad = Vector3Stamped()
    bad.vector.x = float("nan")
    for i in range(40):
        pub.publish(bad if i == 5 else msg)
        time.sleep(0.02)
    t_stop = time.monotonic()
    assert probe.wait_until(lambda: ldiag[-1][0] > t_stop - 0.05, timeout=3)
    level, text, kv = status_of([m for t, m in ldiag if t <= t_stop + 0.2][-1])
    assert kv["wind_source"] == "/wind" and ok_but_for_overruns(level, text), text
    assert float(kv["wind_speed_mps"]) == pytest.approx(10.0)
    assert probe.wait_until(lambda: status_of(ldiag[-1][1])[2]["wind_source"] == "/wind stale", timeout=3)
    level, text, kv = status_of(ldiag[-1][1])
    assert level == 1 and "holding 10.00 m/s" in text
    assert int(kv["wind_rejected"]) == 1 and int(kv["wind_messages"]) == 39
    n = len(ljs)
    assert probe.wait_until(lambda: len(ljs) > n + 10, timeout=3)  # keeps running on the held wind
    assert all(math.isfinite(v) for _, m in ljs for v in [*m.position, *m.velocity, *m.effort])
    assert ljs[-1][1].velocity[2] > 0


def test_live_wind_spec_is_built_off_the_callback(graph):
    """A new wind_spec: a good one is taken (the callback answers at once, the source follows); one
    over the memory budget is refused at once; one that fails to build reverts and is reported."""
    probe, diag = graph["probe"], graph["diag"]
    node = "/furl_twin_sim"

    def last_status():
        return status_of(diag[-1][1])

    t0 = time.monotonic()
    (r,) = probe.set_parameters(node, {"wind_spec": "constant:7"})
    assert r.successful, r.reason
    assert time.monotonic() - t0 < 2.0
    assert probe.wait_until(lambda: "own wind constant:7" in last_status()[1], timeout=5)
    (r,) = probe.set_parameters(node, {"wind_spec": "turbulent:10,0.15,dt=1e-9"})
    assert not r.successful and "MiB" in r.reason
    (r,) = probe.set_parameters(node, {"wind_spec": "log:/nonexistent/wind.csv"})
    assert r.successful  # taken for building; the build fails off the callback
    assert probe.wait_until(lambda: probe.get_parameters(node, ["wind_spec"]) == ["constant:7"], timeout=5)
    assert probe.wait_until(lambda: "refused live change" in last_status()[1], timeout=5)
    level, text, kv = last_status()
    assert level >= 1 and "/nonexistent/wind.csv" in text and int(kv["refused_changes"]) >= 1
    (r,) = probe.set_parameters(node, {"wind_spec": "sine:10,3,50"})
    assert r.successful, r.reason
    assert probe.wait_until(lambda: "own wind sine:10,3,50" in last_status()[1], timeout=5)
    js = graph["js"]
    n = len(js)
    assert probe.wait_until(lambda: len(js) > n + 50, timeout=5)  # kept publishing throughout
