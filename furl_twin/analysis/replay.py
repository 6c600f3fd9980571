"""One replay: the twin driven by a measured trace's wind from the trace's own state.

The record is split at its gaps into segments (`plan_segments`). In each the twin starts from the
measured yaw and furl (and their rates, and the rotor speed, when the trace has them; else rates
fitted over the first 0.25 s and a free rotor at its operating tip-speed ratio) and is driven on a
uniform grid of step h (the median joint interval, within [MIN_STEP_S, MAX_STEP_S]) by the measured
wind, held over each interval (`Twin.advance`) at its value interpolated at the interval's end: as
in the project's own bags (and averaging anemometer loggers), a wind sample stamped t describes the
interval that ends at t, so a bag the twin wrote replays exactly. Nothing is interpolated across a
gap; the twin is restarted after it. The twin's traces are then read at the measured sample times.

`wind=`: a WindSource (`compare --wind SPEC`) drives the twin instead of the trace's wind, sampled
at the same interval ends: its hub wind (3 channels) for a uniform source, and for a spatial one
its `linear_field` about the hub point (0, 0, hub_height) over the rotor radius (12 channels,
`FIELD_CHANNELS`); a sampled field (a `.bts`, `WindSource.sampled`) also gives the tail fin the field's
value at its own point (sim/fin_wind.py). The trace's own wind and its gaps then play no part.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from furl_twin import schema
from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.io.bag import layout
from furl_twin.sim import fin_wind
from furl_twin.sim.twin import OUT_NAMES, Outputs, Twin, TurbineSpec
from furl_twin.wind import WindSource

MIN_STEP_S = 0.002
MAX_STEP_S = 0.05
MIN_SEGMENT_S = 1.0


@dataclass
class Segment:
    """A gap-free stretch: the twin's grid, its held wind and the measured samples it is compared on."""

    start: float
    end: float
    step: float
    wind: np.ndarray  # (n, 3) ENU m/s held over interval i = [start + i step, start + (i + 1) step]; (n, 12) from a field
    idx: np.ndarray  # indices into MeasuredTrace.t compared in this segment
    yaw0: float
    furl0: float
    yaw_rate0: float
    furl_rate0: float
    rotor_speed0: float | None
    field: WindSource | None = None  # a sampled field (WindSource.sampled): the fin reads it at its own point
    wind_t: np.ndarray | None = None  # the times `wind` was sampled at (interval ends), with `field`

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


def step_for(m: MeasuredTrace) -> float:
    """Twin output step: the median joint interval within [MIN_STEP_S, MAX_STEP_S]."""
    dt = m.quality["joints"].median_dt_s
    return float(min(MAX_STEP_S, max(MIN_STEP_S, dt if math.isfinite(dt) else MAX_STEP_S)))


def held_wind(source: WindSource, ends: np.ndarray, spec: TurbineSpec) -> np.ndarray:
    """A source's wind at interval ends as `Twin.advance` takes it: (n, 3) hub wind, or for a spatial
    source its linear field about the hub point over the rotor, (n, FIELD_CHANNELS)."""
    if source.spatial:
        hub = (0.0, 0.0, float(spec.values["hub_height"]))
        return source.linear_field(ends, hub, float(spec.values["R"]))
    return np.asarray(source.velocity3(ends), dtype=np.float64).reshape(-1, 3)


def plan_segments(m: MeasuredTrace, *, t_from: float | None = None, t_to: float | None = None,
                  step: float | None = None, min_segment_s: float = MIN_SEGMENT_S,
                  wind: WindSource | None = None, spec: TurbineSpec | None = None) -> tuple[list[Segment], list[tuple[float, float]]]:
    """Gap-free segments within [t_from, t_to] where both wind and joints exist; and the skipped ones.
    With `wind` (and the `spec` it is sampled for) the wind is that source's, not the trace's."""
    h = step_for(m) if step is None else float(step)
    wind_t = m.wind_t if wind is None else np.array([-math.inf, math.inf])
    lo = max(m.t[0], wind_t[0], -math.inf if t_from is None else t_from)
    hi = min(m.t[-1], wind_t[-1], math.inf if t_to is None else t_to)
    gaps = list(m.quality["joints"].gaps) + (list(m.quality["wind"].gaps) if wind is None else [])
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
        ends = np.minimum(t0 + h * (np.arange(n) + 1.0), wind_t[-1])
        held = (np.column_stack([np.interp(ends, m.wind_t, m.wind[:, k]) for k in range(3)]) if wind is None
                else held_wind(wind, ends, spec))
        tt = m.t[i0:i1]
        rot = m.rotor_speed[i0]
        segs.append(Segment(start=t0, end=t1, step=h, wind=held, idx=np.arange(i0, i1),
                            yaw0=float(m.yaw[i0]), furl0=float(m.furl[i0]),
                            yaw_rate0=_rate0(tt, yaw_u[i0:i1], float(m.yaw_rate[i0])),
                            furl_rate0=_rate0(tt, m.furl[i0:i1], float(m.furl_rate[i0])),
                            rotor_speed0=float(rot) if math.isfinite(rot) else None,
                            field=wind if wind is not None and fin_wind.sampled(wind) else None, wind_t=ends))
    if not segs:
        raise CompareError(f"{m.label}: no stretch of at least {min_segment_s:g} s with both wind and joint samples "
                           f"between {lo:.3f} s and {hi:.3f} s")
    return segs, skipped


@dataclass
class TwinRun:
    """The twin over the segments for each parameter set: traces at the measured joint times."""

    idx: np.ndarray  # indices into MeasuredTrace.t of the compared samples (all segments)
    seg_of: np.ndarray  # segment number of each compared sample
    yaw: np.ndarray  # (n_sets, N) rad, continuous
    furl: np.ndarray  # (n_sets, N)
    outputs: list[Outputs] | None = None  # per segment, grid outputs including t = start (kept for set 0)


def run_twin(spec: TurbineSpec, m: MeasuredTrace, segments: Sequence[Segment], overrides: Sequence[dict] | None = None,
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
        if seg.rotor_speed0 is None and "rotor_speed" in schema.dofs(spec.values):
            # no measured rotor speed: start the free rotor at its operating tip-speed ratio
            v0 = float(np.hypot(seg.wind[0, 0], seg.wind[0, 1]))
            twin.set_state(rotor_speed=spec.values["tsr"] * v0 / spec.values["R"])
        first = initial_outputs(twin, seg.wind[0])
        out = (twin.advance(seg.wind, seg.step) if seg.field is None
               else fin_wind.advance(twin, seg.field, seg.wind_t, seg.step, seg.wind))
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


def twin_yaw_unwrapped(m: MeasuredTrace, segments: Sequence[Segment], run: TwinRun, j: int = 0) -> np.ndarray:
    """The twin's yaw on the branch of the unwrapped measured yaw (each segment starts on the measured value)."""
    yaw_u = np.unwrap(m.yaw)
    offset = np.concatenate([np.full(s.idx.size, yaw_u[s.idx[0]] - m.yaw[s.idx[0]]) for s in segments])
    return run.yaw[j] + offset


def twin_samples(spec: TurbineSpec, m: MeasuredTrace, segments: Sequence[Segment], run: TwinRun) -> dict[str, np.ndarray]:
    """The twin's outputs (set 0) at the compared samples: yaw (unwrapped measured branch), furl,
    rates, rotor speed and angle, moments, torque, force in frame rotor ("thrust", (N, 3))."""
    from furl_twin.model import geometry as geom
    from furl_twin.model.frames import rotor_frame

    t = m.t[run.idx]
    cols = {}
    for name in dict.fromkeys(layout.POSITION[2:] + layout.VELOCITY + layout.EFFORT + layout.FORCE):
        k = OUT_NAMES.index(name)
        parts = [np.interp(t[run.seg_of == i], out.t, out.data[:, 0, k]) for i, out in enumerate(run.outputs or [])]
        cols[name] = np.concatenate(parts)
    f = np.column_stack([cols.pop(name) for name in layout.FORCE])
    cols["thrust"] = f @ rotor_frame(geom.from_values(spec.values).rotor_axis).T
    cols["yaw"] = twin_yaw_unwrapped(m, segments, run)
    cols["furl"] = run.furl[0]
    return cols


@dataclass
class Replay:
    """The twin (one parameter set) over a trace: its segments, the skipped stretches, the run."""

    spec: TurbineSpec
    trace: MeasuredTrace
    segments: list[Segment]
    skipped: list[tuple[float, float]]
    run: TwinRun

    def samples(self) -> dict[str, np.ndarray]:
        """`twin_samples` of this replay."""
        return twin_samples(self.spec, self.trace, self.segments, self.run)


#: twin seconds above which a replay says what it does (at several thousand times real time, a
#: second or more of work; shorter replays finish before a line would help)
ANNOUNCED_S = 3600.0


def replay(spec: TurbineSpec, trace: MeasuredTrace, *, t_from: float | None = None, t_to: float | None = None,
           step: float | None = None, wind: WindSource | None = None) -> Replay:
    """Plan the segments of `trace` and drive the twin of `spec` over them (grid outputs kept);
    `wind`: a source that replaces the trace's wind (module doc)."""
    from contextlib import nullcontext

    from furl_twin.io.progress import phase

    segments, skipped = plan_segments(trace, t_from=t_from, t_to=t_to, step=step, wind=wind, spec=spec)
    seconds = sum(s.end - s.start for s in segments)
    said = phase(f"replaying the twin over {seconds:.1f} s of the wind of {trace.label} ({len(segments)} segment(s))")
    with said if seconds > ANNOUNCED_S else nullcontext():
        run = run_twin(spec, trace, segments, keep_outputs=True)
    return Replay(spec=spec, trace=trace, segments=segments, skipped=skipped, run=run)
