"""Polars: full range, interpolation and wrapping, Viterna continuity, flat plate symmetry,
uniform resampling for the kernel."""
import math

import numba
import numpy as np
import pytest

from furl_twin.errors import ModelError
from furl_twin.model.polar import (Polar, flat_plate_polar, interp_uniform, viterna_extrapolate, wrap_angle,
                                   wrap_scalar)


def _attached():
    """A cambered section measured only from −12° to +20° (XFOIL-like)."""
    a = np.radians(np.arange(-12.0, 20.5, 1.0))
    cl = np.where(a < np.radians(12), 0.4 + 2 * np.pi * 0.95 * a, 0.4 + 2 * np.pi * 0.95 * np.radians(12) - 1.5 * (a - np.radians(12)))
    cd = 0.01 + 0.8 * a ** 2
    return a, cl, cd


def test_polar_requires_full_range_and_wraps():
    a = np.linspace(-np.pi, np.pi, 5)
    p = Polar(a, np.sin(a), 1 + 0 * a)
    cl, _ = p.evaluate(np.array([0.25 * np.pi, 0.25 * np.pi + 2 * np.pi, -1.75 * np.pi]))
    np.testing.assert_allclose(cl, cl[0])
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)
    with pytest.raises(ModelError, match="full -180..180"):
        Polar(np.linspace(-1.0, 1.0, 5), np.zeros(5), np.zeros(5))
    with pytest.raises(ModelError, match="increasing"):
        Polar(np.array([-np.pi, 0.0, 0.0, np.pi]), np.zeros(4), np.zeros(4))
    with pytest.raises(ModelError, match="cl has 3"):
        Polar(a, np.zeros(3), np.zeros(5))
    assert p.moment(0.3) == 0.0


def test_viterna_is_continuous_full_range_and_keeps_the_table():
    a, cl, cd = _attached()
    p = viterna_extrapolate(a, cl, cd, cd_max=1.9)
    assert p.alpha[0] == pytest.approx(-np.pi) and p.alpha[-1] == pytest.approx(np.pi)
    # the table itself is unchanged
    c2, d2 = p.evaluate(a)
    np.testing.assert_allclose(c2, cl, atol=1e-12)
    np.testing.assert_allclose(d2, cd, atol=1e-12)
    # continuity: no jump larger than the local slope allows, anywhere (incl. the table ends and ±π)
    x = np.linspace(-np.pi, np.pi, 20001)
    cx, dx = p.evaluate(x)
    step = x[1] - x[0]
    assert np.max(np.abs(np.diff(cx))) < 5.0 * step * 10
    assert np.max(np.abs(np.diff(dx))) < 5.0 * step * 10
    for end, c_end, d_end in ((a[-1], cl[-1], cd[-1]), (a[0], cl[0], cd[0])):
        for eps in (1e-7, -1e-7):
            ce, de = p.evaluate(end + eps)
            assert ce == pytest.approx(c_end, abs=1e-4) and de == pytest.approx(d_end, abs=1e-4)
    # the Viterna landmarks: cl = 0 and cd = cd_max at ±90°, cd ≈ cd_180 at ±180°
    for q in (np.pi / 2, -np.pi / 2):
        cq, dq = p.evaluate(q)
        assert cq == pytest.approx(0.0, abs=1e-9) and dq == pytest.approx(1.9, abs=1e-9)
    assert p.evaluate(np.pi - 1e-9)[1] == pytest.approx(0.05, abs=1e-6)
    assert p.evaluate(-np.pi)[0] == pytest.approx(0.0, abs=1e-9)
    # deep stall: lift has the sign of alpha on the forward side, reversed (×0.7) behind
    assert p.evaluate(np.radians(45))[0] > 0.5 and p.evaluate(np.radians(-45))[0] < -0.5
    assert p.evaluate(np.radians(135))[0] < 0.0 and p.evaluate(np.radians(-135))[0] > 0.0


def test_viterna_default_cd_max_and_bad_ranges():
    a, cl, cd = _attached()
    p = viterna_extrapolate(a, cl, cd, aspect_ratio=10.0)
    assert p.evaluate(np.pi / 2)[1] == pytest.approx(1.11 + 0.18)
    with pytest.raises(ModelError, match="alpha_min < 0"):
        viterna_extrapolate(np.radians([2.0, 5.0]), [0.2, 0.5], [0.01, 0.02])
    with pytest.raises(ModelError, match="increasing"):
        viterna_extrapolate(np.radians([-2.0, -5.0]), [0.2, 0.5], [0.01, 0.02])


def test_flat_plate_is_symmetric_periodic_and_has_the_asked_features():
    p = flat_plate_polar(lift_slope=3.0, stall_angle=math.radians(20), cd_max=1.98, cd0=0.02)
    assert p.is_uniform and p.alpha.size == 721
    assert p.asymmetry() < 1e-12
    a = np.linspace(-np.pi, np.pi, 3601)
    cl, cd = p.evaluate(a)
    cl2, cd2 = p.evaluate(a + np.pi)  # a plate has no leading edge: period π
    np.testing.assert_allclose(cl, cl2, atol=1e-9)
    np.testing.assert_allclose(cd, cd2, atol=1e-9)
    # slope at zero, drag at zero and at 90°, post-stall CN = cd_max sin α
    h = math.radians(0.5)
    assert (p.evaluate(h)[0] - p.evaluate(-h)[0]) / (2 * h) == pytest.approx(3.0, rel=2e-3)
    assert p.evaluate(0.0)[1] == pytest.approx(0.02)
    assert p.evaluate(np.pi / 2)[1] == pytest.approx(1.98)
    x = math.radians(50)
    c, d = p.evaluate(x)
    cn = c * math.cos(x) + d * math.sin(x)
    assert cn == pytest.approx(1.98 * math.sin(x), rel=1e-3)
    with pytest.raises(ModelError, match="stall_angle"):
        flat_plate_polar(stall_angle=0.0)


def test_symmetrized_polar_and_uniform_lookup_compiles_under_numba():
    a, cl, cd = _attached()
    p = viterna_extrapolate(a, cl, cd, cd_max=1.9)
    assert p.asymmetry() > 0.1
    s = p.symmetrized()
    assert s.asymmetry() < 1e-12
    assert s.evaluate(0.0)[0] == pytest.approx(0.0, abs=1e-12)
    u = p.resample_uniform(1441)
    assert u.is_uniform and u.alpha.flags.c_contiguous and u.cl.dtype == np.float64
    assert u.dalpha == pytest.approx(2 * np.pi / 1440)
    assert u.cl[0] == u.cl[-1] and u.cd[0] == u.cd[-1]
    fast = numba.njit(interp_uniform)
    x = np.linspace(-3.1, 3.1, 997)
    ref = u.evaluate(x)[0]
    got = np.array([fast(xi, u.alpha0, u.dalpha, u.cl) for xi in x])
    np.testing.assert_allclose(got, ref, atol=1e-12)
    # clamped outside the grid, exact at grid points
    assert fast(-10.0, u.alpha0, u.dalpha, u.cl) == u.cl[0]
    assert interp_uniform(u.alpha[100], u.alpha0, u.dalpha, u.cd) == pytest.approx(u.cd[100])
    with pytest.raises(ModelError, match="uniform"):
        _ = p.dalpha


def test_wrap_scalar_is_the_float_modulo_bit_for_bit():
    """The element solves' and UnsteadyAero's wrap gives (a + π) % 2π − π to the last bit, in Python
    and compiled: near its branch ends, at signed zeros, far out and not finite."""
    rng = np.random.default_rng(7)
    edges = np.array([0.0, math.pi, 2 * math.pi, 4 * math.pi, 6 * math.pi])
    near = np.concatenate([np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf), edges])
    a = np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, 20000), rng.uniform(-1e3, 1e3, 2000),
                        near - math.pi, -near - math.pi, near, -near, [-0.0, -math.pi, 1e300, -1e300],
                        [math.inf, -math.inf, math.nan]])
    ref = np.array([(float(x) + math.pi) % (2.0 * math.pi) - math.pi for x in a])
    fast = numba.njit(wrap_scalar)
    for f in (wrap_scalar, fast):
        got = np.array([f(float(x)) for x in a])
        assert got.tobytes() == ref.tobytes()
