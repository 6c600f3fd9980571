"""UnsteadyAero's Kelvin chain through a revolution (furl_twin.analysis.ua_dynamic): its fixed point
is the closed-form steady state, its lift lags a cycling angle of attack as the shed wake makes it,
and at OpenFAST's unloaded-branch state the once-per-revolution cycle leaves the rotor torque at the
steady state's (issue 8, docs/validation.md, appendix C)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.analysis import ua_dynamic, ua_steady
from furl_twin.errors import ModelError
from furl_twin.io import airfoil
from furl_twin.io.tables import rotor_inputs
from furl_twin.model import tables
from furl_twin.model.rotor import unsteady_airfoil
from paths import REPO

RPM = 30.0 / math.pi
SH3052 = REPO / "config" / "swrt" / "SH3052Mod_AllRe_Hanley.dat"
TIP = REPO / "config" / "swrt" / "SH3052Mod_AllRe_Elem15_Hanley.dat"


@pytest.fixture(scope="module")
def foils():
    return (airfoil.read_airfoil(SH3052), airfoil.read_ua_parameters(SH3052),
            airfoil.read_airfoil(TIP), airfoil.read_ua_parameters(TIP))


def test_reads_the_dynamic_constants_with_aerodyns_defaults(foils):
    _, ua, _, tip = foils
    assert (ua.t_f0, ua.t_v0, ua.t_p, ua.t_vl) == (3.0, 6.0, 1.7, 11.0)
    assert (ua.a1, ua.a2, ua.b1, ua.b2, ua.filt_cutoff) == (0.3, 0.7, 0.14, 0.53, 0.5)
    assert ua.cn1 == pytest.approx(2.307) and ua.cn2 == pytest.approx(-0.8)
    assert tip.cn1 == pytest.approx(1.887)


def test_a_bad_time_constant_is_refused(tmp_path):
    bad = tmp_path / "bad.dat"
    bad.write_text(SH3052.read_text().replace('"Default"     T_f0', "-2            T_f0", 1))
    with pytest.raises(airfoil.AirfoilFileError, match="t_f0 must be > 0"):
        airfoil.read_ua_parameters(bad)


@pytest.mark.parametrize("mach", [0.05, 0.35])
def test_constant_inputs_settle_on_the_closed_form_steady_state(foils, mach):
    """Attached, separated and the unloaded branch's negative angles: the chain's fixed point is
    `unsteady_airfoil.steady_coefficients` (two independent derivations of UnsteadyAero's equations)."""
    p, ua, ptip, tip = foils
    alpha = np.radians(np.array([-8.0, -6.0, -3.0, 0.0, 4.0, 9.0, 12.0, 16.0, -6.0, 2.0]))
    polars = [p] * 8 + [ptip] * 2
    uas = [ua] * 8 + [tip] * 2
    w = np.full(alpha.size, mach * 335.0)
    cl, cd = ua_dynamic.periodic_coefficients(np.tile(alpha, (12, 1)), np.tile(w, (12, 1)), np.full(alpha.size, 0.2),
                                                 polars, uas, 40.0, 335.0, revolutions=10)
    for i, a in enumerate(alpha):
        q = polars[i]
        l, d = unsteady_airfoil.steady_coefficients(a, np.interp(a, q.alpha, q.cl), np.interp(a, q.alpha, q.cd), uas[i], mach)
        assert cl[:, i] == pytest.approx(float(l), abs=1e-6)
        assert cd[:, i] == pytest.approx(float(d), abs=1e-6)


def _lag(foils, chord):
    """Phase (rad) by which the normal force's first harmonic trails a ±2° cycle of α about 2°."""
    p, ua, _, _ = foils
    naz = 72
    psi = 2.0 * math.pi * (np.arange(naz) + 0.5) / naz
    alpha = np.radians(2.0 + 2.0 * np.sin(psi))[:, None]
    w = np.full((naz, 1), 50.0)
    cl, cd = ua_dynamic.periodic_coefficients(alpha, w, [chord], [p], [ua], 20.0, 335.0, dt=2e-4)
    cn = cl[:, 0] * np.cos(alpha[:, 0]) + cd[:, 0] * np.sin(alpha[:, 0])
    h = np.sum(cn * np.exp(-1j * psi))
    return -(np.angle(h) - np.angle(np.sum(np.sin(psi) * np.exp(-1j * psi))))


def test_the_normal_force_lags_a_cycling_angle_more_at_higher_reduced_frequency(foils):
    """Reduced frequency k = Ωc/2W: 0.002 (c = 0.01 m) is quasi-steady, 0.1 (c = 0.5 m) lags as
    the shed wake (Wagner's X₁, X₂) and the pressure lag D_p make it."""
    slow, fast = _lag(foils, 0.01), _lag(foils, 0.5)
    assert abs(slow) < 0.02
    assert 0.05 < fast < 0.5


@pytest.fixture(scope="module")
def swrt(swrt_rotor):
    """conftest's SWRT rotor (values, blade, options, pitch, UA constants, shaft frame)."""
    return swrt_rotor


def test_the_revolutions_cycle_keeps_the_torque_at_the_steady_state(swrt):
    """OpenFAST's 20 m/s state (yaw −27.67°, 528.5 rpm, skew ≈ 30°): through the revolution the
    chain's torque stays within 3 % of the table-to-steady-state gap of the steady state's, while
    OpenFAST's torque (0: unloaded generator) lies 62 % of the way; the 1P dynamics are not it."""
    v, blade, opt, pitch, ua, frame = swrt
    th = math.radians(-27.67)
    wind = frame @ np.array([20.0 * math.cos(th), -20.0 * math.sin(th), 0.0])
    om = 528.5 / RPM
    k = v["skew_redistribution_factor"]
    tab = ua_steady.rotor_loads(blade, wind, om, pitch, v["rho"], opt, k, 36)
    st = ua_steady.rotor_loads(blade, wind, om, pitch, v["rho"], opt, k, 36, ua=ua, speed_of_sound=335.0)
    dy = ua_dynamic.rotor_loads(blade, wind, om, ua, 335.0, pitch, v["rho"], opt, k, 36)
    gap = st["torque"] - tab["torque"]
    assert gap > 200.0
    assert abs(dy["torque"] - st["torque"]) < 0.03 * gap
    assert dy["thrust"] == pytest.approx(st["thrust"], rel=0.01)


def test_bad_inputs_are_refused(foils):
    p, ua, _, _ = foils
    a = np.zeros((8, 1))
    with pytest.raises(ModelError, match="rotor speed"):
        ua_dynamic.periodic_coefficients(a, a + 50.0, [0.2], [p], [ua], 0.0, 335.0)
    with pytest.raises(ModelError, match="same|one shape"):
        ua_dynamic.periodic_coefficients(a, np.zeros((7, 1)), [0.2], [p], [ua], 10.0, 335.0)
    with pytest.raises(ModelError, match="nodes need"):
        ua_dynamic.periodic_coefficients(a, a + 50.0, [0.2, 0.3], [p], [ua], 10.0, 335.0)


def test_cycle_tables_are_the_direct_cycle_at_their_grid_points(swrt):
    """skew_bem.cycle_rotor_tables (the grid's inflow scaled to its tip Mach number, the chain in
    parallel) gives at a grid point the hub loads of ua_dynamic.rotor_loads at the same state."""
    from furl_twin.model.rotor import skew_bem

    v, blade, opt, pitch, ua, _ = swrt
    k = v["skew_redistribution_factor"]
    lam, chi, tip_mach = 6.5, math.radians(24.0), 0.33
    t = skew_bem.cycle_rotor_tables(blade, [lam, lam + 0.5], [chi, chi + 0.05], ua, tip_mach, 335.0, 1e-3, pitch, opt, k,
                                    16, True)
    om = tip_mach * 335.0 / blade.tip_radius
    speed = om * blade.tip_radius / lam
    wind = speed * np.array([math.cos(chi), math.sin(chi), 0.0])
    d = ua_dynamic.rotor_loads(blade, wind, om, ua, 335.0, pitch, 1.0, opt, k, 16, dt=1e-3, revolutions=2,
                               fixed_end_nodes=True)
    q = 0.5 * math.pi * blade.tip_radius ** 2 * speed ** 2
    c = t.coef[:, 0, 0]
    np.testing.assert_allclose(q * c[[skew_bem.FX, skew_bem.F1, skew_bem.F2]], d["force"], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(q * blade.tip_radius * c[[skew_bem.MX, skew_bem.M1, skew_bem.M2]], d["moment"],
                               rtol=1e-6, atol=1e-6)


def test_the_cycle_turns_the_in_plane_moments_and_leaves_the_torque(swrt):
    """OpenFAST's 16 m/s state: through the revolution the rigid rotor's in-plane hub moment is
    25-45 % smaller than at UnsteadyAero's steady state; torque and thrust move by under 2 %."""
    v, blade, opt, pitch, ua, frame = swrt
    th = math.radians(-18.92)
    wind = frame @ np.array([16.0 * math.cos(th), -16.0 * math.sin(th), 0.0])
    om = 361.7 / RPM
    args = (blade, wind, om)
    st = ua_steady.rotor_loads(*args, pitch, v["rho"], opt, v["skew_redistribution_factor"], 36, ua=ua,
                               speed_of_sound=335.0, fixed_end_nodes=True)
    dy = ua_dynamic.rotor_loads(*args, ua, 335.0, pitch, v["rho"], opt, v["skew_redistribution_factor"], 36,
                                fixed_end_nodes=True)
    ratio = np.linalg.norm(dy["moment"][1:]) / np.linalg.norm(st["moment"][1:])
    assert 0.55 < ratio < 0.8
    assert dy["torque"] == pytest.approx(st["torque"], rel=0.02)
    assert dy["thrust"] == pytest.approx(st["thrust"], rel=0.02)


def test_a_ua_cycle_config_builds_its_tables_from_the_stride_grid(monkeypatch, tmp_path):
    """skew_airfoil_loads 'ua_cycle' (on small grids here): every other grid point is the cycle's
    own table, the points between carry the steady tables plus the interpolated change."""
    from furl_twin.io import config as cfg, tables as io_tables
    from furl_twin.model.rotor import skew_bem

    monkeypatch.setattr(io_tables, "SKEW_TSR_GRID", np.linspace(4.0, 8.0, 5))
    monkeypatch.setattr(io_tables, "SKEW_GRID", np.radians(np.arange(10.0, 40.0, 6.0)))
    monkeypatch.setattr(io_tables, "SKEW_TIP_MACH_GRID", np.array([0.2, 0.4]))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    spec = cfg.load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="ua_cycle", blade_flap_static="hinge")
    steady = cfg.load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="ua_steady", blade_flap_aero_damping="resolved",
                            blade_flap_static="hinge")
    assert spec.skew_coef.shape == (tables.SK_N, 2, 5, 5)
    v = spec.values
    blade, opt, pitch = rotor_inputs(v)
    ua = airfoil.blade_ua_parameters(blade, REPO / "config" / "swrt")
    own = skew_bem.cycle_rotor_tables(blade, io_tables.SKEW_TSR_GRID[::2], io_tables.SKEW_GRID[::2], ua, 0.4, 335.0, 1e-3, pitch,
                                      opt, v["skew_redistribution_factor"], io_tables.SKEW_AZIMUTH_POINTS, True)
    np.testing.assert_allclose(spec.skew_coef[:skew_bem.N_COEF, 1, ::2, ::2], own.coef, rtol=1e-9, atol=1e-12)
    mid = spec.skew_coef[:, 1, 1, 1] - steady.skew_coef[:, 1, 1, 1]
    corners = [spec.skew_coef[:, 1, j, i] - steady.skew_coef[:, 1, j, i] for j in (0, 2) for i in (0, 2)]
    np.testing.assert_allclose(mid, np.mean(corners, axis=0), rtol=1e-9, atol=1e-12)
