"""The turbine's config fields as ROS 2 parameters: descriptors, initial values and live changes.

Every field of furl_twin.schema that applies to the config's geometry parametrization becomes a
parameter of `furl_twin_sim` with the schema's description, unit and range (FloatingPointRange /
IntegerRange); fields that cannot change while the twin runs (`live=False`) are read-only. The
node's own settings (rate, mode, wind, ...) are declared separately by the node.

Initial values: the file named by the `config` parameter (default: the shipped paper turbine),
with any value given through `--ros-args -p NAME:=V` or `--params-file FILE` on top. Relative
file paths of a params file resolve against the package's config folder (where the shipped
configs and their blade and polar tables live); those of the `config` file against its folder.
"""
from __future__ import annotations

import difflib
import math
import sys
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from furl_twin import schema
from furl_twin.errors import ConfigError

_BIG = sys.float_info.max


def descriptor(f: schema.Field) -> ParameterDescriptor:
    """The ROS descriptor of a schema field (type, description with unit, range, read-only)."""
    unit = f" [{f.unit}]" if f.unit not in ("-", "") else ""
    d = ParameterDescriptor(name=f.name, description=f"{f.section}: {f.description}{unit}",
                            read_only=not f.live)
    if f.kind == "float":
        d.type = ParameterType.PARAMETER_DOUBLE
        d.floating_point_range = [FloatingPointRange(from_value=-_BIG if f.lo is None else float(f.lo),
                                                     to_value=_BIG if f.hi is None else float(f.hi), step=0.0)]
        d.additional_constraints = f"range {f.range_text()} {f.unit}".rstrip()
    elif f.kind == "int":
        d.type = ParameterType.PARAMETER_INTEGER
        d.integer_range = [IntegerRange(from_value=int(f.lo) if f.lo is not None else -(2 ** 62),
                                        to_value=int(f.hi) if f.hi is not None else 2 ** 62, step=1)]
        d.additional_constraints = f"range {f.range_text()}"
    elif f.kind == "bool":
        d.type = ParameterType.PARAMETER_BOOL
    else:
        d.type = ParameterType.PARAMETER_STRING
        if f.kind == "choice":
            d.additional_constraints = f.range_text()
    return d


def fields_for(values: dict[str, Any]) -> list[schema.Field]:
    """The schema fields that apply to these (validated) values' geometry parametrization."""
    par = values.get("parametrization", "paper")
    return [f for f in schema.FIELDS if schema.applies(f, par)]


def overrides_of(node) -> dict[str, Any]:
    """Schema values given to the node on the command line or in a params file."""
    given = getattr(node, "_parameter_overrides", {})
    out = {}
    for name, p in given.items():
        if name in schema.BY_NAME:
            out[name] = p.value
    return out


def initial_values(config: str, given: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """Validated turbine values: the config file (or the shipped default) with `given` on top.

    When `given` names its own geometry parametrization or is a whole config (every required value
    present), the shipped default is not used as a base. Returns (values, source description).
    """
    from furl_twin.io.config import config_dir, default_config_path, read_values, resolve_paths

    if config:
        path = Path(config).expanduser()
        base = read_values(path)
        base_dir = path.resolve().parent
        source = str(path)
    else:
        required = [f.name for f in schema.FIELDS if f.default is schema.REQUIRED]
        par = given.get("parametrization", "paper")
        whole = all(n in given for n in required if schema.applies(schema.BY_NAME[n], par))
        if "parametrization" in given or whole:
            base, source = {}, "parameters"
        else:
            base, source = read_values(default_config_path()), str(default_config_path())
        base_dir = config_dir()
    base = resolve_paths(base, base_dir)
    merged = {**base, **resolve_paths(given, config_dir() if not config else base_dir)}
    if "parametrization" in given and base.get("parametrization", "paper") != given["parametrization"]:
        merged = {k: v for k, v in merged.items()
                  if k in given or schema.applies(schema.BY_NAME[k], given["parametrization"])}
    return schema.validate_values(merged), source


def ros_value(f: schema.Field, value: Any) -> Any:
    """A validated value as the ROS parameter value (None stays unset)."""
    if value is None:
        return None
    if f.kind == "float":
        return float(value)
    if f.kind == "int":
        return int(value)
    return value


def declare_turbine(node, values: dict[str, Any]) -> list[str]:
    """Declare the turbine parameters on `node` with these values; returns their names."""
    names = []
    for f in fields_for(values):
        d = descriptor(f)
        v = ros_value(f, values.get(f.name))
        if v is None:
            node.declare_parameter(f.name, Parameter.Type(d.type), d, ignore_override=True)
        else:
            node.declare_parameter(f.name, v, d, ignore_override=True)
        names.append(f.name)
    return names


def number_coercer(node):
    """A pre-set callback: an integer given for a double parameter becomes that double
    (`ros2 param set /furl_twin_sim MT 9` means 9.0)."""
    def coerce(params: list[Parameter]) -> list[Parameter]:
        out = []
        for p in params:
            d = node._descriptors.get(p.name)
            if d is not None and d.type == ParameterType.PARAMETER_DOUBLE and p.type_ == Parameter.Type.INTEGER:
                out.append(Parameter(p.name, Parameter.Type.DOUBLE, float(p.value)))
            else:
                out.append(p)
        return out
    return coerce


def changes_of(params: list[Parameter], turbine_names: set[str]) -> dict[str, Any]:
    """{name: value} of the turbine parameters in a set request; refuses non-finite numbers."""
    changes = {}
    for p in params:
        if p.name not in turbine_names:
            continue
        v = p.value
        f = schema.BY_NAME[p.name]
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{f.section}.{p.name}: value {v!r} is not finite (range {f.range_text()} {f.unit})")
        changes[p.name] = v
    return changes


def declare_own(node, table: dict[str, tuple[Any, ParameterDescriptor]], fixed: dict[str, Any] | None = None) -> dict[str, Any]:
    """Declare a node's own parameters {name: (default, descriptor)}; returns their values.

    Values given on the command line are checked against the descriptor here, so a bad one is one
    ConfigError line (integers are accepted for doubles); `fixed` values ignore any override.
    """
    fixed = fixed or {}
    given = getattr(node, "_parameter_overrides", {})
    out = {}
    for name, (default, d) in table.items():
        value = fixed.get(name, given[name].value if name in given else default)
        value = _check_own(name, value, default, d)
        out[name] = node.declare_parameter(name, value, d, ignore_override=True).value
    return out


def _check_own(name: str, value: Any, default: Any, d: ParameterDescriptor) -> Any:
    kind = type(default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if type(value) is not kind:
        raise ConfigError(f"parameter {name}: expected a {kind.__name__}, got {value!r}")
    if kind is float:
        if not math.isfinite(value):
            raise ConfigError(f"parameter {name}: value {value!r} is not finite")
        for r in d.floating_point_range:
            if not r.from_value <= value <= r.to_value:
                raise ConfigError(f"parameter {name}: value {value:g} is out of range [{r.from_value:g}, {r.to_value:g}]")
    if kind is int:
        for r in d.integer_range:
            if not r.from_value <= value <= r.to_value:
                raise ConfigError(f"parameter {name}: value {value} is out of range [{r.from_value}, {r.to_value}]")
    return value


def check_unknown(node) -> None:
    """Refuse parameters given to the node that it does not have (a typo would be silently ignored)."""
    given = getattr(node, "_parameter_overrides", {})
    unknown = sorted(n for n in given if not node.has_parameter(n))
    if unknown:
        known = sorted(node._parameters)
        hints = []
        for u in unknown:
            near = difflib.get_close_matches(u, known, n=1, cutoff=0.6)
            hints.append(f"{u!r}" + (f" (did you mean {near[0]}?)" if near else ""))
        raise ConfigError(f"node {node.get_name()}: unknown parameter {', '.join(hints)}")
