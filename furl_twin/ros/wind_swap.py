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
ends, so at most one runs. No ROS here (the tests drive it directly).
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable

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
