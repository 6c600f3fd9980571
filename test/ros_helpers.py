"""Helpers for tests and benchmarks (bench/ puts test/ on its path) that run real nodes in real
processes over DDS.

Every process gets an isolated ROS environment: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, one
ROS_DOMAIN_ID per run, and ROS_HOME / XDG_CONFIG_HOME / XDG_DATA_HOME in a temp folder, so runs
on a shared machine never see each other. `Probe` is an rclpy node in the calling process (its own
context) that subscribes, calls services and sets parameters like any other process would.
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

REPO = Path(__file__).resolve().parents[1]


def pick_domain_id() -> int:
    """The exported ROS_DOMAIN_ID if there is one, else a random id in [1, 100] (parallel runs rarely share one)."""
    given = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if given.isdigit():
        return int(given)
    return random.Random(os.getpid() ^ time.time_ns()).randint(1, 100)


def isolated_env(home: Path, domain_id: int) -> dict[str, str]:
    """Environment for a process that starts ROS nodes: localhost discovery, own domain and folders."""
    home = Path(home)
    for sub in ("ros", "config", "data"):
        (home / sub).mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.update({
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": str(domain_id),
        "ROS_HOME": str(home / "ros"),
        "ROS_LOG_DIR": str(home / "ros" / "log"),
        "XDG_CONFIG_HOME": str(home / "config"),
        "XDG_DATA_HOME": str(home / "data"),
        "PYTHONUNBUFFERED": "1",
    })
    env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def apply_env(env: dict[str, str]) -> None:
    """Make this process use `env`'s ROS settings (before creating an rclpy context)."""
    for key in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID", "ROS_HOME", "ROS_LOG_DIR", "XDG_CONFIG_HOME",
                "XDG_DATA_HOME"):
        os.environ[key] = env[key]


class Proc:
    """A child process (`python -m furl_twin ...` or any command) with its output in a log file."""

    def __init__(self, args: list[str], env: dict[str, str], log: Path, *, module: bool = True, cwd: Path | None = None):
        self.log_path = Path(log)
        self._log = open(self.log_path, "wb")
        cmd = [sys.executable, "-m", "furl_twin", *args] if module else list(args)
        self.p = subprocess.Popen(cmd, env=env, stdout=self._log, stderr=subprocess.STDOUT, cwd=cwd or REPO,
                                  start_new_session=True)
        self.started = time.monotonic()

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def wait_for_output(self, text: str, timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.output():
                return True
            if self.p.poll() is not None:
                return text in self.output()
            time.sleep(0.05)
        return False

    def wait_signal_handlers(self, timeout: float = 20.0) -> bool:
        """Wait until the process catches SIGTERM (Linux: /proc/PID/status SigCgt), i.e. its first
        line ran and `furl_twin.signals` is installed; False if it exits or the time runs out."""
        bit = 1 << (signal.SIGTERM - 1)
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.p.poll() is None:
            try:
                with open(f"/proc/{self.p.pid}/status") as f:
                    caught = next((int(line.split()[1], 16) for line in f if line.startswith("SigCgt:")), 0)
            except OSError:
                caught = 0
            if caught & bit:
                return True
            time.sleep(0.002)
        return False

    def signal(self, sig: int) -> None:
        if self.p.poll() is None:
            self.p.send_signal(sig)

    def wait(self, timeout: float = 20.0) -> int:
        try:
            return self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise

    def kill(self) -> None:
        """SIGKILL the process (only this one, by its pid) and reap it."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGKILL)
            self.p.wait(timeout=10)

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then SIGKILL if it does not exit in time; returns the exit code."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill()
        self._log.close()
        return self.p.returncode


class Probe:
    """An rclpy node in its own context, spun in a background thread."""

    def __init__(self, name: str = "furl_twin_probe"):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        self.lock = threading.Lock()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context is shutting down
                if self._stop.is_set():
                    return
                raise

    def collect(self, msg_cls, topic: str, *, depth: int = 1000, reliable: bool = True,
                transient_local: bool = False) -> list:
        """Subscribe; returns a list that fills with (receive monotonic time, message)."""
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        out: list = []
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE)

        def cb(msg) -> None:
            with self.lock:
                out.append((time.monotonic(), msg))
        self.node.create_subscription(msg_cls, topic, cb, qos)
        return out

    def wait_until(self, cond: Callable[[], bool], timeout: float = 10.0, step: float = 0.02) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            time.sleep(step)
        return cond()

    def call(self, srv_cls, name: str, request, timeout: float = 10.0) -> Any:
        client = self.node.create_client(srv_cls, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {name} not available")
        fut = client.call_async(request)
        end = time.monotonic() + timeout
        while not fut.done():
            if time.monotonic() > end:
                raise TimeoutError(f"service {name} did not answer")
            time.sleep(0.01)
        self.node.destroy_client(client)
        return fut.result()

    def set_parameters(self, node_name: str, params: dict[str, Any], timeout: float = 10.0) -> list:
        """SetParameters on another node; returns the SetParametersResult list."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in params.items()])
        return list(self.call(SetParameters, f"{node_name}/set_parameters", req, timeout).results)

    def get_parameters(self, node_name: str, names: list[str], timeout: float = 10.0) -> list:
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        res = self.call(GetParameters, f"{node_name}/get_parameters", GetParameters.Request(names=names), timeout)
        return [parameter_value_to_python(v) for v in res.values]

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self._thread.join(timeout=5)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
