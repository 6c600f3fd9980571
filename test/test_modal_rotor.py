"""The modal-blade reference (furl_twin.model.rotor.modal_blade): ElastoDyn's blade modes of the SWRT
deck in the skewed BEM's periodic state, checked against the rigid rotor, a closed form, a time
integration of the same equations, and the deck's own mode frequencies."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.model.rotor import modal_blade as mr
from furl_twin.errors import ModelError
from furl_twin.model.rotor import skew_bem
from paths import SWRT

DECK = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"
WIND = np.array([10.0, 3.0, 1.0])  # shaft frame: 18° of skew


@pytest.fixture(scope="module")
def deck_modes():
    from furl_twin.io.openfast import blade_modes, read_deck

    d = read_deck(DECK)
    return blade_modes(d.blade_struct, d.ed.num("TipRad"), d.ed.num("HubRad"), int(d.ed.num("BldNodes")))


def _system(deck_modes, blade, names=("flap1",), axis_deg=11.44, stiffer=1.0):
    s = mr.modal_system(deck_modes, names, math.radians(axis_deg), blade.r)
    if stiffer != 1.0:
        s = mr.ModalSystem(s.names, s.dx, s.dt, s.mass, s.stiffness * stiffer, s.centrifugal, s.softening,
                           s.damping * stiffer, s.weight, s.phi, s.slope)
    return s


def test_the_deck_modes_are_elastodyns(swrt_rotor, deck_modes):
    """Flap mode 1 alone at rest is the config's blade_flap_frequency (2.83 Hz); with mode 2 and the
    edge mode the system has ElastoDyn's three frequencies, and spinning stiffens them all."""
    v, blade = swrt_rotor[0], swrt_rotor[1]
    one = _system(deck_modes, blade)
    assert one.frequencies()[0] == pytest.approx(v["blade_flap_frequency"], rel=1e-3)
    three = _system(deck_modes, blade, ("flap1", "flap2", "edge"))
    rest, spinning = three.frequencies(), three.frequencies(500.0 * math.pi / 30.0)
    assert 2.5 < rest[0] < 3.0 and 15.0 < rest[1] < 20.0 and 15.0 < rest[2] < 20.0
    assert np.all(spinning > rest)
    assert one.mass[0, 0] == pytest.approx(float((deck_modes.mass * deck_modes.shape("flap1", deck_modes.r)[0] ** 2).sum()))
    # flap and edge are orthogonal in mass; the pitched edge mode's in-plane motion spins soft
    assert three.mass[0, 2] == pytest.approx(0.0, abs=1e-12) and three.softening[2, 2] > three.softening[0, 0] > 0.0


def test_an_undeflected_rotor_is_the_skewed_bems(swrt_rotor, deck_modes):
    v, blade, opt, pitch = swrt_rotor[:4]
    rigid = mr.periodic_rotor(blade, _system(deck_modes, blade), WIND, 40.0, pitch=pitch, rho=v["rho"], options=opt,
                              fixed_end_nodes=True, rigid=True)
    direct = skew_bem.hub_loads(blade, WIND, 40.0, pitch, v["rho"], opt, n_azimuth=72, fixed_end_nodes=True)
    np.testing.assert_allclose(rigid.force, direct["force"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rigid.moment, direct["moment"], rtol=1e-9, atol=1e-9)


def test_stiff_blades_pass_the_rigid_loads(swrt_rotor, deck_modes):
    v, blade, opt, pitch = swrt_rotor[:4]
    kw = dict(pitch=pitch, rho=v["rho"], options=opt, fixed_end_nodes=True)
    stiff = mr.periodic_rotor(blade, _system(deck_modes, blade, stiffer=1e5), WIND, 40.0, **kw)
    rigid = mr.periodic_rotor(blade, _system(deck_modes, blade), WIND, 40.0, rigid=True, **kw)
    soft = mr.periodic_rotor(blade, _system(deck_modes, blade), WIND, 40.0, **kw)
    np.testing.assert_allclose(stiff.moment, rigid.moment, rtol=2e-4, atol=0.05)
    assert np.abs(soft.moment - rigid.moment)[1:].max() > 20.0  # the flexible blades change the in-plane moment


def test_the_weight_alone_drives_the_pitched_mode_as_its_closed_form(swrt_rotor, deck_modes):
    """In vacuum (ρ → 0) the weight loads a mode pitched by ϑ once per revolution through its in-plane
    share: M q̈ + C q̇ + K(Ω) q = S (g⃗·d̂), S = ∫m φ dr, d̂ = cos ϑ x̂ + sin ϑ t̂(β)."""
    v, blade, opt, pitch = swrt_rotor[:4]
    s = _system(deck_modes, blade)
    om, gravity = 30.0, np.array([-1.3, 0.4, -9.7])
    res = mr.periodic_rotor(blade, s, WIND, om, gravity, pitch=pitch, rho=1e-12, options=opt, harmonics=1)
    # t̂ = −sin β ê₁ + cos β ê₂ with ê₁ the in-plane wind's direction
    e1 = res.e1
    e2 = np.cross([1.0, 0.0, 0.0], e1)
    w, ca, sa = s.weight[0], s.dx[0], s.dt[0]
    k = s.stiffness[0, 0] + om ** 2 * (s.centrifugal[0, 0] - s.softening[0, 0]) - s.mass[0, 0] * om ** 2
    c = s.damping[0, 0] * om
    f_cos, f_sin = w * sa * (gravity @ e2), -w * sa * (gravity @ e1)
    a_c, a_s = np.linalg.solve([[k, c], [-c, k]], [f_cos, f_sin])
    mean = w * ca * gravity[0] / (k + s.mass[0, 0] * om ** 2)
    np.testing.assert_allclose(res.harmonics[0], [mean, a_c, a_s], rtol=1e-6)


def _time_domain(blade, s, wind, om, opts, revolutions=10, steps=96):
    """RK4 of the same modal equation (one mode), an independent assembly: (β, q) of the last revolution."""
    pitch, rho, opt = opts
    phi, slope = s.phi[0], s.slope[0]
    dx, dt = s.dx[0], s.dt[0]
    ip = wind.copy()
    ip[0] = 0.0
    vip = float(np.linalg.norm(ip))
    k = s.stiffness[0, 0] + om ** 2 * (s.centrifugal[0, 0] - s.softening[0, 0])

    def accel(beta, q, qd):
        along = vip * math.cos(beta)
        dvn = (-q * slope * dx * along - qd * phi * dx)[None, :]
        dvt = (q * slope * dt * along + qd * phi * dt)[None, :]
        out = skew_bem.deflected_loads(blade, wind, om, dvn, dvt, pitch, opt, beta=np.array([beta]))
        gen = 0.5 * rho * np.trapezoid(phi * (out["fn"][0] * dx + out["ft"][0] * dt), blade.r)
        return (gen - s.damping[0, 0] * qd - k * q) / s.mass[0, 0]

    h = 2.0 * math.pi / om / steps
    q, qd, beta = 0.0, 0.0, 0.0
    trace = []
    for n in range(revolutions * steps):
        k1q, k1v = qd, accel(beta, q, qd)
        k2q, k2v = qd + 0.5 * h * k1v, accel(beta + 0.5 * h * om, q + 0.5 * h * k1q, qd + 0.5 * h * k1v)
        k3q, k3v = qd + 0.5 * h * k2v, accel(beta + 0.5 * h * om, q + 0.5 * h * k2q, qd + 0.5 * h * k2v)
        k4q, k4v = qd + h * k3v, accel(beta + h * om, q + h * k3q, qd + h * k3v)
        q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        beta += h * om
        if n >= (revolutions - 1) * steps:
            trace.append((beta, q))
    return np.array(trace)


def test_the_harmonic_balance_is_the_time_integrations_periodic_state(swrt_rotor, deck_modes):
    """The periodic state solved by harmonic balance (nonlinear loads at 72 azimuths, 3 harmonics)
    against RK4 of the same equation, assembled independently, after 10 revolutions."""
    v, blade, opt, pitch = swrt_rotor[:4]
    s = _system(deck_modes, blade)
    om = 45.0
    res = mr.periodic_rotor(blade, s, WIND, om, pitch=pitch, rho=v["rho"], options=opt, harmonics=3)
    tr = _time_domain(blade, s, WIND, om, (pitch, v["rho"], opt))
    b, q = tr[:, 0], tr[:, 1]
    n = b.size
    got = [q.mean(), 2.0 * (q * np.cos(b)).sum() / n, 2.0 * (q * np.sin(b)).sum() / n]
    x = res.harmonics[0]
    amp = math.hypot(x[1], x[2])
    assert amp > 2e-3  # a real 1P flap (mm) to compare
    np.testing.assert_allclose(got, x[:3], atol=0.01 * amp)


def test_the_response_barely_depends_on_resolution(swrt_rotor, deck_modes):
    v, blade, opt, pitch = swrt_rotor[:4]
    s = _system(deck_modes, blade, ("flap1", "flap2"))
    kw = dict(pitch=pitch, rho=v["rho"], options=opt, fixed_end_nodes=True)
    base = mr.periodic_rotor(blade, s, WIND, 45.0, **kw)
    fine = mr.periodic_rotor(blade, s, WIND, 45.0, n_azimuth=144, harmonics=3, **kw)
    lin = mr.periodic_rotor(blade, s, WIND, 45.0, linear=True, **kw)
    scale = np.abs(base.moment[1:]).max()
    assert np.abs(fine.moment - base.moment)[1:].max() < 0.01 * scale
    assert np.abs(lin.moment - base.moment)[1:].max() < 0.03 * scale
    assert base.residual < 1e-4


def test_bad_inputs_are_refused(swrt_rotor, deck_modes):
    v, blade, opt, pitch = swrt_rotor[:4]
    s = _system(deck_modes, blade)
    with pytest.raises(ModelError, match="modes"):
        mr.modal_system(deck_modes, ("flap3",), 0.0, blade.r)
    with pytest.raises(ModelError, match="harmonics"):
        mr.periodic_rotor(blade, s, WIND, 40.0, harmonics=0)
    with pytest.raises(ModelError, match="n_azimuth"):
        mr.periodic_rotor(blade, s, WIND, 40.0, n_azimuth=8, harmonics=2)
    with pytest.raises(ModelError, match="rotor speed"):
        mr.periodic_rotor(blade, s, WIND, 0.0)
    with pytest.raises(ModelError, match="dvn, dvt"):
        skew_bem.deflected_loads(blade, WIND, 40.0, np.zeros((4, 3)), np.zeros((4, 3)))
    with pytest.raises(ModelError, match="beta"):
        z = np.zeros((4, blade.r.size))
        skew_bem.deflected_loads(blade, WIND, 40.0, z, z, beta=np.zeros(3))


def test_elastodyns_two_flap_modes_make_the_yaw_moment_openfasts_rotor_must(swrt_spec):
    """docs/validation.md, appendix F: at OpenFAST's five steady states the deck's blade with both flap
    modes (linearized, one harmonic, UnsteadyAero through the revolution) makes the rotor yaw moment
    that OpenFAST's must make there within 3 % (or 3 N·m), where the spring hinge alone is 7 % short
    at 20 m/s; the first mode alone is the hinge's there, and the second mode's mean deflection is what
    differs. The twin with the modal tables (config/swrt.yaml, (m)) is within 6 N·m at each."""
    import importlib.util

    from paths import REPO

    spec = importlib.util.spec_from_file_location("modal_rotor_gap", REPO / "scripts" / "modal_rotor_gap.py")
    gap = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gap)
    ref = gap.Reference()
    for v in (8, 12, 16, 20, 24):
        twin = ref.twin(v)
        res = ref.periodic(v, ("flap1", "flap2"), linear=True, harmonics=1)
        made = ref.yaw_moment(res.force, res.moment, twin["generator"])
        assert abs(made - twin["needed"]) <= max(3.0, 0.03 * abs(twin["needed"])), (v, made, twin)
        if v == 20:
            one = ref.periodic(v, ("flap1",), linear=True, harmonics=1)
            assert twin["needed"] - ref.twin(v, hinge=True)["rotor"] < -15.0  # the hinge alone is short here
            assert abs(ref.yaw_moment(one.force, one.moment, twin["generator"]) - made) > 10.0
        assert abs(twin["rotor"] - twin["needed"]) <= 6.0, (v, twin)  # the modal tables (config/swrt.yaml)


# ---- blade_flap_static 'modes': the tables of the modal blades' steady response in the kernel


def _shaft_and_nacelle(swrt_rotor, skew_deg: float, speed: float):
    """A wind at `skew_deg` to the shaft (in the shaft's vertical plane through ŷ), in the shaft
    frame and the nacelle frame."""
    frame = swrt_rotor[5]
    c = math.radians(skew_deg)
    shaft = speed * np.array([math.cos(c), math.sin(c), 0.0])
    return shaft, frame.T @ shaft


def test_the_kernel_adds_the_modal_blades_steady_response(swrt_spec, swrt_rotor, deck_modes):
    """config/swrt.yaml (blade_flap_static 'modes') at a node of the modal tables (tip Mach 0.33,
    λ = 7, χ₀ = 30°), without the blades' weight and at zero yaw rate: the kernel's in-plane hub loads
    less the rigid blades' are the modal reference's change there (flaps 1 and 2, linearized)."""
    from furl_twin.io.tables import SKEW_TIP_MACH_GRID
    from furl_twin.model.rotor import skewed
    from furl_twin.sim.twin import Twin

    v, blade, opt, pitch, ua = swrt_rotor[:5]
    assert v["blade_flap_static"] == "modes"
    mach = float(SKEW_TIP_MACH_GRID[2])
    omega = mach * v["speed_of_sound"] / v["R"]
    shaft, nacelle = _shaft_and_nacelle(swrt_rotor, 30.0, omega * v["R"] / 7.0)

    def kernel(spec):
        tw = Twin(spec)
        out = skewed.loads(*nacelle, omega, 0.0, 0.0, tw.params[0], tw._T)
        return np.array(out[5:8]), np.array(out[8:11])

    (f_mod, m_mod), (f_rig, m_rig) = (kernel(swrt_spec.with_values(blade_flap_first_moment=0.0)),
                                      kernel(swrt_spec.with_values(blade_flap="rigid")))
    system = mr.modal_system(deck_modes, ("flap1", "flap2"), math.radians(v["blade_flap_axis_deg"]), blade.r)
    kw = dict(pitch=pitch, rho=v["rho"], options=opt, fixed_end_nodes=True, harmonics=1,
              unsteady=(ua, v["speed_of_sound"], v["ua_time_step"]))
    flex = mr.periodic_rotor(blade, system, shaft, omega, linear=True, **kw)
    rigid = mr.periodic_rotor(blade, system, shaft, omega, rigid=True, **kw)
    frame = swrt_rotor[5]
    axis = frame[0]
    d_m = frame.T @ (flex.moment - rigid.moment)
    d_m -= (d_m @ axis) * axis
    # the kernel's skew is fast_atan2's (1e-5 rad): a hair off the node
    np.testing.assert_allclose(m_mod - m_rig, d_m, rtol=2e-3, atol=2e-3 * np.abs(d_m).max())
    np.testing.assert_allclose(f_mod - f_rig, frame.T @ (flex.force - rigid.force) - (
        (frame.T @ (flex.force - rigid.force)) @ axis) * axis, rtol=2e-3, atol=0.05)
    assert np.abs(d_m).max() > 30.0  # the blades' flexibility matters here


def test_the_modal_tables_leave_the_hinges_yaw_rate_and_weight(swrt_spec):
    """What the yaw rate and the blades' weight add to the rotor's yaw moment is the hinge's in both
    blade_flap_static choices: the modal tables replace only the steady response to the rigid loads."""
    from furl_twin.model.rotor import spring_hinge
    from furl_twin.sim.twin import Twin

    from furl_twin.sim.twin import OUT_NAMES

    x = np.array([[math.radians(-25.0), math.radians(12.0), 0.0, 0.0, 50.0, 0.0]])
    wind = np.array([[20.0, 0.0, 0.0]])
    iq = OUT_NAMES.index("yaw_moment_rotor") - 6

    def parts(spec, hinge: bool):
        tw = Twin(spec)
        if hinge:
            tw.params[0, spring_hinge.STATIC] = 0.0
        still = tw.derivatives(x, wind)[1][0, iq]
        x2 = x.copy()
        x2[0, 2] = 0.1
        return tw.derivatives(x2, wind)[1][0, iq] - still, still

    weightless = swrt_spec.with_values(blade_flap_first_moment=0.0)
    (rate_m, still_m), (rate_h, still_h) = parts(swrt_spec, False), parts(swrt_spec, True)
    (_, still_m0), (_, still_h0) = parts(weightless, False), parts(weightless, True)
    # the yaw rate also moves the apex, which changes the inflow and so the steady part a little
    assert rate_m == pytest.approx(rate_h, rel=0.01) and abs(rate_m) > 10.0
    assert still_m - still_m0 == pytest.approx(still_h - still_h0, rel=1e-9)
    assert abs(still_m - still_h) > 3.0  # and the steady responses differ


@pytest.mark.parametrize("change, message", [
    ({"skew_airfoil_loads": "ua_steady", "blade_flap_aero_damping": "resolved"},
     "rotor.blade_flap_static: 'modes' needs skew_airfoil_loads 'ua_cycle'"),
    ({"blade_modes_file": "none"}, "rotor.blade_modes_file: blade_flap_static 'modes' needs"),
    ({"blade_modes_file": "swrt/blade.dat"}, "rotor.blade_modes_file: "),
])
def test_bad_modal_inputs_are_refused_by_name(change, message):
    from furl_twin.errors import ConfigError
    from furl_twin.io.config import load_config
    from paths import SWRT_CONFIG

    with pytest.raises(ConfigError) as e:
        load_config(SWRT_CONFIG, **change)
    assert str(e.value).startswith(message) and "\n" not in str(e.value)


def test_the_import_tabulates_elastodyns_blade_where_the_deck_has_both_flap_modes(swrt_spec):
    from paths import CONFIG

    v = swrt_spec.values
    assert v["blade_flap_static"] == "modes" and v["blade_modes_nodes"] == 15
    copied = CONFIG / "swrt" / "elastodyn_blade.dat"
    assert copied.read_bytes() == (SWRT / "SWRT" / "SWRT_Blade.dat").read_bytes()
