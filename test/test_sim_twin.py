"""The step API: determinism, batch = singles, live parameter changes, input checks, loads and mass terms by name."""
from __future__ import annotations

import math
import numpy as np
import pytest

from furl_twin.errors import ParameterError
from furl_twin.sim.twin import OUT_NAMES, Twin


def _sine(n, v0=12.0):
    t = np.arange(n) * 0.01
    return np.column_stack([v0 + 3.0 * np.sin(2 * np.pi * t / 50.0), 0.5 * np.cos(t / 7.0)])


def test_deterministic_and_chunking_invariant(paper_spec):
    w = _sine(3000)
    a = Twin(paper_spec).advance(w, 0.01)
    tw = Twin(paper_spec)
    parts = [tw.advance(w[i:i + 250], 0.01) for i in range(0, 3000, 250)]
    b = np.concatenate([p.data for p in parts])
    np.testing.assert_array_equal(a.data, b)
    np.testing.assert_allclose(tw.t, 30.0)


def test_batch_equals_singles_and_parallel_equals_serial(paper_spec):
    w = _sine(2000)
    over = [{"MT": 8.0}, {"MT": 11.0, "gamma_deg": 12.0}, {"beta_deg": -2.0}, {"L4": 0.3}]
    batch = Twin(paper_spec, n=4, overrides=over)
    ser = Twin(paper_spec, n=4, overrides=over)
    ob = batch.advance(w, 0.01, parallel=True)
    os_ = ser.advance(w, 0.01, parallel=False)
    np.testing.assert_array_equal(ob.data, os_.data)
    for j, o in enumerate(over):
        single = Twin(paper_spec.with_values(**o)).advance(w, 0.01)
        np.testing.assert_array_equal(single.data[:, 0], ob.data[:, j])


def test_live_parameter_change_takes_effect_without_jump(paper_spec):
    tw = Twin(paper_spec)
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
def test_bad_live_changes_are_refused_and_old_values_kept(paper_spec, change, msg):
    tw = Twin(paper_spec)
    before = tw.params.copy()
    with pytest.raises(ParameterError, match=msg):
        tw.set_params(change)
    np.testing.assert_array_equal(tw.params, before)


def test_wind_input_checks(paper_spec):
    tw = Twin(paper_spec, n=2)
    with pytest.raises(ValueError, match="wind_xy"):
        tw.advance(np.zeros((5, 3, 2)), 0.01)
    with pytest.raises(ValueError, match="non-finite"):
        tw.advance(np.full((5, 2), np.nan), 0.01)
    o = tw.advance(np.zeros((5, 2)), 0.01)  # calm air is fine
    assert np.all(np.isfinite(o.data))


def test_direction_change_is_followed(paper_spec):
    tw = Twin(paper_spec)
    heading = math.radians(60.0)
    w = np.tile([8.0 * math.cos(heading), 8.0 * math.sin(heading)], (6000, 1))
    o = tw.advance(w, 0.01)
    assert abs(o.yaw_error[-1, 0]) < math.radians(12.0)
    assert o.yaw[-1, 0] > math.radians(45.0)


def test_table_fields_cannot_vary_within_a_batch(paper_spec):
    from furl_twin.errors import ConfigError

    with pytest.raises(ConfigError, match="vane_cl_alpha: feeds the start-up tables"):
        Twin(paper_spec, n=2, overrides=[{}, {"vane_cl_alpha": 5.0}])
    Twin(paper_spec, n=2, overrides=[{"dt": 0.005}, {"MT": 9.0}])  # other non-live fields are fine


def test_loads_are_the_derivatives_load_columns_by_name(paper_spec):
    """Twin.loads names derivatives' load columns as OUT_NAMES does, one value per turbine."""
    tw = Twin(paper_spec, n=2)
    x = np.array([[0.1, 0.3, 0.2, -0.1, 20.0, 0.0], [-0.2, 0.5, 0.0, 0.3, 25.0, 1.0]])
    w = np.array([[6.0, 8.0], [3.0, 4.0]])
    loads = tw.loads(x, w)
    aux = tw.derivatives(x, w)[1]
    assert tuple(loads) == OUT_NAMES[len(OUT_NAMES) - aux.shape[1]:]
    for i, name in enumerate(loads):
        np.testing.assert_array_equal(loads[name], aux[:, i])
    np.testing.assert_allclose(loads["wind_speed"], [10.0, 5.0], rtol=1e-12)


def test_mass_terms_are_the_energy_of_the_yaw_and_furl_motion(paper_spec):
    """Twin.mass_terms by name against Twin.energy: at rest the energy is the potential, a unit rate
    adds half its inertia, both rates the coupling; the gravity moment is the potential's slope."""
    tw = Twin(paper_spec)
    furl = math.radians(25.0)
    m = tw.mass_terms(furl)

    def energy(yaw_rate=0.0, furl_rate=0.0, psi=furl):
        return tw.energy(np.array([[0.0, psi, yaw_rate, furl_rate, 0.0, 0.0]]))[0]

    assert energy() == m["potential"]
    assert 2.0 * (energy(yaw_rate=1.0) - m["potential"]) == pytest.approx(m["yaw_inertia"], rel=1e-9)
    assert 2.0 * (energy(furl_rate=1.0) - m["potential"]) == pytest.approx(m["furl_inertia"], rel=1e-9)
    both = energy(1.0, 1.0) - m["potential"] - 0.5 * (m["yaw_inertia"] + m["furl_inertia"])
    assert both == pytest.approx(m["coupling_inertia"], rel=1e-9)
    h = 1e-5
    slope = (energy(psi=furl + h) - energy(psi=furl - h)) / (2.0 * h)
    assert m["gravity_moment"] == pytest.approx(slope, rel=1e-6)
    assert m["gravity_moment"] > 0.0  # gravity folds the furled tail back down
