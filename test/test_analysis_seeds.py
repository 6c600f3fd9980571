"""`dynamic --bins --seeds K` and `energy --turbulence TI --seeds K`: K seeds per wind bin, the spread over them."""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin.analysis import dynamic as D
from furl_twin.cli.main import main
from paths import PAPER_CONFIG

PAPER = str(PAPER_CONFIG)


def test_spread_of_seed_values():
    s = D.spread([1.0, 3.0, None, 2.0])
    assert s == {"mean": 2.0, "std": pytest.approx(1.0), "min": 1.0, "max": 3.0, "n": 3}
    assert D.spread([None]) is None


def test_dynamic_bins_give_per_bin_statistics_over_the_seeds(tmp_path, capsys):
    assert main(["dynamic", "--config", PAPER, "--bins", "8,13", "--ti", "0.16", "--seeds", "3", "--duration", "40",
                 "--no-progress", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [b["wind_mps"] for b in d["bins"]] == [8.0, 13.0] and d["seeds"] == 3
    for b in d["bins"]:
        assert len(b["per_seed"]) == 3
        p = [r["mean_power_w"] for r in b["per_seed"]]
        q = b["spread"]["mean_power_w"]
        assert q["mean"] == pytest.approx(np.mean(p)) and q["min"] == min(p) and q["max"] == max(p)
        assert q["std"] > 0.0  # the seeds differ
    hi = d["bins"][1]["spread"]
    assert hi["time_fraction_furled"]["mean"] > d["bins"][0]["spread"]["time_fraction_furled"]["mean"]
    assert (tmp_path / "dynamic_bins.png").stat().st_size > 5000


def test_dynamic_wind_seeds_report_their_spread(tmp_path, capsys):
    assert main(["dynamic", "--config", PAPER, "--wind", "turbulent:12,0.15,2", "--seeds", "3", "--duration", "40",
                 "--no-progress", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    s = d["spread"]["yaw_rate_rms_dps"]
    vals = [r["yaw_rate_rms_dps"] for r in d["per_realisation"]]
    assert s["n"] == 3 and s["min"] == min(vals) and s["max"] == max(vals)
    assert (tmp_path / "dynamic_seeds.png").exists()


def test_energy_in_turbulence_over_seeds(tmp_path, capsys):
    assert main(["energy", "--config", PAPER, "--turbulence", "0.16", "--seeds", "2", "--duration", "30",
                 "--wind", "6:14:4", "--mean", "6", "--no-progress", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [b["wind_mps"] for b in d["bins"]] == [6.0, 10.0, 14.0]
    a = d["aep"][0]["aep_kwh"]
    assert a["n"] == 2 and a["min"] <= a["mean"] <= a["max"] and a["mean"] > 0.0
    assert d["aep"][0]["aep_ideal_kwh"] >= a["min"]
    assert (tmp_path / "power_curves_turbulence.png").stat().st_size > 5000


@pytest.mark.parametrize("argv, why", [
    (["dynamic", "--bins", "8", "--wind", "constant:8"], "--bins"),
    (["energy", "--turbulence", "0.1", "--param", "MT", "--values", "6,8"], "--turbulence"),
    (["energy", "--turbulence", "0.1", "--wind", "6:6:1"], "--wind"),
])
def test_bad_seed_study_options_are_one_line(argv, why, capsys):
    assert main([argv[0], "--config", PAPER, *argv[1:], "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1
