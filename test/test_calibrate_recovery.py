"""`furl-twin calibrate` recovers known parameters from a bag the twin made with perturbed values."""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin.analysis import calibrate as K
from furl_twin.cli.main import main
from furl_twin.io.bag import write_run_bag
from furl_twin.io.config import load_config, read_values
from furl_twin.wind.spec import parse_wind_spec
from furl_twin.sim.runner import run
from furl_twin.sim.twin import Twin
from paths import PAPER_CONFIG, REPO, SWRT_CONFIG

PAPER = str(PAPER_CONFIG)
FIELD = REPO / "bags" / "field_wind.csv"
TRUE = {"a_shift": 0.14, "thrust_scale": 0.9, "furl_coulomb": 2.6, "wake_depth": 0.45}


@pytest.fixture(scope="module")
def perturbed_bag(tmp_path_factory, paper_spec):
    """The paper turbine with TRUE values in the 10-minute field wind, recorded at 20 Hz."""
    assert all(abs(paper_spec.values[k] / v - 1.0) > 0.08 for k, v in TRUE.items())  # really perturbed
    twin = Twin(paper_spec, 1, [TRUE])
    o = run(twin, parse_wind_spec(f"log:{FIELD}"), 600.0, rate_hz=20.0).out
    bag = tmp_path_factory.mktemp("cal") / "perturbed.mcap"
    force = np.column_stack([o.force_x[:, 0], o.force_y[:, 0], o.force_z[:, 0]])
    write_run_bag(bag, o.t, o.wind[:, 0], o.yaw[:, 0], o.furl[:, 0], o.yaw_rate[:, 0], o.furl_rate[:, 0],
                  o.yaw_moment[:, 0], o.furl_moment[:, 0], force)
    return bag


@pytest.mark.slow
def test_recovers_perturbed_parameters_within_5_percent(perturbed_bag, paper_spec, tmp_path, capsys):
    out = tmp_path / "fitted.yaml"
    assert main(["calibrate", str(perturbed_bag), "--config", PAPER, "--params", "a,thrust_scale,furl_coulomb,wake_depth",
                 "-o", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    for name, true in TRUE.items():
        p = res["params"][name]
        assert abs(p["fitted"] / true - 1.0) < 0.05, (name, p["fitted"], true)
        assert not p["at_bound"]
    held = res["held_out"]
    for j in ("yaw", "furl"):
        assert held["after"][j]["rmse_deg"] < 0.25 * held["before"][j]["rmse_deg"]
    assert res["train"]["cost_after"] < 1e-3 * res["train"]["cost_before"]
    assert res["held_out"]["interval_s"][0] == pytest.approx(420.0, abs=0.1)
    # the written config loads, carries the fitted values and keeps the rest
    v = read_values(out)
    for name in TRUE:
        assert v[name] == res["params"][name]["fitted"]
    assert v["MT"] == read_values(PAPER)["MT"]
    assert load_config(out).values["blade_file"] == paper_spec.values["blade_file"]
    text = out.read_text()
    assert "calibrated (was 0.11" in text and "perturbed.mcap" in text
    assert res["output"] == str(out.resolve())


def test_text_output_and_refusing_to_overwrite(perturbed_bag, tmp_path, capsys):
    out = tmp_path / "f.yaml"
    args = ["calibrate", str(perturbed_bag), "--config", PAPER, "--params", "thrust_scale", "-o", str(out),
            "--max-evals", "6", "--train-fraction", "0.3"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "thrust_scale: 1 ->" in text and "held-out" in text
    assert main(args) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert main(args + ["--force"]) == 0


@pytest.mark.parametrize("params, message", [
    ("nope", "unknown parameter 'nope'"),
    ("rotor_model", "only real-valued parameters"),
    ("yaw_coulomb", "the config's value is 0, give bounds as yaw_coulomb=LO:HI"),
    ("a_shift=0.2:0.1", "LO < HI"),
    ("a_shift=0:0.9", "within a_shift's range [0, 0.5]"),
    ("a_shift=x:1", "bounds must be LO:HI numbers"),
    ("a,a_shift", "given twice"),
    ("L1", "does not apply"),
])
def test_bad_parameter_lists_are_one_line_errors(params, message, perturbed_bag, tmp_path, capsys):
    config = SWRT_CONFIG if params == "L1" else PAPER
    assert main(["calibrate", str(perturbed_bag), "--config", str(config), "--params", params,
                 "-o", str(tmp_path / "x.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_bad_options_are_refused(perturbed_bag, tmp_path, capsys):
    base = ["calibrate", str(perturbed_bag), "--config", PAPER, "--params", "a"]
    assert main(base + ["-o", str(tmp_path / "x.txt")]) == 2
    assert main(base + ["-o", str(tmp_path / "x.yaml"), "--train-fraction", "0.99"]) == 2
    assert "out of range [0.05, 0.95]" in capsys.readouterr().err


def test_explicit_bounds_and_a_table_parameter_rebuild_the_spec(perturbed_bag, paper_spec):
    spec = paper_spec
    ps = K.parse_params("yaw_coulomb=0:5,vane_cl_alpha", spec.values)
    assert (ps[0].lower, ps[0].upper, ps[0].table) == (0.0, 5.0, False)
    assert ps[1].table and ps[1].lower == pytest.approx(0.75) and ps[1].upper == pytest.approx(7.0)
    from furl_twin.analysis.trace import MeasuredTrace

    m = MeasuredTrace.from_bag(perturbed_bag)
    part = K._part(m, "train", None, 60.0)
    ev = K.Evaluator(spec, m, part, ps)
    r = ev.residuals([{"yaw_coulomb": 0.0, "vane_cl_alpha": 3.0}, {"yaw_coulomb": 0.0, "vane_cl_alpha": 4.5}])
    assert not np.allclose(r[0], r[1])  # the lift slope reaches the model through rebuilt tables
