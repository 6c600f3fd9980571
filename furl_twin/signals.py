"""Clean stops on SIGINT and SIGTERM for the node processes (`sim`, `wind`, `record`, `up`).

`install()` is the first thing such a process does, before the heavy imports. From then on a
signal never raises anywhere (an exception raised inside an import or a numba compile comes out
as something else, or is swallowed); what it does depends on the phase:

- start-up (after `install()`): the process exits at once with code 0, unless it holds something
  that must be finished (`hold()`: an open bag); then it only sets `requested` and start-up runs
  on to the check after it, which stops the process cleanly;
- running (after `running()`): it only sets `requested`, which the spin loop polls;
- stopping (after `stopping()`): it is ignored, so the clean-up itself is never interrupted.

`restore()` puts the previous handlers back (the CLI also runs in-process, in tests).
"""
from __future__ import annotations

import os
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)
requested = threading.Event()
_state: dict = {"phase": None, "previous": None, "holds": 0}


def install() -> bool:
    """Handle SIGINT and SIGTERM from now on (main thread only); True if this call installed the
    handlers (False: already installed, or not the main thread)."""
    if _state["previous"] is not None or threading.current_thread() is not threading.main_thread():
        return False
    requested.clear()
    _state.update(phase="starting", holds=0, previous={s: signal.getsignal(s) for s in SIGNALS})
    for s in SIGNALS:
        signal.signal(s, _handler)
    return True


def _handler(signum, frame) -> None:
    requested.set()
    if _state["phase"] == "starting" and _state["holds"] <= 0:
        os._exit(0)  # nothing made yet that a stop has to finish


def hold() -> None:
    """Something that must be finished exists now (call before making it): start-up signals no longer exit."""
    _state["holds"] += 1


def release() -> None:
    """What `hold()` announced is finished (or was never made)."""
    _state["holds"] = max(0, _state["holds"] - 1)


def running() -> None:
    """Start-up is over: signals now only set `requested`."""
    if _state["phase"] == "starting":
        _state["phase"] = "running"


def stopping() -> None:
    """Clean-up has begun: signals are ignored."""
    if _state["phase"] is not None:
        _state["phase"] = "stopping"


def restore() -> None:
    """Put back the handlers `install()` replaced."""
    previous = _state["previous"]
    if previous is None or threading.current_thread() is not threading.main_thread():
        return
    for s, h in previous.items():
        signal.signal(s, h if h is not None else signal.SIG_DFL)
    _state.update(phase=None, previous=None, holds=0)
