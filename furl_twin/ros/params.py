"""The turbine's config fields as ROS 2 parameters: descriptors, initial values and live changes.

Every field of furl_twin.schema that applies to the config's geometry parametrization becomes a
parameter of `furl_twin_sim` with the schema's description, unit and range (FloatingPointRange /
IntegerRange); fields that cannot change while the twin runs (`live=False`) are read-only. Each
node's own settings (rate, mode, wind, ...) are one `Table` in its module: the parameters with
their descriptors, and the `furl-twin` command-line arguments that set them.

Initial values: the file named by the `config` parameter (default: the shipped paper turbine),
with any value given through `--ros-args -p NAME:=V` or `--params-file FILE` on top. Relative
file paths of a params file resolve against the package's config folder (where the shipped
configs and their blade and polar tables live); those of the `config` file against its folder.
"""
from __future__ import annotations

import difflib
import math
import sys
import time
import dataclasses
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from furl_twin import schema
from furl_twin.errors import ConfigError, ParameterError

_BIG = sys.float_info.max


def descriptor(f: schema.Field) -> ParameterDescriptor:
    """The ROS descriptor of a field (type, description with unit, range, read-only): the one builder
    for the turbine's fields (furl_twin.schema) and the nodes' own (`node_field`)."""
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
    elif f.kind == "strings":
        d.type = ParameterType.PARAMETER_STRING_ARRAY
    else:
        d.type = ParameterType.PARAMETER_STRING
        if f.kind == "choice":
            d.additional_constraints = f.range_text()
    return d


_KINDS = {float: "float", int: "int", bool: "bool", str: "str", list: "strings"}


def node_field(node: str, name: str, default: Any, description: str, *, unit: str = "", lo=None, hi=None,
               live: bool = False, choices: tuple[str, ...] = ()) -> schema.Field:
    """A node's own parameter as a schema.Field (section: the node's name), kind from the default's type."""
    kind = "choice" if choices else _KINDS[type(default)]
    return schema.Field(name, node, unit, description, default, lo, hi, kind=kind, choices=choices, live=live)


def resolved_path(text: str) -> str:
    """A command line's path as the absolute path a node gets (its working folder may differ)."""
    return str(Path(text).expanduser().resolve())


@dataclass(frozen=True)
class Flag:
    """The command-line argument (argparse `dest`) that sets a parameter; `value(arg)` makes its
    value (default: the argument as the parameter's kind). An argument left out (None, False for a
    switch, or empty) sets nothing."""

    dest: str
    value: Callable[[Any], Any] | None = None


class Table(dict):
    """A node's own parameters, {name: `node_field`}, and the command-line arguments that set them
    (`flags`, {parameter: Flag}, also for rclpy's own parameters such as use_sim_time)."""

    def __init__(self, node: str, flags: dict[str, Flag] | None = None):
        super().__init__()
        self.node = node
        self.flags: dict[str, Flag] = dict(flags or {})

    @classmethod
    def of(cls, node: str, settings: type, flags: dict[str, str | Flag]) -> "Table":
        """The table of a settings dataclass whose fields carry their texts (`furl_twin.sim.stepper.SimSettings`)."""
        table = cls(node)
        for f in dataclasses.fields(settings):
            md = dict(f.metadata)
            table.add(f.name, f.default, md.pop("text"), flag=flags.get(f.name), **md)
        return table

    def add(self, name: str, default: Any, text: str, *, flag: str | Flag | None = None, **kw) -> "Table":
        """Add a parameter (`node_field`'s arguments) set by `flag` (a dest, or a Flag); returns the table."""
        self[name] = node_field(self.node, name, default, text, **kw)
        if flag is not None:
            self.flags[name] = flag if isinstance(flag, Flag) else Flag(flag)
        return self

    def overrides(self, args, skip: tuple[str, ...] = ()) -> list[Parameter]:
        """The parameters the parsed command line `args` sets (but those in `skip`)."""
        out = []
        for name, flag in self.flags.items():
            arg = getattr(args, flag.dest, None)
            if name in skip or arg is None or arg is False or arg == "":
                continue
            f = self.get(name)
            value = flag.value(arg) if flag.value else _KIND_OF[f.kind](arg) if f is not None else arg
            out.append(Parameter(name, value=value))
        return out


_KIND_OF = {"float": float, "int": int, "bool": bool, "str": str, "choice": str, "strings": list}


def fields_for(values: dict[str, Any]) -> list[schema.Field]:
    """The schema fields that apply to these (validated) values' geometry parametrization."""
    par = values.get("parametrization", "paper")
    return [f for f in schema.FIELDS if schema.applies(f, par)]


#: Parameters rclpy declares on every node itself (an override of them is not unknown).
RCLPY_OWN = frozenset({"use_sim_time", "start_type_description_service"})
NODE_OPTIONS = {"automatically_declare_parameters_from_overrides": True}  # so the overrides are public parameters
_GIVEN: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # node -> {name: value} given to it
_OWN: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # node -> {"turbine"/"own": the names it declared}


def given(node) -> dict[str, Any]:
    """Every parameter given to the node (command line, params file, constructor), {name: value}.

    The nodes are made with NODE_OPTIONS, so rclpy declares each override as a parameter; they are
    read once, through public APIs, before the node declares its own."""
    if node not in _GIVEN:
        _GIVEN[node] = {name: p.value for name, p in node.get_parameters_by_prefix("").items()}
    return _GIVEN[node]


def _declare(node, name: str, value: Any, d: ParameterDescriptor):
    """Declare `name` with this descriptor, replacing rclpy's untyped declaration of an override."""
    given(node)
    if node.has_parameter(name):
        node.undeclare_parameter(name)
    if value is None:
        return node.declare_parameter(name, Parameter.Type(d.type), d, ignore_override=True)
    return node.declare_parameter(name, value, d, ignore_override=True)


def overrides_of(node) -> dict[str, Any]:
    """Schema values given to the node on the command line or in a params file."""
    return {name: v for name, v in given(node).items() if name in schema.BY_NAME}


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
    schema.check_models(base)
    return schema.validate_values(merged, given=given), source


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
        _declare(node, f.name, ros_value(f, values.get(f.name)), descriptor(f))
        names.append(f.name)
    _OWN.setdefault(node, {})["turbine"] = set(names)
    return names


def number_coercer(node):
    """A pre-set callback: an integer given for a double parameter becomes that double
    (`ros2 param set /furl_twin_sim MT 9` means 9.0)."""
    def coerce(params: list[Parameter]) -> list[Parameter]:
        out = []
        for p in params:
            d = node.describe_parameter(p.name) if node.has_parameter(p.name) else None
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


def declare_own(node, fields: dict[str, schema.Field], fixed: dict[str, Any] | None = None) -> dict[str, Any]:
    """Declare a node's own parameters ({name: `node_field`}); returns their values.

    Values given on the command line are checked against the field here, so a bad one is one
    ConfigError line (integers are accepted for doubles); `fixed` values ignore any override.
    """
    fixed = fixed or {}
    have = given(node)
    out = {}
    for f in fields.values():
        value = fixed.get(f.name, have.get(f.name, f.default))
        value = check_own(f, value)
        out[f.name] = _declare(node, f.name, value, descriptor(f)).value
    _OWN.setdefault(node, {})["own"] = set(out)
    return out


def check_own(f: schema.Field, value: Any) -> Any:
    """A value for a node's own field, coerced (an integer for a double) or a ConfigError naming it."""
    kind = type(f.default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind is list and isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
        return list(value)
    if type(value) is not kind:
        raise ConfigError(f"parameter {f.name}: expected a {kind.__name__}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ConfigError(f"parameter {f.name}: value {value!r} is not finite")
    if kind in (float, int) and ((f.lo is not None and value < f.lo) or (f.hi is not None and value > f.hi)):
        raise ConfigError(f"parameter {f.name}: value {value:g} is out of range {f.range_text()}")
    if f.kind == "choice" and value not in f.choices:
        raise ConfigError(f"parameter {f.name}: {value!r} is not {f.range_text()}")
    return value


def check_unknown(node) -> None:
    """Refuse parameters given to the node that it does not have (a typo would be silently ignored)."""
    mine = set().union(*_OWN.get(node, {}).values()) | RCLPY_OWN
    unknown = sorted(n for n in given(node) if n not in mine)
    if unknown:
        known = sorted(set(node.list_parameters([], 0).names) - set(unknown))
        hints = []
        for u in unknown:
            near = difflib.get_close_matches(u, known, n=1, cutoff=0.6)
            hints.append(f"{u!r}" + (f" (did you mean {near[0]}?)" if near else ""))
        raise ConfigError(f"node {node.get_name()}: unknown parameter {', '.join(hints)}")


def revert(node, name: str, refused: Any, keep: Any, wait_s: float = 2.0) -> None:
    """Set parameter `name` back to `keep` after a change to `refused` failed off the callback: first
    wait (bounded) until rclpy has stored the refused value, so the revert is not overwritten by it."""
    deadline = time.monotonic() + wait_s
    while node.get_parameter(name).value != refused and time.monotonic() < deadline:
        time.sleep(0.005)
    node.set_parameters([Parameter(name, value=keep)])


def check_declared(node, params) -> None:
    """Refuse (ParameterError) a set request naming a parameter the node does not have: rclpy lets
    an empty name through (its undeclared-name check tests the names' truth), and would declare it."""
    for p in params:
        if not p.name.strip() or not node.has_parameter(p.name):
            raise ParameterError(f"parameter {p.name!r}: not declared on {node.get_name()} (an empty or unknown name)")


def declared_only(node):
    """An on-set callback for a node with no live parameters of its own: refuses undeclared names."""
    from rcl_interfaces.msg import SetParametersResult

    def callback(params) -> SetParametersResult:
        try:
            check_declared(node, params)
        except ParameterError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)
    return callback
