"""A turbine spec with simple closed-form tables, for physics tests independent of BEM data."""
from __future__ import annotations

import math

import numpy as np

from furl_twin import schema
from furl_twin.sim.twin import TurbineSpec

PAPER_LIKE = dict(J_gy=5.0, L1=-0.11, L2=0.033, L3=1.01, L4=0.22, L5=0.11, dL3=0.43, dL4=0.034, beta_deg=0.0,
                  gamma_deg=18.75, MT=8.0, J_ot=1.0, blade_file="unused", R=1.1, R_hub=0.1, vane_area=0.5,
                  furl_upper_deg=66.0)


def flat_plate(alpha: np.ndarray, slope: float = 3.0, stall: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    cl = np.where(np.abs(alpha) < stall, slope * alpha, 1.2 * np.sin(2 * alpha) / 2 * (slope * stall / (0.6 * math.sin(2 * stall))))
    cd = 0.02 + 1.2 * np.sin(alpha) ** 2
    return cl, cd


def spec(ct: float = 0.8, a: float = 0.3, rotor: bool = True, vane: bool = True, **values) -> TurbineSpec:
    """The paper-like turbine with `values` changed; `rotor=False` zeroes its thrust and torque
    coefficients and `vane=False` its vane polar: the aerodynamics off, which the config's bounds on
    thrust_scale and vane_area (> 0) do not allow (the wake's induction `a` stays)."""
    v = schema.validate_values({**PAPER_LIKE, **values})
    alpha = np.linspace(-math.pi, math.pi, 1441)
    cl, cd = flat_plate(alpha) if vane else (np.zeros_like(alpha), np.zeros_like(alpha))
    tsr = np.linspace(0.0, 20.0, 201)
    on = 1.0 if rotor else 0.0
    return TurbineSpec(values=v, rotor_tsr=tsr, rotor_ct=np.full_like(tsr, ct * on),
                       rotor_cq=np.full_like(tsr, 0.05 * on), rotor_a=np.full_like(tsr, a), vane_alpha=alpha,
                       vane_cl=cl, vane_cd=cd)
