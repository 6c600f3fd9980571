"""Twin vs instrumented turbine: `furl-twin compare`, one pipeline in four modules.

- furl_twin.analysis.trace: `MeasuredTrace`, a record from a bag, an OpenFAST or FAST v7 output,
  cleaned and its defects counted;
- furl_twin.analysis.replay: the twin driven by the trace's wind from its measured state;
- furl_twin.analysis.metrics: errors, correlation and lag, furl events, hysteresis;
- furl_twin.analysis.report: the Markdown report, figures, side-by-side bag and .rrd, the JSON;
- furl_twin.analysis.ensemble (`--ensemble N`): the twin in N fields through the record's hub wind, its bands.

`compare` joins the first three into a `Comparison` (its `summary` is the `--json` object).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from furl_twin.analysis.metrics import (DEFAULT_MATCH_WINDOW_S, DEFAULT_MAX_LAG_S, HYSTERESIS_WINDOW_S,
                                        furl_events, furl_thresholds, hysteresis, load_metrics, match_events,
                                        metrics_for, smoothed_speed)
from furl_twin.analysis.replay import Segment, TwinRun, replay
from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.sim.twin import TurbineSpec
from furl_twin.wind import WindSource


@dataclass
class Comparison:
    """Everything `furl-twin compare` reports, and what its figures and bag are drawn from."""

    measured: MeasuredTrace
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
    ensemble: Any = None  # analysis.ensemble.Ensemble of `compare --ensemble N`, or None


def compare(m: MeasuredTrace, spec: TurbineSpec, *, max_lag_s: float = DEFAULT_MAX_LAG_S,
            match_window_s: float = DEFAULT_MATCH_WINDOW_S, furl_on_deg: float | None = None,
            furl_off_deg: float | None = None, wind: WindSource | None = None) -> Comparison:
    """Run the twin over the bag and compute the compare summary (the `--json` object); `wind`
    (`compare --wind SPEC`) drives the twin instead of the bag's wind, and its hub wind is the one reported."""
    rp = replay(spec, m, wind=wind)
    segments, skipped, run = rp.segments, rp.skipped, rp.run
    t = m.t[run.idx]
    summary: dict[str, Any] = metrics_for(m, segments, run, 0, max_lag_s)
    summary.update(load_metrics(rp, max_lag_s))
    on, off = furl_thresholds(spec.values, furl_on_deg, furl_off_deg)
    if off >= on:
        raise CompareError(f"--furl-off-deg {math.degrees(off):g} must be below the onset threshold {math.degrees(on):g} deg")
    ev_m = furl_events(t, m.furl[run.idx], run.seg_of, on, off)
    ev_t = furl_events(t, run.furl[0], run.seg_of, on, off)
    events = match_events(ev_m, ev_t, match_window_s)
    events = {"threshold_on_deg": math.degrees(on), "threshold_off_deg": math.degrees(off),
              "match_window_s": match_window_s, **events}
    if wind is None:
        wind_at = np.column_stack([np.interp(t, m.wind_t, m.wind[:, k]) for k in range(3)])
    else:
        wind_at = np.asarray(wind.velocity3(t), dtype=np.float64).reshape(-1, 3)
    speed_s = smoothed_speed(t, np.hypot(wind_at[:, 0], wind_at[:, 1]), run.seg_of)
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
    if wind is not None:
        summary["wind"] = wind.describe()
    return Comparison(measured=m, spec=spec, segments=segments, skipped=skipped, run=run, summary=summary,
                      wind_at_samples=wind_at, speed_smoothed=speed_s, events_measured=ev_m, events_twin=ev_t,
                      thresholds=(on, off))
