"""Physics components by config choice and name: the one place the models are listed.

Each module listed in MODULES declares its models (COMPONENT, or COMPONENTS for several): the
config choice that selects each, its name, its kernel code, a summary, its own config fields, what
it packs into the kernel's parameter row, and what the rest of the twin asks of it
(furl_twin.model.component). From this list furl_twin.schema takes each model choice's names, help
text and the models' own fields, `params.pack` the kernel codes and parameters,
furl_twin.model.dispatch the kernel's calls of each kind's contract functions, the twin the
models' stability terms and tables.
"""
from __future__ import annotations

from importlib import import_module
from types import ModuleType

from furl_twin.errors import ConfigError
from furl_twin.model.component import Component

#: every physics model's module, under furl_twin.model: a new model is one new file and one line here;
#: each kind's first model listed is its default
MODULES: tuple[str, ...] = (
    "rotor.fixed_tsr",
    "rotor.free_speed",
    "rotor.cos2",
    "rotor.skewed",
    "rotor.rigid_blades",
    "rotor.spring_hinge",
    "vane.polar_vane",
    "wake.parabolic",
    "wake.none",
    "generator.none",
    "generator.table",
)


def _declared(module: ModuleType) -> tuple[Component, ...]:
    return tuple(getattr(module, "COMPONENTS", None) or (module.COMPONENT,))


_MODULES = [import_module(f"furl_twin.model.{m}") for m in MODULES]
COMPONENTS: tuple[Component, ...] = tuple(c for m in _MODULES for c in _declared(m))
#: the module that implements each (choice, name)
MODULE_OF: dict[tuple[str, str], ModuleType] = {(c.choice, c.name): m for m in _MODULES for c in _declared(m)}
BY_CHOICE: dict[str, dict[str, Component]] = {}
for _c in COMPONENTS:
    BY_CHOICE.setdefault(_c.choice, {})[_c.name] = _c
#: the config fields whose value names a model
MODEL_FIELDS: tuple[str, ...] = tuple(BY_CHOICE)
#: each model's own field -> the (choice, name) of the models it belongs to
OWNERS: dict[str, tuple[tuple[str, str], ...]] = {}
for _c in COMPONENTS:
    for _f in _c.fields:
        OWNERS[_f.name] = OWNERS.get(_f.name, ()) + ((_c.choice, _c.name),)


def component(choice: str, name: str) -> Component:
    """The component that config field `choice` selects with value `name`."""
    try:
        return BY_CHOICE[choice][name]
    except KeyError:
        known = ", ".join(BY_CHOICE.get(choice, {})) or "none"
        raise ConfigError(f"{choice}: model {name!r} is unknown (known: {known})") from None


def code(choice: str, name: str) -> int:
    """The kernel code of the model `name` of config field `choice`."""
    return component(choice, name).code


def check(out_names: tuple[str, ...], nargs: int) -> None:
    """Kernel codes unique per choice, own fields declared once and packed within `nargs` slots,
    degrees of freedom among the kernel's columns (the contract functions: dispatch.check, which the
    kernel calls after this)."""
    seen: dict[str, str] = {}
    for choice, models in BY_CHOICE.items():
        codes = [c.code for c in models.values()]
        if len(set(codes)) != len(codes):
            raise ConfigError(f"{choice}: two models share a kernel code ({sorted(codes)})")
    for c in COMPONENTS:
        who = f"{c.choice} {c.name!r}"
        for f in c.fields:
            other = seen.setdefault(f.name, who)
            if other != who:
                raise ConfigError(f"{who}: field {f.name!r} is already declared by {other}")
        if c.pack is None and len(c.fields) > nargs:
            raise ConfigError(f"{who}: {len(c.fields)} own fields, more than the {nargs} parameter slots of a model")
        for o in c.dofs:
            if o not in out_names:
                raise ConfigError(f"{who}: degree of freedom {o!r} is not an output column")
