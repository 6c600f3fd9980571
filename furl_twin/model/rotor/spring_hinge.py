"""Blades that flap on a spring hinge at the apex (blade_flap 'spring_hinge' of rotor_aero 'skewed_bem'):
the first flap mode's quasi-steady 1P response to the rigid-blade loads and the yaw rate (`flap`).

Its contract (furl_twin.model.dispatch, as rigid_blades'): `blade_loads`, the hub's force and
moment from the skewed rotor's rigid-blade loads at one table cell, and `disk_yaw_rate`, the yaw
rate the disk's own yaw damping sees (none: the flapping blades carry that damping in their loads).
Its slots hold the hinge's inertia, stiffness, damping and mode-shape shares; the skewed-BEM
tables' flap rows (model.tables SK_FLAP … SK_DM2) its re-solved damping and the mode's own loads.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from furl_twin.errors import ConfigError
from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.rotor import rigid_blades
from furl_twin.model.tables import (SK_C1, SK_C2, SK_DF1, SK_DF2, SK_DM1, SK_DM2, SK_FLAP, SK_FLAP_UA, SK_FLAP_UA_Q,
                                    SK_MN, SK_N, SK_T1, SK_T2, SKEW, at2m)

NAME = "spring_hinge"
CODE = 1
TIP_SPEED_REF = 200.0  # m/s: the fastest tip at which the physics step resolves the flapping blades' yaw damping


def _check(v: dict) -> None:
    """UnsteadyAero's flap damping needs its constants and time step: skew_airfoil_loads 'ua_cycle'."""
    if v.get("blade_flap_aero_damping") == "ua" and v.get("skew_airfoil_loads") != "ua_cycle":
        raise ConfigError("rotor.blade_flap_aero_damping: 'ua' needs rotor.skew_airfoil_loads 'ua_cycle' (UnsteadyAero's "
                          f"constants and time step), not {v.get('skew_airfoil_loads')!r}")


def _yaw_damping(v: dict, g) -> tuple[float, str, str]:
    """Largest yaw damping (N·m·s/rad) of flapping blades up to a tip speed of TIP_SPEED_REF, with
    the Lock number's aerodynamic damping C: (B/2)C/(1 + δ²) of the disk's own and s_g B I_b Ω δ/(1 + δ²)
    of the gyroscopic flapping, times |ẑ_ip|² (`flap`)."""
    ib, w0 = v["blade_flap_inertia"], 2.0 * math.pi * v["blade_flap_frequency"]
    om = np.linspace(0.0, TIP_SPEED_REF / v["R"], 65)[1:]
    soft = math.sin(math.radians(v["blade_flap_axis_deg"])) ** 2
    k = (v["blade_flap_centrifugal"] - 1.0 - soft) * om * om + w0 * w0
    c = v["blade_lock_number"] / 8.0 * om
    delta = (v["blade_flap_shape_damping"] * c + 2.0 * v["blade_flap_damping_ratio"] * w0) * om / k
    zip2 = 1.0 - float(g.rotor_axis[2]) ** 2
    nb = v["n_blades"]
    d = (0.5 * nb * c * ib + v["blade_flap_shape_gyro"] * nb * ib * om * delta) / (1.0 + delta * delta)
    return (float(np.max(d)) * zip2, "blade_flap_inertia",
            f"flapping blades of {ib:g} kg·m² (their yaw damping up to a {TIP_SPEED_REF:g} m/s tip speed)")


COMPONENT = Component("blade_flap", NAME, CODE,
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
                         ), lambda v: (
                             v["blade_flap_inertia"], (2.0 * math.pi * v["blade_flap_frequency"]) ** 2, v["blade_flap_centrifugal"],
                             v["blade_lock_number"] * v["blade_flap_inertia"] / 8.0,
                             2.0 * v["blade_flap_damping_ratio"] * v["blade_flap_inertia"] * 2.0 * math.pi * v["blade_flap_frequency"],
                             float(("lock", "resolved", "ua").index(v["blade_flap_aero_damping"])),
                             math.sin(math.radians(v["blade_flap_axis_deg"])) ** 2, v["blade_flap_shape_damping"],
                             v["blade_flap_shape_gyro"], v["blade_flap_shape_load"],
                             math.sin(math.radians(v["blade_flap_axis_deg"])),
                             v["blade_flap_first_moment"] * v["blade_flap_shape_gravity"],
                             float(v["blade_flap_coning"]) * v["blade_flap_shape_coning"],
                             float(v["blade_flap_static"] == "modes")),
                      check=_check, yaw_damping=_yaw_damping)
# where `flap` reads them: inertia I_b, ω₀², centrifugal K_cf/M, Lock damping γI_b/8, structural 2ζI_bω₀,
# the aerodynamic damping's source (0 Lock, 1 re-solved, 2 UnsteadyAero), sin² of the mode's axis, the
# mode shape's damping, gyroscopic and load shares, sin of the mode's axis, the weight's first moment
# times its share, the coning's share (0: off), 1 where the steady response is the modal tables'
(IB, W0SQ, CF, DAMP, CS, SOURCE, SOFT, SD, SG,
 SL, SIN, GRAV, CONE, STATIC) = range(P.FLAP_ARGS, P.FLAP_ARGS + 14)


@njit(cache=True, fastmath=True, error_model="numpy")
def blade_loads(p, T, cell, q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, gw, ga, e1, e2, om, yaw_rate, sheared,
                dm1, dm2):
    """The blade contract (arguments and results as rigid_blades.blade_loads): the hub force and
    moment of the flapping blades (`flap`), the rigid blades' at a standing rotor."""
    if om == 0.0:
        return rigid_blades.blade_loads(p, T, cell, q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, gw, ga, e1, e2,
                                        om, yaw_rate, sheared, dm1, dm2)
    n, k, k2, fu, fv, fm = cell
    e1x, e1y, e1z = e1
    e2x, e2y, e2z = e2
    m1, m2 = gw * (m1 - m1a) + ga * m1a, gw * (m2 - m2a) + ga * m2a
    source = p[SOURCE]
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
    if p[STATIC] != 0.0:
        static = (q * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DF1, SK_N),
                  q * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DF2, SK_N),
                  q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DM1, SK_N),
                  q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_DM2, SK_N))
    else:
        if p[CONE] != 0.0:
            mn = sgn * q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_MN, SK_N)
            c1 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_C1, SK_N)
            c2 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_C2, SK_N)
        if p[SIN] != 0.0:
            t1 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_T1, SK_N)
            t2 = q * radius * at2m(T, SKEW, n, k, k2, fu, fv, fm, SK_T2, SK_N)
    mode = (mn, t1, t2, c1, c2)
    if sheared:
        fx, fy, fz, mx, my, mz = flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, om, yaw_rate, p,
                                      ratio, lag, mode, static, (dm1, dm2))
    else:
        fx, fy, fz, mx, my, mz = flap(thrust, f1, f2, m1, m2, e1x, e1y, e1z, e2x, e2y, e2z, om, yaw_rate, p,
                                      ratio, lag, mode, static)
    return fx, fy, fz, mx, my, mz


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_yaw_rate(thd):
    """The yaw rate the disk's own yaw damping sees: none, the blades' flap damping carries it."""
    return 0.0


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
    ib = p[IB]
    nb = p[P.NBLADES]
    lock = p[DAMP] * w
    c_a, c_q = damp_ratio * lock, damp_lag * lock
    k_s = ib * ((p[CF] - 1.0 - p[SOFT]) * w * w + p[W0SQ])
    kb = k_s + p[SD] * c_q * w
    cd = (p[SD] * c_a + p[CS]) * w
    # ẑ_ip = ẑ − (ẑ·â)â and ŝ × ẑ_ip; the rigid in-plane moment with the disk's own yaw damping
    zx, zy, zz = -az * ax, -az * ay, 1.0 - az * az
    qx, qy, qz = sy * zz - sz * zy, sz * zx - sx * zz, sx * zy - sy * zx
    hd = 0.5 * nb * yaw_rate
    cone = p[CONE] * mode[0] / (nb * (ib * w * w + k_s))
    c1, c2 = m1 + cone * mode[3], m2 + cone * mode[4]
    modal = p[STATIC] != 0.0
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
    sl, sg = p[SL], p[SG]
    # the pitched mode's in-plane share: the weight (g⃗ = −g ẑ) and the 1P tangential moment, each × ŝ
    sw = s * p[SIN]
    gw = sw * p[GRAV] * p[P.G]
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
    cs = p[CS] * w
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
