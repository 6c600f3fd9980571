"""Advance a twin through a wind that is sampled in space: the rotor's wind fitted over its own
disk, the tail fin's taken at its own point.

The kernel reads a 12-channel linear field about the hub point (WindSource.linear_field): the rotor
at its centre with the in-plane gradient of its normal wind, the fin at its own point on the same
plane. For an analytic field that plane is the field; for a sampled one (a TurbSim `.bts`, a
generated full field: `WindSource.sampled`) the source's plane is a fit over a fixed disk about the
hub point, in the box's cross-wind plane, and its extrapolation to the fin misses the eddies there
(docs/validation.md, FF16A). Here, every UPDATE_S (whole output intervals), the twin's yaw and furl
place the rotor and the fin (`model.geometry.field_offsets`), and at each interval's time
- the rotor: the field is sampled at the source's equal-area disk points (`disk_points`) on the
  rotor's true disk (its centre, in the plane normal to its axis â: yawed, and Taylor-shifted by the
  field), and the plane fitted over them by least squares with equal weights (the area-weighted
  fit, as the source's own) gives the value at the rotor centre and the gradients across the rotor
  plane (`with_disk_fit`); along â the source's own gradient stays (Taylor's);
- the fin: the field is sampled at its point and the linear field changed by a gradient along â so
  that it gives that value at the fin (`with_fin_value`): the rotor drops gradients along â and
  reads the same value at its centre, so its loads do not change.
OpenFAST samples the field at every blade node and gives AeroDyn's tail fin the inflow at its
reference point. A disk or fin that leaves the field's grid is the field's one-line WindError naming
"the rotor disk" or "the tail fin".
"""
from __future__ import annotations

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.model import geometry
from furl_twin.sim.twin import Outputs, Twin

#: Seconds between the rotor's disk and the fin's point taken from the state (the field on them is
#: sampled every output interval): FF16A's furl RMSE is 1.06° updating every 0.01 s, 1.08° every
#: 0.05 s at about a fifth of the cost, 1.13° every 0.1 s, 1.30° every 0.2 s (docs/validation.md, FF16A).
UPDATE_S = 0.05


def sampled(wind) -> bool:
    """True for a source whose field is sampled values in space (the rotor's disk and the fin read it where they are)."""
    return bool(getattr(wind, "spatial", False) and getattr(wind, "sampled", False))


def update_intervals(interval: float, update_s: float = UPDATE_S) -> int:
    """Output intervals of `interval` s between updates of the disk and the fin's point, about `update_s` s (at least one)."""
    return max(1, int(round(update_s / interval)))


def rotor_plane(aw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors across the rotor plane of axes aw (..., 3): ê₁ = â × ẑ (horizontal), ê₂ = â × ê₁."""
    ax, ay, az = aw[..., 0], aw[..., 1], aw[..., 2]
    h = np.hypot(ax, ay)
    e1 = np.stack([ay / h, -ax / h, np.zeros_like(h)], axis=-1)
    e2 = np.stack([az * ax / h, az * ay / h, -h], axis=-1)
    return e1, e2


def with_disk_fit(w: np.ndarray, coef: np.ndarray, dc: np.ndarray, aw: np.ndarray, e1: np.ndarray,
                  e2: np.ndarray) -> np.ndarray:
    """Linear fields w (..., 12) about the hub point made to give, at the rotor centre (offset dc
    (..., 3)), the fitted value coef[..., 0, :] and across the rotor plane the fitted gradients
    coef[..., 1, :] along ê₁ and coef[..., 2, :] along ê₂ (coef (..., 3, 3)); along the axis â
    (..., 3) each keeps its own gradient."""
    w = np.asarray(w, dtype=float)
    ga = np.einsum("...ij,...j->...i", w[..., 3:].reshape(w.shape[:-1] + (3, 3)).swapaxes(-1, -2), aw)
    J = (coef[..., 1, :, None] * e1[..., None, :] + coef[..., 2, :, None] * e2[..., None, :]
         + ga[..., :, None] * aw[..., None, :])
    out = np.empty(np.broadcast_shapes(w.shape, coef.shape[:-2] + (12,)))
    out[..., :3] = coef[..., 0, :] - np.einsum("...ij,...j->...i", J, dc)
    out[..., 3:] = J.swapaxes(-1, -2).reshape(J.shape[:-2] + (9,))
    return out


def unit_disk(wind) -> tuple[np.ndarray, np.ndarray]:
    """The source's equal-area disk points on the unit disk (k, 2) (`wind.disk_points`) and the
    pseudo-inverse (3, k) that fits a plane [value, ∂/∂s₁, ∂/∂s₂] to values there."""
    unit = np.asarray(wind.disk_points(1.0), dtype=float)
    return unit, np.linalg.pinv(np.column_stack([np.ones(len(unit)), unit]))


def disk_points_at(unit: np.ndarray, hub: np.ndarray, dc: np.ndarray, aw: np.ndarray, radius: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World points (n, k, 3) of the unit disk's points `unit` (k, 2) on each rotor's true disk: centre
    hub + dc (n, 3), axis aw (n, 3), radius (n,) m; with the disks' ê₁, ê₂ (n, 3) (`rotor_plane`)."""
    e1, e2 = rotor_plane(aw)
    r = np.asarray(radius, dtype=float)[:, None, None]
    return (hub + dc)[:, None, :] + r * (unit[None, :, :1] * e1[:, None, :] + unit[None, :, 1:] * e2[:, None, :]), e1, e2


def disk_fit(w: np.ndarray, vel: np.ndarray, pinv: np.ndarray, dc: np.ndarray, aw: np.ndarray, radius: np.ndarray,
             e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """Linear fields w (m, n, 12) with each rotor's value and in-plane gradients the plane fitted to
    the field's velocities vel (m, n, k, 3) at its disk points (`disk_points_at`; `pinv` from
    `unit_disk`) (`with_disk_fit`)."""
    coef = pinv @ vel  # (m, n, 3 [value, ∂/∂s₁, ∂/∂s₂ on the unit disk], 3 components)
    coef[..., 1:, :] /= np.asarray(radius, dtype=float)[None, :, None, None]
    return with_disk_fit(w, coef, dc, aw, e1, e2)


def with_fin_value(w: np.ndarray, target: np.ndarray, df: np.ndarray, dc: np.ndarray, aw: np.ndarray) -> np.ndarray:
    """Linear fields w (..., 12) changed so that each gives `target` (..., 3) at the fin (offset df
    (..., 3) from the hub point), its value at the rotor centre (offset dc) and every gradient across
    the rotor plane (axis aw) unchanged: J += δ ⊗ â, the hub value moved by −δ (â·dc)."""
    w = np.asarray(w, dtype=float)
    J = w[..., 3:].reshape(w.shape[:-1] + (3, 3)).swapaxes(-1, -2)  # J[..., i, j] = ∂u_i/∂x_j
    lever = np.sum(aw * (df - dc), axis=-1)
    if np.any(np.abs(lever) < 1e-3):
        raise ModelError("the tail fin is within 1 mm of the rotor plane: its wind cannot be set along the rotor axis")
    delta = (target - (w[..., :3] + np.einsum("...ij,...j->...i", J, df))) / lever[..., None]
    J = J + delta[..., :, None] * aw[..., None, :]
    out = np.empty_like(w)
    out[..., :3] = w[..., :3] - delta * np.sum(aw * dc, axis=-1)[..., None]
    out[..., 3:] = J.swapaxes(-1, -2).reshape(w.shape[:-1] + (9,))
    return out


def fin_offsets(twin: Twin, geometries: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rotor centre, rotor axis, fin) world offsets from the hub point of each turbine, (n, 3) each."""
    rows = [geometry.field_offsets(g, float(x[0]), float(x[1])) for g, x in zip(geometries, twin.x)]
    return tuple(np.array([r[k] for r in rows]) for k in range(3))


def reach(values: dict, unit: np.ndarray) -> tuple[float, float]:
    """How far from the hub point `advance` samples a turbine's field (m): (across, up or down) over
    every yaw and every furl. Yaw turns the rotor's disk and the fin's point about the hub point, so
    across a wind of any heading they reach their largest horizontal distance from it (the disk's
    points `unit` (k, 2) on its true disk, the fin's point at furl angles all round); their largest
    height offset is the vertical reach. Along the wind the field is Taylor's and has no edge."""
    g = geometry.from_values(values)
    rows = [geometry.field_offsets(g, 0.0, psi) for psi in np.linspace(-np.pi, np.pi, 361)]
    dc, aw, df = (np.array([r[i] for r in rows]) for i in range(3))
    pts = disk_points_at(unit, np.zeros(3), dc, aw, np.full(len(rows), float(values["R"])))[0].reshape(-1, 3)
    every = np.concatenate([pts, df])
    return float(np.hypot(every[:, 0], every[:, 1]).max()), float(np.abs(every[:, 2]).max())


def advance(twin: Twin, wind, times: np.ndarray, interval: float, fields: np.ndarray | None = None,
            update_s: float | None = None, disk: bool = True) -> Outputs:
    """Integrate len(times) intervals of `interval` s, interval i holding the field sampled at
    times[i] (its linear fields about the hub point, (len(times), 12): `fields`, else computed), with
    the rotor's value and in-plane gradients fitted over its true disk (`disk_fit`; `disk=False`
    keeps the source's fixed disk) and the fin's value the field's own at its point, the disk and the
    point taken from the state every `update_intervals(interval, update_s)` intervals (default
    UPDATE_S; len(times) >= 1). One field per turbine (an ensemble's members): `wind` a list or
    tuple of twin.n sources, or a stack of n fields sampled together (`velocity_each`, as
    wind.grid.FieldStack; its `fields` given), `fields` then (len(times), n, 12). Returns
    Twin.advance's outputs."""
    times = np.asarray(times, dtype=float)
    v = twin.values[0]
    hub = np.array([0.0, 0.0, float(v["hub_height"])])
    n = twin.n
    stack = hasattr(wind, "velocity_each")
    each = stack or isinstance(wind, (list, tuple))
    if each and len(wind) != n:
        raise ModelError(f"{len(wind)} wind sources for a batch of {n} turbines: one per turbine")
    if fields is None and stack:
        raise ModelError("a stack of fields needs its members' linear fields about the hub point (fields=)")
    if fields is None:
        fields = (np.stack([s.linear_field(times, tuple(hub), float(vj["R"])) for s, vj in zip(wind, twin.values)], axis=1)
                  if each else wind.linear_field(times, tuple(hub), float(v["R"])))
    fields = np.asarray(fields, dtype=float).reshape((times.size, n, 12) if each else (times.size, 12))
    geoms = [geometry.from_values(vj) for vj in twin.values]
    radius = np.array([float(vj["R"]) for vj in twin.values])
    every = update_intervals(interval, UPDATE_S if update_s is None else update_s)
    unit, pinv = unit_disk(wind[0] if each and not stack else wind) if disk else (None, None)
    k = 0 if unit is None else len(unit)
    names = ["the rotor disk"] * (n * k) + ["the tail fin"] * n
    parts = []
    for i in range(0, times.size, every):
        tb, fb = times[i:i + every], fields[i:i + every]
        dc, aw, df = fin_offsets(twin, geoms)
        w = fb if each else np.broadcast_to(fb[:, None, :], (tb.size, n, 12))
        if disk:  # the disks' points and the fins' sampled at once
            pts, e1, e2 = disk_points_at(unit, hub, dc, aw, radius)
            vel = (_each_at(wind, tb, pts, hub + df) if each
                   else wind.velocity_at(tb, np.concatenate([pts.reshape(-1, 3), hub + df]), what=names))
            w = disk_fit(w, vel[:, :n * k].reshape(tb.size, n, k, 3), pinv, dc, aw, radius, e1, e2)
            target = vel[:, n * k:]
        elif each:
            target = _each_at(wind, tb, np.empty((n, 0, 3)), hub + df)
        else:
            target = wind.velocity_at(tb, np.broadcast_to(hub + df, (tb.size,) + df.shape), what="the tail fin")
        parts.append(twin.advance(with_fin_value(w, target, df, dc, aw), interval))
    return Outputs(t=np.concatenate([p.t for p in parts]), data=np.concatenate([p.data for p in parts]),
                   wind=np.concatenate([p.wind for p in parts]), wind_z=np.concatenate([p.wind_z for p in parts]))


def _each_at(winds, tb: np.ndarray, pts: np.ndarray, fins: np.ndarray) -> np.ndarray:
    """Velocities (m, n k + n, 3) of turbine j's disk points pts[j] (n, k, 3) and fin point fins[j]
    (n, 3) in its own source winds[j] (a stack's in one call), in `advance`'s order (every disk's
    points, then the fins)."""
    n, k = pts.shape[:2]
    names = ["the rotor disk"] * k + ["the tail fin"]
    if hasattr(winds, "velocity_each"):
        both = np.concatenate([pts, fins[:, None, :]], axis=1)
        got = winds.velocity_each(tb, np.broadcast_to(both, (tb.size,) + both.shape), what=names)
        return np.concatenate([got[:, :, :k].reshape(tb.size, n * k, 3), got[:, :, k]], axis=1)
    got = [s.velocity_at(tb, np.concatenate([pts[j], fins[j:j + 1]]), what=names) for j, s in enumerate(winds)]
    return np.concatenate([np.concatenate([g[:, :k] for g in got], axis=1), np.concatenate([g[:, k:] for g in got], axis=1)],
                          axis=1)
