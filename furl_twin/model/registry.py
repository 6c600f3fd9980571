"""Physics components by kind and name: the config's *_model fields choose from here.

Every component module has the same small contract: NAME, FIELDS (the schema fields it reads:
its parameters) and one numba function computing its outputs from its inputs (rotor: `loads`,
vane: `force`, wake: `deficit`, generator: `outputs`, dynamics: `evaluate`). The kernel dispatches
on the integer codes of furl_twin.model.params, which this registry ties to the names.
"""
from __future__ import annotations

from types import ModuleType

from furl_twin.errors import ConfigError
from furl_twin.model import params as P
from furl_twin.model.dynamics import lagrange
from furl_twin.model.generator import none as gen_none, table as gen_table
from furl_twin.model.rotor import fixed_tsr, free_speed
from furl_twin.model.vane import polar_vane
from furl_twin.model.wake import none as wake_none, parabolic

REGISTRY: dict[str, dict[str, ModuleType]] = {
    "dynamics": {lagrange.NAME: lagrange},
    "rotor": {fixed_tsr.NAME: fixed_tsr, free_speed.NAME: free_speed},
    "vane": {polar_vane.NAME: polar_vane},
    "wake": {parabolic.NAME: parabolic, wake_none.NAME: wake_none},
    "generator": {gen_none.NAME: gen_none, gen_table.NAME: gen_table},
}
CODES: dict[str, dict[str, int]] = {
    "rotor": P.ROTOR_MODELS,
    "wake": P.WAKE_MODELS,
    "generator": P.GENERATOR_MODELS,
}


def component(kind: str, name: str) -> ModuleType:
    """The module implementing component `name` of `kind`."""
    try:
        return REGISTRY[kind][name]
    except KeyError:
        known = ", ".join(REGISTRY.get(kind, {})) or "none"
        raise ConfigError(f"{kind} model {name!r} is unknown (known: {known})") from None


def chosen(values: dict) -> dict[str, ModuleType]:
    """The component modules a validated config selects."""
    return {
        "dynamics": lagrange,
        "rotor": component("rotor", values["rotor_model"]),
        "vane": polar_vane,
        "wake": component("wake", values["wake_model"]),
        "generator": component("generator", values["generator_model"]),
    }
