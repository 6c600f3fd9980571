"""The paper's rotor aerodynamics: aligned-rotor BEM tables, thrust scaled by cos² of the yaw error.

Its loads are computed by the rotor-speed models' `loads` (fixed_tsr, free_speed), which read the
aligned tables; the kernel places the force at the aerodynamic centre shifted by a·R·sin(yaw error)
(a_shift) along the wind or the axis (thrust_direction). This file declares it for the registry.
"""
from __future__ import annotations

from furl_twin.fields import make
from furl_twin.model.component import Component

NAME = "cos2"
CODE = 0
FIELDS = (
    make("a_shift", "rotor", "-", "Paper's a: lateral shift of the rotor's aerodynamic centre, a·R·sin(yaw error) (0.5 = flat plate).", 0.15, lo=0.0, hi=0.5),
    make("thrust_direction", "rotor", "-", "Direction of the rotor force: 'wind' (reproduces the paper's L4 results) or 'axis' (the paper's Eq. 24, normal to the rotor plane).",
       "wind", kind="choice", choices=("wind", "axis")),
)
COMPONENT = Component("rotor_aero", NAME, CODE, 'the paper: aligned-rotor BEM tables, thrust scaled by cos² of the yaw error, centre shifted by a_shift', FIELDS)
