"""Frames and signs (furl_twin/model/frames.py) and the geometry parametrizations."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin import schema
from furl_twin.errors import ConfigError
from furl_twin.model import frames, geometry, registry


def test_meteorological_direction_to_enu():
    np.testing.assert_allclose(frames.wind_velocity(10.0, 270.0), [10.0, 0.0], atol=1e-12)  # westerly blows east
    np.testing.assert_allclose(frames.wind_velocity(10.0, 180.0), [0.0, 10.0], atol=1e-12)  # southerly blows north
    np.testing.assert_allclose(frames.wind_velocity(10.0, 0.0), [0.0, -10.0], atol=1e-12)
    assert frames.heading_to_met_dir(frames.met_dir_to_heading(123.0)) == pytest.approx(123.0)


def test_yaw_error_is_wrapped_to_half_open_interval():
    assert frames.wrap_angle(math.pi) == pytest.approx(math.pi)
    assert frames.wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert frames.yaw_error(math.radians(350.0), [1.0, 0.0]) == pytest.approx(math.radians(-10.0))
    assert frames.yaw_error(0.0, [0.0, 1.0]) == pytest.approx(-math.pi / 2)


def test_paper_parametrization_sits_in_the_nacelle_frame_as_documented():
    g = geometry.from_paper(L1=-0.11, L2=0.033, L3=1.01, L4=0.22, L5=0.11, dL3=0.43, dL4=0.034,
                            beta=math.radians(3.0), gamma=math.radians(18.75))
    np.testing.assert_allclose(g.rotor_center, [-0.22, 0.11, 0.0])
    assert g.hinge[1] == pytest.approx(0.11)  # L1 < 0: on the rotor's side
    assert g.furl_axis[0] > 0 and g.furl_axis[1] < 0  # beta > 0 leans back, gamma > 0 leans away from the rotor
    assert g.tail_radius() == pytest.approx(1.01)
    cm, vane = g.tail_at(math.radians(30.0))
    assert cm[2] > g.tail_cm[2] and cm[1] > g.tail_cm[1]  # folding (psi > 0) swings to +y and lifts


def test_geometry_refuses_impossible_axes():
    with pytest.raises(ConfigError, match="furl axis"):
        geometry.from_points(-0.7, 0.1, 0.5, 0.0, 0.0, 0.3, 0.1, 0.4, 0.0, math.radians(5.0),
                             (1.7, 0.1, 0.3), (2.5, 0.1, 0.3), 0.0, 0.0, 0.0)


def test_registry_names_are_the_schema_choices():
    for choice in ("rotor_model", "rotor_aero", "blade_flap", "wake_model", "generator_model"):
        assert choice in registry.MODEL_FIELDS
        assert set(registry.BY_CHOICE[choice]) == set(schema.BY_NAME[choice].choices)
        for name, comp in registry.BY_CHOICE[choice].items():
            assert comp.name == name and comp.choice == choice
            assert all(schema.BY_NAME[f.name].unit == f.unit for f in comp.fields)  # its own fields, in the schema
    with pytest.raises(ConfigError, match="unknown"):
        registry.component("rotor_model", "magic")


def test_params_pack_takes_the_registry_codes(swrt_spec):
    """The params module's own contract, so it reads its rows: pack writes each model choice's registry
    code into that choice's slot (MODEL_SLOTS)."""
    from furl_twin.model import params as P

    spec = swrt_spec
    row = P.pack(spec.values, geometry.from_values(spec.values), 0.01)
    for choice, slot in P.MODEL_SLOTS.items():
        assert row[slot] == registry.code(choice, spec.values[choice])
    assert registry.code("rotor_model", "free_speed") == 1 and registry.code("blade_flap", "spring_hinge") == 1


def test_the_registry_refuses_shared_codes_and_twice_declared_fields(monkeypatch):
    from furl_twin.model import params as P
    from furl_twin.model.component import Component
    from furl_twin.model.dynamics.lagrange import OUT_NAMES

    registry.check(OUT_NAMES, P.NARGS)
    wake = dict(registry.BY_CHOICE["wake_model"])
    monkeypatch.setitem(registry.BY_CHOICE, "wake_model", {**wake, "toy": Component("wake_model", "toy", 1)})
    with pytest.raises(ConfigError, match="wake_model: two models share a kernel code"):
        registry.check(OUT_NAMES, P.NARGS)
    monkeypatch.setitem(registry.BY_CHOICE, "wake_model", wake)
    depth = schema.BY_NAME["wake_depth"]
    monkeypatch.setattr(registry, "COMPONENTS", registry.COMPONENTS + (Component("wake_model", "toy", 2, "", (depth,)),))
    with pytest.raises(ConfigError, match="field 'wake_depth' is already declared by wake_model 'parabolic'"):
        registry.check(OUT_NAMES, P.NARGS)
    monkeypatch.setattr(registry, "COMPONENTS", registry.COMPONENTS[:-1] + (Component("wake_model", "toy", 2, dofs=("bogus",)),))
    with pytest.raises(ConfigError, match="degree of freedom 'bogus' is not an output column"):
        registry.check(OUT_NAMES, P.NARGS)
