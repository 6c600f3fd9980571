"""The step API: determinism, batch = singles, live parameter changes, input checks."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from furl_twin.errors import ParameterError
from furl_twin.io.config import load_config
from furl_twin.sim.twin import Twin

PAPER = Path(__file__).resolve().parents[1] / "config" / "paper.yaml"


@pytest.fixture(scope="module")
def spec():
    return load_config(PAPER)


def _sine(n, v0=12.0):
    t = np.arange(n) * 0.01
    return np.column_stack([v0 + 3.0 * np.sin(2 * np.pi * t / 50.0), 0.5 * np.cos(t / 7.0)])


def test_deterministic_and_chunking_invariant(spec):
    w = _sine(3000)
    a = Twin(spec).advance(w, 0.01)
    tw = Twin(spec)
    parts = [tw.advance(w[i:i + 250], 0.01) for i in range(0, 3000, 250)]
    b = np.concatenate([p.data for p in parts])
    np.testing.assert_array_equal(a.data, b)
    np.testing.assert_allclose(tw.t, 30.0)


def test_batch_equals_singles_and_parallel_equals_serial(spec):
    w = _sine(2000)
    over = [{"MT": 8.0}, {"MT": 11.0, "gamma_deg": 12.0}, {"beta_deg": -2.0}, {"L4": 0.3}]
    batch = Twin(spec, n=4, overrides=over)
    ser = Twin(spec, n=4, overrides=over)
    ob = batch.advance(w, 0.01, parallel=True)
    os_ = ser.advance(w, 0.01, parallel=False)
    np.testing.assert_array_equal(ob.data, os_.data)
    for j, o in enumerate(over):
        single = Twin(spec.with_values(**o)).advance(w, 0.01)
        np.testing.assert_array_equal(single.data[:, 0], ob.data[:, j])


def test_live_parameter_change_takes_effect_without_jump(spec):
    tw = Twin(spec)
    tw.advance(np.tile([14.0, 0.0], (3000, 1)), 0.01)
    x_before, t_before = tw.x.copy(), tw.t
    tw.set_params({"MT": 8.0, "L5": 0.15})
    np.testing.assert_array_equal(tw.x, x_before)
    assert tw.t == t_before
    o = tw.advance(np.tile([14.0, 0.0], (10, 1)), 0.01)
    assert np.all(np.isfinite(o.data))
    assert abs(o.yaw[0, 0] - x_before[0, 0]) < 0.01  # continuous


@pytest.mark.parametrize("change,msg", [
    ({"MT": -3.0}, r"tail\.MT: value -3 kg is out of range"),
    ({"MT": float("nan")}, "not finite"),
    ({"MT": "heavy"}, "expected a number"),
    ({"furl_upper_deg": -10.0}, "must be above"),
    ({"gamma_deg": 0.0, "beta_deg": 0.0, "L3": 0.05, "dL3": -0.04}, "vane"),
    ({"R": 2.0}, "cannot be changed while the twin runs"),
    ({"nonsense": 1.0}, "unknown parameter"),
])
def test_bad_live_changes_are_refused_and_old_values_kept(spec, change, msg):
    tw = Twin(spec)
    before = tw.params.copy()
    with pytest.raises(ParameterError, match=msg):
        tw.set_params(change)
    np.testing.assert_array_equal(tw.params, before)


def test_wind_input_checks(spec):
    tw = Twin(spec, n=2)
    with pytest.raises(ValueError, match="wind_xy"):
        tw.advance(np.zeros((5, 3, 2)), 0.01)
    with pytest.raises(ValueError, match="non-finite"):
        tw.advance(np.full((5, 2), np.nan), 0.01)
    o = tw.advance(np.zeros((5, 2)), 0.01)  # calm air is fine
    assert np.all(np.isfinite(o.data))


def test_direction_change_is_followed(spec):
    tw = Twin(spec)
    heading = math.radians(60.0)
    w = np.tile([8.0 * math.cos(heading), 8.0 * math.sin(heading)], (6000, 1))
    o = tw.advance(w, 0.01)
    assert abs(o.yaw_error[-1, 0]) < math.radians(12.0)
    assert o.yaw[-1, 0] > math.radians(45.0)


def test_table_fields_cannot_vary_within_a_batch(spec):
    from furl_twin.errors import ConfigError

    with pytest.raises(ConfigError, match="vane_cl_alpha: feeds the start-up tables"):
        Twin(spec, n=2, overrides=[{}, {"vane_cl_alpha": 5.0}])
    Twin(spec, n=2, overrides=[{"dt": 0.005}, {"MT": 9.0}])  # other non-live fields are fine
