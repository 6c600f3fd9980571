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
from furl_twin.model.tables import (SK_A, SK_C1, SK_C2, SK_DF1, SK_DF2, SK_DM1, SK_DM2, SK_F1, SK_F2, SK_FLAP,
                                    SK_FLAP_UA, SK_FLAP_UA_Q, SK_FX, SK_M1, SK_M1_ASYM, SK_M2, SK_M2_ASYM, SK_MN, SK_MX,
                                    SK_N, SK_SH1, SK_SH2, SK_T1, SK_T2, SKEW, at2m, cell2,
                                    fast_atan2)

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
                         "the blade's first flap mode with its centrifugal stiffening (and the spin softening of a "
                         "mode pitched into the rotor plane); the 1P flapping, a harmonic balance with the blades' "
                         "aerodynamic damping (and UnsteadyAero's lag on it) and the yaw rate's gyroscopic forcing, "
                         "tilts the thrust, turns and scales the in-plane hub moments, and damps yaw; the mode "
                         "shape's own integrals scale the hinge's terms", (
        make("blade_flap_inertia", "rotor", "kg·m²", "blade_flap 'spring_hinge': one blade's flap inertia about the apex, ∫m r² dr.", 1.0, lo=1e-4, hi=1e6),
        make("blade_flap_frequency", "rotor", "Hz", "blade_flap 'spring_hinge': the blade's first flap natural frequency at rest (ElastoDyn mode 1: ∫EI φ''² / ∫m φ²).", 1.0, lo=0.01, hi=100.0),
        make("blade_flap_centrifugal", "rotor", "-", "blade_flap 'spring_hinge': centrifugal stiffening of the first flap mode, K_cf/M (rotating frequency² = this·Ω² + frequency at rest²; 1 for a hinge at the apex).", 1.0, lo=1.0, hi=3.0),
        make("blade_lock_number", "rotor", "-", "blade_flap 'spring_hinge': Lock number γ = 8πρ∫c r³ dr / inertia (lift slope 2π); the flap's aerodynamic damping is γ·inertia·Ω/8.", 1.0, lo=0.0, hi=50.0),
        make("blade_flap_damping_ratio", "rotor", "-", "blade_flap 'spring_hinge': structural damping of the first flap mode, fraction of critical at rest (ElastoDyn BldFlDmp(1)/100).", 0.0, lo=0.0, hi=1.0),
        make("blade_flap_aero_damping", "rotor", "-", "blade_flap 'spring_hinge': the flap's aerodynamic damping: 'lock' the Lock number's γI_bΩ/8 (induction held, lift slope 2π); 'resolved' that times the skewed BEM's own ratio at the rotor's λ and skew with every element's induction re-solved at the flap rate, as AeroDyn re-solves it each step (skew_bem.flap_damping_ratios, 0.6-0.8 where the SWRT runs); 'ua' the same with the elements loaded by UnsteadyAero through the revolution (needs skew_airfoil_loads 'ua_cycle'), whose lag leaves a damping a few per cent lower and an aerodynamic flap stiffness (skew_bem.flap_ua_ratios).",
             "lock", kind="choice", choices=("lock", "resolved", "ua"), live=False),
        make("blade_flap_axis_deg", "rotor", "deg", "blade_flap 'spring_hinge': angle of the flap mode's motion from the shaft axis towards the rotor plane (ElastoDyn: the blade pitch plus the structural twist, which its mode shapes turn with); its in-plane share sin² of it softens the rotating mode by that times Ω².", 0.0, lo=-45.0, hi=45.0),
        make("blade_flap_shape_damping", "rotor", "-", "blade_flap 'spring_hinge': the mode shape φ's aerodynamic damping per generalized mass against the hinge's, (∫c r φ² dr/∫m φ² dr)/(∫c r³ dr/∫m r² dr) (1 for a hinge at the apex).", 1.0, lo=0.1, hi=10.0),
        make("blade_flap_shape_gyro", "rotor", "-", "blade_flap 'spring_hinge': the share of the yaw rate's gyroscopic forcing that the mode passes to the hub against the hinge's, ∫m r φ dr·∫c r² φ dr/(∫m r² dr·∫c r φ² dr) (1 for a hinge at the apex).", 1.0, lo=0.1, hi=10.0),
        make("blade_flap_shape_load", "rotor", "-", "blade_flap 'spring_hinge': the same share of the rigid blades' 1P aerodynamic moment, loaded as c r²: ∫c r² φ dr·∫c r² φ dr/(∫c r³ dr·∫c r φ² dr) (1 for a hinge at the apex).", 1.0, lo=0.1, hi=10.0),
        make("blade_flap_first_moment", "rotor", "kg·m", "blade_flap 'spring_hinge': one blade's first mass moment about the apex, ∫m r dr: with a mode pitched into the rotor plane (blade_flap_axis_deg) the blade's weight loads it once per revolution (0: the weight does not load the flap).", 0.0, lo=0.0, hi=1e6),
        make("blade_flap_shape_gravity", "rotor", "-", "blade_flap 'spring_hinge': the share of the blade's weight that the mode passes to the hub against the hinge's, ∫m φ dr·∫c r² φ dr/(∫m r dr·∫c r φ² dr) (1 for a hinge at the apex).", 1.0, lo=0.1, hi=10.0),
        make("blade_flap_shape_coning", "rotor", "-", "blade_flap 'spring_hinge': the mode's coning slope against the hinge's where the coned elements load the hub, its static deflection per hinge angle (∫c r² φ dr/∫m φ² dr)/(∫c r³ dr/∫m r² dr) times the c r²-weighted slope ∫c r² φ' dr/∫c r² dr (a cantilever's outer blade slopes more than its chord line; 1 for a hinge at the apex).", 1.0, lo=0.1, hi=10.0),
        make("blade_flap_coning", "rotor", "-", "blade_flap 'spring_hinge': the blades' steady coning under their mean flap moment (skew_bem MN over the hinge's static stiffness I_b Ω² + K_β), whose elements then take the in-plane wind along the blade as normal inflow, a 1P load in skewed flow (skew_bem.coning_moments); false: the blades flap about the unconed disk. With blade_flap_static 'modes' the modal tables carry it instead (and the pitched mode's tangential loads).", True, kind="bool", live=False),
        make("blade_flap_static", "rotor", "-", "blade_flap 'spring_hinge': where the blades' steady response to the rotor's aerodynamic loads comes from: 'hinge' the spring hinge's harmonic balance (with its coning and pitched-mode terms); 'modes' tables of ElastoDyn's blade modes (blade_modes_file: both flap modes, linearized, UnsteadyAero through the revolution, modal_blade.static_tables), the hinge then adding only what the blades' weight and the yaw rate make.",
             "hinge", kind="choice", choices=("hinge", "modes"), live=False, tables=True),
        make("blade_modes_file", "rotor", "-", "blade_flap_static 'modes': the ElastoDyn blade file (BldFl1Sh, BldFl2Sh, BMassDen, FlpStff, …) relative to the config file; 'none' for none.", "none", kind="path", live=False, tables=True),
        make("blade_modes_nodes", "rotor", "-", "blade_flap_static 'modes': the equal blade elements ElastoDyn integrates its modes over (BldNodes).", 17, lo=2, hi=500, kind="int", live=False, tables=True),
                         ), (), lambda v: (
                             v["blade_flap_inertia"], (2.0 * math.pi * v["blade_flap_frequency"]) ** 2, v["blade_flap_centrifugal"],
                             v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0,
                             2.0 * v["blade_flap_damping_ratio"] * v["blade_flap_inertia"] * 2.0 * math.pi * v["blade_flap_frequency"],
                             float(("lock", "resolved", "ua").index(v["blade_flap_aero_damping"])),
                             math.sin(math.radians(v["blade_flap_axis_deg"])) ** 2, v["blade_flap_shape_damping"],
                             v["blade_flap_shape_gyro"], v["blade_flap_shape_load"],
                             math.sin(math.radians(v["blade_flap_axis_deg"])),
                             v["blade_flap_first_moment"] * v["blade_flap_shape_gravity"],
                             float(v["blade_flap_coning"]) * v["blade_flap_shape_coning"],
                             float(v["blade_flap_static"] == "modes")))
# where `flap` reads them: inertia I_b, ω₀², centrifugal K_cf/M, Lock damping γI_b/8, structural 2ζI_bω₀,
# the aerodynamic damping's source (0 Lock, 1 re-solved, 2 UnsteadyAero), sin² of the mode's axis, the
# mode shape's damping, gyroscopic and load shares, sin of the mode's axis, the weight's first moment
# times its share, the coning's share (0: off), 1 where the steady response is the modal tables'
(FLAP_IB, FLAP_W0SQ, FLAP_CF, FLAP_DAMP, FLAP_CS, FLAP_SOURCE, FLAP_SOFT, FLAP_SD, FLAP_SG,
 FLAP_SL, FLAP_SIN, FLAP_GRAV, FLAP_CONE, FLAP_STATIC) = range(P.FLAP_ARGS, P.FLAP_ARGS + 14)
COMPONENTS = (COMPONENT, RIGID, SPRING_HINGE)


@njit(cache=True, fastmath=True, error_model="numpy")
def hub_loads(p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius,
              gnx, gny, gnz):
    """The rotor-aerodynamics contract (furl_twin.model.dispatch; arguments and results as
    cos2.hub_loads): `loads` in the wind relative to the hub, whose apex moves with the yaw rate
    (θ̇ ẑ × r_c), sheared across the disk by the in-plane gradient (gnx, gny, gnz) of its normal
    part; the hub force acts at the apex, the in-plane moments on the nacelle, the shaft
    torque's generator reaction too (disk.yaw_terms). The disk's yaw damping keeps only its turning
    part ¼R²|ê|² (the apex's translation is in the inflow); flapping blades carry it in their loads
    (`flap`, from the blades' own flap damping)."""
    flapping = p[P.FLAP_MODEL] == FLAP_SPRING_HINGE
    if gnx == 0.0 and gny == 0.0 and gnz == 0.0:  # uniform: `loads` compiled without its shear branches
        thrust, torque, a_ind, om_now, omd, fx, fy, fz, mx, my, mz = loads(
            wnx + thd * rcy, wny - thd * rcx, wz, om, gen, thd, p, T)
    else:
        thrust, torque, a_ind, om_now, omd, fx, fy, fz, mx, my, mz = loads(
            wnx + thd * rcy, wny - thd * rcx, wz, om, gen, thd, p, T, gnx, gny, gnz)
    q_rot = rcx * fy - rcy * fx + mz + disk.yaw_terms(p, T, v_axial, om_now, 0.0 if flapping else thd, gen, torque,
                                                      P.YAW_ARM2_DISK)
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
        source = p[FLAP_SOURCE]
        ratio, lag = 1.0, 0.0
        if source == 1.0:
            ratio = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_FLAP, SK_N)
        elif source == 2.0:
            ratio = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_FLAP_UA, SK_N)
            lag = at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_FLAP_UA_Q, SK_N)
        # the flap mode's own loads, read only where they act (a coning share, a pitched mode); with the
        # modal tables their steady change to the in-plane loads instead
        mn = t1 = t2 = c1 = c2 = 0.0
        static = (0.0, 0.0, 0.0, 0.0)
        if p[FLAP_STATIC] != 0.0:
            static = (q * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DF1, SK_N),
                      q * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DF2, SK_N),
                      q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DM1, SK_N),
                      q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DM2, SK_N))
        else:
            if p[FLAP_CONE] != 0.0:
                mn = sgn * q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_MN, SK_N)
                c1 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_C1, SK_N)
                c2 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_C2, SK_N)
            if p[FLAP_SIN] != 0.0:
                t1 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_T1, SK_N)
                t2 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_T2, SK_N)
        mode = (mn, t1, t2, c1, c2)
        if sheared:
            fx, fy, fz, mx, my, mz = flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, om, yaw_rate, p,
                                          ratio, lag, mode, static, (dm1, dm2))
        else:
            fx, fy, fz, mx, my, mz = flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, om, yaw_rate, p,
                                          ratio, lag, mode, static)
        return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz
    # the yaw (vertical) part: skewed-wake and blade-asymmetry parts, each with its gain
    mz_asym = m1a * e1z + m2a * e2z
    mz = p[GAIN_WAKE] * (m1 * e1z + m2 * e2z - mz_asym) + p[GAIN_ASYM] * mz_asym
    if sheared:
        mx, my, mz = mx + dm1 * e1x + dm2 * e2x, my + dm1 * e1y + dm2 * e2y, mz + dm1 * e1z + dm2 * e2z
    return thrust, torque, a_ind, om, omd, fx, fy, fz, mx, my, mz


@njit(cache=True, fastmath=True, error_model="numpy")
def flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, omega, yaw_rate, p, damp_ratio=1.0, damp_lag=0.0,
         mode=(0.0, 0.0, 0.0, 0.0, 0.0), static=(0.0, 0.0, 0.0, 0.0), shear=(0.0, 0.0)):
    """Hub force and in-plane moment (nacelle frame) of blades that flap on a spring hinge at the
    apex, from the rigid-blade loads (thrust, in-plane forces f1, f2 and moments m1, m2 along
    ê₁, ê₂) and the nacelle's yaw rate.

    Quasi-steady 1P harmonic balance of I_b(β̈ + Ω²β) + K_β β = M_aero(ψ) − C(β̇ − u) − 2Ω I_b (ω·ẑ_b),
    ψ counted in the sense of rotation, K_β = I_b(κ − 1 − sin²ϑ)Ω² + I_b ω₀² (κ: centrifugal stiffening,
    ϑ: the mode's axis off the shaft, whose in-plane share spins soft; ω₀: the flap frequency at rest),
    ω = θ̇ ẑ, u the flap rate the yaw rate gives the blade (θ̇ ẑ_ip·ẑ_b cos). C = C_a + 2ζ I_b ω₀:
    the aerodynamic C_a = r γ I_b Ω/8 (Lock number γ, r = damp_ratio its re-solved share), and with
    UnsteadyAero a lagging part r_q γ I_b Ω/8 (r_q = damp_lag) that acts as a stiffness Ω C_q; ζ the
    structural damping of critical at rest, as ElastoDyn's. The rigid moment M enters as a 1P flap
    moment, per blade (2/B) ŝ × M, ŝ the spin axis; with it the rigid disk's yaw damping from the same
    aerodynamics, −(B/2)θ̇(C_a ẑ_ip + C_q ŝ × ẑ_ip). The tip-path plane tilt β (β(ψ) = β·ẑ_b(ψ)) is
    (K F + C Ω ŝ × F)/(K² + C²Ω²); the hub takes the root's spring and structural damper, the
    moment −(B/2) ŝ × (K_β β − 2ζI_bω₀Ω ŝ × β) (the aerodynamic damping and lag act on the blade), and the
    thrust follows the tip-path plane: −T β in the plane (half from the blades' slope, half from the
    inflow angle that the flap rate turns). For the blade's own mode shape the flap takes shares
    s_l of M and s_g of the gyroscopic forcing (F = s_l F_M + s_g F_g) and the hub the rest rigidly,
    its aerodynamic damping per mass scaled by s_d (all 1 for a hinge at the apex).

    `mode` = (M̄, T₁, T₂, C₁, C₂) N·m: the rotor's mean flap moment, its 1P tangential moment along
    ê₁, ê₂ and its in-plane moments per radian of coning (skew_bem MN, T1, T2, coning_moments). The
    blades cone by β₀ = (M̄/B)/(I_bΩ² + K_β) (with blade_flap_coning) and the rigid moment takes
    s_c β₀(C₁ê₁ + C₂ê₂), s_c the mode's coning slope against the hinge's. A mode pitched by ϑ into the rotor plane moves along â cos ϑ + t̂ sin ϑ
    (t̂ = ŝ × ẑ_b, the blade's motion), so the blade's weight and the 1P tangential loads load it:
    F_w = s sin ϑ S (g⃗ × ŝ) (S the first moment times its share, s the sense of rotation) and
    F_t = s sin ϑ s_l (2/B)(T × ŝ); a rigid rotor passes neither to the hub (they turn about the shaft
    and cancel over the blades), so the hub takes the root's spring less them: what the flapping they
    drive makes the air push back.

    With blade_flap_static 'modes' the blades' steady response to the rigid loads is not the hinge's:
    `static` = (ΔF₁, ΔF₂, ΔM₁, ΔM₂) N, N·m, the modal tables' change to the rigid in-plane force and
    moment (modal_blade.static_tables), is added to the rigid loads, and the hinge takes only the
    forcing of the yaw rate and the weight (`mode` then holds no coning and no tangential load).
    `shear` = (M₁, M₂) N·m, the rigid rotor's 1P moment from a wind sheared across the disk (no
    modal table holds it): part of the rigid moment M the hinge answers, with the modal tables too."""
    ax, ay, az = p[P.RAX], p[P.RAX + 1], p[P.RAX + 2]
    s = 1.0 if omega > 0.0 else -1.0
    sx, sy, sz = s * ax, s * ay, s * az
    w = abs(omega)
    ib = p[FLAP_IB]
    nb = p[P.NBLADES]
    lock = p[FLAP_DAMP] * w
    c_a, c_q = damp_ratio * lock, damp_lag * lock
    k_s = ib * ((p[FLAP_CF] - 1.0 - p[FLAP_SOFT]) * w * w + p[FLAP_W0SQ])
    kb = k_s + p[FLAP_SD] * c_q * w
    cd = (p[FLAP_SD] * c_a + p[FLAP_CS]) * w
    # ẑ_ip = ẑ − (ẑ·â)â and ŝ × ẑ_ip; the rigid in-plane moment with the disk's own yaw damping
    zx, zy, zz = -az * ax, -az * ay, 1.0 - az * az
    qx, qy, qz = sy * zz - sz * zy, sz * zx - sx * zz, sx * zy - sy * zx
    hd = 0.5 * nb * yaw_rate
    cone = p[FLAP_CONE] * mode[0] / (nb * (ib * w * w + k_s))
    c1, c2 = m1 + cone * mode[3], m2 + cone * mode[4]
    modal = p[FLAP_STATIC] != 0.0
    sheared = shear[0] != 0.0 or shear[1] != 0.0
    if modal:
        mx = -hd * (c_a * zx + c_q * qx)
        my = -hd * (c_a * zy + c_q * qy)
        mz = -hd * (c_a * zz + c_q * qz)
        if sheared:
            mx += shear[0] * e1x + shear[1] * e2x
            my += shear[0] * e1y + shear[1] * e2y
            mz += shear[0] * e1z + shear[1] * e2z
    else:
        if sheared:
            c1, c2 = c1 + shear[0], c2 + shear[1]
        mx = c1 * e1x + c2 * e2x - hd * (c_a * zx + c_q * qx)
        my = c1 * e1y + c2 * e2y - hd * (c_a * zy + c_q * qy)
        mz = c1 * e1z + c2 * e2z - hd * (c_a * zz + c_q * qz)
    # generalized 1P flap forcing (vectors in the disk plane): aerodynamic and gyroscopic
    g = 2.0 / nb
    lx, ly, lz = g * (sy * mz - sz * my), g * (sz * mx - sx * mz), g * (sx * my - sy * mx)
    gyro = 2.0 * w * ib * yaw_rate
    sl, sg = p[FLAP_SL], p[FLAP_SG]
    # the pitched mode's in-plane share: the weight (g⃗ = −g ẑ) and the 1P tangential moment, each × ŝ
    sw = s * p[FLAP_SIN]
    gw = sw * p[FLAP_GRAV] * p[P.G]
    tw = sw * sl * 2.0 / nb
    tnx = mode[1] * e1x + mode[2] * e2x
    tny = mode[1] * e1y + mode[2] * e2y
    tnz = mode[1] * e1z + mode[2] * e2z
    wx = gw * sy + tw * (tny * sz - tnz * sy)
    wy = -gw * sx + tw * (tnz * sx - tnx * sz)
    wz = tw * (tnx * sy - tny * sx)
    fgx = sl * lx - sg * gyro * zx + wx
    fgy = sl * ly - sg * gyro * zy + wy
    fgz = sl * lz - sg * gyro * zz + wz
    den = kb * kb + cd * cd
    bx = (kb * fgx + cd * (sy * fgz - sz * fgy)) / den
    by = (kb * fgy + cd * (sz * fgx - sx * fgz)) / den
    bz = (kb * fgz + cd * (sx * fgy - sy * fgx)) / den
    # the hub: what the mode does not take, rigidly, and the root's spring and structural damper
    cs = p[FLAP_CS] * w
    rx = (1.0 - sl) * lx - (1.0 - sg) * gyro * zx + k_s * bx - cs * (sy * bz - sz * by) - wx
    ry = (1.0 - sl) * ly - (1.0 - sg) * gyro * zy + k_s * by - cs * (sz * bx - sx * bz) - wy
    rz = (1.0 - sl) * lz - (1.0 - sg) * gyro * zz + k_s * bz - cs * (sx * by - sy * bx) - wz
    h = -0.5 * nb
    tx = h * (sy * rz - sz * ry)
    ty = h * (sz * rx - sx * rz)
    tz = h * (sx * ry - sy * rx)
    tilt = -thrust
    fx = thrust * ax + f1 * e1x + f2 * e2x + tilt * bx
    fy = thrust * ay + f1 * e1y + f2 * e2y + tilt * by
    fz = thrust * az + f1 * e1z + f2 * e2z + tilt * bz
    if modal:
        # the rigid moment and the modal blades' steady change to it and to the in-plane force
        d1, d2 = c1 + static[2], c2 + static[3]
        tx, ty, tz = tx + d1 * e1x + d2 * e2x, ty + d1 * e1y + d2 * e2y, tz + d1 * e1z + d2 * e2z
        fx, fy, fz = (fx + static[0] * e1x + static[1] * e2x, fy + static[0] * e1y + static[1] * e2y,
                      fz + static[0] * e1z + static[1] * e2z)
    return fx, fy, fz, tx, ty, tz
