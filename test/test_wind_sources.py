"""Deterministic wind sources: values, directions, shapes, variants, speed."""

import numpy as np
import pytest

from furl_twin.errors import FurlTwinError, WindError
from furl_twin.wind.windlog import read_openfast_wind
from furl_twin.wind import (Constant, ExtremeOperatingGust, Ramp, Sine, Tabulated, Turbulent,
                                UpDown, eog_shape, iec_v_gust)
from paths import SWRT

EOG_WND = SWRT / "SWRT" / "Wind" / "EOG_01_R.wnd"


@pytest.mark.parametrize("direction, expected", [
    (270.0, (1.0, 0.0)),    # from the west: towards +x (east)
    (180.0, (0.0, 1.0)),    # from the south: towards +y (north)
    (90.0, (-1.0, 0.0)),
    (0.0, (0.0, -1.0)),
    (360.0, (0.0, -1.0)),
    (225.0, (np.sqrt(0.5), np.sqrt(0.5))),
])
def test_direction_convention(direction, expected):
    v = Constant(8.0, direction).velocity(0.0)
    np.testing.assert_allclose(v, 8.0 * np.array(expected), atol=1e-12)
    speed, met = Constant(8.0, direction).speed_direction([1.0, 2.0])
    np.testing.assert_allclose(speed, 8.0)
    np.testing.assert_allclose(met, direction % 360.0)


def test_default_direction_is_270_towards_plus_x():
    v = Ramp(2.0, 6.0, 10.0).velocity(np.array([0.0, 10.0]))
    np.testing.assert_array_equal(v[:, 1], 0.0)
    np.testing.assert_allclose(v[:, 0], [2.0, 6.0])


@pytest.mark.parametrize("source", [
    Constant(7.0), Sine(10, 2, 50), Ramp(5, 15, 100), UpDown(5, 15, 100, 200.0),
    ExtremeOperatingGust(12.0), Tabulated([0, 1, 2], [1, 2, 3], [0, 1, 0]),
    Turbulent(10, 0.1, 1, window_s=600),
])
def test_vectorised_shapes_and_determinism(source):
    assert source.velocity(3.0).shape == (2,)
    assert source.velocity([1.0, 2.0, 3.0]).shape == (3, 2)
    t = np.linspace(-5, 300, 12).reshape(3, 4)
    v = source.velocity(t)
    assert v.shape == (3, 4, 2)
    for i in range(3):
        for j in range(4):
            np.testing.assert_array_equal(v[i, j], source.velocity(t[i, j]))
    np.testing.assert_array_equal(v, source.velocity(t))
    speed, direction = source.speed_direction(t)
    assert speed.shape == direction.shape == (3, 4)
    np.testing.assert_allclose(speed, np.hypot(v[..., 0], v[..., 1]), rtol=1e-12)
    assert np.all((direction >= 0) & (direction < 360))
    text = source.describe()
    assert isinstance(text, str) and text and "\n" not in text


def test_sine_period_and_extremes():
    s = Sine(10.0, 2.0, 50.0)
    t = np.linspace(0, 200, 2001)
    np.testing.assert_allclose(s.speed(t + 50.0), s.speed(t), atol=1e-12)
    np.testing.assert_allclose(s.speed([0.0, 12.5, 25.0, 37.5]), [10.0, 12.0, 10.0, 8.0], atol=1e-12)
    assert s.duration is None
    tt = np.arange(0, 50, 0.01)
    assert abs(s.speed(tt).mean() - 10.0) < 1e-9


def test_ramp_holds_both_ends():
    r = Ramp(5.0, 15.0, 100.0)
    np.testing.assert_allclose(r.speed([-10.0, 0.0, 25.0, 50.0, 100.0, 150.0, 1e6]),
                               [5, 5, 7.5, 10, 15, 15, 15])
    assert r.duration == 100.0
    down = Ramp(15.0, 5.0, 10.0)
    np.testing.assert_allclose(down.speed([0.0, 5.0, 20.0]), [15, 10, 5])


def test_updown_shape():
    u = UpDown(5.0, 15.0, 100.0)
    np.testing.assert_allclose(u.speed([-1, 0, 50, 100, 150, 200, 250, 1e5]),
                               [5, 5, 10, 15, 10, 5, 5, 5])
    assert u.duration == 200.0
    t = np.linspace(0, 200, 4001)
    s = u.speed(t)
    assert np.all(np.diff(s[t <= 100]) >= 0) and np.all(np.diff(s[t >= 100]) <= 0)


def test_iec_v_gust_by_hand():
    # sigma_1 = 0.16 (0.75*12 + 5.6) = 2.336, Lambda_1 = 0.7*18 = 12.6 m
    expected = 3.3 * 2.336 / (1 + 0.1 * 2.2 / 12.6)
    assert iec_v_gust(12.0) == pytest.approx(expected, rel=1e-12)
    # the V_e1 branch: class III, V_e1 = 0.8*1.4*37.5 = 42 m/s
    assert iec_v_gust(40.0, "III", "A") == pytest.approx(1.35 * 2.0)
    # hub above 60 m: Lambda_1 = 42 m; category B: I_ref 0.14
    assert iec_v_gust(10.0, "I", "B", 40.0, 100.0) == pytest.approx(
        3.3 * 0.14 * (7.5 + 5.6) / (1 + 0.1 * 40.0 / 42.0))


def test_gust_against_iec_formula_and_extremes():
    g = ExtremeOperatingGust(12.0, 180.0, t_start_s=3.0)
    vg, T = g.v_gust_mps, 10.5
    t = np.linspace(-5, 30, 35001)
    tau = t - 3.0
    inside = (tau >= 0) & (tau <= T)
    formula = np.where(inside, 12.0 - 0.37 * vg * np.sin(3 * np.pi * tau / T) * (1 - np.cos(2 * np.pi * tau / T)), 12.0)
    np.testing.assert_allclose(g.speed(t), formula, atol=1e-12)
    s = g.speed(t)
    assert s.max() == pytest.approx(12.0 + 0.74 * vg, abs=1e-9)
    assert t[s.argmax()] == pytest.approx(3.0 + T / 2, abs=1e-3)
    # the dips: max of sin(3πx)(1−cos 2πx) is 0.72449 at x = 0.2341 (and 1 − 0.2341)
    assert s.min() == pytest.approx(12.0 - 0.37 * vg * 0.724486, abs=1e-4)
    assert t[s.argmin()] == pytest.approx(3.0 + 0.2341 * T, abs=2e-3)
    assert g.duration == pytest.approx(2 * 3.0 + T)
    np.testing.assert_allclose(g.velocity(t)[:, 0], 0.0, atol=1e-12)   # from 180: towards +y
    np.testing.assert_allclose(g.velocity(t)[:, 1], s)
    assert eog_shape(-0.1) == 0.0 and eog_shape(1.5) == 0.0


def test_gust_default_start_is_a_few_seconds_in():
    g = ExtremeOperatingGust(10.0)
    assert 1.0 <= g.t_start_s <= 10.0
    assert g.speed(0.0) == 10.0 and g.speed(g.t_start_s + 5.25) > 10.0


def test_gust_shape_matches_openfast_iecwind_file():
    # IECWind's EOG file: V_hub 11.883 m/s, gust column peaking at 13.25 s (start 8 s)
    table = read_openfast_wind(EOG_WND)
    speed = np.hypot(table.vx, table.vy)
    v_gust = (speed.max() - 11.883) / 0.74
    g = ExtremeOperatingGust(11.883, t_start_s=8.0, v_gust_mps=v_gust)
    np.testing.assert_allclose(g.speed(table.t), speed, atol=2e-3)


@pytest.mark.parametrize("make, field", [
    (lambda: Constant(-1.0), "V"),
    (lambda: Constant(float("nan")), "V"),
    (lambda: Constant(5.0, "west"), "DIR_DEG"),
    (lambda: Sine(10, 11, 50), "DV"),
    (lambda: Sine(10, 1, 0), "PERIOD_S"),
    (lambda: Ramp(1, 2, 0), "DURATION_S"),
    (lambda: UpDown(10, 5, 100), "V_HIGH"),
    (lambda: ExtremeOperatingGust(0.0), "V_HUB"),
    (lambda: ExtremeOperatingGust(57.0), "V_HUB"),
    (lambda: ExtremeOperatingGust(10.0, turbine_class="IV"), "class"),
    (lambda: ExtremeOperatingGust(10.0, turbulence_category="D"), "category"),
    (lambda: Tabulated([0, 2, 1], [1, 1, 1], [0, 0, 0]), "increase"),
    (lambda: Tabulated([0, 1], [1, np.nan], [0, 0]), "vx"),
    (lambda: Tabulated([], [], []), "empty"),
])
def test_bad_parameters_raise_one_line_wind_error(make, field):
    with pytest.raises(WindError) as e:
        make()
    assert isinstance(e.value, FurlTwinError)
    assert field in str(e.value) and "\n" not in str(e.value)


def test_tabulated_interpolates_holds_and_loops():
    tab = Tabulated([0.0, 10.0, 20.0], [0.0, 10.0, 0.0], [5.0, 5.0, -5.0])
    np.testing.assert_allclose(tab.velocity([-3.0, 0.0, 5.0, 15.0, 20.0, 99.0]),
                               [[0, 5], [0, 5], [5, 5], [5, 0], [0, -5], [0, -5]])
    assert tab.duration == 20.0
    loop = Tabulated([0.0, 10.0, 20.0], [0.0, 10.0, 0.0], [0.0, 0.0, 0.0], loop=True)
    t = np.linspace(-30, 60, 91)
    np.testing.assert_allclose(loop.velocity(t + 20.0), loop.velocity(t), atol=1e-9)
    np.testing.assert_allclose(loop.velocity(25.0), [5.0, 0.0])


def test_variant_time_offset_and_identity():
    r = Ramp(5.0, 15.0, 100.0, variant_offset_s=10.0)
    t = np.linspace(0, 120, 121)
    assert r.variant(0) is r
    np.testing.assert_allclose(r.variant(3).velocity(t), r.velocity(t + 30.0))
    np.testing.assert_allclose(r.variant(3).variant(2).velocity(t), r.velocity(t + 50.0))
    assert "shifted by 30 s" in r.variant(3).describe()
    same = Sine(10, 2, 50)
    np.testing.assert_array_equal(same.variant(5).velocity(t), same.velocity(t))
    tab = Tabulated([0, 10], [0, 10], [0, 0], variant_offset_s=2.5)
    np.testing.assert_allclose(tab.variant(2).velocity(1.0), [6.0, 0.0])
    with pytest.raises(ValueError):
        r.variant(-1)
    with pytest.raises(ValueError):
        r.variant(1.5)


@pytest.mark.parametrize("source", [
    Constant(7.0), Sine(10, 2, 50), Ramp(5, 15, 100), UpDown(5, 15, 100),
    ExtremeOperatingGust(12.0, t_start_s=300.0),
    Tabulated(np.arange(0, 601.0), np.linspace(3, 12, 601), np.zeros(601)),
    Tabulated(np.arange(0, 601.0), np.linspace(3, 12, 601), np.zeros(601), loop=True),
    Turbulent(10, 0.15, 2),
])
def test_velocity_of_600k_samples_in_one_call(source):
    """Vectorised over any number of samples (the speed: bench/bench_io.py)."""
    t = np.arange(600_000) * 1e-3
    v = source.velocity(t)
    assert v.shape == (t.size, 2) and np.all(np.isfinite(v))
    np.testing.assert_array_equal(v[::100_000], source.velocity(t[::100_000]))
