"""`run --rerun serve` and `up --rerun serve`: the Rerun gRPC server listens on loopback unless
--bind says otherwise, and ends with its parent (SIGTERM, Ctrl-C, and SIGKILL through the
parent-death signal), as `view --serve`'s does (test_view_serve.py)."""
from __future__ import annotations

import os
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from furl_twin.cli.main import main
from test_view_serve import _cleanup, _free_port, _gone, _serves_only_on, _wait_serving

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal and /proc are Linux")


def _start_run(*extra: str, stderr=subprocess.STDOUT):
    port = _free_port()
    cmd = [sys.executable, "-m", "furl_twin", "run", "--duration", "5", "--rerun", "serve", "--grpc-port", str(port),
           *extra]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "RERUN_ANALYTICS": "0"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=stderr, text=True,
                            start_new_session=True)
    return proc, {port}


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_run_serves_on_loopback_and_ends_with_sigterm_or_ctrl_c(sig):
    proc, ports = _start_run()
    kids: set[int] = set()
    try:
        kids, found = _wait_serving(proc, ports)
        assert all(addrs == {"127.0.0.1"} for addrs in found.values()), found
        proc.send_signal(sig)
        proc.wait(timeout=20)
        assert _gone(kids), f"the Rerun server outlived run --rerun serve after {sig.name}"
    finally:
        _cleanup(proc, kids)


@pytest.mark.parametrize("delay_s", [0.0, 0.05, 0.1, 0.2, 0.4])
def test_a_ctrl_c_while_the_recording_is_sent_is_not_lost(delay_s, tmp_path):
    """Ctrl-C at any moment once the server listens, the recording still being sent, ends the run at
    once with its summary and exit 0 (a KeyboardInterrupt raised inside numba's object-cache callback
    was swallowed there, and the run then served for ever)."""
    with open(tmp_path / "stderr", "w+") as err:
        proc, ports = _start_run("--json", stderr=err)
        kids: set[int] = set()
        try:
            kids, _ = _wait_serving(proc, ports)
            time.sleep(delay_s)
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=20)
            err.seek(0)
            assert proc.returncode == 0, err.read()
            assert json.loads(out)["rerun"] == "serve" and _gone(kids)
        finally:
            _cleanup(proc, kids)


def test_run_server_ends_when_its_parent_is_killed():
    proc, ports = _start_run()
    kids: set[int] = set()
    try:
        kids, _ = _wait_serving(proc, ports)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        assert _gone(kids), "the Rerun server outlived a SIGKILLed run --rerun serve"
    finally:
        _cleanup(proc, kids)


def test_run_bind_names_another_address():
    _serves_only_on(*_start_run("--bind", "0.0.0.0"), "0.0.0.0")


@pytest.mark.parametrize("args, words", [
    (["--bind", "example.org"], "--bind 'example.org': expected an IP address"),
    (["--grpc-port", "70000"], "--grpc-port 70000: must be in [1, 65535]"),
])
def test_run_bad_bind_or_port_is_refused(args, words, capsys):
    assert main(["run", "--duration", "1", "--rerun", "serve", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


@pytest.mark.ros
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_up_serves_on_loopback_and_ends_with_its_parent(tmp_path, sig):
    pytest.importorskip("rclpy")
    from ros_helpers import isolated_env, pick_domain_id

    port = _free_port()
    env = {**isolated_env(tmp_path, pick_domain_id()), "RERUN_ANALYTICS": "0"}
    cmd = [sys.executable, "-m", "furl_twin", "up", "--wind", "constant:8", "--rerun", "serve",
           "--grpc-port", str(port)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, cwd=ROOT)
    kids: set[int] = set()
    try:
        kids, found = _wait_serving(proc, {port})
        assert found == {port: {"127.0.0.1"}}, found
        proc.send_signal(sig)
        proc.wait(timeout=30)
        assert _gone(kids), f"the Rerun server outlived up --rerun serve after {sig.name}"
    finally:
        _cleanup(proc, kids)
