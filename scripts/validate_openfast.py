#!/usr/bin/env python3
"""Validate config/swrt.yaml against OpenFAST's SWRT runs and FAST v7, and check it physically.

    python scripts/validate_openfast.py [--swrt DIR] [--figures DIR] [--config PATH]

1. Replays OpenFAST's EDG01 (IEC gust) and EDC01 (direction change) through the twin from the
   .outb's state at its first sample (5 s), with the .outb's hub wind (the .wnd read through the
   wind spec `log:` gives the same to 1e-4 m/s), and scores yaw, furl, rotor speed and thrust
   against OpenFAST; scores FAST v7 (Test15/Test16.out) against OpenFAST the same way.
2. Splits OpenFAST's rotor yaw moment at the initial steady state (hub loads turned into the
   non-rotating frame with the azimuth from the tip-clearance minima) and sets the twin's beside it.
3. Steady winds 4..24 m/s and a slow up/down ramp: no OpenFAST results exist for them, so the twin
   is checked against itself (quasi-static ramp = steady curve, trends with wind speed).
Writes docs/figures/openfast_*.png and prints Markdown tables.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "test"))

from furl_twin.io.config import load_config  # noqa: E402
from furl_twin.io.openfast import (on_grid, output_series, read_output, replay,  # noqa: E402
                                   trace_metrics)
from paths import SWRT  # noqa: E402  (the repository's reference/swrt)

CASES = (("EDG01", "Test15", "extreme operating gust"), ("EDC01", "Test16", "extreme direction change"))
D = 180.0 / math.pi
RPM = 30.0 / math.pi


def case_files(swrt: Path, case: str, test: str) -> tuple[Path, Path]:
    return (swrt / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb",
            swrt / "SWRT" / "FAST7_results" / f"{test}.out")


def score_case(spec, swrt: Path, case: str, test: str) -> dict:
    """Twin and FAST v7 against OpenFAST for one case (degrees, rpm, N)."""
    outb, f7 = case_files(swrt, case, test)
    raw = read_output(outb)
    of = output_series(raw)
    tw = replay(spec, of)
    fast7 = on_grid(output_series(read_output(f7)), of.t)
    aero = raw.si("RtAeroFxh", "force") if raw.has("RtAeroFxh") else None
    res = {"of": of, "twin": tw, "fast7": fast7, "aero_thrust": aero}
    for who, s in (("twin", tw), ("fast7", fast7)):
        res[who + "_yaw"] = trace_metrics(of.yaw, s.yaw)
        res[who + "_furl"] = trace_metrics(of.furl, s.furl)
        res[who + "_rpm"] = trace_metrics(of.rotor_speed, s.rotor_speed, scale=RPM)
    if aero is not None:
        res["twin_thrust"] = trace_metrics(aero, tw.thrust, scale=1.0)
    return res


def hub_yaw_moment_split(swrt: Path, spec) -> dict:
    """OpenFAST's rotor yaw moment at EDG01's first sample, by source (N·m), and the twin's."""
    from furl_twin.sim.twin import OUT_NAMES, Twin

    raw = read_output(case_files(swrt, "EDG01", "Test15")[0])
    c, t = raw.channels, raw.t
    om = c["RotSpeed"] / RPM
    az = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t))])
    tc = c["TipClrnc1"]
    idx = [i for i in range(1, t.size - 1) if tc[i] < tc[i - 1] and tc[i] <= tc[i + 1] and tc[i] < np.median(tc)]
    phase = float(np.angle(np.mean(np.exp(1j * (math.pi - az[idx])))))  # blade 1 down at the minima
    psi = az + phase
    cs, sn = np.cos(psi), np.sin(psi)
    fys = cs * c["RtAeroFyh"] - sn * c["RtAeroFzh"]
    fzs = sn * c["RtAeroFyh"] + cs * c["RtAeroFzh"]
    mzs = sn * c["RtAeroMyh"] + cs * c["RtAeroMzh"]
    v = spec.values
    tilt = math.radians(v["shaft_tilt_deg"])
    rx, ry = v["rotor_x"], v["rotor_y"]
    n = int(round(2 * math.pi / om[0] / (t[1] - t[0])))  # one revolution from the first sample
    sl = slice(0, n)
    of = {
        "thrust x lateral offset": float(np.mean(-ry * c["RtAeroFxh"][sl] * math.cos(tilt))),
        "in-plane side force x overhang": float(np.mean(rx * fys[sl] - ry * fzs[sl] * math.sin(-tilt))),
        "skewed-wake hub moment": float(np.mean(mzs[sl] * math.cos(tilt))),
        "shaft torque on the tilted shaft": float(np.mean(c["RtAeroMxh"][sl] * math.sin(tilt))),
    }
    of["total"] = sum(of.values())
    twin = Twin(spec)
    x = np.array([[math.radians(c["NacYawP"][0]), math.radians(c["TailFurlP"][0]), 0.0, 0.0, om[0], 0.0]])
    w = np.array([[c["Wind1VelX"][0], c["Wind1VelY"][0]]])
    _, aux = twin.derivatives(x, w)
    a = dict(zip(OUT_NAMES[6:], aux[0]))
    twin0 = Twin(spec.with_values(a_shift=0.0))
    _, aux0 = twin0.derivatives(x, w)
    a0 = dict(zip(OUT_NAMES[6:], aux0[0]))
    gen_tilt = float(a["generator_torque"] * math.sin(tilt))
    tw = {
        "thrust x lateral offset": float(a0["yaw_moment_rotor"] - gen_tilt),
        "in-plane side force x overhang": 0.0,
        "skewed-wake hub moment": float(a["yaw_moment_rotor"] - a0["yaw_moment_rotor"]),
        "shaft torque on the tilted shaft": gen_tilt,
    }
    tw["total"] = sum(tw.values())
    return {"openfast": of, "twin": tw, "twin_vane": float(a["yaw_moment_vane"]), "aero_thrust": float(c["RtAeroFxh"][0]),
            "twin_thrust": float(a["thrust"]), "yaw_deg": float(c["NacYawP"][0])}


def steady_sweep(spec, speeds: np.ndarray, duration: float = 120.0, rate: float = 50.0) -> dict:
    """Twin at constant winds (batch of turbines): mean of the last 20 s."""
    from furl_twin.sim.twin import Twin

    n = speeds.size
    twin = Twin(spec, n=n)
    twin.set_state(yaw=0.0, furl=math.radians(spec.values["furl_lower_deg"]))
    steps = int(duration * rate)
    w = np.zeros((steps, n, 2))
    w[:, :, 0] = speeds[None, :]
    out = twin.advance(w, 1.0 / rate)
    last = slice(steps - int(20 * rate), steps)
    return {"v": speeds, "yaw_err": np.degrees(out.yaw_error[last].mean(axis=0)),
            "yaw_err_std": np.degrees(out.yaw_error[last].std(axis=0)),
            "furl": np.degrees(out.furl[last].mean(axis=0)), "rpm": out.rotor_speed[last].mean(axis=0) * RPM,
            "thrust": out.thrust[last].mean(axis=0)}


def slow_ramp(spec, v_lo: float, v_hi: float, duration: float, rate: float = 20.0) -> dict:
    """updown:v_lo,v_hi,duration through the wind spec (up over `duration`, then down)."""
    from furl_twin.io.wind_spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    twin = Twin(spec)
    twin.set_state(yaw=0.0, furl=math.radians(spec.values["furl_lower_deg"]))
    twin.advance(np.tile([v_lo, 0.0], (int(60.0 * rate), 1)), 1.0 / rate)  # settle at v_lo first
    wind = parse_wind_spec(f"updown:{v_lo:g},{v_hi:g},{duration:g}")
    r = run(twin, wind, 2.0 * duration, rate_hz=rate)
    o = r.out
    return {"t": o.t, "v": o.wind_speed[:, 0], "yaw_err": np.degrees(o.yaw_error[:, 0]), "furl": np.degrees(o.furl[:, 0]),
            "rpm": o.rotor_speed[:, 0] * RPM}


# ------------------------------------------------------------------------------------- figures
def plot_case(res: dict, case: str, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    of, tw, f7 = res["of"], res["twin"], res["fast7"]
    t = of.t
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    spd = np.hypot(of.wind_xy[:, 0], of.wind_xy[:, 1])
    ax[0].plot(t, spd, "k", label="hub wind speed (m/s)")
    ax0b = ax[0].twinx()
    ax0b.plot(t, np.degrees(np.arctan2(of.wind_xy[:, 1], of.wind_xy[:, 0])), "tab:purple", ls="--",
              label="wind heading (deg)")
    ax0b.set_ylabel("wind heading (deg)", color="tab:purple")
    ax0b.set_ylim(-10.0, 60.0)
    ax[0].set_ylabel("wind speed (m/s)")
    ax[0].ticklabel_format(axis="y", useOffset=False)
    ax[0].set_ylim(min(spd.min(), spd.mean() - 1.0) - 0.5, max(spd.max(), spd.mean() + 1.0) + 0.5)
    ax[0].set_title(f"SWRT {case} ({title}): twin (config/swrt.yaml) vs OpenFAST and FAST v7")
    for a, key, lab, sc in ((ax[1], "yaw", "yaw NacYaw (deg)", D), (ax[2], "furl", "furl TailFurl (deg)", D),
                            (ax[3], "rotor_speed", "rotor speed (rpm)", RPM)):
        a.plot(t, getattr(of, key) * sc, "k", lw=2, label="OpenFAST")
        a.plot(t, getattr(f7, key) * sc, "tab:orange", lw=1.2, label="FAST v7")
        a.plot(t, getattr(tw, key) * sc, "tab:blue", lw=1.2, label="twin")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    m = res["twin_yaw"], res["fast7_yaw"]
    ax[1].legend(title=f"yaw RMSE: twin {m[0]['rmse']:.2f}°, FAST v7 {m[1]['rmse']:.2f}°", loc="best", fontsize=8)
    ax[3].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_steady(sweep: dict, ramp: dict, cases: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    up = np.arange(ramp["t"].size) <= ramp["t"].size // 2
    for a, key, lab in ((ax[0], "yaw_err", "yaw error (deg)"), (ax[1], "furl", "furl (deg)"), (ax[2], "rpm", "rotor speed (rpm)")):
        a.plot(ramp["v"][up], ramp[key][up], color="tab:green", lw=0.8, label="twin, slow ramp up")
        a.plot(ramp["v"][~up], ramp[key][~up], color="tab:red", lw=0.8, label="twin, slow ramp down")
        a.plot(sweep["v"], sweep[key], "o-", color="tab:blue", ms=4, label="twin, steady winds")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    of = cases["EDG01"]["of"]
    f7 = cases["EDG01"]["fast7"]
    v0 = float(np.hypot(*of.wind_xy[0]))
    for a, key, sc in ((ax[0], "yaw", D), (ax[1], "furl", D), (ax[2], "rotor_speed", RPM)):
        a.plot([v0], [getattr(of, key)[0] * sc], "ks", ms=8, label="OpenFAST at 5 s (steady)")
        a.plot([v0], [getattr(f7, key)[0] * sc], "D", color="tab:orange", ms=7, label="FAST v7 at 5 s (steady)")
    ax[0].legend(fontsize=8)
    ax[0].set_title("SWRT in steady and slowly ramped winds (twin only: no OpenFAST runs exist for these)")
    ax[2].set_xlabel("wind speed (m/s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------- tables
def md_table(cases: dict) -> str:
    rows = ["| case | quantity | who vs OpenFAST | RMSE | max abs | bias | corr |", "|---|---|---|---|---|---|---|"]
    for case, res in cases.items():
        for q, unit in (("yaw", "deg"), ("furl", "deg"), ("rpm", "rpm")):
            for who, name in (("twin", "twin"), ("fast7", "FAST v7")):
                m = res[f"{who}_{q}"]
                rows.append(f"| {case} | {q} ({unit}) | {name} | {m['rmse']:.2f} | {m['max_abs']:.2f} | {m['bias']:+.2f} | {m['corr']:.3f} |")
        if "twin_thrust" in res:
            m = res["twin_thrust"]
            rows.append(f"| {case} | aero thrust (N, vs RtAeroFxh) | twin | {m['rmse']:.0f} | {m['max_abs']:.0f} | {m['bias']:+.0f} | {m['corr']:.3f} |")
    return "\n".join(rows)


def md_split(split: dict) -> str:
    rows = [f"| yaw moment at {split['yaw_deg']:.2f}° yaw, 11.88 m/s (N·m) | OpenFAST | twin |", "|---|---|---|"]
    for k in split["openfast"]:
        rows.append(f"| {k} | {split['openfast'][k]:+.1f} | {split['twin'][k]:+.1f} |")
    rows.append(f"| tail fin (twin; OpenFAST's = −rotor total at rest) | {-split['openfast']['total']:+.1f} | {split['twin_vane']:+.1f} |")
    rows.append(f"| rotor aerodynamic thrust (N) | {split['aero_thrust']:.0f} | {split['twin_thrust']:.0f} |")
    return "\n".join(rows)


def ramp_vs_steady(sweep: dict, ramp: dict) -> dict:
    """Largest gap between the slow ramp (up and down) and the steady curve, degrees."""
    out = {}
    for key in ("yaw_err", "furl"):
        ref = np.interp(ramp["v"], sweep["v"], sweep[key])
        out[key] = float(np.abs(ramp[key] - ref).max())
    return out


def md_steady(sweep: dict, ramp: dict) -> str:
    rows = ["| wind (m/s) | yaw error (deg) | furl (deg) | rotor (rpm) | thrust (N) | ramp-up yaw error | ramp-down yaw error |",
            "|---|---|---|---|---|---|---|"]
    half = ramp["t"].size // 2
    for i, v in enumerate(sweep["v"]):
        if v % 2.0:
            continue
        iu = int(np.argmin(np.abs(ramp["v"][:half] - v)))
        idn = half + int(np.argmin(np.abs(ramp["v"][half:] - v)))
        rows.append(f"| {v:.0f} | {sweep['yaw_err'][i]:+.1f} | {sweep['furl'][i]:.2f} | {sweep['rpm'][i]:.0f} | "
                    f"{sweep['thrust'][i]:.0f} | {ramp['yaw_err'][iu]:+.1f} | {ramp['yaw_err'][idn]:+.1f} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--swrt", default=str(SWRT), help="the SWRT reference folder (default: reference/swrt)")
    ap.add_argument("--config", default=str(REPO / "config" / "swrt.yaml"))
    ap.add_argument("--figures", default=str(REPO / "docs" / "figures"))
    args = ap.parse_args(argv)
    swrt = Path(args.swrt)
    spec = load_config(args.config)
    figs = Path(args.figures)
    figs.mkdir(parents=True, exist_ok=True)
    cases = {}
    for case, test, title in CASES:
        cases[case] = score_case(spec, swrt, case, test)
        plot_case(cases[case], case, title, figs / f"openfast_{case.lower()}.png")
    split = hub_yaw_moment_split(swrt, spec)
    speeds = np.arange(4.0, 24.01, 0.5)
    sweep = steady_sweep(spec, speeds)
    ramp = slow_ramp(spec, 4.0, 24.0, 600.0)
    plot_steady(sweep, ramp, cases, figs / "openfast_steady_ramp.png")
    print("## Twin and FAST v7 against OpenFAST (5-20 s, OpenFAST's 0.008 s grid)\n")
    print(md_table(cases))
    print("\n## Rotor yaw moment at EDG01's initial steady state\n")
    print(md_split(split))
    print("\n## Steady winds and a slow ramp (twin only)\n")
    print(md_steady(sweep, ramp))
    gap = ramp_vs_steady(sweep, ramp)
    print(f"\nslow ramp (4 -> 24 -> 4 m/s over 2 x 600 s) vs steady curve: largest gap {gap['yaw_err']:.2f} deg yaw error, "
          f"{gap['furl']:.2f} deg furl")
    print(f"\nfigures: {', '.join(sorted(p.name for p in figs.glob('openfast_*.png')))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
