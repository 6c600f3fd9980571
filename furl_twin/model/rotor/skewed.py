"""Rotor loads in yawed, tilted and skewed inflow from the skewed-BEM hub-load tables.

The wind at the hub, V (nacelle frame, vertical part included), against the shaft axis â
(downwind, shaft tilt included) gives the skew χ₀ = angle(V, â), the in-plane direction
ê₁ = (V − (V·â)â)/|…| and ê₂ = â × ê₁; λ = |Ω|R/|V| and χ₀ index the tables of
furl_twin.model.rotor.skew_bem (bilinear), which return the whole hub load: thrust along â,
in-plane forces along ê₁, ê₂, the shaft torque and the in-plane moments about the apex. A wind
from behind (V·â < 0) pushes the other way with the same coefficients, as in free_speed. Beyond
the table's last λ the coefficients are held and scaled with the tip speed, as in free_speed.
Rotor speed: a DOF (J_rot Ω̇ = Q_aero − Q_gen) or, with rotor_model 'fixed_tsr', Ω = λ_op|V·â|/R.
"""
from __future__ import annotations

import math

from numba import njit

from furl_twin.model import params as P
from furl_twin.model.tables import (SK_A, SK_F1, SK_F2, SK_FX, SK_M1, SK_M1_ASYM, SK_M2, SK_M2_ASYM, SK_MX, SK_N, SKEW,
                                    at2, cell2, fast_atan2)

NAME = "skewed_bem"
FIELDS = ("R", "J_rot", "gear_ratio", "thrust_scale", "skew_redistribution_factor", "skew_yaw_gain_wake",
          "skew_yaw_gain_asymmetry", "skew_inplane_force_gain")


@njit(cache=True, fastmath=True, error_model="numpy")
def loads(vx, vy, vz, omega, gen_torque, p, T):
    """(thrust N, torque N·m, induction, Ω rad/s, dΩ/dt, force (3) N, moment (3) N·m about the apex,
    without the shaft torque) for wind (vx, vy, vz) m/s in the nacelle frame."""
    ax, ay, az = p[P.RAX], p[P.RAX + 1], p[P.RAX + 2]
    radius = p[P.R]
    vn = vx * ax + vy * ay + vz * az
    px, py, pz = vx - vn * ax, vy - vn * ay, vz - vn * az
    vip = math.sqrt(px * px + py * py + pz * pz)
    speed = math.sqrt(vn * vn + vip * vip)
    if vip > 1e-9:
        e1x, e1y, e1z = px / vip, py / vip, pz / vip
    else:
        # any in-plane direction: the in-plane coefficients vanish at zero skew
        e1x, e1y, e1z = -ay, ax, 0.0
        nn = math.sqrt(e1x * e1x + e1y * e1y)
        if nn < 1e-12:
            e1x, e1y, nn = 1.0, 0.0, 1.0
        e1x, e1y = e1x / nn, e1y / nn
    e2x, e2y, e2z = ay * e1z - az * e1y, az * e1x - ax * e1z, ax * e1y - ay * e1x
    sgn = 1.0 if vn >= 0.0 else -1.0
    chi = fast_atan2(vip, abs(vn))
    if p[P.ROTOR_MODEL] == 0.0:
        om = p[P.TSR] * abs(vn) / radius
    else:
        om = omega
    t0, dt, n = p[P.SK_TSR0], p[P.SK_DTSR], int(p[P.SK_TSR_N])
    c0, dc, m = p[P.SK_CHI0], p[P.SK_DCHI], int(p[P.SK_CHI_N])
    tmax = t0 + dt * (n - 1)
    scale = p[P.THRUST_SCALE]
    if speed * tmax > abs(om) * radius:
        lam = abs(om) * radius / speed if speed > 0.0 else 0.0
        q = 0.5 * p[P.RHO] * math.pi * radius * radius * speed * speed * scale
    else:
        vt = abs(om) * radius / tmax
        lam = tmax
        q = 0.5 * p[P.RHO] * math.pi * radius * radius * vt * vt * scale
    k, fu, fv = cell2(t0, dt, n, c0, dc, m, lam, chi)
    cfx = at2(T, SKEW, n, k, fu, fv, SK_FX, SK_N)
    cf1 = at2(T, SKEW, n, k, fu, fv, SK_F1, SK_N)
    cf2 = at2(T, SKEW, n, k, fu, fv, SK_F2, SK_N)
    cmx = at2(T, SKEW, n, k, fu, fv, SK_MX, SK_N)
    cm1 = at2(T, SKEW, n, k, fu, fv, SK_M1, SK_N)
    cm2 = at2(T, SKEW, n, k, fu, fv, SK_M2, SK_N)
    a_ind = at2(T, SKEW, n, k, fu, fv, SK_A, SK_N)
    cm1a = at2(T, SKEW, n, k, fu, fv, SK_M1_ASYM, SK_N)
    cm2a = at2(T, SKEW, n, k, fu, fv, SK_M2_ASYM, SK_N)
    # a wind from behind mirrors the axial parts; the in-plane parts keep their frame
    thrust = sgn * q * cfx
    torque = sgn * q * radius * cmx
    f1, f2 = q * cf1 * p[P.SK_GAIN_FORCE], q * cf2 * p[P.SK_GAIN_FORCE]
    m1, m2 = q * radius * cm1, q * radius * cm2
    fx = thrust * ax + f1 * e1x + f2 * e2x
    fy = thrust * ay + f1 * e1y + f2 * e2y
    fz = thrust * az + f1 * e1z + f2 * e2z
    mx = m1 * e1x + m2 * e2x
    my = m1 * e1y + m2 * e2y
    # the yaw (vertical) part: skewed-wake and blade-asymmetry parts, each with its gain
    m1a, m2a = q * radius * cm1a, q * radius * cm2a
    mz_asym = m1a * e1z + m2a * e2z
    mz = p[P.SK_GAIN_WAKE] * (m1 * e1z + m2 * e2z - mz_asym) + p[P.SK_GAIN_ASYM] * mz_asym
    omd = 0.0 if p[P.ROTOR_MODEL] == 0.0 else (torque - gen_torque) / p[P.JROT]
    return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz
