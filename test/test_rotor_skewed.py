"""Skewed-inflow BEM (rotor_aero 'skewed_bem'): the tables against the aligned BEM, against a direct
azimuth integration and against OpenFAST's own hub loads; the kernel's use of them; vertical wind."""
from __future__ import annotations

import math

import numpy as np
import pytest
import weio

from furl_twin.io.config import load_config
from furl_twin.io.tables import rotor_inputs
from furl_twin.model import geometry, tables
from furl_twin.model.rotor import bem, skew_bem
from furl_twin.sim.twin import Twin
from paths import REPO, SWRT

RPM = 30.0 / math.pi


@pytest.fixture(scope="module")
def swrt(swrt_spec):
    """config/swrt.yaml (rotor_aero 'skewed_bem') with its blade, BEM options and pitch."""
    spec = swrt_spec
    v = spec.values
    blade, opt, _ = rotor_inputs(v)
    return spec, blade, opt, math.radians(v["pitch_deg"])


@pytest.fixture(scope="module")
def polar_spec():
    """config/swrt.yaml with its elements loaded by the polars alone (one tip-Mach slab, no held tip
    node): the table machinery against the direct integration of the same polars."""
    return load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="table", skew_end_nodes="loss",
                       blade_flap_aero_damping="resolved", blade_flap_static="hinge")


def test_zero_skew_is_the_aligned_rotor(swrt):
    _, blade, opt, pitch = swrt
    tsr = np.linspace(0.0, 14.0, 29)
    st = skew_bem.skewed_rotor_tables(blade, tsr, np.radians([0.0, 10.0]), pitch, opt)
    al = bem.rotor_tables(blade, tsr, pitch=pitch, options=opt)
    np.testing.assert_allclose(st.coef[skew_bem.FX, 0], al.ct, atol=2e-4)
    np.testing.assert_allclose(st.coef[skew_bem.MX, 0], al.cq, atol=2e-4)
    np.testing.assert_allclose(st.coef[skew_bem.AMEAN, 0], al.a_mean, atol=1e-6)
    for c in (skew_bem.F1, skew_bem.F2, skew_bem.M1, skew_bem.M2):
        assert np.max(np.abs(st.coef[c, 0])) < 1e-12


def test_skew_lowers_thrust_and_shifts_it_upwind(swrt):
    _, blade, opt, pitch = swrt
    st = skew_bem.skewed_rotor_tables(blade, [6.0, 6.5], np.radians([0.0, 15.0, 30.0]), pitch, opt)
    ct = st.coef[skew_bem.FX, :, 0]
    assert ct[0] > ct[1] > ct[2]
    # Pitt/Peters: more induction downwind (towards +ê₁), so the load centre moves upwind: M₂ > 0
    with_k = st.coef[skew_bem.M2, 2, 0]
    no_k = skew_bem.skewed_rotor_tables(blade, [6.0, 6.5], np.radians([0.0, 30.0]), pitch, opt,
                                        skew_factor=0.0).coef[skew_bem.M2, 1, 0]
    assert with_k > no_k + 0.005


def test_tables_match_direct_integration_between_grid_points(swrt, polar_spec):
    _, blade, opt, pitch = swrt
    spec = polar_spec
    tsr, chi = spec.skew_tsr, spec.skew_chi
    st = skew_bem.SkewTables(tsr, chi, spec.skew_coef[:skew_bem.N_COEF], pitch, spec.values["skew_redistribution_factor"], 16)
    for lam, skew_deg in ((5.6, 19.5), (7.3, 28.5), (8.1, 37.0)):
        wind = 10.0 * np.array([math.cos(math.radians(skew_deg)), 0.0, math.sin(math.radians(skew_deg))])
        direct = skew_bem.hub_loads(blade, wind, lam * 10.0 / blade.tip_radius, pitch, rho=1.0, options=opt, n_azimuth=72)
        table = st.lookup(lam, math.radians(skew_deg))
        np.testing.assert_allclose(table[[skew_bem.FX, skew_bem.MX]], direct["coef"][[skew_bem.FX, skew_bem.MX]],
                                   rtol=0.02, atol=2e-3)
        np.testing.assert_allclose(table[[skew_bem.M1, skew_bem.M2]], direct["coef"][[skew_bem.M1, skew_bem.M2]],
                                   atol=2e-3)


def test_loads_turn_with_the_inflow(swrt):
    """Axisymmetric rotor: turning the in-plane wind by γ about the shaft turns the in-plane loads by γ."""
    _, blade, opt, pitch = swrt
    base = skew_bem.hub_loads(blade, np.array([9.0, 3.0, 0.0]), 20.0, pitch, options=opt)
    g = math.radians(70.0)
    rot = np.array([[1, 0, 0], [0, math.cos(g), -math.sin(g)], [0, math.sin(g), math.cos(g)]])
    turned = skew_bem.hub_loads(blade, rot @ np.array([9.0, 3.0, 0.0]), 20.0, pitch, options=opt)
    np.testing.assert_allclose(turned["force"], rot @ base["force"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(turned["moment"], rot @ base["moment"], rtol=1e-9, atol=1e-9)


def test_thrust_and_torque_against_openfast_hub_loads(swrt):
    """EDG01's first revolution (yaw −16.9°, 8° upflow, 8° shaft tilt: 23° skew): AeroDyn's shaft
    force and torque against the skewed BEM at the same inflow."""
    spec, blade, opt, pitch = swrt
    df = weio.read(str(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")).toDataFrame()
    c = {k.split("_[")[0]: df[k].to_numpy() for k in df.columns}
    om = c["RotSpeed"][0] / RPM
    n = int(round(2 * math.pi / om / (c["Time"][1] - c["Time"][0])))
    g = geometry.from_values(spec.values)
    xs = np.asarray(g.rotor_axis)
    zs = np.array([0.0, 0.0, 1.0]) - xs[2] * xs
    zs /= np.linalg.norm(zs)
    ys = np.cross(zs, xs)
    th = math.radians(c["NacYawP"][0])
    w = np.array([c["Wind1VelX"][0], c["Wind1VelY"][0], c["Wind1VelZ"][0]])
    wn = np.array([math.cos(th) * w[0] + math.sin(th) * w[1], -math.sin(th) * w[0] + math.cos(th) * w[1], w[2]])
    h = skew_bem.hub_loads(blade, np.array([wn @ xs, wn @ ys, wn @ zs]), om, pitch, rho=spec.values["rho"], options=opt)
    assert math.degrees(h["skew"]) == pytest.approx(c["RtSkew"][0], abs=0.5)
    assert h["force"][0] == pytest.approx(np.mean(c["RtAeroFxh"][:n]), rel=0.03)
    assert h["moment"][0] == pytest.approx(np.mean(c["RtAeroMxh"][:n]), rel=0.05)


def test_kernel_uses_the_tables(swrt, polar_spec):
    """The twin's thrust and torque at a yawed, tilted state are the tables' at that λ and skew."""
    _, blade, opt, pitch = swrt
    spec = polar_spec
    tw = Twin(spec)
    yaw, rpm, v = math.radians(-20.0), 300.0, 14.0
    x = np.array([[yaw, math.radians(3.0), 0.0, 0.0, rpm / RPM, 0.0]])
    a = {name: value[0] for name, value in tw.loads(x, np.array([[v, 0.0, 0.0]])).items()}
    axis = np.asarray(geometry.from_values(spec.values).rotor_axis)
    wn = np.array([math.cos(yaw) * v, -math.sin(yaw) * v, 0.0])
    chi = math.acos(wn @ axis / v)
    st = skew_bem.SkewTables(spec.skew_tsr, spec.skew_chi, spec.skew_coef[:skew_bem.N_COEF], pitch, 1.47, 16)
    coef = st.lookup(rpm / RPM * blade.tip_radius / v, chi)
    q = 0.5 * spec.values["rho"] * math.pi * blade.tip_radius ** 2 * v * v
    assert a["thrust"] == pytest.approx(q * coef[skew_bem.FX], rel=1e-4)  # skew from a 1e-5 rad atan2
    assert a["rotor_torque"] == pytest.approx(q * blade.tip_radius * coef[skew_bem.MX], rel=1e-4)
    force = np.array([a["force_x"], a["force_y"], a["force_z"]])
    assert force @ axis == pytest.approx(a["thrust"], rel=1e-6)
    assert np.linalg.norm(force - a["thrust"] * axis) > 1.0  # the in-plane force is there


def test_vertical_wind_reaches_rotor_and_vane(swrt):
    spec = swrt[0]
    tw = Twin(spec)
    x = np.array([[math.radians(-15.0), math.radians(3.0), 0.0, 0.0, 250.0 / RPM, 0.0]])
    flat = tw.loads(x, np.array([[12.0, 0.0, 0.0]]))
    up = tw.loads(x, np.array([[12.0, 0.0, 12.0 * math.tan(math.radians(8.0))]]))
    assert up["thrust"][0] < flat["thrust"][0]  # 8° upflow adds to the 8° shaft tilt: more skew, less thrust
    assert up["yaw_moment_vane"][0] != flat["yaw_moment_vane"][0]


def test_cos2_results_unchanged_by_a_zero_vertical_wind(swrt_spec):
    a, b = Twin(swrt_spec), Twin(swrt_spec)
    w2 = np.column_stack([np.full(500, 12.0), np.linspace(0.0, 3.0, 500)])
    w3 = np.column_stack([w2, np.zeros(500)])
    oa, ob = a.advance(w2, 0.01), b.advance(w3, 0.01)
    assert np.array_equal(oa.data, ob.data)


def test_import_chooses_skewed_bem_from_the_deck(tmp_path):
    from furl_twin.io.openfast_import import import_openfast

    out = tmp_path / "swrt.yaml"
    import_openfast(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst", out, rotor_aero="skewed_bem")
    spec = load_config(out)
    assert spec.values["rotor_aero"] == "skewed_bem"
    assert spec.values["skew_redistribution_factor"] == pytest.approx(15 * math.pi / 32, rel=1e-6)
    assert spec.values["skew_airfoil_loads"] == "ua_cycle" and spec.values["skew_end_nodes"] == "aerodyn"
    assert spec.skew_coef.shape == (tables.SK_N, spec.skew_mach.size, spec.skew_chi.size, spec.skew_tsr.size)


def test_hub_moment_fit_on_openfast_loads():
    """The yaw gains and the side-force gain fitted to EDG01's own hub loads, on the SWRT with
    UnsteadyAero's steady state and the Lock number's flap damping (what config/swrt.yaml was before
    the re-solved damping made the gains unneeded). Without any gain the flapping blades already
    explain most of what separates AeroDyn's hub yaw moment from the rigid quasi-steady rotor's (their
    coning and pitched mode included, 17 N·m rms against the rigid rotor's 55); the fit takes it to
    9 N·m with gains nearer 1 than the rigid rotor needs. A run without the azimuth channel is refused
    in one line."""
    from furl_twin.analysis.hub_moments import HubMomentFitError, fit_yaw_gains
    from furl_twin.io.openfast import read_output

    spec = load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="ua_steady", blade_flap_aero_damping="lock",
                       blade_flap_static="hinge")
    swrt = (spec,)
    outb = [read_output(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")]
    assert swrt[0].values["blade_flap"] == "spring_hinge"
    fit = fit_yaw_gains(swrt[0], outb)
    rigid = fit_yaw_gains(swrt[0].with_values(blade_flap="rigid"), outb)
    assert fit.samples >= 20 and rigid.samples == fit.samples
    assert rigid.rms_before > 50.0 and fit.rms_before < 0.45 * rigid.rms_before
    assert fit.rms_after < 10.0 and fit.rms_after < 0.6 * fit.rms_before and rigid.rms_after < 0.2 * rigid.rms_before
    assert 0.2 < rigid.gain_wake < 0.7 and 0.3 < rigid.gain_asymmetry < 1.0 and 1.1 < rigid.gain_force < 1.7
    assert rigid.gain_wake < fit.gain_wake < 1.0 and rigid.gain_asymmetry < fit.gain_asymmetry < 1.0
    assert 1.0 < fit.gain_force < rigid.gain_force
    with pytest.raises(HubMomentFitError, match="TipClrnc1"):
        fit_yaw_gains(swrt[0], [read_output(SWRT / "SWRT_YFree_VS_EDC01" / "SWRT_YFree_VS_EDC01.outb")])


def test_skewed_component_fields_are_schema_fields():
    from furl_twin import schema
    from furl_twin.model.rotor import skewed

    assert skewed.NAME in schema.BY_NAME["rotor_aero"].choices
    assert all(f.name in schema.BY_NAME for f in skewed.FIELDS)
