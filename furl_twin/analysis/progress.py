"""Progress bars and a clean Ctrl-C for long studies.

`interruptible()` turns the first Ctrl-C into a flag the study loops poll between batches, so a
study stops at a consistent point and returns what is finished; a second Ctrl-C raises
KeyboardInterrupt as usual. `bar()` shows a study's progress on stderr (a line as it starts and
ends; between them a rich bar on a terminal, else a line every few seconds; nothing when disabled);
its `update(done, total)` is the callback every study takes.
"""
from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager
from typing import Callable, Iterator

from furl_twin.io.progress import Steps

ProgressFn = Callable[[int, int], None]


class StopFlag:
    """Set when the user asked to stop; loops check `stop.is_set` between units of work."""

    def __init__(self) -> None:
        self._event = threading.Event()

    @property
    def is_set(self) -> bool:
        return self._event.is_set()

    def set(self) -> None:
        self._event.set()


NEVER = StopFlag()


@contextmanager
def interruptible() -> Iterator[StopFlag]:
    """A StopFlag set by the first SIGINT (main thread only; elsewhere it is never set)."""
    flag = StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag.is_set:
            raise KeyboardInterrupt
        flag.set()
        print("\nstopping after the running batch (Ctrl-C again to abort)", file=sys.stderr)

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, old)


@contextmanager
def bar(description: str, enabled: bool = True) -> Iterator[ProgressFn]:
    """A progress callback update(done, total) for the block: its start and end on stderr, between
    them a bar on a terminal, elsewhere a line every few seconds (io.progress.Steps); nothing when
    not `enabled` (--no-progress)."""
    if not enabled:
        yield quiet
        return
    s = Steps(description)
    try:
        yield s
    finally:
        s.close()


def quiet(done: int, total: int) -> None:
    """The progress callback that shows nothing."""
