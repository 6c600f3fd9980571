"""fit-paper: the paper's targets measured on config/paper.yaml, the fit's logic, the command."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from furl_twin.analysis import paper_fit as F
from paths import PAPER_CONFIG, REPO


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "furl_twin", *args], capture_output=True, text=True, cwd=REPO)


@pytest.fixture(scope="module")
def measured(paper_spec):
    return F.evaluate(paper_spec, [{}])[0].by_method


@pytest.mark.parametrize("method", ["continuation", "transient"])
def test_the_met_targets_hold_with_both_methods(measured, method):
    """What config/paper.yaml meets today stays met: v_exit at 8 kg and the slope dv_enter/dM_T."""
    m = measured[method]
    for key in ("v_exit_8kg", "dv_dmt"):
        assert F.BY_KEY[key].status(m[key]) == "met", (key, m[key])
    assert F.BY_KEY["v_enter_8kg"].status(m["v_enter_8kg"]) in ("met", "near")


def test_the_measures_are_the_documented_ones(measured):
    """Continuation: 8 kg 10.87 / 9.53 m/s, 13 kg 13.63 (docs/validation.md §1), trends as tabled there."""
    v = measured["continuation"]
    assert v["v_enter_8kg"] == pytest.approx(10.87, abs=0.03)
    assert v["v_exit_8kg"] == pytest.approx(9.53, abs=0.03)
    assert v["v_enter_13kg"] == pytest.approx(13.63, abs=0.03)
    assert v["hyst_l3"] < 0.0  # the hysteresis grows with L3 here (the paper's falls)
    assert v["hyst_l5_min"] > 0.0  # and falls monotonically with L5
    assert 0.3 < v["yaw_damping"] < 0.6  # a well-damped yaw mode
    assert v["misalignment_low"] == pytest.approx(6.9, abs=0.3)


def test_target_scoring():
    t = F.Target("x", "x", "≈ 1", 1.0, 0.1, 0.3, "m/s")
    assert [t.status(v) for v in (1.05, 1.2, 1.5, None, math.nan)] == ["met", "near", "not met", "not met", "not met"]
    a = F.Target("y", "y", "< 0", 0.0, 0.0, 0.2, "m/s", "at_most")
    assert [a.status(v) for v in (-3.0, 0.1, 0.5)] == ["met", "near", "not met"]


def _linear_world(goal_x: np.ndarray, conflict: bool):
    """A fake evaluator: each target a linear function of the unit inputs, meeting every goal at
    goal_x; with `conflict`, the first two targets want opposite values of the same input."""
    keys = [t.key for t in F.TARGETS]
    units = F.UNKNOWNS

    def value(t: F.Target, i: int, x: np.ndarray) -> float:
        j = 0 if i < 2 else 1 + (i - 2) % (len(units) - 1)  # input 0 drives the first two targets alone
        if conflict and i == 1:
            return t.goal - 2.0 * t.near * (x[0] - goal_x[0] - 0.6)  # wants input 0 where target 0 does not
        lin = t.goal + 2.0 * t.near * (x[j] - goal_x[j])
        return lin if t.kind == "value" else t.goal - 1.0 + 3.0 * t.near * (x[j] - goal_x[j])

    def ev(cands):
        out = []
        for c in cands:
            x = np.array([F._to_unit(u, c[u.name]) for u in units])
            out.append(F.Measured(dict(c), {k: value(F.TARGETS[i], i, x) for i, k in enumerate(keys)}))
        return out
    return ev


def test_the_fit_reaches_a_reachable_optimum(paper_spec):
    goal = np.linspace(0.3, 0.7, len(F.UNKNOWNS))
    res = F.fit(paper_spec, iterations=2, evaluator=_linear_world(goal, False))
    assert res.best.cost() < 1e-6 < res.start.cost()
    x = np.array([F._to_unit(u, res.best.overrides[u.name]) for u in F.UNKNOWNS])
    assert np.allclose(x[:2], goal[:2], atol=1e-6)
    assert all(d["verdict"] == "met" for d in res.verdicts().values())


def test_the_fit_names_conflicting_targets(paper_spec):
    goal = np.linspace(0.3, 0.7, len(F.UNKNOWNS))
    res = F.fit(paper_spec, iterations=2, evaluator=_linear_world(goal, True))
    v = res.verdicts()
    first, second = F.TARGETS[0].key, F.TARGETS[1].key
    assert v[first]["verdict"] in ("conflicts", "near") and v[second]["verdict"] in ("conflicts", "near")
    assert any(second in v[k]["conflicts_with"] or first in v[k]["conflicts_with"] for k in (first, second))
    assert v[F.TARGETS[2].key]["verdict"] == "met"


def test_the_fitted_config_loads_with_its_reasons(paper_spec, tmp_path):
    from furl_twin.io.config import load_config

    goal = np.linspace(0.3, 0.7, len(F.UNKNOWNS))
    res = F.fit(paper_spec, iterations=1, evaluator=_linear_world(goal, False), solo=False)
    out = F.write_config(PAPER_CONFIG, tmp_path / "paper_fitted.yaml", res)
    text = out.read_text()
    for u in F.UNKNOWNS:
        assert u.why.split(":")[0][:30] in text
    spec = load_config(out)
    for u in F.UNKNOWNS:
        assert spec.values[u.name] == pytest.approx(res.best.overrides[u.name], rel=1e-5)


def test_cli_evaluate_only_json():
    r = run_cli("fit-paper", "--evaluate-only", "--json", "--no-progress")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["targets"]) == {t.key for t in F.TARGETS}
    assert d["targets"]["v_exit_8kg"]["status"] == "met"


@pytest.mark.parametrize("args", [("--iterations", "0"), ("--iterations", "x")])
def test_cli_bad_arguments(args):
    r = run_cli("fit-paper", *args)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") <= 2


@pytest.fixture(scope="module")
def fitted():
    from furl_twin.io.config import load_config

    spec = load_config(PAPER_CONFIG.parent / "paper_fitted.yaml")
    return spec, F.evaluate(spec, [{}])[0]


def test_the_fitted_config_stays_inside_its_bounds(fitted):
    spec, _ = fitted
    for u in F.UNKNOWNS:
        assert u.lo <= spec.values[u.name] <= u.hi, u.name


@pytest.mark.parametrize("method", ["continuation", "transient"])
def test_the_fitted_config_meets_what_it_claims(fitted, method):
    """config/paper_fitted.yaml: v_exit at 8 kg and the hysteresis minimum at L4 = 0.2 m met by both
    methods, β = −6° within a quarter m/s of trapped, the L3 trend the paper's way round (docs/validation.md §1)."""
    v = fitted[1].by_method[method]
    for key in ("v_exit_8kg", "hyst_l4_min"):
        assert F.BY_KEY[key].status(v[key]) == "met", (key, v[key])
    assert v["beta_m6_exit"] <= 4.3
    assert v["hyst_l3"] > 0.2


def test_the_yaw_mode_is_damped_by_every_term(paper_spec):
    """The sustained oscillation the paper shows needs a damping the model's terms cannot give: the vane,
    the rotor disk and the bearing each dissipate."""
    d = F.yaw_damping_terms(paper_spec, {})
    assert d["vane"] > 0.0 and d["rotor"] > 0.0 and d["bearing"] == pytest.approx(2.0, rel=1e-3)
    assert d["total"] == pytest.approx(d["vane"] + d["rotor"] + d["bearing"])
    assert d["vane"] > 0.7 * d["total"]


def test_inputs_are_chosen_from_the_catalogue():
    assert F.choose(None) == F.UNKNOWNS and len(F.choose("all")) == len(F.CATALOGUE) > len(F.UNKNOWNS)
    assert [u.name for u in F.choose("k_lower, J_gy")] == ["k_lower", "J_gy"]
    with pytest.raises(F.AnalysisError, match="--inputs: bogus not among"):
        F.choose("bogus")
    r = run_cli("fit-paper", "--inputs", "bogus", "--evaluate-only")
    assert r.returncode == 2 and "--inputs: bogus" in r.stderr and "Traceback" not in r.stderr
