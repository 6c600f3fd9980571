"""No generator: the rotor turns freely (zero torque)."""
from numba import njit

from furl_twin.model.component import Component

NAME = "none"
CODE = 0
FIELDS = ()
COMPONENT = Component("generator_model", NAME, CODE, 'the rotor turns freely (zero torque)', FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def generator_torque(p, T, omega):
    """The generator contract (furl_twin.model.dispatch): no torque."""
    return 0.0
