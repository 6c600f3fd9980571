"""Where the SWRT twin's rotor torque on the unloaded branch (above 19 m/s) parts from OpenFAST's:
the candidate causes of issue 8, each measured at OpenFAST's own states (docs/validation.md,
appendix G, "The rotor-speed branch above 19 m/s").

For every OpenFAST v5 steady state (reference/swrt/openfast_v5_furling: its yaw and rotor speed,
the twin's shaft frame) and for one-revolution means of the r-test EDG01/EDC01 runs (where AeroDyn's
own torque `RtAeroMxh` is known), the skewed BEM of config/swrt.yaml is loaded three ways: with the
airfoil tables (what the twin does), with the steady state of AeroDyn's unsteady airfoil model
(UA_Mod = 3, the tables' own constants, Mach W/SpdSound; furl_twin.analysis.ua_steady), with the
same model run in time through the revolution's angle-of-attack cycle (furl_twin.analysis.ua_dynamic), and with
the blades coned by their mean elastic flap angle β₀ = M_flap/(I_b(κΩ² + ω₀²)) (the spring-hinge
blade of the config: ElastoDyn's deflection as a precone), and as the twin's model does it now: the
UA steady state with AeroDyn's tip node held at a = 1 (docs/validation.md, appendix B). Prints markdown tables.

With --twin also the experiment of docs/validation.md, appendix B: the twin of config/swrt.yaml run in each
steady wind (as scripts/validate_furling.py) with its skewed-BEM tables loaded with the UA steady
state (each station at its Mach number at OpenFAST's state of the case; the induction from the
tables, as AeroDyn), beside OpenFAST. Not the model: the numbers that keep it out of it.

    python scripts/rotor_torque_gap.py [--twin]
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
STEADY = REPO / "reference" / "swrt" / "openfast_v5_furling"
RTEST = REPO / "reference" / "swrt"
SPEEDS = (8, 12, 16, 20, 24)
RPM = 30.0 / math.pi


def setup():
    """(values, blade, options, pitch, UA constants per station, shaft frame (3, 3), speed of sound)."""
    from furl_twin.io.airfoil import blade_ua_parameters
    from furl_twin.io.config import load_config
    from furl_twin.io.tables import rotor_inputs
    from furl_twin.io.openfast import read_deck
    from furl_twin.model import geometry

    spec = load_config(REPO / "config" / "swrt.yaml")
    v = spec.values
    blade_file = Path(v["blade_file"])
    blade, opt, _ = rotor_inputs(v)
    ua = blade_ua_parameters(blade, blade_file.parent)
    g = geometry.from_values(v)
    xs = np.asarray(g.rotor_axis)
    zs = np.array([0.0, 0.0, 1.0]) - xs[2] * xs
    zs /= np.linalg.norm(zs)
    frame = np.array([xs, np.cross(zs, xs), zs])
    deck = read_deck(RTEST / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst")
    a_s, _ = deck.ad.num_or_default("SpdSound", deck.fst.num("SpdSound"))
    return v, blade, opt, math.radians(v["pitch_deg"]), ua, frame, a_s


def shaft_wind(frame, yaw_deg: float, wind) -> np.ndarray:
    """World wind (3,) at nacelle yaw `yaw_deg` in the shaft frame (x along the shaft, downwind)."""
    th = math.radians(yaw_deg)
    w = np.asarray(wind, dtype=float)
    wn = np.array([math.cos(th) * w[0] + math.sin(th) * w[1], -math.sin(th) * w[0] + math.cos(th) * w[1], w[2]])
    return frame @ wn


def three_ways(ctx, wind, omega: float) -> dict[str, dict]:
    """The hub loads with the tables, with UnsteadyAero's steady state, and of the coned blade."""
    from furl_twin.analysis import ua_dynamic
    from furl_twin.analysis.ua_steady import rotor_loads
    from furl_twin.model.rotor.bem import Blade

    v, blade, opt, pitch, ua, _, a_s = ctx
    k = v["skew_redistribution_factor"]
    base = rotor_loads(blade, wind, omega, pitch, v["rho"], opt, k, 72)
    unsteady = rotor_loads(blade, wind, omega, pitch, v["rho"], opt, k, 72, ua=ua, speed_of_sound=a_s)
    cycle = ua_dynamic.rotor_loads(blade, wind, omega, ua, a_s, pitch, v["rho"], opt, k, 72)
    model = rotor_loads(blade, wind, omega, pitch, v["rho"], opt, k, 72, ua=ua, speed_of_sound=a_s, fixed_end_nodes=True)
    # mean flap moment per blade about the apex, from the thrust's first moment
    m_flap = base["flap_moment"]
    beta0 = m_flap / (v["blade_flap_inertia"] * (v["blade_flap_centrifugal"] * omega ** 2
                                                 + (2.0 * math.pi * v["blade_flap_frequency"]) ** 2))
    c = math.cos(beta0)
    coned = Blade(blade.r * c, blade.chord, blade.twist, blade.polars, blade.n_blades, blade.tip_radius * c,
                  blade.hub_radius * c)
    cone = rotor_loads(coned, np.asarray(wind) * np.array([c, 1.0, 1.0]), omega, pitch, v["rho"], opt, k, 72)
    return {"table": base, "ua": unsteady, "cycle": cycle, "model": model, "cone": cone, "beta0": beta0}


def steady_rows(ctx) -> str:
    import csv

    from furl_twin.io.config import load_config

    sys.path.insert(0, str(REPO / "scripts"))
    import validate_furling as vf

    # in OpenFAST's steady state its aerodynamic torque is its generator's (GBoxEff 100 %, GBRatio 1)
    generator = {s: m["generator"] for s, m in vf.moments_at_openfast(load_config(REPO / "config" / "swrt.yaml")).items()}
    lines = ["| wind (m/s) | OpenFAST yaw / rpm | skew (deg) | torque: OpenFAST / tables / UA steady / UA cycle / coned / "
             "UA steady + tip node (N·m) | OpenFAST / UA cycle share of the table → UA steady gap | "
             "thrust: tables / UA steady / UA cycle / UA steady + tip node (N) | β₀ (deg) |",
             "|---|---|---|---|---|---|---|"]
    for s in SPEEDS:
        with (STEADY / f"SWRT_Steady{s:02d}.tsv").open() as fh:
            rows = [r for r in csv.DictReader(fh, delimiter="\t") if 90.0 <= float(r["Time"]) <= 120.0]
        yaw = float(np.mean([float(r["NacYaw"]) for r in rows]))
        rpm = float(np.mean([float(r["RotSpeed"]) for r in rows]))
        res = three_ways(ctx, shaft_wind(ctx[5], yaw, (float(s), 0.0, 0.0)), rpm / RPM)
        t, u, d, c, mo = res["table"], res["ua"], res["cycle"], res["cone"], res["model"]
        gap = u["torque"] - t["torque"]
        lines.append(f"| {s} | {yaw:.1f} / {rpm:.0f} | {math.degrees(t['skew']):.1f} | "
                     f"{generator[s]:+.0f} / {t['torque']:+.0f} / {u['torque']:+.0f} / {d['torque']:+.0f} / {c['torque']:+.0f} / "
                     f"{mo['torque']:+.0f} | "
                     f"{(generator[s] - t['torque']) / gap:.2f} / {(d['torque'] - t['torque']) / gap:.2f} | "
                     f"{t['thrust']:.0f} / {u['thrust']:.0f} / {d['thrust']:.0f} / {mo['thrust']:.0f} | "
                     f"{math.degrees(res['beta0']):.2f} |")
    return "\n".join(lines)


def rtest_rows(ctx) -> str:
    from furl_twin.io.openfast import read_output

    lines = ["| case | t (s) | wind (m/s) | rpm | skew (deg) | AeroDyn torque | tables | UA steady | UA cycle | "
             "UA steady + tip node | AeroDyn thrust | tables | UA steady | UA steady + tip node |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    gaps = {"table": [], "ua": [], "cycle": [], "model": []}
    for case in ("EDG01", "EDC01"):
        out = read_output(RTEST / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb")
        c = {k.split("_[")[0]: v for k, v in out.channels.items()}
        t_all = out.t
        dt = float(t_all[1] - t_all[0])
        for t0 in np.arange(5.0, 20.0, 1.0):
            i0 = int(np.searchsorted(t_all, t0))
            n = int(round(2.0 * math.pi / (c["RotSpeed"][i0] / RPM) / dt))
            sl = slice(i0, i0 + n)
            w = [float(np.mean(c[k][sl])) for k in ("Wind1VelX", "Wind1VelY", "Wind1VelZ")]
            om = float(np.mean(c["RotSpeed"][sl])) / RPM
            res = three_ways(ctx, shaft_wind(ctx[5], float(np.mean(c["NacYawP"][sl])), w), om)
            q_of, f_of = float(np.mean(c["RtAeroMxh"][sl])), float(np.mean(c["RtAeroFxh"][sl]))
            for k in gaps:
                gaps[k].append(res[k]["torque"] - q_of)
            lines.append(f"| {case} | {t0:.0f} | {np.linalg.norm(w):.1f} | {om * RPM:.0f} | "
                         f"{math.degrees(res['table']['skew']):.1f} | {q_of:+.0f} | {res['table']['torque']:+.0f} | "
                         f"{res['ua']['torque']:+.0f} | {res['cycle']['torque']:+.0f} | {res['model']['torque']:+.0f} | {f_of:.0f} | "
                         f"{res['table']['thrust']:.0f} | {res['ua']['thrust']:.0f} | {res['model']['thrust']:.0f} |")
    summary = "  ".join(f"{k}: torque − AeroDyn mean {np.mean(g):+.1f}, rms {np.sqrt(np.mean(np.square(g))):.1f} N·m"
                        for k, g in gaps.items())
    return "\n".join(lines) + "\n\n" + summary


def twin_rows(ctx) -> str:
    """Steady runs of the twin whose skewed-BEM tables carry the UA steady-state loads."""
    import dataclasses

    from furl_twin.model.rotor.unsteady_airfoil import steady_coefficients
    from furl_twin.io.config import load_config
    from furl_twin.io.tables import SKEW_AZIMUTH_POINTS, SKEW_GRID, SKEW_TSR_GRID
    from furl_twin.model.rotor import skew_bem

    sys.path.insert(0, str(REPO / "scripts"))
    import validate_furling as vf

    v, blade, opt, pitch, ua, frame, a_s = ctx
    # the experiment of (c): the tables' loads before AeroDyn's were built in (one Mach slab, no held tip node)
    spec = load_config(REPO / "config" / "swrt.yaml", skew_airfoil_loads="table", skew_end_nodes="loss",
                       blade_flap_aero_damping="resolved", blade_flap_static="hinge")
    grid = skew_bem.POLAR_GRID
    lines = ["| wind (m/s) | OpenFAST yaw / furl / rpm | twin with UA loads: yaw / furl / rpm | "
             "rotor yaw moment at OpenFAST's state: needed / UA loads (N·m) |", "|---|---|---|---|"]
    for s in SPEEDS:
        of = vf.openfast_steady(s)
        st = skew_bem.element_states(blade, shaft_wind(frame, of["yaw"], (float(s), 0.0, 0.0)), of["rpm"] / RPM,
                                     pitch, opt, v["skew_redistribution_factor"], 24)
        mach = st["w"].mean(axis=0) / a_s
        load = np.empty((2, blade.r.size, grid.size))
        for i, p in enumerate(blade.polars):
            load[0, i], load[1, i] = steady_coefficients(grid, np.interp(grid, p.alpha, p.cl),
                                                         np.interp(grid, p.alpha, p.cd), ua[i], mach[i])
        t = skew_bem.skewed_rotor_tables(blade, SKEW_TSR_GRID, SKEW_GRID, pitch, opt, v["skew_redistribution_factor"],
                                         SKEW_AZIMUTH_POINTS, load_coefficients=(load[0], load[1]))
        sp = dataclasses.replace(spec, skew_coef=np.concatenate([t.coef, t.asym]), skew_mach=np.zeros(1))
        tw, m = vf.twin_steady(sp, s), vf.moments_at_openfast(sp)[s]
        lines.append(f"| {s} | {of['yaw']:.1f} / {of['furl']:.1f} / {of['rpm']:.0f} | {tw['yaw']:.1f} / {tw['furl']:.1f} / "
                     f"{tw['rpm']:.0f} ({100 * (tw['rpm'] / of['rpm'] - 1):+.1f} %) | "
                     f"{m['rotor_needed']:+.0f} / {m['rotor']:+.0f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--twin", action="store_true", help="also run the twin with the UA steady-state loads (≈ 1 min)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(REPO))
    ctx = setup()
    print("## At OpenFAST v5's steady states (its yaw and rotor speed)\n")
    print(steady_rows(ctx))
    print("\n## One-revolution means of the r-test runs against AeroDyn's own hub loads\n")
    print(rtest_rows(ctx))
    if args.twin:
        print("\n## The twin with UnsteadyAero's steady-state loads in its tables (experiment, not the model)\n")
        print(twin_rows(ctx))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
