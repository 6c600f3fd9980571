"""Layout of the per-turbine parameter vector the numba kernel reads.

`pack(values, geometry, dt)` turns validated config values (furl_twin.schema) and the geometry into
one float64 row; a batch of turbines is a 2-D array of such rows. Each name below is an index, a
plain module-level int that numba compiles in as a constant.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.model.geometry import Geometry

# scalar slots, in row order (a new one: append it and raise NSCALAR)
NSCALAR = 50
(RHO, G, MT, JOT, JGY, R, THRUST_SCALE, VANE_AREA, VANE_SCALE,
 PSI_LO, PSI_UP, K_LO, K_UP, C_LO, C_UP, PSI_LO_D, PSI_UP_D, PRELOAD,
 B1, B2, MC1, MC2, STATIC, STICK, ROTOR_MODEL, WAKE_MODEL, GEN_MODEL, AC_OFF, DT,
 VANE_A0, VANE_DA, VANE_N, TSR0, DTSR, TSR_N, YAW_ARM2,
 ROTOR_AERO, SK_TSR0, SK_DTSR, SK_TSR_N, SK_CHI0, SK_DCHI, SK_CHI_N,
 YAW_ARM2_DISK, FLAP_MODEL, NBLADES, VANE_MODEL,
 SK_MACH_N, SK_MACH_K, SK_MACH_U0) = range(NSCALAR)
# SK_MACH_*: the skewed-BEM tables' tip-Mach slabs: their number, and u = |Ω|R·K − U0 the slab
# coordinate (K = 1/(speed of sound · Mach step), U0 = first Mach / step)
# then, per model choice, NARGS slots for the chosen model's own parameters (Component.args: its
# numeric fields in declared order unless it packs its own); each model reads them at its
# choice's base, e.g. the parabolic wake its wake_depth at WAKE_ARGS + 0
NARGS = 14
(ROTOR_MODEL_ARGS, ROTOR_AERO_ARGS, FLAP_ARGS, WAKE_ARGS, GEN_ARGS, VANE_ARGS) = range(NSCALAR, NSCALAR + 6 * NARGS, NARGS)
NMODEL = NSCALAR + 6 * NARGS
# 3-vectors after them, 3 slots each: points and axes; each tail vector split as par, perp, k × perp
(RC, RAX, HINGE, K, T_PAR, T_PERP, T_KX, V_PAR, V_PERP, V_KX,
 C_PAR, C_PERP, C_KX, S_PAR, S_PERP, S_KX) = range(NMODEL, NMODEL + 3 * 16, 3)
NP = S_KX + 3
#: per model choice: the slot carrying the chosen model's kernel code (furl_twin.model.registry)
#: and the base of its own parameters
MODEL_SLOTS = {"rotor_model": ROTOR_MODEL, "rotor_aero": ROTOR_AERO, "blade_flap": FLAP_MODEL,
               "wake_model": WAKE_MODEL, "generator_model": GEN_MODEL, "vane_model": VANE_MODEL}
ARGS = {"rotor_model": ROTOR_MODEL_ARGS, "rotor_aero": ROTOR_AERO_ARGS, "blade_flap": FLAP_ARGS,
        "wake_model": WAKE_ARGS, "generator_model": GEN_ARGS, "vane_model": VANE_ARGS}


def _split(k: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parts of v parallel and normal to k, and k × normal part: v(ψ) = par + cos ψ perp + sin ψ kx."""
    par = (v @ k) * k
    perp = v - par
    return par, perp, np.cross(k, perp)


def pack(v: dict, g: Geometry, dt: float, grids: tuple[float, ...] = (0.0, 1.0, 1.0, 0.0, 1.0, 1.0)) -> np.ndarray:
    """One parameter row from validated values `v`, geometry `g` and the turbine's table grids
    (vane alpha0, dalpha, n, tsr0, dtsr, n); a model's own tables' grids are its kernel_tables'
    (written over the row by the twin)."""
    from furl_twin.model import registry  # the registry imports the models, which import this module

    p = np.zeros(NP)
    d = math.radians
    p[RHO], p[G], p[MT], p[JOT], p[JGY] = v["rho"], v["g"], v["MT"], v["J_ot"], v["J_gy"]
    p[R] = v["R"]
    p[THRUST_SCALE] = v["thrust_scale"]
    p[VANE_AREA], p[VANE_SCALE] = v["vane_area"], v["vane_lift_scale"]
    p[PSI_LO], p[PSI_UP] = d(v["furl_lower_deg"]), d(v["furl_upper_deg"])
    p[K_LO], p[K_UP], p[C_LO], p[C_UP] = v["k_lower"], v["k_upper"], v["c_lower"], v["c_upper"]
    lo_d = v["furl_lower_damper_deg"]
    up_d = v["furl_upper_damper_deg"]
    p[PSI_LO_D] = d(v["furl_lower_deg"] if lo_d is None else lo_d)
    p[PSI_UP_D] = d(v["furl_upper_deg"] if up_d is None else up_d)
    p[PRELOAD] = v["furl_preload"]
    p[B1], p[B2], p[MC1], p[MC2] = v["yaw_viscous"], v["furl_viscous"], v["yaw_coulomb"], v["furl_coulomb"]
    p[STATIC], p[STICK] = v["static_ratio"], v["stick_rate"]
    for choice, slot in MODEL_SLOTS.items():
        model = registry.component(choice, v[choice])
        p[slot] = model.code
        args = model.args(v)
        p[ARGS[choice]:ARGS[choice] + len(args)] = args
    p[AC_OFF] = g.ac_offset
    p[DT] = dt
    p[VANE_A0:TSR_N + 1] = grids
    p[NBLADES] = v["n_blades"]
    # moment arm² of the rotor disk's axial motion under yaw rate: (r_c·ê)² + ¼R²|ê|², ê = â × ẑ
    ex, ey = g.rotor_axis[1], -g.rotor_axis[0]
    re = g.rotor_center[0] * ex + g.rotor_center[1] * ey
    p[YAW_ARM2] = re * re + 0.25 * v["R"] ** 2 * (ex * ex + ey * ey)
    # the disk's own turning part alone: the skewed BEM sees the apex's translation in its inflow
    p[YAW_ARM2_DISK] = 0.25 * v["R"] ** 2 * (ex * ex + ey * ey)
    k = g.furl_axis
    p[RC:RC + 3], p[RAX:RAX + 3], p[HINGE:HINGE + 3], p[K:K + 3] = g.rotor_center, g.rotor_axis, g.hinge, k
    for base, vec in ((T_PAR, g.tail_cm - g.hinge), (V_PAR, g.vane_ac - g.hinge), (C_PAR, g.vane_chord), (S_PAR, g.vane_span)):
        par, perp, kx = _split(k, vec)
        p[base:base + 3], p[base + 3:base + 6], p[base + 6:base + 9] = par, perp, kx
    return p
