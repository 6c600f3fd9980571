"""The paper's qualitative findings that do not depend on its unknown rotor, on config/paper.yaml.

Both methods, over the paper's parameter ranges (Table 3): hysteresis with v_exit < v_enter for
every value; v_enter grows with MT, gamma, L2 and L3; beta < 0 gives a jump and a larger
hysteresis than beta > 0; L1 changes v_enter little.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin.analysis.roadmap import PAPER_RANGES, markdown, roadmap
from furl_twin.cli.main import main


@pytest.fixture(scope="module", params=["transient", "continuation"])
def rm(request, paper_spec):
    return roadmap(paper_spec, method=request.param)


def _row(rm, name):
    return next(r for r in rm.rows if r.param == name)


@pytest.mark.slow
def test_every_value_has_hysteresis(rm):
    assert [r.param for r in rm.rows] == list(PAPER_RANGES)
    for r in rm.rows:
        assert len(r.values) >= 7
        for v, a, b, tr in zip(r.values, r.v_enter, r.v_exit, r.transitions):
            assert a is not None, (r.param, v)
            if "trapped" in tr:
                continue
            assert b is not None and b < a, (r.param, v, a, b)


@pytest.mark.parametrize("name", ["MT", "gamma_deg", "L2", "L3"])
def test_v_enter_grows_with(rm, name):
    r = _row(rm, name)
    ve = np.array(r.v_enter, dtype=float)
    assert r.dv_enter_dparam > 0.0
    assert np.all(np.diff(ve) >= -1e-9), (name, ve)
    assert ve[-1] - ve[0] > 0.3


def test_negative_beta_jumps_with_more_hysteresis(rm):
    r = _row(rm, "beta_deg")
    neg = [(h, t) for v, h, t in zip(r.values, r.hysteresis, r.transitions) if v < 0]
    pos = [h for v, h in zip(r.values, r.hysteresis) if v > 0]
    assert all(t.startswith("jump") for _, t in neg)
    h = dict(zip(r.values, r.hysteresis))
    for b in (1.0, 2.0, 4.0):  # mirror pairs; a 0.25 m/s grid may tie the closest one
        assert h[-b] is not None and h[-b] >= h[b] - 1e-9
    assert h[-2.0] > h[2.0] and h[-4.0] > h[4.0]
    assert np.mean([x for x, _ in neg if x is not None]) > np.mean(pos)


def test_l1_changes_v_enter_little(rm):
    l1 = _row(rm, "L1")
    mt = _row(rm, "MT")
    spread = max(l1.v_enter) - min(l1.v_enter)
    assert spread < 0.3
    assert spread < 0.25 * (max(mt.v_enter) - min(mt.v_enter))


def test_markdown_table(rm):
    md = markdown(rm, "t")
    assert md.count("\n| MT | 7..14 kg (8) |") == 1 and md.count("\n| MT | 13 |") == 1
    assert "| parameter | value |" in md


def test_cli_roadmap_json_rows(tmp_path, capsys):
    code = main(["roadmap", "--method", "continuation", "--only", "MT,L1", "--range", "MT=8:13:1",
                 "--wind", "8:16:0.25", "--json", "--no-progress", "--out", str(tmp_path)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["param"] for r in d["rows"]] == ["MT", "L1"]
    for r in d["rows"]:
        assert {"param", "dv_enter_dparam", "dv_exit_dparam", "hysteresis_min", "hysteresis_max", "transition"} <= set(r)
    assert d["rows"][0]["values"] == [8.0, 9.0, 10.0, 11.0, 12.0, 13.0]
    assert 0.3 < d["rows"][0]["dv_enter_dparam"] < 1.0  # m/s per kg
    for name in ("roadmap.md", "roadmap.csv", "roadmap_curves.csv", "roadmap.png", "roadmap_MT.png", "roadmap_L1.png"):
        assert (tmp_path / name).stat().st_size > 100


def test_cli_roadmap_errors(capsys):
    assert main(["roadmap", "--only", "XX", "--no-progress"]) == 2
    assert "--only" in capsys.readouterr().err
    assert main(["roadmap", "--range", "MT", "--no-progress"]) == 2
    assert "NAME=LIST" in capsys.readouterr().err
