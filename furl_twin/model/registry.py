"""Physics components by config choice and name: the one place the models are listed.

Each component file declares itself (a `Component`: the config choice that selects it, its name,
its kernel code, its schema fields, the output columns it fills). This list is what the config's
model choices are checked against (`check_schema`, run at import) and what `params.pack` takes the
kernel codes from; the kernel dispatches on the same codes through each module's `CODE`.
"""
from __future__ import annotations

from furl_twin import schema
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
#: the choice fields whose value is a component name (vane_polar names a polar: one vane model)
MODEL_FIELDS: tuple[str, ...] = tuple(c for c in BY_CHOICE if schema.BY_NAME[c].kind == "choice")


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


def check_schema() -> None:
    """Each model field's schema choices are the registered names, codes unique per field."""
    for choice in MODEL_FIELDS:
        names = set(BY_CHOICE[choice])
        listed = set(schema.BY_NAME[choice].choices)
        if names != listed:
            raise ConfigError(f"{choice}: schema choices {sorted(listed)} differ from the registered models {sorted(names)}")
        codes = [c.code for c in BY_CHOICE[choice].values()]
        if len(set(codes)) != len(codes):
            raise ConfigError(f"{choice}: two models share a kernel code ({sorted(codes)})")
    for c in COMPONENTS:
        for f in c.fields:
            schema.field(f)
        for o in c.outputs:
            if o not in lagrange.OUT_NAMES:
                raise ConfigError(f"{c.choice} {c.name!r}: output {o!r} is not an output column")


check_schema()
