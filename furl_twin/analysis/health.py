"""Health from the twin's residuals: sensor checks, change detection with named causes, alarms.

Detectors with thresholds learned from a healthy record (`Thresholds`, `--learn`):

- **Stuck sensor.** A reading repeated exactly for longer than `stuck_s` (twice the longest run of
  the healthy record, at least STUCK_MIN_S): a live encoder's noise never repeats for long.
  The stuck channel leaves the filter (the twin keeps following the others).
- **Fault signatures.** A bank of hypotheses, each the twin with one fault's parameters
  (HYPOTHESES), runs open loop from the observer's estimate, re-synchronised every horizon.
  Per sample, l_f = (e₀² − e_f²) / (2σ_f²) summed over yaw and furl, e₀ the healthy twin's and e_f
  the hypothesis's prediction error: the log-likelihood ratio of fault f against health. σ² is the
  healthy twin's error variance learned in the band of the estimated furl (FURL_BANDS_DEG) as
  a + b/V² (the twin turns with the measured direction, whose noise is an angle ∝ 1/V) plus the
  spread's square (what the wind's uncertainty makes of the prediction); σ_f² takes the spread at
  SPREAD_SHARE and is at least the best twin's mean square error over BEST_S, so that what no twin
  explains (a gust that parts them all from the turbine) is no evidence for one against another.
  A CUSUM per hypothesis, G_f = max(0, G_f + l_f·dt) (Page's test for a change to f; l_f·dt per
  second so the sample rate does not change it; l_f clipped to ±CLIP, so that the open-loop twins' short divergences in furling turbulence add a
  bounded amount while a fault, which keeps l_f high, still adds fast), raises WARN and ERROR at
  `cusum_warn` and `cusum_error`: the limits a healthy turbine's excursions exceed WARN_PER_DAY and
  ERROR_PER_DAY times a day, from the tail of the healthy record's excursion peaks (`tail_limit`).
  The cause is the hypothesis whose CUSUM leads (the likeliest since the change), provided it explains
  the errors (its mean square error over the last WINDOW_S below EXPLAINED × the healthy twin's: the
  offset twin, fitted to the errors, often has the smallest, and is no likelier for it); else MODEL_MISMATCH,
  a departure of no known signature (a sensor offset is one). A named cause stands until the alarm
  clears (G below half the WARN limit); a mismatch gives way to a named cause once one explains it.
- **Residual CUSUM.** G₀ = max(0, G₀ + min(Σ e₀²/2σ² − KAPPA, CLIP)·dt) grows while the healthy twin's errors
  exceed their learned size, whatever the cause: with no hypothesis explaining them, it raises
  MODEL_MISMATCH at `residual_warn` / `residual_error`.
- **Residual statistics** over a sliding window (WINDOW_S): mean and RMS of measured − twin per
  channel, reported with every summary.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from furl_twin.analysis.cases import AnalysisError
from furl_twin.analysis.observer import OFFSET

OK, WARN, ERROR = "OK", "WARN", "ERROR"
LEVELS = (OK, WARN, ERROR)
CHANNELS = ("yaw", "furl", "rotor_speed")
WINDOW_S = 10.0  # s: the sliding window of the residual statistics and of the "explained" test
STUCK_MIN_S = 1.0  # s: the shortest exact repeat called stuck
EXPLAINED = 0.5  # a hypothesis explains the errors when its windowed mean square error is below this fraction of the healthy twin's
WARN_PER_DAY, ERROR_PER_DAY = 0.2, 0.02  # the false-alarm rates the learned WARN and ERROR limits aim at
TAIL_FRACTION = 0.2  # the largest fifth of a healthy record's excursion peaks make its tail fit
MIN_TAIL = 8  # excursion peaks at least in the tail fit
PEAK_MARGIN = 1.5  # and a limit is at least this times the largest peak seen
ERROR_OVER_WARN = 1.5  # and an ERROR limit at least this times its WARN limit (half a horizon more evidence at the clip)
FURL_BANDS_DEG = (3.0, 20.0)  # the furl bands (deg) with their own learned error variance
MIN_BAND_SAMPLES = 200  # fewer samples in a band than this and the band takes the largest variance learned
V_FLOOR = 3.0  # m/s: the wind speed below which the direction noise's variance term (∝ 1/V²) stops growing
BEST_S = 1.0  # s: the window of the best twin's mean square error, the fault evidence's variance floor
SPREAD_SHARE = 0.25  # the share of the spread's square in the fault evidence's variance (the residual CUSUM's takes it whole)
CLIP = 10.0  # a sample adds at most this (nats/s) to a CUSUM: a healthy turbulent burst stays bounded, a fault keeps adding
HORIZON_MARGIN = 1.1  # the learned WARN limit's floor is this times CLIP × horizon (monitor.learn): more than one horizon at the clip
DEFAULT_WARN = 22.0  # nats: HORIZON_MARGIN × CLIP × the observer's default 2 s horizon, that floor by default
KAPPA = 2.0  # the residual CUSUM's allowance: Σ e₀²/2σ² averages 1 on a healthy record

#: the fault signatures: name -> (alarm code, message, the parameter changes of turbine values v)
HYPOTHESES: dict[str, tuple[str, str, Any]] = {
    "tail_seized": ("TAIL_SEIZED", "tail hinge seized, locked or sticky: the tail does not furl as the twin does",
                    lambda v: {"furl_coulomb": 20.0 * max(v["furl_coulomb"], 1.0),
                               "furl_viscous": 20.0 * max(v["furl_viscous"], 0.1)}),
    "fin_damaged": ("FIN_DAMAGED", "tail fin damaged or lost: the vane holds the rotor into the wind less than the twin's",
                    lambda v: {"vane_area": 0.6 * v["vane_area"]}),
    "yaw_friction": ("YAW_BEARING_FRICTION", "yaw-bearing friction: the turbine yaws slower than the twin",
                     lambda v: {"yaw_viscous": 8.0 * max(v["yaw_viscous"], 0.5),
                                "yaw_coulomb": 8.0 * v["yaw_coulomb"]}),
    "sensor_offset": ("SENSOR_OFFSET", "yaw or furl sensor offset: the healthy twin explains the readings less a "
                      "constant offset", lambda v: {OFFSET: True}),
}
#: a hypothesis's CUSUM allowance (nats/s): the offset twin's offsets are fitted to the errors, so it
#: gains a little on health by chance; this much a second keeps its CUSUM at 0 on a healthy turbine
DRIFT = {"sensor_offset": 1.0}
MISMATCH = ("MODEL_MISMATCH", "measured yaw/furl depart from the twin with no known signature (a sensor offset, "
            "a changed turbine or an unmodelled wind)")


def hypothesis_overrides(values: dict, seized_furl_coulomb: float | None = None) -> dict[str, dict]:
    """The observer's hypothesis rows: the healthy twin first, then each fault of HYPOTHESES; the
    seized tail's dry friction `seized_furl_coulomb` (N·m) when given (ObserverTuning's: a turbine's own)."""
    rows = {"healthy": {}, **{name: h[2](values) for name, h in HYPOTHESES.items()}}
    if seized_furl_coulomb is not None:
        rows["tail_seized"]["furl_coulomb"] = seized_furl_coulomb
    return rows


@dataclass
class Thresholds:
    """What a healthy record taught: the healthy twin's prediction error variance of yaw and furl in
    each furl band (FURL_BANDS_DEG: the errors of a resting tail are its encoders' noise, those of a
    furling one its turbulent motion) as sigma2 + sigma2_wind / V² (rad², rad²·m²/s², V the
    estimated wind, at least V_FLOOR: the twin turns with the measured direction, whose noise across
    the wind is an angle ∝ 1/V), the CUSUM thresholds (nats), the longest exact repeat per channel
    (s) and the stuck limit; `bands_seen` the samples learned in each band (a band the record never
    reached takes the largest variance learned). A file without sigma2_wind has none."""

    sigma2: list[list[float]]
    cusum_warn: float
    cusum_error: float
    residual_warn: float
    residual_error: float
    stuck_s: dict[str, float]
    healthy_max_cusum: float = 0.0
    healthy_max_residual_cusum: float = 0.0
    healthy_longest_repeat_s: dict[str, float] = field(default_factory=dict)
    learned_from: str = ""
    learned_duration_s: float = 0.0
    config: str = ""
    bands_seen: list[int] = field(default_factory=list)
    sigma2_wind: list[list[float]] = field(default_factory=list)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump({"furl_twin_monitor_thresholds": asdict(self)}, sort_keys=False))

    @classmethod
    def load(cls, path: str | Path) -> "Thresholds":
        """Thresholds from a `--learn` file (one line naming what is wrong otherwise)."""
        try:
            doc = yaml.safe_load(Path(path).read_text())
        except (OSError, yaml.YAMLError) as e:
            raise AnalysisError(f"--thresholds {path}: cannot be read ({' '.join(str(e).split())})") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("furl_twin_monitor_thresholds"), dict):
            raise AnalysisError(f"--thresholds {path}: not a thresholds file (no furl_twin_monitor_thresholds mapping; "
                                "write one with furl-twin monitor --learn)")
        d = doc["furl_twin_monitor_thresholds"]
        try:
            t = cls(**d)
        except TypeError as e:
            raise AnalysisError(f"--thresholds {path}: {e}") from None
        ok = (isinstance(t.sigma2, list) and len(t.sigma2) == len(FURL_BANDS_DEG) + 1
              and all(isinstance(b, list) and len(b) == 2 and all(isinstance(s, (int, float)) and s > 0 for s in b)
                      for b in t.sigma2)
              and all(isinstance(x, (int, float)) and x > 0 for x in (t.cusum_warn, t.cusum_error, t.residual_warn, t.residual_error))
              and isinstance(t.stuck_s, dict) and set(t.stuck_s) <= set(CHANNELS)
              and isinstance(t.sigma2_wind, list) and len(t.sigma2_wind) in (0, len(t.sigma2))
              and all(isinstance(b, list) and len(b) == 2 and all(isinstance(s, (int, float)) and s >= 0 for s in b)
                      for b in t.sigma2_wind))
        if not ok:
            raise AnalysisError(f"--thresholds {path}: sigma2 must be {len(FURL_BANDS_DEG) + 1} pairs of positive variances "
                                "(sigma2_wind, if given, as many pairs of variances >= 0), the CUSUM limits "
                                f"positive, stuck_s a mapping of {', '.join(CHANNELS)}")
        return t

    @classmethod
    def default(cls) -> "Thresholds":
        """Thresholds without a healthy record (learn them: these are only a start): a healthy twin's error
        of 1 deg, the CUSUM limits a learned record's small excursions give (DEFAULT_WARN, × ERROR_OVER_WARN),
        2 s repeats."""
        s2 = math.radians(1.0) ** 2
        w, e = DEFAULT_WARN, ERROR_OVER_WARN * DEFAULT_WARN
        return cls(sigma2=[[s2, s2]] * (len(FURL_BANDS_DEG) + 1), cusum_warn=w, cusum_error=e, residual_warn=w,
                   residual_error=e, stuck_s={c: 2.0 for c in CHANNELS},
                   learned_from="(defaults: no healthy record)")


@dataclass
class Alarm:
    t_s: float
    level: str
    code: str
    message: str

    def as_dict(self) -> dict[str, Any]:
        return {"t_s": round(self.t_s, 3), "level": self.level, "code": self.code, "message": self.message}


class _Stuck:
    """Runs of exactly repeated readings of one channel."""

    def __init__(self):
        self.last = math.nan
        self.since = math.nan
        self.longest = 0.0

    def update(self, t: float, y: float) -> float:
        """The duration (s) the reading has been exactly `y` up to t."""
        if not math.isfinite(y):
            self.last, self.since = math.nan, math.nan
            return 0.0
        if y != self.last:
            self.last, self.since = y, t
        run = t - self.since
        self.longest = max(self.longest, run)
        return run


class Health:
    """The detectors over a stream of observer steps (see the module docstring)."""

    def __init__(self, thresholds: Thresholds, hypotheses: list[str]):
        self.th = thresholds
        self.hyp = [h for h in hypotheses if h != "healthy"]
        self.rows = [hypotheses.index(h) for h in self.hyp]
        self._drift = np.array([DRIFT.get(h, 0.0) for h in self.hyp])
        self.healthy_row = hypotheses.index("healthy")
        self.g = np.zeros(len(self.hyp))
        self.g_max = 0.0
        self.stuck = {c: _Stuck() for c in CHANNELS}
        self.stuck_now = {c: False for c in CHANNELS}
        self.level: dict[str, str] = {}
        self.alarms: list[Alarm] = []
        self._messages: dict[str, str] = {}
        self._fault_codes: set[str] = set()
        self.g0 = 0.0
        self.g0_max = 0.0
        self.peaks: dict[str, list[float]] = {"fault": [], "residual": []}  # each CUSUM excursion's peak
        self._peak = {"fault": 0.0, "residual": 0.0}
        self._win: deque = deque()
        self._sum = np.zeros(3)
        self._sq = np.zeros(3)
        self._cnt = np.zeros(3)
        self._hwin: deque = deque()
        self._hsq = np.zeros(len(hypotheses))
        self._hn = 0
        nb = len(FURL_BANDS_DEG) + 1
        self._e0n = np.zeros(nb, dtype=int)  # the healthy row's samples per band (learning)
        self._fit = np.zeros((nb, 2, 4))  # and per band and channel Σx, Σx², Σy, Σxy of y = e₀² on x = 1/V²
        self._bands = np.radians(FURL_BANDS_DEG)
        self._s2 = np.asarray(thresholds.sigma2, dtype=float)
        self._s2w = np.asarray(thresholds.sigma2_wind or np.zeros_like(self._s2), dtype=float)
        self._bwin: deque = deque()  # the last BEST_S of the twins' squared errors (yaw, furl)
        self._bsum = np.zeros((len(hypotheses), 2))

    def _raise(self, t: float, code: str, level: str, message: str) -> None:
        if self.level.get(code, OK) != level:
            self.level[code] = level
            self.alarms.append(Alarm(t, level, code, message))

    def sensors(self, t: float, y: np.ndarray) -> list[str]:
        """Update the stuck-sensor checks with readings y (yaw, furl, rotor speed); the stuck channels."""
        out = []
        for i, c in enumerate(CHANNELS):
            run = self.stuck[c].update(t, float(y[i]))
            limit = self.th.stuck_s.get(c, math.inf)
            if run > limit:
                if not self.stuck_now[c]:
                    self.stuck_now[c] = True
                    self._raise(t, f"{c.upper()}_SENSOR_STUCK", ERROR,
                                f"{c} sensor stuck: the same reading for {run:.1f} s (a healthy one never repeats "
                                f"longer than {limit:.1f} s); the twin follows the other channels")
                out.append(c)
            elif self.stuck_now[c] and run == 0.0:
                self.stuck_now[c] = False
                self._raise(t, f"{c.upper()}_SENSOR_STUCK", OK, f"{c} sensor reads again")
        return out

    def update(self, t: float, dt: float, residual: np.ndarray, hyp_error: np.ndarray, furl: float,
               spread: np.ndarray | None = None, wind_speed: float = math.inf) -> None:
        """One sample: the residual (measured − twin, rad, rad, rad/s; NaN where not measured), the
        hypotheses' yaw/furl prediction errors (rows in the observer's order), the estimated furl (rad),
        the observer's spread (yaw, furl, rad: what the wind's uncertainty makes of the prediction),
        whose square widens the learned variance, and the estimated wind speed (m/s)."""
        self._window(t, residual, hyp_error)
        e2 = np.nan_to_num(np.square(hyp_error))
        e2[:, np.array([self.stuck_now["yaw"], self.stuck_now["furl"]])] = 0.0
        band = int(np.searchsorted(self._bands, furl))
        x = 1.0 / max(wind_speed, V_FLOOR) ** 2
        y = e2[self.healthy_row]
        self._e0n[band] += 1
        f = self._fit[band]
        f[:, :2] += (x, x * x)
        f[:, 2] += y
        f[:, 3] += x * y
        s2 = self._s2[band] + self._s2w[band] * x
        d2 = np.zeros(2) if spread is None else np.square(spread)
        e0 = y / (2.0 * (s2 + d2))
        self.g0 = max(0.0, self.g0 + min(float(e0.sum()) - KAPPA, CLIP) * dt)
        self.g0_max = max(self.g0_max, self.g0)
        sf = np.maximum(s2 + SPREAD_SHARE * d2, self._best(t, e2))
        l = np.clip(((y - e2[self.rows]) / (2.0 * sf)).sum(axis=1) - self._drift, -CLIP, CLIP)
        self.g = np.maximum(0.0, self.g + l * dt)
        self.g_max = max(self.g_max, float(self.g.max(initial=0.0)))
        self._excursions(float(self.g.max(initial=0.0)), self.g0)
        self._judge(t)

    def _best(self, t: float, e2: np.ndarray) -> np.ndarray:
        """The smallest mean square error (yaw, furl) of any twin over the last BEST_S: what none of
        them explains (a gust that parts them all from the turbine) is no evidence for one against another."""
        self._bwin.append((t, e2))
        self._bsum += e2
        while self._bwin[0][0] < t - BEST_S:
            self._bsum -= self._bwin.popleft()[1]
        return self._bsum.min(axis=0) / len(self._bwin)

    def _excursions(self, g: float, g0: float) -> None:
        """Record the peak of each excursion of the two CUSUMs (from leaving 0 to returning to it)."""
        for key, v in (("fault", g), ("residual", g0)):
            if v > 0.0:
                self._peak[key] = max(self._peak[key], v)
            elif self._peak[key] > 0.0:
                self.peaks[key].append(self._peak[key])
                self._peak[key] = 0.0

    def excursion_peaks(self) -> dict[str, list[float]]:
        """Every excursion's peak so far, the one under way included."""
        return {k: v + ([self._peak[k]] if self._peak[k] > 0.0 else []) for k, v in self.peaks.items()}

    def _judge(self, t: float) -> None:
        th = self.th
        k = int(np.argmax(self.g)) if self.hyp else -1
        g = float(self.g[k]) if self.hyp else 0.0
        active = next((c for c in self._fault_codes if self.level.get(c, OK) != OK), None)
        if g <= th.cusum_warn and self.g0 <= th.residual_warn:
            if active and g < 0.5 * th.cusum_warn and self.g0 < 0.5 * th.residual_warn:
                self._raise(t, active, OK, f"{active} cleared: the healthy twin explains the measurements again")
            return
        mse = self._hsq / max(self._hn, 1)
        best = k  # the CUSUM leader, the likeliest fault since the change
        explained = g > th.cusum_warn and mse[self.rows[best]] < EXPLAINED * mse[self.healthy_row]
        if explained:
            code, message = HYPOTHESES[self.hyp[best]][:2]
            level = ERROR if g > th.cusum_error else WARN
            why = f"CUSUM {g:.0f} against health, {level} at {th.cusum_warn if level == WARN else th.cusum_error:.0f}"
        else:
            code, message = MISMATCH
            r = max(self.g0 / th.residual_warn, g / th.cusum_warn)
            level = ERROR if r > th.cusum_error / th.cusum_warn else WARN
            why = (f"residual CUSUM {self.g0:.0f}, WARN at {th.residual_warn:.0f}; best signature "
                   f"{self.hyp[best] if self.hyp else 'none'}, fault CUSUM {g:.0f}, WARN at {th.cusum_warn:.0f}")
        if active and active != code:
            if active != MISMATCH[0] or code == MISMATCH[0]:
                code, message = active, self._messages[active]  # a named cause stands until it clears
            else:
                self.level[active] = OK  # the signature is now known: the cause replaces the mismatch
        if LEVELS.index(self.level.get(code, OK)) > LEVELS.index(level):
            return  # no step down before it clears
        self._messages[code] = message
        self._fault_codes.add(code)
        self._raise(t, code, level, f"{message} ({why})")

    def _window(self, t: float, r: np.ndarray, he: np.ndarray) -> None:
        m = np.isfinite(r)
        rr = np.where(m, r, 0.0)
        e2 = np.nan_to_num(np.square(he)).sum(axis=1)
        self._win.append((t, rr, m, e2))
        self._sum += rr
        self._sq += rr * rr
        self._cnt += m
        self._hsq += e2
        self._hn += 1
        while self._win and self._win[0][0] < t - WINDOW_S:
            _, r0, m0, h0 = self._win.popleft()
            self._sum -= r0
            self._sq -= r0 * r0
            self._cnt -= m0
            self._hsq -= h0
            self._hn -= 1

    def window_stats(self) -> dict[str, dict[str, float | None]]:
        """Mean and RMS of the residual per channel over the last WINDOW_S (rad, rad/s; None if unmeasured)."""
        out = {}
        for i, c in enumerate(CHANNELS):
            n = self._cnt[i]
            out[c] = {"mean": float(self._sum[i] / n) if n else None,
                      "rms": float(math.sqrt(max(self._sq[i] / n, 0.0))) if n else None}
        return out

    def current_level(self) -> str:
        lv = [v for v in self.level.values()]
        return ERROR if ERROR in lv else WARN if WARN in lv else OK

    def learned(self, source: str, duration_s: float, config: str) -> Thresholds:
        """Thresholds from this (healthy) stream: the healthy twin's error variances per furl band
        (`_variance_fit`) and stuck limits twice the longest repeat; the CUSUM limits are set by the
        caller (monitor.learn)."""
        if not self._e0n.any():
            raise AnalysisError(f"--learn {source}: no samples to learn from")
        seen = self._e0n >= MIN_BAND_SAMPLES
        if not seen.any():
            seen = self._e0n > 0
        a, b = self._variance_fit()
        a[~seen] = a[seen].max(axis=0)
        b[~seen] = b[seen].max(axis=0)
        longest = {c: s.longest for c, s in self.stuck.items()}
        stuck = {c: max(STUCK_MIN_S, 2.0 * v) for c, v in longest.items()}
        return Thresholds(sigma2=a.tolist(), sigma2_wind=b.tolist(), cusum_warn=0.0, cusum_error=0.0, residual_warn=0.0,
                          residual_error=0.0, stuck_s=stuck, healthy_longest_repeat_s=longest,
                          bands_seen=self._e0n.tolist(), learned_from=source, learned_duration_s=duration_s,
                          config=config)

    def _variance_fit(self) -> tuple[np.ndarray, np.ndarray]:
        """Per band and channel the least-squares fit e₀² ≈ a + b/V² with a, b >= 0 (the direction
        noise's share b/V² and the rest a; where the free fit makes one negative, the other alone),
        a at least (0.05°)²."""
        floor = math.radians(0.05) ** 2
        n = np.maximum(self._e0n, 1)[:, None].astype(float)
        sx, sxx, sy, sxy = np.moveaxis(self._fit, 2, 0)
        det = n * sxx - sx * sx
        ok = det > 1e-12 * np.maximum(n * sxx, 1e-300)
        b = np.where(ok, (n * sxy - sx * sy) / np.where(ok, det, 1.0), 0.0)
        a = (sy - b * sx) / n
        only_b = a < floor  # the intercept would be below the floor: a at the floor, b fitted to the rest
        b = np.where(only_b, np.maximum(sxy - floor * sx, 0.0) / np.maximum(sxx, 1e-300), b)
        b = np.maximum(b, 0.0)
        a = np.where(b > 0.0, (sy - b * sx) / n, sy / n)
        return np.maximum(a, floor), b


def lorden_limit(per_day: float) -> float:
    """The smallest limit for a false-alarm rate of `per_day`: the CUSUMs add the log-likelihood ratio
    as l·dt, one independent observation a second, and by Lorden's bound a CUSUM of log-likelihood
    ratios with limit h raises a false alarm no more often than once in e^h observations on average,
    so h = ln(86400 s / per_day) (13.0 nats for 0.2 a day, 15.3 for 0.02). A record that shows no
    excursions (a short or calm one) cannot lower a limit below this."""
    return math.log(86400.0 / per_day)


def tail_limit(peaks: list[float], duration_s: float, per_day: float) -> float:
    """The CUSUM limit exceeded `per_day` times a day by healthy excursions: peaks over threshold
    with an exponential tail (the excursion peaks of Page's CUSUM have one), u the (1 − TAIL_FRACTION)
    quantile of the peaks, β the mean excess over u, λ the rate of peaks over u; the limit is
    u + β ln(λ·86400 s / per_day), and at least PEAK_MARGIN times the largest peak, and the
    Lorden limit (`lorden_limit`)."""
    floor = lorden_limit(per_day)
    p = np.sort(np.asarray([x for x in peaks if x > 0.0], dtype=float))
    if p.size == 0 or duration_s <= 0:
        return floor
    k = max(min(MIN_TAIL, p.size), int(math.ceil(TAIL_FRACTION * p.size)))
    tail = p[-k:]
    u = float(tail[0]) if k < p.size else 0.0
    beta = max(float(np.mean(tail - u)), 1e-9)
    rate = k / duration_s * 86400.0
    h = u + beta * math.log(max(rate / per_day, 1.0))
    return max(h, PEAK_MARGIN * float(p[-1]), floor)
