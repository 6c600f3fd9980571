"""The declaration every physics component makes of itself, and the registry collects.

`choice` is the schema field that selects the component (rotor_model, rotor_aero, blade_flap,
wake_model, generator_model, vane_polar), `name` its value there, `code` the number the kernel's
parameter row carries for it, `fields` the schema fields that are its parameters and `outputs`
the output columns it fills (every model of a kind fills the same ones).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Component:
    """One physics model: which config choice selects it, its kernel code and its fields."""

    choice: str
    name: str
    code: int
    fields: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
