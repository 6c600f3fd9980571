"""The flap damping of the twin's own BEM (furl_twin.model.rotor.flap_damping, issue 8 item (e)):
the re-solved value is the BEM's own derivative, the frozen one the Lock number's in its limit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.model.rotor.flap_damping import flap_damping, lock_damping
from furl_twin.errors import ModelError
from furl_twin.io.tables import rotor_inputs
from furl_twin.model.polar import Polar
from furl_twin.model.rotor import bem

RHO = 1.225


@pytest.fixture(scope="module")
def swrt(swrt_spec):
    v = swrt_spec.values
    blade, opt, _ = rotor_inputs(v)
    return v, blade, opt, math.radians(v["pitch_deg"])


def thin_airfoil_blade(radius: float = 1.5) -> bem.Blade:
    """A 3-blade rotor of lift slope 2π, no drag, no twist (the Lock number's own airfoil)."""
    a = np.linspace(-math.pi, math.pi, 2001)
    pol = Polar(a, 2.0 * math.pi * np.sin(a) * np.cos(a), np.zeros_like(a))
    r = np.linspace(0.2, radius, 27)
    return bem.Blade(r, np.full(r.size, 0.08), np.zeros(r.size), tuple([pol] * r.size), 3, radius, 0.2)


def test_the_resolved_damping_is_the_bems_own_derivative(swrt):
    """Aligned rotor: the skewed BEM's re-solved damping equals the finite difference of the aligned
    solver's (bem.bem_solve) normal forces over the wind, ∫ ∂f_n/∂V r² dr, at fixed Ω."""
    v, blade, opt, pitch = swrt
    omega, wind, dv, rho = 235.0 * math.pi / 30.0, 12.0, 0.01, v["rho"]
    hi = bem.bem_solve(blade, wind + dv, omega, pitch, rho, opt)
    lo = bem.bem_solve(blade, wind - dv, omega, pitch, rho, opt)
    expected = float(np.trapezoid((hi.fn - lo.fn) / (2.0 * dv) * blade.r ** 2, blade.r))
    got = flap_damping(blade, np.array([wind, 0.0, 0.0]), omega, pitch, rho, opt, v["skew_redistribution_factor"])
    assert got["resolved"] == pytest.approx(expected, rel=5e-3)
    assert got["lock"] == pytest.approx(v["blade_lock_number"] * v["blade_flap_inertia"] * omega / 8.0, rel=5e-3)


def test_frozen_induction_with_a_lift_slope_of_2pi_is_the_lock_number():
    """Lift slope 2π, no drag, no tangential induction, small inflow angles: the frozen value
    tends to γI_bΩ/8 = πρΩ∫c r³ dr; with the induction re-solved it is lower."""
    blade = thin_airfoil_blade()
    opt = bem.BemOptions(tip_loss=False, hub_loss=False, tangential_induction=False)
    omega = 60.0
    d = flap_damping(blade, np.array([4.0, 0.0, 0.0]), omega, 0.0, RHO, opt, 0.0)
    assert d["lock"] == pytest.approx(math.pi * RHO * omega * np.trapezoid(blade.chord * blade.r ** 3, blade.r))
    assert d["frozen_ratio"] == pytest.approx(1.0, abs=0.005)
    assert 0.3 < d["ratio"] < 0.95


def test_the_swrt_rotor_damps_its_flapping_a_quarter_less_than_the_lock_number(swrt):
    """At OpenFAST's 12 m/s steady state (λ ≈ 6, skew ≈ 19°) the deck's BEM gives 0.76 of the Lock value."""
    v, blade, opt, pitch = swrt
    x = math.radians(19.3)
    d = flap_damping(blade, 12.0 * np.array([math.cos(x), math.sin(x), 0.0]), 235.0 * math.pi / 30.0, pitch, RHO,
                     opt, v["skew_redistribution_factor"])
    assert d["ratio"] == pytest.approx(0.757, abs=0.01)
    assert d["frozen_ratio"] > 0.9


@pytest.mark.parametrize("wind, omega, du, field", [((-1.0, 0.0, 0.0), 10.0, 0.01, "wind"),
                                                    ((8.0, 0.0, 0.0), 0.0, 0.01, "rotor speed"),
                                                    ((8.0, 0.0, 0.0), 10.0, 2.0, "du")])
def test_bad_inputs_are_refused(swrt, wind, omega, du, field):
    _, blade, opt, pitch = swrt
    with pytest.raises(ModelError, match=field):
        flap_damping(blade, np.array(wind), omega, pitch, RHO, opt, du=du)


def test_lock_damping_scales_with_rotor_speed(swrt):
    _, blade, _, _ = swrt
    assert lock_damping(blade, 20.0, RHO) == pytest.approx(2.0 * lock_damping(blade, 10.0, RHO))


def test_the_ratio_table_is_the_resolved_damping_at_its_grid_points(swrt_rotor):
    """skew_bem.flap_damping_ratios (the tables' row the flapping blades read with
    blade_flap_aero_damping 'resolved') against flap_damping's ratio at the same λ and skew."""
    import math

    import numpy as np

    from furl_twin.model.rotor.flap_damping import flap_damping
    from furl_twin.model.rotor import skew_bem

    v, blade, opt, pitch, _, _ = swrt_rotor
    k = v["skew_redistribution_factor"]
    tsr, chi = np.array([6.0, 7.0]), np.radians([20.0, 26.0])
    table = skew_bem.flap_damping_ratios(blade, tsr, chi, pitch, opt, k, 36)
    for j, c in enumerate(chi):
        for i, lam in enumerate(tsr):
            speed = 12.0
            wind = speed * np.array([math.cos(c), math.sin(c), 0.0])
            ratio = flap_damping(blade, wind, lam * speed / blade.tip_radius, pitch, v["rho"], opt, k, 36, du=0.012)["ratio"]
            assert table[j, i] == pytest.approx(ratio, rel=1e-6)
    assert 0.6 < table.min() and table.max() < 0.8


def test_the_ua_rows_are_unsteadyaeros_flap_damping_at_their_grid_points(swrt_rotor):
    """skew_bem.flap_ua_ratios (the rows blade_flap_aero_damping 'ua' reads) against the direct
    cycle of furl_twin.analysis.ua_dynamic.flap_damping at the same λ, skew and tip Mach number:
    UnsteadyAero's lag leaves 1-10 % less damping than the polars' quasi-steady value and a part a
    quarter period behind the flap rate, a tenth to a quarter of it (a stiffness Ω C_q)."""
    from furl_twin.analysis.ua_dynamic import flap_damping as ua_flap_damping
    from furl_twin.model.rotor import skew_bem

    v, blade, opt, pitch, ua, _ = swrt_rotor
    k, a_s = v["skew_redistribution_factor"], v["speed_of_sound"]
    for speed, yaw, rpm in ((11.9, 17.0, 225.0), (24.0, 33.5, 597.0)):
        om, chi = rpm * math.pi / 30.0, math.radians(yaw)
        lam = om * blade.tip_radius / speed
        table = skew_bem.flap_ua_ratios(blade, [lam, lam + 0.5], [chi, chi + 0.1], ua, om * blade.tip_radius / a_s, a_s,
                                        1e-3, pitch, opt, k, 24, True)
        d = ua_flap_damping(blade, speed * np.array([math.cos(chi), math.sin(chi), 0.0]), om, ua, a_s, pitch, v["rho"],
                            opt, k, 24, 1e-3, 2, True, flap_rate=0.02 * speed / blade.tip_radius)
        assert table[0, 0, 0] == pytest.approx(d["ratio"], rel=0.01)
        assert table[1, 0, 0] == pytest.approx(d["lag_ratio"], rel=0.05)
        assert 0.90 * d["quasi_steady"] < d["damping"] < 0.99 * d["quasi_steady"]
        assert 0.1 < d["lag"] / d["damping"] < 0.3


def test_ua_flap_damping_refuses_bad_inputs(swrt_rotor):
    from furl_twin.model.rotor import skew_bem

    v, blade, opt, pitch, ua, _ = swrt_rotor
    with pytest.raises(ModelError, match="tip Mach"):
        skew_bem.flap_ua_ratios(blade, [5.0, 6.0], [0.1, 0.2], ua, 1.2, 335.0, 1e-3)
    with pytest.raises(ModelError, match="UA constant sets"):
        skew_bem.flap_ua_ratios(blade, [5.0, 6.0], [0.1, 0.2], ua[:-1], 0.3, 335.0, 1e-3)
