"""scripts/ffield_residual.py's winds made from the twin's state: the true disk's fit reproducing a
field that is already linear (the fin's own point is the product's: test/test_fin_wind.py)."""
from __future__ import annotations

import importlib.util
import math

import numpy as np

from paths import REPO

_spec = importlib.util.spec_from_file_location("ffield_residual", REPO / "scripts" / "ffield_residual.py")
fr = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fr)

def _field(rng) -> np.ndarray:
    w = np.empty(12)
    w[:3] = (15.0, -3.0, 0.5)
    w[3:] = rng.normal(0.0, 0.3, 9)
    return w


def _frame(yaw: float):
    aw = np.array([math.cos(yaw), math.sin(yaw), -0.05])
    aw /= np.linalg.norm(aw)
    e1 = np.cross(aw, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    return aw, e1, np.cross(aw, e1)


def test_disk_fit_of_a_linear_field_is_that_field():
    rng = np.random.default_rng(5)
    w = _field(rng)
    aw, e1, e2 = _frame(math.radians(-40.0))
    dc = np.array([-0.5, 0.4, 0.0])
    J = fr.jacobian(w)
    coef = np.array([w[:3] + J @ dc, J @ e1, J @ e2])
    np.testing.assert_allclose(fr.disk_fit_wind(w, coef, dc, aw, e1, e2), w, atol=1e-12)
