"""Turbine config files: strict YAML in the form of a ROS 2 parameter file, read and written.

A config is a ROS 2 params file (so `--ros-args --params-file config/paper.yaml` works), with
flat parameter names from furl_twin.schema under the node key:

    furl_twin_sim:
      ros__parameters:
        MT: 8.0
        ...

(`/**` also works as the node key.) Unknown keys, wrong types, non-finite and out-of-range
values are refused with one line naming the field, and so are duplicate keys, nesting deeper than
MAX_NESTING, files that are not UTF-8 text; YAML 1.2 numbers (`1e5`, `1.0e5`) are numbers, as for
rcl's params-file parser. Files named in the config (blade table, vane polar, generator table) are
resolved relative to the config file and must lie in its folder, the shipped config folder or a
folder the user allows (`data_path`, FURL_TWIN_DATA_PATH) unless `allow_outside`. The tables the
values need are built by furl_twin.io.tables (`load_config` reads, validates, then builds).
"""
from __future__ import annotations

import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from furl_twin import schema
from furl_twin.errors import ConfigError
from furl_twin.io.tables import build_spec
from furl_twin.io.textfile import read_text
from furl_twin.schema import NOT_A_FILE, PATH_FIELDS
from furl_twin.sim.twin import TurbineSpec

NODE_KEYS = ("furl_twin_sim", "/**", "/furl_twin_sim")
def config_dir() -> Path:
    """The folder holding the shipped configs (repo checkout, or share/furl_twin/config)."""
    here = Path(__file__).resolve().parents[2] / "config"
    if (here / "paper.yaml").exists():
        return here
    try:  # a colcon/ament install: share/furl_twin of its own prefix, found through the ament index
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("furl_twin")) / "config"
    except (ImportError, LookupError, ValueError, OSError):  # OSError: no AMENT_PREFIX_PATH
        pass
    return Path(sys.prefix) / "share" / "furl_twin" / "config"


def default_config_path() -> Path:
    return config_dir() / "paper.yaml"


MAX_CONFIG_BYTES = 1_000_000
MAX_NESTING = 32
DATA_PATH_ENV = "FURL_TWIN_DATA_PATH"
# YAML 1.2 core floats (1e5, 1.0e5, -.5, 5.) that YAML 1.1, and so PyYAML, reads as strings
_YAML12_FLOAT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that reads YAML 1.2 floats as numbers, refuses duplicate keys, deep nesting and
    aliases (`*name`: a few lines of them expand to gigabytes, and no config needs one)."""

    def __init__(self, stream, where: str) -> None:
        super().__init__(stream)
        self._where = where
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_NESTING:
                mark = self.peek_event().start_mark
                raise ConfigError(f"config {self._where}: line {mark.line + 1}: nested deeper than {MAX_NESTING} levels")
            if self.check_event(yaml.AliasEvent):
                mark = self.peek_event().start_mark
                raise ConfigError(f"config {self._where}: line {mark.line + 1}: YAML aliases (*name) are not allowed; "
                                  "write the value out")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:
                    continue  # unhashable: SafeLoader refuses it below
                if first is not None:
                    raise ConfigError(f"config {self._where}: line {key_node.start_mark.line + 1}: duplicate key "
                                      f"{str(key)[:60]!r} (first given on line {first})")
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+.0123456789"))


def parse_yaml(text: str, where: str | Path) -> Any:
    """YAML text read strictly (see _StrictLoader); every problem is one ConfigError line."""
    loader = None
    try:
        loader = _StrictLoader(text, str(where))
        return loader.get_single_data()
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" line {mark.line + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(e, "problem", None) or e).split())
        raise ConfigError(f"config {where}:{at} is not valid YAML ({problem})") from None
    except RecursionError:
        raise ConfigError(f"config {where}: nested too deeply") from None
    except (ValueError, OverflowError) as e:  # e.g. an integer of more digits than Python converts
        if isinstance(e, ConfigError):
            raise
        why = "an integer with too many digits" if "digits" in str(e) else " ".join(str(e).split())[:120]
        raise ConfigError(f"config {where}: a value cannot be read ({why})") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_values(path: str | Path) -> dict[str, Any]:
    """The flat {name: value} mapping of a config file, keys checked against the schema."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config {path}: no such file")
    doc = parse_yaml(read_text(p, ConfigError, "config", MAX_CONFIG_BYTES, shown=f"config {path}"), path)
    if not isinstance(doc, dict):
        raise ConfigError(f"config {path}: expected a mapping at the top level")
    keys = [k for k in doc if k in NODE_KEYS]
    extra = [k for k in doc if k not in NODE_KEYS]
    if extra or len(keys) != 1:
        raise ConfigError(f"config {path}: top level must be one node key ('furl_twin_sim:' or '/**:'), "
                          f"found {[str(k)[:40] for k in list(doc)[:5]]}")
    node = doc[keys[0]]
    if not isinstance(node, dict) or set(node) != {"ros__parameters"} or not isinstance(node["ros__parameters"], dict):
        raise ConfigError(f"config {path}: {keys[0]} must hold exactly one mapping 'ros__parameters'")
    values = dict(node["ros__parameters"])
    for k in values:
        if k not in schema.BY_NAME:
            near = [n for n in schema.BY_NAME if n.lower() == str(k).lower()]
            hint = f" (did you mean {near[0]}?)" if near else ""
            raise ConfigError(f"config {path}: unknown key {str(k)[:60]!r}{hint}")
    return values


def data_roots(base: str | Path, extra: Sequence[str | Path] = ()) -> list[Path]:
    """Folders a config's files may lie in: its own folder, the shipped configs, `extra` and FURL_TWIN_DATA_PATH."""
    env = [e for e in os.environ.get(DATA_PATH_ENV, "").split(os.pathsep) if e]
    return [Path(os.path.abspath(r)) for r in (base, config_dir(), *extra, *env)]


def _inside(q: Path, roots: Sequence[Path]) -> bool:
    cand = q.resolve()
    return any(cand == root or root in cand.parents for root in (r.resolve() for r in roots))


def resolve_paths(values: dict[str, Any], base: Path, *, data_path: Sequence[str | Path] = (),
                  allow_outside: bool = False) -> dict[str, Any]:
    """Make the file fields absolute (relative to `base`); 'flat_plate' is not a file.

    A file outside `data_roots(base, data_path)` (an absolute path elsewhere, a `..` escape) is
    refused unless `allow_outside`. Symbolic links are resolved before the check: a link inside
    the folder to a file outside it is outside (the folders themselves may be links).
    """
    out = dict(values)
    base = Path(os.path.abspath(base))
    roots = data_roots(base, data_path)
    for k in PATH_FIELDS:
        v = out.get(k)
        if isinstance(v, str) and v and v not in NOT_A_FILE:
            if "\x00" in v:
                raise ConfigError(f"{schema.BY_NAME[k].section}.{k}: file name contains a NUL byte")
            q = Path(os.path.normpath(base / Path(v).expanduser()))
            if not allow_outside and not _inside(q, roots):
                raise ConfigError(f"{schema.BY_NAME[k].section}.{k}: file {v!r} is outside the config's folder {base} "
                                  f"(allow a folder with {DATA_PATH_ENV} or load_config(data_path=...))")
            out[k] = str(q.resolve())
    return out


def load_config(path: str | Path | None = None, *, data_path: Sequence[str | Path] = (), allow_outside: bool = False,
                **overrides: Any) -> TurbineSpec:
    """Read, validate and build the model inputs of a config file (default: the paper turbine).

    Files the config names must lie in its folder, the shipped config folder, a `data_path`
    folder or one of FURL_TWIN_DATA_PATH, unless `allow_outside`."""
    p = Path(path) if path is not None else default_config_path()
    raw = read_values(p)
    schema.check_models(raw)  # the file's model fields against the file's own model choices
    raw.update(overrides)
    values = schema.validate_values(resolve_paths(raw, p.parent, data_path=data_path, allow_outside=allow_outside),
                                    given=overrides)
    return build_spec(values, source=str(p))


def dump_values(values: dict[str, Any], comments: dict[str, str] | None = None, header: str = "") -> str:
    """A config file text for `values`, grouped by schema section, with optional per-key comments."""
    comments = comments or {}
    lines = [("# " + ln).rstrip() for ln in header.splitlines()] if header else []
    lines += ["furl_twin_sim:", "  ros__parameters:"]
    for section in schema.SECTIONS:
        fields = [f for f in schema.FIELDS if f.section == section and f.name in values and values[f.name] is not None]
        if not fields:
            continue
        lines.append(f"    # --- {section}")
        for f in fields:
            text = yaml.safe_dump({f.name: values[f.name]}, default_flow_style=True, width=1000).strip()[1:-1]
            note = comments.get(f.name, "")
            unit = f" [{f.unit}]" if f.unit not in ("-", "") else ""
            tail = f"  #{unit} {note}".rstrip() if (note or unit) else ""
            lines.append(f"    {text}{tail}")
    return "\n".join(lines) + "\n"
