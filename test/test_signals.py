"""furl_twin.signals in this process: what a signal does in each phase (the exit at start-up with
nothing held is tested on real processes in test_ros_signals.py)."""
from __future__ import annotations

import os
import signal

from furl_twin import signals


def test_phases_and_restore():
    before = signal.getsignal(signal.SIGTERM)
    assert signals.install()
    try:
        assert not signals.install()  # already installed: the first caller restores
        signals.hold()  # a bag is open: a start-up signal must not end the process
        os.kill(os.getpid(), signal.SIGTERM)
        assert signals.requested.is_set()
        signals.release()
        signals.running()
        signals.requested.clear()
        os.kill(os.getpid(), signal.SIGINT)  # running: only flagged, no KeyboardInterrupt
        assert signals.requested.is_set()
        signals.stopping()
        os.kill(os.getpid(), signal.SIGTERM)  # clean-up: ignored
    finally:
        signals.restore()
    assert signal.getsignal(signal.SIGTERM) == before
