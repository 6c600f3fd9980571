"""A live-parameter storm over real DDS against a running `furl-twin up` (issue 10).

1000 random SetParameters calls of every type on the sim and the wind node: every live turbine
number at, inside and outside its bounds, NaN, ±inf, 1e300, yaw_viscous 25000, furl_viscous 1e5,
empty and unknown names, wrong types, read-only parameters and hostile wind specs. Afterwards the
graph is alive, publishes at its rate, and every JointState it published was physical."""
from __future__ import annotations

import math
import random
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from furl_twin import schema  # noqa: E402
from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402
from furl_twin.sim.envelope import MAX_FURL_RATE, MAX_YAW_RAD, MAX_YAW_RATE, PENETRATION_DEG  # noqa: E402

RATE = 100.0
CALLS = 1000
SIM, WIND = "/furl_twin_sim", "/furl_twin_wind"
LIVE = [f for f in schema.FIELDS if f.live and f.kind == "float" and schema.applies(f, "paper")]
HOSTILE_SPECS = ["turbulent:10,0.15,dt=1e-9", "turbulent:10,0.15,window=1e9", "constant:1e300", "constant:nan",
                 "bogus:1", "turbulent:10,9", "log:/etc/passwd", "log:/nonexistent.csv", "sine:10,3", "constant:",
                 "x" * 5000, "turbulent:1e300,0.1"]
GOOD_SPECS = ["constant:8", "sine:10,2,30", "turbulent:10,0.15,3", "gust:12", "ramp:6,12,20"]
JUNK = ["heavy", True, [1, 2], [0.5], ["a"], b"\x00".decode(), ""]


def _value(rng: random.Random, f: schema.Field):
    lo = -1e3 if f.lo is None else f.lo
    hi = 1e3 if f.hi is None else f.hi
    pick = rng.random()
    if pick < 0.15:
        return rng.choice([lo, hi])
    if pick < 0.45:
        return rng.uniform(lo, hi)
    if pick < 0.6:
        return rng.choice([lo - 1.0, hi * 2.0 + 1.0, -1.0])
    if pick < 0.8:
        return rng.choice([math.nan, math.inf, -math.inf, 1e300, -1e300])
    if pick < 0.9:
        return rng.choice([25000.0, 1e5])
    return rng.choice(JUNK)


def _call(rng: random.Random) -> tuple[str, dict]:
    """One random SetParameters request: (node, {name: value})."""
    pick = rng.random()
    if pick < 0.55:
        f = rng.choice(LIVE)
        return SIM, {f.name: _value(rng, f)}
    if pick < 0.6:
        return SIM, {"yaw_viscous": 25000.0} if rng.random() < 0.5 else {"furl_viscous": 1e5}
    if pick < 0.7:
        spec = rng.choice(HOSTILE_SPECS + GOOD_SPECS)
        return (SIM, {"wind_spec": spec}) if rng.random() < 0.5 else (WIND, {"spec": spec})
    if pick < 0.8:
        name = rng.choice(["", " ", "MT ", "mt", "no_such_parameter", "a.b", "rate_hz", "mode", "fleet", "dt",
                           "blade_file", "config"])
        return rng.choice([SIM, WIND]), {name: rng.choice([1.0, "fast", 3, math.nan, True])}
    if pick < 0.9:
        return SIM, {rng.choice(["wind_max_age_s", "lockstep_timeout_s"]): rng.choice(
            [0.0, 0.001, 0.5, 3600.0, 1e9, math.nan, -1.0, "x"])}
    a, b = rng.sample(LIVE, 2)
    return SIM, {a.name: _value(rng, a), b.name: _value(rng, b)}


def _stops_bound_deg() -> float:
    lo, hi = schema.BY_NAME["furl_lower_deg"], schema.BY_NAME["furl_upper_deg"]
    return max(abs(lo.lo), abs(lo.hi), abs(hi.lo), abs(hi.hi)) + PENETRATION_DEG


def test_live_parameter_storm_keeps_up_alive_physical_and_on_rate(tmp_path):
    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    probe = Probe("furl_twin_storm")
    js = probe.collect(JointState, "/joint_states", depth=2000)
    diag = probe.collect(DiagnosticArray, "/diagnostics")
    proc = Proc(["up", "--wind", "sine:10,3,50", "--rate", str(RATE)], env, tmp_path / "up.log")
    try:
        assert probe.wait_until(lambda: len(js) > 100, timeout=60), proc.output()[-3000:]
        named = [(SIM, {"": 1.0}, "not declared"), (SIM, {"yaw_viscous": 25000.0}, "physics step"),
                 (SIM, {"furl_viscous": 1e5}, "physics step"), (SIM, {"MT": 1e300}, "range"),
                 (SIM, {"wind_spec": "turbulent:10,0.15,dt=1e-9"}, "MiB"),
                 (WIND, {"spec": "turbulent:10,0.15,window=1e9"}, "MiB")]
        for node, params, word in named:  # the hostile calls on the shipped turbine, first
            (r,) = probe.set_parameters(node, params)
            assert not r.successful and word in r.reason, (params, r.reason)
        rng = random.Random(20261217)
        taken = refused = 0
        reasons: dict[str, str] = {}
        t0 = time.monotonic()
        for _ in range(CALLS):
            node, params = _call(rng)
            try:
                results = probe.set_parameters(node, params)
            except TimeoutError as e:  # the node must always answer
                raise AssertionError(f"{node} {params}: {e}\n{proc.output()[-3000:]}") from None
            ok = bool(results) and all(r.successful for r in results)
            taken += ok
            refused += not ok
            for k in params:
                if not ok and results:
                    reasons.setdefault(f"{k}={params[k]!r}"[:80], results[0].reason)
        storm_s = time.monotonic() - t0
        assert proc.p.poll() is None, proc.output()[-3000:]
        assert taken > 50 and refused > 300, (taken, refused)
        dt_hostile = reasons.get("wind_spec='turbulent:10,0.15,dt=1e-9'") or reasons.get("spec='turbulent:10,0.15,dt=1e-9'")
        assert dt_hostile is None or "MiB" in dt_hostile, dt_hostile
        # alive and on rate: joint states over a 3 s window
        time.sleep(0.5)
        n0, w0 = len(js), time.monotonic()
        time.sleep(3.0)
        rate = (len(js) - n0) / (time.monotonic() - w0)
        assert rate > 0.85 * RATE, (rate, proc.output()[-3000:])
        with probe.lock:
            msgs = [m for _, m in js]
            statuses = [m for _, m in diag]
        rotor = np.array([m.position[2] for m in msgs[n0:]])
        assert np.ptp(rotor) > 0.0  # the twin steps (a state stuck in rollbacks would hold still)
        pos = np.array([m.position[:2] for m in msgs])
        vel = np.array([m.velocity[:2] for m in msgs])
        assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))
        assert np.abs(pos[:, 0]).max() <= MAX_YAW_RAD
        assert np.degrees(np.abs(pos[:, 1])).max() <= _stops_bound_deg()
        assert np.abs(vel[:, 0]).max() <= MAX_YAW_RATE and np.abs(vel[:, 1]).max() <= MAX_FURL_RATE
        stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])
        assert np.all(np.diff(stamps) > 0)  # one schedule, never reset by the storm
        assert statuses, "no /diagnostics"
        last = {kv.key: kv.value for kv in statuses[-1].status[0].values}
        assert int(last["refused_changes"]) > 0  # the wind specs that failed off the callback, reported
        print(f"storm: {CALLS} calls in {storm_s:.1f} s, {taken} taken, {refused} refused; "
              f"{rate:.1f} Hz afterwards; {len(msgs)} joint states checked; rollbacks {last['envelope_rollbacks']}, "
              f"refused off the callback {last['refused_changes']}")
    finally:
        code = proc.stop()
        probe.close()
    assert code == 0, proc.output()[-3000:]


def test_wind_node_live_spec_swaps_refuses_and_reverts(tmp_path):
    """The wind node alone (its own timer): a live `spec` is built off the callback; over the budget
    it is refused at once; a failed build keeps the old source, reverts and says so on diagnostics."""
    from geometry_msgs.msg import Vector3Stamped

    env = isolated_env(tmp_path, pick_domain_id())
    apply_env(env)
    probe = Probe("furl_twin_wind_probe")
    wind = probe.collect(Vector3Stamped, "/wind")
    diag = probe.collect(DiagnosticArray, "/diagnostics")
    proc = Proc(["wind", "--wind", "constant:5", "--rate", "50"], env, tmp_path / "wind.log")
    try:
        assert probe.wait_until(lambda: len(wind) > 5, timeout=60), proc.output()[-3000:]
        (r,) = probe.set_parameters(WIND, {"spec": "constant:7"})
        assert r.successful, r.reason
        assert probe.wait_until(lambda: abs(wind[-1][1].vector.x - 7.0) < 1e-9, timeout=5)
        (r,) = probe.set_parameters(WIND, {"spec": "turbulent:10,0.15,dt=1e-9"})
        assert not r.successful and "MiB" in r.reason, r.reason
        (r,) = probe.set_parameters(WIND, {"": "x"})
        assert not r.successful and "not declared" in r.reason
        (r,) = probe.set_parameters(WIND, {"spec": "log:/nonexistent/wind.csv"})
        assert r.successful, r.reason
        assert probe.wait_until(lambda: probe.get_parameters(WIND, ["spec"]) == ["constant:7"], timeout=5)
        assert probe.wait_until(lambda: len(diag) > 0, timeout=5)
        st = diag[-1][1].status[0]
        assert st.level[0] == 1 and "refused live change" in st.message and "/nonexistent/wind.csv" in st.message
        n = len(wind)
        assert probe.wait_until(lambda: len(wind) > n + 10, timeout=5)
        assert abs(wind[-1][1].vector.x - 7.0) < 1e-9  # the old source runs on
    finally:
        code = proc.stop()
        probe.close()
    assert code == 0, proc.output()[-3000:]
