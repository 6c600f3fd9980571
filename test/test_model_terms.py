"""What the twin asks of its models instead of naming them: the files above the model layer that
build, check and step a turbine compare no model choice with a model name, the twin's stability
limit takes each chosen model's own terms, and a live change builds the geometry once."""
from __future__ import annotations

import ast
import math

import pytest

from furl_twin import schema
from furl_twin.model import geometry, registry
from furl_twin.sim import twin as twin_mod
from furl_twin.sim.twin import Twin
from paths import REPO

MODEL_NAMES = {c.name for c in registry.COMPONENTS}


def _model_comparisons(path):
    """(line, text) of each comparison of a model choice (a field of registry.MODEL_FIELDS) with a model name."""
    src = path.read_text()
    found = []
    for node in ast.walk(ast.parse(src)):
        if not isinstance(node, ast.Compare):
            continue
        parts = [node.left, *node.comparators]
        strings = {n.value for p in parts for n in ast.walk(p) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
        if strings & MODEL_NAMES and strings & set(registry.MODEL_FIELDS):
            found.append((node.lineno, ast.get_source_segment(src, node)))
    return found


@pytest.mark.parametrize("rel", ["furl_twin/sim/twin.py", "furl_twin/io/config.py", "furl_twin/io/tables.py",
                                 "furl_twin/schema.py", "furl_twin/sim/runner.py", "furl_twin/analysis/replay.py",
                                 "furl_twin/analysis/steady.py", "furl_twin/analysis/observer.py",
                                 "furl_twin/analysis/hub_moments.py", "furl_twin/io/rerun_export.py"])
def test_no_model_is_named_where_models_are_used(rel):
    assert _model_comparisons(REPO / rel) == []


def test_the_comparison_finder_finds_one():
    """The check above can fail: the base revision's twin compared rotor_model with 'free_speed'."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "x.py"
        f.write_text('def f(v):\n    return v["rotor_model"] != "free_speed"\n')
        assert _model_comparisons(f) == [(2, 'v["rotor_model"] != "free_speed"')]


def test_the_chosen_models_and_their_degrees_of_freedom(swrt_spec, paper_spec):
    names = {(c.choice, c.name) for c in schema.models(swrt_spec.values)}
    assert ("blade_flap", "spring_hinge") in names and ("rotor_model", "free_speed") in names
    assert all(c.choice != "blade_flap" for c in schema.models(paper_spec.values))  # no skewed rotor, no blade model
    assert schema.dofs(swrt_spec.values) == {"rotor_speed"} and schema.dofs(paper_spec.values) == frozenset()


def test_the_stability_limit_takes_each_models_own_terms(swrt_spec):
    """The flapping blades' yaw damping, the free rotor's and the generator table's torque slopes
    enter the step limit through their models; rigid blades add none."""
    tw = Twin(swrt_spec)
    v = tw.values[0]
    g = geometry.from_values(v)
    (damping, name, what), = tw._yaw_damping(v, g)
    assert damping > 0.0 and name == "blade_flap_inertia" and "flapping blades" in what
    rigid = dict(v, blade_flap="rigid")
    assert tw._yaw_damping(rigid, g) == []
    inertia, slope, field = tw._rotor_speed(v)
    assert (inertia, field) == (v["J_rot"], "J_rot") and slope > 0.0
    lim = tw._stability_limits(v, g)
    assert lim["rotor"] == pytest.approx(twin_mod.RK4_REAL_LIMIT * v["J_rot"] / slope)
    assert math.isfinite(lim["vane"]) and tw._rotor_speed(dict(v, rotor_model="fixed_tsr")) is None


def test_a_live_change_builds_the_geometry_once(paper_spec, monkeypatch):
    tw = Twin(paper_spec)
    calls = []
    real = geometry.from_values
    monkeypatch.setattr(geometry, "from_values", lambda v: calls.append(1) or real(v))
    tw.set_params({"vane_area": paper_spec.values["vane_area"] * 1.01})
    assert len(calls) == 1
