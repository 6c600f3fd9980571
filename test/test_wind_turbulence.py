"""Turbulent wind: IEC Kaimal statistics and spectrum, reproducibility, variants, cost."""

import numpy as np
import pytest
from scipy.signal import welch

from furl_twin.errors import WindError
from furl_twin.wind import Turbulent, kaimal_spectrum, turbulence_scale_m


def _components(source, t, direction_deg):
    """Along-wind u (incl. mean) and lateral v (to the left) for a mean from direction_deg."""
    h = np.deg2rad(270.0 - direction_deg)
    v = source.velocity(t)
    along = v[..., 0] * np.cos(h) + v[..., 1] * np.sin(h)
    lateral = -v[..., 0] * np.sin(h) + v[..., 1] * np.cos(h)
    return along, lateral


def test_mean_and_std_over_the_window_off_grid():
    src = Turbulent(10.0, 0.15, 4, 200.0)
    t = np.arange(0.0, 3600.0, 0.05) + 0.013           # between the generated samples
    u, v = _components(src, t, 200.0)
    assert u.mean() == pytest.approx(10.0, rel=0.01)
    assert abs(v.mean()) < 0.01 * 10.0
    assert u.std() == pytest.approx(0.15 * 10.0, rel=0.03)
    assert v.std() == pytest.approx(0.8 * 0.15 * 10.0, rel=0.03)
    speed, direction = src.speed_direction(t)
    assert np.mean(direction) == pytest.approx(200.0, abs=1.0)
    assert 2.0 < np.std(direction) < 15.0                # the lateral component turns the wind


def test_ten_minute_statistics_over_seeds():
    """IEC's statistics are 10-min ones: averaged over seeds they match to a few %."""
    t = np.arange(0.0, 600.0, 0.02)
    means, stds = [], []
    for seed in range(8):
        u, _ = _components(Turbulent(12.0, 0.12, seed), t, 270.0)
        means.append(u.mean())
        stds.append(u.std())
    assert np.mean(means) == pytest.approx(12.0, rel=0.02)
    # the Kaimal variance below 1/600 Hz (about 7 %) is not in a 10-min std
    assert np.mean(stds) == pytest.approx(0.12 * 12.0, rel=0.07)


@pytest.mark.parametrize("component", ["u", "v"])
def test_spectrum_is_kaimal_with_minus_five_thirds_slope(component):
    src = Turbulent(10.0, 0.15, 0)
    t = np.arange(src.n_samples) * src.dt_s                # the generated samples themselves
    u, v = _components(src, t, 270.0)
    x = (u - 10.0) if component == "u" else v
    sigma = 1.5 if component == "u" else 1.2
    length = src.length_u_m if component == "u" else src.length_v_m
    assert length == pytest.approx((8.1 if component == "u" else 2.7) * turbulence_scale_m(18.0))
    f, psd = welch(x, fs=1.0 / src.dt_s, nperseg=2**13)
    ref = kaimal_spectrum(f, sigma, length, 10.0)
    for lo, hi in [(0.01, 0.03), (0.03, 0.1), (0.1, 0.3), (0.3, 1.0), (1.0, 3.0), (3.0, 8.0)]:
        band = (f >= lo) & (f < hi)
        assert np.mean(psd[band] / ref[band]) == pytest.approx(1.0, abs=0.12), (lo, hi)
    band = (f > 0.5) & (f < 5.0)
    slope = np.polyfit(np.log(f[band]), np.log(psd[band]), 1)[0]
    kaimal_slope = np.polyfit(np.log(f[band]), np.log(ref[band]), 1)[0]
    assert slope == pytest.approx(kaimal_slope, abs=0.05)
    if component == "u":
        assert slope == pytest.approx(-5.0 / 3.0, abs=0.1)


def test_reproducible_by_seed_and_distinct_across_seeds():
    t = np.linspace(0, 900, 5000)
    a = Turbulent(9.0, 0.2, 7).velocity(t)
    np.testing.assert_array_equal(a, Turbulent(9.0, 0.2, 7).velocity(t))
    b = Turbulent(9.0, 0.2, 8).velocity(t)
    assert np.max(np.abs(a - b)) > 1.0


def test_variants_are_independent_and_reproducible():
    src = Turbulent(10.0, 0.1, 3)
    t = np.arange(0.0, 600.0, 0.1)
    assert src.variant(0) is src
    v1, v2 = src.variant(1), src.variant(2)
    np.testing.assert_array_equal(v1.velocity(t), Turbulent(10.0, 0.1, 3).variant(1).velocity(t))
    u0, u1, u2 = (_components(s, t, 270.0)[0] for s in (src, v1, v2))
    for a, b in [(u0, u1), (u0, u2), (u1, u2)]:
        assert abs(np.corrcoef(a, b)[0, 1]) < 0.3
    assert v1.v_mean_mps == 10.0 and v1.ti == 0.1 and v1.seed == 3
    assert "key [1]" in v1.describe()


def test_periodic_window_and_requested_duration():
    src = Turbulent(8.0, 0.1, 1)
    assert src.window_s >= 3600.0 and src.dt_s <= 0.05
    t = np.linspace(0, 100, 333)
    np.testing.assert_allclose(src.velocity(t + src.window_s), src.velocity(t), atol=1e-9)
    long = Turbulent(8.0, 0.1, 1, duration_s=5000.0)
    assert long.window_s >= 5000.0 and long.duration == 5000.0
    assert src.duration is None


def test_zero_intensity_is_the_mean_wind():
    v = Turbulent(6.0, 0.0, 0, 180.0).velocity(np.linspace(0, 50, 11))
    np.testing.assert_allclose(v, np.tile([0.0, 6.0], (11, 1)), atol=1e-12)


@pytest.mark.parametrize("kwargs, field", [
    (dict(v_mean_mps=10, ti=0.6), "TI"),
    (dict(v_mean_mps=10, ti=-0.1), "TI"),
    (dict(v_mean_mps=0, ti=0.1), "V_MEAN"),
    (dict(v_mean_mps=10, ti=0.1, seed=-1), "SEED"),
    (dict(v_mean_mps=10, ti=0.1, dt_s=0.1), "dt"),
])
def test_bad_turbulence_parameters(kwargs, field):
    with pytest.raises(WindError, match=field):
        Turbulent(**kwargs)


def test_generation_of_one_hour():
    """One hour in one realisation (its speed: bench/bench_io.py)."""
    src = Turbulent(10.0, 0.15, 11, duration_s=3600.0)
    assert src.window_s >= 3600.0
