"""`compare --ensemble`: each member in its own constrained field through the sampled-field path
(sim/fin_wind.py: the rotor's plane over its true disk, the tail fin at its own point), the grid
widened to reach both at every yaw and furl."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.analysis import ensemble as E
from furl_twin.analysis.trace import MeasuredTrace
from furl_twin.cli.main import main
from furl_twin.errors import WindError
from furl_twin.model import geometry
from furl_twin.sim import fin_wind
from furl_twin.wind.constrained import ConstrainedGenerator
from furl_twin.wind.grid import GridField
from furl_twin.wind.turbulent import Turbulent
from paths import PAPER_CONFIG


@pytest.fixture(scope="module")
def paper_bag(tmp_path_factory):
    """The paper turbine's own 60 s run in point turbulence, through furl-twin run."""
    bag = tmp_path_factory.mktemp("ensf") / "turb.mcap"
    assert main(["run", "--config", str(PAPER_CONFIG), "--wind", "turbulent:11,0.18,3", "--duration", "60", "--rate", "20",
                 "--out", str(bag)]) == 0
    return MeasuredTrace.from_bag(bag)


def _generator(spec, reach: bool, heading: float):
    t = np.arange(0.0, 40.0, 0.05)
    vel = Turbulent(11.0, 0.15, 3, 250.0).velocity3(t)
    c, s = math.cos(heading), math.sin(heading)
    vel = vel @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return ConstrainedGenerator(vel, 0.05, hub_height_m=float(spec.values["hub_height"]), radius_m=float(spec.values["R"]),
                                points=E.FIELD_POINTS, seed=1, reach_m=E.field_reach(spec) if reach else None)


@pytest.mark.parametrize("name", ["paper_spec", "swrt_spec"])
def test_the_members_grid_reaches_the_true_disk_and_the_fin_at_every_yaw_and_furl(name, request):
    """Every yaw all round, the furl from below its lower stop to beyond its upper one, winds of two
    headings: the yawed disk's points and the fin's point are on the generated grid, which keeps the
    hub on a node and the disk's spacing; the disk's square alone (2 R) does not hold them."""
    spec = request.getfixturevalue(name)
    v, R = spec.values, float(spec.values["R"])
    g, hub = geometry.from_values(v), np.array([0.0, 0.0, float(v["hub_height"])])
    unit = GridField.disk_points(1.0)
    furls = np.radians(np.linspace(float(v["furl_lower_deg"]) - 10.0, float(v["furl_upper_deg"]) + 10.0, 12))
    rows = [geometry.field_offsets(g, yaw, psi) for yaw in np.linspace(-math.pi, math.pi, 73) for psi in furls]
    dc, aw, df = (np.array([r[i] for r in rows]) for i in range(3))
    pts = fin_wind.disk_points_at(unit, hub, dc, aw, np.full(len(rows), R))[0]
    every = np.concatenate([pts.reshape(-1, 3), hub + df])
    for heading in (0.3, 2.2):
        f = _generator(spec, True, heading).field(0)
        assert f.velocity_at(np.array([1.0]), every).shape == (1, every.shape[0], 3)
        cell = 2.0 * R / (E.FIELD_POINTS - 1)
        assert (f.dy, f.dz) == pytest.approx((cell, cell)) and (f.ny, f.nz) == E.field_grid(spec)
        assert f.y0 + (f.ny // 2) * f.dy == pytest.approx(0.0, abs=1e-12)
        assert f.z0 + (f.nz // 2) * f.dz == pytest.approx(hub[2], abs=1e-12)
        with pytest.raises(WindError, match="beside the grid"):
            _generator(spec, False, heading).field(0).velocity_at(np.array([1.0]), pts.reshape(-1, 3))


def test_a_grid_reaching_the_ground_is_one_line(paper_spec):
    t = np.arange(0.0, 40.0, 0.05)
    with pytest.raises(WindError, match=r"the grid.s reach 30.00 m below the hub reaches the ground \(hub height 18.00 m\)"):
        ConstrainedGenerator(Turbulent(11.0, 0.15, 3, 250.0).velocity3(t), 0.05, hub_height_m=18.0, radius_m=1.1,
                             reach_m=(1.0, 30.0))


def _recording(monkeypatch):
    plans = []
    run = E._run_members
    monkeypatch.setattr(E, "_run_members", lambda p, g: (plans.append(p), run(p, g))[1])
    return plans, run


def test_a_batch_of_members_runs_each_as_alone(paper_bag, paper_spec, monkeypatch):
    """The members' batch (one field each, sampled together) gives each member's trace as it runs
    alone in its own field."""
    plans, run = _recording(monkeypatch)
    E.ensemble(paper_bag, paper_spec, 3)
    batch = run(plans[0], [0, 1, 2])
    for j in range(3):
        one = run(plans[0], [j])
        for q in batch:
            np.testing.assert_allclose(batch[q][j], one[q][0], rtol=1e-12, atol=1e-12)
    assert np.ptp(batch["furl"][:, -1]) > 1e-4  # the members differ


def _unseen_by_the_fixed_disk(f: GridField, centre, radius: float, at: np.ndarray, gust: float) -> GridField:
    """f with a lateral gust about the box point `at` (y', z) that the plane fitted over the fixed
    disk does not see: the bump less its part in the fit's row space (the fit is linear in the nodes)."""
    nodes = f.ny * f.nz
    basis = GridField(np.tile(np.eye(nodes).reshape(nodes, f.ny, f.nz, 1), (1, 1, 1, 3)), y0=f.y0, dy=f.dy, z0=f.z0,
                      dz=f.dz, dt=1.0, u_mean=f.u_mean, z_ref=f.z_ref, periodic=True)
    fit = basis.linear_field(np.arange(nodes, dtype=float), centre, radius)  # row n: node n's unit u in the fit
    C = np.column_stack([fit[:, 0], fit[:, 6], fit[:, 9]]).T  # value, ∂/∂y, ∂/∂z of the node values
    y = f.y0 + f.dy * np.arange(f.ny)
    z = f.z0 + f.dz * np.arange(f.nz)
    bump = np.exp(-((y[:, None] - at[0]) ** 2 + (z[None, :] - at[1]) ** 2) / (2 * 0.3 ** 2)).ravel()
    bump -= np.linalg.pinv(C) @ (C @ bump)
    vel = f._vel[:-1].copy()
    vel[..., 1] += gust * bump.reshape(f.ny, f.nz)[None]
    return GridField(vel, y0=f.y0, dy=f.dy, z0=f.z0, dz=f.dz, dt=f.dt, u_mean=f.u_mean, z_ref=f.z_ref, periodic=True,
                     heading_rad=f.heading_rad, label=f.label)


def test_the_members_feel_a_gust_at_the_fin_that_the_fixed_plane_does_not_see(paper_bag, paper_spec, monkeypatch):
    """A lateral gust about the fin's point, cut so that the plane over the fixed disk is unchanged
    (the members' held linear fields to 1e-9: the old fixed-plane path would run them unchanged),
    moves the members' furl: the fin reads its own point."""
    plans, run = _recording(monkeypatch)
    E.ensemble(paper_bag, paper_spec, 2)
    p = plans[0]
    v = paper_spec.values
    hub, R = (0.0, 0.0, float(v["hub_height"])), float(v["R"])
    s = p.segments[0]
    df = geometry.field_offsets(geometry.from_values(v), s.yaw0, s.furl0)[2]
    plain = E._generator(p)

    class Gusty:
        def fields(self, members):
            out = []
            for f in plain.fields(members):
                xb, yb, z = f._box(np.asarray(hub) + df)
                out.append(_unseen_by_the_fixed_disk(f, hub, R, np.array([yb, z]), 6.0))
                t = s.grid[1:] - p.t0
                np.testing.assert_allclose(out[-1].linear_field(t, hub, R), f.linear_field(t, hub, R), atol=1e-9)
            return out

    base = run(p, [0, 1])
    monkeypatch.setattr(E, "_generator", lambda plan: Gusty())
    gusty = run(p, [0, 1])
    assert np.abs(np.degrees(gusty["furl"] - base["furl"])).max() > 0.5
