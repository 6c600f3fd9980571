"""Issue 8's hypothesis (e): the spring-hinge blade's aerodynamic flap damping, the Lock number's
γ I_b Ω / 8, against the damping of the twin's own skewed BEM with the induction re-solved as AeroDyn
re-solves it (furl_twin.model.rotor.flap_damping), at the OpenFAST v5 steady states (their yaw and rotor
speed) and one-revolution means of the r-test EDG01/EDC01 runs, and over λ 5-10 in the axial and
skewed rotor. Prints markdown tables (docs/validation.md, appendix D).

With --twin also the experiment: the spring-hinge blade's Lock number scaled by the re-solved ratio
where the twin runs (what a table of the ratio over λ and skew would give there), the three hub-moment
gains re-fitted to EDG01's .outb with the ratio of EDG01's states, as the import fits them; steady
winds at the ratio of the twin's own converged state (two fixed-point passes from OpenFAST's), the
ramp at the two ends of the ratio over its furling winds, EDG01/EDC01 at their states' mean ratio.

    python scripts/flap_damping.py [--twin]
"""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))


def main(argv=None) -> int:
    import argparse

    from furl_twin.model.rotor.flap_damping import flap_damping
    from furl_twin.io.openfast import read_output
    import rotor_torque_gap as rtg

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--twin", action="store_true", help="also run the twin with the re-solved damping (≈ 10 s)")
    args = ap.parse_args(argv)
    v, blade, opt, pitch, _, frame, _ = rtg.setup()
    k = v["skew_redistribution_factor"]
    lock_cfg = v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0

    def row(label, wind, omega):
        d = flap_damping(blade, wind, omega, pitch, v["rho"], opt, k)
        return (f"| {label} | {d['tsr']:.2f} | {math.degrees(d['skew']):.1f} | {lock_cfg * omega:.1f} | "
                f"{d['lock']:.1f} | {d['frozen']:.1f} | {d['resolved']:.1f} | {d['frozen_ratio']:.3f} | "
                f"{d['ratio']:.3f} |"), d["ratio"]

    head = ("| state | λ | skew (deg) | C Lock, config (N·m·s) | πρΩ∫cr³dr | frozen, real polar | "
            "induction re-solved | frozen / Lock | re-solved / Lock |\n|---|---|---|---|---|---|---|---|---|")
    print("## OpenFAST v5 steady states\n\n" + head)
    ratios, rtest = [], []
    for s in rtg.SPEEDS:
        with (rtg.STEADY / f"SWRT_Steady{s:02d}.tsv").open() as fh:
            rows = [r for r in csv.DictReader(fh, delimiter="\t") if 90.0 <= float(r["Time"]) <= 120.0]
        yaw = float(np.mean([float(r["NacYaw"]) for r in rows]))
        rpm = float(np.mean([float(r["RotSpeed"]) for r in rows]))
        line, ratio = row(f"{s} m/s, yaw {yaw:.1f}, {rpm:.0f} rpm", rtg.shaft_wind(frame, yaw, (float(s), 0.0, 0.0)),
                          rpm / rtg.RPM)
        ratios.append(ratio)
        print(line)
    print("\n## One-revolution means of EDG01 / EDC01\n\n" + head)
    for case in ("EDG01", "EDC01"):
        out = read_output(rtg.RTEST / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb")
        c = {key.split("_[")[0]: val for key, val in out.channels.items()}
        dt = float(out.t[1] - out.t[0])
        for t0 in np.arange(5.0, 20.0, 3.0):
            i0 = int(np.searchsorted(out.t, t0))
            n = int(round(2.0 * math.pi / (c["RotSpeed"][i0] / rtg.RPM) / dt))
            sl = slice(i0, i0 + n)
            w = [float(np.mean(c[key][sl])) for key in ("Wind1VelX", "Wind1VelY", "Wind1VelZ")]
            om = float(np.mean(c["RotSpeed"][sl])) / rtg.RPM
            line, ratio = row(f"{case} t = {t0:.0f} s, {np.linalg.norm(w):.1f} m/s, {om * rtg.RPM:.0f} rpm",
                              rtg.shaft_wind(frame, float(np.mean(c["NacYawP"][sl])), w), om)
            ratios.append(ratio)
            rtest.append(ratio)
            print(line)
    print("\n## Over tip-speed ratio and skew (|V| = 12 m/s)\n\n" + head)
    for chi in (0.0, 20.0, 35.0):
        for lam in (5.0, 6.0, 7.0, 8.0, 9.0, 10.0):
            x = math.radians(chi)
            wind = 12.0 * np.array([math.cos(x), math.sin(x), 0.0])
            line, _ = row(f"χ {chi:.0f}°", wind, lam * 12.0 / v["R"])
            print(line)
    print(f"\nre-solved / Lock at the OpenFAST and r-test states: {min(ratios):.3f} … {max(ratios):.3f}")
    if args.twin:
        print("\n## The twin with the re-solved flap damping (experiment, not the model)\n")
        print(twin_rows(float(np.mean(rtest))))
    return 0


def scaled_spec(ratio_fit: float, ratio_run: float):
    """config/swrt.yaml with its gains re-fitted to EDG01 at Lock × ratio_fit, run at Lock × ratio_run."""
    from furl_twin.analysis.hub_moments import fit_yaw_gains
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import read_output

    spec = load_config(REPO / "config" / "swrt.yaml")
    lock = spec.values["blade_lock_number"]
    fit = fit_yaw_gains(spec.with_values(blade_lock_number=lock * ratio_fit),
                        [read_output(REPO / "reference" / "swrt" / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")])
    return spec.with_values(blade_lock_number=lock * ratio_run, skew_yaw_gain_wake=round(fit.gain_wake, 4),
                            skew_yaw_gain_asymmetry=round(fit.gain_asymmetry, 4),
                            skew_inplane_force_gain=round(fit.gain_force, 4)), fit


def twin_rows(ratio_rtest: float) -> str:
    """Steady winds, ramp crossings and EDG01/EDC01 RMSE of the twin with the re-solved damping."""
    from furl_twin.model.rotor.flap_damping import flap_damping
    import rotor_torque_gap as rtg
    import validate_furling as vf
    import validate_openfast as vo

    v, blade, opt, pitch, _, frame, _ = rtg.setup()
    k = v["skew_redistribution_factor"]

    def ratio_at(wind, yaw, rpm):
        return flap_damping(blade, rtg.shaft_wind(frame, yaw, (wind, 0.0, 0.0)), rpm / rtg.RPM, pitch, v["rho"], opt,
                            k)["ratio"]

    base, fit = scaled_spec(ratio_rtest, ratio_rtest)
    lines = [f"gains re-fitted at ratio {ratio_rtest:.3f} (EDG01/EDC01 states' mean): wake {fit.gain_wake:.4f}, "
             f"asymmetry {fit.gain_asymmetry:.4f}, side force {fit.gain_force:.4f} (rms {fit.rms_before:.0f} -> "
             f"{fit.rms_after:.1f} N·m)", "",
             "| wind (m/s) | OpenFAST yaw / furl / rpm | ratio at the twin's state | twin: yaw / furl / rpm |",
             "|---|---|---|---|"]
    for s in rtg.SPEEDS:
        of = vf.openfast_steady(s)
        state = of
        for _ in range(2):
            ratio = ratio_at(float(s), state["yaw"], state["rpm"])
            state = vf.twin_steady(base.with_values(blade_lock_number=v["blade_lock_number"] * ratio), s)
        lines.append(f"| {s} | {of['yaw']:.1f} / {of['furl']:.1f} / {of['rpm']:.0f} | {ratio:.3f} | "
                     f"{state['yaw']:.1f} / {state['furl']:.1f} / {state['rpm']:.0f} "
                     f"(Δ {state['yaw'] - of['yaw']:+.1f} / {state['furl'] - of['furl']:+.1f} / "
                     f"{100 * (state['rpm'] / of['rpm'] - 1):+.0f} %) |")
    of_r = vf.openfast_ramp()
    c_of = vf.crossings(of_r["t"], of_r["v"], of_r["furl"])
    ramp = {}
    lo = ratio_at(20.0, -26.0, 510.0)
    hi = ratio_at(16.0, -18.2, 354.0)
    for ratio in (lo, hi):
        tw = vf.twin_ramp(base.with_values(blade_lock_number=v["blade_lock_number"] * ratio))
        ramp[ratio] = vf.crossings(tw["t"], tw["v"], tw["furl"])
    lines += ["", "| furl above (deg) | OpenFAST up / down (m/s) | " +
              " | ".join(f"ratio {r:.3f}: up / down" for r in ramp) + " |", "|---|---|---|---|"]
    for th in vf.THRESHOLDS:
        lines.append(f"| {th:.0f} | {c_of[th][0]:.2f} / {c_of[th][1]:.2f} | " +
                     " | ".join(f"{c[th][0]:.2f} / {c[th][1]:.2f}" for c in ramp.values()) + " |")
    lines += ["", "| case | yaw RMSE (deg) | furl RMSE (deg) | rpm RMSE |", "|---|---|---|---|"]
    for case, test, _ in vo.CASES:
        m = vo.score_case(base, vo.SWRT, case, test)
        lines.append(f"| {case} | {m['twin_yaw']['rmse']:.2f} | {m['twin_furl']['rmse']:.2f} | "
                     f"{m['twin_rpm']['rmse']:.2f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
