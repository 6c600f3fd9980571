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

# the rotor-speed contract (furl_twin.model.dispatch): aligned_loads, rotor_speed, speed_rate, disk_tsr,
# reaction_torque, constrain


@njit(cache=True, fastmath=True, error_model="numpy")
def aligned_loads(speed, v_axial, cos_err, omega, radius, p, gen_torque, T, t0, dt, n):
    """(thrust N, aero torque N·m, mean axial induction, rotor speed rad/s, d(omega)/dt) of the aligned
    BEM tables at the free-stream speed, scaled by cos² of the yaw error."""
    tsr, rho, scale = p[TSR], p[P.RHO], p[P.THRUST_SCALE]
    area = math.pi * radius * radius
    c2 = cos_err * cos_err
    q = 0.5 * rho * area * speed * speed * scale
    thrust = q * lookup(T, CT, t0, dt, n, tsr) * c2
    torque = q * radius * lookup(T, CQ, t0, dt, n, tsr) * c2
    return thrust, torque, lookup(T, AIND, t0, dt, n, tsr), tsr * speed / radius, 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def rotor_speed(p, v_axial, omega, radius):
    """The rotor speed (rad/s) the skewed rotor runs at: λ_op|V·â|/R."""
    return p[TSR] * abs(v_axial) / radius


@njit(cache=True, fastmath=True, error_model="numpy")
def speed_rate(p, torque, gen_torque):
    """dΩ/dt: none, the speed follows the wind."""
    return 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_tsr(p, omega, vn, radius):
    """The tip-speed ratio at which the disk's ∂T/∂V is read: the operating one."""
    return p[TSR]


@njit(cache=True, fastmath=True, error_model="numpy")
def reaction_torque(gen_torque, torque):
    """The torque that holds the rotor and reacts on a tilted shaft: the aerodynamic one."""
    return torque


@njit(cache=True, fastmath=True, error_model="numpy")
def constrain(x, dx):
    """After a step: the speed is no DOF but the one at the step's start (the azimuth rate dx[5])."""
    x[4] = dx[5]
