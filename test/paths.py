"""The one place that names the test data's paths: `reference/` inside the repository (origins and
licences in `reference/README.md`) and the two shipped turbine configs."""
from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "reference"
SWRT = REFERENCE / "swrt"
ROSBAG2 = REFERENCE / "rosbag2"
OPENFAST_V5_FURLING = SWRT / "openfast_v5_furling"
COMPARE = REFERENCE / "compare"
WIND_SPECS = REFERENCE / "wind_specs"
CONFIG = REPO / "config"
PAPER_CONFIG = CONFIG / "paper.yaml"
SWRT_CONFIG = CONFIG / "swrt.yaml"
