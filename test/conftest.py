"""Test set-up shared by every test: keep ROS 2 and Rerun on this machine and in temp folders (each
pytest-xdist worker in its own ROS domain), the table cache in the checkout's .cache/, and the
two shipped turbines (config/paper.yaml, config/swrt.yaml) built once per session through the public
loader, read-only: a test that changes a value takes `spec.with_values(...)` (a copy)."""
from __future__ import annotations

import os
import sys
import tempfile
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

_tmp = tempfile.mkdtemp(prefix="furl_twin_test_")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
MAX_DOMAIN_ID = 232  # Fast DDS's ports stay below 65536 up to here


def worker_domain_id(base: int, worker: str | None) -> int:
    """The ROS domain of a pytest-xdist worker (`gw0`, `gw1`, ...): the run's own for the first, 100
    further on for each next one (wrapped to [0, MAX_DOMAIN_ID]), so that workers' nodes never meet."""
    k = int(worker[2:]) if worker and worker.startswith("gw") and worker[2:].isdigit() else 0
    return (base + 100 * k) % (MAX_DOMAIN_ID + 1)


os.environ["ROS_DOMAIN_ID"] = str(worker_domain_id(int(os.environ["ROS_DOMAIN_ID"]), os.environ.get("PYTEST_XDIST_WORKER")))
for var in ("ROS_HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME"):
    os.environ.setdefault(var, os.path.join(_tmp, var.lower()))
    os.makedirs(os.environ[var], exist_ok=True)
# the solved tables are kept per checkout, between runs (as scripts/test.sh does); a test that needs a
# cold cache sets its own
os.environ.setdefault("XDG_CACHE_HOME", str(Path(__file__).resolve().parents[1] / ".cache"))
os.environ.setdefault("RERUN_ANALYTICS", "0")

from paths import PAPER_CONFIG, SWRT_CONFIG  # noqa: E402  (after sys.path names test/)


def _snapshot(spec) -> dict:
    """Every field of a spec, copied: what the session's turbine must still hold at its end."""
    return {f.name: (dict(getattr(spec, f.name)) if f.name == "values" else np.array(getattr(spec, f.name), copy=True))
            for f in fields(spec)}


def _shared(path: Path):
    """A turbine loaded once; its tables are made read-only, and at the session's end its values must
    be what was loaded (a test that changed the shared turbine fails there, naming the field)."""
    from furl_twin.io.config import load_config

    spec = load_config(path)
    before = _snapshot(spec)
    for f in fields(spec):
        value = getattr(spec, f.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    yield spec
    after = _snapshot(spec)
    old, new = before.pop("values"), after.pop("values")
    changed = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
    changed += [k for k in before if not np.array_equal(after[k], before[k])]
    assert not changed, f"{path.name}: a test changed the shared turbine's {changed}; use spec.with_values(...)"


@pytest.fixture(scope="session")
def paper_spec():
    """config/paper.yaml as load_config builds it (the paper's turbine), shared by the whole session."""
    yield from _shared(PAPER_CONFIG)


@pytest.fixture(scope="session")
def swrt_spec():
    """config/swrt.yaml as load_config builds it (the SWRT of OpenFAST's furling cases), shared by the session."""
    yield from _shared(SWRT_CONFIG)



@pytest.fixture(scope="session")
def swrt_rotor(swrt_spec):
    """The SWRT's rotor as the analyses take it: (values, blade, BEM options, pitch rad, the blade
    stations' UA constants, the shaft frame (3, 3): rows x̂ along the shaft, ŷ lateral, ẑ up)."""
    from furl_twin.io.airfoil import blade_ua_parameters
    from furl_twin.io.tables import rotor_inputs
    from furl_twin.model import geometry

    v = swrt_spec.values
    blade, opt, pitch = rotor_inputs(v)
    xs = np.asarray(geometry.from_values(v).rotor_axis)
    zs = np.array([0.0, 0.0, 1.0]) - xs[2] * xs
    zs /= np.linalg.norm(zs)
    frame = np.array([xs, np.cross(zs, xs), zs])
    return v, blade, opt, pitch, blade_ua_parameters(blade, Path(v["blade_file"]).parent), frame
