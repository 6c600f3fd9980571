"""Generator models: torque (and shaft power) from generator speed.

Each module declares itself (NAME, CODE, FIELDS, COMPONENT: furl_twin.model.component) and has the
kind's numba function `generator_torque(p, T, omega) -> N·m` on the rotor shaft at rotor speed
omega (furl_twin.model.dispatch).
"""
