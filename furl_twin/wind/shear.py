"""A vertical shear profile for any wind: the source's wind is the hub point's, and the horizontal
wind at height z is that times the profile's factor f(z) (the vertical wind is left as it is):

    power law  f(z) = (z / z_hub)^α                       (IEC 61400-1 §6.3, InflowWind's PL)
    log law    f(z) = ln(z / z0) / ln(z_hub / z0)         (InflowWind's LOG profile, z0 the roughness)

f(z_hub) = 1, so the hub wind (`velocity`, `velocity3`, the bags' /wind) is the source's own, bit for
bit; at and below the ground the wind is zero. `linear_field` is analytic at the centre: the
horizontal wind times f(z_c), and ∂(u, v)/∂z = (u, v)_hub f'(z_c).
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import FIELD_CHANNELS, WindSource, _check_index, check_number

#: Power-law exponents accepted (IEC's 0.2 and 0.11 offshore; a negative one is a jet's upper side).
MIN_ALPHA, MAX_ALPHA = -1.0, 1.0
LAWS = ("power", "log")


class Profile:
    """f(z) and f'(z) of a shear law about `hub_m` (module doc)."""

    def __init__(self, law: str, hub_m: float, *, alpha: float = 0.0, z0_m: float = 0.03):
        if law not in LAWS:
            raise WindError(f"shear_law must be one of {', '.join(LAWS)}, got {law!r}")
        self.law = law
        self.hub_m = check_number("hub", hub_m, lo=0.0, lo_open=True, unit="m")
        self.alpha = check_number("shear", alpha, lo=MIN_ALPHA, hi=MAX_ALPHA,
                                  hint=" (a power-law exponent: 0.2 is IEC's)")
        self.z0_m = check_number("z0", z0_m, lo=0.0, hi=self.hub_m, lo_open=True, hi_open=True, unit="m",
                                 hint=" (the roughness length is below the hub)")
        self._log_hub = math.log(self.hub_m / self.z0_m)

    def factor(self, z) -> np.ndarray:
        z = np.asarray(z, dtype=np.float64)
        zz = np.maximum(z, 1e-300)
        if self.law == "power":
            f = np.power(zz / self.hub_m, self.alpha)
        else:
            f = np.maximum(np.log(zz / self.z0_m), 0.0) / self._log_hub
        return np.where(z > 0.0, f, 0.0)

    def slope(self, z: float) -> float:
        if z <= 0.0:
            return 0.0
        if self.law == "power":
            return self.alpha / self.hub_m * (z / self.hub_m) ** (self.alpha - 1.0)
        return 0.0 if z <= self.z0_m else 1.0 / (z * self._log_hub)

    def describe(self) -> str:
        if self.law == "power":
            return f"power-law shear {self.alpha:.4g} about {self.hub_m:.4g} m"
        return f"log-law shear z0 {self.z0_m:.4g} m about {self.hub_m:.4g} m"


def make_profile(shear, law, z0, hub_m) -> Profile | None:
    """The profile a spec's `shear=`, `shear_law=`, `z0=` and `hub=` name, or None (no shear asked)."""
    if z0 is not None:
        check_number("z0", z0, lo=0.0, lo_open=True, unit="m")
    if shear is None and law is None and z0 is None:
        return None
    law = ("log" if z0 is not None and shear is None else "power") if law is None else str(law).strip().lower()
    if law == "power" and z0 is not None:
        raise WindError("z0= is the log law's roughness; give shear_law=log (or no z0=)")
    if law == "power" and shear is None:
        raise WindError("shear_law=power needs shear= (the exponent)")
    if law == "log" and shear is not None:
        raise WindError("shear= is the power law's exponent; shear_law=log takes z0= instead")
    return Profile(law, hub_m, alpha=0.0 if shear is None else shear, z0_m=0.03 if z0 is None else z0)


class Sheared(WindSource):
    """`source` (its wind at the hub) with a vertical shear `profile` across space (module doc)."""

    spatial = True

    def __init__(self, source: WindSource, profile: Profile):
        super().__init__()
        self.source, self.profile = source, profile

    @property
    def duration(self):
        return self.source.duration

    def __getattr__(self, name):  # what a log's source carries (epoch_s, report, label) stays readable
        if name in ("source", "profile"):
            raise AttributeError(name)
        return getattr(self.source, name)

    def velocity(self, t):
        return self.source.velocity(t)

    def velocity3(self, t):
        return self.source.velocity3(t)

    def velocity_at(self, t, points, *, what: str = "a point") -> np.ndarray:
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64))
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim == 2:
            pts = np.broadcast_to(pts, (ta.size,) + pts.shape)
        hub = self.source.velocity3(ta)
        out = np.repeat(hub[:, None, :], pts.shape[1], axis=1)
        out[..., :2] *= self.profile.factor(pts[..., 2])[..., None]
        out[pts[..., 2] <= 0.0] = 0.0
        return out

    def linear_field(self, t, centre=(0.0, 0.0, 0.0), radius: float = 1.0) -> np.ndarray:
        ta = np.atleast_1d(np.asarray(t, dtype=np.float64))
        z = float(np.asarray(centre, dtype=np.float64)[2])
        hub = self.source.velocity3(ta)
        out = np.zeros((ta.size, FIELD_CHANNELS))
        out[:, :3] = self.velocity_at(ta, np.asarray(centre, dtype=np.float64).reshape(1, 3))[:, 0]
        out[:, 9:11] = hub[:, :2] * self.profile.slope(z)
        return out

    def speed_direction(self, t):
        return self.source.speed_direction(t)

    def variant(self, index: int) -> "Sheared":
        index = _check_index(index)
        return self if index == 0 else Sheared(self.source.variant(index), self.profile)

    def describe(self) -> str:
        return f"{self.source.describe()}; {self.profile.describe()}"
