"""The ensemble's model uncertainty (analysis.model_prior): draws in bounds, reproducible, and a band they change."""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin import schema
from furl_twin.analysis import ensemble as E
from furl_twin.analysis import model_prior as MP
from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.cli.main import main
from furl_twin.io.config import load_config
from paths import PAPER_CONFIG
from test_compare_ensemble import turbulent_bag  # noqa: F401  (the module's fixture)

PAPER = str(PAPER_CONFIG)


def test_prior_draws_are_within_their_bounds_and_reproducible_by_seed():
    values = load_config(PAPER).values
    priors = MP.applicable(values)
    assert {p.name for p in priors} >= {"thrust_scale", "vane_lift_scale", "furl_viscous", "J_gy", "J_ot", "MT"}
    a = MP.draws(values, range(200), seed=3)
    assert a == MP.draws(values, range(200), seed=3)
    assert a[17:40] == MP.draws(values, range(17, 40), seed=3)  # a member's draws do not depend on its group
    assert a != MP.draws(values, range(200), seed=4)
    for p in priors:
        x = np.array([d[p.name] for d in a])
        f = schema.field(p.name)
        nominal = values[p.name]
        if nominal == 0.0:
            assert np.all(x == 0.0)  # an absent friction is not invented
            continue
        lo, hi = sorted((p.lo * nominal, p.hi * nominal))
        assert np.all((x >= lo) & (x <= hi)) and f.lo <= x.min() and x.max() <= f.hi
        assert x.max() - x.min() > 0.8 * (hi - lo)  # the draws span the range
        assert not f.tables


def test_every_prior_names_a_schema_field_with_a_reason():
    for p in MP.PRIOR:
        assert schema.field(p.name) is not None and 0.0 < p.lo < 1.0 < p.hi and len(p.why) > 20


def test_the_prior_changes_the_band_and_members_differ(turbulent_bag):  # noqa: F811
    m, spec = MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER)
    none = E.ensemble(m, spec, 6, model_uncertainty="none")
    prior = E.ensemble(m, spec, 6, model_uncertainty="prior")
    assert prior.summary["model_uncertainty"]["mode"] == "prior" and none.summary["model_uncertainty"]["fields"] == []
    furl = prior.members["furl"]
    assert all(np.max(np.abs(furl[0] - furl[j])) > 1e-3 for j in range(1, furl.shape[0]))
    assert not np.allclose(furl, none.members["furl"], atol=1e-6)
    assert not np.allclose(prior.bands["furl"].hi, none.bands["furl"].hi, atol=1e-6)  # the band changes


def test_the_prior_alone_spreads_a_ramp_and_none_collapses_it(tmp_path):
    bag = tmp_path / "ramp.mcap"
    assert main(["run", "--config", PAPER, "--wind", "ramp:8,14,40", "--duration", "40", "--rate", "20",
                 "--out", str(bag)]) == 0
    m, spec = MeasuredTrace.from_bag(bag), load_config(PAPER)
    none = E.ensemble(m, spec, 4, model_uncertainty="none").summary["furl"]["mean_band_width_deg"]
    prior = E.ensemble(m, spec, 4, model_uncertainty="prior")
    assert none <= 0.5 and prior.summary["field"]["sigma_mps"][0] < 1e-3  # no wind spread: the width is the model's own
    assert prior.summary["furl"]["mean_band_width_deg"] > max(0.1, 2.0 * none)


@pytest.mark.slow
def test_compare_model_uncertainty_flag_json_and_bad_value(turbulent_bag, tmp_path, capsys):  # noqa: F811
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "n"), "--ensemble", "3",
                 "--model-uncertainty", "none", "--no-rrd", "--no-bag", "--json"]) == 0
    e = json.loads(capsys.readouterr().out)["ensemble"]
    assert e["model_uncertainty"] == {"mode": "none", "fields": []} and e["members"] == 3
    assert "own uncertainty in the band: none" in (tmp_path / "n" / "report.md").read_text()
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "furl_twin", "compare", str(turbulent_bag), "--config", PAPER, "--ensemble", "3",
                        "--model-uncertainty", "exact"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--model-uncertainty" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    with pytest.raises(CompareError, match="--model-uncertainty"):
        E.ensemble(MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER), 3, model_uncertainty="exact")


def test_the_cli_choices_are_the_modes():
    import argparse

    from furl_twin.cli import cmd_compare

    p = argparse.ArgumentParser()
    cmd_compare.add_arguments(p)
    act = next(a for a in p._actions if a.dest == "model_uncertainty")
    assert tuple(act.choices) == MP.MODES and act.default == "none"


@pytest.mark.slow
def test_prior_members_run_alike_in_process_and_in_local_processes(turbulent_bag):  # noqa: F811
    from furl_twin.analysis.parallel import LocalProcesses

    m, spec = MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER)
    a = E.ensemble(m, spec, 4, model_uncertainty="prior")
    ex = LocalProcesses(2)
    try:
        b = E.ensemble(m, spec, 4, executor=ex, model_uncertainty="prior")
    finally:
        ex.close()
    assert np.allclose(a.members["furl"], b.members["furl"], atol=1e-9)
