"""Issue 8's hypothesis (e): the spring-hinge blade's aerodynamic flap damping, the Lock number's
γ I_b Ω / 8, against the damping of the twin's own skewed BEM with the induction re-solved as AeroDyn
re-solves it (furl_twin.analysis.flap_damping), at the OpenFAST v5 steady states (their yaw and rotor
speed) and one-revolution means of the r-test EDG01/EDC01 runs, and over λ 5-10 in the axial and
skewed rotor. Prints markdown tables (docs/validation.md §2, "candidate causes, measured").

    python scripts/flap_damping.py
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))


def main(argv=None) -> int:
    import argparse

    from furl_twin.analysis.flap_damping import flap_damping
    from furl_twin.io.openfast import read_output
    import rotor_torque_gap as rtg

    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    v, blade, opt, pitch, _, frame, _ = rtg.setup()
    k = v["skew_redistribution_factor"]
    lock_cfg = v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0

    def row(label, wind, omega):
        d = flap_damping(blade, wind, omega, pitch, v["rho"], opt, k)
        return (f"| {label} | {d['tsr']:.2f} | {math.degrees(d['skew']):.1f} | {lock_cfg * omega:.1f} | "
                f"{d['lock']:.1f} | {d['frozen']:.1f} | {d['resolved']:.1f} | {d['frozen_ratio']:.3f} | "
                f"{d['ratio']:.3f} |"), d["ratio"]

    head = ("| state | λ | skew (deg) | C Lock, config (N·m·s) | πρΩ∫cr³dr | frozen, real polar | induction re-solved | "
            "frozen / Lock | re-solved / Lock |\n|---|---|---|---|---|---|---|---|---|")
    print("## OpenFAST v5 steady states\n\n" + head)
    ratios = []
    for s in rtg.SPEEDS:
        import csv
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
            print(line)
    print("\n## Over tip-speed ratio and skew (|V| = 12 m/s)\n\n" + head)
    for chi in (0.0, 20.0, 35.0):
        for lam in (5.0, 6.0, 7.0, 8.0, 9.0, 10.0):
            x = math.radians(chi)
            wind = 12.0 * np.array([math.cos(x), math.sin(x), 0.0])
            line, _ = row(f"χ {chi:.0f}°", wind, lam * 12.0 / v["R"])
            print(line)
    print(f"\nre-solved / Lock at the OpenFAST and r-test states: {min(ratios):.3f} … {max(ratios):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
