"""UnsteadyAero's steady state (UA_Mod 3, furl_twin.analysis.ua_steady) on the SWRT airfoils, and
what it does to the skewed BEM's loads at OpenFAST's states (issue 8, docs/validation.md §2)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.analysis import ua_steady
from furl_twin.errors import FurlTwinError, ModelError
from furl_twin.io import airfoil
from furl_twin.io.openfast import read_output
from furl_twin.model.rotor import skew_bem, unsteady_airfoil
from paths import REPO, SWRT

RPM = 30.0 / math.pi
SH3052 = REPO / "config" / "swrt" / "SH3052Mod_AllRe_Hanley.dat"


@pytest.fixture(scope="module")
def swrt(swrt_rotor):
    """conftest's SWRT rotor (values, blade, options, pitch, UA constants, shaft frame)."""
    return swrt_rotor


def _shaft_wind(frame, yaw_deg, wind):
    th = math.radians(yaw_deg)
    w = np.asarray(wind, dtype=float)
    return frame @ np.array([math.cos(th) * w[0] + math.sin(th) * w[1], -math.sin(th) * w[0] + math.cos(th) * w[1], w[2]])


def test_reads_the_first_tables_ua_constants():
    ua = airfoil.read_ua_parameters(SH3052)
    assert math.degrees(ua.alpha0) == pytest.approx(-10.152)
    assert ua.c_nalpha == pytest.approx(6.249)
    assert ua.cd0 == pytest.approx(0.0171)


def test_a_table_without_ua_data_is_refused(tmp_path):
    bad = tmp_path / "no_ua.dat"
    bad.write_text(SH3052.read_text().replace("True          InclUAdata", "False         InclUAdata", 1))
    with pytest.raises(FurlTwinError, match="InclUAdata"):
        airfoil.read_ua_parameters(bad)


def test_attached_chord_force_gives_the_table_back():
    """Where the table's chord force is within the potential-flow value the steady state is the table."""
    ua = airfoil.read_ua_parameters(SH3052)
    p = airfoil.read_airfoil(SH3052)
    alpha = np.radians(np.arange(-3.0, 9.0, 0.5))
    cl, cd = np.interp(alpha, p.alpha, p.cl), np.interp(alpha, p.alpha, p.cd)
    l, d = unsteady_airfoil.steady_coefficients(alpha, cl, cd, ua, 0.2)
    cc = cl * np.sin(alpha) - (cd - ua.cd0) * np.cos(alpha)
    pot = ua.c_nalpha / math.sqrt(1 - 0.04) * (alpha - ua.alpha0) * np.tan(alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        held = ~((cc / pot + unsteady_airfoil.GONZALEZ_FACTOR) ** 2 < unsteady_airfoil.FC_LIMIT)
    assert np.count_nonzero(~held) >= 15
    np.testing.assert_allclose(l[~held], cl[~held], atol=1e-12)
    np.testing.assert_allclose(d[~held], cd[~held], atol=1e-12)


def test_outer_blade_drag_is_held_at_the_attached_chord_force():
    """α = −6°: the table's drag 0.049 (lower-surface stall) against 0.034 from the potential chord
    force (Mach 0; 0.036 at the outer blade's Mach 0.35)."""
    ua = airfoil.read_ua_parameters(SH3052)
    p = airfoil.read_airfoil(SH3052)
    a = math.radians(-6.0)
    cl, cd = float(np.interp(a, p.alpha, p.cl)), float(np.interp(a, p.alpha, p.cd))
    assert cd == pytest.approx(0.0490, abs=2e-4)
    l0, d0 = unsteady_airfoil.steady_coefficients(a, cl, cd, ua, 0.0)
    cn = cl * math.cos(a) + (cd - ua.cd0) * math.sin(a)
    cc = ua.c_nalpha * (a - ua.alpha0) * math.tan(a)
    assert float(d0) == pytest.approx(cn * math.sin(a) - cc * math.cos(a) + ua.cd0, rel=1e-12)
    assert float(d0) == pytest.approx(0.0336, abs=1e-3)
    assert float(l0) == pytest.approx(cl, abs=3e-3)
    # compressibility raises the potential chord force, so at Mach 0.35 less of the drag is removed
    _, d35 = unsteady_airfoil.steady_coefficients(a, cl, cd, ua, 0.35)
    assert float(d35) == pytest.approx(0.036, abs=1e-3)
    assert float(d0) < float(d35) < cd


def test_mach_one_is_refused():
    ua = airfoil.read_ua_parameters(SH3052)
    with pytest.raises(ModelError, match="Mach"):
        unsteady_airfoil.steady_coefficients(0.0, 1.0, 0.02, ua, 1.0)


def test_table_loads_are_the_skewed_bems_hub_loads(swrt):
    v, blade, opt, pitch, _, _ = swrt
    wind, om = np.array([17.0, 9.0, 1.5]), 55.3
    h = skew_bem.hub_loads(blade, wind, om, pitch, v["rho"], opt, v["skew_redistribution_factor"], 72)
    r = ua_steady.rotor_loads(blade, wind, om, pitch, v["rho"], opt, v["skew_redistribution_factor"], 72)
    np.testing.assert_allclose(r["force"], h["force"], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(r["moment"], h["moment"], rtol=1e-9, atol=1e-6)
    assert r["skew"] == pytest.approx(h["skew"], abs=1e-12)


def test_ua_steady_state_turns_the_unloaded_branch_torque_positive(swrt):
    """At OpenFAST's 20 m/s steady state (yaw −27.67°, 528.5 rpm, generator unloaded: its aerodynamic
    torque ≈ 0) the tables' drag makes the twin's torque −172 N·m; UnsteadyAero's steady state, which
    AeroDyn's loads use, removes that drag and overshoots to > +50 N·m; thrust changes by < 1 %."""
    v, blade, opt, pitch, ua, frame = swrt
    wind = _shaft_wind(frame, -27.67, (20.0, 0.0, 0.0))
    args = (blade, wind, 528.5 / RPM, pitch, v["rho"], opt, v["skew_redistribution_factor"], 24)
    tab = ua_steady.rotor_loads(*args)
    uns = ua_steady.rotor_loads(*args, ua=ua, speed_of_sound=335.0)
    assert tab["torque"] == pytest.approx(-172.0, abs=5.0)
    assert uns["torque"] > 50.0
    assert uns["thrust"] == pytest.approx(tab["thrust"], rel=0.01)


def test_aerodyn_torque_lies_between_the_table_and_the_ua_steady_state(swrt):
    """EDG01's first revolution (12 m/s, 23° skew): AeroDyn's RtAeroMxh is above the tables' torque
    and below the UA steady state's, each ≈ 10 N·m away."""
    v, blade, opt, pitch, ua, frame = swrt
    out = read_output(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")
    c = {k.split("_[")[0]: x for k, x in out.channels.items()}
    om = float(c["RotSpeed"][0]) / RPM
    n = int(round(2 * math.pi / om / float(out.t[1] - out.t[0])))
    wind = _shaft_wind(frame, float(np.mean(c["NacYawP"][:n])),
                       [float(np.mean(c[k][:n])) for k in ("Wind1VelX", "Wind1VelY", "Wind1VelZ")])
    om = float(np.mean(c["RotSpeed"][:n])) / RPM
    args = (blade, wind, om, pitch, v["rho"], opt, v["skew_redistribution_factor"], 24)
    q_of = float(np.mean(c["RtAeroMxh"][:n]))
    q_tab = ua_steady.rotor_loads(*args)["torque"]
    q_ua = ua_steady.rotor_loads(*args, ua=ua, speed_of_sound=335.0)["torque"]
    assert q_tab + 3.0 < q_of < q_ua - 3.0
    assert q_ua - q_tab == pytest.approx(23.0, abs=5.0)


def test_tables_loaded_with_their_own_polars_are_unchanged(swrt):
    """`load_coefficients` equal to the polars gives the shipped tables bit for bit; a misshapen set is refused."""
    v, blade, opt, pitch, _, _ = swrt
    grid = skew_bem.POLAR_GRID
    own = (np.array([np.interp(grid, p.alpha, p.cl) for p in blade.polars]),
           np.array([np.interp(grid, p.alpha, p.cd) for p in blade.polars]))
    tsr, chi = np.arange(6.0, 9.01, 1.0), np.radians(np.arange(0.0, 31.0, 15.0))
    k = v["skew_redistribution_factor"]
    base = skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, opt, k, 8)
    same = skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, opt, k, 8, load_coefficients=own)
    assert np.array_equal(base.coef, same.coef) and np.array_equal(base.asym, same.asym)
    with pytest.raises(ModelError, match="load coefficients"):
        skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, opt, k, 8, load_coefficients=(own[0][:, :10], own[1]))


def test_ua_loads_raise_the_tables_torque_on_the_unloaded_branch(swrt):
    """Tables loaded with the UA steady state (Mach 0.35 along the blade): at λ = 8 and 30° skew the
    torque coefficient rises from below zero to above it, the thrust coefficient moves by < 1 %."""
    v, blade, opt, pitch, ua, _ = swrt
    grid = skew_bem.POLAR_GRID
    load = np.array([unsteady_airfoil.steady_coefficients(grid, np.interp(grid, p.alpha, p.cl), np.interp(grid, p.alpha, p.cd),
                                                   ua[i], 0.35) for i, p in enumerate(blade.polars)])
    tsr, chi = np.array([7.5, 8.0, 8.5]), np.radians([15.0, 30.0, 45.0])
    k = v["skew_redistribution_factor"]
    base = skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, opt, k, 16)
    uns = skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, opt, k, 16, load_coefficients=(load[:, 0], load[:, 1]))
    assert base.coef[skew_bem.MX, 1, 1] < 0.0 < uns.coef[skew_bem.MX, 1, 1]
    assert uns.coef[skew_bem.FX, 1, 1] == pytest.approx(base.coef[skew_bem.FX, 1, 1], rel=0.01)
