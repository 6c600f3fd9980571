"""The flapping-blade rotor (blade_flap 'spring_hinge', furl_twin.model.rotor.spring_hinge.flap): limits
and signs that pin the 1P harmonic balance, and its derivation from the SWRT deck. The closed forms
take the config's values (blade_flap_*, n_blades, the geometry's rotor axis); spring_hinge.flap itself takes
the packed row of its contract, built by the params module's pack."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.io.config import load_config
from furl_twin.io.tables import rotor_inputs
from furl_twin.model import geometry, params as P
from furl_twin.model.rotor import spring_hinge
from furl_twin.sim.twin import Twin
from paths import REPO


HINGE = {"blade_flap_axis_deg": 0.0, "blade_flap_shape_damping": 1.0, "blade_flap_shape_gyro": 1.0,
         "blade_flap_shape_load": 1.0, "blade_flap_first_moment": 0.0, "blade_flap_shape_coning": 1.0}


def _blade(spec, **kw):
    """The values with `kw` changed (a hinge at the apex, its axis along the shaft, unless `kw` says
    otherwise), and the parameter row spring_hinge.flap reads them from: the hinge's own steady response
    (blade_flap_static 'hinge'; the row reads no table)."""
    v = {**spec.with_values(**{**HINGE, **kw}).values, "blade_flap_static": "hinge"}
    return v, P.pack(v, geometry.from_values(v), v["dt"])


def _stiffness(v, om):
    """K_β = I_b((κ − 1)Ω² + ω₀²) of the module docstring, from the config's values."""
    return v["blade_flap_inertia"] * ((v["blade_flap_centrifugal"] - 1.0) * om * om
                                      + (2.0 * math.pi * v["blade_flap_frequency"]) ** 2)


def _delta(v, om):
    """δ = CΩ/K_β without structural damping: C = γ I_b Ω/8 (Lock number γ)."""
    return v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0 * om * om / _stiffness(v, om)


def _hub(blade, m1=30.0, m2=-50.0, thrust=1000.0, omega=30.0, yaw_rate=0.0, ratio=1.0, lag=0.0,
         mode=(0.0, 0.0, 0.0, 0.0, 0.0)):
    v, p = blade
    e1 = np.array([0.0, 1.0, 0.0])
    a = np.asarray(geometry.from_values(v).rotor_axis)
    e2 = np.cross(a, e1)
    out = spring_hinge.flap(thrust, 0.0, 0.0, m1, m2, *e1, *e2, omega, yaw_rate, p, ratio, lag, mode)
    return np.array(out[:3]), np.array(out[3:]), a, e1, e2


def test_stiff_blades_pass_the_rigid_loads_unchanged(swrt_spec):
    """A blade far stiffer than its aerodynamic damping transmits the rigid moment as it is, and
    the thrust barely tilts."""
    f, m, a, e1, e2 = _hub(_blade(swrt_spec, blade_flap_frequency=100.0, blade_lock_number=0.0,
                                  blade_flap_damping_ratio=0.0))
    np.testing.assert_allclose(m, 30.0 * e1 - 50.0 * e2, atol=1e-3)
    np.testing.assert_allclose(f, 1000.0 * a, atol=0.05)


def test_undamped_flap_keeps_the_moment_and_tilts_the_thrust_against_it(swrt_spec):
    """Without damping the hub still takes the whole moment (the spring carries it), and the tip-path
    plane tilts by β = (2/B)(ŝ × M)/K, so the in-plane force is −T β."""
    blade = _blade(swrt_spec, blade_lock_number=0.0, blade_flap_damping_ratio=0.0)
    v, om = blade[0], 30.0
    f, m, a, e1, e2 = _hub(blade, omega=om)
    np.testing.assert_allclose(m, 30.0 * e1 - 50.0 * e2, atol=1e-9)
    beta = (2.0 / v["n_blades"]) * np.cross(a, 30.0 * e1 - 50.0 * e2) / _stiffness(v, om)
    np.testing.assert_allclose(f - 1000.0 * a, -1000.0 * beta, atol=1e-9)


def test_damping_turns_the_moment_in_the_sense_of_rotation_and_shrinks_it(swrt_spec):
    """With damping δ = CΩ/K the moment turns by atan δ about the spin axis and shrinks by
    1/√(1 + δ²): the flapping disk lags its forcing by the phase of a damped oscillator."""
    blade = _blade(swrt_spec, blade_flap_damping_ratio=0.0)
    om = 40.0
    f, m, a, e1, e2 = _hub(blade, omega=om)
    delta = _delta(blade[0], om)
    m0 = 30.0 * e1 - 50.0 * e2
    expect = (m0 + delta * np.cross(a, m0)) / (1.0 + delta * delta)
    np.testing.assert_allclose(m, expect, atol=1e-9)
    assert 0.2 < delta < 2.0
    # reversed rotation turns it the other way
    _, mr, *_ = _hub(blade, omega=-om)
    np.testing.assert_allclose(mr, (m0 - delta * np.cross(a, m0)) / (1.0 + delta * delta), atol=1e-9)


def test_yaw_rate_makes_yaw_damping_of_the_gyroscopic_flapping(swrt_spec):
    """A yaw rate θ̇ moves each element out of the disk at θ̇ r ẑ_ip·ẑ_b and flaps the blades
    gyroscopically; with the blades' aerodynamic damping C the hub takes the yaw moment
    −(B/2)(C + 2δΩ I_b)/(1 + δ²) |ẑ_ip|² θ̇ that opposes it: the disk's own damping, turned by the
    flapping, and the gyroscopic flapping's (a rigid rotor's gyroscopic moment has no yaw part)."""
    blade = _blade(swrt_spec, blade_flap_damping_ratio=0.0)
    v, (om, rate) = blade[0], (30.0, 0.1)
    _, m, a, *_ = _hub(blade, m1=0.0, m2=0.0, thrust=0.0, omega=om, yaw_rate=rate)
    delta = _delta(v, om)
    zip2 = 1.0 - a[2] ** 2
    ib, c = v["blade_flap_inertia"], v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0 * om
    expect = -0.5 * v["n_blades"] * (c + 2.0 * delta * om * ib) / (1 + delta ** 2) * zip2 * rate
    assert m[2] == pytest.approx(expect, rel=1e-9)
    assert m[2] < 0.0
    # rigid blades (no flapping) keep the disk's own part alone
    stiff = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_frequency=100.0)
    _, ms, *_ = _hub(stiff, m1=0.0, m2=0.0, thrust=0.0, omega=om, yaw_rate=rate)
    assert ms[2] == pytest.approx(-0.5 * v["n_blades"] * c * zip2 * rate, rel=1e-2)


def test_the_roots_structural_damper_passes_the_moment_unturned(swrt_spec):
    """Only the aerodynamic damping turns the moment: a damper in the root carries what it resists
    to the hub, so with structural damping alone the hub takes the rigid moment as it is, while the
    tip-path plane lags (the thrust tilts off the undamped direction)."""
    blade = _blade(swrt_spec, blade_lock_number=0.0, blade_flap_damping_ratio=0.2)
    f, m, a, e1, e2 = _hub(blade)
    np.testing.assert_allclose(m, 30.0 * e1 - 50.0 * e2, atol=1e-9)
    f0, *_ = _hub(_blade(swrt_spec, blade_lock_number=0.0, blade_flap_damping_ratio=0.0))
    assert np.linalg.norm(f - f0) > 0.01 * np.linalg.norm(f0 - 1000.0 * a)


def test_a_mode_pitched_into_the_rotor_plane_spins_soft(swrt_spec):
    """ElastoDyn turns its flap mode with the blade pitch: its in-plane share sin²ϑ loses that times
    Ω² of the centrifugal stiffening, K_β = I_b((κ − 1 − sin²ϑ)Ω² + ω₀²) (undamped tilt closed form)."""
    blade = _blade(swrt_spec, blade_lock_number=0.0, blade_flap_damping_ratio=0.0, blade_flap_axis_deg=11.44)
    v, om = blade[0], 50.0
    f, m, a, e1, e2 = _hub(blade, omega=om)
    k = _stiffness(v, om) - v["blade_flap_inertia"] * math.sin(math.radians(11.44)) ** 2 * om * om
    beta = (2.0 / v["n_blades"]) * np.cross(a, 30.0 * e1 - 50.0 * e2) / k
    np.testing.assert_allclose(f - 1000.0 * a, -1000.0 * beta, atol=1e-9)
    np.testing.assert_allclose(m, 30.0 * e1 - 50.0 * e2, atol=1e-9)


def _pitched_mode_hub(blade, om, mode=(0.0, 0.0, 0.0, 0.0, 0.0)):
    """Hub force and moment of the pitched mode's loads alone (no rigid moment) and the tip-path
    tilt the force says (f_ip = −T β)."""
    f, m, a, e1, e2 = _hub(blade, m1=0.0, m2=0.0, omega=om, mode=mode)
    return m, -(f - 1000.0 * a) / 1000.0, a


@pytest.mark.parametrize("load", ["weight", "tangential"])
def test_a_pitched_modes_weight_and_tangential_loads_reach_the_hub_as_the_airs_push_back(swrt_spec, load):
    """A mode pitched by ϑ into the rotor plane is loaded once per revolution by the blade's weight,
    F = sin ϑ S (g⃗ × ŝ), and by the 1P tangential moment T, F = sin ϑ s_l (2/B)(T × ŝ). A rigid rotor
    passes neither to the hub (they turn about the shaft and cancel over the blades); a flapping one
    passes what its flapping makes the air push back, (B/2)CΩβ, β = (KF + CΩ ŝ × F)/(K² + C²Ω²)."""
    ax = 11.44
    kw = dict(blade_flap_damping_ratio=0.0, blade_flap_axis_deg=ax, blade_flap_shape_load=1.0)
    mode = (0.0, 0.0, 0.0, 0.0, 0.0)
    if load == "weight":
        kw.update(blade_flap_first_moment=17.3, blade_flap_shape_gravity=0.84)
    else:
        kw.update(blade_flap_first_moment=0.0)
        mode = (0.0, 40.0, -25.0, 0.0, 0.0)
    blade = _blade(swrt_spec, **kw)
    v, om = blade[0], 40.0
    m, beta, a = _pitched_mode_hub(blade, om, mode)
    s = a  # the spin axis: positive rotor speed
    e1 = np.array([0.0, 1.0, 0.0])
    e2 = np.cross(a, e1)
    if load == "weight":
        force = math.sin(math.radians(ax)) * 17.3 * 0.84 * np.cross([0.0, 0.0, -v["g"]], s)
    else:
        force = math.sin(math.radians(ax)) * (2.0 / v["n_blades"]) * np.cross(40.0 * e1 - 25.0 * e2, s)
    k = _stiffness(v, om) - v["blade_flap_inertia"] * math.sin(math.radians(ax)) ** 2 * om * om
    c = v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0 * om * om
    expect_beta = (k * force + c * np.cross(s, force)) / (k * k + c * c)
    np.testing.assert_allclose(beta, expect_beta, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(m, 0.5 * v["n_blades"] * c * beta, rtol=1e-9, atol=1e-9)
    assert np.linalg.norm(m) > 1.0
    # stiff blades: nothing reaches the hub; an unpitched mode is not loaded at all
    stiff = _blade(swrt_spec, **{**kw, "blade_flap_frequency": 100.0})
    assert np.linalg.norm(_pitched_mode_hub(stiff, om, mode)[0]) < 0.02 * np.linalg.norm(m)
    flat = _blade(swrt_spec, **{**kw, "blade_flap_axis_deg": 0.0})
    np.testing.assert_allclose(_pitched_mode_hub(flat, om, mode)[0], 0.0, atol=1e-12)


def test_coned_blades_add_their_coning_moment_to_the_rigid_one(swrt_spec):
    """The thrust cones the blades by β₀ = (M̄/B)/(I_bΩ² + K_β), and the coned elements' 1P load adds
    s_c β₀(C₁ê₁ + C₂ê₂) to the rigid moment before it flaps (s_c the mode's coning slope against the
    hinge's); blade_flap_coning false leaves it out."""
    blade = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_first_moment=0.0)
    v, om = blade[0], 45.0
    mean, c1, c2 = 3000.0, 500.0, 2200.0
    beta0 = mean / v["n_blades"] / (v["blade_flap_inertia"] * om * om + _stiffness(v, om))
    f, m, *_ = _hub(blade, omega=om, mode=(mean, 0.0, 0.0, c1, c2))
    fe, me, *_ = _hub(blade, m1=30.0 + beta0 * c1, m2=-50.0 + beta0 * c2, omega=om)
    np.testing.assert_allclose(m, me, rtol=1e-12)
    np.testing.assert_allclose(f, fe, rtol=1e-12)
    assert 0.005 < beta0 < 0.05
    # the mode's coning share scales the coned slope
    shaped = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_first_moment=0.0, blade_flap_shape_coning=1.6)
    ms = _hub(shaped, omega=om, mode=(mean, 0.0, 0.0, c1, c2))[1]
    np.testing.assert_allclose(ms, _hub(blade, m1=30.0 + 1.6 * beta0 * c1, m2=-50.0 + 1.6 * beta0 * c2, omega=om)[1],
                               rtol=1e-12)
    off = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_first_moment=0.0, blade_flap_coning=False)
    np.testing.assert_allclose(_hub(off, omega=om, mode=(mean, 0.0, 0.0, c1, c2))[1], _hub(off, omega=om)[1],
                               rtol=1e-12)


def test_coning_moments_are_the_coned_rotors_direct_integration(swrt_spec):
    """skew_bem.coning_moments (the table rows SK_C1, SK_C2) against the direct azimuth integration
    of a coned rotor (hub_loads(cone=)); no in-plane wind, no coning moment. The mean flap moment
    and the 1P tangential moment of the tables are the direct integration's too."""
    from furl_twin.model.rotor import skew_bem

    v = swrt_spec.values
    blade, options, pitch = rotor_inputs(v)
    fixed = v["skew_end_nodes"] == "aerodyn"
    tsr, chi = np.array([7.0, 8.0]), np.radians([0.0, 30.0])
    cm = skew_bem.coning_moments(blade, tsr, chi, pitch, options, n_azimuth=16, fixed_end_nodes=fixed)
    np.testing.assert_allclose(cm[:, 0, :], 0.0, atol=1e-12)
    lam, x = 8.0, math.radians(30.0)
    wind = np.array([math.cos(x), math.sin(x), 0.0]) * 20.0
    omega = lam * 20.0 / blade.tip_radius
    hub = [skew_bem.hub_loads(blade, wind, omega, pitch, n_azimuth=16, fixed_end_nodes=fixed, cone=c,
                              options=options) for c in (0.01, -0.01)]
    direct = (hub[0]["coef"][[skew_bem.M1, skew_bem.M2]] - hub[1]["coef"][[skew_bem.M1, skew_bem.M2]]) / 0.02
    np.testing.assert_allclose(cm[:, 1, 1], direct, rtol=1e-9)
    assert abs(cm[1, 1, 1]) > 0.05  # a coned rotor in 30° of skew carries a real 1P moment
    st = skew_bem.skewed_rotor_tables(blade, tsr, chi, pitch, options, n_azimuth=16, fixed_end_nodes=fixed)
    np.testing.assert_allclose(st.flap_loads[:, 1, 1], skew_bem.hub_loads(blade, wind, omega, pitch, n_azimuth=16,
                               fixed_end_nodes=fixed, options=options)["flap_loads"], rtol=1e-9)
    np.testing.assert_allclose(st.flap_loads[1:, 0, :], 0.0, atol=1e-12)
    arm = st.flap_loads[0, 0, 1] / st.coef[skew_bem.FX, 0, 1] * blade.tip_radius  # mean flap moment / thrust
    assert 0.5 * blade.tip_radius < arm < 0.8 * blade.tip_radius


def test_unsteadyaeros_lag_acts_as_a_flap_stiffness(swrt_spec):
    """A damping part C_q a quarter period behind the flap rate is the aerodynamic stiffness Ω C_q:
    the blade answers as one whose spring is that much stiffer, and the hub takes its real spring's
    share of that answer."""
    blade = _blade(swrt_spec, blade_flap_damping_ratio=0.0)
    v, om, ratio, lag = blade[0], 40.0, 0.7, 0.15
    f, m, a, e1, e2 = _hub(blade, omega=om, ratio=ratio, lag=lag)
    k = _stiffness(v, om)
    ka = lag * v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0 * om * om
    w0 = math.sqrt((k + ka) / v["blade_flap_inertia"] - (v["blade_flap_centrifugal"] - 1.0) * om * om)
    stiffer = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_frequency=w0 / (2.0 * math.pi))
    fs, ms, *_ = _hub(stiffer, omega=om, ratio=ratio)
    np.testing.assert_allclose(m, ms * k / (k + ka), atol=1e-9)
    np.testing.assert_allclose(f, fs, atol=1e-9)


def test_a_mode_that_takes_no_share_passes_the_rigid_loads(swrt_spec):
    """Shape shares s_l = s_g = 0: the hub takes the rigid moment, the rigid gyroscopic moment
    B I_b Ω θ̇ ŝ × ẑ_ip and the disk's own yaw damping −(B/2)C θ̇ ẑ_ip, and the thrust does not tilt."""
    blade = _blade(swrt_spec, blade_flap_damping_ratio=0.0, blade_flap_shape_load=0.1, blade_flap_shape_gyro=0.1)
    v, p = blade
    p[spring_hinge.SL] = p[spring_hinge.SG] = 0.0
    om, rate = 30.0, 0.1
    f, m, a, e1, e2 = _hub(blade, omega=om, yaw_rate=rate)
    z_ip = np.array([0.0, 0.0, 1.0]) - a[2] * a
    c = v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0 * om
    expect = (30.0 * e1 - 50.0 * e2 + v["n_blades"] * v["blade_flap_inertia"] * om * rate * np.cross(a, z_ip)
              - 0.5 * v["n_blades"] * c * rate * z_ip)
    np.testing.assert_allclose(m, expect, atol=1e-9)
    np.testing.assert_allclose(f, 1000.0 * a, atol=1e-12)


def test_the_deck_modes_shape_shares_and_axis(swrt_spec):
    """blade_flap_shape_* of config/swrt.yaml against an independent integration of BldFl1Sh over
    the SWRT blade (BMassDen, the AeroDyn chord): the shape weighs the damping 5-10 % up, the shares
    it takes of the gyroscopic and aerodynamic forcing a few per cent down, of the weight 16 %, its
    coning slope 61 % up; the axis is BlPitch."""
    from furl_twin.io.openfast import read_deck

    v = swrt_spec.values
    d = read_deck(REPO / "reference" / "swrt" / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst")
    tip, hub = d.ed.num("TipRad"), d.ed.num("HubRad")
    x = np.linspace(0.0, 1.0, 4001)
    r = hub + x * (tip - hub)
    prop = np.asarray(d.blade_struct.raw("BldProp"), dtype=float)
    m = np.interp(x, prop[:, 0], prop[:, 3])
    phi = sum(d.blade_struct.num(f"BldFl1Sh({k})") * x ** k for k in range(2, 7))
    aero = rotor_inputs(v)[0]
    c = np.interp(r, aero.r, aero.chord)

    def integral(y):
        return float(np.trapezoid(y, r))

    s_d = (integral(c * r * phi ** 2) / integral(m * phi ** 2)) / (integral(c * r ** 3) / integral(m * r ** 2))
    s_g = integral(m * r * phi) * integral(c * r ** 2 * phi) / (integral(m * r ** 2) * integral(c * r * phi ** 2))
    s_l = integral(c * r ** 2 * phi) ** 2 / (integral(c * r ** 3) * integral(c * r * phi ** 2))
    assert v["blade_flap_shape_damping"] == pytest.approx(s_d, rel=0.01)
    assert v["blade_flap_shape_gyro"] == pytest.approx(s_g, rel=0.01)
    assert v["blade_flap_shape_load"] == pytest.approx(s_l, rel=0.01)
    assert 1.05 < s_d < 1.1 and 0.9 < s_g < 0.97 and 0.95 < s_l < 1.0
    assert v["blade_flap_axis_deg"] == pytest.approx(11.44)
    assert v["blade_flap_aero_damping"] == "ua"
    first = integral(m * r)
    s_w = integral(m * phi) * integral(c * r ** 2 * phi) / (first * integral(c * r * phi ** 2))
    assert v["blade_flap_first_moment"] == pytest.approx(first, rel=0.01)
    assert v["blade_flap_shape_gravity"] == pytest.approx(s_w, rel=0.01)
    assert 17.0 < first < 17.5 and 0.8 < s_w < 0.9 and v["blade_flap_coning"] is True
    slope = np.gradient(phi, r)
    s_c = ((integral(c * r ** 2 * phi) / integral(m * phi ** 2)) / (integral(c * r ** 3) / integral(m * r ** 2))
           * integral(c * r ** 2 * slope) / integral(c * r ** 2))
    assert v["blade_flap_shape_coning"] == pytest.approx(s_c, rel=0.01)
    assert 1.5 < s_c < 1.7  # a cantilever's outer blade slopes more than the hinge's straight blade


def test_ua_flap_damping_needs_unsteadyaeros_cycle(swrt_spec):
    from furl_twin.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^rotor\.blade_flap_aero_damping: 'ua' needs rotor\.skew_airfoil_loads 'ua_cycle'"):
        load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="table")


def test_the_twin_damps_yaw_more_with_flapping_blades(swrt_spec):
    """In the whole twin at 12 m/s: the rotor's yaw moment falls with yaw rate, more steeply with
    flapping blades than with rigid ones."""
    x = np.array([[math.radians(-17.0), math.radians(2.7), 0.0, 0.0, 24.6, 0.0]])
    w = np.array([[12.0, 0.0, 0.0]])
    slopes = {}
    for flap in ("rigid", "spring_hinge"):
        tw = Twin(swrt_spec.with_values(blade_flap=flap))
        q = []
        for rate in (-0.05, 0.05):
            x[0, 2] = rate
            q.append(tw.loads(x, w)["yaw_moment_rotor"][0])
        slopes[flap] = (q[1] - q[0]) / 0.1
    assert slopes["rigid"] < 0.0 and slopes["spring_hinge"] < 2.0 * slopes["rigid"]


def test_deck_flap_mode_as_elastodyn_reports_it(swrt_spec):
    """From SWRT_Blade.dat: the first flap mode at 2.83 Hz at rest, 1.2-1.6 per rev in operation;
    the blade's flap inertia about the apex; the Lock number from the chord at AirDens = 1."""
    v = swrt_spec.values
    assert v["blade_flap"] == "spring_hinge"
    assert v["blade_flap_frequency"] == pytest.approx(2.83, abs=0.01)
    assert v["blade_flap_inertia"] == pytest.approx(4.192 * (2.9 ** 3 - 0.303 ** 3) / 3.0, rel=0.02)
    assert 2.0 < v["blade_lock_number"] < 3.5
    assert v["blade_flap_damping_ratio"] == pytest.approx(0.03)
    for rpm in (235.0, 530.0):
        om = rpm * math.pi / 30.0
        nu = math.sqrt(v["blade_flap_centrifugal"] + (2 * math.pi * v["blade_flap_frequency"] / om) ** 2)
        assert 1.1 < nu < 1.6


def test_rigid_choice_and_import_flag(tmp_path):
    """`--blade-flap rigid` keeps rigid blades; the default follows ElastoDyn's FlapDOF1."""
    from furl_twin.cli.main import main

    fst = REPO / "reference" / "swrt" / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"
    out = tmp_path / "rigid.yaml"
    assert main(["import-openfast", str(fst), "-o", str(out), "--blade-flap", "rigid", "--no-fit"]) == 0
    spec = load_config(out)
    assert spec.values["blade_flap"] == "rigid" and spec.values["blade_flap_inertia"] == 1.0
