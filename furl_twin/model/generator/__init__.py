"""Generator models: torque (and electrical power) from generator speed.

Each module has NAME, FIELDS (the config fields it reads), a parameters dataclass and one
numba function `outputs(omega_gen, speed, torque, efficiency) -> (torque N·m, electrical power W)`
with the same signature in every module, so the kernel can switch on GEN_MODEL. Speeds and
torques are on the generator (high-speed) shaft; the kernel applies the gear ratio.
"""
