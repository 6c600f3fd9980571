"""What the ensemble's fields give the twin against FF16A's own TurbSim field (docs/compare.md, Ensembles).

Along FF16A's measured yaw and furl (the bag's, every 0.05 s), the quantities sim/fin_wind.py reads
from a field: over the rotor's true, yawed disk the plane fitted to the wind (the disk-average
axial, lateral ê₁ and vertical ê₂ wind, the axial wind's gradients across the disk) and at the tail
fin's point its wind; the same in the box frame (u, v, w). Each from (a) FF16A's real field
(`log:FF16A.bts?from=25`), (b) N constrained members through the bag's hub-point /wind (the
ensemble's own generator and statistics) and (c) N unconstrained members of the same spectra (the
hub node drawn too). Printed: σ over the record of each; given the hub series, the real field's
RMS distance from the members' mean against the members' own spread about it (ratio 1 when the
members are as varied as the real field is, above 1 when they are too alike), over all
frequencies and in four bands.

    python scripts/ensemble_field_stats.py [--members 40] [--points 11] [--scales fitted|autocorrelation]

`--scales autocorrelation --points 9`: the length scales from the series' autocorrelation up to its
first zero (held within ¼–4 × IEC's), on a 9-node grid, for comparison.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
FIELD = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
BANDS_HZ = ((0.0, 0.05), (0.05, 0.2), (0.2, 1.0), (1.0, math.inf))


def quantities(field, t, pts, fin, aw, e1, e2, pinv, radius) -> dict[str, np.ndarray]:
    """The fitted disk plane and the fin's wind of `field` at times t, points pts (m, k, 3), fin (m, 3)."""
    vel = field.velocity_at(t, np.concatenate([pts, fin[:, None, :]], axis=1))
    disk, at_fin = vel[:, :-1], vel[:, -1]
    out = {}
    for name, e in (("axial", aw), ("lateral ê₁", e1), ("vertical ê₂", e2)):
        coef = np.einsum("tkc,tc->tk", disk, e) @ pinv.T
        out[f"disk {name}"] = coef[:, 0]
        if name == "axial":
            out["disk axial ∂/∂s₁ (horizontal shear)"] = coef[:, 1] / radius
            out["disk axial ∂/∂s₂ (vertical shear)"] = coef[:, 2] / radius
    for name, e in (("axial", aw), ("lateral ê₁", e1), ("vertical ê₂", e2)):
        out[f"fin {name}"] = np.einsum("tc,tc->t", at_fin, e)
    for c, name in enumerate("uvw"):
        out[f"disk box {name}"] = (disk[:, :, c] @ pinv.T)[:, 0]
        out[f"fin box {name}"] = at_fin[:, c]
    return out


def band(x: np.ndarray, dt: float, lo: float, hi: float) -> np.ndarray:
    f = np.fft.rfftfreq(x.size, dt)
    c = np.fft.rfft(x)
    c[(f < lo) | (f >= hi)] = 0.0
    return np.fft.irfft(c, x.size)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=40)
    ap.add_argument("--points", type=int, default=None, help="grid nodes over the disk's square (default the ensemble's)")
    ap.add_argument("--scales", choices=("fitted", "autocorrelation"), default="fitted")
    args = ap.parse_args(argv)
    from furl_twin.analysis import ensemble as E
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.io.config import load_config
    from furl_twin.model import geometry
    from furl_twin.sim import fin_wind
    from furl_twin.wind.constrained import IEC_LENGTHS, SCALE_BOUNDS, ConstrainedGenerator, PointStatistics
    from furl_twin.wind.gust import turbulence_scale_m
    from furl_twin.wind.spec import parse_wind_spec

    spec = load_config(REPO / "config" / "swrt.yaml")
    v = spec.values
    hub_z, radius = float(v["hub_height"]), float(v["R"])
    m = MeasuredTrace.from_bag(FIELD / "SWRT_FF16A.mcap")
    dt = E.FIELD_DT_S
    t0, vel = E.hub_series(m, dt)
    trend, resid = E.detrended(vel, dt)
    st = PointStatistics.from_series(resid + trend.mean(axis=0)[None, :], dt, hub_z)
    if args.scales == "autocorrelation":
        iec = 8.1 * turbulence_scale_m(hub_z)
        lu = float(np.clip(st.integral_time_s * st.u_mean, SCALE_BOUNDS[0] * iec, SCALE_BOUNDS[1] * iec))
        st = dataclasses.replace(st, length_m=tuple(lu * x / IEC_LENGTHS[0] for x in IEC_LENGTHS), coherence_scale_m=lu)
    st = E.fitted_sigma(st, resid, dt)
    points = args.points or E.FIELD_POINTS
    gen = ConstrainedGenerator(trend + resid, dt, hub_height_m=hub_z, radius_m=radius, stats=st, points=points, seed=0,
                               trend=trend, reach_m=E.field_reach(spec))
    t = t0 + dt * np.arange(vel.shape[0])
    yaw, furl = np.interp(t, m.t, np.unwrap(m.yaw)), np.interp(t, m.t, m.furl)
    g = geometry.from_values(v)
    rows = [geometry.field_offsets(g, float(a), float(b)) for a, b in zip(yaw, furl)]
    dc, aw, df = (np.array([r[i] for r in rows]) for i in range(3))
    hub = np.array([0.0, 0.0, hub_z])
    unit, pinv = fin_wind.unit_disk(gen.field(0))
    pts, e1, e2 = fin_wind.disk_points_at(unit, hub, dc, aw, np.full(t.size, radius))
    args_q = (pts, hub + df, aw, e1, e2, pinv, radius)
    real = quantities(parse_wind_spec(f"log:{FIELD / 'FF16A.bts'}?from=25"), t, *args_q)
    members = [quantities(f, t - t0, *args_q) for f in gen.fields(range(args.members))]
    free = []
    for j in range(args.members):  # the hub node's coefficients drawn from its spectrum too: unconstrained
        rng = np.random.default_rng(np.random.SeedSequence(1, spawn_key=(j,)))
        gen._hub_coef = np.stack([a * np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, a.size)) for a in gen._amp], axis=1)
        free.append(quantities(gen.fields([args.members + j])[0], t - t0, *args_q))
    s = gen.stats
    print(f"FF16A, {args.members} members: {gen.describe()}; σ {', '.join(f'{x:.2f}' for x in s.sigma)} m/s, "
          f"L {', '.join(f'{x:.1f}' for x in s.length_m)} m, coherence scale {s.coherence_scale_m:.1f} m ({args.scales})\n")
    heads = " | ".join(f"{lo:g}–{hi:g} Hz" if math.isfinite(hi) else f"> {lo:g} Hz" for lo, hi in BANDS_HZ)
    print(f"| quantity (m/s, shears 1/s) | σ real | σ members | σ unconstrained | real − members' mean (RMS) | members' spread | ratio | {heads} |")
    print("|---|---|---|---|---|---|---|" + "---|" * len(BANDS_HZ))
    for k, r in real.items():
        mm = np.array([q[k] for q in members])
        uu = np.array([q[k] for q in free])
        mean = mm.mean(axis=0)
        dev, spread = float(np.sqrt(np.mean((r - mean) ** 2))), float(np.sqrt(np.mean(mm.var(axis=0, ddof=1))))
        by = []
        for lo, hi in BANDS_HZ:
            rb = band(r - mean, dt, lo, hi)
            mb = np.array([band(x - mean, dt, lo, hi) for x in mm])
            by.append(float(np.sqrt(np.mean(rb ** 2)) / np.sqrt(np.mean(mb.var(axis=0, ddof=1)))))
        print(f"| {k} | {r.std():.3f} | {mm.std(axis=1).mean():.3f} | {uu.std(axis=1).mean():.3f} | {dev:.3f} | {spread:.3f} | "
              f"{dev / spread:.2f} | " + " | ".join(f"{x:.2f}" for x in by) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
