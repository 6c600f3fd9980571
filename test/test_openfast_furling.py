"""The SWRT twin (config/swrt.yaml) against OpenFAST v5 in winds that furl it (issue 8's targets).

Met targets are plain tests; the unmet ones are strict xfails, so that the day the model meets them
the suite says so (docs/validation.md §2, "Winds that furl it", says why they are not met)."""
from __future__ import annotations

import importlib.util
import math

import pytest

from furl_twin.io.config import load_config
from paths import REPO

_spec = importlib.util.spec_from_file_location("validate_furling", REPO / "scripts" / "validate_furling.py")
vf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vf)

UNMET = "issue 8: above 19 m/s the twin's rotor still makes ~60 N·m less misaligning yaw moment than OpenFAST's"


@pytest.fixture(scope="module")
def spec():
    return load_config(REPO / "config" / "swrt.yaml")


@pytest.fixture(scope="module")
def ramp(spec):
    of, tw = vf.openfast_ramp(), vf.twin_ramp(spec)
    return vf.crossings(of["t"], of["v"], of["furl"]), vf.crossings(tw["t"], tw["v"], tw["furl"])


def _steady_close(spec, v):
    of, tw = vf.openfast_steady(v), vf.twin_steady(spec, v)
    assert abs(tw["yaw"] - of["yaw"]) <= 1.5, (v, tw, of)
    assert abs(tw["furl"] - of["furl"]) <= 2.0, (v, tw, of)
    assert abs(tw["rpm"] / of["rpm"] - 1.0) <= 0.05, (v, tw, of)


@pytest.mark.parametrize("v", [8, 12, 16])
def test_steady_up_to_furling(spec, v):
    _steady_close(spec, v)


@pytest.mark.xfail(strict=True, reason=UNMET)
@pytest.mark.parametrize("v", [20, 24])
def test_steady_furling(spec, v):
    _steady_close(spec, v)


def test_openfast_ramp_crossings_as_its_readme_says(ramp):
    of = ramp[0]
    assert of[5.0][0] == pytest.approx(16.82, abs=0.01) and of[5.0][1] == pytest.approx(16.48, abs=0.01)
    assert of[10.0][0] == pytest.approx(18.36, abs=0.01) and of[20.0][1] == pytest.approx(22.46, abs=0.01)


@pytest.mark.xfail(strict=True, reason=UNMET)
@pytest.mark.parametrize("threshold", [5.0, 10.0, 20.0])
def test_ramp_crossings(ramp, threshold):
    of, tw = ramp
    for k in (0, 1):
        assert not math.isnan(tw[threshold][k])
        assert abs(tw[threshold][k] - of[threshold][k]) <= 0.5
