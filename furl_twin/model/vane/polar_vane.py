"""Tail vane lift and drag from a full-range polar, at the vane's relative wind.

The relative wind u (wind at the vane, after the wake deficit, minus the vane's own velocity) is
projected on the plane normal to the vane span; α = atan2(u·n, u·c) with n = span × chord; lift
acts along span × û, drag along û, both with ½ρ|u|²A. Subtracting the vane's velocity is what
gives the aerodynamic damping the paper adds as a θ̇ term.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.tables import VANE_CD, VANE_CL, fast_atan2, lookup

NAME = "polar"
CODE = 0


def _aero_damping(v: dict, g, wind: float, furl) -> np.ndarray:
    """The vane's aerodynamic damping matrix on (yaw, furl) at wind `wind`, at furl angles `furl` (rad):
    ½ρVA·2π·(u_i·u_j), u the vane centre's velocity per unit yaw and furl rate (a flat plate's lift
    slope on the whole rate-induced velocity: an upper bound for the physics step's stability limit)."""
    q = 0.5 * v["rho"] * wind * v["vane_area"] * v["vane_lift_scale"] * 2.0 * math.pi
    z = np.array([0.0, 0.0, 1.0])
    out = []
    for psi in furl:
        ac = g.tail_at(psi)[1]
        u = np.array([np.cross(z, ac), np.cross(g.furl_axis, ac - g.hinge)])
        out.append(q * (u @ u.T))
    return np.array(out)


# its fields are the config's vane section (furl_twin.schema): the polar feeds the kernel's tables
COMPONENT = Component("vane_model", NAME, CODE, "lift and drag from the vane polar at the relative wind",
                      aero_damping=_aero_damping)


@njit(cache=True, fastmath=True, error_model="numpy")
def force(ux, uy, uz, cx, cy, cz, sx, sy, sz, rho, area, scale, T, a0, da, n):
    """Vane force (N frame) and angle of attack for relative wind u, chord c, span s."""
    us = ux * sx + uy * sy + uz * sz
    px, py, pz = ux - us * sx, uy - us * sy, uz - us * sz
    nx, ny, nz = sy * cz - sz * cy, sz * cx - sx * cz, sx * cy - sy * cx
    alpha = fast_atan2(px * nx + py * ny + pz * nz, px * cx + py * cy + pz * cz)
    umag = math.sqrt(px * px + py * py + pz * pz)
    cl = lookup(T, VANE_CL, a0, da, n, alpha)
    cd = lookup(T, VANE_CD, a0, da, n, alpha)
    q = 0.5 * rho * area * scale * umag
    lx, ly, lz = sy * pz - sz * py, sz * px - sx * pz, sx * py - sy * px
    return q * (cl * lx + cd * px), q * (cl * ly + cd * py), q * (cl * lz + cd * pz), alpha


@njit(cache=True, fastmath=True, error_model="numpy")
def vane_force(p, T, ux, uy, uz, cx, cy, cz, sx, sy, sz):
    """The vane contract (furl_twin.model.dispatch): `force` with the turbine's vane and its polar."""
    return force(ux, uy, uz, cx, cy, cz, sx, sy, sz, p[P.RHO], p[P.VANE_AREA], p[P.VANE_SCALE], T,
                 p[P.VANE_A0], p[P.VANE_DA], int(p[P.VANE_N]))
