"""OpenFAST uniform wind (InflowWind WindType 2) in space: its shear columns, as InflowWind applies them.

InflowWind (FlowField.f90, UniformField_GetVel) gives at a point (X, Y, Z) (origin at the tower base,
Z above the ground) from the columns interpolated in time (speed V, direction δ, vertical speed
V_z, horizontal linear shear H, vertical power-law exponent α_v, vertical linear shear L_v, gust
V_g, upflow angle β):

    V_1 = V [ (Z / Z_ref)^α_v + (H (Y cos δ + X sin δ) + L_v (Z − Z_ref)) / RefLength ] + V_g
    along-wind V_1' = cos β V_1 − sin β V_z,   vertical W = sin β V_1 + cos β V_z
    velocity = (V_1' cos δ, −V_1' sin δ, W)        (zero at and below the ground, Z <= 0)

so δ > 0 turns the wind from +X towards −Y and a positive H makes the wind faster towards +Y
(the left looking downwind at δ = 0). X = east, Y = north (ENU), so DIR = 270° + δ.

At the reference point (0, 0, Z_ref) the bracket is 1: that wind is the `Tabulated` hub wind the
reader has always given (its components interpolated in time, bit for bit). Elsewhere the source
adds V (s − 1) (cos β cos δ, −cos β sin δ, sin β), s the bracket, with the columns interpolated
linearly in time as InflowWind does, so the field equals InflowWind's at every sample time and its
hub point is the hub wind at all times. `linear_field` is the analytic one at the centre:
∂V_1/∂X = V H sin δ / L, ∂V_1/∂Y = V H cos δ / L, ∂V_1/∂Z = V (α_v / Z_ref)(Z / Z_ref)^(α_v − 1) + V L_v / L,
times the unit vector above.
"""
from __future__ import annotations

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import FIELD_CHANNELS, check_number
from furl_twin.wind.simple import Tabulated


class UniformShearWind(Tabulated):
    """A `Tabulated` hub wind with InflowWind's uniform-wind shear columns (module doc).

    columns: speed V (m/s), direction δ (rad, InflowWind's sign), upflow β (rad), horizontal
    shear H, power-law exponent α_v, linear vertical shear L_v, each at the table's times.
    """

    def __init__(self, t, vx, vy, vz, *, speed, direction_rad, upflow_rad, h_shear, v_shear, v_lin_shear,
                 ref_height_m: float, ref_length_m: float, label: str = "table", **kwargs):
        super().__init__(t, vx, vy, vz, label=label, **kwargs)
        self.ref_height_m = check_number(f"{label}: RefHt", ref_height_m, lo=0.0, lo_open=True, unit="m")
        self.ref_length_m = check_number(f"{label}: RefLength", ref_length_m, lo=0.0, lo_open=True, unit="m")
        cols = [np.array(c, dtype=np.float64).ravel() for c in
                (speed, direction_rad, upflow_rad, h_shear, v_shear, v_lin_shear)]
        if any(c.size != self.t.size for c in cols):
            raise WindError(f"{label}: every column must have one value per time")
        self._cols = np.stack(cols)
        self.spatial = bool(np.any(self._cols[3:] != 0.0))

    def _at(self, t: np.ndarray) -> np.ndarray:
        """The six columns interpolated at (already shifted) times t: (6, m)."""
        tt = self._table_time(t)
        return np.stack([np.interp(tt, self.t, c) for c in self._cols])

    def _unit(self, c: np.ndarray) -> np.ndarray:
        cb = np.cos(c[2])
        return np.stack([cb * np.cos(c[1]), -cb * np.sin(c[1]), np.sin(c[2])], axis=-1)

    def velocity_at(self, t, points, *, what: str = "a point") -> np.ndarray:
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64)) + self.time_offset_s
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim == 2:
            pts = np.broadcast_to(pts, (ta.size,) + pts.shape)
        hub = self._velocity3(ta)[:, None, :]
        if not self.spatial:
            out = np.repeat(hub, pts.shape[1], axis=1)
        else:
            c = self._at(ta)[:, :, None]
            x, y, z = pts[..., 0], pts[..., 1], pts[..., 2]
            zr, ref = self.ref_height_m, self.ref_length_m
            with np.errstate(divide="ignore", invalid="ignore"):
                power = np.where(z > 0.0, np.power(np.maximum(z, 1e-300) / zr, c[4]), 0.0)
            s = power + (c[3] * (y * np.cos(c[1]) + x * np.sin(c[1])) + c[5] * (z - zr)) / ref
            out = hub + (c[0] * (s - 1.0))[..., None] * self._unit(c[:, :, 0])[:, None, :]
        out = np.array(out)
        out[pts[..., 2] <= 0.0] = 0.0
        return out

    def linear_field(self, t, centre=(0.0, 0.0, 0.0), radius: float = 1.0) -> np.ndarray:
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64))
        c0 = np.asarray(centre, dtype=np.float64).reshape(1, 3)
        out = np.zeros((ta.size, FIELD_CHANNELS))
        out[:, :3] = self.velocity_at(ta, c0)[:, 0]
        if not self.spatial or c0[0, 2] <= 0.0:
            return out
        c = self._at(ta + self.time_offset_s)
        zr, ref = self.ref_height_m, self.ref_length_m
        z = c0[0, 2]
        dv = np.stack([c[0] * c[3] * np.sin(c[1]) / ref, c[0] * c[3] * np.cos(c[1]) / ref,
                       c[0] * (c[4] / zr * np.power(z / zr, c[4] - 1.0) + c[5] / ref)], axis=1)  # (m, 3 dirs)
        e = self._unit(c)  # (m, 3 comps)
        for d in range(3):
            out[:, 3 + 3 * d:6 + 3 * d] = e * dv[:, d:d + 1]
        return out

    def _describe(self):
        text = super()._describe()
        if self.spatial:
            text = text[:-1] + (f", shear columns about RefHt {self.ref_height_m:.4g} m, "
                                f"RefLength {self.ref_length_m:.4g} m)")
        return text
