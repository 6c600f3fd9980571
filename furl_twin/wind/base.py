"""The WindSource interface every wind in furl_twin implements, and the shared checks.

A source maps time (s, any array shape) to the horizontal wind velocity (vx, vy) in world ENU m/s,
vectorised and deterministic (same t, same bits); `velocity3(t)` adds the vertical component
(z up, 0 unless the source has one: a log with a vertical column). Directions at the edges are meteorological
degrees (where the wind comes from, clockwise from north): heading φ_w = 270° − DIR
(`furl_twin.model.frames`), so DIR = 270° blows towards +x.

Fleets: `variant(index)` gives turbine `index` its own wind. Index 0 is always the source itself.
Deterministic sources (and logs) shift time: variant i sees `velocity(t + i * variant_offset_s)`,
with `variant_offset_s` given at construction (default 0: every turbine sees the same wind).
Turbulent sources instead draw a different, reproducible realisation per index.

A wind field, not a wind point: `velocity_at(t, points)` answers the wind at any world points
(ENU m, origin at the tower base, z above the ground) and times, and `linear_field(t, centre,
radius)` the field the rotor sees as a linear field about `centre` over a disk of `radius`:
FIELD_CHANNELS columns, the velocity at the centre (3), then its gradients along world x, y and z
(3 each, 1/s). Uniform sources (every source unless it says `spatial = True`) answer the hub
point's velocity everywhere and zero gradients.
"""
from __future__ import annotations

import copy
import math
from functools import partial

import numpy as np

from furl_twin.errors import WindError
from furl_twin.fields import MAX_WIND_MPS  # noqa: F401  (the sources check it; sim/windhold.py too)
from furl_twin.model.frames import heading_to_met_dir, met_dir_to_heading
from furl_twin.numbers import finite_number


#: Columns of `WindSource.linear_field`: u, v, w at the centre, then ∂(u, v, w)/∂x, /∂y, /∂z (world ENU).
FIELD_CHANNELS = 12


check_number = partial(finite_number, err=WindError)
"""`finite_number` raising WindError: check_number(name, value, lo=, hi=, lo_open=, hi_open=, unit=, hint=)."""


def unit_heading(direction_deg: float) -> tuple[float, float]:
    """(cos φ_w, sin φ_w) of a meteorological direction, exact at multiples of 90°."""
    h = float(met_dir_to_heading(direction_deg))
    c, s = math.cos(h), math.sin(h)
    c = 0.0 if abs(c) < 1e-15 else c
    s = 0.0 if abs(s) < 1e-15 else s
    return c, s


class WindSource:
    """Horizontal wind (vx, vy) in world ENU m/s as a function of time.

    Subclasses implement `_velocity(t)` for a float64 array `t` (already shifted by the
    variant time offset) and set `duration` (natural length in s, None if unbounded).
    """

    duration: float | None = None

    def __init__(self, *, variant_offset_s: float = 0.0):
        self.variant_offset_s = check_number("variant_offset_s", variant_offset_s, unit="s")
        self.time_offset_s = 0.0

    def velocity(self, t) -> np.ndarray:
        """ENU wind velocity (m/s) at times `t` (s): shape `np.shape(t) + (2,)`."""
        ta = np.asarray(t, dtype=np.float64)
        if self.time_offset_s:
            ta = ta + self.time_offset_s
        return self._velocity(ta)

    def velocity3(self, t) -> np.ndarray:
        """ENU wind velocity (m/s, z up) at times `t` (s): shape `np.shape(t) + (3,)`."""
        ta = np.asarray(t, dtype=np.float64)
        if self.time_offset_s:
            ta = ta + self.time_offset_s
        return self._velocity3(ta)

    #: True when the wind varies in space (velocity_at and linear_field differ from the hub point's).
    spatial = False
    #: True when the field is sampled values in space (a grid), not an analytic or linear form: its
    #: linear fit over the rotor misses it elsewhere, so the tail fin reads it at its own point
    #: (furl_twin.sim.fin_wind).
    sampled = False

    def velocity_at(self, t, points, *, what: str = "a point") -> np.ndarray:
        """ENU wind velocity (m/s, z up) at times `t` (m,) and world points (m, k, 3) or (k, 3) (ENU m,
        z above the ground): shape (m, k, 3). A uniform source answers its hub point's wind everywhere.
        `what` names the points in the one-line error of a field the points leave (e.g. "the tail fin")."""
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64))
        pts = np.asarray(points, dtype=np.float64)
        k = pts.shape[-2]
        return np.repeat(self.velocity3(ta).reshape(ta.size, 1, 3), k, axis=1)

    def linear_field(self, t, centre=(0.0, 0.0, 0.0), radius: float = 1.0) -> np.ndarray:
        """The wind about world point `centre` over a disk of `radius` (m) as a linear field at times `t`
        (m,): shape (m, FIELD_CHANNELS), see the module docstring. Uniform: zero gradients."""
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.zeros((ta.size, FIELD_CHANNELS))
        out[:, :3] = self.velocity3(ta).reshape(ta.size, 3)
        return out

    def speed_direction(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(horizontal speed m/s, meteorological direction in [0, 360) deg) at times `t`."""
        v = self.velocity(t)
        speed = np.hypot(v[..., 0], v[..., 1])
        direction = heading_to_met_dir(np.arctan2(v[..., 1], v[..., 0]))
        return speed, direction

    def describe(self) -> str:
        """One line saying what this wind is, for logs and CLI output."""
        text = self._describe()
        if self.time_offset_s:
            text += f", shifted by {self.time_offset_s:.4g} s"
        return text

    def variant(self, index: int) -> "WindSource":
        """The wind of fleet member `index` (0 = this source): time-shifted by
        `index * variant_offset_s` (turbulent sources override: a new realisation per index)."""
        index = _check_index(index)
        if index == 0 or self.variant_offset_s == 0.0:
            return self
        other = copy.copy(self)
        other.time_offset_s = self.time_offset_s + index * self.variant_offset_s
        return other

    def _velocity(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _velocity3(self, t: np.ndarray) -> np.ndarray:
        """Horizontal wind with z = 0; sources with a vertical component override this."""
        v = self._velocity(t)
        out = np.zeros(v.shape[:-1] + (3,))
        out[..., :2] = v
        return out

    def _describe(self) -> str:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: {self.describe()}>"


def _check_index(index) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"variant index must be an integer >= 0, got {index!r}")
    return int(index)


class FixedDirectionSource(WindSource):
    """A speed profile s(t) >= 0 blowing from one fixed meteorological direction."""

    def __init__(self, direction_deg: float = 270.0, *, variant_offset_s: float = 0.0):
        super().__init__(variant_offset_s=variant_offset_s)
        self.direction_deg = float(np.mod(check_number("DIR_DEG", direction_deg, unit="deg"), 360.0))
        self._c, self._s = unit_heading(self.direction_deg)

    def speed(self, t) -> np.ndarray:
        """Horizontal speed (m/s) at times `t` (s), same shape as `t`."""
        ta = np.asarray(t, dtype=np.float64)
        if self.time_offset_s:
            ta = ta + self.time_offset_s
        return self._speed(ta)

    def _speed(self, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _velocity(self, t: np.ndarray) -> np.ndarray:
        s = self._speed(t)
        out = np.empty(s.shape + (2,))
        np.multiply(s, self._c, out=out[..., 0])
        np.multiply(s, self._s, out=out[..., 1])
        return out

    def speed_direction(self, t) -> tuple[np.ndarray, np.ndarray]:
        s = self.speed(t)
        return s, np.full(s.shape, self.direction_deg)

    def _from(self) -> str:
        return f"from {self.direction_deg:.4g} deg"
