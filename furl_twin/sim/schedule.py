"""A fixed-rate schedule on an injected clock: when each tick is due, lateness, overruns, slips.

Tick k is due at anchor + (k − k_anchor)/rate_hz on the monotonic clock (never accumulated, so no
drift). A tick that starts more than `max_lag_s` late re-anchors the schedule at that moment (a
slip: the sim gives up catching up); a tick that ends after the next one is due is an overrun
(later ticks then run at once, catching up). Stamps follow the same grid on a second clock (the
ROS clock), anchored with the first. No ROS here: the sim node drives it, the tests inject clocks.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np


class Ring:
    """The last `size` values of a float series, in a preallocated array (no per-tick allocation)."""

    def __init__(self, size: int):
        self.buf = np.zeros(size)
        self.n = 0

    def add(self, x: float) -> None:
        self.buf[self.n % len(self.buf)] = x
        self.n += 1

    def values(self) -> np.ndarray:
        return self.buf[:min(self.n, len(self.buf))] if self.n else np.zeros(1)


class FixedRate:
    """The schedule of a loop at `rate_hz`; `clock` (s, monotonic) and `stamp_clock` (ns) are injected."""

    def __init__(self, rate_hz: float, *, max_lag_s: float = 0.5, clock: Callable[[], float] = time.monotonic,
                 stamp_clock: Callable[[], int] = time.time_ns):
        self.rate_hz = float(rate_hz)
        self.period = 1.0 / self.rate_hz
        self.max_lag_s = float(max_lag_s)
        self.clock = clock
        self.stamp_clock = stamp_clock
        self.overruns = 0
        self.overruns_after_1s = 0
        self.slips = 0
        self.lateness = Ring(4096)  # tick start − due, s
        self.work = Ring(4096)  # s per tick
        self.jitter = Ring(1 << 17)  # |start interval − period|, s
        self.started = 0.0
        self.anchor(0)
        self.started = self.anchor_s

    def anchor(self, k: int) -> None:
        """Tick k is due now; the grid (and its stamps) starts again from here (start, resume, slip)."""
        self.anchor_s, self.anchor_ns, self.k_anchor = self.clock(), int(self.stamp_clock()), int(k)
        self._last_start: float | None = None

    def due(self, k: int) -> float:
        """When tick k is due (clock seconds)."""
        return self.anchor_s + (k - self.k_anchor) * self.period

    def stamp_ns(self, k: int) -> int:
        """The stamp of tick k: its due time on the stamp clock."""
        return self.anchor_ns + int(round((k - self.k_anchor) * 1e9 / self.rate_hz))

    def wait(self, k: int, stop: threading.Event, busy_s: float = 0.0) -> bool:
        """Sleep until tick k is due (spinning the last `busy_s`); False if `stop` was set meanwhile."""
        due = self.due(k)
        now = self.clock()
        if due > now:
            if due - now > busy_s and stop.wait(due - now - busy_s):
                return False
            while self.clock() < due:  # the last busy_s: spin, do not sleep
                pass
        return not stop.is_set()

    def begin(self, k: int) -> float:
        """Tick k starts now: record its lateness (re-anchoring past `max_lag_s`, a slip); returns the start."""
        now = self.clock()
        late = now - self.due(k)
        if late > self.max_lag_s:  # too far behind to catch up: start the schedule again from now
            self.anchor(k)
            now, late = self.anchor_s, 0.0
            self.slips += 1
        self.lateness.add(late)
        if self._last_start is not None:
            self.jitter.add(abs(now - self._last_start - self.period))
        self._last_start = now
        return now

    def end(self, k: int, started: float) -> bool:
        """Tick k (begun at `started`) is done: record its work; True if it overran the next tick's due time."""
        done = self.clock()
        self.work.add(done - started)
        due = self.due(k)
        if done > due + self.period:
            self.overruns += 1
            if due - self.started >= 1.0:
                self.overruns_after_1s += 1
            return True
        return False

    def percentiles(self) -> dict[str, float]:
        """p99 and max of lateness, work and jitter (ms)."""
        late, work, jit = self.lateness.values(), self.work.values(), self.jitter.values()
        return {"lateness_p99_ms": float(np.percentile(late, 99) * 1e3), "lateness_max_ms": float(late.max() * 1e3),
                "work_p99_ms": float(np.percentile(work, 99) * 1e3), "work_max_ms": float(work.max() * 1e3),
                "period_jitter_p99_ms": float(np.percentile(jit, 99) * 1e3),
                "period_jitter_max_ms": float(jit.max() * 1e3)}
