"""Blade design by Schmitz's optimum (wake rotation included), for rotors the sources do not give.

For design tip-speed ratio λ, local λ_r = λ r/R, the optimum inflow angle is
φ = (2/3)·atan(1/λ_r) and the chord c = 16πr/(B c_l,d)·sin²(atan(1/λ_r)/3) (Schmitz; e.g.
Gasch & Twele, Wind Power Plants, §5); the twist puts the section at its design angle of attack,
twist = φ − α_d (positive towards feather, at zero pitch). Small-turbine practice caps the root
chord; `max_chord` does that.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import ModelError


def schmitz_blade(tip_radius: float, hub_radius: float, n_blades: int, design_tsr: float,
                  design_alpha: float, design_cl: float, n_stations: int = 15,
                  max_chord: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, chord, twist) of a Schmitz-optimum blade on n_stations radii, cosine-spaced towards
    the tip, from the hub to the tip (m, m, rad)."""
    if not (0.0 <= hub_radius < tip_radius) or not math.isfinite(tip_radius):
        raise ModelError(f"schmitz blade: need 0 <= hub radius ({hub_radius:g}) < tip radius ({tip_radius:g}) m")
    if not (design_tsr > 0.0 and design_cl > 0.0 and n_blades >= 1 and n_stations >= 3):
        raise ModelError("schmitz blade: design tsr and cl must be > 0, n_blades >= 1, n_stations >= 3")
    u = np.linspace(0.0, 1.0, int(n_stations))
    r = hub_radius + (tip_radius - hub_radius) * np.sin(0.5 * np.pi * u)
    lam_r = design_tsr * r / tip_radius
    psi = np.arctan(1.0 / lam_r)
    chord = 16.0 * np.pi * r / (n_blades * design_cl) * np.sin(psi / 3.0) ** 2
    if max_chord is not None:
        chord = np.minimum(chord, max_chord)
    twist = 2.0 / 3.0 * psi - design_alpha
    return r, chord, twist
