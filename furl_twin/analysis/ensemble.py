"""Ensembles: the twin in N full fields that pass through a record's hub-point wind, and its bands.

A record's wind is measured at one point; the rotor feels the field over its disk. `ensemble` draws
N constrained fields through the record's /wind (furl_twin.wind.constrained: IEC Kaimal/Veers
with IEC coherence, conditioned on the measured series at the hub node; spectra from the record's
own statistics or IEC's scales), runs the N twins over the same gap-free segments as the replay,
from the measured state, as one batch on the sweeps' executor (analysis.parallel), each in its own
field as the replay runs a sampled one (sim/fin_wind.py: the rotor's plane fitted over its true,
yawed disk, the tail fin's wind the field's at its point; the grid reaches both), and reports for
yaw, furl and rotor speed at each compared sample the median and the 5–95 % band; coverage_90, the
share of measured samples inside the band; the band's mean width, beside the measured trace's own
5–95 % spread; and the furl onset and return events as distributions over the members. The band
spreads the unmeasured wind only, unless the twin's own uncertainty is added: each member's turbine
inputs drawn from a stated prior (`model_uncertainty="prior"`, analysis.model_prior), or an error
process of the size the twin showed where the wind was known (`model_error`, analysis.model_error).

The statistics: the mean wind and its direction over the record; the trend, its local linear fit
over TREND_WINDOW_S, is the mean carried over the whole disk by the shear profile; σ of each
component is fitted to the series' own spectrum above FIT_FROM_HZ, of the Kaimal shape
(`fitted_sigma`): a ramp is a mean that changes, not turbulence, so a uniform record, steady or
ramped, gives σ = 0 and the band collapses; the length scales fitted to the same spectrum
(constrained.kaimal_length, IEC's the prior) or IEC's. The fields start at the record's first wind sample, sampled
every max(FIELD_DT_S, the median wind interval); wind gaps up to MAX_WIND_GAP_S are bridged
linearly for the field's constraint (the twin still restarts at the replay's gaps), longer ones
are refused: nothing is invented across them.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from furl_twin.analysis import model_prior
from furl_twin.analysis.metrics import DEFAULT_MATCH_WINDOW_S, furl_events, furl_thresholds
from furl_twin.analysis.replay import Segment, plan_segments
from furl_twin.analysis.trace import CompareError, MeasuredTrace, finite_or_none
from furl_twin.sim.twin import OUT_NAMES, Twin, TurbineSpec
from furl_twin.wind.constrained import FIT_FROM_HZ

MIN_MEMBERS = 2
MAX_MEMBERS = 10_000
#: the most memory an ensemble may plan for (its members' traces and one task's fields), bytes
MAX_ENSEMBLE_BYTES = 2 * 2**30
#: the longest wind gap bridged for the field's constraint (s)
MAX_WIND_GAP_S = 2.0
#: the shortest record whose statistics are used (s), and the fewest integral time scales in it
MIN_RECORD_S = 30.0
MIN_INTEGRAL_SCALES = 5.0
#: the window of the mean wind (s, IEC's 10 minutes): slower changes are the mean the field is
#: carried by over the whole disk; a shorter record's trend is its linear fit
TREND_WINDOW_S = 600.0
#: a σ_u below this (m/s) is a wind without turbulence (no scale to check)
CALM_SIGMA_MPS = 0.01
#: the field's frame interval (s): 10 Hz of turbulence, far above the yaw, furl and rotor responses
FIELD_DT_S = 0.05
#: grid nodes a side of each member's field over the rotor disk's square (odd: the hub on the centre
#: node); the grid is widened by whole cells of that spacing to the yawed disk's and the fin's reach.
#: v and w are uncorrelated between nodes (IEC, TurbSim), so the disk's and the fin's v and w depend
#: on the spacing: R / 5, FF16A's TurbSim spacing (15 nodes over 8 m, 0.571 m; the SWRT's 0.58 m)
FIELD_POINTS = 11
#: members whose fields are made together (bounded memory: this many fields at once)
FIELD_BATCH = 16
QUANTILES = (5.0, 50.0, 95.0)
#: the band's quantiles as a prediction interval: rank p (N + 1) of the N members sorted (numpy's
#: "weibull"), so that one more draw of the members' distribution falls inside the 5-95 % band with
#: probability 0.90 from 19 members up (fewer: the band is the members' extremes, (N - 1) / (N + 1));
#: numpy's default, rank 1 + p (N - 1), gives 0.866 at 50 members
BAND_METHOD = "weibull"
#: furled: the tail more than this above its lower stop (deg)
FURLED_MARGIN_DEG = 2.0
RPM = 30.0 / math.pi
_COL = {n: OUT_NAMES.index(n) for n in ("yaw", "furl", "rotor_speed")}
#: each quantity: (key in the summary, unit suffix of its keys, factor from SI)
QUANTITIES = (("yaw", "deg", 180.0 / math.pi), ("furl", "deg", 180.0 / math.pi), ("rotor_speed", "rpm", RPM))


class EnsembleError(CompareError):
    """An ensemble cannot be run on this record (too short, gaps too long, N out of range)."""


@dataclass
class Band:
    """One quantity's band at the compared samples (SI units: rad, rad/s): 5 %, median, 95 %."""

    lo: np.ndarray
    median: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, members: np.ndarray) -> "Band":
        """The band of members × samples: each sample's 5 %, median and 95 % (BAND_METHOD)."""
        return cls(*np.percentile(members, QUANTILES, axis=0, method=BAND_METHOD))


@dataclass
class Ensemble:
    """The ensemble's bands at the compared samples `t` (s, the record's times) and its summary (JSON)."""

    t: np.ndarray
    seg_of: np.ndarray
    bands: dict[str, Band]
    measured: dict[str, np.ndarray]
    members: dict[str, np.ndarray]  # (N, samples) SI
    summary: dict[str, Any]


def check_members(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not MIN_MEMBERS <= n <= MAX_MEMBERS:
        raise EnsembleError(f"--ensemble: {n!r} members must be an integer in [{MIN_MEMBERS}, {MAX_MEMBERS}]")
    return int(n)


def hub_series(m: MeasuredTrace, dt: float) -> tuple[float, np.ndarray]:
    """The record's wind on a uniform grid from its first sample: (t0, (n, 3) ENU m/s), gaps up to
    MAX_WIND_GAP_S bridged linearly."""
    t = m.wind_t
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if span < MIN_RECORD_S:
        raise EnsembleError(f"{m.label}: /wind spans {span:.1f} s, shorter than the {MIN_RECORD_S:g} s its statistics need")
    gaps = np.diff(t)
    k = int(np.argmax(gaps))
    if gaps[k] > MAX_WIND_GAP_S:
        raise EnsembleError(f"{m.label}: /wind has a gap of {gaps[k]:.2f} s at {t[k]:.2f} s, longer than the "
                            f"{MAX_WIND_GAP_S:g} s the constrained field bridges")
    n = int(math.floor(span / dt + 1e-9)) + 1
    grid = t[0] + dt * np.arange(n)
    return float(t[0]), np.column_stack([np.interp(grid, t, m.wind[:, c]) for c in range(3)])


def detrended(vel: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(trend, residual) of each column of a uniform series: the trend its local linear fit over
    TREND_WINDOW_S (a Savitzky–Golay filter of order 1, fitted out to the ends), so that a steady
    or ramped wind is all trend."""
    from scipy.signal import savgol_filter

    n = vel.shape[0]
    win = min(int(round(TREND_WINDOW_S / dt)) | 1, n if n % 2 else n - 1)
    trend = savgol_filter(vel, win, 1, axis=0, mode="interp")
    return trend, vel - trend


def fitted_sigma(stats, residual: np.ndarray, dt: float):
    """`stats` with σ_u (and σ_v, σ_w where measured and the spectra are the bag's) fitted to the
    series' own spectrum above FIT_FROM_HZ, of the Kaimal shape of its scale:
    σ² = Σ_{f > FIT_FROM_HZ} P(f) / ∫_{f > FIT_FROM_HZ} S₁(f) df, P the periodogram of the residual
    (in the box frame), S₁ the unit-σ Kaimal spectrum. A wind with no energy there (steady, ramped)
    gets σ = 0, whatever slow change the trend left."""
    from dataclasses import replace

    from furl_twin.wind.constrained import IEC_SIGMA_RATIOS, to_box
    from furl_twin.wind.turbulent import kaimal_spectrum

    n = residual.shape[0]
    f = np.fft.rfftfreq(n, dt)
    hi = f > FIT_FROM_HZ
    hi[-1] &= n % 2 == 1  # a Nyquist term counts once
    box = to_box(residual - residual.mean(axis=0), stats.heading_rad)
    p = 2.0 * np.abs(np.fft.rfft(box, axis=0)) ** 2 / n ** 2  # variance per one-sided bin
    sig = []
    for k in range(3):
        shape = float(np.sum(kaimal_spectrum(f[hi], 1.0, stats.length_m[k], stats.u_mean)) / (n * dt))
        sig.append(math.sqrt(float(p[hi, k].sum()) / shape) if shape > 0.0 else 0.0)
    if stats.source == "iec":
        sig[1], sig[2] = IEC_SIGMA_RATIOS[1] * sig[0], IEC_SIGMA_RATIOS[2] * sig[0]
    elif not stats.w_measured:
        sig[2] = IEC_SIGMA_RATIOS[2] * sig[0]
    return replace(stats, sigma=tuple(sig))


def estimate_bytes(members: int, samples: int, steps: int, frames: int, nodes: int) -> int:
    """Memory an ensemble plans for (bytes): the members' held linear fields (12 channels) and the
    batch's outputs (NOUT columns, written and joined: twice) over every step, their traces (3
    quantities) at the samples and their full fields (`frames` × `nodes` grid nodes, 3 components);
    beside them the generator's Cholesky factors (frames / 2 frequencies × nodes², single precision)
    and one member's field in generation (3 components, real and complex)."""
    per_member = steps * (12 + 2 * len(OUT_NAMES)) + samples * 3 + frames * nodes * 3
    return int(8 * members * per_member + 4 * (frames // 2 + 1) * nodes ** 2 + 8 * 3 * nodes * frames * 4)


def field_reach(spec: TurbineSpec) -> tuple[float, float]:
    """How far across and up or down from the hub point the members' fields must reach (m): the
    yawed disk's and the fin's points at any yaw and furl (fin_wind.reach)."""
    from furl_twin.sim.fin_wind import reach
    from furl_twin.wind.grid import disk_points

    return reach(spec.values, disk_points(1.0))


def field_grid(spec: TurbineSpec) -> tuple[int, int]:
    """Nodes (across, up) of a member's field: the disk's square widened to `field_reach`."""
    from furl_twin.wind.constrained import grid_sides

    return grid_sides(FIELD_POINTS, float(spec.values["R"]), field_reach(spec))


@dataclass
class _Plan:
    """What every task needs (picklable): the spec, segments, the hub series and how to draw fields."""

    spec: TurbineSpec
    segments: list[Segment]
    t_samples: np.ndarray
    t0: float
    dt: float
    trend: np.ndarray
    residual: np.ndarray
    stats: Any  # constrained.PointStatistics
    seed: int
    model_uncertainty: str = "none"
    #: with drawn inputs, the physics step of the whole ensemble (the stablest for every member), so
    #: that each task's batch steps alike whichever members it holds
    step: float | None = None


def _generator(p: _Plan):
    """The members' fields: over the rotor's disk, reaching its yawed disk and its fin (`field_reach`)."""
    from furl_twin.wind.constrained import ConstrainedGenerator

    return ConstrainedGenerator(p.trend + p.residual, p.dt, hub_height_m=float(p.spec.values["hub_height"]),
                                radius_m=float(p.spec.values["R"]), stats=p.stats, points=FIELD_POINTS, seed=p.seed,
                                trend=p.trend, reach_m=field_reach(p.spec))


def _run_members(p: _Plan, members: Sequence[int]) -> dict[str, np.ndarray]:
    """Members' yaw, furl and rotor speed at the compared samples (k, samples), SI: each member in
    its own field, as the replay runs a sampled one (fin_wind.advance)."""
    from furl_twin.sim import fin_wind
    from furl_twin.wind.grid import FieldStack

    gen = _generator(p)
    spec, k = p.spec, len(members)
    hub = (0.0, 0.0, float(spec.values["hub_height"]))
    radius = float(spec.values["R"])
    held = [np.empty((s.wind.shape[0], k, 12)) for s in p.segments]
    winds = None
    for j0 in range(0, k, FIELD_BATCH):
        for j, f in enumerate(gen.fields(members[j0:j0 + FIELD_BATCH]), start=j0):
            winds = FieldStack(f, k) if winds is None else winds
            winds.put(j, f)
            for s, h in zip(p.segments, held):
                h[:, j] = f.linear_field(s.grid[1:] - p.t0, hub, radius)
    from furl_twin.sim.runner import initial_outputs

    overrides = None
    if p.model_uncertainty == "prior":
        overrides = [{**d, "dt": p.step} for d in model_prior.draws(spec.values, members, p.seed)]
    twin = Twin(spec, k, overrides)
    out = {q: [] for q in _COL}
    for s, h in zip(p.segments, held):
        twin.reset()
        twin.t = s.start
        twin.set_state(yaw=s.yaw0, furl=s.furl0, yaw_rate=s.yaw_rate0, furl_rate=s.furl_rate0, rotor_speed=s.rotor_speed0)
        if s.rotor_speed0 is None and spec.values.get("rotor_model") == "free_speed":
            twin.set_state(rotor_speed=spec.values["tsr"] * np.hypot(h[0, :, 0], h[0, :, 1]) / radius)
        first = initial_outputs(twin, h[0])
        o = fin_wind.advance(twin, winds, s.grid[1:] - p.t0, s.step, h)
        grid = np.concatenate([first.t, o.t])
        data = np.concatenate([first.data, o.data], axis=0)
        tm = p.t_samples[s.idx]
        for q, c in _COL.items():
            out[q].append(np.stack([np.interp(tm, grid, data[:, j, c]) for j in range(k)]))
    return {q: np.concatenate(v, axis=1) for q, v in out.items()}


def furled_mask(furl: np.ndarray, spec: TurbineSpec) -> np.ndarray:
    """Samples where the tail is off its lower stop by more than FURLED_MARGIN_DEG."""
    return furl > math.radians(float(spec.values["furl_lower_deg"]) + FURLED_MARGIN_DEG)


def _band_stats(meas: np.ndarray, band: Band, factor: float, unit: str) -> dict[str, Any]:
    ok = np.isfinite(meas)
    width = (band.hi - band.lo) * factor
    out: dict[str, Any] = {f"mean_band_width_{unit}": float(width.mean()),
                           f"median_band_width_{unit}": float(np.median(width))}
    if ok.sum() >= 2:
        mm = meas[ok] * factor
        inside = (meas[ok] >= band.lo[ok]) & (meas[ok] <= band.hi[ok])
        spread = float(np.percentile(mm, 95) - np.percentile(mm, 5))
        out.update({"coverage_90": float(inside.mean()), f"measured_spread_{unit}": spread,
                    "width_to_spread": float(width.mean() / spread) if spread > 0 else None,
                    f"median_rmse_{unit}": float(np.sqrt(np.mean((band.median[ok] - meas[ok]) ** 2))) * factor})
    else:
        out.update({"coverage_90": None, f"measured_spread_{unit}": None, "width_to_spread": None,
                    f"median_rmse_{unit}": None})
    return out


def _quantiles(x: Sequence[float]) -> dict[str, float] | None:
    if not len(x):
        return None
    q = np.percentile(np.asarray(x, dtype=float), QUANTILES)
    return {"p05": float(q[0]), "median": float(q[1]), "p95": float(q[2])}


def event_distributions(t: np.ndarray, seg_of: np.ndarray, measured: np.ndarray, members: np.ndarray, on: float,
                        off: float, window_s: float) -> dict[str, Any]:
    """Furl events over the members: the count's distribution, and for each measured event the share
    of members with an onset within `window_s` and their onset and return times' 5/50/95 %."""
    ev_m = furl_events(t, measured, seg_of, on, off)
    ev_n = [furl_events(t, members[j], seg_of, on, off) for j in range(members.shape[0])]
    counts = [sum(1 for e in ev if e[0] is not None) for ev in ev_n]
    rows = []
    for a_on, a_ret in ev_m:
        if a_on is None:
            continue
        ons, rets = [], []
        for ev in ev_n:
            near = [e for e in ev if e[0] is not None and abs(e[0] - a_on) <= window_s]
            if near:
                e = min(near, key=lambda x: abs(x[0] - a_on))
                ons.append(e[0])
                if e[1] is not None:
                    rets.append(e[1])
        rows.append({"measured_onset_s": a_on, "measured_return_s": finite_or_none(a_ret),
                     "members_with_onset": len(ons) / max(1, len(ev_n)), "onset_s": _quantiles(ons),
                     "return_s": _quantiles(rets)})
    return {"threshold_on_deg": math.degrees(on), "threshold_off_deg": math.degrees(off), "match_window_s": window_s,
            "measured": sum(1 for e in ev_m if e[0] is not None), "count": _quantiles(counts), "per_measured_event": rows}


def ensemble(m: MeasuredTrace, spec: TurbineSpec, members: int, *, executor=None, seed: int = 0,
             spectrum: str = "bag", furl_on_deg: float | None = None, furl_off_deg: float | None = None,
             match_window_s: float = DEFAULT_MATCH_WINDOW_S, model_uncertainty: str = "none", model_error=None,
             stop=None) -> Ensemble:
    """N twins in constrained fields through the record's hub wind, one batch on `executor` (module doc);
    with `model_uncertainty="prior"` each member's turbine inputs drawn too (analysis.model_prior), with
    `model_error` (an analysis.model_error.ModelError) each member's furl and yaw carry its error process."""
    from furl_twin.analysis.parallel import InProcess, split
    from furl_twin.wind.constrained import SPECTRA, PointStatistics

    n = check_members(members)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise EnsembleError(f"--seed: {seed!r} must be an integer >= 0")
    if spectrum not in SPECTRA:
        raise EnsembleError(f"--spectrum: {spectrum!r} must be one of {', '.join(SPECTRA)}")
    model_prior.check_mode(model_uncertainty)
    dt = max(FIELD_DT_S, float(np.median(np.diff(m.wind_t))) if m.wind_t.size > 1 else FIELD_DT_S)
    t0, vel = hub_series(m, dt)
    trend, resid = detrended(vel, dt)
    segments, _ = plan_segments(m)
    samples = int(sum(s.idx.size for s in segments))
    steps = int(sum(s.wind.shape[0] for s in segments))
    grid = field_grid(spec)
    need = estimate_bytes(n, samples, steps, vel.shape[0], grid[0] * grid[1])
    if need > MAX_ENSEMBLE_BYTES:
        raise EnsembleError(f"--ensemble {n}: about {need / 2**30:.1f} GiB for {samples} samples x {n} members, more than "
                            f"{MAX_ENSEMBLE_BYTES / 2**30:g} GiB (fewer members or a shorter record)")
    hub = float(spec.values["hub_height"])
    stats = fitted_sigma(PointStatistics.from_series(resid + trend.mean(axis=0)[None, :], dt, hub, spectrum), resid, dt)
    if stats.sigma[0] > CALM_SIGMA_MPS and stats.integral_time_s * MIN_INTEGRAL_SCALES > vel.shape[0] * dt:
        raise EnsembleError(f"{m.label}: /wind spans {vel.shape[0] * dt:.1f} s, fewer than {MIN_INTEGRAL_SCALES:g} of its "
                            f"integral time scales ({stats.integral_time_s:.1f} s): too short for its statistics")
    step = None
    if model_uncertainty == "prior":  # every member's stable step, before the members are split into tasks
        step = Twin(spec, n, model_prior.draws(spec.values, range(n), int(seed))).dt
    plan = _Plan(spec=spec, segments=segments, t_samples=m.t, t0=t0, dt=dt, trend=trend, residual=resid,
                 stats=stats, seed=int(seed), model_uncertainty=model_uncertainty, step=step)
    ex = executor if executor is not None else InProcess()
    groups = [list(range(n))] if ex.in_process else [[int(i) for i in g] for g in split(list(range(n)), [1.0] * n, ex.workers)]
    tasks = [functools.partial(_run_members, plan, g) for g in groups]
    got: dict[int, dict[str, np.ndarray]] = {}
    ex.run(tasks, lambda i, r: got.__setitem__(i, r), **({"stop": stop} if stop is not None else {}))
    if len(got) != len(tasks):
        raise EnsembleError("the ensemble was interrupted before every member finished")
    order = np.argsort(np.concatenate([g for g in groups]))
    runs = {q: np.concatenate([got[i][q] for i in range(len(tasks))], axis=0)[order] for q in _COL}
    idx = np.concatenate([s.idx for s in segments])
    seg_of = np.concatenate([np.full(s.idx.size, k) for k, s in enumerate(segments)])
    t = m.t[idx]
    yaw_u = np.unwrap(m.yaw)
    # each segment starts on the measured yaw: the members' yaw on the unwrapped measured branch
    offset = np.concatenate([np.full(s.idx.size, yaw_u[s.idx[0]] - m.yaw[s.idx[0]]) for s in segments])
    runs["yaw"] = runs["yaw"] + offset[None, :]
    if model_error is not None:
        runs["furl"], runs["yaw"] = model_error.perturbed(t, runs["furl"], runs["yaw"], range(n), spec, int(seed))
    measured = {"yaw": yaw_u[idx], "furl": m.furl[idx], "rotor_speed": m.rotor_speed[idx]}
    bands = {}
    for q in _COL:
        bands[q] = Band.of(runs[q])
    on, off = furl_thresholds(spec.values, furl_on_deg, furl_off_deg)
    summary: dict[str, Any] = {"members": n, "seed": int(seed), "band": "5-95 %",
                               "model_uncertainty": model_prior.describe(spec.values, model_uncertainty),
                               "model_error": model_error.as_dict() if model_error is not None else None,
                               "field": {**stats.as_dict(), "dt_s": dt, "points": FIELD_POINTS,
                                         "size_m": 2.0 * float(spec.values["R"]), "grid_nodes": list(grid),
                                         "grid_size_m": [2.0 * float(spec.values["R"]) * (g - 1) / (FIELD_POINTS - 1)
                                                         for g in grid], "trend_window_s": TREND_WINDOW_S}}
    for q, unit, factor in QUANTITIES:
        summary[q] = _band_stats(measured[q], bands[q], factor, unit)
    summary["furl"]["events"] = event_distributions(t, seg_of, measured["furl"], runs["furl"], on, off, match_window_s)
    furled = furled_mask(measured["furl"], spec)
    inside = (measured["furl"] >= bands["furl"].lo) & (measured["furl"] <= bands["furl"].hi)
    summary["furl"]["furled_share"] = float(furled.mean())
    summary["furl"]["coverage_90_furled"] = float(inside[furled].mean()) if furled.any() else None
    width = np.degrees(bands["furl"].hi - bands["furl"].lo)
    summary["furl"]["mean_band_width_furled_deg"] = float(width[furled].mean()) if furled.any() else None
    summary["furl"]["mean_band_width_on_stop_deg"] = float(width[~furled].mean()) if (~furled).any() else None
    summary["executor"] = ex.name
    return Ensemble(t=t, seg_of=seg_of, bands=bands, measured=measured, members=runs, summary=summary)
