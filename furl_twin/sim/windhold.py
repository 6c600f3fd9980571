"""Wind held from a stream of samples (the sim node's /wind): plausibility, age, lockstep.

Each turbine's last accepted sample is held until the next; a sample that is not finite or faster
than `MAX_WIND_MPS` is refused and counted. Its age decides the status: none yet is calm air
(WARN), older than `max_age_s` stale (WARN, the last value kept), else fresh. For a lockstep run
the samples are also kept by stamp (the last `keep` of them), so the step at sim time t can take
exactly the sample stamped t. Times are given by the caller (sim time or a monotonic clock): no
clock and no ROS here.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from furl_twin.fields import MAX_WIND_MPS

OK, WARN = 0, 1  # the DiagnosticStatus levels the status uses


@dataclass
class HeldWind:
    """One turbine's held wind."""

    xy: np.ndarray = field(default_factory=lambda: np.zeros(3))  # ENU m/s, z the vertical wind
    received: int = 0
    rejected: int = 0
    last_rx: float | None = None  # time of the last accepted sample (the caller's clock)
    samples: dict[int, np.ndarray] = field(default_factory=dict)  # stamp ns -> wind (lockstep)
    order: deque = field(default_factory=lambda: deque(maxlen=256))


class WindHold:
    """The held wind of `n` turbines."""

    def __init__(self, n: int, *, max_age_s: float, keep: int = 256):
        self.max_age_s = float(max_age_s)
        self.winds = [HeldWind(order=deque(maxlen=keep)) for _ in range(int(n))]

    def offer(self, i: int, x: float, y: float, z: float, now: float, stamp_ns: int | None = None) -> bool:
        """A sample for turbine i received at `now`; kept by stamp when `stamp_ns` is given. False if refused."""
        w = self.winds[i]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)) or math.hypot(x, y, z) > MAX_WIND_MPS:
            w.rejected += 1
            return False
        xy = np.array([x, y, z])
        w.xy = xy
        w.received += 1
        w.last_rx = now
        if stamp_ns is not None:
            if len(w.order) == w.order.maxlen:
                w.samples.pop(w.order[0], None)
            w.order.append(stamp_ns)
            w.samples[stamp_ns] = xy
        return True

    def set_all(self, xy: np.ndarray, now: float) -> None:
        """Every turbine's wind given at once (an in-process wind source): (n, 3)."""
        for w, v in zip(self.winds, xy):
            w.xy = v
            w.received += 1
            w.last_rx = now

    def has(self, stamp_ns: int) -> bool:
        """Every turbine has its sample stamped `stamp_ns`."""
        return all(stamp_ns in w.samples for w in self.winds)

    def take(self, stamp_ns: int) -> None:
        """Hold the samples stamped `stamp_ns` (after `has`)."""
        for w in self.winds:
            w.xy = w.samples[stamp_ns]

    def await_stamp(self, stamp_ns: int, wait: Callable[[float], object], *, timeout_s: float, retry_s: float,
                    clock: Callable[[], float], stopped: Callable[[], bool], announce: Callable[[], None]) -> bool:
        """Wait until every turbine has its sample stamped `stamp_ns`, then hold it (lockstep).

        `wait(seconds)` blocks until a sample may have come (a Condition's wait, its lock held);
        `announce()` runs every `retry_s` meanwhile (the sim re-publishes the tick's /clock). False
        after `timeout_s` on `clock` (the last wind stays held) or once `stopped()`."""
        deadline = clock() + timeout_s
        retry = clock() + retry_s
        while not stopped():
            if self.has(stamp_ns):
                self.take(stamp_ns)
                return True
            now = clock()
            if now >= deadline:
                return False
            if now >= retry:
                announce()
                retry = now + retry_s
            wait(min(deadline, retry) - now)
        return False

    def held(self) -> np.ndarray:
        """(n, 3) wind to hold now."""
        return np.stack([w.xy for w in self.winds])

    def status(self, i: int, now: float) -> tuple[int, str, str, float | None]:
        """(level, source, text, age) of turbine i's wind at `now`."""
        w = self.winds[i]
        if w.last_rx is None:
            return WARN, "calm", "no /wind received yet: calm air", None
        age = max(0.0, now - w.last_rx)
        if age > self.max_age_s:
            return (WARN, "/wind stale",
                    f"/wind stale: last message {age:.2f} s ago (limit {self.max_age_s:g} s), holding "
                    f"{math.hypot(*w.xy[:2]):.2f} m/s", age)
        return OK, "/wind", "/wind fresh", age
