"""Dynamic response: the paper's sinusoidal-wind study, linear modes, and statistics in any wind.

Sinusoidal study (paper Figs. 13-14): one turbine per amplitude Δv, all in one batch, in
v(t) = v0 + Δv sin(2πt/T), each started from its steady state at v0. For every furl event (furl
more than the threshold above rest) the onset and return times, the wind speeds there, and the
durations of entering (furl from 10 % to 90 % of the event's peak) and of returning (90 % to
10 %). Below threshold, every oscillation cycle of yaw and furl (zero up-crossings of the angle
minus its 5 s running mean) gives a period, an amplitude and the mean wind speed over the cycle.
Beside them, the linear modes of the unfurled equilibrium against wind speed: the eigenvalues of
the linearized yaw/furl system with the tail free, and of the yaw alone with the tail held by its
dry friction (it is, at these amplitudes).

Any wind (`--wind SPEC`, turbulent or logged; several independent realisations in one batch):
time fraction furled, number and mean length of furl events, yaw-rate statistics that drive the
gyroscopic loads (rms, percentiles, maximum, rainflow damage-equivalent range) and the mean power
against an aligned, never-furling rotor in the same wind; each statistic's spread over the
realisations (mean, std, min, max).

Wind bins (`binned_study`, `--bins LIST --seeds K`): IEC Kaimal turbulence of intensity TI at each
mean speed, K seeds per bin (IEC 61400-2 asks for several), each bin's statistics over its seeds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from furl_twin.analysis.cases import AnalysisError, aligned_state
from furl_twin.analysis.progress import NEVER, ProgressFn, StopFlag, quiet as no_progress
from furl_twin.analysis.steady import Steady, rest_furl
from furl_twin.analysis.transient import Program, run_programs
from furl_twin.sim.twin import OUT_NAMES, Twin, TurbineSpec

_C = {n: OUT_NAMES.index(n) for n in ("yaw_error", "furl", "yaw_rate", "furl_rate", "power", "wind_speed")}


@dataclass
class Timeline:
    """One turbine's run: time (s), wind speed (m/s), yaw error, furl (rad), yaw rate (rad/s), power (W)."""

    dv: float
    t: np.ndarray
    wind: np.ndarray
    yaw: np.ndarray
    furl: np.ndarray
    yaw_rate: np.ndarray
    power: np.ndarray


def _simulate(spec: TurbineSpec, overrides: dict[str, Any], winds_xy: np.ndarray, rate_hz: float,
              stop: StopFlag, progress: ProgressFn, chunk_s: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """Run n turbines (winds_xy (steps, n, 2)) from their steady state in the first wind; data (steps, n, NOUT)."""
    steps, n, _ = winds_xy.shape
    speed0 = np.hypot(winds_xy[0, :, 0], winds_xy[0, :, 1])
    head0 = np.arctan2(winds_xy[0, :, 1], winds_xy[0, :, 0])
    values = {**spec.values, **overrides}
    progs = [Program(np.array([s]), dict(overrides), **aligned_state(values, s)) for s in speed0]
    twin = Twin(spec, n, [overrides] * n)
    start = run_programs(spec, progs, twin.dt)
    yaw0 = np.array([r.rows[0][1] if r.rows else 0.0 for r in start]) + head0
    furl0 = np.array([r.rows[0][2] if r.rows else math.radians(values["furl0_deg"]) for r in start])
    twin.set_state(yaw=yaw0, furl=furl0, yaw_rate=0.0, furl_rate=0.0,
                   rotor_speed=values["tsr"] * np.maximum(speed0, 0.1) / values["R"])
    out = np.zeros((steps, n, len(OUT_NAMES)))
    k = max(1, int(chunk_s * rate_hz))
    done = 0
    for i in range(0, steps, k):
        if stop.is_set:
            break
        o = twin.advance(winds_xy[i:i + k], 1.0 / rate_hz, parallel=False)
        out[i:i + k] = o.data
        done = i + o.data.shape[0]
        progress(done, steps)
    return out[:done], np.arange(1, done + 1) / rate_hz


def sine_study(spec: TurbineSpec, v0: float, dvs: Sequence[float], period: float, duration: float | None = None,
               threshold_deg: float = 10.0, rate_hz: float = 20.0, overrides: dict[str, Any] | None = None,
               progress: ProgressFn = no_progress, stop: StopFlag = NEVER) -> dict:
    """The paper's sinusoidal study; returns {'runs': [...], 'timelines': [...], 'modes': [...], ...}."""
    overrides = dict(overrides or {})
    dvs = [float(d) for d in dvs]
    if not (v0 > 0.0 and math.isfinite(v0)):
        raise AnalysisError(f"--v0: {v0!r} must be a positive wind speed in m/s")
    if not (period > 0.0 and math.isfinite(period)):
        raise AnalysisError(f"--period: {period!r} must be > 0 s")
    for d in dvs:
        if not (0.0 <= d <= v0):
            raise AnalysisError(f"--dv: amplitude {d:g} m/s must be in [0, v0 = {v0:g}] (the wind stays >= 0)")
    duration = float(duration if duration is not None else 3.0 * period)
    t = np.arange(1, int(round(duration * rate_hz)) + 1) / rate_hz
    t0 = t - 1.0 / rate_hz  # wind held over each interval from its start
    speeds = v0 + np.array(dvs)[None, :] * np.sin(2.0 * math.pi * t0[:, None] / period)
    w = np.zeros((t.size, len(dvs), 2))
    w[:, :, 0] = speeds
    data, tt = _simulate(spec, overrides, w, rate_hz, stop, progress)
    rest = float(rest_furl(spec, [overrides])[0])
    thr = math.radians(threshold_deg)
    runs, lines = [], []
    for j, dv in enumerate(dvs):
        d = data[:, j]
        tl = Timeline(dv, tt, speeds[:tt.size, j], d[:, _C["yaw_error"]], d[:, _C["furl"]], d[:, _C["yaw_rate"]],
                      d[:, _C["power"]])
        lines.append(tl)
        ev = furl_events(tl.t, tl.furl - rest, thr, tl.wind)
        runs.append({
            "dv": dv,
            "events": ev,
            "oscillation_yaw": oscillation_cycles(tl.t, tl.yaw, tl.wind, tl.furl - rest < 0.5 * thr, 0.01),
            "oscillation_furl": oscillation_cycles(tl.t, tl.furl, tl.wind, tl.furl - rest < 0.5 * thr, 0.001),
            "max_furl_deg": math.degrees(float(tl.furl.max())) if tl.t.size else None,
            "max_abs_yaw_error_deg": math.degrees(float(np.abs(tl.yaw).max())) if tl.t.size else None,
        })
    lo = max(0.5, v0 - max(dvs))
    hi = v0 + max(dvs)
    modes = linear_modes(spec, overrides, np.round(np.arange(lo, hi + 1e-9, 0.25), 6), rest)
    return {"v0": v0, "period_s": period, "duration_s": float(tt[-1]) if tt.size else 0.0,
            "threshold_deg": threshold_deg, "rest_furl_deg": math.degrees(rest), "runs": runs, "modes": modes,
            "timelines": lines, "interrupted": stop.is_set}


def furl_events(t: np.ndarray, excess: np.ndarray, thr: float, wind: np.ndarray) -> list[dict]:
    """Furl events (excess over rest > thr): onset/return times and winds, entering and returning durations."""
    out = []
    if t.size < 2:
        return out
    above = excess > thr
    edges = np.diff(above.astype(int))
    starts = list(np.nonzero(edges == 1)[0] + 1)
    ends = list(np.nonzero(edges == -1)[0] + 1)
    if above[0]:
        starts.insert(0, 0)
    for s in starts:
        e = next((x for x in ends if x > s), None)
        seg = slice(s, e if e is not None else t.size)
        peak = float(excess[seg].max())
        ip = s + int(np.argmax(excess[seg]))
        lo10, hi90 = 0.1 * peak, 0.9 * peak
        before = np.nonzero(excess[:s + 1] <= lo10)[0]
        rise_from = int(before[-1]) if before.size else None
        reach = ip if excess[ip] < hi90 else s + int(np.nonzero(excess[s:ip + 1] >= hi90)[0][0])
        ev = {"t_onset_s": float(t[s]), "wind_onset_mps": float(wind[s]), "peak_furl_deg": math.degrees(peak),
              "enter_s": float(t[reach] - t[rise_from]) if rise_from is not None and s > 0 else None,
              "t_return_s": None, "wind_return_mps": None, "return_s": None}
        if e is not None:
            last90 = s + int(np.nonzero(excess[s:e] >= hi90)[0][-1])
            after = np.nonzero(excess[e:] <= lo10)[0]
            ev["t_return_s"] = float(t[e])
            ev["wind_return_mps"] = float(wind[e])
            ev["return_s"] = float(t[e + int(after[0])] - t[last90]) if after.size else None
        out.append(ev)
    return out


def oscillation_cycles(t: np.ndarray, x: np.ndarray, wind: np.ndarray, mask: np.ndarray, min_amp_deg: float,
                       window_s: float = 5.0) -> list[dict]:
    """Cycles of x about its running mean where mask holds: period, amplitude and mean wind per cycle."""
    if t.size < 4:
        return []
    dt = float(t[1] - t[0])
    k = max(3, int(round(window_s / dt)) | 1)
    pad = np.pad(x, (k // 2, k // 2), mode="edge")
    mean = np.convolve(pad, np.ones(k) / k, mode="valid")
    y = x - mean
    ups = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    out = []
    edge = k // 2
    for a, b in zip(ups[:-1], ups[1:]):
        if a < edge or b > t.size - edge or not mask[a:b + 1].all():
            continue
        amp = 0.5 * float(y[a:b + 1].max() - y[a:b + 1].min())
        if math.degrees(amp) < min_amp_deg:
            continue
        ta = t[a] + dt * (-y[a]) / (y[a + 1] - y[a])
        tb = t[b] + dt * (-y[b]) / (y[b + 1] - y[b])
        out.append({"t_s": float(ta), "period_s": float(tb - ta), "amplitude_deg": math.degrees(amp),
                    "wind_mps": float(wind[a:b + 1].mean()), "mean_deg": math.degrees(float(x[a:b + 1].mean()))})
    return out


def linear_modes(spec: TurbineSpec, overrides: dict[str, Any], winds: np.ndarray, rest: float) -> list[dict]:
    """Least-damped oscillatory mode of the unfurled equilibrium at each wind speed.

    'free': the yaw/furl system linearized with both joints free (frictionless); 'tail_held': the
    yaw alone with the tail held where it is (its dry friction holds it at small amplitudes).
    """
    n = winds.size
    st = Steady(spec, [overrides] * n)
    u = np.zeros((n, st.m))
    u[:, 1] = rest
    u, ok = st.solve(u, winds)
    lam = st.eigenvalues(u, winds)
    held = Twin(spec, n, [{**overrides, "furl_coulomb": 1e5, "yaw_coulomb": 0.0}] * n)
    x0 = st.state(u, winds)
    x0[:, 2:4] = 0.0
    w = np.zeros((n, 2))
    w[:, 0] = winds
    a0 = held.derivatives(x0, w)[0][:, 2]
    h = 1e-6
    xa = x0.copy()
    xa[:, 0] += h
    xr = x0.copy()
    xr[:, 2] += h
    k_th = (held.derivatives(xa, w)[0][:, 2] - a0) / h
    c_th = (held.derivatives(xr, w)[0][:, 2] - a0) / h
    out = []
    for j in range(n):
        osc = [z for z in lam[j] if z.imag > 1e-6]
        z = max(osc, key=lambda q: q.real) if osc else None
        disc = c_th[j] ** 2 + 4.0 * k_th[j]
        zh = complex(0.5 * c_th[j], 0.5 * math.sqrt(-disc)) if disc < 0.0 else None
        out.append({
            "wind_mps": float(winds[j]),
            "converged": bool(ok[j]),
            "period_s": 2.0 * math.pi / z.imag if z is not None else None,
            "damping_ratio": -z.real / abs(z) if z is not None else None,
            "tail_held_period_s": 2.0 * math.pi / zh.imag if zh is not None else None,
            "tail_held_damping_ratio": -zh.real / abs(zh) if zh is not None else None,
        })
    return out


# ------------------------------------------------------------------------------------------ any wind
def wind_study(spec: TurbineSpec, source, duration: float, realisations: int = 1, threshold_deg: float = 10.0,
               rate_hz: float = 20.0, overrides: dict[str, Any] | None = None, wohler_m: float = 4.0,
               progress: ProgressFn = no_progress, stop: StopFlag = NEVER) -> dict:
    """Furling and yaw-rate statistics in a wind source (`realisations` independent variants, one batch)."""
    overrides = dict(overrides or {})
    if realisations < 1:
        raise AnalysisError(f"--seeds: {realisations} must be >= 1")
    if not (duration > 0.0 and math.isfinite(duration)):
        raise AnalysisError(f"--duration: {duration!r} must be > 0 s")
    t0 = np.arange(int(round(duration * rate_hz))) / rate_hz
    w = np.stack([np.asarray(source.variant(i).velocity(t0), dtype=float) for i in range(realisations)], axis=1)
    data, t = _simulate(spec, overrides, w, rate_hz, stop, progress)
    rest = float(rest_furl(spec, [overrides])[0])
    thr = math.radians(threshold_deg)
    ideal = _ideal_power_fn(spec, overrides, float(np.hypot(w[..., 0], w[..., 1]).max()) + 1.0)
    per = []
    for j in range(realisations):
        d = data[:, j]
        speed = d[:, _C["wind_speed"]]
        furl = d[:, _C["furl"]] - rest
        rate = np.degrees(d[:, _C["yaw_rate"]])
        ev = furl_events(t, furl, thr, speed)
        furled = furl > thr
        lengths = [e["t_return_s"] - e["t_onset_s"] for e in ev if e["t_return_s"] is not None]
        p = d[:, _C["power"]]
        p_ideal = ideal(speed)
        per.append({
            "realisation": j,
            "mean_wind_mps": float(speed.mean()) if speed.size else None,
            "time_fraction_furled": float(furled.mean()) if furled.size else None,
            "furl_events": len(ev),
            "mean_event_s": float(np.mean(lengths)) if lengths else None,
            "yaw_rate_rms_dps": float(np.sqrt(np.mean(rate ** 2))) if rate.size else None,
            "yaw_rate_abs_p95_dps": float(np.percentile(np.abs(rate), 95)) if rate.size else None,
            "yaw_rate_abs_p99_dps": float(np.percentile(np.abs(rate), 99)) if rate.size else None,
            "yaw_rate_abs_max_dps": float(np.abs(rate).max()) if rate.size else None,
            "yaw_rate_del_dps": damage_equivalent(rate, wohler_m, max(1.0, float(t[-1]) if t.size else 1.0)),
            "yaw_error_abs_mean_deg": float(np.degrees(np.abs(d[:, _C["yaw_error"]])).mean()) if t.size else None,
            "mean_power_w": float(p.mean()) if p.size else None,
            "mean_power_ideal_w": float(p_ideal.mean()) if p.size else None,
        })
    keys = [k for k in per[0] if k != "realisation"] if per else []
    summary = {k: _mean([r[k] for r in per]) for k in keys}
    summary["furl_events"] = int(sum(r["furl_events"] for r in per))
    return {"wind": source.describe(), "duration_s": float(t[-1]) if t.size else 0.0, "realisations": realisations,
            "threshold_deg": threshold_deg, "wohler_m": wohler_m, "summary": summary, "per_realisation": per,
            "spread": {k: spread([r[k] for r in per]) for k in keys},
            "timelines": [Timeline(float(j), t, data[:, j, _C["wind_speed"]], data[:, j, _C["yaw_error"]],
                                   data[:, j, _C["furl"]], data[:, j, _C["yaw_rate"]], data[:, j, _C["power"]])
                          for j in range(min(realisations, 4))],
            "interrupted": stop.is_set}


def spread(xs) -> dict[str, float | int] | None:
    """Mean, standard deviation (over the seeds, ddof 1), min and max of the values that exist, and their count."""
    vals = np.array([x for x in xs if x is not None], dtype=float)
    if not vals.size:
        return None
    return {"mean": float(vals.mean()), "std": float(vals.std(ddof=1)) if vals.size > 1 else 0.0,
            "min": float(vals.min()), "max": float(vals.max()), "n": int(vals.size)}


def binned_study(spec: TurbineSpec, bins: Sequence[float], ti: float, seeds: int, duration: float, *, seed: int = 0,
                 threshold_deg: float = 10.0, rate_hz: float = 20.0, overrides: dict[str, Any] | None = None,
                 wohler_m: float = 4.0, progress: ProgressFn = no_progress, stop: StopFlag = NEVER) -> dict:
    """`wind_study` in IEC Kaimal turbulence of intensity `ti` at each mean speed of `bins`, `seeds`
    realisations per bin (Turbulent's variants of `seed`): per bin, each statistic's `spread`."""
    from furl_twin.wind.turbulent import Turbulent

    if seeds < 1:
        raise AnalysisError(f"--seeds: {seeds} must be >= 1")
    hub = float({**spec.values, **(overrides or {})}["hub_height"])
    rows = []
    for i, v in enumerate(bins):
        if stop.is_set:
            break
        src = Turbulent(float(v), ti, seed, hub_height_m=hub, duration_s=duration)
        r = wind_study(spec, src, duration, seeds, threshold_deg, rate_hz, overrides, wohler_m, stop=stop,
                       progress=lambda done, total, i=i: progress(i * total + done, len(bins) * total))
        rows.append({"wind_mps": float(v), "seeds": seeds, "spread": r["spread"],
                     "per_seed": r["per_realisation"]})
    return {"ti": ti, "seeds": seeds, "seed": seed, "duration_s": duration, "threshold_deg": threshold_deg,
            "bins": rows, "interrupted": stop.is_set}


def _mean(xs):
    vals = [x for x in xs if x is not None]
    return float(np.mean(vals)) if vals else None


def _ideal_power_fn(spec: TurbineSpec, overrides: dict[str, Any], vmax: float):
    grid = np.linspace(0.0, vmax, 200)
    st = Steady(spec, [overrides] * grid.size)
    u = np.zeros((grid.size, st.m))
    u[:, 1] = math.radians({**spec.values, **overrides}["furl0_deg"])
    if st.m == 3:
        u, _ = st.solve(u + np.array([0.0, 0.0, 1.0]), grid)
    p = np.maximum(st.loads(u, grid)["power"], 0.0)
    return lambda v: np.interp(v, grid, p)


def turning_points(x: np.ndarray) -> np.ndarray:
    """The local extremes of a series (first and last sample included)."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return x.copy()
    d = np.diff(x)
    keep = np.nonzero(d)[0]
    if keep.size == 0:
        return x[:1].copy()
    d = d[keep]
    idx = keep[1:][np.sign(d[1:]) != np.sign(d[:-1])]
    return np.concatenate([[x[0]], x[idx], [x[-1]]])


def rainflow(x: np.ndarray) -> list[tuple[float, float]]:
    """(range, count) of the cycles of x by the ASTM E1049 three-point rainflow rule (half cycles count 0.5)."""
    out: list[tuple[float, float]] = []
    stack: list[float] = []
    for p in turning_points(x):
        stack.append(float(p))
        while len(stack) >= 3:
            r_new = abs(stack[-1] - stack[-2])
            r_old = abs(stack[-2] - stack[-3])
            if r_new < r_old:
                break
            if len(stack) == 3:
                out.append((r_old, 0.5))
                stack.pop(0)
            else:
                out.append((r_old, 1.0))
                last = stack.pop()
                stack.pop()
                stack.pop()
                stack.append(last)
    for a, b in zip(stack[:-1], stack[1:]):
        out.append((abs(b - a), 0.5))
    return out


def damage_equivalent(x: np.ndarray, m: float, n_eq: float) -> float | None:
    """Range of n_eq constant-amplitude cycles that does the rainflow damage of x (Wöhler exponent m)."""
    if x.size < 3 or n_eq <= 0:
        return None
    cyc = rainflow(x)
    s = sum(c * r ** m for r, c in cyc)
    return float((s / n_eq) ** (1.0 / m))
