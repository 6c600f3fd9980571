"""`view --serve`: the Rerun server listens on loopback unless --bind says otherwise, and ends with
its parent (SIGTERM, and SIGKILL through the parent-death signal)."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from furl_twin.cli.main import main
from furl_twin.io.bag import write_run_bag
from paths import PAPER_CONFIG

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(PAPER_CONFIG)
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal and /proc are Linux")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    n = 200
    t = np.arange(n) * 0.05
    z = 0.1 * np.sin(t)
    p = tmp_path_factory.mktemp("serve") / "small.mcap"
    write_run_bag(p, t, np.column_stack([10 + z, z]), z, z, z, z, z, z, np.ones((n, 3)))
    return p


def _listening(pids: set[int], ports: set[int]) -> dict[int, set[str]]:
    """{port: local addresses} of the LISTEN sockets of `pids` on `ports`."""
    out: dict[int, set[str]] = {}
    for pid in pids:
        try:
            conns = psutil.Process(pid).net_connections(kind="tcp")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        for c in conns:
            if c.status == psutil.CONN_LISTEN and c.laddr.port in ports:
                out.setdefault(c.laddr.port, set()).add(c.laddr.ip)
    return out


def _start(bag: Path, tmp_path: Path, *extra: str):
    web, grpc = _free_port(), _free_port()
    cmd = [sys.executable, "-m", "furl_twin", "view", str(bag), "--config", PAPER, "-o", str(tmp_path / "v.rrd"),
           "--serve", "--web-port", str(web), "--grpc-port", str(grpc), *extra]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN_ANALYTICS": "0"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    return proc, {web, grpc}


def _wait_serving(proc, ports: set[int], timeout: float = 90.0) -> tuple[set[int], dict[int, set[str]]]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, proc.stdout.read()
        kids = {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
        found = _listening(kids, ports)
        if set(found) == ports:
            return kids, found
        time.sleep(0.3)
    raise AssertionError(f"server did not listen on {ports} within {timeout} s")


def _gone(pids: set[int], timeout: float = 15.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        if not alive:
            return True
        time.sleep(0.2)
    return False


def _cleanup(proc, kids: set[int]) -> None:
    for pid in [proc.pid, *kids]:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=10)


def test_serves_on_loopback_and_ends_with_sigterm(bag, tmp_path):
    proc, ports = _start(bag, tmp_path)
    kids: set[int] = set()
    try:
        kids, found = _wait_serving(proc, ports)
        assert all(addrs == {"127.0.0.1"} for addrs in found.values()), found
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
        assert _gone(kids), "the Rerun server outlived view --serve after SIGTERM"
    finally:
        _cleanup(proc, kids)


def test_server_ends_when_its_parent_is_killed(bag, tmp_path):
    proc, ports = _start(bag, tmp_path)
    kids: set[int] = set()
    try:
        kids, _ = _wait_serving(proc, ports)
        proc.send_signal(signal.SIGKILL)  # no clean-up runs: the parent-death signal must end the server
        proc.wait(timeout=10)
        assert _gone(kids), "the Rerun server outlived a SIGKILLed view --serve"
    finally:
        _cleanup(proc, kids)


def _serves_only_on(proc, ports: set[int], address: str) -> None:
    """Every server of `proc` (and its children) listens on `address` alone; then they are ended."""
    kids: set[int] = set()
    try:
        kids, found = _wait_serving(proc, ports)
        assert all(addrs == {address} for addrs in found.values()), found
    finally:
        _cleanup(proc, kids)


def test_bind_names_another_address(bag, tmp_path):
    _serves_only_on(*_start(bag, tmp_path, "--bind", "0.0.0.0"), "0.0.0.0")


def test_bad_bind_is_refused(bag, tmp_path, capsys):
    assert main(["view", str(bag), "--config", PAPER, "-o", str(tmp_path / "v.rrd"), "--serve", "--bind", "example.org"]) == 2
    assert "--bind 'example.org': expected an IP address" in capsys.readouterr().err
