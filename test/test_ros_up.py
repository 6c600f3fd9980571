"""`furl-twin up` (sim + wind + recorder in one process), fleets, and one-line errors of the ROS commands."""
from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from rosbags.highlevel import AnyReader  # noqa: E402

from furl_twin.wind.spec import parse_wind_spec  # noqa: E402
from ros_helpers import Proc, isolated_env, pick_domain_id  # noqa: E402
from furl_twin.sim.runner import run  # noqa: E402
from furl_twin.sim.twin import Twin  # noqa: E402

SPEC = "sine:11,4,6"


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("up")
    return tmp, isolated_env(tmp, pick_domain_id())


def up(env, name, *args, timeout=90):
    tmp, e = env
    p = Proc(["up", "--wind", SPEC, "--json", *args], e, tmp / f"{name}.log")
    code = p.wait(timeout=timeout)
    out = p.output()
    assert code == 0, out
    return json.loads([ln for ln in out.splitlines() if ln.startswith("{")][-1])


def read(bag):
    got = {}
    with AnyReader([bag]) as r:
        for conn, _, raw in r.messages():
            got.setdefault(conn.topic, []).append(r.deserialize(raw, conn.msgtype))
    return got


def stamps(msgs):
    return np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])


def offline(spec, duration, rate, source):
    return run(Twin(spec), source, duration, rate_hz=rate).out


def test_up_realtime_records_the_twin(env, paper_spec):
    bag = env[0] / "up.mcap"
    s = up(env, "rt", "--duration", "2", "--rate", "100", "--record", str(bag))
    assert s["ticks"] == 200 and s["sim_time_s"] == pytest.approx(2.0) and s["mode"] == "realtime"
    assert s["overrun_fraction"] < 0.2 and s["integrator_faults"] == 0
    got = read(bag)
    assert s["recorded_messages"] == sum(len(v) for v in got.values())
    js, wind, th = got["/joint_states"], got["/wind"], got["/rotor/thrust"]
    assert len(js) == len(wind) == len(th) == 201
    st = stamps(js)
    assert np.all(np.diff(st) == 10_000_000) and np.array_equal(st, stamps(wind))
    assert len(got["/diagnostics"]) >= 2
    # the in-process wind is the spec sampled at the sim's tick times, so even a real-time run
    # is the offline run
    ref = offline(paper_spec, 2.0, 100.0, parse_wind_spec(SPEC))
    assert np.max(np.abs(np.array([m.position[0] for m in js]) - ref.yaw[:, 0])) <= 1e-9
    assert np.max(np.abs(np.array([m.position[1] for m in js]) - ref.furl[:, 0])) <= 1e-9
    # /wind stamped t carries the wind held over the interval ending at t, as the offline bag has it
    assert np.array_equal(np.array([[m.vector.x, m.vector.y] for m in wind]), ref.wind[:, 0])


def test_up_fast_fleet(env, paper_spec):
    bag = env[0] / "fleet"
    s = up(env, "fleet", "--fast", "--fleet", "3", "--fleet-offset", "2", "--duration", "3", "--rate", "50",
           "--record", str(bag))
    assert s["turbines"] == 3 and s["ticks"] == 150 and s["mode"] == "fast"
    got = read(bag)
    names = {f"/turbine_{i:03d}/{t}" for i in (1, 2, 3) for t in ("joint_states", "wind", "rotor/thrust", "diagnostics")}
    assert names | {"/clock"} == set(got)
    assert got["/turbine_002/rotor/thrust"][0].header.frame_id == "turbine_002/rotor"
    base = parse_wind_spec(SPEC, variant_offset_s=2.0)
    for i in (0, 2):
        js = got[f"/turbine_{i + 1:03d}/joint_states"]
        assert len(js) == 151
        ref = offline(paper_spec, 3.0, 50.0, base.variant(i))
        assert np.max(np.abs(np.array([m.position[0] for m in js]) - ref.yaw[:, 0])) <= 1e-9
    w1 = np.array([m.vector.x for m in got["/turbine_001/wind"]])
    w3 = np.array([m.vector.x for m in got["/turbine_003/wind"]])
    assert np.max(np.abs(w1 - w3)) > 0.5  # each turbine has its own wind


@pytest.mark.parametrize("args, words", [
    (["up", "--wind", "bogus:1", "--duration", "1"], ["wind spec", "bogus"]),
    (["sim", "--config", "/nonexistent/turbine.yaml"], ["/nonexistent/turbine.yaml"]),
    (["sim", "--ros-args", "-p", "MTT:=3.0"], ["unknown parameter", "did you mean MT"]),
    (["sim", "--ros-args", "-p", "rate_hz:=5000"], ["rate_hz", "1000"]),
    (["sim", "--ros-args", "-p", "MT:=-2.0"], ["MT", "out of range"]),
    (["record", "--topics", "joint_states"], ["topics", "absolute"]),
])
def test_errors_are_one_line(env, args, words):
    tmp, e = env
    p = Proc(args, e, tmp / "err.log")
    code = p.wait(timeout=60)
    out = p.output()
    errors = [ln for ln in out.splitlines() if "error" in ln]
    assert code == 2 and len(errors) == 1, out
    assert "Traceback" not in out
    for w in words:
        assert w in errors[0], out


@pytest.mark.parametrize("ros_args, source", [
    (["--params-file", "config/swrt.yaml"], "swrt (parameters)"),
    (["-p", "config:=config/swrt.yaml", "-p", "MT:=80.0"], "swrt (config/swrt.yaml)"),
])
def test_sim_takes_a_params_file_or_a_config(env, ros_args, source):
    tmp, e = env
    p = Proc(["sim", "--fast", "--duration", "0.5", "--wind", "constant:8", "--json", "--ros-args", *ros_args], e,
             tmp / "params.log")
    code = p.wait(timeout=60)
    out = p.output()
    assert code == 0, out
    assert source in out
    assert json.loads([ln for ln in out.splitlines() if ln.startswith("{")][-1])["ticks"] == 50


@pytest.mark.slow
def test_up_streams_the_twin_to_rerun(env, paper_spec):
    from rerun.chunk import RrdReader

    rrd = env[0] / "up.rrd"
    s = up(env, "rerun", "--fast", "--duration", "5", "--rate", "50", "--rerun", str(rrd))
    assert s["rerun"] == str(rrd.resolve())
    yaw, n = [], 0
    for chunk in RrdReader(str(rrd)).stream():
        if chunk.entity_path == "/plots/yaw/twin" and not chunk.is_static:
            d = chunk.to_record_batch().to_pydict()
            yaw += [v[0] for v in d["Scalars:scalars"] if v is not None]
            n += chunk.num_rows
    assert n == 251  # one row per published joint state: t = 0 and 250 steps
    o = offline(paper_spec, 5.0, 50.0, parse_wind_spec(SPEC))
    assert yaw[-1] == pytest.approx(np.degrees(o.yaw[-1, 0]), abs=1e-6)


def _fields(got):
    js, th = got["/joint_states"], got["/rotor/thrust"]
    return (np.array([[*m.position, *m.velocity, *m.effort] for m in js]),
            np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
                       m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z] for m in th]))


def test_offline_and_live_bags_carry_the_same_fields(env):
    """`run --out` writes what the live sim node publishes: every JointState field (the rotor's
    effort too) and the wrench's torque, with no NaN."""
    from furl_twin.cli.main import main

    live, off = env[0] / "live.mcap", env[0] / "offline.mcap"
    up(env, "layout", "--duration", "2", "--rate", "100", "--record", str(live))
    assert main(["run", "--wind", SPEC, "--duration", "2", "--rate", "100", "--out", str(off)]) == 0
    (js_live, th_live), (js_off, th_off) = _fields(read(live)), _fields(read(off))
    assert js_live.shape == js_off.shape == (201, 9) and th_live.shape == th_off.shape == (201, 6)
    assert np.all(np.isfinite(js_off)) and np.all(np.isfinite(th_off))
    assert np.all(th_off[1:, 3] > 0) and np.array_equal(th_off[:, 3], js_off[:, 8])  # Q_aero, both places
    np.testing.assert_allclose(js_off, js_live, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(th_off, th_live, rtol=1e-9, atol=1e-9)


def test_sim_with_its_own_wind_publishes_wind(env):
    """`sim --wind SPEC` (wind_spec) plus `record`: the bag has /wind, the wind each tick held."""
    tmp, e = env
    bag = tmp / "own_wind.mcap"
    rec = Proc(["record", "-o", str(bag)], e, tmp / "own_rec.log")
    sim = Proc(["sim", "--wind", "sine:10,3,50", "--duration", "2", "--ros-args", "-p", "wait_subscribers:=1"], e,
               tmp / "own_sim.log")
    try:
        assert sim.wait(timeout=60) == 0, sim.output()
    finally:
        rec.stop()
        sim.stop()
    got = read(bag)
    js, wind = got["/joint_states"], got["/wind"]
    assert len(wind) == len(js) == 201 and np.array_equal(stamps(wind), stamps(js))
    t = np.arange(201) / 100.0
    ref = parse_wind_spec("sine:10,3,50").velocity(np.r_[0.0, t[:-1]])  # held over the interval ending at t
    np.testing.assert_allclose([[m.vector.x, m.vector.y] for m in wind], ref, atol=1e-9)
    assert wind[0].header.frame_id == "world"


@pytest.mark.parametrize("mode", ["--fast"])
def test_compare_replays_an_up_bag_exactly(env, mode, capsys):
    """An `up` bag's /wind stamped t is the wind held over the interval ending at t, as `run --out`
    writes it: `compare` of the twin against its own `up --fast` bag is exact (it was 0.48° off, one
    sample). A real-time bag's epoch stamps, read as float seconds, leave ~3e-3° (not pinned here)."""
    from furl_twin.cli.main import main
    from paths import PAPER_CONFIG

    tmp, _ = env
    bag = tmp / f"replay_{mode.strip('-')}.mcap"
    up(env, f"replay_{mode}", *([mode] if mode == "--fast" else []), "--config", str(PAPER_CONFIG),
       "--wind", "sine:13,6,10", "--duration", "20", "--record", str(bag), timeout=180)
    offline = tmp / f"offline_{mode.strip('-')}.mcap"
    assert main(["run", "--config", str(PAPER_CONFIG), "--wind", "sine:13,6,10", "--duration", "20",
                 "--out", str(offline)]) == 0
    capsys.readouterr()
    for b in (bag, offline):
        assert main(["compare", str(b), "--config", str(PAPER_CONFIG), "--out", str(tmp / f"{b.stem}_c"), "--json",
                     "--no-rrd", "--no-bag"]) == 0
        s = json.loads(capsys.readouterr().out)
        assert s["yaw"]["max_abs_deg"] <= 1e-6 and s["furl"]["max_abs_deg"] <= 1e-6, (b.name, s["yaw"], s["furl"])
        assert s["n_samples"] == 2001
