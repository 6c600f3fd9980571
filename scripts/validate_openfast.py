#!/usr/bin/env python3
"""Validate config/swrt.yaml against OpenFAST's SWRT runs and FAST v7, and check it physically.

    python scripts/validate_openfast.py [--swrt DIR] [--figures DIR] [--config PATH]

1. Replays OpenFAST's EDG01 (IEC gust) and EDC01 (direction change) through the twin from the
   .outb's state at its first sample (5 s), with the .outb's hub wind (the .wnd read through the
   wind spec `log:` gives the same to 1e-3 m/s), and scores yaw, furl, rotor speed and thrust
   against OpenFAST; scores FAST v7 (Test15/Test16.out) against OpenFAST the same way. Replay and
   metrics are `furl-twin compare`'s (furl_twin.analysis.replay, .metrics): wind held over each
   interval at its value at the interval's end, angle errors wrapped.
2. Splits OpenFAST's rotor yaw moment at the initial steady state (hub loads turned into the
   non-rotating frame with the azimuth from the tip-clearance minima) and sets the twin's beside it.
3. Splits OpenFAST's hub yaw moment and side force through both runs into a static part and one
   proportional to the yaw rate, and sets the twin's slopes beside them (the rotor's yaw damping).
Steady and ramped winds that furl the SWRT are scripts/validate_furling.py's (OpenFAST v5 runs).
Writes docs/figures/openfast_edg01.png, openfast_edc01.png and prints Markdown tables.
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

from furl_twin.analysis.metrics import against, trace_metrics  # noqa: E402
from furl_twin.analysis.replay import replay  # noqa: E402
from furl_twin.analysis.trace import MeasuredTrace  # noqa: E402
from furl_twin.io.config import load_config  # noqa: E402
from furl_twin.io.openfast import output_series, read_output  # noqa: E402
from paths import SWRT  # noqa: E402  (the repository's reference/swrt)

CASES = (("EDG01", "Test15", "extreme operating gust"), ("EDC01", "Test16", "extreme direction change"))
D = 180.0 / math.pi
RPM = 30.0 / math.pi


def case_files(swrt: Path, case: str, test: str) -> tuple[Path, Path]:
    return (swrt / f"SWRT_YFree_VS_{case}" / f"SWRT_YFree_VS_{case}.outb",
            swrt / "SWRT" / "FAST7_results" / f"{test}.out")


def scaled(m: dict, scale: float) -> dict:
    """Metrics in the units of the tables: error statistics times `scale`, correlation as is."""
    return {**m, **{k: m[k] * scale for k in ("rmse", "max_abs", "bias")}}


def score_case(spec, swrt: Path, case: str, test: str) -> dict:
    """Twin and FAST v7 against OpenFAST for one case (degrees, rpm, N), on OpenFAST's samples."""
    outb, f7 = case_files(swrt, case, test)
    of = MeasuredTrace.from_openfast(outb)
    rp = replay(spec, of)
    tw = rp.samples()
    t_abs = of.start_s + of.t[rp.run.idx]
    fast7 = MeasuredTrace.from_openfast(f7).at(t_abs)
    raw = read_output(outb)
    res = {"t": t_abs, "of": of, "idx": rp.run.idx, "twin": tw, "fast7": fast7}
    for who, model in (("twin", None), ("fast7", fast7)):
        m = against(rp, model)
        res[who + "_yaw"], res[who + "_furl"], res[who + "_rpm"] = (scaled(m["yaw"], D), scaled(m["furl"], D),
                                                                    scaled(m["rotor_speed"], RPM))
    if raw.has("RtAeroFxh"):
        aero = np.interp(t_abs, raw.t, raw.si("RtAeroFxh", "force"))
        res["twin_thrust"] = trace_metrics(of.t[rp.run.idx], aero, tw["thrust"][:, 0], rp.run.seg_of,
                                           rp.segments[0].step, angle=False)
    return res


def hub_yaw_moment_split(swrt: Path, spec) -> dict:
    """OpenFAST's rotor yaw moment over EDG01's first revolution, by source (N·m), and the twin's
    at the same state (hub loads in the non-rotating shaft frame: furl_twin.analysis.hub_moments)."""
    from furl_twin.analysis.hub_moments import shaft_frame_moments
    from furl_twin.sim.twin import OUT_NAMES, Twin

    raw = read_output(case_files(swrt, "EDG01", "Test15")[0])
    c = raw.channels
    hm = shaft_frame_moments(raw)
    i = hm["n"] // 2 + 1  # the mean over the first whole revolution
    v = spec.values
    tilt = math.radians(v["shaft_tilt_deg"])
    rx, ry = v["rotor_x"], v["rotor_y"]
    of = {
        "thrust x lateral offset": float(-ry * np.mean(c["RtAeroFxh"][:hm["n"]]) * math.cos(tilt)),
        "in-plane side force x overhang": float(rx * hm["fy"][i]),
        "in-plane hub moment (skewed wake, blade asymmetry)": float(hm["mz"][i] * math.cos(tilt)),
        "shaft torque on the tilted shaft": float(np.mean(c["RtAeroMxh"][:hm["n"]]) * math.sin(tilt)),
    }
    of["total"] = sum(of.values())
    s0 = output_series(raw)
    x = np.array([[s0.yaw[0], s0.furl[0], 0.0, 0.0, s0.rotor_speed[0], 0.0]])
    w = np.array([[s0.wind_xy[0, 0], s0.wind_xy[0, 1], 0.0 if s0.wind_z is None else s0.wind_z[0]]])

    _, aux = Twin(spec).derivatives(x, w)
    a = dict(zip(OUT_NAMES[6:], aux[0]))
    total = float(a["yaw_moment_rotor"])
    gen_tilt = float(a["generator_torque"] * math.sin(tilt))
    thrust, side = -ry * float(a["force_x"]), rx * float(a["force_y"])  # the hub force at the apex, nacelle frame
    tw = {
        "thrust x lateral offset": thrust,
        "in-plane side force x overhang": side,
        "in-plane hub moment (skewed wake, blade asymmetry)": total - gen_tilt - thrust - side,
        "shaft torque on the tilted shaft": gen_tilt,
    }
    tw["total"] = sum(tw.values())
    return {"openfast": of, "twin": tw, "twin_vane": float(a["yaw_moment_vane"]), "aero_thrust": float(c["RtAeroFxh"][0]),
            "twin_thrust": float(a["thrust"]), "yaw_deg": float(c["NacYawP"][0])}


# ------------------------------------------------------------------------------------- figures
def plot_case(res: dict, case: str, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    of, tw, f7, idx = res["of"], res["twin"], res["fast7"], res["idx"]
    t = res["t"]
    wind = np.column_stack([np.interp(of.t[idx], of.wind_t, of.wind[:, k]) for k in range(2)])
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    spd = np.hypot(wind[:, 0], wind[:, 1])
    ax[0].plot(t, spd, "k", label="hub wind speed (m/s)")
    ax0b = ax[0].twinx()
    ax0b.plot(t, np.degrees(np.arctan2(wind[:, 1], wind[:, 0])), "tab:purple", ls="--",
              label="wind heading (deg)")
    ax0b.set_ylabel("wind heading (deg)", color="tab:purple")
    ax0b.set_ylim(-10.0, 60.0)
    ax[0].set_ylabel("wind speed (m/s)")
    ax[0].ticklabel_format(axis="y", useOffset=False)
    ax[0].set_ylim(min(spd.min(), spd.mean() - 1.0) - 0.5, max(spd.max(), spd.mean() + 1.0) + 0.5)
    ax[0].set_title(f"SWRT {case} ({title}): twin (config/swrt.yaml) vs OpenFAST and FAST v7")
    measured = {"yaw": np.unwrap(of.yaw)[idx], "furl": of.furl[idx], "rotor_speed": of.rotor_speed[idx]}
    for a, key, lab, sc in ((ax[1], "yaw", "yaw NacYaw (deg)", D), (ax[2], "furl", "furl TailFurl (deg)", D),
                            (ax[3], "rotor_speed", "rotor speed (rpm)", RPM)):
        a.plot(t, measured[key] * sc, "k", lw=2, label="OpenFAST")
        a.plot(t, f7[key] * sc, "tab:orange", lw=1.2, label="FAST v7")
        a.plot(t, tw[key] * sc, "tab:blue", lw=1.2, label="twin")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    m = res["twin_yaw"], res["fast7_yaw"]
    ax[1].legend(title=f"yaw RMSE: twin {m[0]['rmse']:.2f}°, FAST v7 {m[1]['rmse']:.2f}°", loc="best", fontsize=8)
    ax[3].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


def yaw_rate_responses(swrt: Path, spec) -> dict:
    """The rotor's yaw damping in EDG01 and EDC01, OpenFAST's against the twin's
    (furl_twin.analysis.hub_moments.yaw_rate_response; EDC01 takes blade 1's azimuth from EDG01,
    whose first 3 s it shares)."""
    from furl_twin.analysis.hub_moments import yaw_rate_response

    g = read_output(case_files(swrt, "EDG01", "Test15")[0])
    c = read_output(case_files(swrt, "EDC01", "Test16")[0])
    return {"EDG01": yaw_rate_response(spec, g), "EDC01": yaw_rate_response(spec, c, azimuth_from=g)}


def md_rate(resp: dict) -> str:
    rows = ["| case | largest yaw rate (deg/s) | hub yaw moment per yaw rate, OpenFAST / twin (N·m·s/rad) | "
            "side force per yaw rate, OpenFAST / twin (N·s/rad) | OpenFAST's static moment / twin's |",
            "|---|---|---|---|---|"]
    for case, r in resp.items():
        rows.append(f"| {case} | {math.degrees(r.max_rate):.1f} | −{r.openfast_moment:.0f} / −{r.twin_moment:.0f} | "
                    f"{r.openfast_force:+.0f} / {r.twin_force:+.0f} | {r.static_scale:.3f} |")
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
    print("## Twin and FAST v7 against OpenFAST (5-20 s, OpenFAST's 0.008 s grid)\n")
    print(md_table(cases))
    print("\n## Rotor yaw moment at EDG01's initial steady state\n")
    print(md_split(split))
    print("\n## The rotor's yaw damping: hub loads against the yaw rate\n")
    print(md_rate(yaw_rate_responses(swrt, spec)))
    print(f"\nfigures: {', '.join('openfast_' + c.lower() + '.png' for c, _, _ in CASES)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
