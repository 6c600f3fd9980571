"""Steady-state sweeps on config/paper.yaml: both methods, their agreement, the contract, friction, Ctrl-C."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from furl_twin.analysis import cases as C
from furl_twin.analysis.progress import StopFlag
from furl_twin.analysis.steady import Steady
from furl_twin.analysis.sweep import sweep
from furl_twin.analysis.transient import Program, run_programs
from furl_twin.cli.main import main

GRID = C.parse_wind("6:20:0.25")


@pytest.fixture(scope="module")
def both(paper_spec):
    cases = C.make_cases(paper_spec, "MT", [8.0, 13.0])
    return (sweep(cases, GRID, method="transient", tc=False),
            sweep(cases, GRID, method="continuation", tc=False))


def test_methods_agree_on_thresholds(both):
    """The issue's check: transient and continuation agree on v_enter / v_exit within 0.25 m/s."""
    tr, co = both
    for a, b in zip(tr.curves, co.curves):
        assert a.v_enter is not None and b.v_enter is not None
        assert a.v_exit is not None and b.v_exit is not None
        assert abs(a.v_enter - b.v_enter) <= 0.25, (a.value, a.v_enter, b.v_enter)
        assert abs(a.v_exit - b.v_exit) <= 0.25, (a.value, a.v_exit, b.v_exit)
        # a grid value is the first grid speed at or past the exact crossing
        assert a.v_enter >= b.v_enter - 1e-9 and a.v_exit >= b.v_exit - 1e-9


def test_paper_onset_and_hysteresis(both):
    """MODEL_NOTES calibration targets: ~10.5 / 9.5 m/s at 8 kg, ~14 m/s at 13 kg, hysteresis ~1-1.8 m/s."""
    tr, co = both
    c8, c13 = co.curves
    assert 10.0 < c8.v_enter < 11.5 and 9.0 < c8.v_exit < 10.3
    assert 13.0 < c13.v_enter < 14.8
    for c in tr.curves + co.curves:
        assert 0.8 < c.hysteresis < 2.0
        assert c.transition.startswith("jump")


def test_continuation_folds_unstable_branch_and_residuals(paper_spec, both):
    _, co = both
    c = co.curves[0]
    kinds = {(f["direction"], f["kind"]) for f in c.folds}
    assert ("up", "max") in kinds and ("down", "min") in kinds
    assert c.unstable.shape[0] > 5
    # the unstable branch lies between the stable ones in furl, at wind speeds of the hysteresis band
    assert np.all((c.unstable[:, 0] > c.v_exit - 0.6) & (c.unstable[:, 0] < c.v_enter + 0.6))
    # grid points are equilibria with the tail sliding on the edge of its band: the static band
    # while it rests on its stop, the sliding band once it moves
    n = len(c.up)
    u = np.column_stack([c.up.yaw, c.up.furl])
    res = []
    for fc in (2.0, 2.0 * paper_spec.values["static_ratio"]):
        st = Steady(paper_spec, [{"MT": 8.0, "furl_coulomb": fc}] * n, slide=np.tile([-1.0, 1.0], (n, 1)))
        res.append(np.abs(st.residual(u, c.up.wind)).max(axis=1))
    assert np.minimum(*res).max() < 1e-6
    assert c.up.ok.all()


def test_unstable_points_have_a_growing_mode(paper_spec, both):
    _, co = both
    c = co.curves[1]
    n = len(c.unstable)
    st = Steady(paper_spec, [{"MT": 13.0}] * n, slide=np.tile([-1.0, 1.0], (n, 1)))
    u, w = c.unstable[:, 1:3], c.unstable[:, 0]
    on_curve = np.abs(st.residual(u, w)).max(axis=1) < 1e-6  # the points of the increasing-wind curve
    inner = on_curve & (np.abs(np.degrees(u[:, 1]) - 20.0) < 15.0)  # well away from the folds
    assert inner.sum() >= 3
    assert np.all(st.eigenvalues(u, w)[inner].real.max(axis=1) > 1e-3)


def test_dry_friction_is_what_widens_the_hysteresis(paper_spec):
    """With the stick-slip law the settled states stay in the stick band: no creep to the frictionless answer."""
    cases = C.make_cases(paper_spec, "furl_coulomb", [0.0, 2.0])
    res = sweep(cases, GRID, tc=False)
    h0, h2 = res.curves[0].hysteresis, res.curves[1].hysteresis
    assert h0 is not None and h2 is not None
    assert h2 >= h0 + 0.5


def test_transient_result_does_not_depend_on_the_batch(paper_spec):
    dt = 0.01
    w = np.concatenate([GRID[::4], GRID[::-4]])
    alone = run_programs(paper_spec, [Program(w, {"MT": 9.0}, 0.0, 0.0, 50.0)], dt)
    batch = run_programs(paper_spec, [Program(w, {"MT": 7.0}, 0.0, 0.0, 50.0), Program(w, {"MT": 9.0}, 0.0, 0.0, 50.0),
                                Program(w[:5], {"MT": 12.0}, 0.0, 0.0, 50.0)], dt)
    assert alone[0].rows == batch[1].rows


def test_stop_keeps_what_is_finished(paper_spec):
    stop = StopFlag()

    def progress(done, total):
        if done >= 20:
            stop.set()

    res = sweep(C.make_cases(paper_spec, None, None), GRID, tc=False, progress=progress, stop=stop)
    c = res.curves[0]
    assert res.interrupted and not c.complete
    assert 20 <= len(c.up) < GRID.size and len(c.down) == 0
    assert np.all(np.diff(c.up.wind) > 0)


def test_tc_near_and_far_from_threshold(paper_spec):
    res = sweep(C.make_cases(paper_spec, None, None), C.parse_wind("12:20:0.5"), tc=True)
    tc = res.curves[0].tc
    assert tc.shape[0] >= 5
    assert tc[0, 1] > tc[-1, 1]  # slower just above the threshold than well above it
    assert np.all(tc[:, 1] > 0)


def test_cli_sweep_json_contract(tmp_path, capsys):
    code = main(["sweep", "--param", "MT", "--values", "8,13", "--wind", "9:16:0.5", "--json", "--workers", "1",
                 "--no-progress", "--out", str(tmp_path)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["curves"]) == 2
    for c in d["curves"]:
        assert {"param", "value", "v_enter", "v_exit", "hysteresis", "up", "down", "tc"} <= set(c)
        assert c["param"] == "MT"
        assert all(len(p) == 3 for p in c["up"] + c["down"])
        assert all(len(p) == 2 for p in c["tc"])
        assert c["up"][0][0] == 9.0 and c["down"][0][0] == 16.0
        assert math.isclose(c["hysteresis"], c["v_enter"] - c["v_exit"], abs_tol=1e-6)
    for name in ("sweep_curves.csv", "sweep_summary.csv", "sweep_tc.csv", "sweep_yaw_furl.png", "sweep_tc.png",
                 "sweep_thresholds.png"):
        assert (tmp_path / name).stat().st_size > 100


@pytest.mark.parametrize("argv, needle", [
    (["--param", "MT", "--values=-1"], "MT"),
    (["--param", "nope", "--values", "1"], "nope"),
    (["--param", "MT"], "--values"),
    (["--values", "1,2"], "--param"),
    (["--wind", "4:3:1"], "--wind"),
    (["--wind", "4,5"], "--wind"),
    (["--param", "rotor_model", "--values", "1"], "numeric"),
    (["--method", "continuation", "--param", "L3", "--values", "0.01"], "L3"),
])
def test_cli_sweep_errors_are_one_line(argv, needle, capsys):
    assert main(["sweep", "--no-progress", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err and "Traceback" not in err
