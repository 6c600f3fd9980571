"""AeroDyn's unsteady airfoil model in time, over the once-per-revolution cycle of a skewed rotor.

`furl_twin.analysis.ua_steady` takes UnsteadyAero (`UA_Mod = 3`, Beddoes-Leishman with the
Minnema/Pierce changes, `FLookup = True`) at its steady state. In skewed inflow a blade element's
angle of attack and relative speed cycle once per revolution, and the model's states lag them.
This module runs that model's discrete Kelvin chain (`furl_twin.model.rotor.unsteady_airfoil.cycle`)
through the element histories of the skewed BEM until it is periodic, and integrates the hub
loads of the cycle, to set beside the steady state's and the table's.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from furl_twin.analysis.ua_steady import integrate_loads
from furl_twin.errors import ModelError
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor import unsteady_airfoil as ua_model
from furl_twin.model.rotor.bem import BemOptions, Blade
from furl_twin.model.rotor.unsteady_airfoil import UaParameters


def periodic_coefficients(alpha, w, chord, polars, ua: Sequence[UaParameters], omega: float,
                          speed_of_sound: float, dt: float = 1e-3, revolutions: int = 3
                          ) -> tuple[np.ndarray, np.ndarray]:
    """`unsteady_airfoil.periodic_coefficients` on the skewed BEM's polar grid: (c_l, c_d) of
    UnsteadyAero in its periodic state for element histories α, W (n_azimuth, nodes) over one
    revolution at rotor speed Ω (rad/s)."""
    return ua_model.periodic_coefficients(alpha, w, chord, polars, ua, omega, speed_of_sound, skew_bem.POLAR_GRID,
                                          dt, revolutions)


def rotor_loads(blade: Blade, wind, omega: float, ua: Sequence[UaParameters], speed_of_sound: float,
                pitch: float = 0.0, rho: float = 1.225, options: BemOptions | None = None,
                skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, n_azimuth: int = 72,
                dt: float = 1e-3, revolutions: int = 3, fixed_end_nodes: bool = False) -> dict[str, np.ndarray | float]:
    """The skewed BEM's hub loads (as `ua_steady.rotor_loads`) with every element loaded by
    UnsteadyAero through the revolution (`periodic_coefficients`), the induction from the tables
    as in AeroDyn."""
    s = skew_bem.element_states(blade, wind, omega, pitch, options, skew_factor, n_azimuth, fixed_end_nodes)
    cl, cd = periodic_coefficients(s["alpha"], s["w"], s["chord"], blade.polars, ua, omega, speed_of_sound,
                                      dt, revolutions)
    return integrate_loads(blade, s, cl, cd, rho)


def flap_damping(blade: Blade, wind, omega: float, ua: Sequence[UaParameters], speed_of_sound: float,
                 pitch: float = 0.0, rho: float = 1.225, options: BemOptions | None = None,
                 skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, n_azimuth: int = 72, dt: float = 1e-3,
                 revolutions: int = 3, fixed_end_nodes: bool = False, flap_rate: float = 0.08) -> dict[str, float]:
    """The blades' aerodynamic flap damping with UnsteadyAero through the revolution, from the 1P
    flap moment that a flap rate β̇ = b cos β (b = ±flap_rate rad/s, the induction re-solved) adds:
    ΔM = −(C cos β + C_q sin β) b. {'damping' C, 'lag' C_q (N·m·s/rad per blade; Ω C_q acts as a flap
    stiffness), 'quasi_steady' the same C with the polars, 'lock' πρΩ∫c r³ dr, and their ratios to
    it: 'ratio', 'lag_ratio', 'quasi_steady_ratio'} for wind (3,) m/s in the shaft frame at Ω > 0."""
    if not (math.isfinite(flap_rate) and flap_rate > 0.0):
        raise ModelError(f"UA flap damping: flap_rate {flap_rate!r} must be > 0")
    moments = {"ua": [], "polars": []}
    for b in (flap_rate, -flap_rate):
        s = skew_bem.element_states(blade, wind, omega, pitch, options, skew_factor, n_azimuth, fixed_end_nodes,
                                    flap_rate=b)
        cl, cd = periodic_coefficients(s["alpha"], s["w"], s["chord"], blade.polars, ua, omega, speed_of_sound,
                                       dt, revolutions)
        pl = np.stack([np.interp(s["alpha"][:, i], p.alpha, p.cl) for i, p in enumerate(blade.polars)], axis=1)
        pd = np.stack([np.interp(s["alpha"][:, i], p.alpha, p.cd) for i, p in enumerate(blade.polars)], axis=1)
        for name, (c_l, c_d) in (("ua", (cl, cd)), ("polars", (pl, pd))):
            fn = 0.5 * rho * s["w"] ** 2 * s["chord"] * (c_l * np.cos(s["phi"]) + c_d * np.sin(s["phi"]))
            moments[name].append(np.trapezoid(fn * s["r"], s["r"], axis=1))
    beta = s["beta"]
    out = {}
    for name, (hi, lo) in moments.items():
        dm = (hi - lo) / (2.0 * flap_rate)
        out[name] = (-2.0 * float(np.mean(dm * np.cos(beta))), -2.0 * float(np.mean(dm * np.sin(beta))))
    lock = math.pi * rho * omega * float(np.trapezoid(blade.chord * blade.r ** 3, blade.r))
    return {"damping": out["ua"][0], "lag": out["ua"][1], "quasi_steady": out["polars"][0], "lock": lock,
            "ratio": out["ua"][0] / lock, "lag_ratio": out["ua"][1] / lock,
            "quasi_steady_ratio": out["polars"][0] / lock}
