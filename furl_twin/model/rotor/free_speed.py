"""Rotor speed as a degree of freedom: J_rot Ω̇ = Q_aero − gear·Q_gen(gear·Ω).

The rotor sees the wind component along its axis, V_n = V cos(yaw error) (the momentum form of the
paper's cos² law); λ = ΩR/V_n indexes the BEM tables. A wind from behind (V_n < 0) pushes the
other way with the same coefficients.
"""
from __future__ import annotations

import math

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
COMPONENT = Component("rotor_model", NAME, CODE, 'rotor speed a DOF driven by aerodynamic and generator torque', FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def loads(speed, v_axial, cos_err, omega, radius, tsr, rho, scale, j_rot, gen_torque, T, t0, dt, n):
    """(thrust N, aero torque N·m, mean axial induction, rotor speed rad/s, d(omega)/dt)."""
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
