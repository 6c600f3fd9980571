"""What long work is doing, on stderr (stdout belongs to `--json`), so that no start is minutes of
silence.

- `phase(what)`: a line as the work starts and one as it ends, with its wall time;
- `steps(what)` (a `Steps`): the same for countable work, as a callback `update(done, total)`:
  between the two lines a rich bar on a terminal, elsewhere (a log file, a ROS launch, CI) a line
  every PLAIN_PERIOD_S saying how far it is; the end line comes when done reaches total;
- `counted(items, what)`: iterate over `items` as `steps` of that many;
- `Bar`: the terminal bar alone (the analysis studies' bars, `--no-progress`).
"""
from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sized
from contextlib import contextmanager
from typing import TypeVar

ProgressFn = Callable[[int, int], None]
PLAIN_PERIOD_S = 15.0
PREFIX = "furl-twin"
T = TypeVar("T")


def _say(text: str) -> None:
    print(f"{PREFIX}: {text}", file=sys.stderr, flush=True)


class Bar:
    """A transient rich progress bar on stderr, drawn only when stderr is a terminal and `enabled`."""

    def __init__(self, description: str, enabled: bool = True):
        self._progress = None
        self._task = None
        if enabled and sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                       TimeRemainingColumn)

            self._progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                      TimeElapsedColumn(), TimeRemainingColumn(),
                                      console=Console(file=sys.stderr), transient=True)
            self._progress.start()
            self._task = self._progress.add_task(description, total=None)

    @property
    def drawn(self) -> bool:
        return self._progress is not None

    def update(self, done: int, total: int) -> None:
        if self._progress is not None:
            self._progress.update(self._task, completed=done, total=total)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


_OPEN: set = set()  # Steps not ended yet


@contextmanager
def phase(what: str, note: str = "") -> Iterator[None]:
    """Announce `what` (with `note` on the first line only) and say how long it took. Steps begun
    inside and left open (an error stopped them) end with it."""
    _say(f"{what}{note} ...")
    start, before = time.monotonic(), set(_OPEN)
    try:
        yield
    finally:
        for s in _OPEN - before:
            s.close()
    _say(f"{what}: done in {time.monotonic() - start:.1f} s")


class Steps:
    """Countable work, announced when made: call it as update(done, total); it ends (its line, its bar
    closed) when done reaches total, or at `close()`. Off a terminal a thread says how far it is every
    PLAIN_PERIOD_S, however long one step takes."""

    def __init__(self, what: str):
        self.what = what
        _say(f"{what} ...")
        self._start = time.monotonic()
        self._done = self._total = 0
        self._bar: Bar | None = Bar(what)
        self._over, self._lock = threading.Event(), threading.Lock()
        _OPEN.add(self)
        if not self._bar.drawn:
            threading.Thread(target=self._beat, name="progress", daemon=True).start()

    def _beat(self) -> None:
        while not self._over.wait(PLAIN_PERIOD_S):
            with self._lock:  # never after the end line
                if self._over.is_set():
                    return
                so_far = f"{self._done} of {self._total}" if self._total else "running"
                _say(f"{self.what}: {so_far} after {time.monotonic() - self._start:.0f} s")

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            return
        self._done, self._total = done, total
        if done >= total:
            self.close()
            _say(f"{self.what}: done in {time.monotonic() - self._start:.1f} s")
        else:
            self._bar.update(done, total)

    def close(self) -> None:
        """End without the done line (the work stopped early); ends the bar."""
        with self._lock:
            self._over.set()
        _OPEN.discard(self)
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def steps(what: str) -> ProgressFn:
    """Announce `what` now; the callback returned draws its progress and ends it when done >= total."""
    return Steps(what)


def counted(items: Iterable[T], what: str) -> Iterator[T]:
    """The items, with `steps(what)` advanced after each (the end line after the last)."""
    seq = list(items) if not isinstance(items, Sized) else items
    update, total = Steps(what), len(seq)
    update(0, total)
    try:
        for done, item in enumerate(seq, 1):
            yield item
            update(done, total)
    finally:
        update.close()  # a loop left early; nothing after the end line
