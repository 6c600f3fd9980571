"""Rotor loads in yawed, tilted and skewed inflow from the skewed-BEM hub-load tables.

The wind at the hub, V (nacelle frame, vertical part included), against the shaft axis â
(downwind, shaft tilt included) gives the skew χ₀ = angle(V, â), the in-plane direction
ê₁ = (V − (V·â)â)/|…| and ê₂ = â × ê₁; λ = |Ω|R/|V| and χ₀ index the tables of
furl_twin.model.rotor.skew_bem (bilinear; with UnsteadyAero's steady state also the tip Mach
number |Ω|R/a, linear between the tables' slabs), which return the whole hub load: thrust along â,
in-plane forces along ê₁, ê₂, the shaft torque and the in-plane moments about the apex. A wind
from behind (V·â < 0) pushes the other way with the same coefficients, as in free_speed. Beyond
the table's last λ the coefficients are held and scaled with the tip speed, as in free_speed.
Rotor speed and its rate: the rotor-speed model's (`rotor_speed`, `speed_rate`); the blades'
answer to the loads: the blade model's (`blade_loads`: rigid_blades, spring_hinge).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from furl_twin.errors import ConfigError
from furl_twin.fields import make
from furl_twin.model import dispatch, params as P
from furl_twin.model.component import Component
from furl_twin.model.rotor import disk
from furl_twin.model.tables import (SK_A, SK_DF1, SK_F1, SK_F2, SK_FLAP, SK_FLAP_UA, SK_FX, SK_M1, SK_M1_ASYM, SK_M2,
                                    SK_M2_ASYM, SK_MN, SK_MX, SK_N, SK_SH1, SK_SH2, SKEW, at2m, cell2, fast_atan2,
                                    uniform_step)

NAME = "skewed_bem"
CODE = 1
FIELDS = (
    make("skew_redistribution_factor", "rotor", "-", "K of the Pitt/Peters skewed-wake redistribution a·[1 + K tan(χ/2)(r/R) cos β] for rotor_aero 'skewed_bem' (AeroDyn SkewRedistrFactor; 15π/32 by default; 0 turns it off).",
       15.0 * math.pi / 32.0, lo=0.0, hi=5.0, live=False, tables=True),
    make("skew_yaw_gain_wake", "rotor", "-", "rotor_aero 'skewed_bem': gain on the yaw part of the in-plane hub moment that the skewed-wake redistribution makes (1 = quasi-steady rigid-blade BEM; import-openfast --fit-hub-moments fits it to an OpenFAST run).",
       1.0, lo=0.0, hi=2.0),
    make("skew_yaw_gain_asymmetry", "rotor", "-", "rotor_aero 'skewed_bem': gain on the yaw part of the in-plane hub moment of the advancing/retreating blade asymmetry (1 = quasi-steady rigid-blade BEM; fitted as skew_yaw_gain_wake).",
       1.0, lo=0.0, hi=2.0),
    make("skew_inplane_force_gain", "rotor", "-", "rotor_aero 'skewed_bem': gain on the rotor's in-plane (side and vertical) hub force (1 = quasi-steady rigid-blade BEM; fitted as skew_yaw_gain_wake, to the hub's in-plane side force).",
       1.0, lo=0.0, hi=3.0),
    make("skew_airfoil_loads", "rotor", "-", "rotor_aero 'skewed_bem': the lift and drag that load the elements, the induction always solved with the polars (as AeroDyn's BEMT): 'table' the polars; 'ua_steady' the steady state of AeroDyn's unsteady airfoil model (UA_Mod 3 with FLookup, the airfoil files' own UA constants, each station at the Mach number Ωr/speed_of_sound; furl_twin.model.rotor.unsteady_airfoil); 'ua_cycle' that model run through the revolution's once-per-revolution cycle at ua_time_step, as AeroDyn runs it.",
       "table", kind="choice", choices=("table", "ua_steady", "ua_cycle"), live=False, tables=True),
    make("skew_end_nodes", "rotor", "-", "rotor_aero 'skewed_bem': blade stations where Prandtl's loss vanishes (the tip station with tip loss, the root with hub loss): 'loss' they carry what the loss leaves; 'aerodyn' as AeroDyn's BEMT (FixedInductions) their induction is held at a = 1, a′ = 0, so they carry the lift and drag of α = −θ at the rotational speed.",
       "loss", kind="choice", choices=("loss", "aerodyn"), live=False, tables=True),
    make("ua_time_step", "rotor", "s", "rotor_aero 'skewed_bem': the time step UnsteadyAero is run at with skew_airfoil_loads 'ua_cycle' (AeroDyn DTAero; its discrete lags follow it).",
       0.001, lo=1e-5, hi=0.05, live=False, tables=True),
    make("speed_of_sound", "rotor", "m/s", "rotor_aero 'skewed_bem': speed of sound for the airfoils' Mach number with skew_airfoil_loads 'ua_steady' (AeroDyn SpdSound).",
       335.0, lo=100.0, hi=2000.0, live=False, tables=True),
    make("blade_flap", "rotor", "-", "rotor_aero 'skewed_bem': how the blades answer the rotor's 1P loads",
       kind="choice", live=False),
)
# where the kernel reads the gains (the redistribution factor and blade_flap feed the tables and the code slot)
GAIN_WAKE, GAIN_ASYM, GAIN_FORCE = P.ROTOR_AERO_ARGS, P.ROTOR_AERO_ARGS + 1, P.ROTOR_AERO_ARGS + 2


def _flap_rows(coef: np.ndarray) -> np.ndarray:
    """The skewed-BEM coefficients with all tables.SK_N rows: tables built without the flap damping
    rows get the Lock number's (ratio 1) and, without UnsteadyAero's, the re-solved one in phase and
    nothing behind it; without the flap-mode load rows, the modal blades' static rows or the shear
    rows, none (no coning, no tangential load, no modal change, no load from shear)."""
    have = coef.shape[0]
    if have == SK_N:
        return coef
    if have not in (SK_FLAP, SK_FLAP_UA, SK_MN, SK_DF1, SK_SH1):
        raise ConfigError(f"skewed rotor tables: {have} coefficient rows, need {SK_FLAP}-{SK_N}")
    ones = np.ones((1,) + coef.shape[1:])
    if have < SK_MN:
        flap = coef[SK_FLAP:SK_FLAP + 1] if have == SK_FLAP_UA else ones
        coef = np.concatenate([coef[:SK_FLAP], flap, flap, 0.0 * ones])
    return np.concatenate([coef, np.zeros((SK_N - coef.shape[0],) + coef.shape[1:])])


def _kernel_tables(v: dict, tables) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """The hub-load tables (the spec's skew_tsr, skew_chi, skew_mach, skew_coef) as the kernel's SKEW row,
    each grid node's SK_N coefficients together, and their grids in the parameter row."""
    if not tables.skew_tsr.size:
        raise ConfigError(f"rotor.rotor_aero: {NAME!r} needs the skewed rotor tables (build the spec with io.config)")
    coef = _flap_rows(tables.skew_coef[:SK_N])
    mach = np.atleast_1d(np.asarray(tables.skew_mach, dtype=float))
    slabs = 1 if tables.skew_coef.ndim == 3 else tables.skew_coef.shape[1]
    if slabs != max(mach.size, 1):
        raise ConfigError(f"skewed rotor tables: {slabs} tip-Mach slabs for {mach.size} Mach numbers")
    slots = {P.SK_TSR0: float(tables.skew_tsr[0]), P.SK_DTSR: uniform_step(tables.skew_tsr, "skewed rotor tables"),
             P.SK_TSR_N: float(tables.skew_tsr.size), P.SK_CHI0: float(tables.skew_chi[0]),
             P.SK_DCHI: uniform_step(tables.skew_chi, "skewed rotor tables"), P.SK_CHI_N: float(tables.skew_chi.size),
             P.SK_MACH_N: float(slabs)}
    if slabs > 1:  # the slab coordinate u = |Ω|R·K − U0
        dm = uniform_step(mach, "skewed rotor tables")
        slots[P.SK_MACH_K] = 1.0 / (v["speed_of_sound"] * dm)
        slots[P.SK_MACH_U0] = float(mach[0]) / dm
    return {SKEW: np.ascontiguousarray(np.moveaxis(coef, 0, -1)).ravel()}, slots


COMPONENT = Component("rotor_aero", NAME, CODE,
                      "BEM resolved over azimuth in skewed inflow with AeroDyn's skewed-wake correction: thrust, "
                      "in-plane forces, torque and moments from yaw, shaft tilt and upflow", FIELDS,
                      lambda v: (v["skew_yaw_gain_wake"], v["skew_yaw_gain_asymmetry"], v["skew_inplane_force_gain"]),
                      table_sets=("skew_tables",), kernel_tables=_kernel_tables)


@njit(cache=True, fastmath=True, error_model="numpy")
def hub_loads(p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius,
              gnx, gny, gnz):
    """The rotor-aerodynamics contract (furl_twin.model.dispatch; arguments and results as
    cos2.hub_loads): `loads` in the wind relative to the hub, whose apex moves with the yaw rate
    (θ̇ ẑ × r_c), sheared across the disk by the in-plane gradient (gnx, gny, gnz) of its normal
    part; the hub force acts at the apex, the in-plane moments on the nacelle, the shaft
    torque's generator reaction too (disk.yaw_terms). The disk's yaw damping keeps only its turning
    part ¼R²|ê|² (the apex's translation is in the inflow); flapping blades carry it in their loads
    (the blade model's `disk_yaw_rate`, spring_hinge.flap)."""
    if gnx == 0.0 and gny == 0.0 and gnz == 0.0:  # uniform: `loads` compiled without its shear branches
        thrust, torque, a_ind, om_now, omd, fx, fy, fz, mx, my, mz = loads(
            wnx + thd * rcy, wny - thd * rcx, wz, om, gen, thd, p, T)
    else:
        thrust, torque, a_ind, om_now, omd, fx, fy, fz, mx, my, mz = loads(
            wnx + thd * rcy, wny - thd * rcx, wz, om, gen, thd, p, T, gnx, gny, gnz)
    thd_disk = dispatch.disk_yaw_rate(p[P.FLAP_MODEL], thd)
    q_rot = rcx * fy - rcy * fx + mz + disk.yaw_terms(p, T, v_axial, om_now, thd_disk, gen, torque, P.YAW_ARM2_DISK)
    return thrust, torque, a_ind, om_now, omd, fx, fy, fz, q_rot


@njit(cache=True, fastmath=True, error_model="numpy")
def loads(vx, vy, vz, omega, gen_torque, yaw_rate, p, T, gnx=0.0, gny=0.0, gnz=0.0):
    """(thrust N, torque N·m, induction, Ω rad/s, dΩ/dt, force (3) N, moment (3) N·m about the apex,
    without the shaft torque) for wind (vx, vy, vz) m/s in the nacelle frame, its normal part
    sheared across the disk by the gradient (gnx, gny, gnz) 1/s in the rotor plane (the shear rows
    SK_SH1, SK_SH2 at s_k = R g·ê_k/|V|, the rigid rotor's response, added to the rigid loads before
    the blades flap). yaw_rate (rad/s) is used by the flapping blades only."""
    ax, ay, az = p[P.RAX], p[P.RAX + 1], p[P.RAX + 2]
    radius = p[P.R]
    vn = vx * ax + vy * ay + vz * az
    px, py, pz = vx - vn * ax, vy - vn * ay, vz - vn * az
    vip = math.sqrt(px * px + py * py + pz * pz)
    speed = math.sqrt(vn * vn + vip * vip)
    if vip > 1e-9:
        e1x, e1y, e1z = px / vip, py / vip, pz / vip
    else:
        # any in-plane direction: the in-plane coefficients vanish at zero skew
        e1x, e1y, e1z = -ay, ax, 0.0
        nn = math.sqrt(e1x * e1x + e1y * e1y)
        if nn < 1e-12:
            e1x, e1y, nn = 1.0, 0.0, 1.0
        e1x, e1y = e1x / nn, e1y / nn
    e2x, e2y, e2z = ay * e1z - az * e1y, az * e1x - ax * e1z, ax * e1y - ay * e1x
    sgn = 1.0 if vn >= 0.0 else -1.0
    chi = fast_atan2(vip, abs(vn))
    om = dispatch.rotor_speed(p[P.ROTOR_MODEL], p, vn, omega, radius)
    t0, dt, n = p[P.SK_TSR0], p[P.SK_DTSR], int(p[P.SK_TSR_N])
    c0, dc, m = p[P.SK_CHI0], p[P.SK_DCHI], int(p[P.SK_CHI_N])
    tmax = t0 + dt * (n - 1)
    scale = p[P.THRUST_SCALE]
    if speed * tmax > abs(om) * radius:
        lam = abs(om) * radius / speed if speed > 0.0 else 0.0
        q = 0.5 * p[P.RHO] * math.pi * radius * radius * speed * speed * scale
    else:
        vt = abs(om) * radius / tmax
        lam = tmax
        q = 0.5 * p[P.RHO] * math.pi * radius * radius * vt * vt * scale
    k, fu, fv = cell2(t0, dt, n, c0, dc, m, lam, chi)
    k2, fm = k, 0.0
    nm = int(p[P.SK_MACH_N])
    if nm > 1:
        # the tip-Mach slabs (skew_airfoil_loads 'ua_steady'), linear in |Ω|R/speed of sound, clamped
        um = abs(om) * radius * p[P.SK_MACH_K] - p[P.SK_MACH_U0]
        um = min(max(um, 0.0), nm - 1.0)
        mi = min(int(um), nm - 2)
        fm = um - mi
        k += mi * n * m
        k2 = k + n * m
    cfx = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_FX, SK_N)
    cf1 = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_F1, SK_N)
    cf2 = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_F2, SK_N)
    cmx = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_MX, SK_N)
    cm1 = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_M1, SK_N)
    cm2 = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_M2, SK_N)
    a_ind = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_A, SK_N)
    cm1a = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_M1_ASYM, SK_N)
    cm2a = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_M2_ASYM, SK_N)
    # a wind from behind mirrors the axial parts; the in-plane parts keep their frame
    thrust = sgn * q * cfx
    torque = sgn * q * radius * cmx
    f1, f2 = q * cf1 * p[GAIN_FORCE], q * cf2 * p[GAIN_FORCE]
    m1, m2 = q * radius * cm1, q * radius * cm2
    # the rigid rotor's response to the shear (tabulated for a wind from ahead only)
    dm1 = dm2 = 0.0
    sheared = (gnx != 0.0 or gny != 0.0 or gnz != 0.0) and sgn > 0.0 and speed > 0.0
    if sheared:
        s1 = radius * (gnx * e1x + gny * e1y + gnz * e1z) / speed
        s2 = radius * (gnx * e2x + gny * e2y + gnz * e2z) / speed
        thrust += q * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1, SK_N)
                       + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2, SK_N))
        f1 += q * p[GAIN_FORCE] * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1 + 1, SK_N)
                                   + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2 + 1, SK_N))
        f2 += q * p[GAIN_FORCE] * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1 + 2, SK_N)
                                   + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2 + 2, SK_N))
        torque += q * radius * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1 + 3, SK_N)
                                + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2 + 3, SK_N))
        dm1 = q * radius * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1 + 4, SK_N)
                            + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2 + 4, SK_N))
        dm2 = q * radius * (s1 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH1 + 5, SK_N)
                            + s2 * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_SH2 + 5, SK_N))
    m1a, m2a = q * radius * cm1a, q * radius * cm2a
    omd = dispatch.speed_rate(p[P.ROTOR_MODEL], p, torque, gen_torque)
    fx, fy, fz, mx, my, mz = dispatch.blade_loads(
        p[P.FLAP_MODEL], p, T, (n, k, k2, fu, fv, fm), q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, p[GAIN_WAKE],
        p[GAIN_ASYM], (e1x, e1y, e1z), (e2x, e2y, e2z), om, yaw_rate, sheared, dm1, dm2)
    return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz
