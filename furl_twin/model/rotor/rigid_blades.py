"""Rigid blades (blade_flap 'rigid' of rotor_aero 'skewed_bem'): the hub takes the rigid-blade BEM loads.

The blade contract (furl_twin.model.dispatch): `blade_loads(p, T, the table cell (n, k, k2, fu, fv, fm)
of tables.at2m, dynamic pressure q, R, the axial wind's sign, the rigid loads (thrust, in-plane
forces f1, f2 and moments m1, m2 along ê₁, ê₂, the moments' blade-asymmetry parts m1a, m2a), the
skewed rotor's yaw gains (wake, asymmetry), ê₁, ê₂ (3 each), Ω, yaw rate, whether a shear acts and
its moments dm1, dm2)` ->
the hub force (3) N and moment (3) N·m about the apex in N; `disk_yaw_rate(yaw rate)` the yaw
rate the disk's own yaw damping sees.
"""
from __future__ import annotations

from numba import njit

from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME = "rigid"
CODE = 0
COMPONENT = Component("blade_flap", NAME, CODE, "they do not flap: the hub takes the rigid-blade BEM loads")


@njit(cache=True, fastmath=True, error_model="numpy")
def blade_loads(p, T, cell, q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, gw, ga, e1, e2, om, yaw_rate, sheared,
                dm1, dm2):
    """The rigid loads along â, ê₁, ê₂; the yaw (vertical) moment's skewed-wake and blade-asymmetry
    parts each with its gain; the shear's moments added."""
    ax, ay, az = p[P.RAX], p[P.RAX + 1], p[P.RAX + 2]
    e1x, e1y, e1z = e1
    e2x, e2y, e2z = e2
    fx = thrust * ax + f1 * e1x + f2 * e2x
    fy = thrust * ay + f1 * e1y + f2 * e2y
    fz = thrust * az + f1 * e1z + f2 * e2z
    mx = m1 * e1x + m2 * e2x
    my = m1 * e1y + m2 * e2y
    mz_asym = m1a * e1z + m2a * e2z
    mz = gw * (m1 * e1z + m2 * e2z - mz_asym) + ga * mz_asym
    if sheared:
        mx, my, mz = mx + dm1 * e1x + dm2 * e2x, my + dm1 * e1y + dm2 * e2y, mz + dm1 * e1z + dm2 * e2z
    return fx, fy, fz, mx, my, mz


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_yaw_rate(thd):
    """The yaw rate the disk's own yaw damping sees: the nacelle's."""
    return thd
