"""The physical tests of MODEL_NOTES.md that pin the signs, plus step-size convergence.

They switch the aerodynamics off through the spec's tables (physics_spec: zero thrust and torque
coefficients, a zero vane polar), since the config's bounds keep vane_area and thrust_scale above
zero, and read the loads and mass terms by name (Twin.loads, Twin.mass_terms)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.sim.twin import Twin

from physics_spec import spec

FAR = dict(furl_lower_deg=-179.0, furl_upper_deg=179.0)


def _calm(steps: int) -> np.ndarray:
    return np.zeros((steps, 2))


def _wind(v: float, steps: int) -> np.ndarray:
    return np.tile([v, 0.0], (steps, 1))


def test_energy_is_conserved_without_wind_friction_or_stops():
    tw = Twin(spec(dt=0.001, rotor=False, vane=False, **FAR))
    tw.set_state(furl=_gravity_rest(tw) + 0.6, yaw_rate=0.8, furl_rate=-0.5)
    e0 = tw.energy()[0]
    out = tw.advance(_calm(100_000), 0.001)
    e1 = tw.energy()[0]
    assert np.all(np.abs(out.furl[:, 0]) < math.radians(170.0))
    assert abs(e1 - e0) < 1e-8 * max(1.0, abs(e0))
    assert abs(tw.x[0, 2]) > 1e-3  # it really moved


def _gravity_rest(tw: Twin) -> float:
    """Furl angle of the lowest tail centre of mass (stops removed)."""
    psis = np.linspace(-math.pi, math.pi, 20001)
    pot = [tw.mass_terms(s)["potential"] for s in psis]
    return float(psis[int(np.argmin(pot))])


def test_locked_yaw_tail_is_a_pendulum_about_the_tilted_axis():
    """J_gy at its bound (1e5 kg·m², against the tail's ~10) all but locks the yaw."""
    tw = Twin(spec(dt=0.001, J_gy=1e5, gamma_deg=18.75, rotor=False, vane=False, **FAR))
    rest = _gravity_rest(tw)
    tw.set_state(furl=rest + 0.01)
    out = tw.advance(_calm(20_000), 0.001)
    psi = out.furl[:, 0] - rest
    crossings = np.where((psi[:-1] < 0) & (psi[1:] >= 0))[0]
    period = float(np.mean(np.diff(out.t[crossings])))
    v = tw.values[0]
    j2 = v["MT"] * v["L3"] ** 2 + v["J_ot"]
    expected = 2 * math.pi * math.sqrt(j2 / (v["MT"] * 9.81 * v["L3"] * math.sin(math.radians(18.75))))
    assert period == pytest.approx(expected, rel=2e-3)
    assert np.max(np.abs(out.yaw[:, 0])) < 1e-4  # the yaw all but locked


def test_no_wind_tail_rests_on_lower_stop_never_above():
    tw = Twin(spec(furl_viscous=20.0, yaw_viscous=5.0))
    tw.set_state(furl=math.radians(40.0))
    out = tw.advance(_calm(3000), 0.01)
    lower = math.radians(tw.values[0]["furl_lower_deg"])
    assert out.furl[-1, 0] <= lower + 1e-9
    assert out.furl[-1, 0] > lower - math.radians(0.5)  # stiff stop: small penetration
    assert abs(out.furl_rate[-1, 0]) < 1e-4


def test_thrust_with_positive_L5_yaws_out_of_the_wind_and_vane_turns_it_back():
    tw = Twin(spec(L5=0.11, vane=False))
    assert tw.loads(np.zeros_like(tw.x), np.array([[10.0, 0.0]]))["yaw_moment_rotor"][0] < 0.0  # clockwise moment
    out = tw.advance(_wind(10.0, 200), 0.01)
    assert out.yaw_error[-1, 0] < math.radians(-5.0)  # the yaw error goes negative
    tw = Twin(spec(L5=0.11, rotor=False))
    x = np.zeros_like(tw.x)
    x[0, 0] = math.radians(-20.0)  # rotor yawed clockwise out of a wind blowing to +x
    loads = tw.loads(x, np.array([[10.0, 0.0]]))
    assert loads["yaw_moment_vane"][0] > 0.0  # vane turns it back (counter-clockwise)
    assert loads["furl_moment"][0] > 0.0  # and folds the tail (psi > 0)


def test_furling_raises_the_tail():
    tw = Twin(spec())
    for psi in np.radians([1.0, 10.0, 30.0, 60.0, 80.0]):
        assert tw.mass_terms(psi)["gravity_moment"] > 0.0


def test_steady_state_residuals_vanish():
    tw = Twin(spec(yaw_viscous=20.0, furl_viscous=20.0))
    out = tw.advance(_wind(12.0, 6000), 0.01)
    assert abs(out.yaw_rate[-1, 0]) < 1e-6 and abs(out.furl_rate[-1, 0]) < 1e-6
    loads = tw.loads(tw.x, np.array([[12.0, 0.0]]))
    dvdpsi = tw.mass_terms(tw.x[0, 1])["gravity_moment"]
    assert abs(loads["yaw_moment"][0]) < 1e-3
    assert loads["furl_moment"][0] == pytest.approx(dvdpsi, rel=1e-4, abs=1e-3)
    assert out.yaw_error[-1, 0] < math.radians(-30.0)  # it is furled at 12 m/s


def test_mirror_symmetry():
    a = Twin(spec(yaw_viscous=5.0, furl_viscous=5.0))
    b = Twin(spec(L5=-0.11, L1=0.11, gamma_deg=-18.75, furl_lower_deg=-66.0, furl_upper_deg=0.0,
                  yaw_viscous=5.0, furl_viscous=5.0))
    t = np.arange(3000) * 0.01
    w = np.column_stack([10.0 + 3.0 * np.sin(2 * np.pi * t / 50.0), np.zeros_like(t)])
    oa, ob = a.advance(w, 0.01), b.advance(w, 0.01)
    assert np.max(np.abs(oa.yaw[:, 0])) > math.radians(20.0)
    np.testing.assert_allclose(ob.yaw[:, 0], -oa.yaw[:, 0], atol=1e-9)
    np.testing.assert_allclose(ob.furl[:, 0], -oa.furl[:, 0], atol=1e-9)


def test_tail_rotational_term_tail_fixed_in_space():
    tw = Twin(spec(L1=0.0, L2=0.0, gamma_deg=0.0, beta_deg=0.0, J_gy=3.0, J_ot=2.0, **FAR))
    x = np.zeros_like(tw.x)
    x[0, 1], x[0, 2], x[0, 3] = 0.4, 0.7, -0.7
    pot = tw.mass_terms(0.4)["potential"]
    assert tw.energy(x)[0] - pot == pytest.approx(0.5 * 3.0 * 0.7 ** 2, rel=1e-12)


def test_step_size_convergence():
    def trace(dt):
        tw = Twin(spec(dt=dt, yaw_viscous=2.0, furl_viscous=2.0))
        t = np.arange(6000) * 0.01
        w = np.column_stack([10.0 + 3.0 * np.sin(2 * np.pi * t / 50.0), np.zeros_like(t)])
        o = tw.advance(w, 0.01)
        return o.yaw[:, 0], o.furl[:, 0], tw.dt
    y1, f1, dt1 = trace(0.005)
    y2, f2, dt2 = trace(0.00125)
    assert dt1 > dt2
    assert np.max(np.abs(y1 - y2)) < math.radians(0.05)
    assert np.max(np.abs(f1 - f2)) < math.radians(0.05)


def test_coulomb_friction_sticks_and_holds():
    tw = Twin(spec(furl_coulomb=200.0, static_ratio=1.2, yaw_viscous=5.0))
    tw.set_state(furl=math.radians(30.0))
    out = tw.advance(_calm(500), 0.01)
    # gravity moment at 30 deg is below the static friction: the tail stays where it is
    g = tw.mass_terms(math.radians(30.0))["gravity_moment"]
    assert g < 200.0 * 1.2
    assert out.furl[-1, 0] == pytest.approx(math.radians(30.0), abs=math.radians(0.05))
    tw = Twin(spec(furl_coulomb=5.0, static_ratio=1.2, yaw_viscous=5.0, furl_viscous=5.0))
    tw.set_state(furl=math.radians(30.0))
    out = tw.advance(_calm(2000), 0.01)
    assert out.furl[-1, 0] < math.radians(5.0)  # weak friction: it slides down


@pytest.mark.parametrize("friction,tol_deg", [({}, 0.05), ({"furl_coulomb": 2.0, "static_ratio": 1.3}, 0.5)])
def test_default_step_converges(friction, tol_deg):
    """The default 10 ms step against 1.25 ms; dry friction converges only to first order around its events."""
    def trace(dt):
        tw = Twin(spec(dt=dt, yaw_viscous=2.0, furl_viscous=2.0, **friction))
        t = np.arange(12000) * 0.01
        w = np.column_stack([10.0 + 3.5 * np.sin(2 * np.pi * t / 50.0), np.zeros_like(t)])
        o = tw.advance(w, 0.01)
        return o.yaw[:, 0], o.furl[:, 0], tw.dt
    y1, f1, dt1 = trace(0.01)
    y2, f2, _ = trace(0.00125)
    assert dt1 == pytest.approx(0.01)
    assert max(np.max(np.abs(y1 - y2)), np.max(np.abs(f1 - f2))) < math.radians(tol_deg)
    assert np.max(f2) > math.radians(40.0)  # it furls: the stops and the friction are exercised
