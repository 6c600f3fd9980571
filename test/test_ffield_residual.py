"""scripts/ffield_residual.py's winds made from the twin's state: the fin's own point set without
touching what the rotor reads, and the true disk's fit reproducing a field that is already linear."""
from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from furl_twin.io.config import load_config
from furl_twin.sim.twin import OUT_NAMES, Twin
from paths import PAPER_CONFIG, REPO

_spec = importlib.util.spec_from_file_location("ffield_residual", REPO / "scripts" / "ffield_residual.py")
fr = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fr)

AUX = OUT_NAMES[6:]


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


def test_fin_point_moves_only_the_fin():
    rng = np.random.default_rng(3)
    w = _field(rng)
    aw, e1, e2 = _frame(math.radians(-30.0))
    dc, df = np.array([-0.6, 0.3, 0.0]), np.array([2.8, 1.2, 0.4])
    target = np.array([13.0, -1.0, 0.9])
    out = fr.with_fin_point(w, target, df, dc, aw)
    J0, J1 = fr.jacobian(w), fr.jacobian(out)
    np.testing.assert_allclose(out[:3] + J1 @ df, target, atol=1e-12)
    np.testing.assert_allclose(out[:3] + J1 @ dc, w[:3] + J0 @ dc, atol=1e-12)
    for e in (e1, e2):  # the in-plane gradient of every component, so of the normal wind too
        np.testing.assert_allclose(J1 @ e, J0 @ e, atol=1e-12)


def test_disk_fit_of_a_linear_field_is_that_field():
    rng = np.random.default_rng(5)
    w = _field(rng)
    aw, e1, e2 = _frame(math.radians(-40.0))
    dc = np.array([-0.5, 0.4, 0.0])
    J = fr.jacobian(w)
    coef = np.array([w[:3] + J @ dc, J @ e1, J @ e2])
    np.testing.assert_allclose(fr.disk_fit_wind(w, coef, dc, aw, e1, e2), w, atol=1e-12)


@pytest.fixture(scope="module")
def paper_twin():
    return Twin(load_config(PAPER_CONFIG))


def test_fin_point_in_the_kernel(paper_twin):
    """Through Twin.derivatives: the rotor's loads stay, the vane's change (it reads the new point)."""
    from furl_twin.model import params as P
    from furl_twin.model.dynamics import lagrange

    tw = paper_twin
    p = tw.params[0]
    yaw, furl = math.radians(-25.0), math.radians(15.0)
    x = np.array([[yaw, furl, 0.0, 0.0, 30.0, 0.0]])
    rng = np.random.default_rng(7)
    w = _field(rng)
    centre, aw, _, _, rz = fr.frames(yaw, p, P, lagrange, float(tw.values[0]["hub_height"]))
    dc = centre - np.array([0.0, 0.0, float(tw.values[0]["hub_height"])])
    vp = np.array(lagrange._v(p, P.HINGE)) + np.array(lagrange._rot(p, P.V_PAR, math.cos(furl), math.sin(furl)))
    df = rz @ np.array([vp[0], vp[1], 0.0])
    df[2] = vp[2] - lagrange._v(p, P.RC)[2]
    base = dict(zip(AUX, tw.derivatives(x, w[None])[1][0]))
    moved = dict(zip(AUX, tw.derivatives(x, fr.with_fin_point(w, w[:3] + fr.jacobian(w) @ df + [0.0, 2.0, 0.0],
                                                                 df, dc, aw)[None])[1][0]))
    for k in ("thrust", "rotor_torque", "yaw_moment_rotor"):
        assert moved[k] == pytest.approx(base[k], rel=1e-9, abs=1e-9)
    assert abs(moved["yaw_moment_vane"] - base["yaw_moment_vane"]) > 1.0
