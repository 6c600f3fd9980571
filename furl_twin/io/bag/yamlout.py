"""Bag metadata YAML through PyYAML, laid out as rosbag2 (yaml-cpp) writes it.

Block style, two-space indentation with sequences indented under their key, keys in the order
given, None as ``~``; PyYAML quotes whatever would read back as something else (``'.5'``,
``'yes'``), writes ``.inf``/``.nan`` as YAML floats and non-ASCII as escapes (PyYAML's literal
output of some, e.g. U+0085, does not read back), so :func:`yaml.safe_load` returns what went in.
"""

from __future__ import annotations

from typing import Any

import yaml


class _Dumper(yaml.SafeDumper):
    """SafeDumper that indents block sequences under their key (yaml-cpp's layout)."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def _none(dumper: yaml.SafeDumper, _value: None) -> yaml.ScalarNode:
    return dumper.represent_scalar("tag:yaml.org,2002:null", "~")


_Dumper.add_representer(type(None), _none)
_Dumper.add_representer(tuple, yaml.SafeDumper.represent_list)


def dump(value: Any) -> str:
    """Block YAML text of a mapping or sequence ``value`` (no trailing newline, as yaml-cpp's ``Dump``)."""
    text = yaml.dump(
        value, Dumper=_Dumper, default_flow_style=False, sort_keys=False, allow_unicode=False, width=2**31 - 1
    )
    return text[:-1] if text.endswith("\n") else text
