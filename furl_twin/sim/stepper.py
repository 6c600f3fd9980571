"""The sim node's stepping without ROS: the settings, the two loops, pause, reset and live values.

Per tick k (sim time t_k = k/rate_hz): take the wind, publish the state at t_k, advance one
interval holding that wind (as the offline runner does) through `guarded_step`, so no unphysical
value is ever published (a step that leaves the envelope is rolled back, counted and logged).

- `realtime`: tick k is due at start + k/rate_hz on the monotonic clock (`FixedRate`: no drift,
  overruns counted, late ticks run at once, more than `MAX_LAG_S` behind re-anchors: a slip);
  stamps are the ticks' due times on the stamp clock. Paused, the schedule restarts on resuming.
- `fast`: as fast as possible; the stamp of tick k is k/rate_hz exactly, announced by `port.clock`
  before the tick (the node's /clock; in lockstep the node's `wind` waits for that tick's sample).

What a tick reads and publishes is the `port`'s (the node: its topics and wind), what it counts the
`diag`'s (`furl_twin.ros.diagnostics.Diagnostics`); both are injected, so the tests drive a stepper
on plain objects. Everything that touches the twin runs under `cond`'s lock.
"""
from __future__ import annotations

import gc
import math
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from furl_twin.sim.envelope import Envelope
from furl_twin.sim.runner import guarded_step, initial_outputs
from furl_twin.sim.schedule import FixedRate
from furl_twin.sim.twin import OUT_NAMES, Twin

MODES = ("realtime", "fast")
MAX_LAG_S = 0.5
SWITCH_INTERVAL_S = 0.0005
ROLLBACK_LOG_S = 1.0  # at most one rollback line per this long
LOCKSTEP_RETRY_S = 0.05  # re-announce a fast tick this often while its wind sample has not come


def _setting(default: Any, text: str, **kw) -> Any:
    """A setting's default, and its description, unit and range (`furl_twin.ros.params.node_field`'s
    keywords) for the node's parameter table."""
    return field(default=default, metadata={"text": text, **kw})


@dataclass
class SimSettings:
    """The sim node's own settings, declared once: the node's parameters of the same names, with
    their descriptions, units and ranges, are made from these fields (`furl_twin.ros.sim_node.NODE_PARAMS`).

    `wind_max_age_s`, `lockstep_timeout_s` and `wind_spec` change live; the rest are fixed at start."""

    config: str = _setting("", "Turbine config file (a ROS 2 params file); empty: the shipped paper turbine")
    rate_hz: float = _setting(100.0, "Step and publish rate", unit="Hz", lo=1.0, hi=1000.0)
    mode: str = _setting("realtime", "'realtime': wall-clock paced, drift-free; 'fast': as fast as possible, "
                                     "publishing /clock", choices=MODES)
    wind_spec: str = _setting("", "WIND SPEC (e.g. sine:10,3,50); when set the sim makes its own wind, publishes it "
                                  "on /wind and does not listen to /wind (a live change is built off the callback "
                                  "within a budget)", live=True)
    wind_max_age_s: float = _setting(1.0, "Age after which the held /wind is stale (WARN; the last value is kept)",
                                     unit="s", lo=0.001, hi=3600.0, live=True)
    duration_s: float = _setting(0.0, "Stop after this much simulated time; 0 runs until stopped", unit="s",
                                 lo=0.0, hi=1e9)
    fleet: int = _setting(1, "Number of turbines stepped as one batch, in namespaces /turbine_001 ... "
                             "(1: no namespace)", lo=1, hi=999)
    fleet_offset_s: float = _setting(0.0, "Fleet wind: turbine i sees the wind spec shifted by i times this "
                                          "(turbulent: its own realisation per turbine)", unit="s", lo=-1e6, hi=1e6)
    wait_subscribers: int = _setting(0, "Before the first step wait until every output topic has this many "
                                        "subscribers", lo=0, hi=1000)
    start_timeout_s: float = _setting(10.0, "Longest wait at start for those subscribers and (fast lockstep) the "
                                            "/wind publisher", unit="s", lo=0.0, hi=3600.0)
    lockstep: bool = _setting(True, "fast mode: step only with the /wind sample stamped at the current sim time")
    lockstep_timeout_s: float = _setting(2.0, "fast mode: longest wait for that sample before holding the last "
                                              "wind (WARN)", unit="s", lo=0.001, hi=3600.0, live=True)
    busy_wait_s: float = _setting(0.0, "realtime mode: spin instead of sleeping for the last this-many seconds "
                                       "before each tick (costs CPU; removes wake-up latency, e.g. of a virtual "
                                       "machine)", unit="s", lo=0.0, hi=0.01)
    realtime_priority: int = _setting(0, "realtime mode: SCHED_FIFO priority of the step thread (needs root or "
                                         "CAP_SYS_NICE); 0 keeps the normal scheduler", lo=0, hi=99)
    diagnostics_period_s: float = _setting(1.0, "Period of /diagnostics (sim time in fast mode)", unit="s",
                                           lo=0.01, hi=3600.0)

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def fast(self) -> bool:
        return self.mode == "fast"

    @property
    def n_steps(self) -> int | None:
        """Steps to run (None: until stopped)."""
        return int(round(self.duration_s * self.rate_hz)) if self.duration_s > 0 else None

    def sim_time(self, k: int) -> float:
        return k / self.rate_hz

    def stamp_ns(self, k: int) -> int:
        """Tick k's stamp in fast mode (sim time, ns)."""
        return int(round(k * 1e9 / self.rate_hz))


class Port(Protocol):
    """What the stepper reads and publishes through (the sim node)."""

    def wind(self, k: int, t: float, stamp_ns: int) -> np.ndarray:
        """The wind (n, 3) or field (n, 12) to hold over interval k (lock held; may wait on `cond`)."""

    def publish(self, stamp_ns: int, t: float, row: np.ndarray, wind: np.ndarray) -> None:
        """Publish the state `row` (n, NOUT) at tick stamp_ns, driven by `wind` (lock held)."""

    def clock(self, stamp_ns: int) -> None:
        """Announce a fast-mode tick (/clock)."""

    def send_status(self, i: int, stamp_ns: int, t: float) -> None:
        """Publish turbine i's status (lock held)."""

    def ready(self) -> bool:
        """The graph is ready for the first tick (subscribers, a lockstep wind source)."""

    def closing(self) -> bool:
        """The process is shutting down under the stepper."""


class Stepper:
    """Steps `twin` on `settings`' schedule in its own thread; `start`, `stop`, `pause`, `reset`, `set_params`."""

    def __init__(self, twin: Twin, settings: SimSettings, port: Port, diag: Any, *, log: Any,
                 stamp_clock: Callable[[], int], clock: Callable[[], float] = time.monotonic):
        """`log`: warn/error/fatal(text); `stamp_clock`: the stamps' clock (ns, realtime mode)."""
        self.twin, self.settings, self.port, self.diag, self.log = twin, settings, port, diag, log
        self.stamp_clock, self.clock = stamp_clock, clock
        self.n = twin.n
        self.envelope = Envelope(twin.values)
        self.cond = threading.Condition(threading.RLock())
        self.paused = False
        self.fresh = True  # the state was (re)set: compute its loads before publishing
        self.row = np.zeros((self.n, len(OUT_NAMES)))  # state and loads at the current tick
        self.k = 0
        self.schedule: FixedRate | None = None
        self.stopped = threading.Event()
        self.finished = threading.Event()
        self.error: str | None = None
        self.started_at = clock()
        self.first_publish_s: float | None = None
        self._logged_at = -math.inf
        self._thread = threading.Thread(target=self._run, name="furl_twin_sim_step", daemon=True)

    # ================================================================= lifecycle
    def warm_up(self) -> None:
        """Load the compiled kernels (numba cache) now, so the first ticks are on time."""
        x, t = self.twin.x.copy(), self.twin.t
        w = np.zeros((self.n, 3))
        w[:, 0] = 8.0
        initial_outputs(self.twin, w)
        self.twin.advance(w[None], self.settings.period, parallel=False)
        self.twin.x[:] = x
        self.twin.t = t

    def start(self) -> None:
        """Start stepping.

        Shortens the interpreter's thread switch interval (process-wide) so the step thread gets
        the GIL back within ~0.5 ms when another thread holds it, and freezes the objects made
        so far out of the cyclic collector, whose full passes otherwise stall a tick by ~50 ms."""
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
        gc.freeze()  # what exists now (modules, tables, nodes) is never traversed again by the collector
        self.started_at = self.clock()
        self._thread.start()

    def stop(self) -> None:
        """Stop stepping and wait for the step thread."""
        self.stopped.set()
        with self.cond:
            self.cond.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    # ================================================================= control (any thread)
    def pause(self, on: bool) -> bool:
        """Pause (True) or resume; returns whether it was paused."""
        with self.cond:
            was, self.paused = self.paused, bool(on)
            self.cond.notify_all()
        return was

    def reset(self) -> None:
        """The twin back to its initial state; time goes on."""
        with self.cond:
            self.twin.reset()
            self.fresh = True

    def set_params(self, changes: dict[str, Any]) -> None:
        """Live turbine values (`Twin.set_params`: all or none); lock held by the caller or not."""
        with self.cond:
            self.twin.set_params(changes)
            self.envelope.refresh(self.twin.values)

    def status(self) -> dict[str, Any]:
        """The schedule's figures and the tick counters."""
        with self.cond:
            sched = self.schedule or FixedRate(self.settings.rate_hz)
            return {**sched.percentiles(), "overruns_after_1s": sched.overruns_after_1s,
                    "mode": self.settings.mode, "rate_hz": self.settings.rate_hz, "overruns": sched.overruns,
                    "slips": sched.slips, "sim_time_s": self.settings.sim_time(self.k),
                    "first_publish_s": self.first_publish_s, "turbines": self.n}

    def await_wind(self, hold: Any, stamp_ns: int) -> None:
        """Fast lockstep (lock held): hold every turbine's sample stamped stamp_ns from `hold` (a
        `WindHold`), re-announcing the tick, up to `lockstep_timeout_s` (then the last wind, counted)."""
        if not hold.await_stamp(stamp_ns, self.cond.wait, timeout_s=self.settings.lockstep_timeout_s,
                                retry_s=LOCKSTEP_RETRY_S, clock=self.clock, stopped=self.stopped.is_set,
                                announce=lambda: self.port.clock(stamp_ns)) and not self.stopped.is_set():
            self.diag.lockstep_timeouts += 1

    def status_keys(self) -> dict[str, str]:
        """The stepping's keys of a /diagnostics status."""
        s, sched = self.settings, self.schedule
        return {"mode": s.mode, "rate_hz": f"{s.rate_hz:g}", "overruns": str(sched.overruns if sched else 0),
                "slips": str(sched.slips if sched else 0), "integrator": "RK4", "physics_dt_s": f"{self.twin.dt:.6g}",
                "substeps": str(max(1, int(np.ceil(s.period / self.twin.dt - 1e-9))))}

    # ================================================================= the step thread
    def _run(self) -> None:
        try:
            self._wait_start()
            if self.settings.fast:
                self._loop_fast()
            else:
                self._set_priority()
                self._loop_realtime()
        except Exception as e:  # the step thread must not die silently: say why and stop the process
            if self.stopped.is_set() and self.port.closing():
                return  # the process is shutting down under the last tick
            self.error = f"stepping stopped: {type(e).__name__}: {e}"
            self.log.fatal(self.error)
        finally:
            self.finished.set()

    def _wait_start(self) -> None:
        """Wait (up to `start_timeout_s`) until the port is ready."""
        deadline = self.clock() + self.settings.start_timeout_s
        while not self.stopped.is_set() and not self.port.ready():
            if self.clock() >= deadline:
                self.log.warn(f"start: not all subscribers / wind publishers present after "
                              f"{self.settings.start_timeout_s:g} s; starting anyway")
                return
            time.sleep(0.01)

    def _set_priority(self) -> None:
        """Run the step thread under SCHED_FIFO when asked: the OS then wakes it on time and does
        not preempt it for ordinary processes (its duty is a few percent of a core)."""
        prio = self.settings.realtime_priority
        if prio <= 0:
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
        except (OSError, AttributeError) as e:
            self.log.warn(f"realtime_priority {prio}: not granted ({e}); stepping with the normal scheduler")

    def _tick(self, k: int, stamp: int, n_steps: int | None) -> bool:
        """Tick k at stamp (lock held): take the wind, publish the state, then advance; False once done.

        Diagnostics due at this tick are queued; `_flush` publishes them (in real time: in the
        slack before the next tick, so they never delay the state)."""
        t = self.settings.sim_time(k)
        wind = self.port.wind(k, t, stamp)
        if self.fresh:
            self.row = initial_outputs(self.twin, wind).data[0]
            self.fresh = False
        self.port.publish(stamp, t, self.row, wind)
        if self.first_publish_s is None:
            self.first_publish_s = self.clock() - self.started_at
        self.diag.queue(k, stamp, t, self.schedule.lateness.values() if self.schedule is not None else np.zeros(1))
        if n_steps is not None and k >= n_steps:
            return False
        self._step(wind)
        self.k = k + 1
        return True

    def _step(self, wind: np.ndarray) -> None:
        """Advance one interval holding `wind` (lock held); a step rolled back is counted and logged.

        Serial kernel: for a single interval numba's thread pool costs more than it saves (100
        turbines: 0.3 ms serial against 10 ms parallel per 20 ms tick on the shared 2-core machine)."""
        step = guarded_step(self.twin, self.envelope, wind, self.settings.period)
        if step.outside.size:
            j = int(step.outside[0])
            self.diag.rollback(nonfinite=step.nonfinite.size > 0)
            now = self.clock()
            if now - self._logged_at >= ROLLBACK_LOG_S:
                self._logged_at = now
                how = "to the state before it" if j in step.nonfinite else "onto the envelope"
                self.log.error(f"turbine {j + 1}: step to t = {self.twin.t:.6g} s left the physical envelope "
                               f"({self.envelope.describe(step.stepped[j])}); rolled back {how}")
        self.row = step.row
        self.diag.tick()

    def _flush(self, before: float | None) -> None:
        """Publish queued statuses (in real time: in the slack before `before`, clock s)."""
        def send(i: int, stamp: int, t: float) -> None:
            with self.cond:
                self.port.send_status(i, stamp, t)
        self.diag.flush(before, send)

    def _loop_fast(self) -> None:
        n_steps = self.settings.n_steps
        while not self.stopped.is_set():
            with self.cond:
                while self.paused and not self.stopped.is_set():
                    self.cond.wait(timeout=0.1)
                if self.stopped.is_set():
                    break
                stamp = self.settings.stamp_ns(self.k)
                self.port.clock(stamp)
                go_on = self._tick(self.k, stamp, n_steps)
                self._flush(None)
                if not go_on:
                    break

    def _loop_realtime(self) -> None:
        s = self.settings
        n_steps = s.n_steps
        sched = self.schedule = FixedRate(s.rate_hz, max_lag_s=MAX_LAG_S, clock=self.clock,
                                          stamp_clock=self.stamp_clock)
        self.diag.period.start = sched.anchor_s
        next_paused_status = 0.0
        while not self.stopped.is_set():
            with self.cond:
                if self.paused:
                    self.cond.wait(timeout=0.1)
                    now = self.clock()
                    if not self.paused:  # resumed: the schedule starts again from now
                        sched.anchor(self.k)
                    elif now >= next_paused_status:
                        for i in range(self.n):
                            self.port.send_status(i, int(self.stamp_clock()), s.sim_time(self.k))
                        next_paused_status = now + self.diag.period_s
                    continue
                k = self.k
            if not sched.wait(k, self.stopped, s.busy_wait_s):
                break
            with self.cond:
                if self.paused:
                    continue
                started = sched.begin(k)
                go_on = self._tick(k, sched.stamp_ns(k), n_steps)
            if sched.end(k, started):
                self.diag.overrun()
            self._flush(sched.due(k) + s.period - s.busy_wait_s)
            if not go_on:
                self._flush(None)
                break
