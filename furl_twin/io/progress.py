"""What long work is doing, on stderr (stdout belongs to `--json`), so that no start is minutes of
silence.

- `phase(what)`: a line as the work starts and one as it ends, with its wall time;
- `steps(what)`: the same for countable work, as a callback `update(done, total)`: between the two
  lines a rich bar on a terminal, elsewhere (a log file, a ROS launch, CI) a line at most every
  PLAIN_PERIOD_S; the end line comes when done reaches total;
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


def steps(what: str) -> ProgressFn:
    """Announce `what` now; the callback returned draws its progress and ends it when done >= total."""
    _say(f"{what} ...")
    start = time.monotonic()
    state = {"last": start, "bar": Bar(what), "over": False}

    def update(done: int, total: int) -> None:
        if state["over"]:
            return
        bar, now = state["bar"], time.monotonic()
        if done >= total:
            state["over"] = True
            bar.close()
            _say(f"{what}: done in {now - start:.1f} s")
        elif bar.drawn:
            bar.update(done, total)
        elif done > 0 and now - state["last"] >= PLAIN_PERIOD_S:
            state["last"] = now
            _say(f"{what}: {done} of {total} after {now - start:.0f} s")

    return update


def counted(items: Iterable[T], what: str) -> Iterator[T]:
    """The items, with `steps(what)` advanced after each (the end line after the last)."""
    seq = list(items) if not isinstance(items, Sized) else items
    update = steps(what)
    total = len(seq)
    update(0, total)
    for done, item in enumerate(seq, 1):
        yield item
        update(done, total)
