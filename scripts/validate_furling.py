"""The SWRT twin against OpenFAST v5 in winds that furl it: steady 8-24 m/s and the 6 -> 26 -> 6 m/s ramp.

Replays the wind files of reference/swrt/openfast_v5_furling through `log:` exactly as a user would
(`furl-twin run --config ... --wind log:Steady_20mps.wnd`), from OpenFAST's initial state (rotor
188 rpm, yaw 0, furl 0), and compares with OpenFAST's traces: steady means over 90-120 s, and the
wind speeds at which furl first / last crosses 5, 10 and 20 deg on the ramp (after 20 s). Each
config given is scored; by default config/swrt.yaml (skewed_bem, flapping blades, AeroDyn's element
loads, no fitted gain: `--no-fit`) and the same deck imported with rigid blades (`--blade-flap rigid`,
gains fitted to EDG01's hub loads), with flapping blades and the gains fitted (the import's default
when the deck has its .outb), and with `--rotor-aero cos2` (the paper's law, a_shift). Prints markdown tables; writes
docs/figures/openfast_furling.png.

    python scripts/validate_furling.py [--config A.yaml --config B.yaml] [--figures DIR]
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "reference" / "swrt" / "openfast_v5_furling"
DECK = REPO / "reference" / "swrt" / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"
SPEEDS = (8, 12, 16, 20, 24)
THRESHOLDS = (5.0, 10.0, 20.0)
RPM = 30.0 / math.pi


def read_tsv(path: Path) -> dict[str, np.ndarray]:
    """An OpenFAST v5 trace of this folder: {column: array} (Time, Wind1VelX, TailFurl, NacYaw, RotThrust, RotSpeed)."""
    data = np.genfromtxt(path, delimiter="\t", names=True)
    return {name: np.asarray(data[name], dtype=float) for name in data.dtype.names}


def openfast_steady(v: int) -> dict[str, float]:
    d = read_tsv(DATA / f"SWRT_Steady{v:02d}.tsv")
    sel = (d["Time"] >= 90.0) & (d["Time"] <= 120.0)
    return {"yaw": float(d["NacYaw"][sel].mean()), "furl": float(d["TailFurl"][sel].mean()),
            "rpm": float(d["RotSpeed"][sel].mean())}


def twin_run(spec, wind_file: Path, duration: float, rate: float) -> dict[str, np.ndarray]:
    """The twin through `log:wind_file` from OpenFAST's initial state (as `furl-twin run`)."""
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    twin = Twin(spec)
    out = run(twin, parse_wind_spec(f"log:{wind_file}"), duration, rate_hz=rate).out
    return {"t": out.t, "v": out.wind_speed[:, 0], "yaw": np.degrees(out.yaw[:, 0]),
            "furl": np.degrees(out.furl[:, 0]), "rpm": out.rotor_speed[:, 0] * RPM}


def twin_steady(spec, v: int) -> dict[str, float]:
    r = twin_run(spec, DATA / f"Steady_{v:02d}mps.wnd", 120.0, 50.0)
    sel = r["t"] >= 90.0
    return {"yaw": float(r["yaw"][sel].mean()), "furl": float(r["furl"][sel].mean()), "rpm": float(r["rpm"][sel].mean())}


def crossings(t: np.ndarray, v: np.ndarray, furl: np.ndarray, t_turn: float = 400.0,
              thresholds=THRESHOLDS) -> dict[float, tuple[float, float]]:
    """Wind speed where furl first exceeds each threshold on the way up and last exceeds it on the
    way down (after 20 s of start-up); NaN where it never does."""
    out = {}
    for th in thresholds:
        above = (furl > th) & (t > 20.0)
        up = np.flatnonzero(above & (t <= t_turn))
        down = np.flatnonzero(above & (t > t_turn))
        out[th] = (float(v[up[0]]) if up.size else math.nan, float(v[down[-1]]) if down.size else math.nan)
    return out


def openfast_ramp() -> dict[str, np.ndarray]:
    d = read_tsv(DATA / "SWRT_Ramp.tsv")
    return {"t": d["Time"], "v": d["Wind1VelX"], "yaw": d["NacYaw"], "furl": d["TailFurl"], "rpm": d["RotSpeed"]}


def twin_ramp(spec) -> dict[str, np.ndarray]:
    return twin_run(spec, DATA / "Ramp_6_26_6_800s.wnd", 800.0, 10.0)


def score(spec) -> dict:
    """Steady and ramp results of one config beside OpenFAST's."""
    steady = {v: (openfast_steady(v), twin_steady(spec, v)) for v in SPEEDS}
    of_r, tw_r = openfast_ramp(), twin_ramp(spec)
    return {"steady": steady, "ramp": (of_r, tw_r), "moments": moments_at_openfast(spec),
            "cross": (crossings(of_r["t"], of_r["v"], of_r["furl"]), crossings(tw_r["t"], tw_r["v"], tw_r["furl"]))}


def moments_at_openfast(spec) -> dict[int, dict[str, float]]:
    """The twin's yaw moments (N·m) at each OpenFAST steady state (its yaw, furl, rotor speed, wind):
    in equilibrium the rotor's must cancel the fin's, so −fin is what OpenFAST's rotor makes there."""
    from furl_twin.sim.twin import OUT_NAMES, Twin

    tw = Twin(spec)
    out = {}
    for v in SPEEDS:
        of = openfast_steady(v)
        x = np.array([[math.radians(of["yaw"]), math.radians(of["furl"]), 0.0, 0.0, of["rpm"] / RPM, 0.0]])
        _, aux = tw.derivatives(x, np.array([[float(v), 0.0, 0.0]]))
        a = dict(zip(OUT_NAMES[6:], aux[0]))
        out[v] = {"fin": float(a["yaw_moment_vane"]), "rotor": float(a["yaw_moment_rotor"]),
                  "rotor_needed": -float(a["yaw_moment_vane"]), "thrust": float(a["thrust"]),
                  "torque": float(a["rotor_torque"]), "generator": float(a["generator_torque"])}
    return out


def md_moments(results: dict[str, dict]) -> str:
    names = list(results)
    first = results[names[0]]["moments"]
    lines = ["| wind (m/s) | fin at OpenFAST's state | rotor needed | " + " | ".join(f"{n}: rotor / aero torque" for n in names) + " |",
             "|" + "---|" * (3 + len(names))]
    for v in SPEEDS:
        cells = [f"{first[v]['fin']:+.0f}", f"{first[v]['rotor_needed']:+.0f}"]
        cells += [f"{results[n]['moments'][v]['rotor']:+.0f} / {results[n]['moments'][v]['torque']:+.0f}" for n in names]
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def md_steady(results: dict[str, dict]) -> str:
    names = list(results)
    head = "| wind (m/s) | OpenFAST yaw / furl / rpm | " + " | ".join(f"{n}: yaw / furl / rpm" for n in names) + " |"
    lines = [head, "|" + "---|" * (2 + len(names))]
    for v in SPEEDS:
        of = results[names[0]]["steady"][v][0]
        cells = [f"{of['yaw']:.1f} / {of['furl']:.1f} / {of['rpm']:.0f}"]
        for n in names:
            tw = results[n]["steady"][v][1]
            cells.append(f"{tw['yaw']:.1f} / {tw['furl']:.1f} / {tw['rpm']:.0f} "
                         f"(Δ {tw['yaw'] - of['yaw']:+.1f} / {tw['furl'] - of['furl']:+.1f} / {100 * (tw['rpm'] / of['rpm'] - 1):+.0f} %)")
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def md_ramp(results: dict[str, dict]) -> str:
    names = list(results)
    lines = ["| furl above (deg) | OpenFAST up / down (m/s) | " + " | ".join(f"{n}: up / down" for n in names) + " |",
             "|" + "---|" * (2 + len(names))]
    of = results[names[0]]["cross"][0]
    for th in THRESHOLDS:
        cells = [f"{of[th][0]:.2f} / {of[th][1]:.2f}"] + [
            f"{results[n]['cross'][1][th][0]:.2f} / {results[n]['cross'][1][th][1]:.2f}" for n in names]
        lines.append(f"| {th:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(results: dict[str, dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 3, figsize=(14, 7.5))
    names = list(results)
    v = np.array(SPEEDS, dtype=float)
    for k, (key, label) in enumerate((("yaw", "yaw (deg)"), ("furl", "furl (deg)"), ("rpm", "rotor speed (rpm)"))):
        a = ax[0, k]
        a.plot(v, [results[names[0]]["steady"][s][0][key] for s in SPEEDS], "ko-", label="OpenFAST v5")
        for n in names:
            a.plot(v, [results[n]["steady"][s][1][key] for s in SPEEDS], "s--", label=f"twin, {n}")
        a.set_xlabel("steady wind (m/s)")
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        b = ax[1, k]
        of_r = results[names[0]]["ramp"][0]
        b.plot(of_r["v"], of_r[key], "k-", lw=1, label="OpenFAST v5")
        for n in names:
            tw = results[n]["ramp"][1]
            b.plot(tw["v"], tw[key], lw=1, label=f"twin, {n}")
        b.set_xlabel("ramp wind 6 -> 26 -> 6 m/s")
        b.set_ylabel(label)
        b.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    ax[1, 0].legend(fontsize=8)
    fig.suptitle("NREL SWRT in steady and ramped winds: twin vs OpenFAST v5")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def other_imports(folder: Path) -> list[Path]:
    """config/swrt.yaml's deck imported into `folder` three other ways: rigid blades and flapping
    blades with the gains fitted to EDG01's hub loads, and the cos2 law."""
    from furl_twin.analysis.hub_moments import import_fitted
    from furl_twin.io.openfast import own_output
    from furl_twin.io.openfast_import import import_openfast

    rigid, fitted, cos2 = folder / "swrt_rigid_blades.yaml", folder / "swrt_flap_fitted.yaml", folder / "swrt_cos2.yaml"
    import_fitted(DECK, rigid, [own_output(DECK)], blade_flap="rigid")
    import_fitted(DECK, fitted, [own_output(DECK)], blade_flap="spring_hinge")
    import_openfast(DECK, cos2, rotor_aero="cos2")
    return [rigid, fitted, cos2]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", action="append", help="config to score (repeatable; default: config/swrt.yaml and three other imports of its deck)")
    ap.add_argument("--figures", default=str(REPO / "docs" / "figures"))
    args = ap.parse_args(argv)
    sys.path.insert(0, str(REPO))
    from furl_twin.io.config import load_config

    with tempfile.TemporaryDirectory() as tmp:
        configs = args.config or [str(REPO / "config" / "swrt.yaml")] + [str(p) for p in other_imports(Path(tmp))]
        results = {}
        for c in configs:
            spec = load_config(c)
            results[Path(c).stem] = score(spec)
    figs = Path(args.figures)
    figs.mkdir(parents=True, exist_ok=True)
    plot(results, figs / "openfast_furling.png")
    print("## Steady winds: mean of 90-120 s (deg, deg, rpm)\n")
    print(md_steady(results))
    print("\n## Ramp 6 -> 26 -> 6 m/s: wind speed where furl crosses each threshold\n")
    print(md_ramp(results))
    print("\n## Yaw moments (N·m) at OpenFAST's steady states: what its rotor must make, what the twin's makes\n")
    print(md_moments(results))
    print(f"\nfigure: {figs / 'openfast_furling.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
