"""The monitor: the twin beside the turbine, tracking it (analysis.observer), judging its health
(analysis.health), one measurement at a time, offline over a bag or live (the ROS node feeds the
same `Monitor.push`).

A measurement is (t, wind, yaw, furl, rotor speed): the wind is held from the previous
measurement over the interval to this one (as the twin holds it, Twin.advance), the observer
predicts and corrects, the health detectors take the residual and the hypotheses' errors.
Estimates at every sample: the rotor-effective wind speed, the thrust and the tail hinge moment
(the twin's loads at the estimate, Twin.loads).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from furl_twin.analysis.cases import AnalysisError
from furl_twin.analysis.health import CHANNELS, CLIP, ERROR_OVER_WARN, ERROR_PER_DAY, HORIZON_MARGIN, WARN_PER_DAY, Alarm, \
    Health, Thresholds, hypothesis_overrides, tail_limit
from furl_twin.analysis.observer import ObserverTuning, Step, TrackingObserver
from furl_twin.analysis.trace import MeasuredTrace, finite_or_none
from furl_twin.errors import BagError
from furl_twin.sim.twin import TurbineSpec

STALE_FACTOR = 5.0  # a topic silent for this many median intervals (and at least STALE_MIN_S) is stale
STALE_MIN_S = 0.5


@dataclass
class Sample:
    """One measurement's outcome: the residual (measured − twin: rad, rad, rad/s), the twin's state
    (the estimate, the twin's NX columns), the estimates and the health level."""

    t: float
    residual: np.ndarray
    state: np.ndarray
    wind_speed: float
    wind_sigma: float
    thrust: float
    hinge_moment: float
    level: str
    shear: float = 0.0


class Monitor:
    """Observer and health for the turbine of `spec` (thresholds: learned, else Thresholds.default())."""

    def __init__(self, spec: TurbineSpec, thresholds: Thresholds | None = None, tuning: ObserverTuning | None = None):
        self.spec = spec
        self.thresholds = thresholds or Thresholds.default()
        hyp = hypothesis_overrides(spec.values, (tuning or ObserverTuning()).seized_furl_coulomb)
        self.observer = TrackingObserver(spec, tuning, hypotheses=hyp)
        self.health = Health(self.thresholds, list(hyp))
        self.t_last = math.nan
        self.wind_last = np.zeros(3)
        self._pending = (math.nan, math.nan)

    @property
    def alarms(self) -> list[Alarm]:
        return self.health.alarms

    def push(self, t: float, wind3: np.ndarray, yaw: float, furl: float, rotor_speed: float = math.nan) -> Sample | None:
        """One measurement at t (s); `wind3` the wind measured at t (ENU m/s), used from t on.
        None for the first (it starts the observer). `track` then `assess`."""
        st = self.track(t, wind3, yaw, furl, rotor_speed)
        return None if st is None else self.assess(st)

    def track(self, t: float, wind3: np.ndarray, yaw: float, furl: float, rotor_speed: float = math.nan) -> Step | None:
        """The observer's part of `push`: the stuck-sensor checks, then the filter's prediction and
        correction; its Step holds the residual (`innovation`). None for the first measurement."""
        w = np.asarray(wind3, dtype=float)
        y = np.array([yaw, furl, rotor_speed, math.hypot(w[0], w[1])])
        stuck = self.health.sensors(t, y[:3])
        for c in stuck:
            y[CHANNELS.index(c)] = math.nan
        ob = self.observer
        if not ob.started:
            ob.start(y, w)
            self.t_last, self.wind_last = t, w
            return None
        dt = t - self.t_last
        if not dt > 0.0:
            raise AnalysisError(f"measurement at t = {t:.6f} s is not after the previous one ({self.t_last:.6f} s)")
        st = self.observer.step(dt, self.wind_last, y)
        self._pending = (t, dt)
        self.t_last, self.wind_last = t, w
        return st

    def assess(self, st: Step) -> Sample:
        """The rest of `push` for the Step `track` returned: the health detectors and the estimated loads."""
        t, dt = self._pending
        self.health.update(t, dt, st.innovation, st.hyp_error, float(st.state[1]), st.spread, st.wind_speed)
        ld = self.observer.loads()
        return Sample(t=t, residual=st.innovation, state=st.state, wind_speed=st.wind_speed, wind_sigma=st.wind_sigma,
                      thrust=ld["thrust"], hinge_moment=ld["furl_moment"], level=self.health.current_level(),
                      shear=st.shear)


# ---------------------------------------------------------------------------------- offline
def read_trace(path: str | Path, **topics: str) -> MeasuredTrace:
    """A measured bag for the monitor: MeasuredTrace.from_bag, refusing stamps that go backwards or
    repeat (the monitor runs in step with them: a clock that does either is a broken recorder)."""
    m = MeasuredTrace.from_bag(path, **topics)
    for key, q in m.quality.items():
        if key not in ("joints", "wind"):
            continue
        if q.out_of_order:
            raise BagError(f"bag {path}: topic {q.topic}: {q.out_of_order} header stamps go backwards "
                           "(the monitor needs them in order)")
        if q.duplicates:
            raise BagError(f"bag {path}: topic {q.topic}: {q.duplicates} header stamps repeat the previous one "
                           "(a frozen clock)")
    return m


def _stale(m: MeasuredTrace) -> list[Alarm]:
    """A WARN per stretch in which a topic fell silent (longer than STALE_FACTOR median intervals)."""
    out = []
    for key, t in (("joints", m.t), ("wind", m.wind_t)):
        q = m.quality[key]
        if t.size < 2:
            continue
        limit = max(STALE_MIN_S, STALE_FACTOR * q.median_dt_s)
        d = np.diff(t)
        for i in np.flatnonzero(d > limit):
            out.append(Alarm(float(t[i]), "WARN", "STALE_DATA",
                             f"topic {q.topic} silent for {d[i]:.2f} s from t = {t[i]:.2f} s (the twin held its last value)"))
    return out


@dataclass
class MonitorRun:
    """A monitor run over a record: the samples as arrays, the alarms and the monitor."""

    t: np.ndarray
    residual: np.ndarray  # (k, 3)
    state: np.ndarray  # (k, NX)
    wind_speed: np.ndarray
    thrust: np.ndarray
    hinge_moment: np.ndarray
    shear: np.ndarray
    alarms: list[Alarm]
    monitor: Monitor
    trace: MeasuredTrace

    def summary(self) -> dict[str, Any]:
        """The `monitor --json` object: alarms, residual statistics (degrees, rpm), estimates."""
        res = {}
        scale = {"yaw": (math.degrees(1.0), "yaw_deg"), "furl": (math.degrees(1.0), "furl_deg"),
                 "rotor_speed": (30.0 / math.pi, "rotor_speed_rpm")}
        win = self.monitor.health.window_stats()
        for i, c in enumerate(CHANNELS):
            k, key = scale[c]
            r = self.residual[:, i]
            r = r[np.isfinite(r)]
            w = win[c]
            res[key] = {"rms": finite_or_none(k * math.sqrt(np.mean(r * r))) if r.size else None,
                        "mean": finite_or_none(k * np.mean(r)) if r.size else None,
                        "max_abs": finite_or_none(k * np.max(np.abs(r))) if r.size else None,
                        "last_window_rms": None if w["rms"] is None else finite_or_none(k * w["rms"]),
                        "last_window_mean": None if w["mean"] is None else finite_or_none(k * w["mean"])}
        est = {}
        for key, v in (("wind_speed_mps", self.wind_speed), ("thrust_n", self.thrust),
                       ("tail_hinge_moment_nm", self.hinge_moment), ("horizontal_shear_per_s", self.shear)):
            est[key] = {"mean": finite_or_none(np.mean(v)) if v.size else None,
                        "max": finite_or_none(np.max(v)) if v.size else None,
                        "final": finite_or_none(v[-1]) if v.size else None}
        levels = [a.level for a in self.alarms]
        return {"bag": self.trace.path, "duration_s": self.trace.duration_s, "samples": int(self.t.size),
                "level": "ERROR" if "ERROR" in levels else "WARN" if "WARN" in levels else "OK",
                "alarms": [a.as_dict() for a in self.alarms], "residual": res, "estimates": est,
                "thresholds": self.monitor.thresholds.learned_from}


def run_trace(spec: TurbineSpec, m: MeasuredTrace, thresholds: Thresholds | None = None,
              tuning: ObserverTuning | None = None, on_sample: Callable[[Sample], None] | None = None) -> MonitorRun:
    """The monitor over a measured record, as fast as it goes (times from its first message)."""
    mon = Monitor(spec, thresholds, tuning)
    k = m.t.size
    iw = np.clip(np.searchsorted(m.wind_t, m.t, side="right") - 1, 0, m.wind_t.size - 1)
    wind = m.wind[iw]
    out_t, res, st, ws, th, hm, sh = [], [], [], [], [], [], []
    for i in range(k):
        s = mon.push(float(m.t[i]), wind[i], float(m.yaw[i]), float(m.furl[i]), float(m.rotor_speed[i]))
        if s is None:
            continue
        out_t.append(s.t)
        res.append(s.residual)
        st.append(s.state)
        ws.append(s.wind_speed)
        th.append(s.thrust)
        hm.append(s.hinge_moment)
        sh.append(s.shear)
        if on_sample is not None:
            on_sample(s)
    alarms = sorted(_stale(m) + mon.alarms, key=lambda a: a.t_s)
    nx = mon.observer.x.size
    return MonitorRun(t=np.array(out_t), residual=np.array(res).reshape(-1, 3), state=np.array(st).reshape(-1, nx),
                      wind_speed=np.array(ws), thrust=np.array(th), hinge_moment=np.array(hm), shear=np.array(sh), alarms=alarms,
                      monitor=mon, trace=m)


def learn(spec: TurbineSpec, m: MeasuredTrace, tuning: ObserverTuning | None = None, config: str = "") -> Thresholds:
    """Thresholds from a healthy record: a first pass learns the healthy twin's error variances and
    the sensors' longest repeats, a second the CUSUMs' excursion peaks with them; the WARN and ERROR
    limits are those a healthy turbine exceeds WARN_PER_DAY and ERROR_PER_DAY times a day (health.tail_limit),
    a WARN limit more than what one horizon of evidence at the clip adds (HORIZON_MARGIN × CLIP × horizon_s:
    the open-loop twins can part from a healthy turbine for one horizon in a gust the filter's wind lags,
    on top of what the CUSUM held before; a fault outlasts a re-synchronisation), the ERROR limit at least ERROR_OVER_WARN times the WARN one (so the
    two levels say different things)."""
    first = run_trace(spec, m, Thresholds.default(), tuning)
    th = first.monitor.health.learned(m.path, m.duration_s, config)
    th.cusum_warn = th.cusum_error = th.residual_warn = th.residual_error = math.inf
    h = run_trace(spec, m, th, tuning).monitor.health
    th.healthy_max_cusum, th.healthy_max_residual_cusum = h.g_max, h.g0_max
    peaks, d = h.excursion_peaks(), max(m.duration_s, 1.0)
    horizon = (tuning or ObserverTuning()).horizon_s
    for key, name in (("fault", "cusum"), ("residual", "residual")):
        warn = max(tail_limit(peaks[key], d, WARN_PER_DAY), HORIZON_MARGIN * CLIP * horizon)
        setattr(th, f"{name}_warn", warn)
        setattr(th, f"{name}_error", max(tail_limit(peaks[key], d, ERROR_PER_DAY), ERROR_OVER_WARN * warn))
    return th
