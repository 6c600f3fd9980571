"""`furl-twin monitor` on the SWRT (config/swrt.yaml: the rotor speed a DOF of the filter, the skewed-BEM
rotor, the generator table), on bags of the SWRT twin made here with faults injected part-way: healthy
bags of other seeds raise nothing, a lost fin and a locked tail are named within 30 s of the first wind
that furls the tail, the rotor-speed residual is the pick-up's noise and tells a stuck pick-up.

The SWRT's tables come from the suite's table cache (test/conftest.py's XDG_CACHE_HOME, filled by
`furl-twin compile` in setup), as every SWRT test takes them; the CLI's processes inherit it."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from furl_twin.analysis.monitor_synth import make_turbine, write_bag
from paths import CONFIG, REPO, SWRT_CONFIG

pytestmark = pytest.mark.slow
DETECT_S = 30.0  # the target: detected within this of the first wind that would furl the tail
TUNING = CONFIG / "monitor" / "swrt_tuning.yaml"
#: the SWRT furls past 5° from about 17 m/s: a mean wind rising from 12 to 19 m/s between 60 s and 90 s,
#: the turbine settled for 30 s before the record (its yaw rests near −17°, not at the start's 0)
WIND = dict(low=12.0, high=19.0, settle_s=30.0)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "furl_twin", "monitor", "--config", str(SWRT_CONFIG),
                           "--tuning", str(TUNING), *args], capture_output=True, text=True, cwd=REPO)


@pytest.fixture(scope="module")
def bags(tmp_path_factory, swrt_spec):
    """A healthy SWRT of seed 1 (400 s, learning); 150 s of healthy ones of seeds 2 and 3, of a fin lost and
    of a tail locked at 40 s (seeds 2, 3) and of a rotor-speed pick-up stuck at 40 s (seed 2); thresholds
    learned by the CLI."""
    d = tmp_path_factory.mktemp("monitor_swrt")
    made = {}
    s = make_turbine(swrt_spec, "healthy", duration_s=400.0, seed=1, **WIND)
    made["learn"] = (write_bag(d / "learn.mcap", s), s)
    for name, fault, seed in (("healthy", "healthy", 2), ("healthy3", "healthy", 3), ("fin_lost", "fin_lost", 2),
                              ("fin_lost3", "fin_lost", 3), ("tail_locked", "tail_locked", 2),
                              ("tail_locked3", "tail_locked", 3), ("rotor_sensor_stuck", "rotor_sensor_stuck", 2)):
        s = make_turbine(swrt_spec, fault, duration_s=150.0, seed=seed, **WIND)
        made[name] = (write_bag(d / f"{name}.mcap", s), s)
    th = d / "thresholds.yaml"
    r = _cli("--learn", str(made["learn"][0]), "-o", str(th), "--json")
    assert r.returncode == 0, r.stderr
    made["thresholds"] = th
    return made


def _monitor(bags, name: str) -> tuple[dict, object]:
    path, s = bags[name]
    r = _cli("--thresholds", str(bags["thresholds"]), "--bag", str(path), "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), s


@pytest.mark.parametrize("name", ["healthy", "healthy3"])
def test_healthy_swrt_raises_nothing(bags, name):
    out, s = _monitor(bags, name)
    assert s.first_furl_s(0.0) < 100.0  # the record furls the tail
    assert out["alarms"] == [] and out["level"] == "OK"


@pytest.mark.parametrize(("name", "code"), [("fin_lost", "FIN_DAMAGED"), ("fin_lost3", "FIN_DAMAGED"),
                                            ("tail_locked", "TAIL_SEIZED"), ("tail_locked3", "TAIL_SEIZED")])
def test_swrt_fault_named_in_time(bags, name, code):
    """The fin lost or the tail locked at 40 s: the first alarm after it, the fault's cause named and an
    ERROR within 30 s of the furling wind (a finless SWRT yaws out of the wind at once, before it; a
    locked tail departs from the twin when the wind would furl it), no other cause named."""
    out, s = _monitor(bags, name)
    raised = [a for a in out["alarms"] if a["level"] != "OK"]
    assert raised, f"{name}: no alarm"
    furls = s.first_furl_s(s.fault_s)
    assert s.fault_s <= raised[0]["t_s"], raised[0]
    named = [a for a in raised if a["code"] != "MODEL_MISMATCH"]
    assert named and named[0]["code"] == code and named[0]["t_s"] <= furls + DETECT_S, (furls, out["alarms"])
    assert {a["code"] for a in named} == {code}
    errors = [a for a in raised if a["level"] == "ERROR"]
    assert errors and errors[0]["t_s"] <= furls + DETECT_S, (furls, errors)


def test_swrt_rotor_speed_residual(bags, swrt_spec):
    """The rotor speed, a state of the SWRT's filter, is predicted to about the pick-up's noise (0.5 %) with
    no bias, and the rotor-effective wind follows from it within 1 m/s RMS while the tail furls (the
    anemometer reads 3 % high with 0.3 m/s noise); a pick-up stuck is named, and only that."""
    from furl_twin.analysis.health import Thresholds
    from furl_twin.analysis.monitor import read_trace, run_trace
    from furl_twin.analysis.observer import ObserverTuning

    path, s = bags["healthy"]
    tuning = ObserverTuning.from_mapping(yaml.safe_load(TUNING.read_text()))
    r = run_trace(swrt_spec, read_trace(path), Thresholds.load(bags["thresholds"]), tuning)
    speed = float(np.mean(s.rotor_speed))
    res = r.residual[r.t > 10.0, 2]
    rms, mean = math.sqrt(np.mean(res ** 2)), float(np.mean(res))
    assert 0.005 * speed < rms < 0.015 * speed, (rms, speed)  # not zero: the pick-up's noise and the one-step prediction's
    assert abs(mean) < 0.005 * speed, (mean, speed)
    summary = r.summary()["residual"]["rotor_speed_rpm"]
    assert summary["rms"] == pytest.approx(30.0 / math.pi * math.sqrt(np.mean(r.residual[:, 2] ** 2)))
    true = np.interp(r.t, s.t, s.wind_speed)
    furled = np.interp(r.t, s.t, s.healthy_furl) > math.radians(5.0)
    assert furled.sum() > 200
    assert math.sqrt(np.mean((r.wind_speed - true)[furled] ** 2)) < 1.0
    out, _ = _monitor(bags, "rotor_sensor_stuck")
    raised = [a for a in out["alarms"] if a["level"] != "OK"]
    assert raised and {a["code"] for a in raised} == {"ROTOR_SPEED_SENSOR_STUCK"}, out["alarms"]
    assert raised[0]["t_s"] < s.fault_s + 5.0
