"""Where the tests find the workplace's reference data: shared/ beside the repository (CI's
layout), else /work/shared."""
from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
_beside = REPO.parent / "shared"
SHARED = _beside if _beside.is_dir() else Path("/work/shared")
SWRT = SHARED / "reference" / "swrt"
ROSBAG2 = SHARED / "reference" / "rosbag2"
