"""A Rerun server in its own process: on loopback unless told otherwise, and ending with its parent.

rerun-sdk 0.41's in-process `serve_grpc` takes no bind address and listens on every interface, and
the pip `rerun` wrapper script runs the server as its own child, out of reach of signals. So the
servers of `view --serve`, `run --rerun serve` and `up --rerun serve` are the Rerun CLI binary
itself, started with `--bind`, in a process group of their own that is ended (SIGTERM, then
SIGKILL) when `RerunServer.stop` runs, and on Linux also, through the parent-death signal, when
the parent dies without cleaning up (SIGKILL).
"""
from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from furl_twin.errors import FurlTwinError

LOOPBACK = "127.0.0.1"


class RerunError(FurlTwinError):
    """A Rerun recording cannot be written or a viewer cannot be reached."""


def rerun_executable() -> str:
    """The `rerun` command (the pip wrapper script is fine for a viewer)."""
    here = Path(sys.executable).parent / "rerun"
    exe = str(here) if here.exists() else shutil.which("rerun")
    if not exe:
        raise RerunError("the Rerun viewer executable 'rerun' is not installed (pip install rerun-sdk)")
    return exe


def rerun_binary() -> str:
    """The Rerun CLI binary itself, not the pip wrapper script that runs it as its own child (so that
    signals and the parent-death signal reach the server)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file() and os.access(exe, os.X_OK):
            return str(exe)
    except ImportError:
        pass
    return rerun_executable()


def _die_with_parent() -> None:
    """In the child before exec (Linux): get SIGTERM when the parent dies, however it dies."""
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def local_host(bind: str) -> str:
    """The address this machine reaches a server bound to `bind` at (a wildcard: loopback)."""
    if bind in ("0.0.0.0", "::", LOOPBACK):
        return LOOPBACK
    return f"[{bind}]" if ":" in bind else bind


class RerunServer:
    """The Rerun CLI as a server process (`grpc` or `web`); `stop` ends its process group."""

    def __init__(self, args: list[str], bind: str, grpc_port: int):
        self.bind, self.grpc_port = bind, int(grpc_port)
        cmd = [rerun_binary(), *args, "--bind", bind]
        try:
            self.proc = subprocess.Popen(cmd, start_new_session=True, stdin=subprocess.DEVNULL,
                                         preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        except OSError as e:
            raise RerunError(f"cannot start the Rerun server {cmd[0]}: {e.strerror or e}") from None

    @classmethod
    def grpc(cls, bind: str = LOOPBACK, port: int = 9876, memory_limit: str = "25%") -> "RerunServer":
        """A gRPC proxy an SDK logs to and viewers connect to (it keeps the data for late viewers,
        up to `memory_limit`)."""
        return cls(["--serve-grpc", "--port", str(int(port)), "--server-memory-limit", memory_limit], bind, port)

    @classmethod
    def web(cls, rrd, bind: str = LOOPBACK, web_port: int = 9090, grpc_port: int = 9876) -> "RerunServer":
        """The web viewer and gRPC server hosting the recording `rrd`."""
        return cls(["--serve-web", "--web-viewer-port", str(int(web_port)), "--port", str(int(grpc_port)), str(rrd)],
                   bind, grpc_port)

    @property
    def url(self) -> str:
        """The gRPC proxy URL, as this machine reaches it."""
        return f"rerun+http://{local_host(self.bind)}:{self.grpc_port}/proxy"

    def wait_listening(self, timeout: float = 30.0) -> None:
        """Wait until the gRPC port takes connections; RerunError if the server exits or is too slow."""
        host = local_host(self.bind).strip("[]")
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RerunError(f"the Rerun server exited with code {self.proc.returncode} "
                                 f"(is port {self.grpc_port} on {self.bind} taken?)")
            try:
                with socket.create_connection((host, self.grpc_port), timeout=0.5):
                    return
            except OSError:
                time.sleep(0.1)
        self.stop()
        raise RerunError(f"the Rerun server did not listen on {self.bind} port {self.grpc_port} within {timeout:g} s")

    def wait(self) -> int:
        """Until the server exits (Ctrl-C, or SIGTERM turned into KeyboardInterrupt, interrupts it)."""
        return self.proc.wait()

    def stop(self) -> None:
        """End the server's process group: SIGTERM, SIGKILL after 5 s (it does not stop on SIGINT)."""
        if self.proc.poll() is not None:
            return
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(self.proc.pid, sig)
                self.proc.wait(timeout=5)
                return
            except ProcessLookupError:
                return
            except subprocess.TimeoutExpired:
                continue


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """While active, SIGTERM raises KeyboardInterrupt in the main thread, so a serving command
    cleans up on SIGTERM as on Ctrl-C."""
    def _stop(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, _stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def stop_requests() -> Iterator[threading.Event]:
    """While active, SIGINT and SIGTERM only set the event yielded: a stop asked for while the
    recording is still being sent is kept for the serving loop to see, where a KeyboardInterrupt
    raised inside a library's callback can be lost (numba's object-cache callback swallows it, and
    serving then never ends). Main thread only; elsewhere the event is never set."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old = {s: signal.signal(s, lambda signum, frame: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
