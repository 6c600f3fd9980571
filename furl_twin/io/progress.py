"""What long work is doing, on stderr (stdout belongs to `--json`), so that no start is minutes of
silence.

- `phase(what)`: a line as the work starts and one as it ends, with its wall time;
- `steps(what)` (a `Steps`): the same for countable work, as a callback `update(done, total)`:
  between the two lines a rich bar on a terminal, elsewhere (a log file, a ROS launch, CI) a line at
  most every PLAIN_PERIOD_S; the end line comes when done reaches total;
- `counted(items, what)`: iterate over `items` as `steps` of that many;
- `Bar`: the terminal bar alone (the analysis studies' bars, `--no-progress`).
"""
from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sized
from contextlib import contextmanager
from typing import TypeVar

ProgressFn = Callable[[int, int], None]
PLAIN_PERIOD_S = 10.0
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


@contextmanager
def phase(what: str, note: str = "") -> Iterator[None]:
    """Announce `what` (with `note` on the first line only) and say how long it took."""
    _say(f"{what}{note} ...")
    start = time.monotonic()
    yield
    _say(f"{what}: done in {time.monotonic() - start:.1f} s")


class Steps:
    """Countable work, announced when made: call it as update(done, total); it ends (its line, its bar
    closed) when done reaches total, or at `close()`."""

    def __init__(self, what: str):
        self.what = what
        _say(f"{what} ...")
        self._start = self._last = time.monotonic()
        self._bar: Bar | None = Bar(what)

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            return
        now = time.monotonic()
        if done >= total:
            self.close()
            _say(f"{self.what}: done in {now - self._start:.1f} s")
        elif self._bar.drawn:
            self._bar.update(done, total)
        elif done > 0 and now - self._last >= PLAIN_PERIOD_S:
            self._last = now
            _say(f"{self.what}: {done} of {total} after {now - self._start:.0f} s")

    def close(self) -> None:
        """End without the done line (the work stopped early); ends the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def steps(what: str) -> ProgressFn:
    """Announce `what` now; the callback returned draws its progress and ends it when done >= total."""
    return Steps(what)


def counted(items: Iterable[T], what: str) -> Iterator[T]:
    """The items, with `steps(what)` advanced after each (the end line after the last)."""
    seq = list(items) if not isinstance(items, Sized) else items
    update = steps(what)
    total = len(seq)
    update(0, total)
    for done, item in enumerate(seq, 1):
        yield item
        update(done, total)
