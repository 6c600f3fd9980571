"""Generator models: torque (and shaft power) from generator speed.

Each module declares itself (NAME, CODE, FIELDS, COMPONENT: furl_twin.model.component); a model
that computes has one numba function `outputs(omega_gen, speed, torque) -> (torque N·m, power W)`,
which the kernel calls for its GEN_MODEL code ('none' is a declaration: the kernel writes zero).
Speeds and torques are on the generator (high-speed) shaft; the kernel applies the gear ratio.
"""
