"""The ament_python package files: package.xml, setup.cfg, entry points, the launch file."""
from __future__ import annotations

import ast
import configparser
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LAUNCH = REPO / "launch" / "furl_twin.launch.py"
EXEC_DEPENDS = {"rclpy", "sensor_msgs", "geometry_msgs", "std_msgs", "rcl_interfaces", "rosgraph_msgs",
                "diagnostic_msgs", "std_srvs"}


def test_package_xml():
    catkin_pkg = pytest.importorskip("catkin_pkg.package")
    pkg = catkin_pkg.parse_package(str(REPO / "package.xml"))
    pkg.validate()
    assert pkg.package_format == 3 and pkg.name == "furl_twin"
    assert pkg.get_build_type() == "ament_python"
    deps = {d.name for d in pkg.exec_depends}
    assert EXEC_DEPENDS <= deps
    assert {"python3-numpy", "python3-scipy", "python3-yaml"} <= deps
    setup = (REPO / "setup.py").read_text()
    assert re.search(r'version="%s"' % re.escape(pkg.version), setup)


def test_setup_cfg_and_entry_points():
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg["install"]["install_scripts"] == "$base/lib/furl_twin"
    assert (REPO / "resource" / "furl_twin").is_file()
    setup = (REPO / "setup.py").read_text()
    for exe in ("sim", "wind", "recorder"):
        m = re.search(rf'"{exe} = ([\w.]+):(\w+)"', setup)
        assert m, exe
        assert callable(getattr(importlib.import_module(m.group(1)), m.group(2)))


def _launch_nodes(tree: ast.Module) -> dict[str, set[str]]:
    """{executable: parameter names} of the launch_ros Node(...) calls of the launch file."""
    out: dict[str, set[str]] = {}
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", None) == "Node":
            kw = {k.arg: k.value for k in call.keywords}
            exe = kw["executable"].value
            names = set()
            for item in getattr(kw.get("parameters"), "elts", []):
                if isinstance(item, ast.Dict):
                    names |= {k.value for k in item.keys}
            out[exe] = names
    return out


def test_launch_file():
    text = LAUNCH.read_text()
    tree = ast.parse(text)
    compile(text, str(LAUNCH), "exec")
    assert any(isinstance(f, ast.FunctionDef) and f.name == "generate_launch_description" for f in tree.body)
    pytest.importorskip("rclpy")
    from furl_twin.ros import recorder, sim_node, wind_node

    nodes = _launch_nodes(tree)
    own = {"sim": set(sim_node.NODE_PARAMS), "wind": set(wind_node.NODE_PARAMS) | {"use_sim_time"},
           "recorder": set(recorder.NODE_PARAMS) | {"use_sim_time"}}
    for exe, params in own.items():
        assert nodes[exe] <= params, (exe, nodes[exe] - params)
    assert "robot_state_publisher" in nodes
    if importlib.util.find_spec("launch_ros") is not None:  # a ROS install: really build the description
        spec = importlib.util.spec_from_file_location("furl_twin_launch", LAUNCH)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        assert len(mod.generate_launch_description().entities) >= 4
