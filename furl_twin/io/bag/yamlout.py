"""A small YAML emitter laid out like yaml-cpp's, so bag metadata text looks as rosbag2 writes it.

Block style only: two-space indentation, sequences under a key indented with ``- ``, empty
sequences as ``[]``, empty maps as ``{}``, None as ``~``, and strings double-quoted only where a
plain scalar would read back as something else.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from typing import Any

_PLAIN = re.compile(r"^[A-Za-z_/.][A-Za-z0-9_/.\-]*$")
_RESERVED = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "~", ".inf", ".nan"}


def scalar(value: Any) -> str:
    """One scalar as yaml-cpp would print it."""
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if _PLAIN.match(text) and text.lower() not in _RESERVED:
        return text
    return json.dumps(text, ensure_ascii=False)


def _lines(value: Any, indent: int) -> list[str]:
    pad = " " * indent
    if isinstance(value, Mapping):
        if not value:
            return [pad + "{}"]
        out = []
        for key, item in value.items():
            if isinstance(item, (Mapping, list, tuple)) and item:
                out.append(f"{pad}{scalar(key)}:")
                out.extend(_lines(item, indent + 2))
            elif isinstance(item, (Mapping, list, tuple)):
                out.append(f"{pad}{scalar(key)}:")
                out.append(pad + "  " + ("{}" if isinstance(item, Mapping) else "[]"))
            else:
                out.append(f"{pad}{scalar(key)}: {scalar(item)}")
        return out
    if isinstance(value, Sequence) and not isinstance(value, str):
        if not value:
            return [pad + "[]"]
        out = []
        for item in value:
            sub = _lines(item, indent + 2)
            if isinstance(item, (Mapping, list, tuple)) and item:
                out.append(pad + "- " + sub[0][indent + 2 :])
                out.extend(sub[1:])
            else:
                out.append(pad + "- " + sub[0].lstrip())
        return out
    return [pad + scalar(value)]


def dump(value: Any) -> str:
    """Block YAML text of ``value`` (no trailing newline, as yaml-cpp's ``Dump``)."""
    return "\n".join(_lines(value, 0))
