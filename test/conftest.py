"""Test set-up shared by every test: keep ROS 2 and Rerun on this machine and in temp folders."""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

_tmp = tempfile.mkdtemp(prefix="furl_twin_test_")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
for var in ("ROS_HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):
    os.environ.setdefault(var, os.path.join(_tmp, var.lower()))
    os.makedirs(os.environ[var], exist_ok=True)
os.environ.setdefault("RERUN_ANALYTICS", "0")
