"""Rotor at its operating tip-speed ratio (the paper's policy).

Ω = λ V / R follows the free-stream speed; the aligned thrust F⁰ = ½ρπR² C_T(λ) V² comes from the
BEM tables and the paper's cos² law scales it with the yaw error (Eq. 24).
"""
from __future__ import annotations

import math

from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.tables import AIND, CQ, CT, lookup

NAME = "fixed_tsr"
CODE = 0
FIELDS = (
    make("tsr", "rotor", "-", "Operating tip-speed ratio for rotor_model 'fixed_tsr'.", 6.0, lo=0.5, hi=20.0),
)
TSR = P.ROTOR_MODEL_ARGS  # where the kernel reads tsr
COMPONENT = Component("rotor_model", NAME, CODE, "the paper's policy: the rotor at its operating tip-speed ratio", FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def loads(speed, v_axial, cos_err, omega, radius, tsr, rho, scale, j_rot, gen_torque, T, t0, dt, n):
    """(thrust N, aero torque N·m, mean axial induction, rotor speed rad/s, d(omega)/dt)."""
    area = math.pi * radius * radius
    c2 = cos_err * cos_err
    q = 0.5 * rho * area * speed * speed * scale
    thrust = q * lookup(T, CT, t0, dt, n, tsr) * c2
    torque = q * radius * lookup(T, CQ, t0, dt, n, tsr) * c2
    return thrust, torque, lookup(T, AIND, t0, dt, n, tsr), tsr * speed / radius, 0.0
