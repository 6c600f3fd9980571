"""What every rotor-aerodynamics model adds to the yaw moment besides its own loads: the disk's
aerodynamic yaw damping and the shaft-torque reaction on a tilted shaft.

A disk moving axially under yaw rate sees its axial wind change, −(∂T/∂V)|_Ω · arm² · θ̇ (∂T/∂V from
the aligned BEM tables; arm² is the model's moment arm² of that motion, see lagrange), and the
torque that holds the rotor reacts on the nacelle, Q_gen·(â·ẑ) (rotation positive about the
downwind shaft axis, as in OpenFAST; the rotor-speed model says which torque holds it: its
`reaction_torque`).
"""
from __future__ import annotations

import math

from numba import njit

from furl_twin.model import dispatch, params as P
from furl_twin.model.tables import CTV, lookup


@njit(cache=True, fastmath=True, error_model="numpy")
def thrust_slope(p, T, v_axial, omega):
    """∂T/∂V (N·s/m) of the aligned rotor at this axial wind and rotor speed (0 if it would be < 0)."""
    radius = p[P.R]
    vn = abs(v_axial)
    if vn <= 1e-6:
        return 0.0
    lam = dispatch.disk_tsr(p[P.ROTOR_MODEL], p, omega, vn, radius)
    ctv = lookup(T, CTV, p[P.TSR0], p[P.DTSR], int(p[P.TSR_N]), lam)
    dtdv = 0.5 * p[P.RHO] * math.pi * radius * radius * p[P.THRUST_SCALE] * vn * ctv
    return dtdv if dtdv > 0.0 else 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def yaw_terms(p, T, v_axial, omega, thd, gen, torque, arm2_slot):
    """Yaw moment of the rotor's own yaw motion (aerodynamic damping, its moment arm² in slot `arm2_slot` of p) and of the
    shaft-torque reaction on a tilted shaft."""
    az = p[P.RAX + 2]
    m = az * dispatch.reaction_torque(p[P.ROTOR_MODEL], gen, torque)
    if thd != 0.0:
        dtdv = thrust_slope(p, T, v_axial, omega)
        if dtdv > 0.0:
            m -= dtdv * p[arm2_slot] * thd
    return m
