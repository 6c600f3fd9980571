"""The SWRT twin against OpenFAST v5 in winds that vary across the rotor: what the rotor sees.

SHEAR17 (reference/swrt/openfast_v5_fullfield): 17 m/s with a vertical power-law shear 0.2 and a
horizontal linear shear stepping 0, +0.3, 0, −0.3, 0. The wind is the `.wnd` file's, as InflowWind
makes it (WindType 2, RefHt 34.6189 m, RefLength 5.8 m from SHEAR17_InflowWind.dat):

    V_h(x, y, z) = V (z/RefHt)^VShr + V HShr (y cos Δ + x sin Δ)/RefLength
                   + V VLinShr (z − RefHt)/RefLength + VGust,   velocity (V_h cos Δ, −V_h sin Δ, VZ),

given to the twin as its linear field about the hub point (`InflowWindUniform.linear_field`: the
velocity there and its analytic gradient), so that the rotor takes the shear across its disk and the
tail fin the wind at its own point. The twin starts in OpenFAST's initial state (config/swrt.yaml:
rotor 188 rpm, yaw 0, furl 0) and runs the 150 s; each shear level's settled part is averaged as in
the folder's README. Prints a markdown table; writes docs/figures/fullfield_shear17.png (yaw and
furl traces, twin against OpenFAST, with the twin in the hub point's wind alone beside them). FF16A
(the TurbSim field) and HUB16A are scored the same way, through `log:`, where the wind specs read
their files as fields (docs/figures/fullfield_ff16a.png); otherwise the script says why not.

    python scripts/validate_fullfield.py [--config config/swrt.yaml] [--figures DIR]
"""
from __future__ import annotations

import argparse
import gzip
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
REF_HEIGHT = 34.6189  # m, RefHt_Uni of SHEAR17_InflowWind.dat
REF_LENGTH = 5.8  # m, RefLength of the same file
#: SHEAR17's shear levels and the settled windows the README averages (s)
LEVELS = ((0.0, 25.0, 30.0), (0.3, 50.0, 60.0), (0.0, 70.0, 75.0), (-0.3, 95.0, 105.0), (0.0, 140.0, 150.0))
RPM = 30.0 / math.pi


def read_wnd(path: Path) -> np.ndarray:
    """The columns of an InflowWind uniform wind file (rows, 8): time, speed, direction (deg),
    vertical speed, horizontal linear shear, vertical power-law shear, vertical linear shear, gust."""
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("!")]
    data = np.array([[float(x) for x in r[:8]] for r in rows])
    if data.ndim != 2 or data.shape[1] != 8:
        raise ValueError(f"{path}: expected 8 columns of numbers")
    return data


def inflow_wind_source(path: Path, ref_height: float = REF_HEIGHT, ref_length: float = REF_LENGTH):
    """A WindSource of an InflowWind uniform wind file, columns interpolated linearly in time (as
    InflowWind with VelInterpCubic False), its linear field the analytic one of InflowWind's law."""
    from furl_twin.wind.base import FIELD_CHANNELS, WindSource

    cols = read_wnd(path)

    class InflowWindUniform(WindSource):
        spatial = True
        duration = float(cols[-1, 0])

        def _columns(self, t):
            t = np.atleast_1d(np.asarray(t, dtype=float))
            return [np.interp(t, cols[:, 0], cols[:, k]) for k in range(1, 8)], t.shape

        def _velocity3(self, t):
            (v, d, vz, hs, ps, vl, gust), shape = self._columns(t)
            delta = np.radians(d)
            vh = v + gust  # at the hub point: (z/RefHt)^VShr = 1, no linear part
            return np.stack([vh * np.cos(delta), -vh * np.sin(delta), vz], axis=-1).reshape(np.shape(t) + (3,))

        def _velocity(self, t):
            return self._velocity3(t)[..., :2]

        def velocity_at(self, t, points):
            (v, d, vz, hs, ps, vl, gust), _ = self._columns(np.asarray(t, dtype=float) + self.time_offset_s)
            p = np.broadcast_to(np.asarray(points, dtype=float), (v.size,) + np.shape(points)[-2:])
            x, y, z = p[..., 0], p[..., 1], p[..., 2]
            cd, sd = np.cos(np.radians(d))[:, None], np.sin(np.radians(d))[:, None]
            vv, hh, pp, ll = v[:, None], hs[:, None], ps[:, None], vl[:, None]
            vh = (vv * (z / ref_height) ** pp + vv * (hh * (y * cd + x * sd) + ll * (z - ref_height)) / ref_length
                  + gust[:, None])
            return np.stack([vh * cd, -vh * sd, np.broadcast_to(vz[:, None], vh.shape)], axis=-1)

        def linear_field(self, t, centre=(0.0, 0.0, ref_height), radius=1.0):
            (v, d, vz, hs, ps, vl, gust), _ = self._columns(np.asarray(t, dtype=float) + self.time_offset_s)
            x, y, z = (float(c) for c in centre)
            delta = np.radians(d)
            cd, sd = np.cos(delta), np.sin(delta)
            vh = v * (z / ref_height) ** ps + v * (hs * (y * cd + x * sd) + vl * (z - ref_height)) / ref_length + gust
            grad = (v * hs * sd / ref_length, v * hs * cd / ref_length,
                    v * ps / ref_height * (z / ref_height) ** (ps - 1.0) + v * vl / ref_length)
            out = np.zeros((v.size, FIELD_CHANNELS))
            out[:, 0], out[:, 1], out[:, 2] = vh * cd, -vh * sd, vz
            for j, gj in enumerate(grad):  # ∂(u, v, w)/∂x_j = ∂V_h/∂x_j (cos Δ, −sin Δ, 0)
                out[:, 3 + 3 * j], out[:, 4 + 3 * j] = gj * cd, -gj * sd
            return out

        def _describe(self):
            return f"InflowWind uniform wind {path.name} with its shears"

    return InflowWindUniform()


def openfast(case: str) -> dict[str, np.ndarray]:
    """OpenFAST's trace of `case` (SWRT_<case>.out.gz): time, yaw, furl (deg), rotor speed (rpm)."""
    from furl_twin.io.openfast import read_output

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / f"SWRT_{case}.out"
        with gzip.open(DATA / f"SWRT_{case}.out.gz", "rb") as src, p.open("wb") as dst:
            shutil.copyfileobj(src, dst)
        out = read_output(p)
    c = out.channels
    return {"t": out.t, "yaw": c["NacYawP"], "furl": c["TailFurlP"], "rpm": c["RotSpeed"]}


def twin_run(spec, wind, duration: float = 150.0, rate: float = 100.0) -> dict[str, np.ndarray]:
    """The twin through `wind` from the config's initial state (as `furl-twin run`)."""
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    r = run(Twin(spec), wind, duration, rate_hz=rate)
    o = r.out
    return {"t": o.t, "yaw": np.degrees(o.yaw[:, 0]), "furl": np.degrees(o.furl[:, 0]),
            "rpm": o.rotor_speed[:, 0] * RPM, "wall": r.wall_time_s}


def level_means(trace: dict[str, np.ndarray]) -> list[dict[str, float]]:
    """Mean yaw, furl (deg) and rotor speed (rpm) over each SHEAR17 level's settled window."""
    out = []
    for shear, a, b in LEVELS:
        sel = (trace["t"] >= a) & (trace["t"] <= b)
        out.append({"shear": shear, "window": (a, b), **{k: float(trace[k][sel].mean()) for k in ("yaw", "furl", "rpm")}})
    return out


def score(spec) -> dict:
    """SHEAR17: OpenFAST's, the twin's in the sheared field and the twin's in the hub point's wind alone."""
    from furl_twin.wind.simple import Tabulated

    src = inflow_wind_source(DATA / "SHEAR17.wnd")
    t = np.arange(0.0, 150.0 + 1e-9, 0.01)
    hub = src.velocity3(t)
    ref = openfast("SHEAR17")
    tw = twin_run(spec, src)
    point = twin_run(spec, Tabulated(t, hub[:, 0], hub[:, 1], hub[:, 2], label="SHEAR17 hub point"))
    return {"openfast": ref, "twin": tw, "hub_point": point,
            "means": {k: level_means(v) for k, v in (("openfast", ref), ("twin", tw), ("hub_point", point))}}


def moments_at_openfast(spec, means: list[dict[str, float]]) -> list[dict[str, float]]:
    """The twin's yaw moments (N·m) at OpenFAST's mean state of each SHEAR17 level (its yaw, furl and
    rotor speed, the level's field): in equilibrium the rotor's must cancel the fin's, so −fin is
    what OpenFAST's rotor makes there; beside it the twin's rotor in the field and in the hub point's
    wind alone, whose difference is the shear's own moment."""
    from furl_twin.sim.twin import OUT_NAMES, Twin

    src = inflow_wind_source(DATA / "SHEAR17.wnd")
    hub = (0.0, 0.0, float(spec.values["hub_height"]))
    tw = Twin(spec)
    out = []
    for m in means:
        a, b = m["window"]
        field = src.linear_field(np.array([0.5 * (a + b)]), hub, float(spec.values["R"]))
        x = np.array([[math.radians(m["yaw"]), math.radians(m["furl"]), 0.0, 0.0, m["rpm"] / RPM, 0.0]])
        f = dict(zip(OUT_NAMES[6:], tw.derivatives(x, field)[1][0]))
        u = dict(zip(OUT_NAMES[6:], tw.derivatives(x, field[:, :3])[1][0]))
        out.append({"shear": m["shear"], "fin": float(f["yaw_moment_vane"]), "rotor_needed": -float(f["yaw_moment_vane"]),
                    "rotor": float(f["yaw_moment_rotor"]), "rotor_hub_point": float(u["yaw_moment_rotor"]),
                    "fin_hub_point": float(u["yaw_moment_vane"])})
    return out


def md_moments(rows: list[dict[str, float]]) -> str:
    lines = ["| horizontal shear | fin in the field | rotor needed | twin's rotor in the field | in the hub point's wind | "
             "the shear's part | fin in the hub point's wind |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['shear']:+.1f} | {r['fin']:+.0f} | {r['rotor_needed']:+.0f} | {r['rotor']:+.0f} | "
                     f"{r['rotor_hub_point']:+.0f} | {r['rotor'] - r['rotor_hub_point']:+.0f} | {r['fin_hub_point']:+.0f} |")
    return "\n".join(lines)


def yaw_swing(means: list[dict[str, float]]) -> float:
    """Mean yaw at +0.3 less at −0.3 (deg)."""
    by = {m["shear"]: m["yaw"] for m in means if m["shear"] != 0.0}
    return by[0.3] - by[-0.3]


def trace_fit(ref: dict[str, np.ndarray], tw: dict[str, np.ndarray], t0: float = 25.0) -> dict[str, float]:
    """RMSE (deg) and correlation of the twin's yaw and furl against OpenFAST's after t0 (the bags'
    span), OpenFAST's trace taken at the twin's samples."""
    sel = tw["t"] >= t0
    out = {}
    for k in ("yaw", "furl"):
        a, b = tw[k][sel], np.interp(tw["t"][sel], ref["t"], ref[k])
        out[f"{k}_rmse"] = float(np.sqrt(np.mean((a - b) ** 2)))
        out[f"{k}_corr"] = float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 1e-9 else 0.0
    return out


def md_table(res: dict) -> str:
    of, tw, hp = (res["means"][k] for k in ("openfast", "twin", "hub_point"))
    lines = ["| horizontal shear | window (s) | yaw OpenFAST | yaw twin | Δ | furl OpenFAST | furl twin | Δ | "
             "rotor OpenFAST (rpm) | rotor twin | twin, hub point only: yaw, furl |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for o, w, h in zip(of, tw, hp):
        a, b = o["window"]
        lines.append(f"| {o['shear']:+.1f} | {a:g}–{b:g} | {o['yaw']:.2f} | {w['yaw']:.2f} | {w['yaw'] - o['yaw']:+.2f} | "
                     f"{o['furl']:.2f} | {w['furl']:.2f} | {w['furl'] - o['furl']:+.2f} | {o['rpm']:.1f} | "
                     f"{w['rpm']:.1f} | {h['yaw']:.2f}, {h['furl']:.2f} |")
    so, sw, sh = yaw_swing(of), yaw_swing(tw), yaw_swing(hp)
    lines.append("")
    lines.append(f"Yaw change from +0.3 to −0.3: OpenFAST {-so:.2f}°, twin {-sw:.2f}° ({(sw / so - 1.0) * 100:+.1f} %), "
                 f"twin in the hub point's wind {-sh:.2f}°.")
    for name, key in (("sheared field", "twin"), ("hub point only", "hub_point")):
        f = trace_fit(res["openfast"], res[key])
        lines.append(f"Twin ({name}) against OpenFAST, t ≥ 25 s: yaw RMSE {f['yaw_rmse']:.2f}° (correlation "
                     f"{f['yaw_corr']:.2f}), furl RMSE {f['furl_rmse']:.2f}° ({f['furl_corr']:.2f}).")
    return "\n".join(lines)


def plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, key, label in zip(axes, ("yaw", "furl"), ("yaw (deg)", "furl (deg)")):
        ax.plot(res["openfast"]["t"], res["openfast"][key], color="k", lw=1.2, label="OpenFAST v5")
        ax.plot(res["twin"]["t"], res["twin"][key], color="C0", lw=1.0, label="twin, sheared field")
        ax.plot(res["hub_point"]["t"], res["hub_point"][key], color="C1", lw=0.8, ls="--", label="twin, hub point only")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        for shear, a, b in LEVELS:
            ax.axvspan(a, b, color="0.9", zorder=0)
    axes[0].set_title("SWRT, SHEAR17: 17 m/s, vertical shear 0.2, horizontal shear 0 / +0.3 / 0 / −0.3 / 0")
    axes[0].legend(loc="lower left", fontsize=8)
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: the full-field cases, scored when the wind specs read their files as fields that vary in space
FIELD_CASES = (("FF16A", "FF16A.bts"), ("HUB16A", "HUB16A.wnd"))


def field_cases(spec) -> dict[str, dict]:
    """FF16A (the TurbSim field) and HUB16A (its hub point with the mean shear) through `log:` from
    t = 0, against OpenFAST over t ≥ 25 s; a case whose file `log:` does not read as a field that
    varies in space is left out with the reason."""
    from furl_twin.errors import FurlTwinError
    from furl_twin.wind.spec import parse_wind_spec

    out = {}
    for case, name in FIELD_CASES:
        try:
            src = parse_wind_spec(f"log:{DATA / name}")
        except FurlTwinError as e:
            out[case] = {"skipped": str(e)}
            continue
        if not getattr(src, "spatial", False):
            out[case] = {"skipped": f"log:{name} reads as a wind at one point"}
            continue
        ref, tw = openfast(case), twin_run(spec, src)
        out[case] = {"openfast": ref, "twin": tw, "fit": trace_fit(ref, tw)}
    return out


def plot_fields(cases: dict[str, dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [c for c in cases if "fit" in cases[c]]
    if not done:
        return
    fig, axes = plt.subplots(2, len(done), figsize=(6 * len(done), 6), sharex=True, squeeze=False)
    for col, case in enumerate(done):
        for row, key in enumerate(("yaw", "furl")):
            ax = axes[row, col]
            ax.plot(cases[case]["openfast"]["t"], cases[case]["openfast"][key], color="k", lw=1.0, label="OpenFAST v5")
            ax.plot(cases[case]["twin"]["t"], cases[case]["twin"][key], color="C0", lw=0.9, label="twin")
            ax.set_ylabel(f"{key} (deg)")
            ax.grid(alpha=0.3)
        axes[0, col].set_title(case)
        axes[1, col].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(REPO / "config" / "swrt.yaml"))
    ap.add_argument("--figures", default=str(REPO / "docs" / "figures"))
    args = ap.parse_args(argv)
    from furl_twin.io.config import load_config

    spec = load_config(args.config)
    res = score(spec)
    print(md_table(res))
    print()
    print("Yaw moments (N·m) at OpenFAST's mean state of each level:")
    print()
    print(md_moments(moments_at_openfast(spec, res["means"]["openfast"])))
    cases = field_cases(spec)
    print()
    for case, r in cases.items():
        if "fit" in r:
            f = r["fit"]
            print(f"{case}: twin against OpenFAST, t ≥ 25 s: furl RMSE {f['furl_rmse']:.2f}° (correlation "
                  f"{f['furl_corr']:.2f}), yaw RMSE {f['yaw_rmse']:.2f}° ({f['yaw_corr']:.2f})")
        else:
            print(f"{case}: not scored ({r['skipped']})")
    plot_fields(cases, Path(args.figures) / "fullfield_ff16a.png")
    plot(res, Path(args.figures) / "fullfield_shear17.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
