"""Physics components by config choice and name: the one place the models are listed.

Each component file declares itself (a `Component`: the config choice that selects it, its name,
its kernel code, a summary, its own config fields, the output columns it fills). From this list
furl_twin.schema takes each model choice's names, help text and the models' own fields, and
`params.pack` the kernel codes; the kernel dispatches on the same codes through each module's `CODE`.
"""
from __future__ import annotations

from furl_twin.errors import ConfigError
from furl_twin.model.component import Component
from furl_twin.model.dynamics import lagrange
from furl_twin.model.generator import none as gen_none, table as gen_table
from furl_twin.model.rotor import cos2, fixed_tsr, free_speed, skewed
from furl_twin.model.vane import polar_vane
from furl_twin.model.wake import none as wake_none, parabolic

COMPONENTS: tuple[Component, ...] = (
    fixed_tsr.COMPONENT,
    free_speed.COMPONENT,
    cos2.COMPONENT,
    skewed.COMPONENT,
    skewed.RIGID,
    skewed.SPRING_HINGE,
    polar_vane.COMPONENT,
    parabolic.COMPONENT,
    wake_none.COMPONENT,
    gen_none.COMPONENT,
    gen_table.COMPONENT,
)
BY_CHOICE: dict[str, dict[str, Component]] = {}
for _c in COMPONENTS:
    BY_CHOICE.setdefault(_c.choice, {})[_c.name] = _c
#: the config fields whose value names a model (vane_polar names a polar file for the one vane model)
MODEL_FIELDS: tuple[str, ...] = tuple(c for c in BY_CHOICE if c != polar_vane.COMPONENT.choice)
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


def check(out_names: tuple[str, ...]) -> None:
    """Kernel codes unique per choice, names and own fields unique, outputs among the kernel's columns."""
    seen: dict[str, str] = {}
    for choice, models in BY_CHOICE.items():
        codes = [c.code for c in models.values()]
        if len(set(codes)) != len(codes):
            raise ConfigError(f"{choice}: two models share a kernel code ({sorted(codes)})")
    for c in COMPONENTS:
        for f in c.fields:
            other = seen.setdefault(f.name, f"{c.choice} {c.name!r}")
            if other != f"{c.choice} {c.name!r}":
                raise ConfigError(f"{c.choice} {c.name!r}: field {f.name!r} is already declared by {other}")
        for o in c.outputs:
            if o not in out_names:
                raise ConfigError(f"{c.choice} {c.name!r}: output {o!r} is not an output column")


check(lagrange.OUT_NAMES)
