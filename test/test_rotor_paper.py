"""The rotor designed for the paper's turbine (config/airfoils/paper_blade.dat)."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

from furl_twin.io.airfoil import read_airfoil, read_blade_table
from furl_twin.model.rotor import optimal_tsr, rotor_tables, runaway_tsr

AIRFOILS = Path(__file__).resolve().parents[1] / "config" / "airfoils"
R, R_HUB = 1.1, 0.12


def schmitz_blade(tip_radius: float, hub_radius: float, n_blades: int, design_tsr: float, design_alpha: float,
                  design_cl: float, n_stations: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, chord, twist) (m, m, rad) of a blade by Schmitz's optimum (wake rotation included), how
    config/airfoils/paper_blade.dat was designed: for design tip-speed ratio λ and local
    λ_r = λ r/R the inflow angle φ = (2/3)·atan(1/λ_r), the chord c = 16πr/(B c_l,d)·sin²(atan(1/λ_r)/3)
    (Gasch & Twele, Wind Power Plants, §5), the twist φ − α_d; n_stations radii sine-spaced towards the tip."""
    u = np.linspace(0.0, 1.0, n_stations)
    r = hub_radius + (tip_radius - hub_radius) * np.sin(0.5 * np.pi * u)
    psi = np.arctan(1.0 / (design_tsr * r / tip_radius))
    chord = 16.0 * np.pi * r / (n_blades * design_cl) * np.sin(psi / 3.0) ** 2
    return r, chord, 2.0 / 3.0 * psi - design_alpha


@pytest.fixture(scope="module")
def tables():
    blade = read_blade_table(AIRFOILS / "paper_blade.dat", 3, R, R_HUB)
    return blade, rotor_tables(blade)


def test_blade_file_is_the_documented_schmitz_design():
    blade = read_blade_table(AIRFOILS / "paper_blade.dat", 3, R, R_HUB)
    pol = read_airfoil(AIRFOILS / "SH3052Mod_AllRe_Hanley.dat")
    cl_d = float(pol.evaluate(math.radians(4.0))[0])
    assert cl_d == pytest.approx(1.3608)
    # 4° is where this polar's glide ratio peaks (on its 1° table)
    a = np.radians(np.arange(-4.0, 12.0))
    cl, cd = pol.evaluate(a)
    assert np.degrees(a[np.argmax(cl / cd)]) == pytest.approx(4.0)
    r, c, t = schmitz_blade(R, R_HUB, 3, 6.5, math.radians(4.0), cl_d, 15)
    np.testing.assert_allclose(blade.r, r, atol=1e-5)
    np.testing.assert_allclose(blade.chord, c, atol=1e-5)
    np.testing.assert_allclose(blade.twist, t, atol=math.radians(1e-4))


def test_thrust_level_at_the_operating_tsr(tables):
    blade, tab = tables
    t_opt = optimal_tsr(tab)
    ct, cq, cp, a = tab.lookup(t_opt)
    assert 5.5 < t_opt < 7.0
    assert 0.35 < cp < 16.0 / 27.0
    assert 0.85 <= ct * R * R <= 1.05
    # also at the config's default operating tsr (6.0) and the design tsr (6.5)
    for t in (6.0, 6.5):
        assert 0.85 <= tab.lookup(t)[0] * R * R <= 1.05
    assert runaway_tsr(tab) > 1.5 * t_opt
    assert 0.0 < tab.parked_ct < 0.2 and tab.parked_cq > 0.0


def test_figures_quoted_in_the_blade_file_are_current(tables):
    blade, tab = tables
    text = (AIRFOILS / "paper_blade.dat").read_text()
    m = re.search(r"CP peak ([\d.]+) at tsr ([\d.]+), where\s*!?\s*CT = ([\d.]+), so CT R\^2 = ([\d.]+)", text)
    assert m, "the derivation comment lost its BEM figures"
    cp_q, tsr_q, ct_q, ctr2_q = map(float, m.groups())
    t_opt = optimal_tsr(tab)
    ct, _, cp, _ = tab.lookup(t_opt)
    assert cp == pytest.approx(cp_q, abs=0.0015)
    assert t_opt == pytest.approx(tsr_q, abs=0.06)
    assert ct == pytest.approx(ct_q, abs=0.006)
    assert ct * R * R == pytest.approx(ctr2_q, abs=0.006)
