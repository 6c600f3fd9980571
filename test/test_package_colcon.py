"""colcon builds the package in a fresh workspace, and the installed `sim` executable publishes."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.slow]

from sensor_msgs.msg import JointState  # noqa: E402

from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
COLCON = Path(sys.executable).parent / "colcon"
SOURCES = ("package.xml", "setup.py", "setup.cfg", "resource", "furl_twin", "config", "launch", "urdf")


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if not COLCON.exists():
        pytest.skip("colcon is not installed next to this Python")
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "furl_twin"
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", "*.egg-info")
    for name in SOURCES:
        p = REPO / name
        (shutil.copytree(p, src / name, ignore=ignore) if p.is_dir() else shutil.copy2(p, src / name))
    env = isolated_env(ws / "home", pick_domain_id())
    env.pop("PYTHONPATH", None)
    r = subprocess.run([str(COLCON), "build", "--base-paths", "src"], cwd=ws, env=env, capture_output=True,
                       text=True, timeout=180)
    assert r.returncode == 0, r.stdout + r.stderr
    prefix = ws / "install" / "furl_twin"
    site = next((prefix / "lib").glob("python3*/site-packages"))
    # the documented step after a build: `ros2 run furl_twin furl-twin compile` caches the installed kernels
    r = subprocess.run([str(prefix / "lib" / "furl_twin" / "furl-twin"), "compile"], cwd=ws, capture_output=True,
                       text=True, timeout=300, env=dict(env, AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site)))
    assert r.returncode == 0 and str(site) in r.stdout, r.stdout + r.stderr
    return ws, env


def test_install_layout(workspace):
    ws, _ = workspace
    prefix = ws / "install" / "furl_twin"
    for exe in ("sim", "wind", "recorder"):
        assert os.access(prefix / "lib" / "furl_twin" / exe, os.X_OK), exe
    share = prefix / "share" / "furl_twin"
    for rel in ("package.xml", "config/paper.yaml", "launch/furl_twin.launch.py", "urdf/paper.urdf"):
        assert (share / rel).is_file(), rel
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "furl_twin").is_file()


def test_installed_sim_publishes(workspace, tmp_path):
    ws, env = workspace
    prefix = ws / "install" / "furl_twin"
    site = next((prefix / "lib").glob("python3*/site-packages"))
    env = dict(env, AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site))
    apply_env(env)
    probe = Probe()
    js = probe.collect(JointState, "/joint_states")
    sim = Proc([str(prefix / "lib" / "furl_twin" / "sim"), "--ros-args", "-p", "wind_spec:=constant:9"],
               env, tmp_path / "sim.log", module=False, cwd=tmp_path)
    try:
        ok = probe.wait_until(lambda: len(js) >= 20, timeout=40)
    finally:
        code = sim.stop()
        probe.close()
    log = sim.output()
    assert ok, log
    assert code == 0, log
    assert str(prefix / "share" / "furl_twin" / "config" / "paper.yaml") in log  # the installed config, not the repo's
    assert "compiling the numba kernels" not in log  # cached by the compile step
    assert list(js[-1][1].name) == ["yaw", "furl", "rotor"]
