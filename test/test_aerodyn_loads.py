"""The skewed BEM's elements loaded as AeroDyn loads them (issue 8, docs/validation.md, appendix B):
UnsteadyAero's steady state (`skew_airfoil_loads: ua_steady`, per tip Mach number) and the end
node whose induction AeroDyn holds at a = 1 (`skew_end_nodes: aerodyn`). Together they give
AeroDyn's own torque and thrust at its states, which neither gives alone."""
from __future__ import annotations

import importlib.util
import math
import shutil

import numpy as np
import pytest

from furl_twin.analysis import ua_steady
from furl_twin.errors import ConfigError
from furl_twin.io.config import load_config
from furl_twin.io.tables import SKEW_TIP_MACH_GRID
from furl_twin.io.openfast import read_output
from furl_twin.model import tables
from furl_twin.model.rotor import skew_bem
from paths import REPO, SWRT

RPM = 30.0 / math.pi
_spec = importlib.util.spec_from_file_location("validate_furling", REPO / "scripts" / "validate_furling.py")
vf = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vf)


@pytest.fixture(scope="module")
def rotor(swrt_rotor):
    """conftest's SWRT rotor (values, blade, options, pitch, UA constants, shaft frame)."""
    return swrt_rotor


def _shaft_wind(frame, yaw_deg, wind):
    th = math.radians(yaw_deg)
    w = np.asarray(wind, dtype=float)
    return frame @ np.array([math.cos(th) * w[0] + math.sin(th) * w[1], -math.sin(th) * w[0] + math.cos(th) * w[1], w[2]])


def test_config_swrt_loads_its_elements_as_aerodyn(swrt_spec):
    v = swrt_spec.values
    assert (v["skew_airfoil_loads"], v["skew_end_nodes"], v["speed_of_sound"]) == ("ua_cycle", "aerodyn", 335.0)
    assert (v["ua_time_step"], v["blade_flap_aero_damping"]) == (0.001, "ua")
    # the deck's physics alone: no gain fitted to OpenFAST's output
    assert v["skew_yaw_gain_wake"] == v["skew_yaw_gain_asymmetry"] == v["skew_inplane_force_gain"] == 1.0
    assert swrt_spec.skew_coef.shape == (tables.SK_N, SKEW_TIP_MACH_GRID.size, swrt_spec.skew_chi.size,
                                         swrt_spec.skew_tsr.size)
    assert np.array_equal(swrt_spec.skew_mach, SKEW_TIP_MACH_GRID)


def test_the_held_tip_node_sees_the_pitch_at_the_rotational_speed(rotor):
    """a = 1, a′ = 0 at the last station: φ = 0, α = −θ, W = Ωr + V_ip sin β; the others unchanged."""
    v, blade, opt, pitch, _, _ = rotor
    wind, om = np.array([17.0, 6.0, -2.0]), 50.0
    k = v["skew_redistribution_factor"]
    held = skew_bem.element_states(blade, wind, om, pitch, opt, k, 24, fixed_end_nodes=True)
    free = skew_bem.element_states(blade, wind, om, pitch, opt, k, 24)
    theta = pitch + blade.twist[-1]
    assert held["phi"][:, -1] == pytest.approx(0.0, abs=1e-12)
    assert held["alpha"][:, -1] == pytest.approx(-theta, abs=1e-12)
    assert held["w"][:, -1] == pytest.approx(om * blade.r[-1] + math.hypot(6.0, -2.0) * np.sin(held["beta"]), rel=1e-12)
    assert np.array_equal(held["alpha"][:, :-1], free["alpha"][:, :-1])
    assert np.abs(free["alpha"][:, -1] + theta).min() > math.radians(3.0)


def test_the_tables_solve_the_held_node_as_the_direct_integration(rotor):
    v, blade, opt, pitch, _, _ = rotor
    wind, om = np.array([15.0, 7.0, 1.0]), 40.0
    k = v["skew_redistribution_factor"]
    h = skew_bem.hub_loads(blade, wind, om, pitch, v["rho"], opt, k, 36, fixed_end_nodes=True)
    r = ua_steady.rotor_loads(blade, wind, om, pitch, v["rho"], opt, k, 36, fixed_end_nodes=True)
    np.testing.assert_allclose(r["force"], h["force"], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(r["moment"], h["moment"], rtol=1e-9, atol=1e-6)
    free = skew_bem.hub_loads(blade, wind, om, pitch, v["rho"], opt, k, 36)
    assert h["force"][0] < free["force"][0] - 10.0  # the pitched tip node pulls upwind


def _edg01_samples():
    out = read_output(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")
    c = {k.split("_[")[0]: x for k, x in out.channels.items()}
    dt = float(out.t[1] - out.t[0])
    for t0 in (5.0, 10.0, 13.0, 16.0):
        i0 = int(np.searchsorted(out.t, t0))
        n = int(round(2.0 * math.pi / (c["RotSpeed"][i0] / RPM) / dt))
        sl = slice(i0, i0 + n)
        yield (float(np.mean(c["NacYawP"][sl])), [float(np.mean(c[k][sl])) for k in ("Wind1VelX", "Wind1VelY", "Wind1VelZ")],
               float(np.mean(c["RotSpeed"][sl])) / RPM, float(np.mean(c["RtAeroMxh"][sl])), float(np.mean(c["RtAeroFxh"][sl])))


def test_aerodyns_own_torque_and_thrust_over_edg01(rotor):
    """One-revolution means of EDG01 (9–20 m/s, 215–282 rpm, skew 19–25°) against AeroDyn's
    RtAeroMxh/RtAeroFxh: both loads together within 15 N·m and 1 %; each alone misses."""
    v, blade, opt, pitch, ua, frame = rotor
    k = v["skew_redistribution_factor"]
    for yaw, w, om, q_ad, f_ad in _edg01_samples():
        args = (blade, _shaft_wind(frame, yaw, w), om, pitch, v["rho"], opt, k, 36)
        both = ua_steady.rotor_loads(*args, ua=ua, speed_of_sound=335.0, fixed_end_nodes=True)
        assert both["torque"] == pytest.approx(q_ad, abs=15.0), (yaw, w, om)
        assert both["thrust"] == pytest.approx(f_ad, rel=0.01, abs=5.0), (yaw, w, om)
    table = ua_steady.rotor_loads(*args)
    assert table["thrust"] > f_ad + 20.0


@pytest.mark.parametrize("wind", [20, 24])
def test_zero_torque_where_openfasts_generator_is_unloaded(rotor, wind):
    """OpenFAST v5's 20 and 24 m/s states (528 and 597 rpm, above spd_trq.dat's 504.75 rpm): its
    aerodynamic torque is 0 and its aerodynamic thrust RotThrust less the rotor weight along the
    8°-tilted shaft (146 kg: 199 N); the tables alone give −172/−224 N·m and 5 % more thrust."""
    v, blade, opt, pitch, ua, frame = rotor
    of = vf.openfast_steady(wind)
    args = (blade, _shaft_wind(frame, of["yaw"], (float(wind), 0.0, 0.0)), of["rpm"] / RPM, pitch, v["rho"], opt,
            v["skew_redistribution_factor"], 36)
    both = ua_steady.rotor_loads(*args, ua=ua, speed_of_sound=335.0, fixed_end_nodes=True)
    assert both["torque"] == pytest.approx(0.0, abs=10.0)
    d = vf.read_tsv(vf.DATA / f"SWRT_Steady{wind:02d}.tsv")
    sel = (d["Time"] >= 90.0) & (d["Time"] <= 120.0)
    assert both["thrust"] == pytest.approx(1000.0 * float(d["RotThrust"][sel].mean()) - 199.0, rel=0.01)


def test_the_kernel_reads_the_mach_slabs(swrt_spec):
    """At OpenFAST's 20 m/s state the twin's torque is its direct integration's (the tables' Mach
    at Ωr: within 10 N·m), and a far larger speed of sound (Mach → 0) raises it by > 20 N·m."""
    m = vf.moments_at_openfast(swrt_spec)[20]
    assert m["torque"] == pytest.approx(0.0, abs=10.0)
    slow = vf.moments_at_openfast(load_config(REPO / "config" / "swrt.yaml", speed_of_sound=2000.0))[20]
    assert slow["torque"] > m["torque"] + 20.0


def test_ua_loads_need_the_airfoils_ua_data(tmp_path):
    shutil.copytree(REPO / "config" / "swrt", tmp_path / "swrt")
    f = tmp_path / "swrt" / "SH3052Mod_AllRe_Hanley.dat"
    f.write_text(f.read_text().replace("True          InclUAdata", "False         InclUAdata", 1))
    cfg = tmp_path / "swrt.yaml"
    cfg.write_text((REPO / "config" / "swrt.yaml").read_text())
    with pytest.raises(ConfigError, match=r"rotor\.skew_airfoil_loads: 'ua_cycle' needs the airfoils' UA constants.*InclUAdata"):
        load_config(cfg)
    assert load_config(cfg, skew_airfoil_loads="table", blade_flap_aero_damping="resolved",
                       blade_flap_static="hinge").values["skew_airfoil_loads"] == "table"


def test_the_fields_belong_to_the_skewed_rotor(paper_spec):
    from furl_twin import schema

    with pytest.raises(ConfigError, match=r"rotor\.skew_end_nodes: applies only with rotor_aero 'skewed_bem'"):
        schema.validate_values({**paper_spec.values, "skew_end_nodes": "aerodyn"}, given={"skew_end_nodes": "aerodyn"})
