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
    "/twin/thrust": ("wrench",), "/twin/tail_hinge_moment": ("data",),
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
