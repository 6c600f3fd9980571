"""No generator: the rotor turns freely (zero torque, zero power)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

NAME = "none"
FIELDS = ()


@dataclass(frozen=True)
class NoGeneratorParams:
    """No parameters."""

    def arrays(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(speed, torque, efficiency) with the types every model's `outputs` takes; unused here."""
        return np.zeros(2), np.zeros(2), 1.0


@njit(cache=True)
def outputs(omega_gen, speed, torque, efficiency):
    """(0 torque, 0 power) whatever the speed."""
    return 0.0, 0.0
