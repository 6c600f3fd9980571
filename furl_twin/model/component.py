"""The declaration every physics component makes of itself, and the registry collects.

`choice` is the config field that selects the component (rotor_model, rotor_aero, blade_flap,
wake_model, generator_model, vane_model), `name` its value there, `code` the number the kernel's
parameter row carries for it, `summary` the phrase that describes it in that field's help,
`fields` the config fields that are its own parameters (declared here, in the component's file,
and collected by furl_twin.schema: they are refused when another model is chosen) and `pack` what
it puts in its slots of the kernel's parameter row (default: its numeric fields in declared order,
a choice as the index of its value, `_deg` in radians).

What the rest of the twin needs to know of a model it asks the model, never its name (all optional):
`dofs` the state columns it makes degrees of freedom; `check(values)` refuses combinations of
individually valid values; for the physics step's stability limit (furl_twin.sim.twin)
`yaw_damping(values, geometry)` the most yaw damping it adds, `speed_damping(values, tables, wind)`
a rotor-speed DOF's inertia and torque slope, `torque_slope(values, tables)` a generator's,
`aero_damping(values, geometry, wind, furl_angles)` a vane's damping on (yaw, furl); for the
kernel's lookup tables `table_sets` the sets of tables it needs built (furl_twin.io.tables builds
each) and `kernel_tables(values, tables)` its rows of them and their grids.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from furl_twin.fields import Field


@dataclass(frozen=True)
class Component:
    """One physics model: which config choice selects it, its kernel code and its own fields."""

    choice: str
    name: str
    code: int
    summary: str = ""
    fields: tuple[Field, ...] = ()
    pack: Callable[[dict[str, Any]], tuple[float, ...]] | None = None
    dofs: tuple[str, ...] = ()
    check: Callable[[dict[str, Any]], None] | None = None
    #: (values, geometry) -> (N·m·s/rad, the field to name when it needs too short a step, what it is)
    yaw_damping: Callable[[dict[str, Any], Any], tuple[float, str, str]] | None = None
    #: (values, tables, wind m/s) -> (kg·m² the rotor's inertia, N·m·s/rad the aerodynamic torque's
    #: largest slope, the field holding the inertia)
    speed_damping: Callable[[dict[str, Any], Any, float], tuple[float, float, str]] | None = None
    #: (values, tables) -> N·m·s/rad, the largest slope of the torque on the rotor shaft
    torque_slope: Callable[[dict[str, Any], Any], float] | None = None
    #: (values, geometry, wind m/s, furl angles rad) -> (k, 2, 2) N·m·s/rad on (yaw, furl)
    aero_damping: Callable[[dict[str, Any], Any, float, Any], Any] | None = None
    table_sets: tuple[str, ...] = ()
    #: (values, tables) -> ({kernel table row: curve}, {parameter-row slot: grid value})
    kernel_tables: Callable[[dict[str, Any], Any], tuple[dict[int, Any], dict[int, float]]] | None = None

    def args(self, v: dict[str, Any]) -> tuple[float, ...]:
        """This model's own parameters, as the kernel reads them at its choice's base slot."""
        if self.pack is not None:
            return tuple(float(x) for x in self.pack(v))
        out = []
        for f in self.fields:
            x = v[f.name]
            if f.kind == "choice":
                out.append(float(f.choices.index(x)))
            elif f.kind in ("float", "int", "bool"):
                out.append(math.radians(x) if f.name.endswith("_deg") else float(x))
            else:
                raise TypeError(f"{self.choice} {self.name!r}: field {f.name!r} ({f.kind}) has no number: give the component a pack")
        return tuple(out)
