"""Rotor speed as a degree of freedom: J_rot Ω̇ = Q_aero − gear·Q_gen(gear·Ω).

The rotor sees the wind component along its axis, V_n = V cos(yaw error) (the momentum form of the
paper's cos² law); λ = ΩR/V_n indexes the BEM tables. A wind from behind (V_n < 0) pushes the
other way with the same coefficients.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.tables import AIND, CQ, CT, lookup

NAME = "free_speed"
CODE = 1
FIELDS = (
    make("J_rot", "rotor", "kg·m²", "Rotor + generator inertia about the shaft (low-speed side), for 'free_speed'.", 1.0, lo=1e-3, hi=1e6),
)
J_ROT = P.ROTOR_MODEL_ARGS  # where the kernel reads J_rot


def _speed_damping(v: dict, tables, wind: float) -> tuple[float, float, str]:
    """The rotor's inertia and the aligned rotor's largest |∂Q_aero/∂Ω| at wind `wind`, ½ρπR⁴V·max|dC_Q/dλ|
    (the tables' rotor_tsr, rotor_cq), for the physics step's stability limit."""
    aero = 0.0
    if tables.rotor_tsr.size > 1:
        slope = np.abs(np.gradient(tables.rotor_cq, tables.rotor_tsr)).max()
        aero = 0.5 * v["rho"] * math.pi * v["R"] ** 4 * wind * v["thrust_scale"] * float(slope)
    return v["J_rot"], aero, "J_rot"


COMPONENT = Component("rotor_model", NAME, CODE, 'rotor speed a DOF driven by aerodynamic and generator torque', FIELDS,
                      dofs=("rotor_speed",), speed_damping=_speed_damping)

# the rotor-speed contract (furl_twin.model.dispatch): as fixed_tsr's


@njit(cache=True, fastmath=True, error_model="numpy")
def aligned_loads(speed, v_axial, cos_err, omega, radius, p, gen_torque, T, t0, dt, n):
    """(thrust N, aero torque N·m, mean axial induction, rotor speed rad/s, d(omega)/dt) of the aligned
    BEM tables at the axial wind and the rotor's own speed."""
    rho, scale, j_rot = p[P.RHO], p[P.THRUST_SCALE], p[J_ROT]
    vn = abs(v_axial)
    area = math.pi * radius * radius
    tmax = t0 + dt * (n - 1)
    if vn * tmax > abs(omega) * radius:
        lam = abs(omega) * radius / vn
        q = 0.5 * rho * area * vn * vn * scale
        c_t = lookup(T, CT, t0, dt, n, lam)
        c_q = lookup(T, CQ, t0, dt, n, lam)
    else:
        # beyond the table (tip speed >> wind): coefficients scale as 1/λ² at the last entry
        vt = abs(omega) * radius / tmax
        q = 0.5 * rho * area * vt * vt * scale
        lam = tmax
        c_t = T[CT, n - 1]
        c_q = T[CQ, n - 1]
    sgn = 1.0 if v_axial >= 0.0 else -1.0
    thrust = sgn * q * c_t
    torque = sgn * q * radius * c_q
    return thrust, torque, lookup(T, AIND, t0, dt, n, lam), omega, (torque - gen_torque) / j_rot


@njit(cache=True, fastmath=True, error_model="numpy")
def rotor_speed(p, v_axial, omega, radius):
    """The rotor speed (rad/s): its own, a state."""
    return omega


@njit(cache=True, fastmath=True, error_model="numpy")
def speed_rate(p, torque, gen_torque):
    """dΩ/dt = (Q_aero − Q_gen)/J_rot."""
    return (torque - gen_torque) / p[J_ROT]


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_tsr(p, omega, vn, radius):
    """The tip-speed ratio at which the disk's ∂T/∂V is read: |Ω|R/vn (vn = |V·â| > 0)."""
    return abs(omega) * radius / vn


@njit(cache=True, fastmath=True, error_model="numpy")
def reaction_torque(gen_torque, torque):
    """The torque that holds the rotor and reacts on a tilted shaft: the generator's."""
    return gen_torque


@njit(cache=True, fastmath=True, error_model="numpy")
def constrain(x, dx):
    """After a step: nothing, the speed is a DOF."""
    return None
