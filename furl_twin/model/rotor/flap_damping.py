"""The aerodynamic flap damping of a blade from its own BEM, against the Lock number's (issue 8).

A blade flapping at β̇ about the apex moves its element at radius r downwind at u = r β̇, which the
element sees as its axial wind V_x − u. The flap damping per blade is then

    C = ∫ (∂f_n/∂V_x) r² dr     (f_n: the element's normal force per unit span, N/m)

taken over azimuth in the skewed BEM of the twin (`skew_bem`: every element solved at its own V_x,
V_y, the skewed-wake redistribution after it), two ways: with the induction re-solved at the
changed V_x, as AeroDyn re-solves it at every step (`resolved`), and with the induction held
(`frozen`: the real lift slope at the operating angles, the classical quasi-steady value). The
spring-hinge blade's value is the Lock number's C = γ I_b Ω / 8 = πρΩ∫c r³ dr (lift slope 2π,
induction held, no drag). Central differences of step `du` m/s; quasi-steady, no I/O.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor.bem import BemOptions, Blade


def lock_damping(blade: Blade, omega: float, rho: float) -> float:
    """γ I_b Ω / 8 = πρΩ∫c r³ dr (N·m·s/rad per blade) of the aerodynamic stations (trapezoidal)."""
    return math.pi * rho * abs(float(omega)) * float(np.trapezoid(blade.chord * blade.r ** 3, blade.r))


def _normal_force(ux, uy, chord, theta, al, cl_t, cd_t):
    """f_n for ½ρ = 1 at axial and tangential relative speeds ux, uy (the inductions applied)."""
    phi = math.atan2(ux, uy)
    alpha = (phi - theta + math.pi) % (2.0 * math.pi) - math.pi
    cl = float(np.interp(alpha, al, cl_t))
    cd = float(np.interp(alpha, al, cd_t))
    return (ux * ux + uy * uy) * chord * (cl * math.cos(phi) + cd * math.sin(phi))


def flap_damping(blade: Blade, wind, omega: float, pitch: float = 0.0, rho: float = 1.225,
                 options: BemOptions | None = None, skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR,
                 n_azimuth: int = 36, du: float = 0.01) -> dict[str, float]:
    """{'resolved', 'frozen', 'lock'} flap damping per blade (N·m·s/rad) and their ratio to the
    Lock value ('ratio', 'frozen_ratio'), the tip-speed ratio on |V| and the skew (rad), for wind
    `wind` (3,) m/s in the shaft frame (x downwind) and rotor speed Ω > 0 rad/s about +x."""
    options = BemOptions() if options is None else options
    v = np.asarray(wind, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or v[0] <= 0.0:
        raise ModelError(f"flap damping: wind {wind!r} must be a finite 3-vector blowing downwind (x > 0)")
    if not (math.isfinite(omega) and omega > 0.0):
        raise ModelError(f"flap damping: rotor speed {omega!r} rad/s must be > 0")
    if not (math.isfinite(du) and 0.0 < du < 0.1 * v[0]):
        raise ModelError(f"flap damping: du {du!r} m/s must be > 0 and below a tenth of the axial wind")
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = skew_bem._packed(blade, float(pitch), options)
    vn = float(v[0])
    vip = float(math.hypot(v[1], v[2]))
    chi0 = math.atan2(vip, vn)
    resolved = np.zeros(rs.size)
    frozen = np.zeros(rs.size)
    for ia in range(int(n_azimuth)):
        beta = 2.0 * math.pi * (ia + 0.5) / n_azimuth
        cb, sb = math.cos(beta), math.sin(beta)
        for i, r in enumerate(rs):
            vy = omega * r + vip * sb
            args = (r, chords[i], sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip, hub, skew_factor, chi0, cb,
                    cl[i], cd[i])
            hi = skew_bem._element(vn + du, vy, *args)[0]
            lo = skew_bem._element(vn - du, vy, *args)[0]
            resolved[i] += (hi - lo) / (2.0 * du)
            ux, uy, _, _, _ = skew_bem._inflow(vn, vy, r, sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip, hub,
                                               skew_factor, chi0, cb, False)
            if ux == 0.0 and uy == 0.0:
                continue
            fh = _normal_force(ux + du, uy, chords[i], thetas[i], al, cl[i], cd[i])
            fl = _normal_force(ux - du, uy, chords[i], thetas[i], al, cl[i], cd[i])
            frozen[i] += (fh - fl) / (2.0 * du)
    half_rho = 0.5 * rho / n_azimuth
    c_res = half_rho * float(np.trapezoid(resolved * rs ** 2, rs))
    c_frz = half_rho * float(np.trapezoid(frozen * rs ** 2, rs))
    c_lock = lock_damping(blade, omega, rho)
    return {"resolved": c_res, "frozen": c_frz, "lock": c_lock, "ratio": c_res / c_lock,
            "frozen_ratio": c_frz / c_lock, "tsr": omega * tip / float(np.linalg.norm(v)), "skew": chi0}

