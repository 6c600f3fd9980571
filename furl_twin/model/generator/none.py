"""No generator: the rotor turns freely (zero torque).

As for the wake model 'none' (furl_twin.model.wake.none), the kernel writes the zero itself and
calls nothing, so that the compiled kernel, and its results to the last bit, stay as they were.
"""
from furl_twin.model.component import Component

NAME = "none"
CODE = 0
FIELDS = ()
COMPONENT = Component("generator_model", NAME, CODE, 'the rotor turns freely (zero torque)', FIELDS, ("generator_torque",))
