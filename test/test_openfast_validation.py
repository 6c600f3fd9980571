"""config/swrt.yaml replayed through OpenFAST's EDG01 and EDC01: the twin must stay as close to
OpenFAST as FAST v7 is (the issue's yardstick), and the two rotor yaw terms the kernel adds for it
must equal what BEM and the shaft torque give independently.

Bounds (see docs/validation.md): FAST v7 is 4.2-4.3° RMS from OpenFAST in yaw in both
cases; the twin (flapping blades) measures 0.5° (EDG01) and 1.0° (EDC01) through compare's replay
and metrics, held to 1.15 × FAST v7's,
and EDG01 to 1.5°. Furl: the tail stays within 0.4° of its down-stop in OpenFAST; the twin is held
to FAST v7's furl RMSE (0.69° EDG01, 0.09° EDC01) and a 0.3° worst error. A sign error in the geometry, the fin frame or the rotor
moments moves the yaw by 10-40° (see the doc), far outside these bounds.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dataclasses import replace

from furl_twin.analysis.metrics import against
from furl_twin.analysis.replay import replay
from furl_twin.analysis.trace import MeasuredTrace
from furl_twin.wind.spec import parse_wind_spec
from furl_twin.sim.twin import Twin
from paths import REPO, SWRT

CASES = {"EDG01": ("Test15", "EOG_01_R.wnd"), "EDC01": ("Test16", "EDC_01NR.wnd")}


@pytest.fixture(scope="module")
def spec(swrt_spec):
    """The session's config/swrt.yaml (conftest)."""
    return swrt_spec


def _case(case):
    return MeasuredTrace.from_openfast(SWRT / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb")


def _deg(m):
    return {k: math.degrees(m[k]) if k in ("rmse", "bias", "max_abs") else m[k] for k in m}


@pytest.mark.parametrize("case", sorted(CASES))
def test_twin_is_as_close_to_openfast_as_fast7(spec, case):
    of = _case(case)
    rp = replay(spec, of)
    f7 = MeasuredTrace.from_openfast(SWRT / "SWRT" / "FAST7_results" / f"{CASES[case][0]}.out")
    tw, fast7 = against(rp), against(rp, f7.at(of.start_s + of.t[rp.run.idx]))
    yaw, yaw7 = _deg(tw["yaw"]), _deg(fast7["yaw"])
    furl, furl7 = _deg(tw["furl"]), _deg(fast7["furl"])
    assert yaw["rmse"] <= 1.15 * yaw7["rmse"], (yaw, yaw7)
    assert yaw["corr"] > 0.9
    if case == "EDG01":
        assert yaw["rmse"] < 1.5 and abs(yaw["bias"]) < 1.0
        assert furl["rmse"] <= furl7["rmse"] and furl["max_abs"] < 0.3, (furl, furl7)


def test_edc01_furl_as_close_as_fast7(spec):
    """In EDC01's fast turn OpenFAST's tail stays on its stop; the twin's follows it only with the
    rotor's yaw damping right (the flapping blades' UnsteadyAero lag, mode shape and root damper)."""
    of = _case("EDC01")
    rp = replay(spec, of)
    f7 = MeasuredTrace.from_openfast(SWRT / "SWRT" / "FAST7_results" / "Test16.out")
    furl, furl7 = _deg(against(rp)["furl"]), _deg(against(rp, f7.at(of.start_s + of.t[rp.run.idx]))["furl"])
    assert furl["rmse"] <= furl7["rmse"] and furl["max_abs"] < 0.3, (furl, furl7)


def test_wnd_file_through_the_wind_spec_gives_the_same_replay(spec):
    of = _case("EDC01")
    wind = parse_wind_spec(f"log:{SWRT / 'SWRT' / 'Wind' / CASES['EDC01'][1]}")
    w = np.asarray(wind.velocity3(of.start_s + of.wind_t))
    assert w == pytest.approx(of.wind, abs=1e-3)
    a, b = replay(spec, of), replay(spec, replace(of, wind=w))
    assert np.degrees(np.abs(a.run.yaw - b.run.yaw)).max() < 0.01


def _yaw_moment(twin, x, w):
    return {name: value[0] for name, value in twin.loads(x, w).items()}


def test_rotor_yaw_damping_matches_a_direct_bem_integral(spec):
    """−∂M/∂θ̇ of the kernel = (B/2)∫(∂f_n/∂V)|_Ω r² dr from BEM on the blade itself (each element
    moving axially with θ̇·y), within 5 % (the kernel assumes the load sensitivity is uniform over the disk)."""
    from furl_twin.io.airfoil import read_blade_table
    from furl_twin.model.rotor import bem

    from furl_twin.io.config import load_config

    v = spec.values
    # flapping blades damp yaw more (test_blade_flap.py); the polars alone, as the BEM below, and the
    # in-plane moments' own change with the apex motion set aside (the BEM integral is the thrust's)
    polars = load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="table", skew_end_nodes="loss",
                         blade_flap_aero_damping="resolved", blade_flap_static="hinge")
    twin = Twin(polars.with_values(blade_flap="rigid", skew_yaw_gain_wake=0.0, skew_yaw_gain_asymmetry=0.0))
    om = 220.7 * math.pi / 30.0
    w = np.array([[11.88, 0.0]])
    m = []
    for rate in (-0.05, 0.05):
        x = np.array([[0.0, math.radians(2.7), rate, 0.0, om, 0.0]])
        m.append(_yaw_moment(twin, x, w)["yaw_moment_rotor"])
    c_kernel = -(m[1] - m[0]) / 0.1
    blade = read_blade_table(REPO / "config" / v["blade_file"], v["n_blades"], tip_radius=v["R"], hub_radius=v["R_hub"])
    vn = 11.88 * math.cos(math.radians(v["shaft_tilt_deg"]))
    pitch = math.radians(v["pitch_deg"])
    lo = bem.bem_solve(blade, vn - 0.05, om, pitch, v["rho"])
    hi = bem.bem_solve(blade, vn + 0.05, om, pitch, v["rho"])
    dfn = (hi.fn - lo.fn) / 0.1
    c_bem = 0.5 * v["n_blades"] * np.trapezoid(dfn * blade.r ** 2, blade.r) * math.cos(math.radians(v["shaft_tilt_deg"])) ** 2
    assert c_kernel == pytest.approx(c_bem, rel=0.05)
    assert 200.0 < c_kernel < 400.0


def test_tilted_shaft_passes_the_generator_torque_into_yaw(spec):
    """At zero yaw rate the only generator-dependent yaw moment is Q_gen·(â·ẑ) = Q_gen sin(ShftTilt)."""
    x = np.array([[0.0, math.radians(2.7), 0.0, 0.0, 220.7 * math.pi / 30.0, 0.0]])
    w = np.array([[11.88, 0.0]])
    with_gen = _yaw_moment(Twin(spec), x, w)
    without = _yaw_moment(Twin(spec.with_values(generator_model="none")), x, w)
    expected = with_gen["generator_torque"] * math.sin(math.radians(spec.values["shaft_tilt_deg"]))
    assert with_gen["generator_torque"] == pytest.approx(240.8, abs=1.0)  # spd_trq.dat at 220.7 rpm
    assert with_gen["yaw_moment_rotor"] - without["yaw_moment_rotor"] == pytest.approx(expected, rel=1e-9)
    assert expected < -30.0  # ShftTilt -8°: the reaction turns the yaw the way the thrust does


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_rotors_yaw_damping_is_openfasts(spec, case):
    """OpenFAST's hub yaw moment split into a static part and one in proportion to the yaw rate
    (analysis.hub_moments.yaw_rate_response): the twin's rotor damps yaw as OpenFAST's within 15 %
    (1 % in EDG01, 2 % in EDC01; the spring hinge with the re-solved Lock damping and no UnsteadyAero
    lag damped 30-38 % too much), and its static in-plane moment at the same states is within 15 % of
    OpenFAST's (6-8 % short)."""
    from furl_twin.analysis.hub_moments import yaw_rate_response
    from furl_twin.io.openfast import read_output

    out = read_output(SWRT / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb")
    ref = None if case == "EDG01" else read_output(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")
    r = yaw_rate_response(spec, out, azimuth_from=ref)
    assert r.max_rate > math.radians(7.0)
    assert r.twin_moment == pytest.approx(r.openfast_moment, rel=0.15), r
    assert 0.85 < r.static_scale < 1.15, r
