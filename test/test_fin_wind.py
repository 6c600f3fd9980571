"""The tail fin's wind at its own point in a sampled field (furl_twin/sim/fin_wind.py): placed where
the kernel reads it, it reaches the vane and not the rotor, it changes nothing in a field that is
already linear, and `furl-twin run` / `compare --wind` take it for sampled fields only."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from furl_twin.model import geometry, params as P
from furl_twin.model.dynamics import lagrange
from furl_twin.sim import fin_wind, runner
from furl_twin.sim.twin import OUT_NAMES, Twin
from furl_twin.wind.fullfield import FullField
from furl_twin.wind.grid import GridField
from paths import REPO

AUX = OUT_NAMES[6:]


def _jac(w):
    return w[..., 3:].reshape(w.shape[:-1] + (3, 3)).swapaxes(-1, -2)


def test_field_offsets_are_where_the_kernel_reads(paper_spec):
    tw = Twin(paper_spec)
    p, g = tw.params[0], geometry.from_values(tw.values[0])
    for yaw, furl in ((0.0, 0.0), (-0.4, 0.6), (2.0, 1.1)):
        dc, aw, df = geometry.field_offsets(g, yaw, furl)
        c, s = math.cos(yaw), math.sin(yaw)
        rc, ax = lagrange._v(p, P.RC), lagrange._v(p, P.RAX)
        vp = np.add(lagrange._v(p, P.HINGE), lagrange._rot(p, P.V_PAR, math.cos(furl), math.sin(furl)))
        np.testing.assert_allclose(dc, [c * rc[0] - s * rc[1], s * rc[0] + c * rc[1], 0.0], atol=1e-12)
        np.testing.assert_allclose(aw, [c * ax[0] - s * ax[1], s * ax[0] + c * ax[1], ax[2]], atol=1e-12)
        np.testing.assert_allclose(df, [c * vp[0] - s * vp[1], s * vp[0] + c * vp[1], vp[2] - rc[2]], atol=1e-12)


def test_fin_value_moves_only_the_fin():
    rng = np.random.default_rng(3)
    w = np.concatenate([np.tile([15.0, -3.0, 0.5], (2, 1)), rng.normal(0.0, 0.3, (2, 9))], axis=1)
    aw = np.array([[0.95, 0.3, -0.05], [0.8, -0.6, 0.0]])
    aw /= np.linalg.norm(aw, axis=1, keepdims=True)
    dc, df = np.array([[-0.6, 0.3, 0.0], [0.2, -0.5, 0.0]]), np.array([[2.8, 1.2, 0.4], [2.0, -2.1, 0.3]])
    target = np.array([[13.0, -1.0, 0.9], [16.0, 2.0, -0.4]])
    out = fin_wind.with_fin_value(w, target, df, dc, aw)
    J0, J1 = _jac(w), _jac(out)
    for j in range(2):
        np.testing.assert_allclose(out[j, :3] + J1[j] @ df[j], target[j], atol=1e-12)
        np.testing.assert_allclose(out[j, :3] + J1[j] @ dc[j], w[j, :3] + J0[j] @ dc[j], atol=1e-12)
        e1 = np.cross(aw[j], [0.0, 0.0, 1.0])
        for e in (e1, np.cross(aw[j], e1)):  # every gradient across the rotor plane
            np.testing.assert_allclose(J1[j] @ e, J0[j] @ e, atol=1e-12)


def test_fin_value_reaches_the_vane_not_the_rotor(paper_spec):
    """Through Twin.derivatives: the rotor's loads stay, the vane's change as its wind does."""
    tw = Twin(paper_spec)
    yaw, furl = math.radians(-25.0), math.radians(15.0)
    x = np.array([[yaw, furl, 0.0, 0.0, 30.0, 0.0]])
    w = np.concatenate([[12.0, -2.0, 0.3], np.random.default_rng(7).normal(0.0, 0.3, 9)])
    dc, aw, df = geometry.field_offsets(geometry.from_values(tw.values[0]), yaw, furl)
    plane = w[:3] + _jac(w) @ df
    base = dict(zip(AUX, tw.derivatives(x, w[None])[1][0]))
    for gust, sign in ((2.0, 1.0), (-2.0, -1.0)):  # more lateral wind at the fin: its yaw moment moves with it
        moved = dict(zip(AUX, tw.derivatives(x, fin_wind.with_fin_value(w, plane + [0.0, gust, 0.0], df, dc, aw)[None])[1][0]))
        for k in ("thrust", "rotor_torque", "yaw_moment_rotor", "wake_deficit"):
            assert moved[k] == pytest.approx(base[k], rel=1e-9, abs=1e-9)
        assert abs(moved["yaw_moment_vane"] - base["yaw_moment_vane"]) > 1.0
        assert moved["vane_speed"] != pytest.approx(base["vane_speed"], rel=1e-6)
    same = dict(zip(AUX, tw.derivatives(x, fin_wind.with_fin_value(w, plane, df, dc, aw)[None])[1][0]))
    for k in AUX:
        assert same[k] == pytest.approx(base[k], rel=1e-9, abs=1e-9)


def _linear_grid(heading: float = 0.0) -> GridField:
    """A steady field linear in y' and z on a grid: its disk fit is exact, so is the fin's plane."""
    y = np.linspace(-4.0, 4.0, 9)
    z = 18.0 + y
    yy, zz = np.meshgrid(y, z, indexing="ij")
    vel = np.empty((4, 9, 9, 3))
    vel[..., 0] = 11.0 + 0.3 * yy - 0.2 * (zz - 18.0)
    vel[..., 1] = 1.0 - 0.25 * yy + 0.1 * (zz - 18.0)
    vel[..., 2] = 0.2 + 0.05 * yy
    return GridField(vel, y0=-4.0, dy=1.0, z0=14.0, dz=1.0, dt=1.0, u_mean=11.0, z_ref=18.0, periodic=True,
                     heading_rad=heading, label="linear")


def test_a_linear_sampled_field_gives_the_linear_path(paper_spec):
    field = _linear_grid(0.2)
    t = np.arange(300) * 0.01
    a, b = Twin(paper_spec), Twin(paper_spec)
    for tw in (a, b):
        tw.set_state(yaw=0.3, furl=0.2, rotor_speed=40.0)
    lin = runner.sample_wind(field, t, a)
    out_a = a.advance(lin, 0.01)
    out_b = fin_wind.advance(b, field, t, 0.01, lin)
    np.testing.assert_allclose(out_b.data, out_a.data, rtol=1e-9, atol=1e-9)


def _small_field() -> FullField:
    return FullField(11.0, 0.2, 4, hub_height_m=18.0, size_m=6.0, points=7, dt_s=0.05, window_s=40.0)


def test_run_gives_a_sampled_field_to_the_fin_and_an_analytic_one_the_plane(paper_spec):
    field = _small_field()
    plain = copy.copy(field)
    plain.sampled = False  # the same field through the linear path
    new = runner.run(Twin(paper_spec), field, 5.0).out
    old = runner.run(Twin(paper_spec), plain, 5.0).out
    tw = Twin(paper_spec)
    t = runner.sample_times(5.0, 100.0)
    direct = fin_wind.advance(tw, field, t, 0.01)
    np.testing.assert_array_equal(new.data[1:], direct.data)
    np.testing.assert_array_equal(new.data[0], old.data[0])
    assert np.abs(np.degrees(new.furl - old.furl)).max() > 0.05  # the fin's own wind moves the tail
    assert not fin_wind.sampled(plain) and fin_wind.sampled(field)


def test_update_interval_is_whole_output_intervals():
    assert fin_wind.update_intervals(0.01, 0.01) == 1
    assert fin_wind.update_intervals(0.01) == round(fin_wind.UPDATE_S / 0.01)
    assert fin_wind.update_intervals(0.01, 0.05) == 5
    assert fin_wind.update_intervals(0.1, 0.01) == 1


@pytest.mark.slow
def test_ff16a_compare_with_the_fin_at_its_point(swrt_spec):
    """docs/validation.md's FF16A row: `compare --wind log:FF16A.bts?from=25` (the plane alone: 2.94°, 2.45°)."""
    from furl_twin.analysis.compare import compare
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.wind.spec import parse_wind_spec

    d = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
    m = MeasuredTrace.from_bag(d / "SWRT_FF16A.mcap")
    s = compare(m, swrt_spec, wind=parse_wind_spec(f"log:{d / 'FF16A.bts'}?from=25")).summary
    assert s["furl"]["rmse_deg"] < 1.6 and s["yaw"]["rmse_deg"] < 1.8
