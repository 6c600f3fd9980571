"""The paper's rotor aerodynamics: aligned-rotor BEM tables, thrust scaled by cos² of the yaw error.

Its loads are computed by the rotor-speed models' `loads` (fixed_tsr, free_speed), which read the
aligned tables; the kernel places the force at the aerodynamic centre shifted by a·R·sin(yaw error)
(a_shift) along the wind or the axis (thrust_direction). This file declares it for the registry.
"""
from __future__ import annotations

from furl_twin.model.component import Component

NAME = "cos2"
CODE = 0
FIELDS = ("a_shift", "thrust_direction")
COMPONENT = Component("rotor_aero", NAME, CODE, FIELDS)
