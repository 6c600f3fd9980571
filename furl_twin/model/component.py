"""The declaration every physics component makes of itself, and the registry collects.

`choice` is the config field that selects the component (rotor_model, rotor_aero, blade_flap,
wake_model, generator_model; vane_polar for the one vane model), `name` its value there, `code`
the number the kernel's parameter row carries for it, `summary` the phrase that describes it in
that field's help, `fields` the config fields that are its own parameters (declared here, in the
component's file, and collected by furl_twin.schema: they are refused when another model is
chosen) and `outputs` the output columns it fills (every model of a kind fills the same ones).
"""
from __future__ import annotations

from dataclasses import dataclass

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

    @property
    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)
