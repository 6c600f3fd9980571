"""The steady state of AeroDyn's unsteady airfoil model and what it does to the SWRT rotor's loads.

AeroDyn's BEMT solves each element's induction with the airfoil table and then, with `UA_Mod > 0`,
takes the element's lift and drag from UnsteadyAero (BEMT.f90, `BEMT_CalcOutput`). With
`UA_Mod = 3` (Beddoes-Leishman, Minnema/Pierce) and `FLookup = True` the steady state of that model
at angle of attack α, relative Mach number M (W / SpdSound) and the table's own constants α₀,
C_nα, C_d0 (UnsteadyAero.f90, `ComputeKelvinChain`, `UA_CalcOutput`) is

    C_nα,c = C_nα / √(1 − M²),   α_e = α − α₀
    C_n = the table's C_n = c_l cos α + (c_d − C_d0) sin α    (its f lookup reproduces it while f < 1;
                                                             C_nα,c α_e where f is held at 1)
    C_c = C_nα,c α_e tan α (√f_c − 0.2),   f_c = min(1.44, (C_c,table / (C_nα,c α_e tan α) + 0.2)²)
    c_l = C_n cos α + C_c sin α,   c_d = C_n sin α − C_c cos α + C_d0

so it returns the table as long as the chord force C_c,table = c_l sin α − (c_d − C_d0) cos α stays
within the potential-flow value C_nα,c α_e tan α; where the table's chord force is more negative
(its drag higher than the attached-flow chord force allows) the model holds C_c at that value and
its drag is lower than the table's. On the SWRT blade (SH3052, α₀ = −10.15°, C_d0 = 0.0171) that is
the outer blade on the unloaded branch above 19 m/s, α = −5° … −7°, where the table's drag climbs
to 0.05–0.06 and the model's stays at 0.036–0.038.

`rotor_loads` integrates the skewed BEM's elements (`skew_bem.element_states`, the twin's inflow
and induction) with either set of coefficients: with the table it is `skew_bem.hub_loads`.
Quasi-steady: the states of the model are taken settled (its time constants are milliseconds at
these relative speeds), its vortex term zero.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.io.airfoil import UaParameters, read_ua_parameters
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor.bem import BemOptions, Blade

GONZALEZ_FACTOR = 0.2  # UnsteadyAero's offset on √f_c (its Eqn 1.40 with FLookup)
FC_LIMIT = (1.0 + GONZALEZ_FACTOR) ** 2


def steady_coefficients(alpha, cl, cd, ua: UaParameters, mach=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d) of UnsteadyAero's steady state (UA_Mod 3, FLookup) at angles α (rad) where the
    table gives cl, cd, at relative Mach number `mach` (0 ≤ M < 1); broadcasts."""
    a, l, d, m = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, cl, cd, mach)))
    if np.any(~np.isfinite(m)) or np.any(m < 0.0) or np.any(m >= 1.0):
        raise ModelError(f"UA steady state: Mach number must be in [0, 1), got {np.max(m):g}")
    cnc = ua.c_nalpha / np.sqrt(1.0 - m * m)
    ae = (a - ua.alpha0 + math.pi) % (2.0 * math.pi) - math.pi
    sa, ca = np.sin(a), np.cos(a)
    cn_tab = l * ca + (d - ua.cd0) * sa
    lin = cnc * ae
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(lin) > 1e-12, cn_tab / lin, 0.0)
    f = np.minimum((2.0 * np.sqrt(np.maximum(ratio, 0.0)) - 1.0) ** 2, 1.0)
    cn = np.where(f < 1.0, cn_tab, lin)
    cc_tab = l * sa - (d - ua.cd0) * ca
    pot = lin * np.tan(a)
    with np.errstate(divide="ignore", invalid="ignore"):
        fc = np.where((np.abs(a) > 1e-12) & (np.abs(pot) > 1e-15),
                      np.minimum(FC_LIMIT, (cc_tab / pot + GONZALEZ_FACTOR) ** 2), FC_LIMIT)
    cc = pot * (np.sqrt(fc) - GONZALEZ_FACTOR)
    return cn * ca + cc * sa, cn * sa - cc * ca + ua.cd0


def blade_ua_parameters(blade: Blade, folder) -> tuple[UaParameters, ...]:
    """The UA constants of every station's airfoil, read from the files named by the blade's polars
    in `folder` (where `furl-twin import-openfast` copies them beside the blade table)."""
    folder = Path(folder)
    cache: dict[str, UaParameters] = {}
    out = []
    for p in blade.polars:
        if p.name not in cache:
            cache[p.name] = read_ua_parameters(folder / p.name)
        out.append(cache[p.name])
    return tuple(out)


def rotor_loads(blade: Blade, wind, omega: float, pitch: float = 0.0, rho: float = 1.225,
                options: BemOptions | None = None, skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR,
                n_azimuth: int = 72, ua: Sequence[UaParameters] | None = None,
                speed_of_sound: float = math.inf) -> dict[str, np.ndarray | float]:
    """Hub force (3,) N and moment about the apex (3,) N·m in the shaft frame (x downwind) of the
    skewed BEM at wind `wind` (3,) m/s and rotor speed Ω, its elements loaded with the polars
    (ua None: `skew_bem.hub_loads`) or with UnsteadyAero's steady state (ua: one UaParameters per
    station; Mach W/speed_of_sound, inf for none). Also thrust, torque, skew (rad) and the mean
    flap moment of one blade about the apex, ∫f_n r dr (N·m)."""
    s = skew_bem.element_states(blade, wind, omega, pitch, options, skew_factor, n_azimuth)
    alpha, phi, w = s["alpha"], s["phi"], s["w"]
    cl = np.empty_like(alpha)
    cd = np.empty_like(alpha)
    for i, p in enumerate(blade.polars):
        cl[:, i] = np.interp(alpha[:, i], p.alpha, p.cl)
        cd[:, i] = np.interp(alpha[:, i], p.alpha, p.cd)
    if ua is not None:
        if len(ua) != blade.r.size:
            raise ModelError(f"rotor loads: {len(ua)} UA parameter sets for {blade.r.size} stations")
        if not (speed_of_sound > 0.0):
            raise ModelError(f"rotor loads: speed of sound {speed_of_sound!r} must be > 0")
        for i, u in enumerate(ua):
            cl[:, i], cd[:, i] = steady_coefficients(alpha[:, i], cl[:, i], cd[:, i], u, w[:, i] / speed_of_sound)
    return integrate_loads(blade, s, cl, cd, rho)


def integrate_loads(blade: Blade, s: dict, cl, cd, rho: float = 1.225) -> dict[str, np.ndarray | float]:
    """Hub force and moment (as `rotor_loads`) of the element states `s` of
    `skew_bem.element_states` loaded with lift and drag coefficients (n_azimuth, stations)."""
    alpha, phi, w = s["alpha"], s["phi"], s["w"]
    q = 0.5 * rho * w * w * s["chord"][None, :]
    sp, cp = np.sin(phi), np.cos(phi)
    fn = q * (cl * cp + cd * sp)
    ft = q * (cl * sp - cd * cp)
    r = s["r"]
    nb = blade.n_blades
    fn_az = np.trapezoid(fn, r, axis=1)
    ft_az = np.trapezoid(ft, r, axis=1)
    mn_az = np.trapezoid(fn * r, r, axis=1)
    mt_az = np.trapezoid(ft * r, r, axis=1)
    sb, cb = np.sin(s["beta"]), np.cos(s["beta"])
    k = nb / alpha.shape[0]
    e1 = s["e1"]
    e2 = np.cross([1.0, 0.0, 0.0], e1)
    x = np.array([1.0, 0.0, 0.0])
    force = k * (fn_az.sum() * x + (-ft_az * sb).sum() * e1 + (ft_az * cb).sum() * e2)
    moment = k * (mt_az.sum() * x + (mn_az * sb).sum() * e1 + (-mn_az * cb).sum() * e2)
    return {"force": force, "moment": moment, "thrust": float(force[0]), "torque": float(moment[0]),
            "skew": float(s["skew"]), "flap_moment": float(mn_az.mean())}
