"""The physical envelope of a twin's state: what a published or written sample may hold.

One checker for the live node (which rolls a step back when its result leaves the envelope) and
the offline runner (whose summary counts the samples outside it). Bounds: every value finite,
furl within the stops plus `PENETRATION_DEG` (a stop is a stiff spring, so a little penetration is
physical), |yaw rate| <= `MAX_YAW_RATE`, |furl rate| <= `MAX_FURL_RATE`, |yaw| <= `MAX_YAW_RAD`.

The furl band is the stops' travel: at its end the tail meets the frame behind the stop, a hard
and inelastic contact. `project` applies it, so a live twin whose stop is too soft for the tail's
weight, preload or swing moves on at the band's end instead of repeating the same rejected step.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

#: Furl beyond either stop that is still physical (stop spring penetration), deg.
PENETRATION_DEG = 10.0
#: Largest physical yaw and furl rates, rad/s (a small turbine yaws at most a few rad/s).
MAX_YAW_RATE = 50.0
MAX_FURL_RATE = 50.0
#: Largest accumulated yaw, rad (ten thousand turns: anything beyond is a blown-up state).
MAX_YAW_RAD = 2.0e4 * math.pi

YAW, FURL, YAW_RATE, FURL_RATE = 0, 1, 2, 3  # the first output columns (OUT_NAMES)


class Envelope:
    """Physical bounds per turbine from their values (the stops); `refresh` after a live change."""

    def __init__(self, values: Sequence[dict]):
        self.violations = 0
        self.refresh(values)

    def refresh(self, values: Sequence[dict]) -> None:
        """Take the stops of these (validated) values, one dict per turbine."""
        self.furl_lo = np.radians([v["furl_lower_deg"] - PENETRATION_DEG for v in values])
        self.furl_hi = np.radians([v["furl_upper_deg"] + PENETRATION_DEG for v in values])

    @staticmethod
    def furl_allowed(v: dict, furl_rad: float) -> bool:
        """Whether a furl angle lies within the stops of values `v` plus the penetration margin."""
        return (math.radians(v["furl_lower_deg"] - PENETRATION_DEG) <= furl_rad
                <= math.radians(v["furl_upper_deg"] + PENETRATION_DEG))

    def inside(self, data: np.ndarray) -> np.ndarray:
        """Per sample (and turbine) of outputs `data` (..., n, NOUT): True where every bound holds."""
        d = np.asarray(data)
        furl = d[..., FURL]
        ok = np.isfinite(d).all(axis=-1)  # comparisons with NaN are False, without a warning
        ok &= (furl >= self.furl_lo) & (furl <= self.furl_hi)
        ok &= (np.abs(d[..., YAW_RATE]) <= MAX_YAW_RATE) & (np.abs(d[..., FURL_RATE]) <= MAX_FURL_RATE)
        ok &= np.abs(d[..., YAW]) <= MAX_YAW_RAD
        return ok

    def project(self, x: np.ndarray, index: np.ndarray) -> None:
        """Bring the finite states x[index] (rows of a twin's state, yaw, furl, yaw rate, furl rate
        first) onto the envelope in place: the furl held at the band's end with no rate out of it
        (the inelastic contact with the frame), rates and yaw clamped to their bounds."""
        lo, hi = self.furl_lo[index], self.furl_hi[index]
        furl, rate = x[index, FURL], x[index, FURL_RATE]
        rate = np.where(((furl <= lo) & (rate < 0.0)) | ((furl >= hi) & (rate > 0.0)), 0.0, rate)
        x[index, FURL] = np.clip(furl, lo, hi)
        x[index, FURL_RATE] = np.clip(rate, -MAX_FURL_RATE, MAX_FURL_RATE)
        x[index, YAW_RATE] = np.clip(x[index, YAW_RATE], -MAX_YAW_RATE, MAX_YAW_RATE)
        x[index, YAW] = np.clip(x[index, YAW], -MAX_YAW_RAD, MAX_YAW_RAD)

    def count_outside(self, data: np.ndarray) -> int:
        """Samples of `data` (steps, n, NOUT) with a turbine outside the envelope; added to `violations`."""
        bad = int(np.count_nonzero(~np.all(self.inside(data), axis=-1)))
        self.violations += bad
        return bad

    def describe(self, row: np.ndarray) -> str:
        """What of one turbine's output row (NOUT,) is outside, for a log line."""
        r = np.asarray(row)
        if not np.all(np.isfinite(r)):
            return "a value is not finite"
        parts = []
        if abs(r[YAW_RATE]) > MAX_YAW_RATE:
            parts.append(f"yaw rate {r[YAW_RATE]:.3g} rad/s beyond ±{MAX_YAW_RATE:g}")
        if abs(r[FURL_RATE]) > MAX_FURL_RATE:
            parts.append(f"furl rate {r[FURL_RATE]:.3g} rad/s beyond ±{MAX_FURL_RATE:g}")
        if abs(r[YAW]) > MAX_YAW_RAD:
            parts.append(f"yaw {r[YAW]:.3g} rad beyond ±{MAX_YAW_RAD:.3g}")
        if not parts:
            parts.append(f"furl {math.degrees(r[FURL]):.3g} deg beyond the stops ± {PENETRATION_DEG:g} deg")
        return ", ".join(parts)
