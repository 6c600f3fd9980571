"""Rotor aerodynamics: steady blade-element momentum (BEM) and the non-dimensional tables the
dynamics kernel interpolates (CT, CQ, CP, mean induction against tip-speed ratio)."""
from furl_twin.model.rotor.bem import (
    BemOptions,
    BemResult,
    Blade,
    RotorTables,
    bem_solve,
    optimal_tsr,
    rotor_tables,
    runaway_tsr,
)

__all__ = [
    "BemOptions",
    "BemResult",
    "Blade",
    "RotorTables",
    "bem_solve",
    "optimal_tsr",
    "rotor_tables",
    "runaway_tsr",
]
