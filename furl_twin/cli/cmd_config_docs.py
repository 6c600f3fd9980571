"""`furl-twin config-docs`: docs/config.md from the schema (the one description of every field)."""
from __future__ import annotations

import textwrap
from pathlib import Path

from furl_twin import schema
from furl_twin.model import registry

NAME = "config-docs"
ORDER = 95
HELP = "write the config reference (docs/config.md) from the schema"
EXAMPLES = (
    'furl-twin config-docs -o out/config.md',
)

OUTPUTS = {"output": "file"}
#: a description longer than this (characters) goes in a list below its section's table, so a row stays readable
LONG_DESCRIPTION = 300


def render() -> str:
    lines = ["# Config reference", "",
             "Generated from `furl_twin/schema.py` by `furl-twin config-docs -o docs/config.md`; do not edit by hand.",
             "A config is a ROS 2 parameter file: these names sit flat under `furl_twin_sim: ros__parameters:`.",
             "`live`: can be changed while the twin runs (ROS parameter or `Twin.set_params`).",
             "A model's own fields follow the choice that selects it and are declared in the model's file "
             "(docs/architecture.md); set while another model is chosen, they are refused.", ""]
    for section in schema.SECTIONS:
        lines += [f"## {section}", "", "| name | unit | default | range | live | description |", "|---|---|---|---|---|---|"]
        notes = []
        for f in schema.FIELDS:
            if f.section != section:
                continue
            default = "required" if f.default is schema.REQUIRED else ("—" if f.default is None else f"`{f.default}`")
            rng = f.range_text() if f.kind in ("float", "int", "choice") else ""
            only = f" (geometry `{f.only_for}` only)" if f.only_for else ""
            if f.name in registry.OWNERS:
                only += " (only with " + " or ".join(f"{c} `{m}`" for c, m in registry.OWNERS[f.name]) + ")"
            text = f"{f.description}{only}"
            if len(text) > LONG_DESCRIPTION:
                notes.append(textwrap.fill(f"- `{f.name}`: {text}", width=100, subsequent_indent="  ",
                                           break_long_words=False, break_on_hyphens=False))
                text = "below the table"
            lines.append(f"| `{f.name}` | {f.unit} | {default} | {rng} | {'yes' if f.live else 'no'} | {text} |")
        lines += [""] + (notes + [""] if notes else [])
    return "\n".join(lines)


def add_arguments(p) -> None:
    p.add_argument("-o", "--out", "--output", dest="output", metavar="FILE", help="write here instead of stdout")


def run(args) -> int:
    text = render()
    if args.output:
        Path(args.output).write_text(text)
        print(f"furl-twin config-docs: wrote {Path(args.output).resolve()}")
    else:
        print(text)
    return 0
