"""What the steady state of AeroDyn's unsteady airfoil model does to the SWRT rotor's loads.

`furl_twin.model.rotor.unsteady_airfoil` gives UnsteadyAero's steady state (`UA_Mod = 3`,
`FLookup`); here the skewed BEM's elements (`skew_bem.element_states`, the twin's inflow and
induction, solved with the polars as AeroDyn solves them) are loaded with either set of
coefficients and integrated to the hub: with the polars it is `skew_bem.hub_loads`.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.model.rotor.unsteady_airfoil import UaParameters, steady_coefficients
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor.bem import BemOptions, Blade


def rotor_loads(blade: Blade, wind, omega: float, pitch: float = 0.0, rho: float = 1.225,
                options: BemOptions | None = None, skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR,
                n_azimuth: int = 72, ua: Sequence[UaParameters] | None = None,
                speed_of_sound: float = math.inf, fixed_end_nodes: bool = False) -> dict[str, np.ndarray | float]:
    """Hub force (3,) N and moment about the apex (3,) N·m in the shaft frame (x downwind) of the
    skewed BEM at wind `wind` (3,) m/s and rotor speed Ω, its elements loaded with the polars
    (ua None: `skew_bem.hub_loads`) or with UnsteadyAero's steady state (ua: one UaParameters per
    station; Mach W/speed_of_sound, inf for none); fixed_end_nodes as skew_bem. Also thrust, torque, skew (rad) and the mean
    flap moment of one blade about the apex, ∫f_n r dr (N·m)."""
    s = skew_bem.element_states(blade, wind, omega, pitch, options, skew_factor, n_azimuth, fixed_end_nodes)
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
