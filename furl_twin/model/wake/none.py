"""No wake: the vane sees the free stream."""
from numba import njit

from furl_twin.model.component import Component

NAME = "none"
CODE = 0
FIELDS = ()
COMPONENT = Component("wake_model", NAME, CODE, 'the vane sees the free stream', FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def wake_deficit(p, vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind):
    """The wake contract (furl_twin.model.dispatch): no deficit."""
    return 0.0
