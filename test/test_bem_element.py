"""The one BEM element solver (bem.solve_element/element_state) behind the aligned and the skewed
rotor, and the tip-Mach slabs' shared induction solve (skew_bem.reusing_inflow)."""
import math
from pathlib import Path

import numpy as np
import pytest

from furl_twin.io.airfoil import read_blade_table
from furl_twin.model.polar import Polar
from furl_twin.model.rotor import BemOptions, Blade, bem_solve, skew_bem
from furl_twin.model.rotor.bem import element_options, element_state, solve_element

AIRFOILS = Path(__file__).resolve().parents[1] / "config" / "airfoils"


@pytest.fixture(scope="module")
def swrt():
    return read_blade_table(AIRFOILS / "swrt_blade.dat", 3, 2.9, 0.303)


def _on_polar_grid(blade: Blade) -> Blade:
    """The blade with its polars sampled on skew_bem.POLAR_GRID, so both rotors read the same polar."""
    g = skew_bem.POLAR_GRID
    pol = tuple(Polar(g, np.interp(g, p.alpha, p.cl), np.interp(g, p.alpha, p.cd)) for p in blade.polars)
    return Blade(blade.r, blade.chord, blade.twist, pol, blade.n_blades, blade.tip_radius, blade.hub_radius)


@pytest.mark.parametrize("tsr", [0.0, 0.7, 3.0, 6.0, 9.0, 14.0])
def test_the_aligned_and_the_skewed_rotor_solve_an_element_alike(swrt, tsr):
    """At zero skew every element of skew_bem has the aligned rotor's induction: the same solver, read
    on a uniform polar grid in O(1) there and by search here (the two lookups differ in the last bits,
    so the roots agree to Brent's 1e-12 rad, the inductions to 1e-9)."""
    blade = _on_polar_grid(swrt)
    res = bem_solve(blade, 10.0, tsr * 10.0 / blade.tip_radius)
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = skew_bem._packed(blade, 0.0, BemOptions())
    for i, r in enumerate(rs):
        ux, uy, _, _, fa = skew_bem._inflow(1.0, tsr * r / tip, r, sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb,
                                            tip, hub, skew_bem.DEFAULT_SKEW_FACTOR, 0.0, 1.0, False)
        if res.F[i] == 0.0:  # the unloaded tip station
            assert ux == 0.0 and uy == 0.0
            continue
        assert 1.0 - ux == pytest.approx(res.a[i], rel=1e-9, abs=1e-10)
        assert fa == pytest.approx(res.F[i] * res.a[i], rel=1e-9, abs=1e-10)
        if tsr > 0.0:
            assert uy / (tsr * r / tip) - 1.0 == pytest.approx(res.ap[i], rel=1e-9, abs=1e-10)


def test_the_element_root_is_the_residual_zero_in_both_polar_lookups(swrt):
    """solve_element's φ zeroes element_state's residual, with the polar searched and on a uniform grid."""
    blade = _on_polar_grid(swrt)
    i = 10
    r, pol = float(blade.r[i]), blade.polars[i]
    sigma = blade.n_blades * float(blade.chord[i]) / (2.0 * math.pi * r)
    for uniform in (False, True):
        opts = element_options(BemOptions(), uniform_polar=uniform)
        for lam in (0.3, 2.0, 5.0):
            args = (lam, r, sigma, float(blade.twist[i]), pol.alpha, pol.cl, pol.cd, opts, blade.n_blades,
                    blade.tip_radius, blade.hub_radius)
            phi = solve_element(*args)
            assert math.isfinite(phi) and 0.0 < phi < math.pi
            assert abs(element_state(phi, *args)[0]) < 1e-10


def test_the_slabs_share_the_induction_solve_bit_for_bit(swrt):
    """Inside reusing_inflow, tables loaded with other coefficients (another tip-Mach slab) reuse the
    kept induction solve and equal a fresh solve exactly; a changed inflow (cone, shear) is solved anew."""
    tsr, chi = np.linspace(0.0, 12.0, 5), np.radians([0.0, 20.0, 40.0])
    g = skew_bem.POLAR_GRID
    cl = np.array([np.interp(g, p.alpha, p.cl) for p in swrt.polars])
    cd = np.array([np.interp(g, p.alpha, p.cd) for p in swrt.polars])
    other = (1.1 * cl, cd + 0.01)

    def build():
        return [skew_bem.skewed_rotor_tables(swrt, tsr, chi, n_azimuth=8, load_coefficients=lc, cone=c, shear=s)
                for lc, c, s in ((None, 0.0, (0.0, 0.0)), (other, 0.0, (0.0, 0.0)), (other, 0.02, (0.0, 0.0)),
                                 (None, 0.0, (0.05, 0.0)))]

    fresh = build()
    kept = skew_bem.reusing_inflow(build)
    for a, b in zip(fresh, kept):
        for name in ("coef", "asym", "flap_loads"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(fresh[0].coef, fresh[1].coef)  # the loads differ, the induction is shared
    assert not np.array_equal(fresh[1].coef, fresh[2].coef)  # the cone changes the inflow
    assert not np.array_equal(fresh[0].coef, fresh[3].coef)  # so does the shear
