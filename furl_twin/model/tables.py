"""Shared lookup tables of the kernel: one 2-D array, one row per curve, uniform grids.

Keeping every curve in one array (grid origin, step and length live in the parameter row, see
params.py) lets the numba kernel read them without per-call reference counting.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from furl_twin.errors import ConfigError

VANE_CL, VANE_CD, CT, CQ, AIND, GEN_W, GEN_Q, CTV = range(8)
# skewed-BEM hub-load coefficients (furl_twin.model.rotor.skew_bem) in one row, interleaved so that
# one grid node's coefficients sit together: entry ((m·n_skew + j)·n_tsr + i)·SK_N + c is tip-Mach
# slab m, skew j, tip-speed ratio i, coefficient c (the in-plane moments M1_ASYM, M2_ASYM are those
# without the skewed-wake redistribution, K = 0: the blade-asymmetry part alone)
SKEW = 8
SK_FX, SK_F1, SK_F2, SK_MX, SK_M1, SK_M2, SK_A, SK_M1_ASYM, SK_M2_ASYM, SK_FLAP, SK_FLAP_UA, SK_FLAP_UA_Q = range(12)
# SK_FLAP: the flapping blades' re-solved aerodynamic damping over the Lock number's; SK_FLAP_UA, _Q:
# the same with UnsteadyAero through the revolution, in phase with the flap rate and a quarter
# period behind it (skew_bem.flap_ua_ratios; SK_FLAP and 0 without UnsteadyAero's cycle)
# SK_MN, SK_T1, SK_T2: the mean flap moment and the 1P tangential moment (skew_bem MN, T1, T2);
# SK_C1, SK_C2: the in-plane moments per radian of coning downwind (skew_bem.coning_moments)
SK_MN, SK_T1, SK_T2, SK_C1, SK_C2 = range(12, 17)
# SK_DF1 … SK_DM2: the modal blades' steady change to the rigid in-plane force and moment along ê₁, ê₂
# (modal_blade.static_tables; zero unless blade_flap_static is 'modes')
SK_DF1, SK_DF2, SK_DM1, SK_DM2 = range(17, 21)
# SK_SH1 + c, SK_SH2 + c: the rigid rotor's response of FX, F1, F2, MX, M1, M2 (c = 0 … 5) to a normal
# wind sheared across the disk along ê₁, ê₂, per unit s = R ∂V_n/∂ê/|V| (skew_bem.shear_tables)
SK_SH1, SK_SH2 = 21, 27
SK_N = 33
NROWS = 9  # CTV: 2 C_T − λ dC_T/dλ, so that ∂T/∂V at constant Ω = ½ρπR² V · CTV(λ)


def stack(rows: dict[int, np.ndarray]) -> np.ndarray:
    """One (NROWS, M) array from {row: curve}; shorter curves are padded with their last value
    (so a padded increasing row still searches correctly: generator.table.outputs takes whole rows)."""
    m = max(max((len(v) for v in rows.values()), default=1), 1)
    out = np.zeros((NROWS, m))
    for r, v in rows.items():
        v = np.asarray(v, dtype=float)
        if v.size:
            out[r, :v.size] = v
            out[r, v.size:] = v[-1]
    return out


def uniform_step(x: np.ndarray, what: str) -> float:
    """The step of grid x, or a ConfigError naming `what` if x is not uniform (the kernel reads x0 + i·dx)."""
    d = np.diff(x)
    if x.size < 2 or not np.allclose(d, d[0], rtol=1e-9, atol=1e-12):
        raise ConfigError(f"{what}: table must be on a uniform grid")
    return float(d[0])


@njit(cache=True, fastmath=True, error_model="numpy")
def lookup(T, row, x0, dx, n, x):
    """Linear interpolation of row `row` on the uniform grid x0 + i·dx, i < n (clamped at the ends)."""
    u = (x - x0) / dx
    if u <= 0.0:
        return T[row, 0]
    last = n - 1
    if u >= last:
        return T[row, last]
    i = int(u)
    f = u - i
    return T[row, i] * (1.0 - f) + T[row, i + 1] * f


@njit(cache=True, fastmath=True, error_model="numpy")
def fast_atan2(y, x):
    """atan2 to within 1e-5 rad (Hastings' odd 9th-order polynomial): angle of attack for polar lookups."""
    ax, ay = abs(x), abs(y)
    if ax == 0.0 and ay == 0.0:
        return 0.0
    swap = ay > ax
    t = ax / ay if swap else ay / ax
    t2 = t * t
    a = t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))))
    if swap:
        a = 1.5707963267948966 - a
    if x < 0.0:
        a = 3.141592653589793 - a
    return -a if y < 0.0 else a


@njit(cache=True, fastmath=True, error_model="numpy")
def cell2(x0, dx, nx, y0, dy, ny, x, y):
    """(flat index, fu, fv) of (x, y) on a (ny, nx) grid (clamped): read curves with `at2`, so several
    curves on the same grid share one index computation."""
    u = (x - x0) / dx
    if u < 0.0:
        u = 0.0
    elif u > nx - 1:
        u = nx - 1.0
    v = (y - y0) / dy
    if v < 0.0:
        v = 0.0
    elif v > ny - 1:
        v = ny - 1.0
    i = min(int(u), nx - 2)
    j = min(int(v), ny - 2)
    return j * nx + i, u - i, v - j


@njit(cache=True, fastmath=True, error_model="numpy")
def at2(T, row, nx, k, fu, fv, c, stride):
    """Curve c of the `stride` curves interleaved in row `row` of T, at the cell (k, fu, fv) of `cell2`."""
    a, b = k * stride + c, (k + nx) * stride + c
    lo = T[row, a] * (1.0 - fu) + T[row, a + stride] * fu
    hi = T[row, b] * (1.0 - fu) + T[row, b + stride] * fu
    return lo * (1.0 - fv) + hi * fv


@njit(cache=True, fastmath=True, error_model="numpy")
def at2m(T, row, nx, k, k2, fu, fv, fm, c, stride):
    """`at2` between two stacked grids (cells k and k2, weight fm on the second): the skewed-BEM
    tables' tip-Mach slabs; one grid (fm = 0) reads once."""
    if fm == 0.0:
        return at2(T, row, nx, k, fu, fv, c, stride)
    return at2(T, row, nx, k, fu, fv, c, stride) * (1.0 - fm) + at2(T, row, nx, k2, fu, fv, c, stride) * fm
