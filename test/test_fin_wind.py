"""The rotor's and the tail fin's wind in a sampled field (furl_twin/sim/fin_wind.py): the fin's
point placed where the kernel reads it, its value reaching the vane and not the rotor; the rotor's
plane fitted over its yawed disk; nothing changed in a field that is already linear; and
`furl-twin run` / `compare --wind` take it for sampled fields only."""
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
def test_ff16a_compare_with_the_true_disk_and_the_fin_at_its_point(swrt_spec):
    """docs/validation.md's FF16A row: `compare --wind log:FF16A.bts?from=25`, furl 1.08°, yaw 1.16°
    (the fixed disk's plane with the fin at its point: 1.43°, 1.64°; the plane alone: 2.94°, 2.45°)."""
    from furl_twin.analysis.compare import compare
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.wind.spec import parse_wind_spec

    d = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
    m = MeasuredTrace.from_bag(d / "SWRT_FF16A.mcap")
    s = compare(m, swrt_spec, wind=parse_wind_spec(f"log:{d / 'FF16A.bts'}?from=25")).summary
    assert s["furl"]["rmse_deg"] < 1.2 and s["yaw"]["rmse_deg"] < 1.3


def _rough_grid(seed: int = 11) -> GridField:
    """A field with eddies smaller than the rotor, changing in time: no plane fits it, so a fit over
    the yawed, Taylor-shifted disk differs from one over the fixed disk about the hub point."""
    rng = np.random.default_rng(seed)
    vel = rng.normal(0.0, 1.0, (40, 21, 21, 3)) + [11.0, 0.5, 0.0]
    return GridField(vel, y0=-5.0, dy=0.5, z0=13.0, dz=0.5, dt=0.05, u_mean=11.0, z_ref=18.0, periodic=True,
                     label="rough")


def _lateral_shear_grid(c: float = 0.4) -> GridField:
    """A steady wind u = 11 + c y'² (lateral shear changing sign at the hub), finely gridded."""
    y = np.linspace(-6.0, 6.0, 241)
    vel = np.zeros((2, y.size, 9, 3))
    vel[..., 0] = (11.0 + c * y ** 2)[None, :, None]
    return GridField(vel, y0=-6.0, dy=0.05, z0=14.0, dz=1.0, dt=1.0, u_mean=11.0, z_ref=18.0, periodic=True,
                     label="lateral shear")


def test_disk_fit_is_over_the_yawed_disk(paper_spec):
    """In u = 11 + c y'² the fitted value at the rotor centre is the average over the yawed disk,
    11 + c (y_c² + R² (1 − â_y²) / 4) (the disk's lateral extent shrinks as the axis turns), not the
    fixed disk's 11 + c R² / 4: the fit is made from the twin's yaw."""
    c, yaw = 0.4, math.radians(50.0)
    field, tw = _lateral_shear_grid(c), Twin(paper_spec)
    tw.set_state(yaw=yaw, furl=0.3, rotor_speed=40.0)
    R, hub = float(tw.values[0]["R"]), np.array([0.0, 0.0, float(tw.values[0]["hub_height"])])
    dc, aw, _ = fin_wind.fin_offsets(tw, [geometry.from_values(tw.values[0])])
    t = np.array([0.3])
    fixed = field.linear_field(t, tuple(hub), R)[:, None, :]
    unit, pinv = fin_wind.unit_disk(field)
    pts, e1, e2 = fin_wind.disk_points_at(unit, hub, dc, aw, np.array([R]))
    vel = field.velocity_at(t, pts.reshape(-1, 3)).reshape(t.size, *pts.shape)
    fit = fin_wind.disk_fit(fixed, vel, pinv, dc, aw, np.array([R]), e1, e2)[0, 0]
    expect = 11.0 + c * (dc[0, 1] ** 2 + R ** 2 * (1.0 - aw[0, 1] ** 2) / 4.0)  # ê₁_y² + ê₂_y² = 1 − â_y²
    at_centre = lambda w: w[:3] + _jac(w) @ dc[0]  # noqa: E731
    assert at_centre(fit)[0] == pytest.approx(expect, abs=2e-3)
    assert abs(at_centre(fixed[0, 0])[0] - expect) > 0.05  # the fixed disk's fit is another
    e1 = np.cross(aw[0], [0.0, 0.0, 1.0]) / np.hypot(aw[0, 0], aw[0, 1])  # ∂u/∂s₁ = 2 c y_c (∂y'/∂s₁) on the yawed disk
    assert (_jac(fit) @ e1)[0] == pytest.approx(2.0 * c * dc[0, 1] * e1[1], abs=2e-3)


def test_advance_fits_the_true_disk_each_update(paper_spec):
    """fin_wind.advance, its disk and fin point every step, is scripts/ffield_residual.py's
    closed-loop "disk+fin" wind (its own disk points, fit and disk_fit_wind) step by step; the
    fixed disk (`disk=False`) is another run."""
    import importlib.util

    sp = importlib.util.spec_from_file_location("ffield_residual", REPO / "scripts" / "ffield_residual.py")
    fr = importlib.util.module_from_spec(sp)
    sp.loader.exec_module(fr)
    field, dt = _rough_grid(), 0.01
    t = 0.4 + np.arange(40) * dt
    runs = {k: Twin(paper_spec) for k in ("product", "script", "fixed")}
    for tw in runs.values():
        tw.set_state(yaw=0.6, furl=0.2, yaw_rate=0.3, rotor_speed=40.0)
    v = runs["script"].values[0]
    R, hub = float(v["R"]), np.array([0.0, 0.0, float(v["hub_height"])])
    g = geometry.from_values(v)
    lin = field.linear_field(t, tuple(hub), R)
    out = fin_wind.advance(runs["product"], field, t, dt, lin, update_s=dt)
    fixed = fin_wind.advance(runs["fixed"], field, t, dt, lin, update_s=dt, disk=False)
    d = field.disk_points(R)
    pinv = np.linalg.pinv(np.column_stack([np.ones(len(d)), d]))
    rows = []
    for n, tn in enumerate(t):
        tw = runs["script"]
        th, psi = tw.x[0, 0], tw.x[0, 1]
        centre, aw, e1, e2, _ = fr.frames(g, th, hub[2])
        pts = centre + d[:, :1] * e1 + d[:, 1:] * e2
        w = fr.disk_fit_wind(lin[n], pinv @ field.velocity_at(np.array([tn]), pts[None])[0], centre - hub, aw, e1, e2)
        df = geometry.field_offsets(g, th, psi)[2]
        w = fin_wind.with_fin_value(w, field.velocity_at(np.array([tn]), (hub + df)[None, None])[0, 0], df, centre - hub, aw)
        rows.append(tw.advance(w[None], dt).data)
    np.testing.assert_allclose(out.data, np.concatenate(rows), rtol=1e-9, atol=1e-9)
    assert np.abs(out.data[-1, 0, :2] - fixed.data[-1, 0, :2]).max() > 1e-5


def test_a_disk_or_fin_off_the_grid_is_one_line_naming_it(paper_spec):
    from furl_twin.errors import WindError

    vel = np.full((3, 4, 4, 3), [11.0, 0.0, 0.0])  # 0.6 m wide: the yawed disk spans 2 R cos(1.2) = 0.8 m
    field = GridField(vel, y0=-0.3, dy=0.2, z0=16.5, dz=1.0, dt=1.0, u_mean=11.0, z_ref=18.0, periodic=True,
                      label="narrow")
    tw = Twin(paper_spec)
    tw.set_state(yaw=1.2, rotor_speed=40.0)
    with pytest.raises(WindError, match="narrow: the rotor disk at .* is beside the grid"):
        fin_wind.advance(tw, field, np.arange(5) * 0.01, 0.01, np.tile([11.0] + [0.0] * 11, (5, 1)))
    # blowing towards +y the box's lateral is −x: the disk (x ≈ −0.2 m) inside its ±0.5 m, the fin (x ≈ +1.5 m) not
    across = GridField(np.full((3, 5, 9, 3), [11.0, 0.0, 0.0]), y0=-0.5, dy=0.25, z0=14.0, dz=1.0, dt=1.0, u_mean=11.0,
                       z_ref=18.0, periodic=True, heading_rad=math.pi / 2, label="across")
    tw.set_state(yaw=0.0)
    with pytest.raises(WindError, match="across: the tail fin at .* is beside the grid"):
        fin_wind.advance(tw, across, np.arange(5) * 0.01, 0.01, np.tile([11.0] + [0.0] * 11, (5, 1)))


def test_a_batch_fits_each_turbines_own_disk(paper_spec):
    """Two turbines at different yaws in one batch each get the fit over their own disk, as alone."""
    field, dt = _rough_grid(3), 0.01
    t = 0.2 + np.arange(20) * dt
    batch = Twin(paper_spec, 2)
    for j, yaw in enumerate((-0.5, 0.7)):
        batch.set_state(yaw=yaw, rotor_speed=40.0, index=j)
    out = fin_wind.advance(batch, field, t, dt)
    for j, yaw in enumerate((-0.5, 0.7)):
        one = Twin(paper_spec)
        one.set_state(yaw=yaw, rotor_speed=40.0)
        np.testing.assert_allclose(out.data[:, j], fin_wind.advance(one, field, t, dt).data[:, 0], rtol=1e-12, atol=1e-12)
    assert np.abs(out.data[-1, 0, :2] - out.data[-1, 1, :2]).max() > 1e-3


def test_a_batch_of_fields_runs_each_turbine_in_its_own(paper_spec):
    """One field per turbine (`wind` a list or a FieldStack, `fields` (times, n, 12)): each turbine
    as it runs alone in its field, the disk's fit and the fin's point both its own (and with the
    fixed disk)."""
    from furl_twin.errors import ModelError
    from furl_twin.wind.grid import FieldStack

    fields, dt = [_rough_grid(s) for s in (3, 4, 5)], 0.01
    t = 0.2 + np.arange(20) * dt
    hub, R = (0.0, 0.0, float(paper_spec.values["hub_height"])), float(paper_spec.values["R"])
    for disk in (True, False):
        batch = Twin(paper_spec, 3)
        for j, yaw in enumerate((-0.5, 0.1, 0.7)):
            batch.set_state(yaw=yaw, furl=0.1 * j, rotor_speed=40.0, index=j)
        lin = np.stack([f.linear_field(t, hub, R) for f in fields], axis=1)
        out = fin_wind.advance(batch, fields, t, dt, lin, disk=disk)
        for j, yaw in enumerate((-0.5, 0.1, 0.7)):
            one = Twin(paper_spec)
            one.set_state(yaw=yaw, furl=0.1 * j, rotor_speed=40.0)
            alone = fin_wind.advance(one, fields[j], t, dt, disk=disk)
            np.testing.assert_allclose(out.data[:, j], alone.data[:, 0], rtol=1e-12, atol=1e-12)
        assert np.abs(out.data[-1, 0, :2] - out.data[-1, 2, :2]).max() > 1e-3
        stack = FieldStack(fields[0], 3)
        for j, f in enumerate(fields):
            stack.put(j, f)
        again = Twin(paper_spec, 3)
        for j, yaw in enumerate((-0.5, 0.1, 0.7)):
            again.set_state(yaw=yaw, furl=0.1 * j, rotor_speed=40.0, index=j)
        np.testing.assert_array_equal(fin_wind.advance(again, stack, t, dt, lin, disk=disk).data, out.data)
    with pytest.raises(ModelError, match="2 wind sources for a batch of 3 turbines"):
        fin_wind.advance(Twin(paper_spec, 3), fields[:2], t, dt)


def test_a_stack_of_fields_samples_each_member_in_its_own():
    """wind.grid.FieldStack: each member's points in its own field as its GridField gives them (the
    same arithmetic: bit for bit), in one call; a field on another grid is refused."""
    from furl_twin.errors import WindError
    from furl_twin.wind.grid import FieldStack

    fields = [_rough_grid(s) for s in (3, 4, 5)]
    stack = FieldStack(fields[0], 3)
    for j, f in enumerate(fields):
        stack.put(j, f)
    rng = np.random.default_rng(2)
    t = np.array([0.13, 0.71])
    pts = rng.uniform([-3.0, -3.0, 15.0], [3.0, 3.0, 21.0], (2, 3, 7, 3))
    got = stack.velocity_each(t, pts)
    for j, f in enumerate(fields):
        np.testing.assert_array_equal(got[:, j], f.velocity_at(t, pts[:, j]))
    with pytest.raises(WindError, match="rough: the tail fin at .* is beside the grid"):
        stack.velocity_each(t, pts + [0.0, 9.0, 0.0], what="the tail fin")
    with pytest.raises(WindError, match="not on the grid of rough"):
        stack.put(0, _linear_grid(0.2))
