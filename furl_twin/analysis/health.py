"""Health from the twin's residuals: sensor checks, change detection with named causes, alarms.

Three detectors, each with thresholds learned from a healthy record (`Thresholds`, `--learn`):

- **Stuck sensor.** A reading repeated exactly for longer than `stuck_s` (twice the longest run of
  the healthy record, at least STUCK_MIN_S): a live encoder's noise never repeats for long.
  The stuck channel leaves the filter (the twin keeps following the others).
- **Fault signatures.** A bank of hypotheses, each the twin with one fault's parameters
  (HYPOTHESES), runs open loop from the observer's estimate, re-synchronised every horizon.
  Per sample, l_f = (e₀² − e_f²) / (2σ²) summed over yaw and furl, e₀ the healthy twin's and e_f
  the hypothesis's prediction error, σ² the healthy twin's error variance learned: the
  log-likelihood ratio of fault f against health. A CUSUM per hypothesis, G_f = max(0, G_f + l_f·dt)
  (Page's test for a change to f; l_f·dt per second so the sample rate does not change it), raises
  WARN and ERROR at `cusum_warn` and `cusum_error` (margins over the largest G of the healthy
  record). The cause is the hypothesis with the largest G, provided it explains the recent errors
  (its mean square error over WINDOW_S below EXPLAINED × the healthy twin's); else MODEL_MISMATCH,
  a departure of no known signature (a sensor offset is one). A named cause stands until the alarm
  clears (G below half the WARN limit); a mismatch gives way to a named cause once one explains it.
- **Residual CUSUM.** G₀ = max(0, G₀ + (Σ e₀²/2σ² − KAPPA)·dt) grows while the healthy twin's errors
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

OK, WARN, ERROR = "OK", "WARN", "ERROR"
LEVELS = (OK, WARN, ERROR)
CHANNELS = ("yaw", "furl", "rotor_speed")
WINDOW_S = 10.0  # s: the sliding window of the residual statistics and of the "explained" test
STUCK_MIN_S = 1.0  # s: the shortest exact repeat called stuck
EXPLAINED = 0.5  # a hypothesis explains the errors when its windowed mean square error is below this fraction of the healthy twin's
WARN_MARGIN, ERROR_MARGIN = 2.0, 4.0  # learned thresholds: these times the healthy record's largest CUSUM
FLOOR = 2.0  # the smallest CUSUM threshold (nats), whatever a healthy record gave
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
}
MISMATCH = ("MODEL_MISMATCH", "measured yaw/furl depart from the twin with no known signature (a sensor offset, "
            "a changed turbine or an unmodelled wind)")


def hypothesis_overrides(values: dict) -> dict[str, dict]:
    """The observer's hypothesis rows: the healthy twin first, then each fault of HYPOTHESES."""
    return {"healthy": {}, **{name: h[2](values) for name, h in HYPOTHESES.items()}}


@dataclass
class Thresholds:
    """What a healthy record taught: the healthy twin's prediction error variance (rad²) of yaw and
    furl, the CUSUM thresholds (nats), the longest exact repeat per channel (s) and the stuck limit."""

    sigma2: list[float]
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
        ok = (isinstance(t.sigma2, list) and len(t.sigma2) == 2 and all(isinstance(s, (int, float)) and s > 0 for s in t.sigma2)
              and all(isinstance(x, (int, float)) and x > 0 for x in (t.cusum_warn, t.cusum_error, t.residual_warn, t.residual_error))
              and isinstance(t.stuck_s, dict) and set(t.stuck_s) <= set(CHANNELS))
        if not ok:
            raise AnalysisError(f"--thresholds {path}: sigma2 must be two positive variances, the CUSUM limits "
                                f"positive, stuck_s a mapping of {', '.join(CHANNELS)}")
        return t

    @classmethod
    def default(cls) -> "Thresholds":
        """Thresholds without a healthy record (learn them: these are only a start): a healthy twin's error
        of 1 deg, CUSUM limits of 100/200 nats, 2 s repeats."""
        s2 = math.radians(1.0) ** 2
        return cls(sigma2=[s2, s2], cusum_warn=100.0, cusum_error=200.0, residual_warn=100.0, residual_error=200.0, stuck_s={c: 2.0 for c in CHANNELS},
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
        self._win: deque = deque()
        self._sum = np.zeros(3)
        self._sq = np.zeros(3)
        self._cnt = np.zeros(3)
        self._hwin: deque = deque()
        self._hsq = np.zeros(len(hypotheses))
        self._hn = 0
        self._e0 = np.zeros(2)  # running sums of the healthy row's squared error (learning)
        self._e0n = 0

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

    def update(self, t: float, dt: float, residual: np.ndarray, hyp_error: np.ndarray) -> None:
        """One sample: the residual (measured − twin, rad, rad, rad/s; NaN where not measured) and
        the hypotheses' yaw/furl prediction errors (rows in the observer's order)."""
        self._window(t, residual, hyp_error)
        e2 = np.nan_to_num(np.square(hyp_error))
        e2[:, np.array([self.stuck_now["yaw"], self.stuck_now["furl"]])] = 0.0
        self._e0 += e2[self.healthy_row]
        self._e0n += 1
        s2 = np.asarray(self.th.sigma2)
        e0 = e2[self.healthy_row] / (2.0 * s2)
        self.g0 = max(0.0, self.g0 + (float(e0.sum()) - KAPPA) * dt)
        self.g0_max = max(self.g0_max, self.g0)
        l = (e0 - e2[self.rows] / (2.0 * s2)).sum(axis=1)
        self.g = np.maximum(0.0, self.g + l * dt)
        self.g_max = max(self.g_max, float(self.g.max(initial=0.0)))
        self._judge(t)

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
        explained = g > th.cusum_warn and mse[self.rows[k]] < EXPLAINED * mse[self.healthy_row]
        if explained:
            code, message = HYPOTHESES[self.hyp[k]][:2]
            level = ERROR if g > th.cusum_error else WARN
            why = f"CUSUM {g:.0f} against health, {level} at {th.cusum_warn if level == WARN else th.cusum_error:.0f}"
        else:
            code, message = MISMATCH
            r = max(self.g0 / th.residual_warn, g / th.cusum_warn)
            level = ERROR if r > th.cusum_error / th.cusum_warn else WARN
            why = (f"residual CUSUM {self.g0:.0f}, WARN at {th.residual_warn:.0f}; best signature "
                   f"{self.hyp[k] if self.hyp else 'none'}: CUSUM {g:.0f}, WARN at {th.cusum_warn:.0f}")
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
        """Thresholds from this (healthy) stream: the healthy twin's error variance, CUSUM limits with
        margins over the largest CUSUM seen, stuck limits twice the longest repeat."""
        if self._e0n == 0:
            raise AnalysisError(f"--learn {source}: no samples to learn from")
        s2 = [max(float(v), math.radians(0.05) ** 2) for v in self._e0 / self._e0n]
        longest = {c: s.longest for c, s in self.stuck.items()}
        stuck = {c: max(STUCK_MIN_S, 2.0 * v) for c, v in longest.items()}
        return Thresholds(sigma2=s2, cusum_warn=0.0, cusum_error=0.0, residual_warn=0.0, residual_error=0.0, stuck_s=stuck, healthy_longest_repeat_s=longest,
                          learned_from=source, learned_duration_s=duration_s, config=config)
