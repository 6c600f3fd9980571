"""A full wind field on a y-z grid marching in time (TurbSim `.bts`, or generated), sampled as
InflowWind's grid field (OpenFAST FlowField.f90, GridField_GetInterp) samples it.

The box: velocity frames (u, v, w) at grid nodes y_j = y0 + j dy (lateral, +y to the left looking
downwind), z_k = z0 + k dz (height above the ground), every dt. The box blows along its own +x,
which is the world direction `heading` (0: towards +x/east, meteorological 270°, InflowWind's
PropagationDir = 0); velocities and points are turned between the box and the world about z.

Sampling a world point p at time t:
- Taylor's frozen turbulence: the box is carried at the mean speed U (the file's hub speed), so a
  point x' along the box sees the frame of time T = t + (x0 − x')/U; x0 = 0 for a periodic box
  (TurbSim ID 8 and generated fields: the hub at x' = 0 sees frame t) and half the grid width for
  a non-periodic one (ID 7: the field starts half a grid ahead of the tower, as InflowWind).
  A periodic box wraps T with its period N dt; a non-periodic box holds its first and last frame
  outside [0, (N − 1) dt] (InflowWind stops there; the twin holds the ends as every log does).
- bilinear in y' and z between the four nodes around the point, linear in T between frames.
  Points within GRID_TOL cells of an edge are on it.
- below the grid: at or below the ground (z <= 0) the wind is zero; between the ground and the grid
  bottom the box's tower points (if it has them, at y' = 0) are interpolated in z alone, down to
  zero at the ground, as InflowWind does; without tower points a point below the grid is an error.
  Above the grid, or beside it in y', is an error naming the point (`what=`): the rotor or the fin
  has left the box.

`linear_field(t, centre, radius)`: the field over the rotor disk as a linear field. The disk lies in
the box's cross-wind plane x' = x'_c (where the field is given; the along-wind direction is time):
N_RINGS rings of N_RING_POINTS points at radii R sqrt((i + ½)/N_RINGS), so every point stands for
the same area of the disk, and the plane u = a + b_y (y' − y'_c) + b_z (z − z_c) is fitted to them by
least squares with equal weights: the area-weighted fit, because a rotor's elements load the disk
by area (dA = r dr dψ). a is the disk-average wind, b_y and b_z the across-disk gradients. The
along-wind gradient is Taylor's: ∂/∂x' = −(1/U) ∂/∂t of the fitted average. The fit is linear in
the grid values, so it is made once per frame for a disk and interpolated in time.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import FIELD_CHANNELS, MAX_WIND_MPS, WindSource, check_number

#: A point within this fraction of a cell outside the grid is on its edge (InflowWind's GridTol is 1e-3 m).
GRID_TOL = 1e-3
#: Disk sampling of `linear_field`: rings and points per ring (equal area per point).
N_RINGS, N_RING_POINTS = 5, 12


def disk_points(radius: float) -> np.ndarray:
    """(N_RINGS * N_RING_POINTS, 2) offsets (lateral, vertical) of equal-area points on a disk of `radius`."""
    r = radius * np.sqrt((np.arange(N_RINGS) + 0.5) / N_RINGS)
    psi = 2.0 * np.pi * np.arange(N_RING_POINTS) / N_RING_POINTS
    psi = psi[None, :] + (np.pi / N_RING_POINTS) * (np.arange(N_RINGS) % 2)[:, None]
    return np.column_stack([(r[:, None] * np.cos(psi)).ravel(), (r[:, None] * np.sin(psi)).ravel()])


class GridField(WindSource):
    """A wind field on a y-z grid in time (see the module doc).

    vel: (nt, ny, nz, 3) float (u, v, w in the box frame, m/s); tower: (nt, n_tower, 3) or None, the
    points at y' = 0 and z = z0 − i dz (i = 0, 1, ...) as TurbSim writes them.
    u_mean: the speed that carries the box (Taylor), m/s; z_ref: the height of the hub point whose
    wind `velocity`/`velocity3` give (the file's reference height); periodic: wrap in time.
    """

    spatial = True
    sampled = True
    #: the equal-area disk points of the fit (`linear_field`), for a caller that fits a disk of its own
    disk_points = staticmethod(disk_points)

    def __init__(self, vel, *, y0: float, dy: float, z0: float, dz: float, dt: float, u_mean: float,
                 z_ref: float, periodic: bool, tower=None, heading_rad: float = 0.0, label: str = "field",
                 variant_offset_s: float = 0.0):
        super().__init__(variant_offset_s=variant_offset_s)
        vel = np.ascontiguousarray(vel, dtype=np.float64)
        if vel.ndim != 4 or vel.shape[3] != 3 or vel.shape[0] < 2 or vel.shape[1] < 2 or vel.shape[2] < 2:
            raise WindError(f"{label}: a field needs (frames >= 2, ny >= 2, nz >= 2, 3) values, got {vel.shape}")
        if not np.all(np.isfinite(vel)):
            raise WindError(f"{label}: the field has a non-finite value")
        self.label = label
        self.nt, self.ny, self.nz = vel.shape[:3]
        self.dy = check_number(f"{label}: dy", dy, lo=0.0, lo_open=True, unit="m")
        self.dz = check_number(f"{label}: dz", dz, lo=0.0, lo_open=True, unit="m")
        self.dt = check_number(f"{label}: dt", dt, lo=0.0, lo_open=True, unit="s")
        self.y0 = check_number(f"{label}: y0", y0, unit="m")
        self.z0 = check_number(f"{label}: grid bottom", z0, lo=0.0, lo_open=True, unit="m")
        self.u_mean = check_number(f"{label}: mean speed", u_mean, lo=0.0, hi=MAX_WIND_MPS, lo_open=True, unit="m/s")
        self.z_ref = check_number(f"{label}: reference height", z_ref, lo=0.0, lo_open=True, unit="m")
        self.periodic = bool(periodic)
        self.heading_rad = float(heading_rad)
        self._c, self._s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        self.y_max = self.y0 + (self.ny - 1) * self.dy
        self.z_max = self.z0 + (self.nz - 1) * self.dz
        self.x0 = 0.0 if self.periodic else 0.5 * (self.y_max - self.y0)
        # a periodic box gets frame 0 again at its end, so frame i + 1 always exists
        self._vel = np.concatenate([vel, vel[:1]]) if self.periodic else vel
        self.period_s = self.nt * self.dt if self.periodic else None
        self.last_s = (self.nt - 1) * self.dt
        if tower is not None:
            tower = np.ascontiguousarray(tower, dtype=np.float64)
            if tower.shape[1] == 0:
                tower = None
            elif self.periodic:
                tower = np.concatenate([tower, tower[:1]])
        self._tower = tower
        self.duration = None if self.periodic else max(self.last_s - self.x0 / self.u_mean, self.dt)
        self._fits: dict[tuple, np.ndarray] = {}

    # -- frames and time ------------------------------------------------------------------------
    def _frame(self, tt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Frame index i (frame i + 1 exists) and weight w in [0, 1] of box times tt."""
        if self.periodic:
            f = np.mod(tt / self.dt, self.nt)
            i = np.minimum(f.astype(np.intp), self.nt - 1)
        else:
            f = np.clip(tt / self.dt, 0.0, self.nt - 1)
            i = np.minimum(f.astype(np.intp), self.nt - 2)
        return i, f - i

    def _box(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        return self._c * x + self._s * y, -self._s * x + self._c * y, z

    def _to_world(self, vb: np.ndarray) -> np.ndarray:
        out = np.empty_like(vb)
        out[..., 0] = self._c * vb[..., 0] - self._s * vb[..., 1]
        out[..., 1] = self._s * vb[..., 0] + self._c * vb[..., 1]
        out[..., 2] = vb[..., 2]
        return out

    def _outside(self, what: str, t, x, y, z, why: str) -> WindError:
        return WindError(f"{self.label}: {what} at ({x:.3g}, {y:.3g}, {z:.4g}) m, t = {t:.4g} s, is {why} "
                         f"(the grid spans y' in [{self.y0:.4g}, {self.y_max:.4g}] m, z in [{self.z0:.4g}, "
                         f"{self.z_max:.4g}] m)")

    # -- sampling ------------------------------------------------------------------------------
    def velocity_at(self, t, points, *, what: str | list[str] = "a point") -> np.ndarray:
        """World ENU wind (m/s) at times t (m,) and world points (m, k, 3) or (k, 3): (m, k, 3).
        `what` names the points in the error raised when one leaves the grid (e.g. "the tail fin"),
        or is a sequence of k names, one per point (points of several parts sampled at once)."""
        ta, pts, at = self._locate(t, points, what)
        v = self._vel
        vb = self._blend(lambda i, j, k: v[i, j, k], *at)
        below, i, w, z = at[-1], at[0], at[1], pts[..., 2]
        if np.any(below):
            vb[below] = self._below(i[below], w[below], z[below])
        return self._to_world(vb)

    def _locate(self, t, points, what):
        """Times, points (m, k, 3) and where they fall: frame i and weight w, cell j, k and weights wy,
        wz, and the points below the grid; a point off the grid is the one-line error naming `what`."""
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64)) + self.time_offset_s
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim == 2:
            pts = np.broadcast_to(pts, (ta.size,) + pts.shape)
        xb, yb, z = self._box(pts)
        tt = ta.reshape((-1,) + (1,) * (pts.ndim - 2)) + (self.x0 - xb) / self.u_mean
        gy = (yb - self.y0) / self.dy
        gz = (z - self.z0) / self.dz
        tol = GRID_TOL / min(self.dy, self.dz)
        bad_y = (gy < -tol) | (gy > self.ny - 1 + tol)
        above = gz > self.nz - 1 + tol
        below = gz < -tol
        ground = z <= 0.0
        tower = below & ~ground
        if self._tower is None:
            bad = (bad_y & ~below) | above | tower
        else:
            bad = (bad_y & ~below) | above
        if np.any(bad):
            at = tuple(int(v[0]) for v in np.nonzero(bad))
            why = "above the grid" if above[at] else "beside the grid" if bad_y[at] else \
                "below the grid (the field has no tower points)"
            raise self._outside(what if isinstance(what, str) else what[at[-1]], ta[at[0]] - self.time_offset_s,
                                *pts[at], why)
        i, w = self._frame(tt)
        j = np.clip(gy.astype(np.intp), 0, self.ny - 2)
        k = np.clip(np.floor(gz).astype(np.intp), 0, self.nz - 2)
        wy = np.clip(gy - j, 0.0, 1.0)[..., None]
        wz = np.clip(gz - k, 0.0, 1.0)[..., None]
        return ta, pts, (i, w, j, k, wy, wz, below)

    @staticmethod
    def _blend(v, i, w, j, k, wy, wz, below) -> np.ndarray:
        """Box wind bilinear in y', z and linear in time between the nodes v(i, j, k) (`_locate`)."""
        wt = w[..., None]
        lo = ((1 - wy) * ((1 - wz) * v(i, j, k) + wz * v(i, j, k + 1))
              + wy * ((1 - wz) * v(i, j + 1, k) + wz * v(i, j + 1, k + 1)))
        hi = ((1 - wy) * ((1 - wz) * v(i + 1, j, k) + wz * v(i + 1, j, k + 1))
              + wy * ((1 - wz) * v(i + 1, j + 1, k) + wz * v(i + 1, j + 1, k + 1)))
        return lo + wt * (hi - lo)

    def _below(self, i, w, z) -> np.ndarray:
        """Box wind of points below the grid bottom: the tower points in z (zero at the ground)."""
        out = np.zeros(z.shape + (3,))
        above_ground = z > 0.0
        if self._tower is None or not np.any(above_ground):
            return out
        tw = self._tower
        n_t = tw.shape[1]
        # tower point m at z0 - (m + 1) dz ... TurbSim's first tower point is the grid bottom's
        heights = self.z0 - self.dz * np.arange(n_t)
        hz = np.append(heights, 0.0)[::-1]
        ii, ww, zz = i[above_ground], w[above_ground][:, None], z[above_ground]
        col = np.concatenate([tw[ii], np.zeros((ii.size, 1, 3))], axis=1)[:, ::-1]
        col1 = np.concatenate([tw[ii + 1], np.zeros((ii.size, 1, 3))], axis=1)[:, ::-1]
        vals = col + ww[:, :, None] * (col1 - col)
        m = np.clip(np.searchsorted(hz, zz) - 1, 0, hz.size - 2)
        f = ((zz - hz[m]) / (hz[m + 1] - hz[m]))[:, None]
        rows = np.arange(ii.size)
        out[above_ground] = vals[rows, m] + f * (vals[rows, m + 1] - vals[rows, m])
        return out

    def _velocity3(self, t):
        """The hub point (0, 0, z_ref): `velocity_at` there (time already shifted by the caller)."""
        shape = np.shape(t)
        ta = np.ravel(t) - self.time_offset_s
        hub = np.array([[0.0, 0.0, self.z_ref]])
        return self.velocity_at(ta, hub, what="the hub point")[:, 0].reshape(shape + (3,))

    def _velocity(self, t):
        return self._velocity3(t)[..., :2]

    def _fit(self, yc: float, zc: float, radius: float) -> np.ndarray:
        """Per-frame least-squares plane over the disk: (frames, 3 [a, b_y, b_z], 3 components)."""
        key = (round(yc, 9), round(zc, 9), round(radius, 9))
        fit = self._fits.get(key)
        if fit is None:
            d = disk_points(radius)
            gy = (yc + d[:, 0] - self.y0) / self.dy
            gz = (zc + d[:, 1] - self.z0) / self.dz
            tol = GRID_TOL / min(self.dy, self.dz)
            if np.any((gy < -tol) | (gy > self.ny - 1 + tol) | (gz < -tol) | (gz > self.nz - 1 + tol)):
                raise WindError(f"{self.label}: the rotor disk (centre y' {yc:.4g} m, z {zc:.4g} m, radius {radius:.4g} m) "
                                f"leaves the grid (y' in [{self.y0:.4g}, {self.y_max:.4g}] m, z in [{self.z0:.4g}, "
                                f"{self.z_max:.4g}] m)")
            j = np.clip(gy.astype(np.intp), 0, self.ny - 2)
            k = np.clip(np.floor(gz).astype(np.intp), 0, self.nz - 2)
            wy, wz = np.clip(gy - j, 0.0, 1.0), np.clip(gz - k, 0.0, 1.0)
            node = np.zeros((d.shape[0], self.ny, self.nz))
            rows = np.arange(d.shape[0])
            for dj, dk, wgt in ((0, 0, (1 - wy) * (1 - wz)), (0, 1, (1 - wy) * wz), (1, 0, wy * (1 - wz)), (1, 1, wy * wz)):
                np.add.at(node, (rows, j + dj, k + dk), wgt)
            design = np.column_stack([np.ones(d.shape[0]), d])
            coef = np.linalg.pinv(design) @ node.reshape(d.shape[0], -1)  # (3, ny nz)
            fit = np.einsum("cn,tnk->tck", coef, self._vel.reshape(self._vel.shape[0], -1, 3))
            self._fits[key] = fit
        return fit

    def linear_field(self, t, centre=(0.0, 0.0, 0.0), radius: float = 1.0) -> np.ndarray:
        """The field over the disk of `radius` about world point `centre` as a linear field at times t (m,):
        (m, FIELD_CHANNELS) world ENU [u, v, w, ∂/∂x (3), ∂/∂y (3), ∂/∂z (3)] (module doc)."""
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64)) + self.time_offset_s
        c = np.asarray(centre, dtype=np.float64)
        xb, yb, zc = self._box(c)
        radius = check_number("radius", radius, lo=0.0, lo_open=True, unit="m")
        fit = self._fit(float(yb), float(zc), radius)
        i, w = self._frame(ta + (self.x0 - float(xb)) / self.u_mean)
        f0, f1 = fit[i], fit[i + 1]
        now = f0 + w[:, None, None] * (f1 - f0)  # (m, 3 coef, 3 comp)
        ddx = -(f1[:, 0] - f0[:, 0]) / (self.dt * self.u_mean)
        jac = np.stack([ddx, now[:, 1], now[:, 2]], axis=2)  # box: [comp, direction x', y', z]
        rot = np.array([[self._c, -self._s, 0.0], [self._s, self._c, 0.0], [0.0, 0.0, 1.0]])
        jw = rot @ jac @ rot.T
        out = np.empty((ta.size, FIELD_CHANNELS))
        out[:, :3] = now[:, 0] @ rot.T
        out[:, 3:6], out[:, 6:9], out[:, 9:12] = jw[:, :, 0], jw[:, :, 1], jw[:, :, 2]
        return out

    def _describe(self):
        kind = f"periodic every {self.period_s:.4g} s" if self.periodic else f"{self.last_s:.4g} s, ends held"
        return (f"full field {self.label} ({self.ny} x {self.nz} points over {self.y_max - self.y0:.4g} x "
                f"{self.z_max - self.z0:.4g} m from z {self.z0:.4g} m, {self.nt} frames at {self.dt:.4g} s, {kind}; "
                f"hub {self.z_ref:.4g} m, mean {self.u_mean:.4g} m/s)")


class FieldStack:
    """n fields on one grid (generated members of one box: the same nodes, times, speed and heading,
    no tower points), sampled together: `velocity_each` gives each member's points in its own field,
    as its GridField's `velocity_at` does, in one call. Filled member by member (`put`) from
    GridFields of the template's grid."""

    disk_points = staticmethod(disk_points)

    def __init__(self, template: GridField, n: int):
        if template._tower is not None:
            raise WindError(f"{template.label}: a field stack takes fields without tower points")
        self._grid = template
        self._vel = np.empty((int(n),) + template._vel.shape)
        self.n = int(n)

    def __len__(self) -> int:
        return self.n

    def put(self, j: int, field: GridField) -> None:
        """Member j's field: a GridField on the template's grid."""
        g = self._grid
        same = (field._vel.shape == g._vel.shape and field._tower is None and field.periodic == g.periodic
                and all(getattr(field, a) == getattr(g, a) for a in ("y0", "dy", "z0", "dz", "dt", "u_mean",
                                                                     "heading_rad", "time_offset_s")))
        if not same:
            raise WindError(f"{field.label}: not on the grid of {g.label}, the stack's template")
        self._vel[j] = field._vel

    def velocity_each(self, t, points, *, what: str | list[str] = "a point") -> np.ndarray:
        """World ENU wind (m/s) at times t (m,) and points (m, n, k, 3), member j's points in field j:
        (m, n, k, 3). `what` names the points (k names, or one) in the error of a point off the grid."""
        g = self._grid
        pts = np.asarray(points, dtype=np.float64)
        _, pts, at = g._locate(t, pts, what if isinstance(what, str) else list(what))
        nt, ny, nz = self._vel.shape[1:4]
        flat, base = self._vel.reshape(-1, 3), (np.arange(self.n) * nt)[None, :, None]
        vb = g._blend(lambda i, j, k: np.take(flat, ((base + i) * ny + j) * nz + k, axis=0), *at)
        vb[at[-1]] = 0.0  # below the grid is at or below the ground (no tower points): no wind
        return g._to_world(vb)
