"""No wake: the vane sees the free stream."""
from numba import njit

NAME = "none"
FIELDS = ()


@njit(cache=True)
def deficit(vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind, depth, width):
    return 0.0
