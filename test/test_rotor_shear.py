"""The rotor in a wind that varies across its disk: the skewed BEM's shear rows against a direct
azimuth integration, their sign, the kernel's linear field (rotor centre, disk shear, the vane at its
own point), the uniform path unchanged bit for bit, and OpenFAST's SHEAR17."""
from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from furl_twin.io.config import load_config
from furl_twin.io.tables import rotor_inputs
from furl_twin.model import geometry, tables
from furl_twin.model.rotor import skew_bem
from furl_twin.sim.twin import Twin
from paths import PAPER_CONFIG, REPO, SWRT_CONFIG

RPM = 30.0 / math.pi
_spec = importlib.util.spec_from_file_location("validate_fullfield", REPO / "scripts" / "validate_fullfield.py")
vf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vf)


@pytest.fixture(scope="module")
def polar_spec():
    """config/swrt.yaml with its elements loaded by the polars alone (one tip-Mach slab, no held tip
    node), as test_rotor_skewed: the tables against the direct integration of the same polars."""
    return load_config(SWRT_CONFIG, skew_airfoil_loads="table", skew_end_nodes="loss",
                       blade_flap_aero_damping="resolved", blade_flap_static="hinge")


def _rows(spec, first: int, lam: float, chi: float) -> np.ndarray:
    """The six shear rows from `first` (tables.SK_SH1 or SK_SH2), bilinear at (λ, χ) (one slab)."""
    out = []
    for c in range(6):
        grid = spec.skew_coef[first + c]
        row = np.array([np.interp(lam, spec.skew_tsr, grid[j]) for j in range(spec.skew_chi.size)])
        out.append(np.interp(chi, spec.skew_chi, row))
    return np.array(out)


def test_shear_rows_match_direct_integration(polar_spec):
    """Between the grid's nodes the tables' shear response is the direct integration's, along ê₁ and ê₂."""
    spec = polar_spec
    blade, opt, pitch = rotor_inputs(spec.values)
    k = spec.values["skew_redistribution_factor"]
    coefs = list(skew_bem.SHEAR_COEFS)
    for lam, skew_deg in ((5.6, 19.5), (7.3, 28.5), (4.1, 10.0)):
        chi = math.radians(skew_deg)
        wind = np.array([math.cos(chi), 0.0, math.sin(chi)])
        om = lam / blade.tip_radius
        base = skew_bem.hub_loads(blade, wind, om, pitch, rho=1.0, options=opt, skew_factor=k, n_azimuth=72)["coef"]
        for first, shear in ((tables.SK_SH1, (0.05, 0.0)), (tables.SK_SH2, (0.0, 0.05))):
            h = skew_bem.hub_loads(blade, wind, om, pitch, rho=1.0, options=opt, skew_factor=k, n_azimuth=72,
                                   shear=shear)["coef"]
            direct = (h[coefs] - base[coefs]) / 0.05
            np.testing.assert_allclose(_rows(spec, first, lam, chi), direct, rtol=0.05, atol=4e-3)


def test_shear_response_is_linear_where_rotors_run(swrt_rotor):
    """SHEAR17's state (17 m/s, 412 rpm, 20° skew): the hub yaw moment of the tip's s = 0.15 is three
    times that of s = 0.05 within 3 %, and −0.15 gives its opposite within 5 %: the tables' central
    difference holds over the shears the SWRT meets."""
    v, blade, opt, pitch, _, frame = swrt_rotor
    wn = 17.0 * np.array([math.cos(math.radians(-19.0)), math.sin(math.radians(19.0)), 0.0])
    ws = frame @ wn
    om = 412.0 / RPM

    ip = ws.copy()
    ip[0] = 0.0
    e1 = ip / np.linalg.norm(ip)
    e2 = np.cross([1.0, 0.0, 0.0], e1)

    def yaw_moment(s):
        """The hub's yaw moment (N·m) in a shear s along the lateral axis, ŷ = (0, 1, 0) in the shaft frame."""
        h = skew_bem.hub_loads(blade, ws, om, pitch, rho=1.0, options=opt, n_azimuth=36, shear=(s * e1[1], s * e2[1]))
        return (frame.T @ h["moment"])[2]

    m0 = yaw_moment(0.0)
    d1, d3, dm = (yaw_moment(s) - m0 for s in (0.05, 0.15, -0.15))
    assert d3 == pytest.approx(3.0 * d1, rel=0.03)
    assert dm == pytest.approx(-d3, rel=0.05)


def test_more_wind_on_the_left_yaws_the_rotor_clockwise(swrt_rotor):
    """A stronger wind on the rotor's +lateral side (left, looking downwind) pushes that side
    downwind: the hub's yaw moment about the apex turns negative, as OpenFAST's SHEAR17 yaws from
    −19° to −35° at +0.3 shear."""
    v, blade, opt, pitch, _, frame = swrt_rotor
    ws = frame @ np.array([17.0, 0.0, 0.0])
    om = 412.0 / RPM
    ip = ws.copy()
    ip[0] = 0.0
    e1 = ip / np.linalg.norm(ip)  # the shaft tilt's in-plane wind
    e2 = np.cross([1.0, 0.0, 0.0], e1)
    base = skew_bem.hub_loads(blade, ws, om, pitch, rho=1.0, options=opt, n_azimuth=36)
    left = skew_bem.hub_loads(blade, ws, om, pitch, rho=1.0, options=opt, n_azimuth=36, shear=(0.1 * e1[1], 0.1 * e2[1]))
    assert (frame.T @ (left["moment"] - base["moment"]))[2] < -100.0


def _field(v, du_dy=0.0, du_dz=0.0, wy=0.0, wz=0.0) -> np.ndarray:
    w = np.zeros((1, 12))
    w[0, :3] = (v, wy, wz)
    w[0, 6] = du_dy
    w[0, 9] = du_dz
    return w


def test_twin_yaws_the_way_the_shear_pushes(swrt_spec):
    tw = Twin(swrt_spec)
    x = np.array([[math.radians(-19.0), math.radians(4.0), 0.0, 0.0, 412.0 / RPM, 0.0]])
    flat = tw.loads(x, _field(17.0))
    sheared = tw.loads(x, _field(17.0, du_dy=17.0 * 0.3 / 5.8))
    assert sheared["yaw_moment_rotor"][0] < flat["yaw_moment_rotor"][0] - 200.0
    against = tw.loads(x, _field(17.0, du_dy=-17.0 * 0.3 / 5.8))
    assert against["yaw_moment_rotor"][0] > flat["yaw_moment_rotor"][0] + 200.0


@pytest.mark.parametrize("config", [SWRT_CONFIG, PAPER_CONFIG])
def test_zero_gradients_give_the_uniform_results_bit_for_bit(config, swrt_spec, paper_spec):
    spec = swrt_spec if config == SWRT_CONFIG else paper_spec
    a, b = Twin(spec), Twin(spec)
    t = np.arange(400) * 0.01
    w3 = np.column_stack([12.0 + 2.0 * np.sin(t), 1.5 * np.cos(0.7 * t), 0.3 * np.sin(0.4 * t)])
    w12 = np.zeros((t.size, 12))
    w12[:, :3] = w3
    oa, ob = a.advance(w3, 0.01), b.advance(w12, 0.01)
    assert np.array_equal(oa.data, ob.data)
    x = a.x.copy()
    assert np.array_equal(a.derivatives(x, w3[-1:])[1], b.derivatives(x, w12[-1:])[1])


def test_the_vane_takes_the_field_at_its_own_point(swrt_spec):
    """The vane's force in a linear field is the one it has in the uniform wind the field gives at the
    vane's point (R_z(θ) r_vane about the hub point, the rotor centre's height off it)."""
    tw = Twin(swrt_spec)
    yaw = math.radians(-30.0)
    x = np.array([[yaw, 0.0, 0.0, 0.0, 400.0 / RPM, 0.0]])
    g = geometry.from_values(swrt_spec.values)
    vane, rc = np.asarray(g.vane_ac), np.asarray(g.rotor_center)
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.array([c * vane[0] - s * vane[1], s * vane[0] + c * vane[1], vane[2] - rc[2]])
    grad = np.array([[0.0, 0.9, 0.1], [0.05, 0.0, 0.02], [0.1, 0.0, 0.0]])  # ∂u_i/∂x_j
    field = np.zeros((1, 12))
    field[0, :3] = (16.0, 1.0, 0.2)
    for j in range(3):
        field[0, 3 + 3 * j:6 + 3 * j] = grad[:, j]
    at_vane = field[0, :3] + grad @ d
    assert tw.loads(x, field)["yaw_moment_vane"][0] == pytest.approx(
        tw.loads(x, at_vane[None])["yaw_moment_vane"][0], rel=1e-9)
    assert tw.loads(x, field)["yaw_moment_vane"][0] != pytest.approx(
        tw.loads(x, field[:, :3])["yaw_moment_vane"][0], rel=1e-3)


def test_the_rotor_takes_the_field_at_its_centre(swrt_spec):
    """A field that only varies along the shaft-normal lateral axis gives the rotor the wind at its
    centre (R_z(θ) r_c about the hub point): its thrust is the uniform wind's there, less the shear's."""
    tw = Twin(swrt_spec)
    yaw = 0.0
    x = np.array([[yaw, math.radians(3.0), 0.0, 0.0, 300.0 / RPM, 0.0]])
    rc = np.asarray(geometry.from_values(swrt_spec.values).rotor_center)
    # ∂u/∂x only: no gradient across the disk (the disk is normal to x), a wind that changes along it
    field = _field(14.0)
    field[0, 3] = 0.2
    uniform = tw.loads(x, np.array([[14.0 + 0.2 * rc[0], 0.0, 0.0]]))
    assert tw.loads(x, field)["thrust"][0] == pytest.approx(uniform["thrust"][0], rel=2e-3)


def test_cos2_takes_a_twelve_channel_wind_and_the_shear_moment(paper_spec):
    tw = Twin(paper_spec)
    x = np.array([[math.radians(-10.0), 0.0, 0.0, 0.0, 300.0 / RPM, 0.0]])
    flat = tw.loads(x, _field(10.0))
    sheared = tw.loads(x, _field(10.0, du_dy=0.05))
    assert sheared["yaw_moment_rotor"][0] < flat["yaw_moment_rotor"][0]
    r = Twin(paper_spec).advance(np.repeat(_field(10.0, du_dy=0.05), 300, axis=0), 0.01)
    assert np.all(np.isfinite(r.data))


@pytest.mark.slow
def test_shear17_yaw_and_furl_follow_openfast(swrt_spec):
    """SHEAR17: mean yaw and furl over the ±0.3 shear levels' settled parts within 0.5° of OpenFAST's
    (the zero levels, vertical shear alone, within 1°: docs/validation.md), the yaw change from +0.3
    to −0.3 within 10 % of OpenFAST's 32.3°; in the hub point's wind alone the twin does not move."""
    res = vf.score(swrt_spec)
    for o, w in zip(res["means"]["openfast"], res["means"]["twin"]):
        tol = 0.5 if o["shear"] != 0.0 else 1.0
        assert w["yaw"] == pytest.approx(o["yaw"], abs=tol), o["shear"]
        assert w["furl"] == pytest.approx(o["furl"], abs=tol), o["shear"]
    assert abs(vf.yaw_swing(res["means"]["hub_point"])) < 0.5
    so, sw = vf.yaw_swing(res["means"]["openfast"]), vf.yaw_swing(res["means"]["twin"])
    assert so == pytest.approx(-32.3, abs=0.1)
    assert sw == pytest.approx(so, rel=0.10)


def test_the_inflow_wind_source_gives_its_own_gradient():
    """The validation's SHEAR17 wind: its linear field is the InflowWind law at the centre and that
    law's gradient (central differences of velocity_at), at +0.3 and −0.3 horizontal shear."""
    src = vf.inflow_wind_source(vf.DATA / "SHEAR17.wnd")
    t, c, h = np.array([55.0, 100.0]), np.array([0.0, 0.0, vf.REF_HEIGHT]), 1e-3
    lf = src.linear_field(t, c, 2.9)
    np.testing.assert_allclose(lf[:, :3], src.velocity3(t), rtol=1e-12)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        d = (src.velocity_at(t, (c + e)[None]) - src.velocity_at(t, (c - e)[None]))[:, 0] / (2 * h)
        np.testing.assert_allclose(lf[:, 3 + 3 * j:6 + 3 * j], d, atol=1e-6)
    assert lf[0, 6] == pytest.approx(17.0 * 0.3 / 5.8) and lf[1, 6] == pytest.approx(-17.0 * 0.3 / 5.8)


def test_unsteady_aero_lags_the_shear_moment(swrt_rotor):
    """UnsteadyAero run through the revolution (the shear rows of a 'ua_cycle' rotor) turns the rigid
    rotor's 1P shear moment a little further round and lowers it a few per cent against its steady
    state, as a lifting element lags a once-per-revolution change of its angle of attack."""
    from furl_twin.model.rotor import unsteady_airfoil

    v, blade, opt, pitch, ua, _ = swrt_rotor
    mach = 412.0 / RPM * blade.tip_radius / v["speed_of_sound"]
    steady = unsteady_airfoil.station_coefficients(blade.polars, ua, blade.r, blade.tip_radius, mach,
                                                   skew_bem.POLAR_GRID)
    grid = (np.array([6.0, 7.0]), np.radians([18.0, 24.0]))
    k = v["skew_redistribution_factor"]
    a = skew_bem.shear_tables(blade, *grid, pitch, opt, k, 16, steady, True, 0.04)
    b = skew_bem.shear_tables(blade, *grid, pitch, opt, k, 16, None, True, 0.04,
                              (ua, mach, v["speed_of_sound"], v["ua_time_step"]))
    for first in (0, 6):  # along ê₁, along ê₂: the in-plane moment (M1, M2) as a complex number
        za, zb = a[first + 4] + 1j * a[first + 5], b[first + 4] + 1j * b[first + 5]
        ratio = np.abs(zb) / np.abs(za)
        turn = np.degrees(np.angle(zb / za))
        assert np.all((ratio > 0.9) & (ratio < 1.0)), ratio
        assert np.all((np.abs(turn) > 4.0) & (np.abs(turn) < 20.0)), turn
        assert np.all(np.sign(turn) == np.sign(turn.flat[0]))
