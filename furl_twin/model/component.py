"""The declaration every physics component makes of itself, and the registry collects.

`choice` is the config field that selects the component (rotor_model, rotor_aero, blade_flap,
wake_model, generator_model, vane_model), `name` its value there, `code` the number the kernel's
parameter row carries for it, `summary` the phrase that describes it in that field's help,
`fields` the config fields that are its own parameters (declared here, in the component's file,
and collected by furl_twin.schema: they are refused when another model is chosen), `outputs` the
output columns it fills (every model of a kind fills the same ones) and `pack` what it puts in
its slots of the kernel's parameter row (default: its numeric fields in declared order, a
choice as the index of its value, `_deg` in radians).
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
    outputs: tuple[str, ...] = ()
    pack: Callable[[dict[str, Any]], tuple[float, ...]] | None = None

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
