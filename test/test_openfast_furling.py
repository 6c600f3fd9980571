"""The SWRT twin (config/swrt.yaml) against OpenFAST v5 in winds that furl it (issue 8's targets,
all met: docs/validation.md §2, "Winds that furl it")."""
from __future__ import annotations

import importlib.util
import math

import pytest

from paths import REPO

_spec = importlib.util.spec_from_file_location("validate_furling", REPO / "scripts" / "validate_furling.py")
vf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vf)


@pytest.fixture(scope="module")
def spec(swrt_spec):
    """The session's config/swrt.yaml (conftest)."""
    return swrt_spec


@pytest.fixture(scope="module")
def ramp(spec):
    of, tw = vf.openfast_ramp(), vf.twin_ramp(spec)
    return vf.crossings(of["t"], of["v"], of["furl"]), vf.crossings(tw["t"], tw["v"], tw["furl"])


def _steady(spec, v):
    return vf.openfast_steady(v), vf.twin_steady(spec, v)


@pytest.mark.parametrize("v", [8, 12, 16, 20, 24])
def test_steady_furl(spec, v):
    of, tw = _steady(spec, v)
    assert abs(tw["furl"] - of["furl"]) <= 2.0, (v, tw, of)


@pytest.mark.parametrize("v", [8, 12, 16, 20, 24])
def test_steady_yaw(spec, v):
    of, tw = _steady(spec, v)
    assert abs(tw["yaw"] - of["yaw"]) <= 1.5, (v, tw, of)


@pytest.mark.parametrize("v", [8, 12, 16, 20, 24])
def test_steady_rotor_speed(spec, v):
    """Above 19 m/s the generator is unloaded and the rotor runs at its aerodynamic runaway speed:
    within 5 % only with AeroDyn's element loads (UnsteadyAero's steady state, the held tip node)."""
    of, tw = _steady(spec, v)
    assert abs(tw["rpm"] / of["rpm"] - 1.0) <= 0.05, (v, tw, of)


def test_openfast_ramp_crossings_as_its_readme_says(ramp):
    of = ramp[0]
    assert of[5.0][0] == pytest.approx(16.82, abs=0.01) and of[5.0][1] == pytest.approx(16.48, abs=0.01)
    assert of[10.0][0] == pytest.approx(18.36, abs=0.01) and of[20.0][1] == pytest.approx(22.46, abs=0.01)


@pytest.mark.parametrize("threshold, way", [(5.0, 0), (5.0, 1), (10.0, 0), (10.0, 1), (20.0, 0), (20.0, 1)])
def test_ramp_crossings(ramp, threshold, way):
    """Furl crosses each threshold within 0.5 m/s of OpenFAST's wind speed, on the way up (0) and down (1)."""
    of, tw = ramp
    assert not math.isnan(tw[threshold][way])
    assert abs(tw[threshold][way] - of[threshold][way]) <= 0.5, (threshold, way, tw[threshold], of[threshold])
