"""The generated URDF moves like the model: forward kinematics of its joints against the geometry."""
from __future__ import annotations

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from furl_twin import schema
from furl_twin.io.config import read_values, resolve_paths
from furl_twin.io.urdf import config_urdf, urdf_text
from furl_twin.model import geometry
from furl_twin.model.frames import rot_axis

REPO = Path(__file__).resolve().parents[1]
#: shipped URDFs and the yaw-bearing height they were generated with (SWRT: OpenFAST TowerHt)
SHIPPED = {"paper": 18.0, "swrt": 34.0}


def values_of(name: str) -> dict:
    p = REPO / "config" / f"{name}.yaml"
    return schema.validate_values(resolve_paths(read_values(p), p.parent))


def _rpy(r, p, y) -> np.ndarray:
    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    return rz(y) @ ry(p) @ rx(r)


def _origin(el) -> np.ndarray:
    t = np.eye(4)
    o = el.find("origin")
    if o is not None:
        t[:3, :3] = _rpy(*[float(v) for v in o.get("rpy", "0 0 0").split()])
        t[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
    return t


class Robot:
    """A tiny URDF forward-kinematics model (enough for this tree)."""

    def __init__(self, text: str):
        self.root = ET.fromstring(text)
        self.joints = {j.get("name"): j for j in self.root.findall("joint")}
        self.links = {ln.get("name"): ln for ln in self.root.findall("link")}
        self.parent = {j.find("child").get("link"): j for j in self.joints.values()}

    def link_pose(self, link: str, q: dict) -> np.ndarray:
        if link not in self.parent:
            return np.eye(4)
        j = self.parent[link]
        t = self.link_pose(j.find("parent").get("link"), q) @ _origin(j)
        if j.get("type") in ("continuous", "revolute"):
            axis = np.array([float(v) for v in j.find("axis").get("xyz").split()])
            m = np.eye(4)
            m[:3, :3] = rot_axis(axis / np.linalg.norm(axis), q.get(j.get("name"), 0.0))
            t = t @ m
        return t


@pytest.mark.parametrize("name", ["paper", "swrt"])
def test_kinematics_follow_the_geometry(name):
    v = values_of(name)
    g = geometry.from_values(v)
    h = 12.5
    robot = Robot(urdf_text(v, tower_height_m=h))
    assert {"yaw", "furl", "rotor"} <= set(robot.joints)
    assert robot.joints["yaw"].get("type") == "continuous" and robot.joints["rotor"].get("type") == "continuous"
    lim = robot.joints["furl"].find("limit")
    assert float(lim.get("lower")) == pytest.approx(math.radians(v["furl_lower_deg"]))
    assert float(lim.get("upper")) == pytest.approx(math.radians(v["furl_upper_deg"]))
    for yaw, furl in [(0.0, 0.0), (0.7, 0.4), (-2.0, 1.1)]:
        q = {"yaw": yaw, "furl": furl, "rotor": 0.3}
        rz = rot_axis(np.array([0.0, 0.0, 1.0]), yaw)
        top = np.array([0.0, 0.0, h])
        cm, vane = g.tail_at(furl)
        tail = robot.link_pose("tail", q)
        cm_urdf = tail @ _origin(robot.links["tail"].find("inertial"))
        np.testing.assert_allclose(cm_urdf[:3, 3], top + rz @ cm, atol=1e-6)
        vane_urdf = tail @ _origin(robot.links["tail"].findall("visual")[-1])
        np.testing.assert_allclose(vane_urdf[:3, 3], top + rz @ vane, atol=1e-6)
        # frame `rotor` (the thrust's): at the rotor centre, x along the shaft downwind, not spinning
        rotor = robot.link_pose("rotor", q)
        np.testing.assert_allclose(rotor[:3, 3], top + rz @ g.rotor_center, atol=1e-6)
        np.testing.assert_allclose(rotor[:3, 0], rz @ g.rotor_axis, atol=1e-9)
        assert abs(rotor[2, 1]) < 1e-9  # its y axis stays horizontal
        # the hub spins about the shaft with the `rotor` joint
        hub = robot.link_pose("hub", q)
        np.testing.assert_allclose(hub[:3, :3], rotor[:3, :3] @ rot_axis(np.array([1.0, 0, 0]), 0.3), atol=1e-9)
    assert float(robot.links["tail"].find("inertial/mass").get("value")) == pytest.approx(v["MT"])


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_urdf_is_up_to_date(name):
    shipped = (REPO / "urdf" / f"{name}.urdf").read_text()
    assert shipped == config_urdf(REPO / "config" / f"{name}.yaml", tower_height_m=SHIPPED[name]), (
        f"regenerate: furl-twin urdf --config config/{name}.yaml --tower-height {SHIPPED[name]:g} -o urdf/{name}.urdf")


def test_cli_writes_and_refuses(tmp_path):
    out = tmp_path / "t.urdf"
    r = subprocess.run([sys.executable, "-m", "furl_twin", "urdf", "--config", "config/swrt.yaml", "-o", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    Robot(out.read_text())
    r = subprocess.run([sys.executable, "-m", "furl_twin", "urdf", "--config", str(tmp_path / "none.yaml")],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "none.yaml" in r.stderr
