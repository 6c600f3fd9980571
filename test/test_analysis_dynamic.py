"""Dynamic response: event and cycle detection, rainflow, the sinusoidal study and wind statistics."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from furl_twin.analysis import dynamic as D
from furl_twin.cli.main import main
from furl_twin.wind.spec import parse_wind_spec


def test_rainflow_astm_example():
    """ASTM E1049-85 Fig. 6 load history: -2 1 -3 5 -1 3 -4 4 -2."""
    cyc = D.rainflow(np.array([-2, 1, -3, 5, -1, 3, -4, 4, -2], dtype=float))
    counts: dict[float, float] = {}
    for r, c in cyc:
        counts[r] = counts.get(r, 0.0) + c
    assert counts == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def test_damage_equivalent_of_a_sine_is_its_range():
    t = np.linspace(0.0, 100.0, 20001)
    x = 3.0 * np.sin(2 * math.pi * t / 2.0)
    assert D.damage_equivalent(x, 4.0, 50.0) == pytest.approx(6.0, rel=0.02)


def test_furl_events_and_cycles_on_synthetic_signals():
    t = np.arange(0.0, 100.0, 0.05)
    excess = np.where((t > 20) & (t < 60), 0.5, 0.0)
    excess = np.convolve(excess, np.ones(40) / 40, mode="same")  # 2 s ramps
    ev = D.furl_events(t, excess, 0.2, 10.0 + 0.01 * t)
    assert len(ev) == 1
    e = ev[0]
    assert 19.5 < e["t_onset_s"] < 20.5 and 59.5 < e["t_return_s"] < 60.5
    assert e["enter_s"] == pytest.approx(1.6, abs=0.2) and e["return_s"] == pytest.approx(1.6, abs=0.2)
    x = 0.01 * np.sin(2 * math.pi * t / 2.5) + 0.001 * t
    cyc = D.oscillation_cycles(t, x, 8.0 + 0 * t, np.ones(t.size, dtype=bool), 0.1)
    assert len(cyc) > 30
    assert np.median([c["period_s"] for c in cyc]) == pytest.approx(2.5, abs=0.02)
    assert np.median([c["amplitude_deg"] for c in cyc]) == pytest.approx(math.degrees(0.01), rel=0.05)


@pytest.fixture(scope="module")
def spec8(paper_spec):
    return paper_spec.with_values(MT=8.0)


@pytest.mark.slow
def test_sine_study_furls_and_returns(spec8):
    res = D.sine_study(spec8, 10.0, [0.5, 2.0], 50.0, duration=100.0)
    small, big = res["runs"]
    assert small["events"] == []  # 10.5 m/s peak stays below the onset (~10.9 m/s)
    assert len(big["events"]) == 2
    for e in big["events"]:
        assert e["wind_onset_mps"] > e["wind_return_mps"]  # dynamic hysteresis
        assert e["peak_furl_deg"] > 30.0 and e["enter_s"] > 0.0 and e["return_s"] > 0.0
    m = [q for q in res["modes"] if q["tail_held_period_s"] is not None]
    assert len(m) > 4
    periods = [q["tail_held_period_s"] for q in m]
    assert all(a > b for a, b in zip(periods, periods[1:]))  # the yaw mode stiffens with wind speed
    assert all(q["tail_held_damping_ratio"] > 0.0 for q in m)


def test_wind_study_calm_and_reproducible(spec8):
    calm = D.wind_study(spec8, parse_wind_spec("constant:6"), 60.0)
    s = calm["summary"]
    assert s["time_fraction_furled"] == 0.0 and s["furl_events"] == 0
    assert s["yaw_rate_abs_max_dps"] < 0.5
    turb = [D.wind_study(spec8, parse_wind_spec("turbulent:12,0.15,2"), 120.0, realisations=2) for _ in range(2)]
    assert turb[0]["per_realisation"] == turb[1]["per_realisation"]
    a, b = turb[0]["per_realisation"]
    assert a != b  # two realisations differ
    assert turb[0]["summary"]["furl_events"] > 0
    assert 0.0 < turb[0]["summary"]["time_fraction_furled"] < 1.0
    assert turb[0]["summary"]["mean_power_w"] < turb[0]["summary"]["mean_power_ideal_w"]


def test_cli_dynamic(capsys, tmp_path):
    assert main(["dynamic", "--set", "MT=8", "--dv", "1,2", "--duration", "60", "--json", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["dv"] for r in d["runs"]] == [1.0, 2.0] and d["v0"] == 10.0 and d["period_s"] == 50.0
    assert d["modes"]
    for name in ("dynamic_timelines.csv", "dynamic_timelines.png", "dynamic_oscillations.png"):
        assert (tmp_path / name).stat().st_size > 100
    assert main(["dynamic", "--wind", "turbulent:11,0.1,1", "--duration", "60", "--json", "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"time_fraction_furled", "furl_events", "yaw_rate_rms_dps", "yaw_rate_del_dps"} <= set(d["summary"])
    assert main(["dynamic", "--dv", "20", "--no-progress"]) == 2
    assert "--dv" in capsys.readouterr().err
    assert main(["dynamic", "--wind", "nope:1", "--no-progress"]) == 2
    assert main(["dynamic", "--set", "MT", "--no-progress"]) == 2
