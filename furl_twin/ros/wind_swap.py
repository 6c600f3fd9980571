"""A new wind source for a live change, built off the parameter callback within a budget.

A node's parameter callback must answer at once, and building a source (a turbulent field, a wind
log) can take seconds and hundreds of MB. `WindSwap.request` refuses at once what is over the
memory budget (estimated before building: `furl_twin.wind.spec.estimate_values` × 8 bytes ×
turbines) or arrives while another build runs; otherwise it builds in a worker thread and hands
the result to `on_done(spec, sources, None)`. A field log is read under `fieldlog.deadline` (a read
past the time budget stops itself) and `fieldlog.contents_hidden` (the reason names the file's line,
never its text: the parameter's setter may not be allowed to read the file). A build that fails, or takes longer than the time
budget, gives `on_done(spec, None, reason)`: the node keeps its old source, reverts the parameter
and reports it. A late build is abandoned (its result is dropped); no new build starts until it
ends, so at most one runs. `WindFeed` is the wind of a node built on it (the wind node's, the sim's
own). No ROS here (the tests drive them directly).
"""
from __future__ import annotations

import math
import threading
import time
from typing import Any, Callable

import numpy as np

from furl_twin.errors import FurlTwinError, ParameterError
from furl_twin.wind import fieldlog

MEMORY_BUDGET_BYTES = 256 * 2**20
TIME_BUDGET_S = 10.0


class WindSwap:
    """Builds `build(spec)` (a list of sources) in a worker thread; `estimate(spec)` gives its float64 values."""

    def __init__(self, build: Callable[[str], Any], estimate: Callable[[str], float],
                 on_done: Callable[[str, Any, str | None], None], *, memory_bytes: float = MEMORY_BUDGET_BYTES,
                 time_s: float = TIME_BUDGET_S, name: str = "wind_spec"):
        """`name`: the parameter the messages name."""
        self.name = name
        self.build = build
        self.estimate = estimate
        self.on_done = on_done
        self.memory_bytes = float(memory_bytes)
        self.time_s = float(time_s)
        self._lock = threading.Lock()
        self._worker: threading.Thread | None = None
        self._builder: threading.Thread | None = None
        self.built = 0
        self.failed = 0

    @property
    def busy(self) -> bool:
        """A build (or an abandoned late one) is still running."""
        with self._lock:
            return any(t is not None and t.is_alive() for t in (self._worker, self._builder))

    def request(self, spec: str) -> None:
        """Start building `spec`, or raise ParameterError at once (over budget, or a build running)."""
        need = 8.0 * float(self.estimate(spec))
        if need > self.memory_bytes:
            raise ParameterError(f"{self.name} {spec!r}: building it needs about {need / 2**20:.3g} MiB, more than the "
                                 f"{self.memory_bytes / 2**20:.3g} MiB a live change may take (set it at start instead)")
        with self._lock:
            if any(t is not None and t.is_alive() for t in (self._worker, self._builder)):
                raise ParameterError(f"{self.name} {spec!r}: another wind source is still being built; try again")
            self._worker = threading.Thread(target=self._run, args=(spec,), name="furl_twin_wind_swap", daemon=True)
            self._worker.start()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the current build's answer (tests, shutdown); True if there is none pending."""
        w = self._worker
        if w is not None:
            w.join(timeout)
            return not w.is_alive()
        return True

    def _run(self, spec: str) -> None:
        box: dict[str, Any] = {}

        def build() -> None:
            try:
                with fieldlog.contents_hidden(), fieldlog.deadline(t0 + self.time_s):
                    box["sources"] = self.build(spec)
            except FurlTwinError as e:
                box["error"] = str(e)
            except MemoryError:
                box["error"] = f"{self.name} {spec!r}: out of memory while building it"
            except Exception as e:  # a bug or a library's error on hostile input: refused, not fatal
                box["error"] = f"{self.name} {spec!r}: {type(e).__name__}: {e}"

        t0 = time.monotonic()
        builder = threading.Thread(target=build, name="furl_twin_wind_build", daemon=True)
        with self._lock:
            self._builder = builder
        builder.start()
        builder.join(self.time_s)
        if builder.is_alive():
            self.failed += 1
            self.on_done(spec, None, f"{self.name} {spec!r}: building it took longer than the {self.time_s:g} s a live "
                                     "change may take (abandoned)")
        elif "error" in box:
            self.failed += 1
            self.on_done(spec, None, box["error"])
        else:
            self.built += 1
            self.on_done(spec, box["sources"], None)
        self.last_build_s = time.monotonic() - t0


class WindFeed:
    """The wind of `n` turbines from a WIND SPEC, read at node time and swapped live through WindSwap:
    the one wind path of the wind node and of the sim's own wind (`wind_spec`). No ROS here.

    Turbine i reads `parse_wind_spec(spec, ...).variant(i)` at t + `time_offset_s` (with `loop`, modulo
    the source's length). `sample(t)` gives the wind to hold over the tick at t and the one to publish
    stamped t: the wind held over the interval that ends there (at the first tick, its own sample), as
    offline bags have it. With `optional`, `spec` "" is no wind (the sim then listens to /wind). A live `request` is
    refused at once or built off the caller; a built source is taken under `lock` (after `prepare()`),
    and `on_change(spec, reason)` is told either way (reason None: taken)."""

    def __init__(self, spec: str, *, n: int, turbine: dict[str, float], fleet_offset_s: float = 0.0,
                 duration_s: float | None = None, window: dict[str, str | None] | None = None, loop: bool = False,
                 time_offset_s: float = 0.0, optional: bool = True, lock=None, name: str = "spec",
                 on_change: Callable[[str, str | None], None] | None = None, prepare: Callable[[], None] | None = None):
        self.n = int(n)
        self._parse = {"duration_s": duration_s, "variant_offset_s": float(fleet_offset_s), "turbine": dict(turbine),
                       **(window or {})}
        self.loop, self.time_offset_s, self.optional = bool(loop), float(time_offset_s), bool(optional)
        self.lock = lock if lock is not None else threading.RLock()
        self.on_change, self.prepare = on_change, prepare
        self.spec, self.base, self.sources = "", None, None
        self._held = None
        if spec or not optional:
            self._take(spec, self.build(spec))
        self.swap = WindSwap(self.build, self.estimate, self._built, name=name)

    def build(self, spec: str) -> tuple[Any, list]:
        """(base source, one per turbine) of a spec."""
        from furl_twin.wind.spec import parse_wind_spec

        base = parse_wind_spec(spec, **self._parse)
        return base, [base.variant(i) for i in range(self.n)]

    def estimate(self, spec: str) -> float:
        """float64 values building `spec` for every turbine holds at its peak."""
        from furl_twin.wind.spec import estimate_values

        return self.n * estimate_values(spec, duration_s=self._parse["duration_s"])

    @property
    def active(self) -> bool:
        return self.sources is not None

    @property
    def spatial(self) -> bool:
        """A source varies in space (a field): the twin is driven by its linear field (`field`)."""
        return any(getattr(s, "spatial", False) for s in self.sources or ())

    def request(self, spec: str) -> None:
        """A live change to `spec` (optional "" at once: no wind), or ParameterError at once."""
        if spec == self.spec:
            return
        if self.swap.busy:
            raise ParameterError(f"{self.swap.name} {spec!r}: another wind source is still being built; try again")
        if not spec and self.optional:
            with self.lock:
                self.spec, self.base, self.sources, self._held = "", None, None, None
            return
        self.swap.request(spec)

    def _take(self, spec: str, made) -> None:
        self.spec, (self.base, self.sources) = spec, made

    def _built(self, spec: str, made, reason: str | None) -> None:
        if made is not None:
            with self.lock:
                if self.prepare is not None:
                    self.prepare()
                self._take(spec, made)
        if self.on_change is not None:
            self.on_change(spec, reason)

    def source_time(self, t: float) -> float:
        t = t + self.time_offset_s
        length = self.base.duration if self.base is not None else None
        if self.loop and length:
            t = math.fmod(t, length)
            if t < 0:
                t += length
        return t

    def velocity3(self, t: float) -> np.ndarray:
        """(n, 3) ENU wind (z up: a log's vertical wind, else 0; a field's hub point) at node time t (s)."""
        ts = self.source_time(t)
        return np.stack([np.asarray(s.velocity3(ts), dtype=float).reshape(3) for s in self.sources])

    def field(self, t: float, hub_height: float, radius: float) -> np.ndarray:
        """(n, 12) linear field about the hub point (0, 0, hub_height) over the disk of `radius`, as
        `furl_twin.sim.runner.sample_wind` gives the twin."""
        ts = np.array([self.source_time(t)])
        return np.concatenate([s.linear_field(ts, (0.0, 0.0, hub_height), radius) for s in self.sources])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(wind at t, wind to publish stamped t: the one held over the interval ending there), each (n, 3)."""
        v3 = self.velocity3(t)
        held = self._held if self._held is not None else v3
        self._held = v3
        return v3, held
