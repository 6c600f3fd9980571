"""The steady state of AeroDyn's unsteady airfoil model (UnsteadyAero, `UA_Mod = 3`, `FLookup`).

AeroDyn's BEMT solves each element's induction with the airfoil table and then, with `UA_Mod > 0`,
takes the element's lift and drag from UnsteadyAero (BEMT.f90, `BEMT_CalcOutput`). With
`UA_Mod = 3` (Beddoes-Leishman, Minnema/Pierce) and `FLookup = True` the steady state of that model
at angle of attack α, relative Mach number M (W / SpdSound) and the table's own constants α₀,
C_nα, C_d0 (UnsteadyAero.f90, `ComputeKelvinChain`, `UA_CalcOutput`) is

    C_nα,c = C_nα / √(1 − M²),   α_e = α − α₀
    C_n = the table's C_n = c_l cos α + (c_d − C_d0) sin α    (its f lookup reproduces it while f < 1;
                                                             C_nα,c α_e where f is held at 1)
    C_c = C_nα,c α_e tan α (√f_c − 0.2),   f_c = min(1.44, (C_c,table / (C_nα,c α_e tan α) + 0.2)²)
    c_l = C_n cos α + C_c sin α,   c_d = C_n sin α − C_c cos α + C_d0

so it returns the table as long as the chord force C_c,table = c_l sin α − (c_d − C_d0) cos α stays
within the potential-flow value C_nα,c α_e tan α; where the table's chord force is more negative
(its drag higher than the attached-flow chord force allows) the model holds C_c at that value and
its drag is lower than the table's. Its states are taken settled: through a skewed rotor's
once-per-revolution cycle they stay within a few per cent of it (furl_twin.analysis.ua_dynamic).

`station_coefficients` tabulates it per blade station for the skewed-BEM tables
(`rotor_aero: skewed_bem`, `skew_airfoil_loads: ua_steady`), each station at the Mach number of
its rotational speed Ωr.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from furl_twin.errors import ModelError

# AeroDyn's defaults of the dynamic Beddoes-Leishman constants (AirfoilInfo.f90), for "default" entries
UA_DEFAULTS = {"t_f0": 3.0, "t_v0": 6.0, "t_p": 1.7, "t_vl": 11.0, "b1": 0.14, "b2": 0.53, "b5": 5.0,
               "a1": 0.3, "a2": 0.7, "a5": 1.0, "st_sh": 0.19, "filtcutoff": 0.5}


@dataclass(frozen=True)
class UaParameters:
    """The unsteady-aerodynamics constants of an airfoil file's first table: zero-lift angle alpha0
    (rad), normal-force slope C_nalpha (1/rad) and zero-lift drag Cd0 fix UnsteadyAero's steady
    state (furl_twin.analysis.ua_steady); the rest its dynamics (furl_twin.analysis.ua_dynamic):
    time constants in semichords, indicial-response constants, the critical normal forces of
    leading-edge separation Cn1 > 0 > Cn2 and the filter's reduced cut-off frequency."""

    alpha0: float
    c_nalpha: float
    cd0: float
    t_f0: float = UA_DEFAULTS["t_f0"]
    t_v0: float = UA_DEFAULTS["t_v0"]
    t_p: float = UA_DEFAULTS["t_p"]
    t_vl: float = UA_DEFAULTS["t_vl"]
    b1: float = UA_DEFAULTS["b1"]
    b2: float = UA_DEFAULTS["b2"]
    b5: float = UA_DEFAULTS["b5"]
    a1: float = UA_DEFAULTS["a1"]
    a2: float = UA_DEFAULTS["a2"]
    a5: float = UA_DEFAULTS["a5"]
    st_sh: float = UA_DEFAULTS["st_sh"]
    filt_cutoff: float = UA_DEFAULTS["filtcutoff"]
    cn1: float = math.inf
    cn2: float = -math.inf


GONZALEZ_FACTOR = 0.2  # UnsteadyAero's offset on √f_c (its Eqn 1.40 with FLookup)
FC_LIMIT = (1.0 + GONZALEZ_FACTOR) ** 2


def steady_coefficients(alpha, cl, cd, ua: UaParameters, mach=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d) of UnsteadyAero's steady state (UA_Mod 3, FLookup) at angles α (rad) where the
    table gives cl, cd, at relative Mach number `mach` (0 ≤ M < 1); broadcasts."""
    a, l, d, m = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, cl, cd, mach)))
    if np.any(~np.isfinite(m)) or np.any(m < 0.0) or np.any(m >= 1.0):
        raise ModelError(f"UA steady state: Mach number must be in [0, 1), got {np.max(m):g}")
    cnc = ua.c_nalpha / np.sqrt(1.0 - m * m)
    ae = (a - ua.alpha0 + math.pi) % (2.0 * math.pi) - math.pi
    sa, ca = np.sin(a), np.cos(a)
    cn_tab = l * ca + (d - ua.cd0) * sa
    lin = cnc * ae
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(lin) > 1e-12, cn_tab / lin, 0.0)
    f = np.minimum((2.0 * np.sqrt(np.maximum(ratio, 0.0)) - 1.0) ** 2, 1.0)
    cn = np.where(f < 1.0, cn_tab, lin)
    cc_tab = l * sa - (d - ua.cd0) * ca
    pot = lin * np.tan(a)
    with np.errstate(divide="ignore", invalid="ignore"):
        fc = np.where((np.abs(a) > 1e-12) & (np.abs(pot) > 1e-15),
                      np.minimum(FC_LIMIT, (cc_tab / pot + GONZALEZ_FACTOR) ** 2), FC_LIMIT)
    cc = pot * (np.sqrt(fc) - GONZALEZ_FACTOR)
    return cn * ca + cc * sa, cn * sa - cc * ca + ua.cd0




def station_coefficients(polars, ua: Sequence[UaParameters], r, tip_radius: float, tip_mach: float,
                         grid) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d), each (stations, grid.size): the steady state of each station's polar on the α
    grid (rad) at the Mach number tip_mach·r/R of its rotational speed."""
    r = np.asarray(r, dtype=float)
    if len(ua) != r.size or len(polars) != r.size:
        raise ModelError(f"UA steady state: {len(ua)} UA constant sets and {len(polars)} polars for {r.size} stations")
    if not (math.isfinite(tip_mach) and 0.0 <= tip_mach < 1.0) or not tip_radius > 0.0:
        raise ModelError(f"UA steady state: tip Mach number {tip_mach!r} must be in [0, 1)")
    grid = np.asarray(grid, dtype=float)
    cl = np.empty((r.size, grid.size))
    cd = np.empty((r.size, grid.size))
    for i, (p, u) in enumerate(zip(polars, ua)):
        mach = min(tip_mach * r[i] / tip_radius, 0.99)
        cl[i], cd[i] = steady_coefficients(grid, np.interp(grid, p.alpha, p.cl), np.interp(grid, p.alpha, p.cd), u, mach)
    return cl, cd
