"""No wake: the vane sees the free stream (the kernel's deficit is b = 0 for this model).

A deficit function returning 0 would be the uniform contract, but calling it changes how the
compiler contracts the kernel's floating-point sums (results move in the 15th digit), so the
kernel writes the zero itself.
"""
from furl_twin.model.component import Component

NAME = "none"
CODE = 0
FIELDS = ()
COMPONENT = Component("wake_model", NAME, CODE, 'the vane sees the free stream', FIELDS, ("wake_deficit",))
