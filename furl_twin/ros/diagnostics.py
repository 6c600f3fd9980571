"""The sim node's /diagnostics: counters per period, status level and text, key-values per turbine.

Statuses are due once per `period_s` (in ticks), spread over the period's ticks so a fleet sends
a few per tick. The status of a turbine: its wind's (WindHold), then ERROR if a step was rolled
back in the last period, WARN for overruns, lockstep timeouts or a refused live change (kept for
`EVENT_PERIODS` periods). No ROS here: the node packs the mapping (messages.diagnostics_bytes).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from furl_twin.sim.twin import OUT_NAMES

COL = {name: i for i, name in enumerate(OUT_NAMES)}
OK, WARN, ERROR = 0, 1, 2  # DiagnosticStatus levels
EVENT_PERIODS = 5


def wrap(a: float) -> float:
    """Radians wrapped to [−π, π) (display only: the diagnostics' degrees)."""
    return (float(a) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Period:
    """Counters of one diagnostics period."""

    start: float = 0.0
    ticks: int = 0
    overruns: int = 0
    rollbacks: int = 0


class Diagnostics:
    """Counters and statuses of `n` turbines stepped at `rate_hz`; `clock` is injected (monotonic s)."""

    def __init__(self, n: int, rate_hz: float, period_s: float, *, realtime: bool, clock: Callable[[], float]):
        self.n = int(n)
        self.rate_hz = float(rate_hz)
        self.period_s = float(period_s)
        self.realtime = realtime
        self.clock = clock
        self.ticks_per_period = max(1, int(round(self.period_s * self.rate_hz)))
        self.period = Period(start=clock())
        self.last = {"achieved_rate_hz": None, "overruns": 0, "rollbacks": 0, "lateness_p99_ms": "",
                     "lateness_max_ms": ""}
        self.ticks = 0
        self.rollbacks = 0  # steps rolled back for leaving the envelope (non-finite included)
        self.nonfinite = 0  # of those, steps whose result was not finite
        self.lockstep_timeouts = 0
        self.refused_changes = 0
        self.events: deque = deque(maxlen=4)  # [text, periods left]
        self.pending: deque = deque()  # (turbine, stamp ns, sim time) of statuses due, not yet sent
        self.cost = 1e-3  # s to send one status, a running estimate

    # ------------------------------------------------------------------ counting
    def tick(self) -> None:
        self.ticks += 1
        self.period.ticks += 1

    def overrun(self) -> None:
        self.period.overruns += 1

    def rollback(self, nonfinite: bool) -> None:
        self.rollbacks += 1
        self.nonfinite += bool(nonfinite)
        self.period.rollbacks += 1

    def event(self, text: str) -> None:
        """A refused live change (or similar) to report for the next few periods (WARN)."""
        self.refused_changes += 1
        self.events.append([text, EVENT_PERIODS])

    def due(self, k: int, lateness: np.ndarray) -> range:
        """Turbines whose statuses are due at tick k (rolls the period at its first tick)."""
        per = self.ticks_per_period
        if k % per == 0:
            self.roll(lateness)
        return range(k % per, self.n, per)

    def queue(self, k: int, stamp_ns: int, t_sim: float, lateness: np.ndarray) -> None:
        """Queue the statuses due at tick k (stamped stamp_ns, sim time t_sim)."""
        self.pending.extend((i, stamp_ns, t_sim) for i in self.due(k, lateness))

    def flush(self, before: float | None, send: Callable[[int, int, float], None]) -> None:
        """`send(turbine, stamp, t)` the queued statuses; with `before` (clock s) only while one more
        fits before it, unless the queue holds more than two periods' worth (then all go out)."""
        while self.pending:
            if before is not None and len(self.pending) <= 2 * self.n and before - self.clock() < 1.2 * self.cost:
                return
            t0 = self.clock()
            send(*self.pending.popleft())
            self.cost = 0.8 * self.cost + 0.2 * (self.clock() - t0)

    def roll(self, lateness: np.ndarray) -> None:
        """Close the period: keep its figures for the statuses, start a new one."""
        p, now = self.period, self.clock()
        span = now - p.start
        self.last = {
            "achieved_rate_hz": (p.ticks / span) if (self.realtime and span > 0 and p.start) else None,
            "overruns": p.overruns, "rollbacks": p.rollbacks,
            "lateness_p99_ms": f"{np.percentile(lateness, 99) * 1e3:.3f}",
            "lateness_max_ms": f"{lateness.max() * 1e3:.3f}"}
        self.period = Period(start=now)
        for e in self.events:
            e[1] -= 1
        while self.events and self.events[0][1] <= 0:
            self.events.popleft()

    # ------------------------------------------------------------------ statuses
    def status(self, wind: tuple[int, str, str, float | None], *, row: np.ndarray, wind_used: np.ndarray,
               t_sim: float, paused: bool, fast: bool, extra: dict[str, str]) -> tuple[int, str, dict[str, str]]:
        """(level, message, key-values) of one turbine: `wind` its WindHold status, `row` its outputs
        (OUT_NAMES order: yaw, furl, …), `extra` the node's fixed keys (mode, rate, counters)."""
        level, source, text, age = wind
        lp = self.last
        notes = [text]
        if paused:
            notes.insert(0, "paused")
        if lp["rollbacks"]:
            level = ERROR
            notes.append(f"{lp['rollbacks']} step(s) left the physical envelope and were rolled back")
        if lp["overruns"]:
            level = max(level, WARN)
            notes.append(f"{lp['overruns']} overrun(s) in the last period")
        if self.lockstep_timeouts and fast:
            level = max(level, WARN)
            notes.append(f"{self.lockstep_timeouts} lockstep timeout(s): held the last wind")
        for e_text, _ in self.events:
            level = max(level, WARN)
            notes.append(e_text)
        achieved = lp["achieved_rate_hz"]
        contact = float(row[COL["stop_contact"]])
        kv = {**extra,
              "achieved_rate_hz": "" if achieved is None else f"{achieved:.3f}",
              "sim_time_s": f"{t_sim:.6f}", "ticks": str(self.ticks), "paused": str(paused).lower(),
              "overruns_last_period": str(lp["overruns"]),
              "lateness_p99_ms": lp["lateness_p99_ms"], "lateness_max_ms": lp["lateness_max_ms"],
              "wind_source": source, "wind_age_s": "" if age is None else f"{age:.3f}",
              "wind_speed_mps": f"{math.hypot(wind_used[0], wind_used[1]):.3f}",
              "wind_direction_deg": f"{(270.0 - math.degrees(math.atan2(wind_used[1], wind_used[0]))) % 360.0:.2f}",
              "lockstep_timeouts": str(self.lockstep_timeouts),
              "stop_contact": "lower" if contact < 0 else "upper" if contact > 0 else "none",
              "yaw_deg": f"{math.degrees(wrap(row[COL['yaw']])):.3f}",
              "furl_deg": f"{math.degrees(row[COL['furl']]):.3f}",
              "yaw_error_deg": f"{math.degrees(wrap(row[COL['yaw_error']])):.3f}",
              "integrator_faults": str(self.nonfinite),
              "envelope_rollbacks": str(self.rollbacks),
              "refused_changes": str(self.refused_changes)}
        return level, "; ".join(notes), kv

    def counters(self) -> dict[str, Any]:
        return {"ticks": self.ticks, "faults": self.nonfinite, "rollbacks": self.rollbacks,
                "lockstep_timeouts": self.lockstep_timeouts, "refused_changes": self.refused_changes}
