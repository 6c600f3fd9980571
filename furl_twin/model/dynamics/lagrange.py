"""The paper's 2-DOF Lagrangian yaw/furl dynamics (Eqs. 7-23), with stops, friction and rotor speed.

State x = (θ, ψ, θ̇, ψ̇, Ω, rotor azimuth). With r_T(ψ) the tail centre of mass in N and k̂ the furl
axis:
    J1(ψ) = M_T |ẑ × r_T|² + J_ot (ẑ·k̂)² + J_gy
    J2    = M_T |∂r_T/∂ψ|² + J_ot
    J3(ψ) = M_T (∂r_T/∂ψ)·(ẑ × r_T) + J_ot (ẑ·k̂)
    [J1 J3] [θ̈]   [Q_θ − J1′ψ̇θ̇ − J3′ψ̇²     − b1θ̇ − friction]
    [J3 J2] [ψ̈] = [Q_ψ + ½J1′θ̇² − dV/dψ     − b2ψ̇ − friction + stops]
Generalized forces come from virtual work, Q_q = Σ F·∂r/∂q, so no moment sign can go wrong.
The wind is 3-D (z up): its vertical part reaches the vane's relative wind (and the skewed rotor).
A wind that varies in space comes as a linear field about the hub point (its velocity and
gradient): the rotor takes it at its centre and the in-plane gradient of its normal part across
the disk (each rotor model's shear response), the vane at its own point.
The loads of each model kind come through its contract function (furl_twin.model.dispatch): the
generator torque, the rotor's hub loads and yaw moment, the wake deficit at the vane, the vane's
force. With the paper's rotor_aero 'cos2' two rotor terms act on θ besides the thrust at the
aerodynamic centre (furl_twin.model.rotor.disk): the disk's own axial motion under yaw rate,
−(∂T/∂V)|_Ω·((r_c·ê)² + ¼R²|ê|²)·θ̇ with ê = â × ẑ (the rotor's counterpart of the vane's
relative wind; ∂T/∂V from the BEM tables), and, with a tilted shaft, the reaction of the torque
that holds the rotor, Q_gen·(â·ẑ) (rotation positive about the downwind shaft axis, as in
OpenFAST; Q_aero for 'fixed_tsr').
With rotor_aero 'skewed_bem' (furl_twin.model.rotor.skewed) the rotor instead gives its whole hub
load from the wind relative to the apex (3-D, the apex's yaw-rate motion included): the force acts
at the apex, the in-plane moments on the nacelle; the damping term keeps only the disk's turning
part ¼R²|ê|², since the apex's translation is already in the inflow.
Dry friction follows Karnopp's stick-slip law: a joint slower than `stick_rate` sticks (its
rate relaxes to zero with time constant STICK_TAU) while the moment needed to hold it stays
below static_ratio × the sliding moment; otherwise it slides against the sliding moment.
"""
from __future__ import annotations

import math

from numba import njit

from furl_twin.model import dispatch, params as P, registry

NAME = "lagrange"
# the output columns, declared once: the state, then the loads of one evaluation (aux); bags, CSVs,
# the node and the analyses read them by these names (furl_twin.sim.twin.OUT_NAMES)
STATE_NAMES = ("yaw", "furl", "yaw_rate", "furl_rate", "rotor_speed", "rotor_angle")
AUX_NAMES = ("thrust", "rotor_torque", "yaw_moment", "furl_moment", "yaw_error", "vane_speed",
             "wake_deficit", "stop_contact", "vane_alpha", "omega_aero", "force_x", "force_y", "force_z",
             "power", "generator_torque", "wind_speed", "yaw_moment_rotor", "yaw_moment_vane",
             "yaw_friction", "furl_friction")
OUT_NAMES = STATE_NAMES + AUX_NAMES
NX = len(STATE_NAMES)
NAUX = len(AUX_NAMES)
# the kernel's aux indices, by name (numba reads them as compile-time constants)
A_THRUST, A_TORQUE, A_QTH, A_QPSI, A_ERR = (AUX_NAMES.index(n) for n in (
    "thrust", "rotor_torque", "yaw_moment", "furl_moment", "yaw_error"))
A_UVANE, A_WAKE, A_CONTACT, A_ALPHA, A_OMEGA = (AUX_NAMES.index(n) for n in (
    "vane_speed", "wake_deficit", "stop_contact", "vane_alpha", "omega_aero"))
A_FX, A_FY, A_FZ, A_POWER, A_GEN = (AUX_NAMES.index(n) for n in (
    "force_x", "force_y", "force_z", "power", "generator_torque"))
A_SPEED, A_QTH_ROTOR, A_QTH_VANE, A_FRIC_Y, A_FRIC_F = (AUX_NAMES.index(n) for n in (
    "wind_speed", "yaw_moment_rotor", "yaw_moment_vane", "yaw_friction", "furl_friction"))
registry.check(OUT_NAMES, P.NARGS)
dispatch.check()
# a sticking joint's rate relaxes to zero with this time constant (s): part of the model, not of the step
STICK_TAU = 0.02


@njit(cache=True, error_model="numpy")
def _v(p, i):
    return p[i], p[i + 1], p[i + 2]


@njit(cache=True, error_model="numpy")
def _rot(p, base, cp, sp):
    """Vector par + cos ψ perp + sin ψ (k × perp) stored at p[base:base+9]."""
    return (p[base] + cp * p[base + 3] + sp * p[base + 6],
            p[base + 1] + cp * p[base + 4] + sp * p[base + 7],
            p[base + 2] + cp * p[base + 5] + sp * p[base + 8])


@njit(cache=True, error_model="numpy")
def _drot(p, base, cp, sp):
    """d/dψ of _rot: k × (vector)."""
    return (-sp * p[base + 3] + cp * p[base + 6],
            -sp * p[base + 4] + cp * p[base + 7],
            -sp * p[base + 5] + cp * p[base + 8])


@njit(cache=True, error_model="numpy")
def mass_terms(p, psi):
    """(J1, J2, J3, J1′, J3′, dV/dψ, potential V) at furl angle psi."""
    return _mass_terms(p, math.cos(psi), math.sin(psi))


@njit(cache=True, fastmath=True, error_model="numpy")
def _mass_terms(p, cp, sp):
    hx, hy, hz = _v(p, P.HINGE)
    ox, oy, oz = _rot(p, P.T_PAR, cp, sp)
    rx, ry, rz = hx + ox, hy + oy, hz + oz
    dx, dy, dz = _drot(p, P.T_PAR, cp, sp)
    ddx, ddy = -cp * p[P.T_PERP] - sp * p[P.T_KX], -cp * p[P.T_PERP + 1] - sp * p[P.T_KX + 1]
    mt, jot, kz = p[P.MT], p[P.JOT], p[P.K + 2]
    j1 = mt * (rx * rx + ry * ry) + jot * kz * kz + p[P.JGY]
    j2 = mt * (dx * dx + dy * dy + dz * dz) + jot
    j3 = mt * (-ry * dx + rx * dy) + jot * kz
    j1p = 2.0 * mt * (rx * dx + ry * dy)
    j3p = mt * (-ry * ddx + rx * ddy)
    return j1, j2, j3, j1p, j3p, mt * p[P.G] * dz, mt * p[P.G] * rz


@njit(cache=True, error_model="numpy")
def stop_moment(p, psi, psid):
    """Furl stop moment (paper Eq. 36 springs + dampers, never pulling) and contact flag (−1, 0, +1)."""
    m = 0.0
    contact = 0.0
    if psi < p[P.PSI_LO]:
        m = -p[P.K_LO] * (psi - p[P.PSI_LO])
        contact = -1.0
    elif psi > p[P.PSI_UP]:
        m = -p[P.K_UP] * (psi - p[P.PSI_UP])
        contact = 1.0
    if psi < p[P.PSI_LO_D]:
        m -= p[P.C_LO] * psid
    elif psi > p[P.PSI_UP_D]:
        m -= p[P.C_UP] * psid
    if contact < 0.0 and m < 0.0:
        m = 0.0
    if contact > 0.0 and m > 0.0:
        m = 0.0
    if p[P.PRELOAD] > 0.0:
        band = 0.5 * math.pi / 180.0
        f = 1.0 - (psi - p[P.PSI_LO]) / band
        if f > 1.0:
            f = 1.0
        if f > 0.0:
            m -= p[P.PRELOAD] * f
    return m, contact


@njit(cache=True, error_model="numpy")
def _solve(j1, j2, j3, f1, f2, fix1, a1, fix2, a2):
    """Accelerations and holding moments with DOF i prescribed (fix_i) to acceleration a_i."""
    if fix1 and fix2:
        return a1, a2, f1 - j1 * a1 - j3 * a2, f2 - j3 * a1 - j2 * a2
    if fix1:
        acc2 = (f2 - j3 * a1) / j2
        return a1, acc2, f1 - j1 * a1 - j3 * acc2, 0.0
    if fix2:
        acc1 = (f1 - j3 * a2) / j1
        return acc1, a2, 0.0, f2 - j3 * acc1 - j2 * a2
    det = j1 * j2 - j3 * j3
    return (j2 * f1 - j3 * f2) / det, (j1 * f2 - j3 * f1) / det, 0.0, 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def accelerations(p, j1, j2, j3, f1, f2, thd, psd):
    """θ̈, ψ̈ and the dry-friction moments (Karnopp stick-slip) for driving moments f1, f2."""
    mc1, mc2, eps, tau = p[P.MC1], p[P.MC2], p[P.STICK], STICK_TAU
    static = p[P.STATIC]
    stick1 = mc1 > 0.0 and abs(thd) < eps
    stick2 = mc2 > 0.0 and abs(psd) < eps
    s1 = 1.0 if thd > 0.0 else -1.0
    s2 = 1.0 if psd > 0.0 else -1.0
    slide1 = mc1 if (mc1 > 0.0 and not stick1) else 0.0
    slide2 = mc2 if (mc2 > 0.0 and not stick2) else 0.0
    for _ in range(3):
        g1 = f1 - (s1 * slide1 if not stick1 else 0.0)
        g2 = f2 - (s2 * slide2 if not stick2 else 0.0)
        a1, a2, h1, h2 = _solve(j1, j2, j3, g1, g2, stick1, -thd / tau, stick2, -psd / tau)
        changed = False
        if stick1 and abs(h1) > static * mc1:
            stick1, slide1, s1, changed = False, mc1, (1.0 if h1 > 0.0 else -1.0), True
        if stick2 and abs(h2) > static * mc2:
            stick2, slide2, s2, changed = False, mc2, (1.0 if h2 > 0.0 else -1.0), True
        if not changed:
            fr1 = h1 if stick1 else s1 * slide1
            fr2 = h2 if stick2 else s2 * slide2
            return a1, a2, fr1, fr2
    fr1 = h1 if stick1 else s1 * slide1
    fr2 = h2 if stick2 else s2 * slide2
    return a1, a2, fr1, fr2


@njit(cache=True, fastmath=True, error_model="numpy")
def constrain(x, dx, p):
    """After a step from x with first-stage derivative dx: the rotor-speed model's constraint on the
    state (a speed that is no DOF: its value at the step's start, the azimuth rate dx[5] it gave)."""
    dispatch.constrain(p[P.ROTOR_MODEL], x, dx)


@njit(cache=True, fastmath=True, error_model="numpy")
def evaluate(x, wx, wy, wz, p, T, dx, aux, full=True):
    """Time derivative dx of state x in the uniform world wind (wx, wy, wz); fills aux with the
    loads (`_evaluate` with no gradient: compiled on its own, its branches of a field folded away)."""
    _evaluate(x, wx, wy, wz, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), p, T, dx, aux, full)


@njit(cache=True, fastmath=True, error_model="numpy")
def evaluate_field(x, wx, wy, wz, g, p, T, dx, aux, full=True):
    """As `evaluate` in a wind (wx, wy, wz) at the hub point that varies in space by the gradient
    g = (∂(u, v, w)/∂x, /∂y, /∂z) 1/s (world ENU)."""
    _evaluate(x, wx, wy, wz, g, p, T, dx, aux, full)


@njit(inline="always", fastmath=True, error_model="numpy")
def _evaluate(x, wx, wy, wz, g, p, T, dx, aux, full):
    """Time derivative dx of state x in world wind (wx, wy, wz) at the hub point, varying in space
    by the gradient g = (∂(u, v, w)/∂x, /∂y, /∂z) 1/s (world ENU; zeros: uniform wind); fills aux
    with the loads.

    A linear field is read at the rotor centre (the disk average) and at the vane; the rotor takes
    the in-plane gradient of its normal wind, ∇(V·â) less its part along â. Points are placed
    about the hub point, the rotor centre at yaw θ: R_z(θ)(r_N) less the rotor centre's height.
    T holds the vane polar, rotor tables and generator table (furl_twin.model.tables); their grids
    are in the parameter row p. With full=False (RK4 stages) aux is not written.
    """
    th, psi, thd, psd, om = x[0], x[1], x[2], x[3], x[4]
    ct_, st_ = math.cos(th), math.sin(th)
    rcx, rcy, rcz = _v(p, P.RC)
    ax, ay, az = _v(p, P.RAX)
    spatial = (g[0] != 0.0 or g[1] != 0.0 or g[2] != 0.0 or g[3] != 0.0 or g[4] != 0.0 or g[5] != 0.0
               or g[6] != 0.0 or g[7] != 0.0 or g[8] != 0.0)
    w0x, w0y, w0z = wx, wy, wz
    gnx = gny = gnz = 0.0
    if spatial:
        # the field at the rotor centre (world offset from the hub point R_z(θ)(rcx, rcy), height 0)
        dxw, dyw = ct_ * rcx - st_ * rcy, st_ * rcx + ct_ * rcy
        wx, wy, wz = (w0x + g[0] * dxw + g[3] * dyw, w0y + g[1] * dxw + g[4] * dyw,
                      w0z + g[2] * dxw + g[5] * dyw)
        # ∇(V·â) in the world, then in N, less its part along â
        awx, awy = ct_ * ax - st_ * ay, st_ * ax + ct_ * ay
        hx = awx * g[0] + awy * g[1] + az * g[2]
        hy = awx * g[3] + awy * g[4] + az * g[5]
        hz = awx * g[6] + awy * g[7] + az * g[8]
        gnx, gny, gnz = ct_ * hx + st_ * hy, -st_ * hx + ct_ * hy, hz
        ga = gnx * ax + gny * ay + gnz * az
        gnx, gny, gnz = gnx - ga * ax, gny - ga * ay, gnz - ga * az
    # wind in N
    wnx, wny = ct_ * wx + st_ * wy, -st_ * wx + ct_ * wy
    speed = math.sqrt(wx * wx + wy * wy)
    if speed > 1e-9:
        ux, uy = wnx / speed, wny / speed
    else:
        ux, uy = 1.0, 0.0
    # ---- rotor
    v_axial = wnx * ax + wny * ay + wz * az
    lat_n = math.sqrt(ax * ax + ay * ay)
    latx, laty = -ay / lat_n, ax / lat_n
    radius = p[P.R]
    gen = dispatch.generator_torque(p[P.GEN_MODEL], p, T, om)
    thrust, torque, a_ind, om_now, omd, fx, fy, fz, q_rot = dispatch.hub_loads(
        p[P.ROTOR_AERO], p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius, gnx, gny, gnz)
    # ---- tail
    cp, sp = math.cos(psi), math.sin(psi)
    hx, hy, hz = _v(p, P.HINGE)
    ox, oy, oz = _rot(p, P.V_PAR, cp, sp)
    vx, vy, vz = hx + ox, hy + oy, hz + oz
    dvx, dvy, dvz = _drot(p, P.V_PAR, cp, sp)
    cx, cy, cz = _rot(p, P.C_PAR, cp, sp)
    sx, sy, sz = _rot(p, P.S_PAR, cp, sp)
    b = dispatch.wake_deficit(p[P.WAKE_MODEL], p, vx, vy, vz, rcx, rcy, rcz, latx, laty, ux, uy, radius, a_ind)
    # the wind at the vane (in N): the hub's, or the field at the vane's own point
    vwx, vwy, vwz = wnx, wny, wz
    if spatial:
        dxw, dyw, dzw = ct_ * vx - st_ * vy, st_ * vx + ct_ * vy, vz - rcz
        ux_, uy_ = w0x + g[0] * dxw + g[3] * dyw + g[6] * dzw, w0y + g[1] * dxw + g[4] * dyw + g[7] * dzw
        vwx, vwy = ct_ * ux_ + st_ * uy_, -st_ * ux_ + ct_ * uy_
        vwz = w0z + g[2] * dxw + g[5] * dyw + g[8] * dzw
    # relative wind at the vane: wake-reduced wind minus the vane's velocity
    rux = (1.0 - b) * vwx - (thd * -vy + psd * dvx)
    ruy = (1.0 - b) * vwy - (thd * vx + psd * dvy)
    ruz = (1.0 - b) * vwz - psd * dvz
    fvx, fvy, fvz, alpha = dispatch.vane_force(p[P.VANE_MODEL], p, T, rux, ruy, ruz, cx, cy, cz, sx, sy, sz)
    q_vane_th = vx * fvy - vy * fvx
    q_vane_psi = dvx * fvx + dvy * fvy + dvz * fvz
    # ---- dynamics
    j1, j2, j3, j1p, j3p, dvdpsi, _pot = _mass_terms(p, cp, sp)
    m_stop, contact = stop_moment(p, psi, psd)
    f1 = q_rot + q_vane_th - j1p * psd * thd - j3p * psd * psd - p[P.B1] * thd
    f2 = q_vane_psi + m_stop + 0.5 * j1p * thd * thd - dvdpsi - p[P.B2] * psd
    a1, a2, fr1, fr2 = accelerations(p, j1, j2, j3, f1, f2, thd, psd)
    dx[0] = thd
    dx[1] = psd
    dx[2] = a1
    dx[3] = a2
    dx[4] = omd
    dx[5] = om_now
    if not full:
        return
    aux[A_THRUST] = thrust
    aux[A_TORQUE] = torque
    aux[A_QTH] = q_rot + q_vane_th
    aux[A_QPSI] = q_vane_psi + m_stop
    aux[A_ERR] = -math.atan2(uy, ux)
    aux[A_UVANE] = math.sqrt(rux * rux + ruy * ruy + ruz * ruz)
    aux[A_WAKE] = b
    aux[A_CONTACT] = contact
    aux[A_ALPHA] = alpha
    aux[A_OMEGA] = om_now
    aux[A_FX] = fx
    aux[A_FY] = fy
    aux[A_FZ] = fz
    aux[A_POWER] = torque * om_now
    aux[A_GEN] = gen
    aux[A_SPEED] = speed
    aux[A_QTH_ROTOR] = q_rot
    aux[A_QTH_VANE] = q_vane_th
    aux[A_FRIC_Y] = fr1
    aux[A_FRIC_F] = fr2
