"""`furl-twin monitor`: faults injected part-way into twin bags are detected, with their cause, within
30 s of the first wind that would furl the tail; healthy bags of another seed raise nothing; the
wind soft sensor; bad input gets one line and exit 2."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from furl_twin.analysis.monitor_synth import make_turbine, write_bag
from paths import PAPER_CONFIG, REPO

pytestmark = pytest.mark.slow
DETECT_S = 30.0  # the target: detected within this of the first wind that would furl the tail


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "furl_twin", "monitor", "--config", str(PAPER_CONFIG), *args],
                          capture_output=True, text=True, cwd=REPO)


@pytest.fixture(scope="module")
def bags(tmp_path_factory, paper_spec):
    """Healthy bags of seed 1 (learning) and 2, 3; each fault with seed 2; thresholds learned by the CLI."""
    d = tmp_path_factory.mktemp("monitor")
    made = {}
    s = make_turbine(paper_spec, "healthy", duration_s=400.0, seed=1)
    made["learn"] = (write_bag(d / "learn.mcap", s), s)
    for fault in ("healthy", "tail_locked", "fin_damaged", "hinge_friction", "yaw_friction", "furl_sensor_stuck",
                  "yaw_sensor_offset"):
        s = make_turbine(paper_spec, fault, duration_s=150.0, seed=2)
        made[fault] = (write_bag(d / f"{fault}.mcap", s), s)
    s = make_turbine(paper_spec, "healthy", duration_s=150.0, seed=3)
    made["healthy3"] = (write_bag(d / "healthy3.mcap", s), s)
    th = d / "thresholds.yaml"
    r = _cli("--learn", str(made["learn"][0]), "-o", str(th), "--json")
    assert r.returncode == 0, r.stderr
    learned = json.loads(r.stdout)
    assert learned["cusum_warn"] > 0 and learned["thresholds"] == str(th.resolve())
    made["thresholds"] = th
    return made


def _monitor(bags, name: str) -> tuple[dict, object]:
    path, s = bags[name]
    r = _cli("--thresholds", str(bags["thresholds"]), "--bag", str(path), "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), s


def test_json_contract(bags):
    out, s = _monitor(bags, "tail_locked")
    assert set(out) >= {"alarms", "residual", "estimates"}
    for a in out["alarms"]:
        assert set(a) == {"t_s", "level", "code", "message"} and a["level"] in ("OK", "WARN", "ERROR")
        assert isinstance(a["t_s"], float) and 0.0 <= a["t_s"] <= s.t[-1] and a["message"]
    assert set(out["residual"]) == {"yaw_deg", "furl_deg", "rotor_speed_rpm"}
    assert set(out["estimates"]) == {"wind_speed_mps", "thrust_n", "tail_hinge_moment_nm", "horizontal_shear_per_s"}
    # the estimates are the twin's at the tracked state: thrust of the order of ½ρπR²C_T V²
    v = out["estimates"]["wind_speed_mps"]["mean"]
    assert 9.0 < v < 13.0
    assert 50.0 < out["estimates"]["thrust_n"]["mean"] < 0.5 * 1.225 * math.pi * 1.1 ** 2 * 16.0 ** 2


@pytest.mark.parametrize("fault, code", [("tail_locked", "TAIL_SEIZED"), ("fin_damaged", "FIN_DAMAGED"),
                                         ("hinge_friction", "TAIL_SEIZED"), ("yaw_friction", "YAW_BEARING_FRICTION"),
                                         ("furl_sensor_stuck", "FURL_SENSOR_STUCK"),
                                         ("yaw_sensor_offset", "SENSOR_OFFSET")])
def test_fault_detected_in_time_with_its_cause(bags, fault, code):
    out, s = _monitor(bags, fault)
    raised = [a for a in out["alarms"] if a["level"] != "OK"]
    assert raised, f"{fault}: no alarm"
    first = raised[0]
    furls = s.first_furl_s(s.fault_s)
    assert s.fault_s <= first["t_s"] <= furls + DETECT_S, (fault, first, furls)
    errors = [a for a in raised if a["level"] == "ERROR"]
    assert errors and errors[0]["t_s"] <= furls + DETECT_S
    named = [a["code"] for a in raised if a["code"] != "MODEL_MISMATCH"] or ["MODEL_MISMATCH"]
    assert named[0] == code, (fault, out["alarms"])
    assert set(named) == {code}  # no other cause named


def test_stuck_sensor_is_not_a_seized_tail(bags):
    """The furl sensor freezes while the tail still furls: the twin follows yaw and rotor speed, which
    move as a furling tail makes them, so no seized tail is reported; a locked tail is one."""
    stuck, _ = _monitor(bags, "furl_sensor_stuck")
    locked, _ = _monitor(bags, "tail_locked")
    assert {a["code"] for a in stuck["alarms"]} == {"FURL_SENSOR_STUCK"}
    assert "FURL_SENSOR_STUCK" not in {a["code"] for a in locked["alarms"]}
    assert "TAIL_SEIZED" in {a["code"] for a in locked["alarms"]}


@pytest.mark.parametrize("name", ["healthy", "healthy3"])
def test_healthy_bags_of_other_seeds_raise_nothing(bags, name):
    out, _ = _monitor(bags, name)
    assert out["alarms"] == [] and out["level"] == "OK"


@pytest.mark.parametrize("shear", [0.3, 0.0])
def test_horizontal_shear_estimate(paper_spec, tmp_path, shear):
    """A turbine in a wind field with a horizontal shear across its disk (the twin's 12-channel linear
    field), measured by a hub-height anemometer: the observer's shear, from the yaw moment it
    makes, within 0.1 1/s of the truth over the last 200 s; no shear, none estimated."""
    from furl_twin.analysis.monitor import read_trace, run_trace

    s = make_turbine(paper_spec, "healthy", duration_s=300.0, seed=5, low=9.0, high=9.0, horizontal_shear=shear)
    r = run_trace(paper_spec, read_trace(write_bag(tmp_path / "sheared.mcap", s)))
    est = float(np.mean(r.shear[r.t > 100.0]))
    assert abs(est - shear) < 0.1, est
    assert r.summary()["estimates"]["horizontal_shear_per_s"]["mean"] is not None


@pytest.mark.parametrize("rotor", [True, False])
def test_wind_soft_sensor_while_furled(paper_spec, tmp_path, rotor):
    """The rotor-effective wind within 1.0 m/s RMS while the tail furls, from an anemometer 3 % off with
    0.3 m/s noise: with the rotor speed measured, and from yaw and furl alone."""
    from furl_twin.analysis.monitor import read_trace, run_trace

    s = make_turbine(paper_spec, "healthy", duration_s=150.0, seed=4)
    path = write_bag(tmp_path / "soft.mcap", s, rotor=rotor)
    r = run_trace(paper_spec, read_trace(path))
    true = np.interp(r.t, s.t, s.wind_speed)
    furled = np.interp(r.t, s.t, s.healthy_furl) > math.radians(5.0)
    assert furled.sum() > 200
    rms = math.sqrt(np.mean((r.wind_speed - true)[furled] ** 2))
    assert rms < 1.0, rms


def test_several_bags_one_line_each(bags, tmp_path):
    folder = tmp_path / "month"
    folder.mkdir()
    for name in ("healthy", "tail_locked"):
        (folder / f"{name}.mcap").write_bytes(Path(bags[name][0]).read_bytes())
    r = _cli("--thresholds", str(bags["thresholds"]), "--bag", str(folder), "--workers", "2")
    assert r.returncode == 0, r.stderr
    lines = sorted(r.stdout.splitlines())
    assert len(lines) == 2
    assert "healthy.mcap: OK, 0 alarm(s)" in lines[0]
    assert "tail_locked.mcap: ERROR" in lines[1] and "TAIL_SEIZED" in lines[1]
    r = _cli("--thresholds", str(bags["thresholds"]), "--bag", str(folder / "healthy.mcap"), str(tmp_path / "none.mcap"))
    assert r.returncode == 2 and "none.mcap: no such file" in r.stderr


# ------------------------------------------------------------------------------------ bad input
def _one_line_exit_2(r: subprocess.CompletedProcess, *words: str) -> None:
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for w in words:
        assert w in lines[0], lines[0]


def _short(paper_spec):
    return make_turbine(paper_spec, "healthy", duration_s=20.0, seed=5)


def test_bad_topic_type(paper_spec, tmp_path):
    from furl_twin.io.bag import BagWriter, layout
    from furl_twin.io.bag.cdr import header_of

    p = tmp_path / "types.mcap"
    with BagWriter(p) as w:
        for k in range(5):
            msg = {"header": header_of(k * 50_000_000, "world"), "vector": {"x": 1.0, "y": 0.0, "z": 0.0}}
            for topic in (layout.JOINT_STATES, layout.WIND):
                w.write(topic, layout.VECTOR3_STAMPED_TYPE, msg, k * 50_000_000)
    _one_line_exit_2(_cli("--bag", str(p)), "/joint_states")


def test_missing_joint(paper_spec, tmp_path):
    r = _cli("--bag", str(write_bag(tmp_path / "j.mcap", _short(paper_spec))), "--furl-joint", "tail")
    _one_line_exit_2(r, "tail")


def _restamped(paper_spec, path: Path, stamps_s: np.ndarray) -> Path:
    """A short bag whose header stamps are `stamps_s` and whose log times go on in order (a recorder's)."""
    from furl_twin.io.bag import BagWriter, layout
    from furl_twin.io.bag.cdr import header_of

    s = _short(paper_spec)
    with BagWriter(path) as w:
        for k, t in enumerate(s.t):
            log = int(round(t * 1e9))
            head = header_of(int(round(stamps_s[k] * 1e9)))
            w.write(layout.JOINT_STATES, layout.JOINT_STATE_TYPE,
                    {"header": head, "name": ["yaw", "furl"], "position": [s.yaw[k], s.furl[k]],
                     "velocity": [0.0, 0.0], "effort": [0.0, 0.0]}, log)
            w.write(layout.WIND, layout.VECTOR3_STAMPED_TYPE,
                    {"header": header_of(log, "world"), "vector": dict(zip("xyz", map(float, s.anemometer[k])))}, log)
    return path


def test_stamps_backwards_and_frozen(paper_spec, tmp_path):
    t = _short(paper_spec).t
    back = t.copy()
    back[100:110] = back[100:110][::-1]
    _one_line_exit_2(_cli("--bag", str(_restamped(paper_spec, tmp_path / "back.mcap", back))), "/joint_states",
                     "backwards")
    frozen = t.copy()
    frozen[100:110] = frozen[100]
    _one_line_exit_2(_cli("--bag", str(_restamped(paper_spec, tmp_path / "frozen.mcap", frozen))), "/joint_states",
                     "repeat")


def test_silent_topics(paper_spec, tmp_path):
    """A topic with no messages is refused; one that falls silent part-way is a stale-data alarm."""
    from furl_twin.io.bag import BagWriter, layout
    from furl_twin.io.bag.reader import open_bag

    s = _short(paper_spec)
    full = write_bag(tmp_path / "full.mcap", s)
    p = tmp_path / "nowind.mcap"
    with open_bag(full) as b, BagWriter(p) as w:
        for topic, msgtype in b.topics().items():
            w.add_topic(topic, msgtype)
        for stamp, raw in b.raw(layout.JOINT_STATES):
            w.write_raw(layout.JOINT_STATES, raw, stamp)
    _one_line_exit_2(_cli("--bag", str(p)), "/wind", "no messages")
    p = tmp_path / "gap.mcap"
    with open_bag(full) as b, BagWriter(p) as w:
        for topic, msgtype in b.topics().items():
            w.add_topic(topic, msgtype)
        for topic in b.topics():
            for stamp, raw in b.raw(topic):
                if topic != layout.WIND or not 8e9 <= stamp < 12e9:
                    w.write_raw(topic, raw, stamp)
    r = _cli("--bag", str(p), "--json")
    assert r.returncode == 0, r.stderr
    stale = [a for a in json.loads(r.stdout)["alarms"] if a["code"] == "STALE_DATA"]
    assert len(stale) == 1 and abs(stale[0]["t_s"] - 7.95) < 0.06 and "/wind" in stale[0]["message"]


def test_bad_thresholds_and_arguments(tmp_path, paper_spec):
    bag = write_bag(tmp_path / "b.mcap", _short(paper_spec))
    bad = tmp_path / "t.yaml"
    bad.write_text("cusum: 3\n")
    _one_line_exit_2(_cli("--bag", str(bag), "--thresholds", str(bad)), "--thresholds", "not a thresholds file")
    _one_line_exit_2(_cli("--learn", str(bag)), "-o")
    _one_line_exit_2(_cli("--bag", str(bag), "-o", str(tmp_path / "x.yaml")), "-o", "--learn")
    tuning = tmp_path / "tuning.yaml"
    tuning.write_text("q_gust: 1.0\n")
    _one_line_exit_2(_cli("--bag", str(bag), "--tuning", str(tuning)), "unknown field q_gust")
    tuning.write_text("q_wind: 0.2\nhorizon_s: 1.0\n")
    r = _cli("--bag", str(bag), "--tuning", str(tuning), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["samples"] == 400, r.stderr
    _one_line_exit_2(_cli("--realtime-priority", "100"), "--realtime-priority", "1..99")
    _one_line_exit_2(_cli("--realtime-priority", "x"), "--realtime-priority", "whole number")
