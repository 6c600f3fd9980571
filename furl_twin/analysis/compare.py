"""Twin vs instrumented turbine: replay a bag's measured wind through the twin and compare the joints.

The bag (project layout: /joint_states with joints yaw and furl, /wind, optionally /rotor/thrust)
is read with rosbags through `furl_twin.io.bag.open_bag`, by header stamps (log times if the
stamps are all zero). Each topic is cleaned and its defects counted, never hidden:
- out-of-order stamps are re-sorted, repeated stamps dropped (first kept), messages without a
  finite value for a needed joint or component dropped as missing;
- an interval longer than `max_gap_s` (default 5 median intervals) is a gap; shorter ones count
  their missing samples and are bridged linearly like any two neighbouring samples.
Gaps split the record into segments. In each segment the twin starts from the measured yaw and
furl (and their rates, and the rotor speed, when the bag has them; else rates fitted over the
first 0.25 s and a free rotor at its operating tip-speed ratio) and is driven on a uniform
grid of step h (the median joint interval, within [MIN_STEP_S, MAX_STEP_S]) by the measured wind,
held over each interval (`Twin.advance`) at its value interpolated at the interval's end: as in
the project's own bags (and averaging anemometer loggers), a wind sample stamped t describes the
interval that ends at t, so a bag the twin wrote replays exactly. Nothing is interpolated across
a gap; the twin is restarted after it.

Per joint: RMSE, bias (twin − measured), max |error|, Pearson correlation and the time lag that
maximises the cross-correlation (> 0: the twin is late). Errors are wrapped to (−180°, 180°];
correlation and lag use the unwrapped yaw. Furl events: an onset when the furl angle rises through
`on`, a return when it falls back through `off` (< on, a hysteresis band); measured and twin onsets
are matched within `match_window_s`. Hysteresis: the wind speed (a `HYSTERESIS_WINDOW_S` moving
mean) at onsets (v_enter) and returns (v_exit), and furl vs that wind for rising and falling wind.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from furl_twin.errors import BagError, FurlTwinError
from furl_twin.model.frames import wrap_angle
from furl_twin.sim.twin import Outputs, Twin, TurbineSpec

MIN_STEP_S = 0.002
MAX_STEP_S = 0.05
GAP_FACTOR = 5.0
MIN_SEGMENT_S = 1.0
HYSTERESIS_WINDOW_S = 2.0
DEFAULT_MAX_LAG_S = 10.0
DEFAULT_MATCH_WINDOW_S = 10.0
JOINTS = ("yaw", "furl")


class CompareError(FurlTwinError):
    """A bag cannot be compared (too short, no overlapping wind and joints, bad option)."""


# ---------------------------------------------------------------------------------- cleaning
@dataclass
class TopicQuality:
    """What was wrong with one topic and what was done about it."""

    topic: str
    messages: int
    used: int = 0
    out_of_order: int = 0
    duplicates: int = 0
    missing_values: int = 0
    missing_samples: int = 0
    gaps: list[tuple[float, float]] = field(default_factory=list)
    median_dt_s: float = math.nan
    time_source: str = "header"

    def as_dict(self) -> dict[str, Any]:
        return {"topic": self.topic, "messages": self.messages, "used": self.used,
                "out_of_order": self.out_of_order, "duplicates": self.duplicates,
                "missing_values": self.missing_values, "missing_samples": self.missing_samples,
                "gaps": [[round(a, 6), round(b, 6)] for a, b in self.gaps],
                "median_dt_s": _num(self.median_dt_s), "time_source": self.time_source}


def clean_series(topic: str, t: np.ndarray, values: np.ndarray, need: Sequence[int] | None = None,
                 max_gap_s: float | None = None, time_source: str = "header") -> tuple[np.ndarray, np.ndarray, TopicQuality]:
    """Sorted, de-duplicated samples with finite needed columns, and the quality report.

    values (n, k); `need` the columns that must be finite (default all). Gaps are intervals longer
    than `max_gap_s` (default GAP_FACTOR median intervals).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float).reshape(t.size, -1)
    q = TopicQuality(topic=topic, messages=int(t.size), time_source=time_source)
    if t.size:
        running = np.maximum.accumulate(t)
        q.out_of_order = int(np.count_nonzero(t[1:] < running[:-1]))
    cols = list(range(v.shape[1])) if need is None else list(need)
    good = np.isfinite(t) & np.all(np.isfinite(v[:, cols]), axis=1)
    q.missing_values = int(np.count_nonzero(~good))
    t, v = t[good], v[good]
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    if t.size > 1:
        keep = np.concatenate([[True], np.diff(t) > 0.0])
        q.duplicates = int(np.count_nonzero(~keep))
        t, v = t[keep], v[keep]
    q.used = int(t.size)
    if t.size > 1:
        d = np.diff(t)
        q.median_dt_s = float(np.median(d))
        limit = GAP_FACTOR * q.median_dt_s if max_gap_s is None else float(max_gap_s)
        big = np.flatnonzero(d > limit)
        q.gaps = [(float(t[i]), float(t[i + 1])) for i in big]
        small = d[(d <= limit) & (d > 1.5 * q.median_dt_s)]
        q.missing_samples = int(np.sum(np.rint(small / q.median_dt_s) - 1)) if small.size else 0
    return t, v, q


# ---------------------------------------------------------------------------------- measured data
@dataclass
class Measured:
    """A bag's measured traces, cleaned; times in s from `start_s` (absolute seconds of the bag's clock)."""

    path: str
    start_s: float
    t: np.ndarray  # joint sample times
    yaw: np.ndarray  # rad, as measured (may be wrapped)
    furl: np.ndarray
    yaw_rate: np.ndarray  # rad/s, NaN where the bag has none
    furl_rate: np.ndarray
    rotor_speed: np.ndarray  # rad/s, NaN where the bag has none
    wind_t: np.ndarray
    wind_xy: np.ndarray  # (k, 2) ENU m/s
    thrust_t: np.ndarray | None
    thrust: np.ndarray | None  # (k, 3) N in frame rotor
    quality: dict[str, TopicQuality]
    topics: dict[str, str]
    twin: dict[str, np.ndarray] | None = None  # a comparison bag's /twin/joint_states (t, yaw, furl, rotor_speed[, thrust_t, thrust])
    wind_z: np.ndarray | None = None  # (k,) vertical wind m/s (up), the /wind z
    recovered: list[dict[str, Any]] = field(default_factory=list)  # files salvaged because they were cut short (Bag.recovered_info)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0


def _stamp_choice(bag, read, topic: str, **kw):
    """Read with header stamps; fall back to log times when every stamp is zero."""
    out = read(topic, time="header", **kw)
    if out[0].size and not np.any(out[0]):
        return read(topic, time="log", **kw), "log"
    return out, "header"


def load_measured(path: str | Path, *, wind_topic: str = "/wind", joints_topic: str = "/joint_states",
                  yaw_joint: str = "yaw", furl_joint: str = "furl", thrust_topic: str = "/rotor/thrust",
                  max_gap_s: float | None = None, twin_topic: str = "/twin/joint_states") -> Measured:
    """Read and clean a bag of the project's layout (any form `open_bag` opens)."""
    from furl_twin.io.bag import open_bag

    bag = open_bag(path)
    try:
        recovered = bag.recovered_info()
        topics = bag.topics()
        for need in (joints_topic, wind_topic):
            if need not in topics:
                listing = ", ".join(f"{k} [{v}]" for k, v in topics.items()) or "none"
                raise BagError(f"bag {path} has no topic {need} (topics: {listing})")
        try:
            (tj, pos, vel, _), tsrc = _stamp_choice(bag, bag.read_joint_states, joints_topic,
                                                    joints=(yaw_joint, furl_joint, "rotor"))
            has_rotor = True
        except BagError:
            (tj, pos, vel, _), tsrc = _stamp_choice(bag, bag.read_joint_states, joints_topic,
                                                    joints=(yaw_joint, furl_joint))
            has_rotor = False
        (tw, vx, vy, vz), wsrc = _stamp_choice(bag, bag.read_wind3, wind_topic)
        thrust = None
        if thrust_topic in topics:
            (tt, force, _), thsrc = _stamp_choice(bag, bag.read_thrust, thrust_topic)
            thrust = (tt, force, thsrc)
        twin = None
        if twin_topic in topics and twin_topic != joints_topic:
            try:
                (tx, px, vx_, _), _ = _stamp_choice(bag, bag.read_joint_states, twin_topic, joints=("yaw", "furl", "rotor"))
            except BagError:
                (tx, px, vx_, _), _ = _stamp_choice(bag, bag.read_joint_states, twin_topic, joints=("yaw", "furl"))
            twin_thrust = "/twin" + thrust_topic
            tth = _stamp_choice(bag, bag.read_thrust, twin_thrust)[0][:2] if twin_thrust in topics else None
            twin = (tx, px, vx_, tth)
    finally:
        close = getattr(bag, "close", None)
        if close:
            close()
    if tj.size == 0:
        raise CompareError(f"bag {path}: topic {joints_topic} has no messages")
    if tw.size == 0:
        raise CompareError(f"bag {path}: topic {wind_topic} has no messages")
    rot = vel[:, 2] if has_rotor else np.full(tj.size, np.nan)
    jv = np.column_stack([pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], rot])
    starts = [float(np.nanmin(tj)), float(np.nanmin(tw))]
    start = min(starts)
    tj_c, jv_c, qj = clean_series(joints_topic, tj - start, jv, need=(0, 1), max_gap_s=max_gap_s, time_source=tsrc)
    tw_c, wv_c, qw = clean_series(wind_topic, tw - start, np.column_stack([vx, vy, vz]), max_gap_s=max_gap_s, time_source=wsrc)
    quality = {"joints": qj, "wind": qw}
    th_t = th = None
    if thrust is not None:
        th_t, th, qt = clean_series(thrust_topic, thrust[0] - start, thrust[1], max_gap_s=max_gap_s, time_source=thrust[2])
        quality["thrust"] = qt
    twin_d = None
    if twin is not None:
        rot = twin[2][:, 2] if twin[2].shape[1] > 2 else np.full(twin[0].size, np.nan)
        tx, px, _ = clean_series(twin_topic, twin[0] - start, np.column_stack([twin[1][:, :2], rot]), need=(0, 1),
                                 max_gap_s=max_gap_s)
        twin_d = {"t": tx, "yaw": px[:, 0], "furl": px[:, 1], "rotor_speed": px[:, 2]}
        if twin[3] is not None:
            tt, ff, _ = clean_series("/twin" + thrust_topic, twin[3][0] - start, twin[3][1], max_gap_s=max_gap_s)
            twin_d.update(thrust_t=tt, thrust=ff)
    if tj_c.size < 3:
        raise CompareError(f"bag {path}: topic {joints_topic} has {tj_c.size} usable {yaw_joint}/{furl_joint} samples (need >= 3)")
    if tw_c.size < 2:
        raise CompareError(f"bag {path}: topic {wind_topic} has {tw_c.size} usable samples (need >= 2)")
    return Measured(path=str(path), start_s=start, t=tj_c, yaw=jv_c[:, 0], furl=jv_c[:, 1], yaw_rate=jv_c[:, 2],
                    furl_rate=jv_c[:, 3], rotor_speed=jv_c[:, 4], wind_t=tw_c, wind_xy=wv_c[:, :2].copy(), thrust_t=th_t,
                    thrust=th, quality=quality, topics=topics, twin=twin_d, wind_z=wv_c[:, 2].copy(),
                    recovered=recovered)


def recovered_text(m: Measured) -> str:
    """One line saying that (and how much of) a bag was salvaged, or '' for a whole bag."""
    if not m.recovered:
        return ""
    parts = [f"{Path(r['file']).name}: {r['messages']} messages up to {r['until_s']:.1f} s from the bag's start "
             f"({r['bytes_read']} of {r['file_bytes']} bytes readable; {r['reason']})" for r in m.recovered]
    return (f"bag {m.path} was cut short (its writer did not close it) and was salvaged: " + "; ".join(parts)
            + f"; the record used ends at {m.duration_s:.1f} s")


# ---------------------------------------------------------------------------------- driving the twin
@dataclass
class Segment:
    """A gap-free stretch: the twin's grid, its held wind and the measured samples it is compared on."""

    start: float
    end: float
    step: float
    wind: np.ndarray  # (n, 3) ENU m/s held over interval i = [start + i step, start + (i + 1) step]
    idx: np.ndarray  # indices into Measured.t compared in this segment
    yaw0: float
    furl0: float
    yaw_rate0: float
    furl_rate0: float
    rotor_speed0: float | None

    @property
    def grid(self) -> np.ndarray:
        return self.start + self.step * np.arange(self.wind.shape[0] + 1)


def _intervals(gaps: Sequence[tuple[float, float]], lo: float, hi: float) -> list[tuple[float, float]]:
    """[lo, hi] minus the open gap intervals."""
    out, a = [], lo
    for g0, g1 in sorted(gaps):
        if g1 <= a or g0 >= hi:
            continue
        if g0 > a:
            out.append((a, g0))
        a = max(a, g1)
    if a < hi:
        out.append((a, hi))
    return out


def _rate0(t: np.ndarray, x: np.ndarray, given: float, span: float = 0.25) -> float:
    if math.isfinite(given):
        return float(given)
    sel = t <= t[0] + span
    if np.count_nonzero(sel) >= 3:
        return float(np.polyfit(t[sel] - t[0], x[sel], 1)[0])
    return 0.0


def step_for(m: Measured) -> float:
    """Twin output step: the median joint interval within [MIN_STEP_S, MAX_STEP_S]."""
    dt = m.quality["joints"].median_dt_s
    return float(min(MAX_STEP_S, max(MIN_STEP_S, dt if math.isfinite(dt) else MAX_STEP_S)))


def plan_segments(m: Measured, *, t_from: float | None = None, t_to: float | None = None,
                  step: float | None = None, min_segment_s: float = MIN_SEGMENT_S) -> tuple[list[Segment], list[tuple[float, float]]]:
    """Gap-free segments within [t_from, t_to] where both wind and joints exist; and the skipped ones."""
    h = step_for(m) if step is None else float(step)
    lo = max(m.t[0], m.wind_t[0], -math.inf if t_from is None else t_from)
    hi = min(m.t[-1], m.wind_t[-1], math.inf if t_to is None else t_to)
    gaps = list(m.quality["joints"].gaps) + list(m.quality["wind"].gaps)
    yaw_u = np.unwrap(m.yaw)
    segs, skipped = [], []
    for a, b in _intervals(gaps, lo, hi):
        i0 = int(np.searchsorted(m.t, a, side="left"))
        i1 = int(np.searchsorted(m.t, b, side="right"))
        if i1 - i0 < 3 or m.t[i1 - 1] - m.t[i0] < min_segment_s:
            skipped.append((float(a), float(b)))
            continue
        t0, t1 = float(m.t[i0]), float(m.t[i1 - 1])
        n = max(1, int(math.ceil((t1 - t0) / h - 1e-9)))
        ends = np.minimum(t0 + h * (np.arange(n) + 1.0), m.wind_t[-1])
        wz = m.wind_z if m.wind_z is not None else np.zeros(m.wind_t.size)
        wind = np.column_stack([np.interp(ends, m.wind_t, m.wind_xy[:, 0]), np.interp(ends, m.wind_t, m.wind_xy[:, 1]),
                                np.interp(ends, m.wind_t, wz)])
        tt = m.t[i0:i1]
        rot = m.rotor_speed[i0]
        segs.append(Segment(start=t0, end=t1, step=h, wind=wind, idx=np.arange(i0, i1),
                            yaw0=float(m.yaw[i0]), furl0=float(m.furl[i0]),
                            yaw_rate0=_rate0(tt, yaw_u[i0:i1], float(m.yaw_rate[i0])),
                            furl_rate0=_rate0(tt, m.furl[i0:i1], float(m.furl_rate[i0])),
                            rotor_speed0=float(rot) if math.isfinite(rot) else None))
    if not segs:
        raise CompareError(f"bag {m.path}: no stretch of at least {min_segment_s:g} s with both wind and joint samples "
                           f"between {lo:.3f} s and {hi:.3f} s")
    return segs, skipped


@dataclass
class TwinRun:
    """The twin over the segments for each parameter set: traces at the measured joint times."""

    idx: np.ndarray  # indices into Measured.t of the compared samples (all segments)
    seg_of: np.ndarray  # segment number of each compared sample
    yaw: np.ndarray  # (n_sets, N) rad, continuous
    furl: np.ndarray  # (n_sets, N)
    outputs: list[Outputs] | None = None  # per segment, grid outputs including t = start (kept for set 0)


def run_twin(spec: TurbineSpec, m: Measured, segments: Sequence[Segment], overrides: Sequence[dict] | None = None,
             keep_outputs: bool = False) -> TwinRun:
    """Drive a batch of twins (one per override dict, or one) over every segment from the measured state."""
    from furl_twin.sim.runner import initial_outputs

    n = 1 if not overrides else len(overrides)
    twin = Twin(spec, n, list(overrides) if overrides else None)
    ys, fs, outs = [], [], []
    for seg in segments:
        twin.reset()
        twin.t = seg.start
        twin.set_state(yaw=seg.yaw0, furl=seg.furl0, yaw_rate=seg.yaw_rate0, furl_rate=seg.furl_rate0,
                       rotor_speed=seg.rotor_speed0)
        if seg.rotor_speed0 is None and spec.values.get("rotor_model") == "free_speed":
            # no measured rotor speed: start the free rotor at its operating tip-speed ratio
            v0 = float(np.hypot(seg.wind[0, 0], seg.wind[0, 1]))
            twin.set_state(rotor_speed=spec.values["tsr"] * v0 / spec.values["R"])
        first = initial_outputs(twin, seg.wind[0])
        out = twin.advance(seg.wind, seg.step)
        grid = np.concatenate([first.t, out.t])
        yg = np.concatenate([first.data[:, :, 0], out.yaw], axis=0)
        fg = np.concatenate([first.data[:, :, 1], out.furl], axis=0)
        tm = m.t[seg.idx]
        ys.append(np.stack([np.interp(tm, grid, yg[:, j]) for j in range(n)]))
        fs.append(np.stack([np.interp(tm, grid, fg[:, j]) for j in range(n)]))
        if keep_outputs:
            outs.append(Outputs(t=grid, data=np.concatenate([first.data, out.data])[:, :1].copy(),
                                wind=np.concatenate([first.wind, out.wind])[:, :1].copy()))
    idx = np.concatenate([s.idx for s in segments])
    seg_of = np.concatenate([np.full(s.idx.size, k) for k, s in enumerate(segments)])
    return TwinRun(idx=idx, seg_of=seg_of, yaw=np.concatenate(ys, axis=1), furl=np.concatenate(fs, axis=1),
                   outputs=outs if keep_outputs else None)


# ---------------------------------------------------------------------------------- metrics
def _num(x) -> float | None:
    """JSON-safe float (None for NaN/inf)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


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


def joint_metrics(t: np.ndarray, meas: np.ndarray, twin: np.ndarray, seg_of: np.ndarray, step: float,
                  max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, float | None]:
    """RMSE, bias, max |error| (deg), correlation and lag (s) of one joint (radians in)."""
    err = np.atleast_1d(wrap_angle(twin - meas))
    ok = err.size > 0
    rmse = float(np.sqrt(np.mean(err ** 2))) if ok else math.nan
    corr = math.nan
    if ok and np.std(meas) > 1e-12 and np.std(twin) > 1e-12:
        corr = float(np.corrcoef(meas, twin)[0, 1])
    lag, _, _ = cross_correlation_lag(t, meas, twin, seg_of, step, max_lag_s)
    return {"rmse_deg": _num(math.degrees(rmse)), "bias_deg": _num(math.degrees(float(np.mean(err))) if ok else None),
            "max_abs_deg": _num(math.degrees(float(np.max(np.abs(err)))) if ok else None),
            "corr": _num(corr), "lag_s": _num(lag)}


def furl_thresholds(values: dict) -> tuple[float, float]:
    """Default event thresholds (rad): onset at 30 %, return at 20 % of the way between the stops."""
    lo, hi = math.radians(values["furl_lower_deg"]), math.radians(values["furl_upper_deg"])
    return lo + 0.3 * (hi - lo), lo + 0.2 * (hi - lo)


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
        listing.append({"measured_onset_s": _num(a[0]), "twin_onset_s": _num(b[0]),
                        "measured_return_s": _num(a[1]), "twin_return_s": _num(b[1])})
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
    return {"v_enter_mps": _num(v_on.mean()) if on else None, "v_exit_mps": _num(v_off.mean()) if off else None,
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


# ---------------------------------------------------------------------------------- the comparison
@dataclass
class Comparison:
    """Everything `furl-twin compare` reports, and what its figures and bag are drawn from."""

    measured: Measured
    spec: TurbineSpec
    segments: list[Segment]
    skipped: list[tuple[float, float]]
    run: TwinRun
    summary: dict[str, Any]
    wind_at_samples: np.ndarray  # (N, 3) wind (ENU, z up) at the compared samples
    speed_smoothed: np.ndarray
    events_measured: list
    events_twin: list
    thresholds: tuple[float, float]


def twin_yaw_unwrapped(m: Measured, segments: Sequence[Segment], run: TwinRun, j: int = 0) -> np.ndarray:
    """The twin's yaw on the branch of the unwrapped measured yaw (each segment starts on the measured value)."""
    yaw_u = np.unwrap(m.yaw)
    offset = np.concatenate([np.full(s.idx.size, yaw_u[s.idx[0]] - m.yaw[s.idx[0]]) for s in segments])
    return run.yaw[j] + offset


def metrics_for(m: Measured, segments: Sequence[Segment], run: TwinRun, j: int = 0,
                max_lag_s: float = DEFAULT_MAX_LAG_S) -> dict[str, Any]:
    """Per-joint metrics of parameter set j (the yaw/furl part of the compare JSON)."""
    t = m.t[run.idx]
    step = segments[0].step
    yaw_m = np.unwrap(m.yaw)[run.idx]
    yaw_t = twin_yaw_unwrapped(m, segments, run, j)
    return {"yaw": joint_metrics(t, yaw_m, yaw_t, run.seg_of, step, max_lag_s),
            "furl": joint_metrics(t, m.furl[run.idx], run.furl[j], run.seg_of, step, max_lag_s)}


def compare(m: Measured, spec: TurbineSpec, *, max_lag_s: float = DEFAULT_MAX_LAG_S,
            match_window_s: float = DEFAULT_MATCH_WINDOW_S, furl_on_deg: float | None = None,
            furl_off_deg: float | None = None) -> Comparison:
    """Run the twin over the bag and compute the compare summary (the `--json` object)."""
    segments, skipped = plan_segments(m)
    run = run_twin(spec, m, segments, keep_outputs=True)
    t = m.t[run.idx]
    summary: dict[str, Any] = metrics_for(m, segments, run, 0, max_lag_s)
    on, off = furl_thresholds(spec.values)
    if furl_on_deg is not None:
        on = math.radians(furl_on_deg)
    if furl_off_deg is not None:
        off = math.radians(furl_off_deg)
    elif furl_on_deg is not None:
        off = on - 0.1 * (math.radians(spec.values["furl_upper_deg"] - spec.values["furl_lower_deg"]))
    if off >= on:
        raise CompareError(f"--furl-off-deg {math.degrees(off):g} must be below the onset threshold {math.degrees(on):g} deg")
    ev_m = furl_events(t, m.furl[run.idx], run.seg_of, on, off)
    ev_t = furl_events(t, run.furl[0], run.seg_of, on, off)
    events = match_events(ev_m, ev_t, match_window_s)
    events = {"threshold_on_deg": math.degrees(on), "threshold_off_deg": math.degrees(off),
              "match_window_s": match_window_s, **events}
    wz = m.wind_z if m.wind_z is not None else np.zeros(m.wind_t.size)
    wind = np.column_stack([np.interp(t, m.wind_t, m.wind_xy[:, 0]), np.interp(t, m.wind_t, m.wind_xy[:, 1]),
                            np.interp(t, m.wind_t, wz)])
    speed_s = smoothed_speed(t, np.hypot(wind[:, 0], wind[:, 1]), run.seg_of)
    duration = float(sum(s.end - s.start for s in segments))
    summary.update({
        "n_samples": int(run.idx.size),
        "duration_s": duration,
        "events": events,
        "hysteresis": {"window_s": HYSTERESIS_WINDOW_S, "measured": hysteresis(t, speed_s, ev_m),
                       "twin": hysteresis(t, speed_s, ev_t)},
        "segments": [[round(s.start, 6), round(s.end, 6)] for s in segments],
        "skipped_segments": [[round(a, 6), round(b, 6)] for a, b in skipped],
        "data": {k: q.as_dict() for k, q in m.quality.items()},
        "twin_step_s": segments[0].step,
        "bag": m.path,
        "config": spec.source,
        "recovered": [dict(r) for r in m.recovered],
    })
    return Comparison(measured=m, spec=spec, segments=segments, skipped=skipped, run=run, summary=summary,
                      wind_at_samples=wind, speed_smoothed=speed_s, events_measured=ev_m, events_twin=ev_t,
                      thresholds=(on, off))


# ---------------------------------------------------------------------------------- outputs
REPORT_FILES = ("report.md", "compare_traces.png", "compare_hysteresis.png", "compare_xcorr.png",
                "compare.mcap", "compare.rrd", "compare.json")
MEASURED_COLOR, TWIN_COLOR, WIND_COLOR = "#1f77b4", "#ff7f0e", "#2ca02c"
PLOT_POINTS = 20000


def default_out_dir(bag: str | Path) -> Path:
    """Next to the bag: <bag name>_compare/."""
    p = Path(bag)
    return p.parent / f"{p.stem if p.suffix else p.name}_compare"


def twin_samples(c: Comparison) -> dict[str, np.ndarray]:
    """The twin's outputs at the compared samples: yaw, furl, rates, rotor speed, force in frame rotor."""
    t = c.measured.t[c.run.idx]
    cols = {}
    from furl_twin.sim.twin import OUT_NAMES

    names = ("yaw_rate", "furl_rate", "rotor_speed", "rotor_angle", "force_x", "force_y", "force_z",
             "yaw_moment", "furl_moment", "rotor_torque", "wake_deficit")
    for name in names:
        k = OUT_NAMES.index(name)
        parts = [np.interp(t[c.run.seg_of == i], out.t, out.data[:, 0, k]) for i, out in enumerate(c.run.outputs or [])]
        cols[name] = np.concatenate(parts)
    from furl_twin.model import geometry as geom
    from furl_twin.model.frames import rotor_frame

    f = np.column_stack([cols.pop("force_x"), cols.pop("force_y"), cols.pop("force_z")])
    cols["thrust"] = f @ rotor_frame(geom.from_values(c.spec.values).rotor_axis).T
    cols["yaw"] = twin_yaw_unwrapped(c.measured, c.segments, c.run)
    cols["furl"] = c.run.furl[0]
    return cols


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, int(math.ceil(n / PLOT_POINTS))))


def _shade_gaps(ax, c: Comparison) -> None:
    for (a, b) in _gap_spans(c):
        ax.axvspan(a, b, color="0.85", lw=0)


def _gap_spans(c: Comparison) -> list[tuple[float, float]]:
    spans, prev = [], None
    for s in c.segments:
        if prev is not None and s.start > prev:
            spans.append((prev, s.start))
        prev = s.end
    return spans


def plot_traces(c: Comparison, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m, run = c.measured, c.run
    t = m.t[run.idx]
    d = _decimate(t.size)
    tw = twin_samples(c)
    speed = np.hypot(c.wind_at_samples[:, 0], c.wind_at_samples[:, 1])
    from furl_twin.model.frames import heading_to_met_dir

    direction = heading_to_met_dir(np.arctan2(c.wind_at_samples[:, 1], c.wind_at_samples[:, 0]))
    yaw_m = np.degrees(np.unwrap(m.yaw)[run.idx])
    yaw_t = np.degrees(tw["yaw"])
    fig, ax = plt.subplots(5, 1, figsize=(11, 11), sharex=True, constrained_layout=True)
    ax[0].plot(t[d], speed[d], color=WIND_COLOR, lw=0.6, label="wind speed")
    ax[0].plot(t[d], c.speed_smoothed[d], color="k", lw=0.9, label=f"{HYSTERESIS_WINDOW_S:g} s mean")
    ax[0].set_ylabel("wind [m/s]")
    _min_span(ax[0], speed, 1.0)
    ax0b = ax[0].twinx()
    ax0b.plot(t[d], direction[d], color="0.5", lw=0.6, ls=":")
    ax0b.set_ylabel("direction [deg, from]", color="0.4")
    _min_span(ax0b, direction, 5.0)
    ax[0].legend(loc="upper left", fontsize=8)
    ax[1].plot(t[d], yaw_m[d], color=MEASURED_COLOR, lw=1.6, label="measured")
    ax[1].plot(t[d], yaw_t[d], color=TWIN_COLOR, lw=0.8, label="twin")
    ax[1].set_ylabel("yaw [deg]")
    ax[1].legend(loc="upper left", fontsize=8)
    ax[2].plot(t[d], np.degrees(m.furl[run.idx])[d], color=MEASURED_COLOR, lw=1.6, label="measured")
    ax[2].plot(t[d], np.degrees(tw["furl"])[d], color=TWIN_COLOR, lw=0.8, label="twin")
    on, off = c.thresholds
    ax[2].axhline(math.degrees(on), color="0.4", lw=0.6, ls="--")
    ax[2].axhline(math.degrees(off), color="0.6", lw=0.6, ls="--")
    ax[2].set_ylabel("furl [deg]")
    ax[2].legend(loc="upper left", fontsize=8)
    e_yaw = np.degrees(np.atleast_1d(wrap_angle(tw["yaw"] - np.unwrap(m.yaw)[run.idx])))
    e_furl = np.degrees(tw["furl"] - m.furl[run.idx])
    ax[3].plot(t[d], e_yaw[d], color="#9467bd", lw=0.7, label="yaw")
    ax[3].plot(t[d], e_furl[d], color="#8c564b", lw=0.7, label="furl")
    ax[3].axhline(0.0, color="0.5", lw=0.5)
    ax[3].set_ylabel("twin − measured [deg]")
    ax[3].legend(loc="upper left", fontsize=8)
    if m.thrust is not None and m.thrust_t is not None and m.thrust_t.size:
        ds = _decimate(m.thrust_t.size)
        ax[4].plot(m.thrust_t[ds], m.thrust[ds, 0], color=MEASURED_COLOR, lw=1.4, label="measured")
    ax[4].plot(t[d], tw["thrust"][d, 0], color=TWIN_COLOR, lw=0.7, label="twin")
    ax[4].set_ylabel("thrust [N]")
    ax[4].set_xlabel("time [s]")
    ax[4].legend(loc="upper left", fontsize=8)
    for a in ax:
        _shade_gaps(a, c)
        a.grid(alpha=0.3)
    s = c.summary
    fig.suptitle(f"{Path(m.path).name}: twin vs measured (yaw RMSE {_fmt(s['yaw']['rmse_deg'])} deg, "
                 f"furl RMSE {_fmt(s['furl']['rmse_deg'])} deg)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _min_span(ax, values: np.ndarray, span: float) -> None:
    """Keep the y range at least `span` wide, so a constant signal is not drawn as float noise."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and float(v.max() - v.min()) < span:
        mid = 0.5 * float(v.max() + v.min())
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def plot_hysteresis(c: Comparison, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m, run = c.measured, c.run
    t = m.t[run.idx]
    v = c.speed_smoothed
    d = _decimate(t.size)
    lo, hi = float(np.floor(v.min())), float(np.ceil(v.max()))
    bins = np.arange(lo, hi + 0.5, 0.5) if hi > lo else np.array([lo, lo + 1.0])
    centres = 0.5 * (bins[1:] + bins[:-1])
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    for name, furl, color, ev in (("measured", m.furl[run.idx], MEASURED_COLOR, c.summary["hysteresis"]["measured"]),
                                  ("twin", run.furl[0], TWIN_COLOR, c.summary["hysteresis"]["twin"])):
        ax.scatter(v[d], np.degrees(furl[d]), s=2, color=color, alpha=0.15, lw=0)
        loop = hysteresis_loop(v, furl, t, run.seg_of, bins)
        lw = 3.4 if name == "measured" else 1.6  # measured drawn wider, so it shows under an identical twin
        ax.plot(centres, np.degrees(loop["rising"]), color=color, lw=lw, label=f"{name}, wind rising")
        ax.plot(centres, np.degrees(loop["falling"]), color=color, lw=lw, ls="--", label=f"{name}, wind falling")
        for key, marker in (("v_enter_mps", ">"), ("v_exit_mps", "<")):
            if ev[key] is not None:
                ax.axvline(ev[key], color=color, lw=0.8, ls=":")
                ax.plot([ev[key]], [math.degrees(c.thresholds[0 if key == "v_enter_mps" else 1])], marker=marker,
                        color=color, ms=9)
    ax.set_xlabel(f"wind speed, {HYSTERESIS_WINDOW_S:g} s mean [m/s]")
    ax.set_ylabel("furl angle [deg]")
    ax.set_title("hysteresis: furl vs wind (markers: mean onset / return speed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_xcorr(c: Comparison, path: Path, max_lag_s: float = DEFAULT_MAX_LAG_S) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m, run = c.measured, c.run
    t = m.t[run.idx]
    step = c.segments[0].step
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    for name, meas, twin, color in (("yaw", np.unwrap(m.yaw)[run.idx], twin_yaw_unwrapped(m, c.segments, run), "#9467bd"),
                                    ("furl", m.furl[run.idx], run.furl[0], "#8c564b")):
        lag, lags, r = cross_correlation_lag(t, meas, twin, run.seg_of, step, max_lag_s)
        if lags.size:
            ax.plot(lags, r, color=color, label=f"{name} (lag {_fmt(lag, '.3f')} s)")
            if lag is not None:
                ax.axvline(lag, color=color, lw=0.8, ls=":")
    ax.set_xlabel("lag [s] (> 0: twin late)")
    ax.set_ylabel("normalised cross-correlation")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(x, spec: str = ".2f") -> str:
    return "n/a" if x is None else format(x, spec)


def write_bag(c: Comparison, path: Path) -> Path:
    """Measured and twin traces side by side on the compared samples' stamps (gaps stay gaps).

    /joint_states (measured), /twin/joint_states, /wind (the wind that drove the twin, at the
    samples), /twin/rotor/thrust and, when the bag had it, /rotor/thrust (measured, at the samples).
    """
    from furl_twin.io.bag import BagWriter, cdr

    m, run = c.measured, c.run
    t = m.t[run.idx]
    stamps = int(round(m.start_s * 1e9)) + np.rint(t * 1e9).astype(np.int64)
    tw = twin_samples(c)
    nan = np.full(t.size, np.nan)
    meas_js = cdr.joint_state_rows(stamps, ["yaw", "furl"], np.column_stack([m.yaw[run.idx], m.furl[run.idx]]),
                                   np.column_stack([m.yaw_rate[run.idx], m.furl_rate[run.idx]]),
                                   np.column_stack([nan, nan]))
    twin_js = cdr.joint_state_rows(stamps, ["yaw", "furl", "rotor"],
                                   np.column_stack([np.atleast_1d(wrap_angle(tw["yaw"])), tw["furl"], tw["rotor_angle"]]),
                                   np.column_stack([tw["yaw_rate"], tw["furl_rate"], tw["rotor_speed"]]),
                                   np.column_stack([tw["yaw_moment"], tw["furl_moment"], tw["rotor_torque"]]))
    wind = cdr.vector3_stamped_rows(stamps, np.ascontiguousarray(c.wind_at_samples), "world")
    # the layout of furl_twin.io.bag.layout: torque (Q_aero, 0, 0) about the rotor axis
    twin_th = cdr.wrench_stamped_rows(stamps, tw["thrust"], np.column_stack([tw["rotor_torque"], np.zeros((t.size, 2))]), "rotor")
    topics = [("/joint_states", "sensor_msgs/msg/JointState", meas_js), ("/twin/joint_states", "sensor_msgs/msg/JointState", twin_js),
              ("/wind", "geometry_msgs/msg/Vector3Stamped", wind), ("/twin/rotor/thrust", "geometry_msgs/msg/WrenchStamped", twin_th)]
    if m.thrust is not None and m.thrust_t is not None and m.thrust_t.size > 1:
        f = np.column_stack([np.interp(t, m.thrust_t, m.thrust[:, k]) for k in range(3)])
        topics.append(("/rotor/thrust", "geometry_msgs/msg/WrenchStamped", cdr.wrench_stamped_rows(stamps, f, None, "rotor")))
    if path.exists():
        path.unlink()
    with BagWriter(path) as w:
        for name, msgtype, _ in topics:
            w.add_topic(name, msgtype)
        w.write_rows([x[0] for x in topics], stamps, [x[2] for x in topics])
    return path


def write_rrd(c: Comparison, path: Path) -> Path:
    """The Rerun view of measured and twin side by side."""
    from furl_twin.io import rerun_export as rx

    m, run = c.measured, c.run
    t = m.t[run.idx]
    tw = twin_samples(c)
    rot = m.rotor_speed[run.idx]
    meas = rx.JointTrace(t, np.unwrap(m.yaw)[run.idx], m.furl[run.idx], rot if np.isfinite(rot).any() else None,
                         m.thrust_t, m.thrust)
    twin = rx.JointTrace(t, tw["yaw"], tw["furl"], tw["rotor_speed"], t, tw["thrust"])
    return rx.write_recording(path, c.spec.values, rx.WindTrace(m.wind_t, m.wind_xy), {"measured": meas, "twin": twin},
                              title=f"compare {Path(m.path).name}")


def report_markdown(c: Comparison, files: dict[str, str]) -> str:
    s = c.summary
    m = c.measured
    lines = [f"# Twin vs measured: {Path(m.path).name}", "",
             f"- bag: `{m.path}`", f"- config: `{c.spec.source}` ({c.spec.values.get('name', '')})",
             f"- compared: {s['n_samples']} joint samples over {s['duration_s']:.1f} s in {len(c.segments)} segment(s); "
             f"twin step {s['twin_step_s'] * 1e3:.1f} ms, started from the measured yaw/furl of each segment", ""]
    if m.recovered:
        lines += ["## Bag cut short", "", f"**{recovered_text(m)}.** Only what was recovered is compared.", ""]
    lines += ["## Joints", "", "| joint | RMSE [deg] | bias [deg] | max abs [deg] | corr | lag [s] |", "|---|---|---|---|---|---|"]
    for j in JOINTS:
        r = s[j]
        lines.append(f"| {j} | {_fmt(r['rmse_deg'])} | {_fmt(r['bias_deg'])} | {_fmt(r['max_abs_deg'])} | "
                     f"{_fmt(r['corr'], '.3f')} | {_fmt(r['lag_s'], '.3f')} |")
    e = s["events"]
    lines += ["", "Bias is twin − measured; lag > 0 means the twin is late.", "",
              "## Furl events", "",
              f"Onset when the furl angle rises through {e['threshold_on_deg']:.1f} deg, return when it falls back through "
              f"{e['threshold_off_deg']:.1f} deg; onsets matched within {e['match_window_s']:g} s.", "",
              f"- measured onsets {e['measured']}, twin onsets {e['twin']}, matched {e['matched']}, "
              f"missed by the twin {e['missed']}, extra in the twin {e['extra']}"]
    for key, label in (("onset_error_s", "onset"), ("return_error_s", "return")):
        st = e[key]
        if st:
            lines.append(f"- {label} timing (twin − measured): mean {st['mean']:.2f} s, rms {st['rms']:.2f} s, "
                         f"max abs {st['max_abs']:.2f} s")
    h = s["hysteresis"]
    lines += ["", "## Hysteresis", "", "| | v_enter [m/s] | v_exit [m/s] | onsets | returns |", "|---|---|---|---|---|"]
    for name in ("measured", "twin"):
        r = h[name]
        lines.append(f"| {name} | {_fmt(r['v_enter_mps'])} | {_fmt(r['v_exit_mps'])} | {r['n_onsets']} | {r['n_returns']} |")
    lines += ["", f"Wind speed: {h['window_s']:g} s centred moving mean.", "", "## Data quality", "",
              "| topic | messages | used | out of order | repeated stamps | missing values | missing samples | gaps | median dt [s] | time |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for q in s["data"].values():
        lines.append(f"| {q['topic']} | {q['messages']} | {q['used']} | {q['out_of_order']} | {q['duplicates']} | "
                     f"{q['missing_values']} | {q['missing_samples']} | {len(q['gaps'])} | {_fmt(q['median_dt_s'], '.4f')} | "
                     f"{q['time_source']} |")
    gaps = [g for q in s["data"].values() for g in q["gaps"]]
    if gaps:
        lines += ["", "Gaps (not interpolated across; the twin restarts from the measured state after each): " +
                  ", ".join(f"{a:.2f}–{b:.2f} s" for a, b in gaps[:20]) + (" …" if len(gaps) > 20 else "")]
    if s["skipped_segments"]:
        lines.append("Skipped (shorter than %g s): " % MIN_SEGMENT_S +
                     ", ".join(f"{a:.2f}–{b:.2f} s" for a, b in s["skipped_segments"][:20]))
    lines += ["", "## Figures", ""]
    for key, title in (("traces", "Traces"), ("hysteresis", "Hysteresis"), ("xcorr", "Cross-correlation")):
        if key in files:
            lines.append(f"![{title}]({Path(files[key]).name})")
            lines.append("")
    if "bag" in files or "rrd" in files:
        lines += ["## Side by side", ""]
        if "bag" in files:
            lines.append(f"- `{Path(files['bag']).name}`: /joint_states (measured), /twin/joint_states, /wind, "
                         "/twin/rotor/thrust (and /rotor/thrust) on the compared samples' stamps")
        if "rrd" in files:
            lines.append(f"- `{Path(files['rrd']).name}`: Rerun view (`rerun {Path(files['rrd']).name}`)")
    return "\n".join(lines) + "\n"


def write_outputs(c: Comparison, out_dir: str | Path, *, figures: bool = True, bag: bool = True,
                  rrd: bool = True) -> dict[str, str]:
    """Report (Markdown + PNGs), the side-by-side bag and .rrd, and the JSON summary in out_dir.

    A full or read-only disk is one CompareError line; the files written before it stay intact."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CompareError(f"--out {out}: cannot create the folder ({e.strerror})") from None
    try:
        return _write_outputs(c, out, figures, bag, rrd)
    except OSError as e:  # a full or read-only disk: the files written before stay as they are
        raise CompareError(f"--out {out}: cannot write {Path(e.filename).name if e.filename else 'the outputs'} "
                           f"({e.strerror or e})") from None


def _write_outputs(c: Comparison, out: Path, figures: bool, bag: bool, rrd: bool) -> dict[str, str]:
    import json

    files: dict[str, str] = {}
    if figures:
        plot_traces(c, out / "compare_traces.png")
        plot_hysteresis(c, out / "compare_hysteresis.png")
        plot_xcorr(c, out / "compare_xcorr.png")
        files.update(traces=str(out / "compare_traces.png"), hysteresis=str(out / "compare_hysteresis.png"),
                     xcorr=str(out / "compare_xcorr.png"))
    if bag:
        files["bag"] = str(write_bag(c, out / "compare.mcap"))
    if rrd:
        files["rrd"] = str(write_rrd(c, out / "compare.rrd"))
    (out / "report.md").write_text(report_markdown(c, files))
    files["report"] = str(out / "report.md")
    c.summary["outputs"] = files
    (out / "compare.json").write_text(json.dumps(c.summary, indent=1, allow_nan=False))
    files["json"] = str(out / "compare.json")
    return files
