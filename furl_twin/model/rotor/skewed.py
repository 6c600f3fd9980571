"""Rotor loads in yawed, tilted and skewed inflow from the skewed-BEM hub-load tables.

The wind at the hub, V (nacelle frame, vertical part included), against the shaft axis â
(downwind, shaft tilt included) gives the skew χ₀ = angle(V, â), the in-plane direction
ê₁ = (V − (V·â)â)/|…| and ê₂ = â × ê₁; λ = |Ω|R/|V| and χ₀ index the tables of
furl_twin.model.rotor.skew_bem (bilinear; with UnsteadyAero's steady state also the tip Mach
number |Ω|R/a, linear between the tables' slabs), which return the whole hub load: thrust along â,
in-plane forces along ê₁, ê₂, the shaft torque and the in-plane moments about the apex. A wind
from behind (V·â < 0) pushes the other way with the same coefficients, as in free_speed. Beyond
the table's last λ the coefficients are held and scaled with the tip speed, as in free_speed.
Rotor speed: a DOF (J_rot Ω̇ = Q_aero − Q_gen) or, with rotor_model 'fixed_tsr', Ω = λ_op|V·â|/R.
"""
from __future__ import annotations

import math

from numba import njit

from furl_twin.model import params as P
from furl_twin.fields import make
from furl_twin.model.component import Component
from furl_twin.model.rotor import disk, fixed_tsr, free_speed
from furl_twin.model.tables import (SK_A, SK_F1, SK_F2, SK_FLAP, SK_FX, SK_M1, SK_M1_ASYM, SK_M2, SK_M2_ASYM, SK_MX,
                                    SK_N, SKEW, at2m, cell2, fast_atan2)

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
       "rigid", kind="choice", live=False),
)
# where the kernel reads the gains (the redistribution factor and blade_flap feed the tables and the code slot)
GAIN_WAKE, GAIN_ASYM, GAIN_FORCE = P.ROTOR_AERO_ARGS, P.ROTOR_AERO_ARGS + 1, P.ROTOR_AERO_ARGS + 2
COMPONENT = Component("rotor_aero", NAME, CODE,
                      "BEM resolved over azimuth in skewed inflow with AeroDyn's skewed-wake correction: thrust, "
                      "in-plane forces, torque and moments from yaw, shaft tilt and upflow", FIELDS, (),
                      lambda v: (v["skew_yaw_gain_wake"], v["skew_yaw_gain_asymmetry"], v["skew_inplane_force_gain"]))
# how the blades answer the 1P loads of the skewed rotor (`flap` below): not at all, or on a spring hinge
FLAP_RIGID = 0
FLAP_SPRING_HINGE = 1
RIGID = Component("blade_flap", "rigid", FLAP_RIGID, "they do not flap: the hub takes the rigid-blade BEM loads")
SPRING_HINGE = Component("blade_flap", "spring_hinge", FLAP_SPRING_HINGE,
                         "each blade flaps as a rigid body on a spring hinge at the apex, at the rotating frequency of "
                         "the blade's first flap mode with its centrifugal stiffening; the 1P flapping, a harmonic "
                         "balance with the Lock number's aerodynamic damping and the yaw rate's gyroscopic forcing, "
                         "tilts the thrust, turns and scales the in-plane hub moments, and damps yaw", (
        make("blade_flap_inertia", "rotor", "kg·m²", "blade_flap 'spring_hinge': one blade's flap inertia about the apex, ∫m r² dr.", 1.0, lo=1e-4, hi=1e6),
        make("blade_flap_frequency", "rotor", "Hz", "blade_flap 'spring_hinge': the blade's first flap natural frequency at rest (ElastoDyn mode 1: ∫EI φ''² / ∫m φ²).", 1.0, lo=0.01, hi=100.0),
        make("blade_flap_centrifugal", "rotor", "-", "blade_flap 'spring_hinge': centrifugal stiffening of the first flap mode, K_cf/M (rotating frequency² = this·Ω² + frequency at rest²; 1 for a hinge at the apex).", 1.0, lo=1.0, hi=3.0),
        make("blade_lock_number", "rotor", "-", "blade_flap 'spring_hinge': Lock number γ = 8πρ∫c r³ dr / inertia (lift slope 2π); the flap's aerodynamic damping is γ·inertia·Ω/8.", 1.0, lo=0.0, hi=50.0),
        make("blade_flap_damping_ratio", "rotor", "-", "blade_flap 'spring_hinge': structural damping of the first flap mode, fraction of critical at rest (ElastoDyn BldFlDmp(1)/100).", 0.0, lo=0.0, hi=1.0),
        make("blade_flap_aero_damping", "rotor", "-", "blade_flap 'spring_hinge': the flap's aerodynamic damping: 'lock' the Lock number's γI_bΩ/8 (induction held, lift slope 2π); 'resolved' that times the skewed BEM's own ratio at the rotor's λ and skew with every element's induction re-solved at the flap rate, as AeroDyn re-solves it each step (skew_bem.flap_damping_ratios, 0.6-0.8 where the SWRT runs).",
             "lock", kind="choice", choices=("lock", "resolved"), live=False),
                         ), (), lambda v: (
                             v["blade_flap_inertia"], (2.0 * math.pi * v["blade_flap_frequency"]) ** 2, v["blade_flap_centrifugal"],
                             v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0,
                             2.0 * v["blade_flap_damping_ratio"] * v["blade_flap_inertia"] * 2.0 * math.pi * v["blade_flap_frequency"],
                             1.0 if v["blade_flap_aero_damping"] == "resolved" else 0.0))
# where `flap` reads them: inertia I_b, ω₀², centrifugal K_cf/M, Lock damping γI_b/8, structural 2ζI_bω₀,
# whether the Lock damping takes the tables' re-solved ratio
FLAP_IB, FLAP_W0SQ, FLAP_CF, FLAP_DAMP, FLAP_CS, FLAP_RESOLVED = range(P.FLAP_ARGS, P.FLAP_ARGS + 6)
COMPONENTS = (COMPONENT, RIGID, SPRING_HINGE)


@njit(cache=True, fastmath=True, error_model="numpy")
def hub_loads(p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius):
    """The rotor-aerodynamics contract (furl_twin.model.dispatch; arguments and results as
    cos2.hub_loads): `loads` in the wind relative to the hub, whose apex moves with the yaw rate
    (θ̇ ẑ × r_c); the hub force acts at the apex, the in-plane moments on the nacelle, the shaft
    torque's generator reaction too (disk.yaw_terms). The disk's yaw damping keeps only its turning
    part ¼R²|ê|² (the apex's translation is in the inflow); flapping blades carry it in their loads."""
    flapping = p[P.FLAP_MODEL] == FLAP_SPRING_HINGE
    c_disk = disk.thrust_slope(p, T, v_axial, om) * p[P.YAW_ARM2_DISK] if flapping else 0.0
    thrust, torque, a_ind, om_now, omd, fx, fy, fz, mx, my, mz = loads(
        wnx + thd * rcy, wny - thd * rcx, wz, om, gen, thd, c_disk, p, T)
    q_rot = rcx * fy - rcy * fx + mz + disk.yaw_terms(p, T, v_axial, om_now, 0.0 if flapping else thd, gen, torque,
                                                      P.YAW_ARM2_DISK)
    return thrust, torque, a_ind, om_now, omd, fx, fy, fz, q_rot


@njit(cache=True, fastmath=True, error_model="numpy")
def loads(vx, vy, vz, omega, gen_torque, yaw_rate, yaw_damping, p, T):
    """(thrust N, torque N·m, induction, Ω rad/s, dΩ/dt, force (3) N, moment (3) N·m about the apex,
    without the shaft torque) for wind (vx, vy, vz) m/s in the nacelle frame. yaw_rate (rad/s) and
    yaw_damping (N·m·s/rad, the disk's aerodynamic yaw damping) are used by the flapping blades only."""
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
    if p[P.ROTOR_MODEL] == fixed_tsr.CODE:
        om = p[fixed_tsr.TSR] * abs(vn) / radius
    else:
        om = omega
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
    fx = thrust * ax + f1 * e1x + f2 * e2x
    fy = thrust * ay + f1 * e1y + f2 * e2y
    fz = thrust * az + f1 * e1z + f2 * e2z
    mx = m1 * e1x + m2 * e2x
    my = m1 * e1y + m2 * e2y
    m1a, m2a = q * radius * cm1a, q * radius * cm2a
    omd = 0.0 if p[P.ROTOR_MODEL] == fixed_tsr.CODE else (torque - gen_torque) / p[free_speed.J_ROT]
    if p[P.FLAP_MODEL] == FLAP_SPRING_HINGE and om != 0.0:
        gw, ga = p[GAIN_WAKE], p[GAIN_ASYM]
        m1, m2 = gw * (m1 - m1a) + ga * m1a, gw * (m2 - m2a) + ga * m2a
        ratio = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_FLAP, SK_N) if p[FLAP_RESOLVED] != 0.0 else 1.0
        fx, fy, fz, mx, my, mz = flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, om, yaw_rate,
                                      yaw_damping, p, ratio)
        return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz
    # the yaw (vertical) part: skewed-wake and blade-asymmetry parts, each with its gain
    mz_asym = m1a * e1z + m2a * e2z
    mz = p[GAIN_WAKE] * (m1 * e1z + m2 * e2z - mz_asym) + p[GAIN_ASYM] * mz_asym
    return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz


@njit(cache=True, fastmath=True, error_model="numpy")
def flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, omega, yaw_rate, yaw_damping, p, damp_ratio=1.0):
    """Hub force and in-plane moment (nacelle frame) of blades that flap on a spring hinge at the
    apex, from the rigid-blade loads (thrust, in-plane forces f1, f2 and moments m1, m2 along
    ê₁, ê₂) and the nacelle's yaw rate.

    Quasi-steady 1P harmonic balance of I_b(β̈ + Ω²β) + K_β β = M_aero(ψ) − C β̇ − 2Ω I_b (ω·ẑ_b),
    ψ counted in the sense of rotation, K_β = I_b(κ − 1)Ω² + I_b ω₀² (κ: centrifugal stiffening,
    ω₀: the flap frequency at rest), C = r γ I_b Ω/8 + 2ζ I_b ω₀ (Lock number γ, r = damp_ratio its
    re-solved share; structural damping ζ of critical at rest, as ElastoDyn's), ω = θ̇ ẑ. The rigid moment
    M enters as a 1P flap moment, per blade (2/B) ŝ × M, ŝ the spin axis; the disk's own aerodynamic
    yaw damping (−c θ̇ ẑ_ip) with it. The tip-path plane tilt β (β(ψ) = β·ẑ_b(ψ)) is
    (K F + C Ω ŝ × F)/(K² + C²Ω²); the hub takes the spring moment −(B/2) K ŝ × β, and the thrust
    follows the tip-path plane: −T β in the plane (half from the blades' slope, half from the
    inflow angle that the flap rate turns)."""
    ax, ay, az = p[P.RAX], p[P.RAX + 1], p[P.RAX + 2]
    s = 1.0 if omega > 0.0 else -1.0
    sx, sy, sz = s * ax, s * ay, s * az
    w = abs(omega)
    ib = p[FLAP_IB]
    kb = ib * ((p[FLAP_CF] - 1.0) * w * w + p[FLAP_W0SQ])
    cd = (damp_ratio * p[FLAP_DAMP] * w + p[FLAP_CS]) * w
    nb = p[P.NBLADES]
    # rigid in-plane moment with the disk's yaw damping; ẑ_ip = ẑ − (ẑ·â)â
    zx, zy, zz = -az * ax, -az * ay, 1.0 - az * az
    mx = m1 * e1x + m2 * e2x - yaw_damping * yaw_rate * zx
    my = m1 * e1y + m2 * e2y - yaw_damping * yaw_rate * zy
    mz = m1 * e1z + m2 * e2z - yaw_damping * yaw_rate * zz
    # generalized 1P flap forcing (a vector in the disk plane)
    g = 2.0 / nb
    gyro = 2.0 * w * ib * yaw_rate
    fgx = g * (sy * mz - sz * my) - gyro * zx
    fgy = g * (sz * mx - sx * mz) - gyro * zy
    fgz = g * (sx * my - sy * mx) - gyro * zz
    den = kb * kb + cd * cd
    bx = (kb * fgx + cd * (sy * fgz - sz * fgy)) / den
    by = (kb * fgy + cd * (sz * fgx - sx * fgz)) / den
    bz = (kb * fgz + cd * (sx * fgy - sy * fgx)) / den
    h = -0.5 * nb * kb
    tx = h * (sy * bz - sz * by)
    ty = h * (sz * bx - sx * bz)
    tz = h * (sx * by - sy * bx)
    tilt = -thrust
    fx = thrust * ax + f1 * e1x + f2 * e2x + tilt * bx
    fy = thrust * ay + f1 * e1y + f2 * e2y + tilt * by
    fz = thrust * az + f1 * e1z + f2 * e2z + tilt * bz
    return fx, fy, fz, tx, ty, tz
