"""Paper's parabolic near wake (Eqs. 37-45): the deficit b at the vane, U_vane = V (1 - b).

The wake is a paraboloid whose base is the rotor disk projected along the wind (half-widths
R|cos(yaw error)| across, R vertically), swept downwind. Its centre-line deficit is
K = wake_depth · 2a (a: the rotor's mean axial induction from BEM), capped at 0.95.
"""
from __future__ import annotations

from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME = "parabolic"
CODE = 1
FIELDS = (
    make("wake_depth", "wake", "-", "Centre-line deficit K as a multiple of 2·a (a: the rotor's mean axial induction from BEM); K is capped at 0.95.", 1.0, lo=0.0, hi=2.0),
    make("wake_width", "wake", "-", "Wake half-width as a multiple of the projected rotor radius.", 1.0, lo=0.2, hi=2.0),
)
DEPTH, WIDTH = P.WAKE_ARGS, P.WAKE_ARGS + 1  # wake_depth, wake_width
COMPONENT = Component("wake_model", NAME, CODE, 'paper Eqs. 37-45', FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def deficit(vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind, depth, width):
    """Deficit b at point v for wind unit vector u (N frame), rotor centre rc and in-plane lateral axis lat."""
    dx, dy, dz = vx - rcx, vy - rcy, vz - rcz
    if dx * ux + dy * uy <= 0.0:
        return 0.0
    # lateral unit vector normal to the wind, horizontal: (-uy, ux)
    xl = -dx * uy + dy * ux
    half = width * radius * abs(-lat_x * uy + lat_y * ux)
    hz = width * radius
    if half <= 1e-9:
        return 0.0
    e = (xl / half) ** 2 + (dz / hz) ** 2
    if e >= 1.0:
        return 0.0
    k = depth * 2.0 * a_ind
    if k > 0.95:
        k = 0.95
    if k < 0.0:
        k = 0.0
    return k * (1.0 - e)


@njit(cache=True, fastmath=True, error_model="numpy")
def wake_deficit(p, vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind):
    """The wake contract (furl_twin.model.dispatch): `deficit` with this model's own parameters."""
    return deficit(vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind, p[DEPTH], p[WIDTH])
