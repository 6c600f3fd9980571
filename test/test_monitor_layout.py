"""The shipped Foxglove layout (config/foxglove_monitor.json) plots only what the monitor and the
project's layout publish, and every panel it names is placed."""
from __future__ import annotations

import json
import re

from furl_twin.io.bag import layout
from paths import CONFIG

PUBLISHED = {  # topic -> the fields a message of its type has, as the layout's paths use them
    layout.JOINT_STATES: ("position", "velocity", "effort"),
    "/twin/joint_states": ("position", "velocity", "effort"),
    "/twin/residual": ("position", "velocity"),
    layout.WIND: ("vector",), "/twin/wind": ("vector",),
    "/twin/thrust": ("wrench",), "/twin/tail_hinge_moment": ("data",), "/twin/horizontal_shear": ("data",),
}


def _panels(node) -> set[str]:
    if isinstance(node, str):
        return {node}
    return _panels(node["first"]) | _panels(node["second"])


def test_layout_plots_published_topics_and_places_every_panel():
    doc = json.loads((CONFIG / "foxglove_monitor.json").read_text())
    panels = doc["configById"]
    assert _panels(doc["layout"]) == set(panels)
    paths = [p["value"] for cfg in panels.values() for p in cfg.get("paths", [])]
    assert len(paths) >= 10
    for path in paths:
        m = re.match(r"^(/[a-z_/]+)\.([a-z_]+)", path)
        assert m and m.group(1) in PUBLISHED and m.group(2) in PUBLISHED[m.group(1)], path
    diag = [cfg["topicToRender"] for name, cfg in panels.items() if name.startswith("Diagnostic")]
    assert diag and set(diag) == {"/diagnostics"}


def test_monitor_entry_point_and_launch_node():
    """`ros2 run furl_twin monitor` names a callable; the launch file's monitor node sets only the
    node's parameters."""
    import ast
    import importlib

    import pytest

    from paths import REPO

    pytest.importorskip("rclpy")
    from furl_twin.ros.monitor_node import DEFAULTS

    m = re.search(r'"monitor = ([\w.]+):(\w+)"', (REPO / "setup.py").read_text())
    assert m and callable(getattr(importlib.import_module(m.group(1)), m.group(2)))
    tree = ast.parse((REPO / "launch" / "furl_twin.launch.py").read_text())
    calls = [c for c in ast.walk(tree) if isinstance(c, ast.Call) and getattr(c.func, "id", None) == "Node"
             and any(k.arg == "executable" and k.value.value == "monitor" for k in c.keywords)]
    assert len(calls) == 1
    params = {k.value for d in next(k.value for k in calls[0].keywords if k.arg == "parameters").elts for k in d.keys}
    assert params <= set(DEFAULTS) and "config" in params
