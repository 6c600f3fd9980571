"""Energy: Weibull site, the hysteresis probability against a simulated wind, AEP bounds, the CLI."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from furl_twin.analysis import cases as C
from furl_twin.analysis.energy import aep, furled_probability, power_curves, weibull_pdf, weibull_scale
from furl_twin.analysis.sweep import sweep
from furl_twin.cli.main import main


def test_weibull_pdf_normalised_with_the_given_mean():
    v = np.linspace(0.0, 60.0, 20001)
    for mean, k in ((6.0, 2.0), (8.0, 3.0)):
        f = weibull_pdf(v, mean, k)
        assert np.trapezoid(f, v) == pytest.approx(1.0, abs=1e-4)
        assert np.trapezoid(v * f, v) == pytest.approx(mean, rel=1e-4)
    assert weibull_scale(6.0, 2.0) == pytest.approx(6.0 * 2.0 / math.sqrt(math.pi))


def test_hysteresis_probability_matches_a_simulated_wind():
    """h(v) from the OU scale function against a Gaussian-copula AR(1) wind through the hysteresis relay."""
    mean, k, a, b = 7.0, 2.0, 9.0, 11.0
    rng = np.random.default_rng(1)
    chains, steps, burn, rho = 3000, 5000, 2000, 0.999  # small steps: close to a continuous path
    z = rng.standard_normal(chains)
    state = z > 0.0
    vs, fs = [], []
    scale = weibull_scale(mean, k)
    for i in range(steps):
        z = rho * z + math.sqrt(1.0 - rho * rho) * rng.standard_normal(chains)
        v = scale * (-np.log(stats.norm.sf(z))) ** (1.0 / k)
        state = np.where(v >= b, True, np.where(v <= a, False, state))
        if i >= burn and i % 10 == 0:
            vs.append(v)
            fs.append(state.copy())
    v, furled = np.concatenate(vs), np.concatenate(fs)
    for lo, hi in ((9.2, 9.6), (9.8, 10.2), (10.4, 10.8)):
        sel = (v > lo) & (v < hi)
        sim = furled[sel].mean()
        theory = furled_probability(v[sel], a, b, mean, k).mean()
        # a discrete-time path overshoots the band edges: a bias of a few percent (it shrinks with the step)
        assert abs(sim - theory) < 0.06, (lo, hi, sim, theory)
    h = furled_probability(np.array([8.0, 9.5, 10.5, 12.0]), a, b, mean, k)
    assert h[0] == 0.0 and h[-1] == 1.0 and 0.0 < h[1] < h[2] < 1.0


@pytest.fixture(scope="module")
def pcs(paper_spec):
    grid = C.parse_wind("4:25:0.25")
    cases = C.make_cases(paper_spec, "beta_deg", [-2.0, 2.0])
    res = sweep(cases, grid, method="continuation", tc=False)
    return power_curves(res.curves, cases, grid, res.dt)


def test_aep_bounds_and_design_cost(pcs):
    rows = [aep(pc, 6.0) for pc in pcs]
    for r in rows:
        assert r["aep_ideal_kwh"] > r["aep_up_kwh"] >= r["aep_kwh"] >= r["aep_down_kwh"] > 0.0
        assert 0.0 < r["loss_vs_ideal_pct"] < 100.0
    minus, plus = rows
    assert minus["hysteresis_cost_kwh"] > plus["hysteresis_cost_kwh"]  # beta < 0: larger hysteresis, costlier
    for pc in pcs:
        below = pc.wind_up < (pc.v_exit or 0.0) - 0.5
        assert np.allclose(pc.power_up[below], pc.power_ideal[below], rtol=0.05)
        assert pc.power_ideal[-1] > 2.0 * pc.power_up[-1]  # furled at high wind: the rotor sheds power


def test_cli_energy_json(capsys, tmp_path):
    code = main(["energy", "--param", "MT", "--values", "8,13", "--mean", "5,7", "--wind", "4:20:0.5", "--json",
                 "--no-progress", "--out", str(tmp_path)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["rows"]) == 4
    r = {(x["value"], x["mean_mps"]): x for x in d["rows"]}
    assert r[(8.0, 7.0)]["aep_kwh"] < r[(13.0, 7.0)]["aep_kwh"]  # a light tail furls early and loses energy
    assert {"aep_ideal_kwh", "aep_up_kwh", "aep_down_kwh", "aep_kwh", "loss_vs_ideal_pct"} <= set(d["rows"][0])
    for name in ("energy.csv", "power_curves.csv", "power_curves.png"):
        assert (tmp_path / name).stat().st_size > 100
    assert main(["energy", "--mean", "0", "--no-progress"]) == 2
    assert "--mean" in capsys.readouterr().err
