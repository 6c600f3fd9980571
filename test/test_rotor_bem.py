"""BEM solver: a hand-computable case, momentum consistency, theory limits, parked rotor, tables."""
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furl_twin.errors import ModelError
from furl_twin.io.airfoil import read_blade_table
from furl_twin.model.polar import Polar
from furl_twin.model.rotor import BemOptions, Blade, bem_solve, optimal_tsr, rotor_tables, runaway_tsr

AIRFOILS = Path(__file__).resolve().parents[1] / "config" / "airfoils"


@pytest.fixture(scope="module")
def swrt():
    return read_blade_table(AIRFOILS / "swrt_blade.dat", 3, 2.9, 0.303)


@pytest.fixture(scope="module")
def paper():
    return read_blade_table(AIRFOILS / "paper_blade.dat", 3, 1.1, 0.12)


def _constant_lift(cl):
    return Polar(np.array([-np.pi, np.pi]), np.array([cl, cl]), np.zeros(2))


def test_hand_computed_ideal_rotor_gives_betz():
    """Chord chosen per station so that a = 1/3 (k = 1/2) exactly, no losses, no drag, no swirl:
    φ = atan((1 − a)/λr), CT = 8/9 and CP = 16/27 times the swept fraction 1 − (r0/R)²."""
    R, B, lam, cl0, V, rho = 2.0, 3, 7.0, 1.0, 8.0, 1.225
    r = np.linspace(0.3, R, 6)
    lam_r = lam * r / R
    phi = np.arctan((2.0 / 3.0) / lam_r)
    sigma = 2.0 * np.sin(phi) ** 2 / (cl0 * np.cos(phi))  # k = σ cl cosφ/(4 sin²φ) = 1/2
    chord = sigma * 2.0 * np.pi * r / B
    blade = Blade(r, chord, phi - 0.1, (_constant_lift(cl0),) * r.size, B, R, 0.0)
    opts = BemOptions(tip_loss=False, hub_loss=False, tangential_induction=False)
    res = bem_solve(blade, V, lam * V / R, 0.0, rho, opts)
    np.testing.assert_allclose(res.a, 1.0 / 3.0, atol=1e-9)
    np.testing.assert_allclose(res.phi, phi, atol=1e-9)
    np.testing.assert_allclose(res.alpha, 0.1, atol=1e-9)
    frac = 1.0 - (r[0] / R) ** 2
    assert res.ct == pytest.approx(8.0 / 9.0 * frac, rel=1e-9)
    assert res.cp == pytest.approx(16.0 / 27.0 * frac, rel=1e-9)
    # dimensional: T = CT ½ρπR²V², and station load per span from W = V(1−a)/sinφ
    w = V * (2.0 / 3.0) / np.sin(phi)
    np.testing.assert_allclose(res.fn, 0.5 * rho * w ** 2 * chord * cl0 * np.cos(phi), rtol=1e-9)
    assert res.thrust == pytest.approx(res.ct * 0.5 * rho * math.pi * R * R * V * V, rel=1e-12)
    assert res.power == pytest.approx(res.torque * res.omega, rel=1e-12)


@pytest.mark.parametrize("tsr", [2.0, 4.0, 6.0, 8.0, 11.0])
def test_blade_element_equals_momentum_at_every_station(paper, swrt, tsr):
    """With drag in both the loads and the induction, each station's blade-element thrust and
    torque equal the momentum (or Buhl) values: 4Fa(1−a) and 4Fλr a′(1−a)."""
    for blade in (paper, swrt):
        V, rho = 9.0, 1.2
        res = bem_solve(blade, V, tsr * V / blade.tip_radius, 0.05, rho, BemOptions())
        loaded = (res.F > 1e-3) & (res.phi > 0.0)
        r = res.r[loaded]
        a, ap, F = res.a[loaded], res.ap[loaded], res.F[loaded]
        dyn = 0.5 * rho * V * V * 2.0 * np.pi * r
        ct_be = blade.n_blades * res.fn[loaded] / dyn
        ct_mom = np.where(a <= 0.4, 4.0 * F * a * (1.0 - a),
                          8.0 / 9.0 + (4.0 * F - 40.0 / 9.0) * a + (50.0 / 9.0 - 4.0 * F) * a * a)
        np.testing.assert_allclose(ct_be, ct_mom, rtol=1e-7, atol=1e-9)
        lam_r = tsr * r / blade.tip_radius
        cq_be = blade.n_blades * res.ft[loaded] / dyn
        np.testing.assert_allclose(cq_be, 4.0 * F * lam_r * ap * (1.0 - a), rtol=1e-7, atol=1e-9)


def _a_from_ct(ct):
    """Uniform induction giving CT by momentum (CT <= 0.96) or Buhl's curve (F = 1)."""
    ct = np.asarray(ct, dtype=float)
    mom = 0.5 * (1.0 - np.sqrt(np.clip(1.0 - ct, 0.0, None)))
    buhl = (4.0 / 9.0 + np.sqrt(np.clip(16.0 / 81.0 - 4.0 * (14.0 / 9.0) * (8.0 / 9.0 - ct), 0.0, None))) / (28.0 / 9.0)
    return np.where(ct <= 0.96, mom, buhl)


def test_momentum_limits_over_the_whole_tsr_range(paper, swrt):
    for blade, pitch in ((paper, 0.0), (swrt, math.radians(11.44)), (swrt, 0.0)):
        tab = rotor_tables(blade, np.linspace(0.0, 20.0, 81), pitch)
        for arr in (tab.ct, tab.cq, tab.cp, tab.a_mean):
            assert np.all(np.isfinite(arr))
        assert np.all(tab.cp < 16.0 / 27.0)
        assert np.all(tab.ct < 2.0)  # Buhl's curve ends at CT = 2 for a = 1
        if pitch == 0.0 and blade is swrt:
            continue  # unpitched SWRT: tip stations in the turbulent-wake state, a far from uniform
        # in the windmill operating band the area-averaged induction F·a matches the uniform
        # induction giving the same CT; tip loss makes the mean slightly larger (up to ~11 % of a)
        band = (tab.tsr >= 1.0) & (tab.tsr <= optimal_tsr(tab) + 1.0) & (tab.ct <= 0.9)
        a_ct = _a_from_ct(tab.ct[band])
        assert band.sum() > 10
        assert np.all(np.abs(tab.a_mean[band] - a_ct) <= 0.12 * a_ct + 0.005)


def test_light_loading_gives_small_induction(paper):
    """Pitched towards feather the rotor barely loads: small CT, a ≈ CT/4."""
    res = bem_solve(paper, 8.0, 6.0 * 8.0 / 1.1, math.radians(16.0))
    assert 0.0 < res.ct < 0.2
    assert res.a_mean < 0.06
    assert res.a_mean == pytest.approx(0.5 * (1.0 - math.sqrt(1.0 - res.ct)), abs=0.01)


def test_parked_rotor_is_finite_and_the_limit_of_slow_rotation(paper, swrt):
    for blade, pitch in ((paper, 0.0), (swrt, math.radians(11.44)), (swrt, 0.0)):
        parked = bem_solve(blade, 10.0, 0.0, pitch)
        slow = bem_solve(blade, 10.0, 1e-4 * 10.0 / blade.tip_radius, pitch)
        assert parked.tsr == 0.0 and parked.power == 0.0
        vals = np.concatenate([parked.a, parked.ap, parked.phi, parked.fn, parked.ft])
        assert np.all(np.isfinite(vals))
        assert parked.ct == pytest.approx(slow.ct, rel=1e-3, abs=1e-5)
        assert parked.cq == pytest.approx(slow.cq, rel=1e-3, abs=1e-5)
        # about the no-induction estimate CT0 = B ∫ c cd(α = 90° − θ) dr / (πR²): induction lowers it
        alpha = np.pi / 2 - blade.twist - pitch
        cd90 = np.array([p.evaluate(x)[1] for p, x in zip(blade.polars, alpha)])
        cl90 = np.array([p.evaluate(x)[0] for p, x in zip(blade.polars, alpha)])
        ct0 = blade.n_blades * np.trapezoid(blade.chord * cd90, blade.r) / (np.pi * blade.tip_radius ** 2)
        cq0 = blade.n_blades * np.trapezoid(blade.chord * cl90 * blade.r, blade.r) / (np.pi * blade.tip_radius ** 3)
        assert 0.75 * ct0 < parked.ct <= ct0 * 1.001
        assert parked.cq == pytest.approx(cq0, rel=0.25)
        assert parked.cq > 0.0  # a parked rotor starts
    # feathered and parked: almost no load, and still the limit of slow rotation
    for blade in (paper, swrt):
        parked = bem_solve(blade, 10.0, 0.0, math.radians(90.0))
        slow = bem_solve(blade, 10.0, 1e-4 * 10.0 / blade.tip_radius, math.radians(90.0))
        assert abs(parked.ct) < 0.02 and abs(parked.cq) < 0.05
        assert parked.ct == pytest.approx(slow.ct, rel=1e-2, abs=1e-5)


def test_tables_are_uniform_contiguous_and_consistent(paper):
    tab = rotor_tables(paper)
    assert tab.tsr[0] == 0.0 and tab.dtsr == pytest.approx(0.05)
    for arr in (tab.tsr, tab.ct, tab.cq, tab.cp, tab.a_mean):
        assert arr.dtype == np.float64 and arr.flags.c_contiguous and arr.size == tab.tsr.size
    np.testing.assert_allclose(np.diff(tab.tsr), tab.dtsr, rtol=1e-12)
    np.testing.assert_allclose(tab.cp, tab.cq * tab.tsr, rtol=1e-12, atol=1e-15)
    # smooth in tsr (no branch jumps between neighbouring grid points), also for the pitched SWRT
    assert np.max(np.abs(np.diff(tab.ct))) < 0.03 and np.max(np.abs(np.diff(tab.cq))) < 0.005
    run = runaway_tsr(tab)
    assert tab.tsr[-1] >= 1.2 * run  # the table goes past the runaway speed
    assert tab.cq[-1] < 0.0
    assert tab.parked_ct == tab.ct[0] and tab.parked_cq == tab.cq[0]
    topt = optimal_tsr(tab)
    assert 0.0 < topt < run
    # the table reproduces a direct solve between grid points
    res = bem_solve(paper, 7.0, (topt + 0.013) * 7.0 / 1.1)
    ct, cq, cp, am = tab.lookup(topt + 0.013)
    assert ct == pytest.approx(res.ct, rel=2e-3) and cp == pytest.approx(res.cp, rel=2e-3)
    # independent of wind speed and density
    r1 = bem_solve(paper, 5.0, 6.0 * 5.0 / 1.1, 0.0, 1.0)
    r2 = bem_solve(paper, 15.0, 6.0 * 15.0 / 1.1, 0.0, 1.3)
    assert r1.ct == pytest.approx(r2.ct, rel=1e-10) and r1.cq == pytest.approx(r2.cq, rel=1e-10)


def test_refuses_bad_inputs(paper):
    with pytest.raises(ModelError, match="wind speed"):
        bem_solve(paper, 0.0, 10.0)
    with pytest.raises(ModelError, match="rotor speed"):
        bem_solve(paper, 5.0, -1.0)
    with pytest.raises(ModelError, match="density"):
        bem_solve(paper, 5.0, 10.0, rho=0.0)
    with pytest.raises(ModelError, match="uniform"):
        rotor_tables(paper, np.array([0.0, 1.0, 3.0]))
    with pytest.raises(ModelError, match="increasing"):
        Blade(np.array([0.5, 0.4]), np.ones(2), np.zeros(2), paper.polars[:2], 3, 1.0, 0.1)
    with pytest.raises(ModelError, match="within hub"):
        Blade(np.array([0.5, 1.2]), np.ones(2), np.zeros(2), paper.polars[:2], 3, 1.0, 0.1)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chord_scale=st.floats(0.2, 4.0), twist_shift=st.floats(-0.3, 0.5), pitch=st.floats(-0.3, 1.6),
       tsr=st.floats(0.0, 25.0), drag=st.booleans(), swirl=st.booleans())
def test_any_blade_any_state_converges_below_betz(paper, chord_scale, twist_shift, pitch, tsr, drag, swirl):
    """Scaled/twisted variants of the paper blade at any pitch and tsr: a finite solution, CP below
    Betz; with drag in the induction (loads balanced by momentum/Buhl) and no station in the
    propeller-brake state (φ < 0, a > 1, where real rotors exceed it too) CT stays below Buhl's 2."""
    blade = Blade(paper.r, paper.chord * chord_scale, paper.twist + twist_shift, paper.polars, 3, 1.1, 0.12)
    opts = BemOptions(tangential_induction=swirl, axial_drag=drag, tangential_drag=drag)
    res = bem_solve(blade, 10.0, tsr * 10.0 / 1.1, pitch, options=opts)
    vals = np.concatenate([[res.ct, res.cq, res.cp, res.a_mean], res.a, res.ap, res.phi, res.fn, res.ft])
    assert np.all(np.isfinite(vals))
    assert res.cp < 16.0 / 27.0
    if drag and np.all(res.phi > 0.0):
        assert res.ct < 2.0


def test_swrt_tables_are_smooth(swrt):
    tab = rotor_tables(swrt, np.linspace(0.0, 20.0, 401), math.radians(11.44))
    assert np.max(np.abs(np.diff(tab.ct))) < 0.03
    assert np.max(np.abs(np.diff(tab.cq))) < 0.005
    assert np.max(np.abs(np.diff(tab.a_mean))) < 0.01
