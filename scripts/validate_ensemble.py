"""The compare ensemble's targets (docs/compare.md): FF16A's bag given only its hub-point /wind.

1. FF16A (OpenFAST v5 in a TurbSim field, reference/swrt/openfast_v5_fullfield): the ensemble of
   N twins in fields through the bag's hub-point wind against OpenFAST's furl and yaw: coverage_90
   (target 0.85–0.97 each), mean band width against the measured trace's own 5–95 % spread
   (furl ≤ 0.8 ×, yaw ≤ 1.0 ×), and the wall time of the ensemble, field generation included
   (target ≤ 30 s for 50 members).
2. The same band against the twin itself in FF16A's real field (`log:FF16A.bts?from=25`): the
   coverage when the model is exact and only the unmeasured wind differs; then the twin with the
   tail mass MT or the fin area vane_area changed, in the same field: the smallest change whose
   trace lies outside the nominal band for at least half of its furled time (furl > lower stop + 2°).
3. The twin's own uncertainty added, each scored as it was learned (docs/compare.md): `prior`
   (each member's turbine inputs drawn from analysis.model_prior's ranges, scored on the whole
   record); the model-error term (analysis.model_error) learned from the twin in FF16A's real field
   against OpenFAST over the record's first half, scored on the second half only, and the other way
   round; the same term
   learned on another case, SHEAR17 (OpenFAST in a known uniform wind with shear), scored on the
   whole record. Each with its standard error from one record (`coverage_se`), the furl coverage
   furled and on the stop, and the smallest tail-mass and fin-area change the band tells apart.
4. Uniform winds (the shared steady and ramp winds of reference/swrt/openfast_v5_furling, the
   twin's own run as the bag): the band collapses, furl width ≤ 0.5°, with the wind's spread only;
   with `prior` or the learned error term the band keeps the twin's own uncertainty.

Writes docs/figures/ensemble_ff16a.png (the wind's band) and ensemble_ff16a_model_error.png (with the
error term learned on the first half); prints a markdown summary.

    python scripts/validate_ensemble.py [--members 50] [--figures DIR]
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
FIELD = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
STEADY = REPO / "reference" / "swrt" / "openfast_v5_furling"
SWRT = REPO / "config" / "swrt.yaml"
MASS_FACTORS = (0.5, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0)
AREA_FACTORS = (0.5, 0.75, 0.9, 1.1, 1.25, 1.5)


def twin_as_measured(m, spec, wind):
    """The record with its joints replaced by the twin's (of `spec`) in `wind`, from the same start."""
    from furl_twin.analysis.replay import replay

    rp = replay(spec, m, wind=wind)
    s = rp.samples()
    yaw, furl, rot = np.full(m.t.size, np.nan), np.full(m.t.size, np.nan), np.full(m.t.size, np.nan)
    yaw[rp.run.idx], furl[rp.run.idx], rot[rp.run.idx] = s["yaw"], s["furl"], s["rotor_speed"]
    return dataclasses.replace(m, yaw=yaw, furl=furl, rotor_speed=rot)


def outside_furled(ens, furl: np.ndarray, spec) -> tuple[float, float]:
    """(share of the furled samples outside the band, furled share) of a furl trace at the band's samples."""
    from furl_twin.analysis.ensemble import furled_mask

    b = ens.bands["furl"]
    furled = furled_mask(furl, spec)
    if not furled.any():
        return math.nan, 0.0
    out = (furl < b.lo) | (furl > b.hi)
    return float(out[furled].mean()), float(furled.mean())


def coverage_se(inside: np.ndarray, dt: float) -> float:
    """The standard error of a coverage from one record: the inside/outside indicator's variance over
    its effective number of independent samples, T / (2 τ), τ its integral time (the autocorrelation
    summed to its first zero)."""
    x = inside.astype(float) - inside.mean()
    if not x.any():
        return 0.0
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n] / np.dot(x, x)
    first_zero = int(np.argmax(ac <= 0.0)) or n
    tau = dt * float(ac[:first_zero].sum())
    n_eff = max(1.0, n * dt / (2.0 * tau))
    p = float(inside.mean())
    return math.sqrt(p * (1.0 - p) / n_eff)


def scored(ens, spec, sel: np.ndarray) -> dict:
    """coverage_90 and width / spread of furl and yaw over the compared samples `sel`, furl furled and on its stop."""
    from furl_twin.analysis.ensemble import furled_mask

    out = {}
    for q in ("furl", "yaw"):
        b, x = ens.bands[q], ens.measured[q]
        inside = (x >= b.lo) & (x <= b.hi)
        spread = float(np.ptp(np.percentile(np.degrees(x[sel]), [5, 95])))
        width = np.degrees(b.hi - b.lo)
        dt = float(np.median(np.diff(ens.t)))
        out[q] = (float(inside[sel].mean()), float(width[sel].mean()), float(width[sel].mean()) / spread,
                  coverage_se(inside[sel], dt))
        if q == "furl":
            f = furled_mask(x, spec)
            out["furled"] = (float(inside[sel & f].mean()), float(width[sel & f].mean()))
            out["on_stop"] = (float(inside[sel & ~f].mean()), float(width[sel & ~f].mean()))
    return out


def tells_apart(ens, spec, m, field, idx) -> dict[str, str]:
    """The smallest MT and vane_area change whose trace in the real field is outside `ens`'s band for
    at least half of its furled time, and the table of every change tried."""
    rows, found = [], {}
    for name, factors in (("MT", MASS_FACTORS), ("vane_area", AREA_FACTORS)):
        for f in factors:
            tr = twin_as_measured(m, spec.with_values(**{name: float(spec.values[name]) * f}), field)
            frac, share = outside_furled(ens, tr.furl[idx], spec)
            rows.append(f"| {name} × {f:g} | {100 * share:.0f} % | {100 * frac:.0f} % |")
            if frac >= 0.5:
                found.setdefault(name, []).append(f)
    best = {}
    for name in ("MT", "vane_area"):
        got = sorted(found.get(name, []), key=lambda f: abs(math.log(f)))
        best[name] = f"× {got[0]:g}" if got else "none of those tried"
    return {"rows": rows, **best}


def uniform_case(name: str, wind: str, duration: float, members: int, error) -> dict:
    """The twin's own run in a uniform wind as the bag, and the ensemble's furl band over it."""
    from furl_twin.analysis.ensemble import ensemble
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.io.config import load_config

    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / f"{name}.mcap"
        subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(SWRT), "--wind", wind,
                        "--duration", f"{duration:g}", "--rate", "20", "--out", str(bag)], check=True,
                       stdout=subprocess.DEVNULL)
        m = MeasuredTrace.from_bag(bag)
    out = {"case": name}
    for mode in ("none", "prior", "error"):
        e = ensemble(m, load_config(SWRT), members, model_uncertainty="none" if mode == "error" else mode,
                     model_error=error if mode == "error" else None)
        out[mode] = {"furl_width_deg": e.summary["furl"]["mean_band_width_deg"],
                     "furl_width_max_deg": float(np.degrees((e.bands["furl"].hi - e.bands["furl"].lo).max())),
                     "yaw_width_deg": e.summary["yaw"]["mean_band_width_deg"]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=50)
    ap.add_argument("--figures", default=str(REPO / "docs" / "figures"))
    args = ap.parse_args(argv)
    from furl_twin.analysis.compare import compare
    from furl_twin.analysis.ensemble import ensemble
    from furl_twin.analysis.plots import plot_ensemble
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec

    spec = load_config(SWRT)
    m = MeasuredTrace.from_bag(FIELD / "SWRT_FF16A.mcap")
    ensemble(m, spec, 2)  # the kernels and tables loaded: the timing below is the ensemble's own
    t0 = time.perf_counter()
    ens = ensemble(m, spec, args.members)
    wall = time.perf_counter() - t0
    s = ens.summary
    print(f"## FF16A, hub-point /wind only, {args.members} members ({s['field']['source']} spectra)\n")
    print("| quantity | coverage_90 | mean band width | measured 5–95 % spread | width / spread | target |")
    print("|---|---|---|---|---|---|")
    for q, u, target in (("furl", "deg", "coverage 0.85–0.97, width ≤ 0.8 × spread"),
                         ("yaw", "deg", "coverage 0.85–0.97, width ≤ 1.0 × spread"), ("rotor_speed", "rpm", "—")):
        r = s[q]
        print(f"| {q} | {r['coverage_90']:.3f} | {r['mean_band_width_' + u]:.2f} {u} | {r['measured_spread_' + u]:.2f} {u} | "
              f"{r['width_to_spread']:.2f} | {target} |")
    print(f"\nFurl coverage_90 while furled (furl > lower stop + 2°, {100 * s['furl']['furled_share']:.0f} % of the time): "
          f"{s['furl']['coverage_90_furled']:.3f}; furl band mean width furled {s['furl']['mean_band_width_furled_deg']:.2f}°, "
          f"on its stop {s['furl']['mean_band_width_on_stop_deg']:.2f}°. Wall time of the ensemble, field generation included: {wall:.1f} s "
          f"(target ≤ 30 s for 50 members of 120 s).")
    c = compare(m, spec)
    c.ensemble = ens
    c.summary["ensemble"] = s
    fig = Path(args.figures) / "ensemble_ff16a.png"
    fig.parent.mkdir(parents=True, exist_ok=True)
    plot_ensemble(c, fig)

    field = parse_wind_spec(f"log:{FIELD / 'FF16A.bts'}?from=25")
    own = twin_as_measured(m, spec, field)
    idx = np.concatenate([sg.idx for sg in c.segments])
    b = ens.bands
    print("\n## The same band against the twin in FF16A's real field\n")
    for q in ("furl", "yaw"):
        x = own.furl[idx] if q == "furl" else np.unwrap(own.yaw)[idx]
        inside = (x >= b[q].lo) & (x <= b[q].hi)
        print(f"- {q}: coverage_90 {float(inside.mean()):.3f} ± {coverage_se(inside, float(np.median(np.diff(ens.t)))):.3f}")
    frac0, share0 = outside_furled(ens, own.furl[idx], spec)
    print(f"- nominal twin: {100 * frac0:.0f} % of its furled time ({100 * share0:.0f} % of the record) outside the band\n")
    apart = tells_apart(ens, spec, m, field, idx)
    print("| change | furled share | furled time outside the band |")
    print("|---|---|---|")
    print("\n".join(apart["rows"]))
    for name in ("MT", "vane_area"):
        print(f"\nSmallest {name} change that leaves the trace outside the band for ≥ half its furled time: {apart[name]}")

    from furl_twin.analysis.model_error import learn

    t_ens = ens.t
    half = float(m.t[0] + 0.5 * (m.t[-1] - m.t[0]))
    err_half = learn(m, spec, field, until_s=half, label="FF16A's first half, the twin in its real field")
    err_late = learn(m, spec, field, from_s=half, label="FF16A's second half, the twin in its real field")
    shear = MeasuredTrace.from_bag(FIELD / "SWRT_SHEAR17.mcap")
    err_shear = learn(shear, spec, parse_wind_spec(f"log:{FIELD / 'SHEAR17.wnd'}?from=25"), label="SHEAR17")
    cases = [("wind only (`none`)", ens, np.ones(t_ens.size, bool), "whole record"),
             ("`prior`", ensemble(m, spec, args.members, model_uncertainty="prior"), np.ones(t_ens.size, bool),
              "whole record"),
             ("error learned on FF16A's first half", ensemble(m, spec, args.members, model_error=err_half),
              t_ens >= half, "second half"),
             ("error learned on FF16A's second half", ensemble(m, spec, args.members, model_error=err_late),
              t_ens < half, "first half"),
             ("error learned on SHEAR17", ensemble(m, spec, args.members, model_error=err_shear),
              np.ones(t_ens.size, bool), "whole record")]
    print("\n## The twin's own uncertainty\n")
    for label, err in (("FF16A first half", err_half), ("FF16A second half", err_late), ("SHEAR17", err_shear)):
        print(f"- error learned on {label}: furl RMS furled {err.furl_furled_rms_deg:.2f}°, on the stop "
              f"{err.furl_on_stop_rms_deg:.2f}°, yaw {err.yaw_rms_deg:.2f}°; correlation times furl {err.furl_tau_s:.2f} s, "
              f"yaw {err.yaw_tau_s:.2f} s")
    print("\n| band | scored on | furl coverage_90 | furl width (/ spread) | furled: coverage, width | on stop: coverage, width "
          "| yaw coverage_90 | yaw width (/ spread) | smallest MT, vane_area change told apart |")
    print("|---|---|---|---|---|---|---|---|---|")
    c.ensemble = cases[2][1]
    c.summary["ensemble"] = c.ensemble.summary
    fig_err = Path(args.figures) / "ensemble_ff16a_model_error.png"
    plot_ensemble(c, fig_err)
    for label, e, sel, where in cases:
        r = scored(e, spec, sel)
        ap = apart if e is ens else tells_apart(e, spec, m, field, idx)
        print(f"| {label} | {where} | {r['furl'][0]:.3f} ± {r['furl'][3]:.3f} | {r['furl'][1]:.2f}° ({r['furl'][2]:.2f}) | "
              f"{r['furled'][0]:.3f}, {r['furled'][1]:.2f}° | {r['on_stop'][0]:.3f}, {r['on_stop'][1]:.2f}° | "
              f"{r['yaw'][0]:.3f} ± {r['yaw'][3]:.3f} | {r['yaw'][1]:.2f}° ({r['yaw'][2]:.2f}) | {ap['MT']}, {ap['vane_area']} |")

    print("\n## Uniform winds\n")
    print("| case | inputs | furl band mean width | widest | yaw band mean width |")
    print("|---|---|---|---|---|")
    for name, wind, dur in (("Steady16", f"log:{STEADY / 'Steady_16mps.wnd'}", 120.0),
                            ("Ramp 6-26-6", f"log:{STEADY / 'Ramp_6_26_6_800s.wnd'}", 800.0)):
        r = uniform_case(name.split()[0], wind, dur, 10, err_half)
        for mode in ("none", "prior", "error"):
            u = r[mode]
            print(f"| {name} | {mode} | {u['furl_width_deg']:.3f}° | {u['furl_width_max_deg']:.3f}° | {u['yaw_width_deg']:.3f}° |")
    print(f"\nwrote {fig}, {fig_err}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
