"""One set of metrics of a twin against a measured trace, on the compared samples.

Per quantity (`trace_metrics`): RMSE, bias (twin − measured), max |error|, Pearson correlation and
the time lag that maximises the cross-correlation (> 0: the twin is late). Angle errors are wrapped
to (−180°, 180°]; correlation and lag use the unwrapped yaw. Furl events: an onset when the furl
angle rises through `on`, a return when it falls back through `off` (< on, a hysteresis band);
measured and twin onsets are matched within `match_window_s`. Hysteresis: the wind speed (a
`HYSTERESIS_WINDOW_S` moving mean) at onsets (v_enter) and returns (v_exit), and furl vs that wind
for rising and falling wind.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from furl_twin.analysis.replay import Replay, Segment, TwinRun, twin_yaw_unwrapped
from furl_twin.analysis.trace import MeasuredTrace, finite_or_none
from furl_twin.model.frames import wrap_angle

HYSTERESIS_WINDOW_S = 2.0
DEFAULT_MAX_LAG_S = 10.0
DEFAULT_MATCH_WINDOW_S = 10.0


def _segment_slices(seg_of: np.ndarray) -> list[slice]:
    cuts = np.flatnonzero(np.diff(seg_of)) + 1
    edges = np.concatenate([[0], cuts, [seg_of.size]])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def cross_correlation_lag(t: np.ndarray, meas: np.ndarray, twin: np.ndarray, seg_of: np.ndarray, step: float,
                          max_lag_s: float = DEFAULT_MAX_LAG_S) -> tuple[float | None, np.ndarray, np.ndarray]:
    """Lag (s, > 0: twin late) maximising the normalised cross-correlation, summed over segments.

    Each segment is resampled on a uniform grid of `step` (within the segment only) and its mean
    removed. Returns (lag or None if a signal is flat, lags s, correlation coefficient per lag).
    """
    parts = []
    for sl in _segment_slices(seg_of):
        ts = t[sl]
        if ts.size < 3:
            continue
        g = ts[0] + step * np.arange(int((ts[-1] - ts[0]) / step) + 1)
        a = np.interp(g, ts, meas[sl])
        b = np.interp(g, ts, twin[sl])
        parts.append((a - a.mean(), b - b.mean()))
    if not parts:
        return None, np.zeros(0), np.zeros(0)
    longest = max(p[0].size for p in parts)
    kmax = int(min(max_lag_s / step, max(1, longest // 2)))
    lags = np.arange(-kmax, kmax + 1)
    acc = np.zeros(lags.size)
    ea = eb = 0.0
    for a, b in parts:
        n = a.size
        nfft = 1 << int(math.ceil(math.log2(2 * n + 1)))
        fa, fb = np.fft.rfft(a, nfft), np.fft.rfft(b, nfft)
        c = np.fft.irfft(np.conj(fa) * fb, nfft)  # c[k] = sum_t a(t) b(t + k)
        full = np.concatenate([c[-kmax:], c[:kmax + 1]]) if kmax > 0 else c[:1]
        acc += full
        ea += float(a @ a)
        eb += float(b @ b)
    if ea <= 1e-20 or eb <= 1e-20:
        return None, lags * step, np.zeros(lags.size)
    r = acc / math.sqrt(ea * eb)
    k = int(np.argmax(r))
    shift = 0.0
    if 0 < k < r.size - 1:
        den = r[k - 1] - 2 * r[k] + r[k + 1]
        if den < 0:
            shift = 0.5 * (r[k - 1] - r[k + 1]) / den
    return float((lags[k] + shift) * step), lags * step, r


def trace_metrics(t: np.ndarray, meas: np.ndarray, twin: np.ndarray, seg_of: np.ndarray, step: float, *,
                  angle: bool = True, max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, float]:
    """RMSE, bias (twin − measured), max |error|, Pearson correlation and lag (s) of one quantity, in
    its own units (NaN where undefined).

    For an angle (`angle=True`) the error is wrapped to (−π, π]: the angle between the two
    directions, so a sensor that reports yaw in (−180°, 180°] beside a twin's continuous yaw gives
    no 360° errors at the wrap. Correlation and lag use the signals as given: pass yaw unwrapped.
    """
    err = twin - meas
    if angle:
        err = np.atleast_1d(wrap_angle(err))
    ok = err.size > 0
    rmse = float(np.sqrt(np.mean(err ** 2))) if ok else math.nan
    corr = math.nan
    if ok and np.std(meas) > 1e-12 and np.std(twin) > 1e-12:
        corr = float(np.corrcoef(meas, twin)[0, 1])
    lag, _, _ = cross_correlation_lag(t, meas, twin, seg_of, step, max_lag_s)
    return {"rmse": rmse, "bias": float(np.mean(err)) if ok else math.nan,
            "max_abs": float(np.max(np.abs(err))) if ok else math.nan, "corr": corr,
            "lag_s": math.nan if lag is None else lag}


def joint_metrics(t: np.ndarray, meas: np.ndarray, twin: np.ndarray, seg_of: np.ndarray, step: float,
                  max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, float | None]:
    """`trace_metrics` of a joint angle (radians in) as the compare JSON has it: deg, s, None for NaN."""
    r = trace_metrics(t, meas, twin, seg_of, step, angle=True, max_lag_s=max_lag_s)
    return {"rmse_deg": finite_or_none(math.degrees(r["rmse"])), "bias_deg": finite_or_none(math.degrees(r["bias"])),
            "max_abs_deg": finite_or_none(math.degrees(r["max_abs"])), "corr": finite_or_none(r["corr"]),
            "lag_s": finite_or_none(r["lag_s"])}


def furl_thresholds(values: dict, on_deg: float | None = None, off_deg: float | None = None) -> tuple[float, float]:
    """Event thresholds (rad): by default onset at 30 %, return at 20 % of the way between the stops;
    `on_deg`/`off_deg` (--furl-on-deg/--furl-off-deg) override them, a given onset alone putting the
    return 10 % of the stops' span below it."""
    lo, hi = math.radians(values["furl_lower_deg"]), math.radians(values["furl_upper_deg"])
    on, off = lo + 0.3 * (hi - lo), lo + 0.2 * (hi - lo)
    if on_deg is not None:
        on = math.radians(on_deg)
    if off_deg is not None:
        off = math.radians(off_deg)
    elif on_deg is not None:
        off = on - 0.1 * math.radians(values["furl_upper_deg"] - values["furl_lower_deg"])
    return on, off


def furl_events(t: np.ndarray, furl: np.ndarray, seg_of: np.ndarray, on: float, off: float) -> list[tuple[float | None, float | None]]:
    """(onset, return) times of excursions above `on` back below `off`; None where not seen.

    Each segment starts from its first sample's state: a segment that starts furled has an event
    without an onset; one that ends furled, an event without a return.
    """
    events: list[tuple[float | None, float | None]] = []
    for sl in _segment_slices(seg_of):
        ts, fs = t[sl], furl[sl]
        if ts.size == 0:
            continue
        up = fs[0] >= on
        onset: float | None = None
        if up:
            events.append((None, None))
        for i in range(1, ts.size):
            if not up and fs[i] >= on:
                up = True
                onset = _cross(ts[i - 1], ts[i], fs[i - 1], fs[i], on)
                events.append((onset, None))
            elif up and fs[i] <= off:
                up = False
                events[-1] = (events[-1][0], _cross(ts[i - 1], ts[i], fs[i - 1], fs[i], off))
    return events


def _cross(t0, t1, f0, f1, level) -> float:
    if f1 == f0:
        return float(t1)
    return float(t0 + (level - f0) / (f1 - f0) * (t1 - t0))


def _error_stats(d: list[float]) -> dict[str, float] | None:
    if not d:
        return None
    a = np.asarray(d)
    return {"mean": float(a.mean()), "rms": float(np.sqrt(np.mean(a ** 2))), "max_abs": float(np.max(np.abs(a)))}


def match_events(meas: list, twin: list, window_s: float = DEFAULT_MATCH_WINDOW_S) -> dict[str, Any]:
    """Match onsets (nearest first, each used once, within window_s) and compare their returns."""
    mo = [(i, e[0]) for i, e in enumerate(meas) if e[0] is not None]
    to = [(j, e[0]) for j, e in enumerate(twin) if e[0] is not None]
    cands = sorted(((abs(tb - ta), i, j) for i, ta in mo for j, tb in to if abs(tb - ta) <= window_s))
    used_i, used_j, pairs = set(), set(), []
    for _, i, j in cands:
        if i in used_i or j in used_j:
            continue
        used_i.add(i)
        used_j.add(j)
        pairs.append((i, j))
    pairs.sort()
    on_err, ret_err, listing = [], [], []
    for i, j in pairs:
        a, b = meas[i], twin[j]
        on_err.append(b[0] - a[0])
        if a[1] is not None and b[1] is not None:
            ret_err.append(b[1] - a[1])
        listing.append({"measured_onset_s": finite_or_none(a[0]), "twin_onset_s": finite_or_none(b[0]),
                        "measured_return_s": finite_or_none(a[1]), "twin_return_s": finite_or_none(b[1])})
    return {"measured": len(mo), "twin": len(to), "matched": len(pairs), "missed": len(mo) - len(pairs),
            "extra": len(to) - len(pairs), "onset_error_s": _error_stats(on_err),
            "return_error_s": _error_stats(ret_err), "pairs": listing}


def smoothed_speed(t: np.ndarray, speed: np.ndarray, seg_of: np.ndarray, window_s: float = HYSTERESIS_WINDOW_S) -> np.ndarray:
    """Centred moving mean of the wind speed over window_s, within each segment."""
    out = np.empty_like(speed)
    for sl in _segment_slices(seg_of):
        ts, vs = t[sl], speed[sl]
        c = np.concatenate([[0.0], np.cumsum(0.5 * (vs[1:] + vs[:-1]) * np.diff(ts))])
        lo = np.clip(ts - 0.5 * window_s, ts[0], ts[-1])
        hi = np.clip(ts + 0.5 * window_s, ts[0], ts[-1])
        span = hi - lo
        val = (np.interp(hi, ts, c) - np.interp(lo, ts, c)) / np.where(span > 0, span, 1.0)
        out[sl] = np.where(span > 0, val, vs)
    return out


def hysteresis(t: np.ndarray, speed_s: np.ndarray, events: list) -> dict[str, Any]:
    """Mean smoothed wind speed at the onsets (v_enter) and returns (v_exit)."""
    on = [e[0] for e in events if e[0] is not None]
    off = [e[1] for e in events if e[1] is not None]
    v_on = np.interp(on, t, speed_s) if on else np.zeros(0)
    v_off = np.interp(off, t, speed_s) if off else np.zeros(0)
    return {"v_enter_mps": finite_or_none(v_on.mean()) if on else None, "v_exit_mps": finite_or_none(v_off.mean()) if off else None,
            "n_onsets": len(on), "n_returns": len(off)}


def hysteresis_loop(speed_s: np.ndarray, furl: np.ndarray, t: np.ndarray, seg_of: np.ndarray,
                    bins: np.ndarray) -> dict[str, np.ndarray]:
    """Mean furl angle per wind-speed bin, separately for rising and falling (smoothed) wind."""
    rising = np.zeros(t.size, dtype=bool)
    for sl in _segment_slices(seg_of):
        if t[sl].size > 1:
            rising[sl] = np.gradient(speed_s[sl], t[sl]) >= 0.0
    k = np.digitize(speed_s, bins) - 1
    out = {}
    for name, sel in (("rising", rising), ("falling", ~rising)):
        mean = np.full(bins.size - 1, np.nan)
        for b in range(bins.size - 1):
            s = sel & (k == b)
            if np.count_nonzero(s) >= 3:
                mean[b] = furl[s].mean()
        out[name] = mean
    return out


def metrics_for(m: MeasuredTrace, segments: Sequence[Segment], run: TwinRun, j: int = 0,
                max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, Any]:
    """Per-joint metrics of parameter set j (the yaw/furl part of the compare JSON)."""
    t = m.t[run.idx]
    step = segments[0].step
    yaw_m = np.unwrap(m.yaw)[run.idx]
    yaw_t = twin_yaw_unwrapped(m, segments, run, j)
    return {"yaw": joint_metrics(t, yaw_m, yaw_t, run.seg_of, step, max_lag_s),
            "furl": joint_metrics(t, m.furl[run.idx], run.furl[j], run.seg_of, step, max_lag_s)}


def load_metrics(rp: Replay, max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, Any]:
    """Thrust (N, the force along the shaft, frame rotor x) and rotor speed (rpm) of the twin against
    the record, where it has them: RMSE, bias, max |error|, correlation, lag, and the measured
    channel used (`MeasuredTrace.thrust_channel`: OpenFAST's aerodynamic RtAeroFxh when the output
    has it, since RotThrust adds the rotor's weight along the tilted shaft). None where it has not."""
    m, run = rp.trace, rp.run
    t = m.t[run.idx]
    step = rp.segments[0].step
    tw = rp.samples()
    out: dict[str, Any] = {"thrust": None, "rotor_speed": None}
    if m.thrust is not None and m.thrust_t is not None and m.thrust_t.size > 1:
        meas = np.interp(t, m.thrust_t, m.thrust[:, 0])
        r = trace_metrics(t, meas, tw["thrust"][:, 0], run.seg_of, step, angle=False, max_lag_s=max_lag_s)
        out["thrust"] = {"rmse_n": finite_or_none(r["rmse"]), "bias_n": finite_or_none(r["bias"]),
                         "max_abs_n": finite_or_none(r["max_abs"]), "corr": finite_or_none(r["corr"]),
                         "lag_s": finite_or_none(r["lag_s"]), "measured_mean_n": finite_or_none(np.mean(meas)),
                         "channel": m.thrust_channel}
    rs = m.rotor_speed[run.idx]
    if np.isfinite(rs).all():
        k = 30.0 / math.pi
        r = trace_metrics(t, rs * k, tw["rotor_speed"] * k, run.seg_of, step, angle=False, max_lag_s=max_lag_s)
        out["rotor_speed"] = {"rmse_rpm": finite_or_none(r["rmse"]), "bias_rpm": finite_or_none(r["bias"]),
                              "max_abs_rpm": finite_or_none(r["max_abs"]), "corr": finite_or_none(r["corr"]),
                              "lag_s": finite_or_none(r["lag_s"]), "measured_mean_rpm": finite_or_none(np.mean(rs * k))}
    return out


def against(rp: Replay, model: dict[str, np.ndarray] | None = None,
            max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, dict[str, float]]:
    """`trace_metrics` of yaw, furl (rad) and rotor speed (rad/s) on the replay's compared samples
    against its measured trace: of the twin (`model` None) or of `model` (those names at those
    samples, e.g. another code's trace through `MeasuredTrace.at`)."""
    m, run = rp.trace, rp.run
    model = rp.samples() if model is None else model
    t = m.t[run.idx]
    meas = {"yaw": np.unwrap(m.yaw)[run.idx], "furl": m.furl[run.idx], "rotor_speed": m.rotor_speed[run.idx]}
    return {k: trace_metrics(t, v, model[k], run.seg_of, rp.segments[0].step, angle=k != "rotor_speed",
                             max_lag_s=max_lag_s) for k, v in meas.items()}

