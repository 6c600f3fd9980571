"""Calibration improves the held-out error on OpenFAST's SWRT gust and direction-change runs.

It starts from the rigid-blade import of the SWRT deck (`--blade-flap rigid`) with its elements
loaded by the polars (what the import wrote before AeroDyn's element loads, docs/validation.md,
appendix B), whose yaw lacks the damping that flexible blades give: calibration finds it back as effective
inertia and damping (docs/validation.md §3)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from furl_twin.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
FST = ROOT / "reference" / "swrt" / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"
BAGS = [str(ROOT / "bags" / "swrt_edg01.mcap"), str(ROOT / "bags" / "swrt_edc01.mcap")]
PARAMS = "J_gy,yaw_viscous=0:400"


@pytest.fixture(scope="module")
def rigid(tmp_path_factory) -> str:
    from furl_twin.analysis.hub_moments import fit_yaw_gains
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import read_output

    out = tmp_path_factory.mktemp("rigid") / "swrt_rigid.yaml"
    assert main(["import-openfast", str(FST), "-o", str(out), "--blade-flap", "rigid", "--no-fit"]) == 0
    text = out.read_text().replace("skew_airfoil_loads: ua_cycle", "skew_airfoil_loads: table")
    out.write_text(text.replace("skew_end_nodes: aerodyn", "skew_end_nodes: loss"))
    fit = fit_yaw_gains(load_config(out), [read_output(FST.with_suffix(".outb"))])
    gains = (f"    skew_yaw_gain_wake: {fit.gain_wake:.4f}\n    skew_yaw_gain_asymmetry: {fit.gain_asymmetry:.4f}\n"
             f"    skew_inplane_force_gain: {fit.gain_force:.4f}\n")
    text = out.read_text()
    out.write_text(text.replace("    skew_airfoil_loads:", gains + "    skew_airfoil_loads:", 1))
    return str(out)


def _calibrate(bags, tmp_path, capsys, config) -> dict:
    capsys.readouterr()
    assert main(["calibrate", *bags, "--config", config, "--params", PARAMS, "-o", str(Path(config).parent / f"{tmp_path.name}.yaml"),
                 "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("bag", BAGS, ids=["EDG01", "EDC01"])
def test_each_case_alone_improves_its_held_out_part(bag, tmp_path, capsys, rigid):
    res = _calibrate([bag], tmp_path, capsys, rigid)
    h = res["held_out"]
    assert h["after"]["yaw"]["rmse_deg"] < 0.8 * h["before"]["yaw"]["rmse_deg"]
    assert h["after"]["furl"]["rmse_deg"] <= h["before"]["furl"]["rmse_deg"] + 0.01
    assert res["train"]["cost_after"] < res["train"]["cost_before"]


@pytest.mark.slow
def test_both_cases_together_improve_both_held_out_parts(tmp_path, capsys, rigid):
    res = _calibrate(BAGS, tmp_path, capsys, rigid)
    per = res["held_out"]["bags"]
    assert [p["bag"] for p in per] == BAGS
    for p in per:
        assert p["after"]["yaw"]["rmse_deg"] < 0.8 * p["before"]["yaw"]["rmse_deg"], p["bag"]
        assert p["after"]["furl"]["rmse_deg"] <= p["before"]["furl"]["rmse_deg"] + 0.01, p["bag"]
    # the twin's yaw needs more inertia and damping than the imported deck gives (docs/validation.md)
    assert res["params"]["J_gy"]["fitted"] > 1.5 * res["params"]["J_gy"]["initial"]
    assert res["params"]["yaw_viscous"]["fitted"] > 50.0
    # the calibrated config compares better over the two whole runs together
    cal = str(Path(rigid).parent / f"{tmp_path.name}.yaml")
    mse = {rigid: 0.0, cal: 0.0}
    for bag in BAGS:
        for config in (rigid, cal):
            assert main(["compare", bag, "--config", config, "--out", str(tmp_path / "c"), "--force", "--json",
                         "--no-rrd", "--no-bag"]) == 0
            mse[config] += json.loads(capsys.readouterr().out)["yaw"]["rmse_deg"] ** 2
    assert mse[cal] < 0.5 * mse[rigid]
