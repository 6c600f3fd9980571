"""Full-range (−π…π) airfoil polars: interpolation, Viterna–Corrigan extrapolation, flat plates.

A `Polar` holds cl, cd (and optionally cm) against the angle of attack α in radians over the
whole circle, so every inflow a blade element or a tail vane can meet has a value. Tables from
wind-tunnel or XFOIL data usually cover only the attached range; `viterna_extrapolate` extends
them to ±π. `flat_plate_polar` builds the polar of a thin plate (tail vanes). For the numba
kernel, `Polar.resample_uniform(n)` gives contiguous float64 arrays on a uniform grid, read in
O(1) by `interp_uniform` (plain scalar Python, so it compiles unchanged under `numba.njit`).
Pure numpy, no I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from furl_twin.errors import ModelError

_FULL_TOL = 1e-6  # rad: how close the table ends must be to ±π to count as full range


def wrap_angle(alpha):
    """α wrapped into [−π, π) (scalar or array)."""
    return np.mod(np.asarray(alpha, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


TWO_PI = 2.0 * math.pi


def wrap_scalar(a):
    """(a + π) % 2π − π of a scalar, bit for bit the float modulo of Python and numba (fmod, then a
    sign fix), without its fmod call and division: fmod is exact, so where a + π lies in (−2π, 4π)
    the result is a + π, a + π − 2π (exact there) or a + π + 2π (the sign fix's rounded sum). Plain
    scalar code so `numba.njit(wrap_scalar)` compiles it (the element solves, UnsteadyAero's chain)."""
    x = a + math.pi
    if 0.0 < x < TWO_PI:
        m = x
    elif TWO_PI <= x < 2.0 * TWO_PI:
        m = x - TWO_PI
    elif -TWO_PI < x < 0.0:
        m = x + TWO_PI
    else:  # zero (whose sign the modulo sets), beyond (−2π, 4π), not finite
        m = x % TWO_PI
    return m - math.pi


def interp_uniform(x, x0, dx, y):
    """Linear interpolation of y (uniform grid x0 + i·dx) at x, clamped at both ends; O(1).

    Plain scalar code so `numba.njit(interp_uniform)` compiles it for the dynamics kernel.
    """
    n = y.shape[0]
    s = (x - x0) / dx
    if s <= 0.0:
        return y[0]
    if s >= n - 1:
        return y[n - 1]
    i = int(s)
    f = s - i
    return y[i] * (1.0 - f) + y[i + 1] * f


@dataclass(frozen=True)
class Polar:
    """Lift, drag (and pitching-moment) coefficients against α (rad, ascending, −π…π).

    `alpha`, `cl`, `cd` (and `cm` when given) are contiguous float64 arrays of equal length.
    Evaluation wraps α into [−π, π) and interpolates linearly. cd is kept as given, even where a
    real table dips below zero near ±180° (the SWRT's SH3052 element 14/15 files do).
    """

    alpha: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        a = np.ascontiguousarray(self.alpha, dtype=np.float64)
        cl = np.ascontiguousarray(self.cl, dtype=np.float64)
        cd = np.ascontiguousarray(self.cd, dtype=np.float64)
        cm = None if self.cm is None else np.ascontiguousarray(self.cm, dtype=np.float64)
        label = f"polar {self.name!r}" if self.name else "polar"
        if a.ndim != 1 or a.size < 2:
            raise ModelError(f"{label}: alpha must be a 1-D array of at least 2 angles")
        for nm, arr in (("cl", cl), ("cd", cd)) + ((("cm", cm),) if cm is not None else ()):
            if arr.shape != a.shape:
                raise ModelError(f"{label}: {nm} has {arr.size} values but alpha has {a.size}")
            if not np.all(np.isfinite(arr)):
                raise ModelError(f"{label}: {nm} has non-finite values")
        if not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0.0):
            raise ModelError(f"{label}: alpha must be finite and strictly increasing")
        if a[0] > -np.pi + _FULL_TOL or a[-1] < np.pi - _FULL_TOL:
            raise ModelError(
                f"{label}: alpha covers {math.degrees(a[0]):.1f}..{math.degrees(a[-1]):.1f} deg, "
                "needs the full -180..180 deg (extend it with viterna_extrapolate)")
        if a[0] < -np.pi - _FULL_TOL or a[-1] > np.pi + _FULL_TOL:
            raise ModelError(f"{label}: alpha must lie within -180..180 deg")
        object.__setattr__(self, "alpha", a)
        object.__setattr__(self, "cl", cl)
        object.__setattr__(self, "cd", cd)
        object.__setattr__(self, "cm", cm)

    def evaluate(self, alpha):
        """(cl, cd) at α (rad; scalar or array), α wrapped into [−π, π)."""
        aw = wrap_angle(alpha)
        return np.interp(aw, self.alpha, self.cl), np.interp(aw, self.alpha, self.cd)

    def moment(self, alpha):
        """cm at α (rad); zero when the polar has no cm column."""
        aw = wrap_angle(alpha)
        if self.cm is None:
            return np.zeros_like(aw)
        return np.interp(aw, self.alpha, self.cm)

    @property
    def is_uniform(self) -> bool:
        """True when alpha is a uniform grid from −π to π (what `interp_uniform` needs)."""
        d = np.diff(self.alpha)
        return bool(np.allclose(d, d[0], rtol=0.0, atol=1e-12 * np.pi)
                    and abs(self.alpha[0] + np.pi) < 1e-12 and abs(self.alpha[-1] - np.pi) < 1e-12)

    @property
    def alpha0(self) -> float:
        """First angle of the grid (rad)."""
        return float(self.alpha[0])

    @property
    def dalpha(self) -> float:
        """Grid step (rad) of a uniform polar."""
        if not self.is_uniform:
            raise ModelError(f"polar {self.name!r}: not on a uniform grid (call resample_uniform first)")
        return float(self.alpha[1] - self.alpha[0])

    def resample_uniform(self, n: int = 721) -> Polar:
        """The same polar on n uniform angles from −π to π inclusive (n = 721: 0.5° steps)."""
        if int(n) != n or n < 3:
            raise ModelError(f"polar {self.name!r}: resample_uniform needs n >= 3 points, got {n!r}")
        a = np.linspace(-np.pi, np.pi, int(n))
        cl, cd = self.evaluate(a)
        # both ends are the same physical angle: give them the same value
        cl[-1], cd[-1] = cl[0], cd[0]
        cm = None if self.cm is None else self.moment(a)
        if cm is not None:
            cm[-1] = cm[0]
        return Polar(a, cl, cd, cm, self.name)

    def symmetrized(self) -> Polar:
        """The symmetric part: cl and cm odd in α, cd even (e.g. a symmetric section or plate)."""
        a = np.union1d(self.alpha, -self.alpha[::-1])
        a = a[(a >= -np.pi) & (a <= np.pi)]
        clp, cdp = self.evaluate(a)
        cln, cdn = self.evaluate(-a)
        cl = 0.5 * (clp - cln)
        cd = 0.5 * (cdp + cdn)
        cm = None
        if self.cm is not None:
            cm = 0.5 * (self.moment(a) - self.moment(-a))
        return Polar(a, cl, cd, cm, self.name)

    def asymmetry(self) -> float:
        """Largest |cl(α) + cl(−α)| or |cd(α) − cd(−α)| on the table's angles (0 for a symmetric polar)."""
        clp, cdp = self.evaluate(self.alpha)
        cln, cdn = self.evaluate(-self.alpha)
        inner = np.abs(self.alpha) < np.pi - _FULL_TOL
        return float(max(np.max(np.abs(clp + cln)[inner]), np.max(np.abs(cdp - cdn)[inner])))


def viterna_extrapolate(alpha, cl, cd, *, cd_max: float | None = None, aspect_ratio: float = 10.0,
                        cl_reverse: float = 0.7, cd_180: float = 0.05, cd_min: float = 0.001,
                        n_points: int = 20, name: str = "") -> Polar:
    """Extend a polar known on an attached range [α_lo, α_hi] (rad) to −π…π (Viterna–Corrigan).

    On α_hi…π/2 and −π/2…α_lo: cl = ½cd_max sin 2α + A cos²α / sin α, cd = cd_max sin²α + B cos α,
    with A, B fitted separately at each end of the table so both curves join it continuously, and
    cl = 0, cd = cd_max at ±π/2. Reverse flow (|α| > π/2) mirrors those curves with cl scaled by
    −cl_reverse (the usual 0.7), and near ±π cl ramps linearly to 0 and cd to cd_180.
    cd_max defaults to Viterna's 1.11 + 0.018·AR (AR ≤ 50). Requires −π/2 < α_lo < 0 < α_hi < π/2.
    """
    a = np.asarray(alpha, dtype=float)
    cl = np.asarray(cl, dtype=float)
    cd = np.asarray(cd, dtype=float)
    if a.ndim != 1 or a.size < 2 or cl.shape != a.shape or cd.shape != a.shape:
        raise ModelError(f"viterna {name!r}: alpha, cl, cd must be 1-D arrays of the same length >= 2")
    if np.any(np.diff(a) <= 0.0) or not (np.all(np.isfinite(a)) and np.all(np.isfinite(cl)) and np.all(np.isfinite(cd))):
        raise ModelError(f"viterna {name!r}: alpha must be finite and strictly increasing, cl and cd finite")
    a_lo, a_hi = float(a[0]), float(a[-1])
    if not (-np.pi / 2 < a_lo < 0.0 < a_hi < np.pi / 2):
        raise ModelError(f"viterna {name!r}: table must span an angle range with -90 < alpha_min < 0 < "
                         f"alpha_max < 90 deg, got {math.degrees(a_lo):.1f}..{math.degrees(a_hi):.1f} deg")
    if cd_max is None:
        cd_max = 1.11 + 0.018 * min(max(aspect_ratio, 0.0), 50.0)
    cd_max = max(float(cd_max), float(np.max(cd)))
    if not (0.0 <= cl_reverse <= 1.0):
        raise ModelError(f"viterna {name!r}: cl_reverse {cl_reverse:g} must be in [0, 1]")

    def fit(a_end, cl_end, cd_end):
        s, c = math.sin(a_end), math.cos(a_end)
        return (cl_end - cd_max * s * c) * s / (c * c), (cd_end - cd_max * s * s) / c

    def vit(x, coef):
        s = np.sin(x)
        c = np.cos(x)
        return 0.5 * cd_max * np.sin(2.0 * x) + coef[0] * c * c / s, cd_max * s * s + coef[1] * c

    hi = fit(a_hi, cl[-1], cd[-1])
    lo = fit(a_lo, cl[0], cd[0])
    m = max(int(n_points), 3)

    def span(x0, x1):
        return np.linspace(x0, x1, m)[1:]

    pieces_a, pieces_cl, pieces_cd = [], [], []

    def add(x, c_l, c_d):
        pieces_a.append(np.asarray(x, float))
        pieces_cl.append(np.asarray(c_l, float))
        pieces_cd.append(np.asarray(c_d, float))

    # −π … −π − α_lo: ramp (reverse flow near the trailing edge first, mirror of the low end)
    x = np.linspace(-np.pi, -np.pi - a_lo, m)[:-1]
    t = (x + np.pi) / (-a_lo)
    add(x, -cl_reverse * cl[0] * t, cd_180 + (cd[0] - cd_180) * t)
    # −π − α_lo … −π/2: mirrored low-end Viterna
    x = np.linspace(-np.pi - a_lo, -np.pi / 2, m)[:-1]
    vl, vd = vit(-np.pi - x, lo)
    add(x, -cl_reverse * vl, vd)
    # −π/2 … α_lo: low-end Viterna
    x = np.linspace(-np.pi / 2, a_lo, m)[:-1]
    vl, vd = vit(x, lo)
    add(x, vl, vd)
    # the table
    add(a, cl, cd)
    # α_hi … π/2: high-end Viterna
    x = span(a_hi, np.pi / 2)
    vl, vd = vit(x, hi)
    add(x, vl, vd)
    # π/2 … π − α_hi: mirrored high-end Viterna
    x = span(np.pi / 2, np.pi - a_hi)
    vl, vd = vit(np.pi - x, hi)
    add(x, -cl_reverse * vl, vd)
    # π − α_hi … π: ramp
    x = span(np.pi - a_hi, np.pi)
    t = (np.pi - x) / a_hi
    add(x, -cl_reverse * cl[-1] * t, cd_180 + (cd[-1] - cd_180) * t)

    aa = np.concatenate(pieces_a)
    ccl = np.concatenate(pieces_cl)
    ccd = np.maximum(np.concatenate(pieces_cd), cd_min)
    # exact ±π/2 values (the Viterna form is 0/0-free there but round-off leaves ~1e-16)
    for target, val in ((-np.pi / 2, 0.0), (np.pi / 2, 0.0)):
        i = int(np.argmin(np.abs(aa - target)))
        if abs(aa[i] - target) < 1e-12:
            ccl[i], ccd[i] = val, cd_max
    return Polar(aa, ccl, ccd, None, name)


def flat_plate_polar(lift_slope: float = 2.0 * np.pi, stall_angle: float = math.radians(15.0),
                     cd_max: float = 1.98, cd0: float = 0.0, blend: float = math.radians(4.0),
                     n: int = 721, name: str = "flat_plate") -> Polar:
    """Thin flat plate over −π…π on a uniform grid of n angles (tail vanes).

    Normal-force model: with β = asin|sin α| the incidence seen by the plate (either edge leading),
    the normal force coefficient is CN = [w·(lift_slope + cd0) + (1 − w)·cd_max]·sin α,
    w = 1 below stall_angle and 0 above, blended smoothly (smoothstep) over ±blend/2 around it;
    post-stall CN = cd_max sin α (Hoerner). A skin-friction force cd0 acts along the plate.
    cl = CN cos α − cd0 sin α cos α, cd = CN sin α + cd0 cos²α: cl is odd, cd even, period π
    (a plate has no leading edge), cl'(0) = lift_slope.
    """
    for nm, v, lo_, hi_ in (("lift_slope", lift_slope, 0.0, 20.0), ("stall_angle", stall_angle, 0.0, np.pi / 2),
                            ("cd_max", cd_max, 0.0, 5.0), ("cd0", cd0, 0.0, 1.0), ("blend", blend, 0.0, np.pi / 4)):
        if not (math.isfinite(v) and lo_ <= v <= hi_) or (nm in ("lift_slope", "stall_angle", "cd_max") and v <= 0.0):
            raise ModelError(f"flat plate {name!r}: {nm} {v:g} out of range ({lo_:g}, {hi_:g}]")
    if int(n) != n or n < 9:
        raise ModelError(f"flat plate {name!r}: n {n!r} must be an integer >= 9")
    a = np.linspace(-np.pi, np.pi, int(n))
    s = np.sin(a)
    c = np.cos(a)
    beta = np.arcsin(np.minimum(np.abs(s), 1.0))
    if blend > 0.0:
        t = np.clip((beta - (stall_angle - 0.5 * blend)) / blend, 0.0, 1.0)
        w = 1.0 - t * t * (3.0 - 2.0 * t)
    else:
        w = (beta <= stall_angle).astype(float)
    cn = (w * (lift_slope + cd0) + (1.0 - w) * cd_max) * s
    cl = cn * c - cd0 * s * c
    cd = cn * s + cd0 * c * c
    cl[0] = cl[-1] = 0.0
    cd[-1] = cd[0]
    return Polar(a, cl, cd, None, name)
