"""Advance a twin through a wind that is sampled in space, the tail fin's wind taken at its own point.

The kernel reads a 12-channel linear field about the hub point (WindSource.linear_field): the rotor
at its centre with the in-plane gradient of its normal wind, the fin at its own point on the same
plane. For an analytic field that plane is the field; for a sampled one (a TurbSim `.bts`, a
generated full field: `WindSource.sampled`) the plane is a fit over the rotor disk, and its
extrapolation to the fin misses the eddies there (docs/validation.md, FF16A). Here, every UPDATE_S
(whole output intervals), the fin's point is taken from the twin's yaw and furl
(`model.geometry.field_offsets`), the field is sampled there at each interval's time, and the
linear field is changed by a gradient along the rotor axis â so that it gives that value at the fin
(`with_fin_value`): the rotor drops gradients along â and reads the same value at its centre, so
its loads do not change. OpenFAST gives AeroDyn's tail fin the inflow at its reference point so.
A fin that leaves the field's grid is the field's one-line WindError naming "the tail fin".
"""
from __future__ import annotations

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.model import geometry
from furl_twin.sim.twin import Outputs, Twin

#: Seconds between the fin's point taken from the state (the field there is sampled every output
#: interval): FF16A's furl RMSE is 1.42° updating every 0.01 s, 1.43° every 0.05 s at a quarter of
#: the cost, 1.45° every 0.1 s (docs/validation.md, FF16A).
UPDATE_S = 0.05


def sampled(wind) -> bool:
    """True for a source whose field is sampled values in space (the fin needs it at its own point)."""
    return bool(getattr(wind, "spatial", False) and getattr(wind, "sampled", False))


def update_intervals(interval: float, update_s: float = UPDATE_S) -> int:
    """Output intervals of `interval` s between fin-point updates of about `update_s` s (at least one)."""
    return max(1, int(round(update_s / interval)))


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


def advance(twin: Twin, wind, times: np.ndarray, interval: float, fields: np.ndarray | None = None,
            update_s: float | None = None) -> Outputs:
    """Integrate len(times) intervals of `interval` s, interval i holding the field sampled at
    times[i] (its linear fields about the hub point, (len(times), 12): `fields`, else computed), with
    the fin's value the field's own at the fin's point, taken from the state every
    `update_intervals(interval, update_s)` intervals (default UPDATE_S; len(times) >= 1). Returns Twin.advance's outputs for them all."""
    times = np.asarray(times, dtype=float)
    v = twin.values[0]
    hub = np.array([0.0, 0.0, float(v["hub_height"])])
    if fields is None:
        fields = wind.linear_field(times, tuple(hub), float(v["R"]))
    fields = np.asarray(fields, dtype=float).reshape(times.size, 12)
    geoms = [geometry.from_values(vj) for vj in twin.values]
    every = update_intervals(interval, UPDATE_S if update_s is None else update_s)
    parts = []
    for i in range(0, times.size, every):
        tb, fb = times[i:i + every], fields[i:i + every]
        dc, aw, df = fin_offsets(twin, geoms)
        target = wind.velocity_at(tb, np.broadcast_to(hub + df, (tb.size,) + df.shape), what="the tail fin")
        w = with_fin_value(np.broadcast_to(fb[:, None, :], (tb.size, twin.n, 12)), target, df, dc, aw)
        parts.append(twin.advance(w, interval))
    return Outputs(t=np.concatenate([p.t for p in parts]), data=np.concatenate([p.data for p in parts]),
                   wind=np.concatenate([p.wind for p in parts]), wind_z=np.concatenate([p.wind_z for p in parts]))
