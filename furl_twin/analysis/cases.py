"""What a study varies: parameter values, wind grids, and the cases they make.

A `Case` is one turbine of a study: the base spec plus per-turbine value overrides (how the
physics core's batch API varies a parameter). Parameters the kernel reads from its parameter row
share one spec, so every value of a sweep runs in one batch; fields that feed the tables built at
load time (schema `tables=True`: rotor radius, blade and vane polar settings) need a spec of
their own, built by `spec_loader`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from furl_twin import schema
from furl_twin.errors import ConfigError, FurlTwinError
from furl_twin.sim.twin import Twin, TurbineSpec

DEFAULT_WIND = (4.0, 25.0, 0.25)


class AnalysisError(FurlTwinError, ValueError):
    """An analysis request (parameter, value list, wind range, option) cannot be carried out."""


def parse_range(text: str, what: str) -> np.ndarray:
    """Values of `a,b,c` or `start:stop:step` (stop included); one-line AnalysisError if malformed."""
    s = str(text).strip()
    if not s:
        raise AnalysisError(f"{what}: empty list (give a,b,c or start:stop:step)")
    try:
        if ":" in s:
            parts = [float(p) for p in s.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(p) for p in parts):
                raise AnalysisError(f"{what}: {s!r} has a non-finite number")
            if step <= 0.0:
                raise AnalysisError(f"{what}: step must be > 0 in {s!r}")
            if stop < start:
                raise AnalysisError(f"{what}: stop {stop:g} is below start {start:g} in {s!r}")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 100000:
                raise AnalysisError(f"{what}: {s!r} gives {n} values (at most 100000)")
            return np.round(start + step * np.arange(n), 12)
        vals = np.array([float(p) for p in s.split(",")])
    except AnalysisError:
        raise
    except ValueError:
        raise AnalysisError(f"{what}: {s!r} is not a list a,b,c or a range start:stop:step of numbers") from None
    if not np.all(np.isfinite(vals)):
        raise AnalysisError(f"{what}: {s!r} has a non-finite number")
    return vals


def parse_wind(text: str | None) -> np.ndarray:
    """The wind grid of `--wind MIN:MAX:STEP` (m/s, MAX included); default 4:25:0.25."""
    if text is None:
        text = ":".join(f"{x:g}" for x in DEFAULT_WIND)
    if text.count(":") != 2:
        raise AnalysisError(f"--wind: {text!r} must be MIN:MAX:STEP in m/s, e.g. 4:25:0.25")
    w = parse_range(text, "--wind")
    if w[0] < 0.0:
        raise AnalysisError(f"--wind: minimum {w[0]:g} m/s must be >= 0")
    if w.size < 2:
        raise AnalysisError(f"--wind: {text!r} gives fewer than 2 wind speeds")
    if w[-1] > 80.0:
        raise AnalysisError(f"--wind: maximum {w[-1]:g} m/s is above 80 m/s")
    return w


def numeric_field(name: str) -> schema.Field:
    """The schema field a study may vary: numeric, one-line error otherwise."""
    f = schema.field(name)
    if f.kind not in ("float", "int"):
        raise AnalysisError(f"--param {name}: not a numeric parameter (kind {f.kind}); numeric ones: "
                            + ", ".join(x.name for x in schema.FIELDS if x.kind in ("float", "int")))
    return f


@dataclass(frozen=True)
class Case:
    """One turbine of a study: `param` = `value` on top of the spec (param None: the design point)."""

    param: str | None
    value: float | None
    spec: TurbineSpec
    overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        if self.param is None:
            return "design point"
        return f"{self.param} = {self.value:g}"


SpecLoader = Callable[[dict[str, Any]], TurbineSpec]


def make_cases(spec: TurbineSpec, param: str | None, values: Sequence[float] | None,
               spec_loader: SpecLoader | None = None) -> list[Case]:
    """Cases of one sweep: each value of `param`, or the design point alone; values are checked now."""
    if param is None:
        if values is not None and len(values):
            raise AnalysisError("--values needs --param")
        return [Case(None, None, spec, {})]
    f = numeric_field(param)
    if not schema.applies(f, spec.values.get("parametrization", "paper")):
        raise AnalysisError(f"--param {param}: does not apply to geometry parametrization "
                            f"{spec.values.get('parametrization')!r}")
    if values is None or not len(values):
        raise AnalysisError(f"--param {param}: give the values with --values a,b,c or start:stop:step")
    cases = []
    for v in values:
        val = int(v) if f.kind == "int" else float(v)
        if f.kind == "int" and float(v) != int(v):
            raise AnalysisError(f"--values: {param} takes whole numbers, got {v:g}")
        if not f.tables:
            try:
                schema.validate_values({**spec.values, param: val}, given=(param,))
            except ConfigError as e:
                raise AnalysisError(f"--values: {e}") from None
            cases.append(Case(param, float(val), spec, {param: val}))
        else:
            if spec_loader is None:
                raise AnalysisError(f"--param {param}: changes the model tables, needs the config file to rebuild them")
            try:
                cases.append(Case(param, float(val), spec_loader({param: val}), {}))
            except ConfigError as e:
                raise AnalysisError(f"--values: {e}") from None
    return cases


def group_by_spec(cases: Sequence[Case]) -> list[tuple[TurbineSpec, list[int]]]:
    """Indices of the cases that share a spec (one batch each), in first-seen order."""
    groups: dict[int, tuple[TurbineSpec, list[int]]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(id(c.spec), (c.spec, []))[1].append(i)
    return list(groups.values())


def common_dt(cases: Sequence[Case]) -> float:
    """The physics step every case runs with, so results do not depend on how cases are batched.

    Twin picks the smallest stable step of its batch; fixing the study-wide minimum as every
    case's `dt` makes a case's trajectory the same bits alone, in any batch, process or worker.
    """
    dts = []
    for spec, idx in group_by_spec(cases):
        dts.append(Twin(spec, len(idx), [cases[i].overrides for i in idx]).dt)
    return float(min(dts))


def aligned_state(values: dict[str, Any], wind_speed: float) -> dict[str, float]:
    """Rotor aligned with a wind blowing towards +x, tail at its configured initial furl, at rest."""
    return {
        "yaw": 0.0,
        "furl": math.radians(values["furl0_deg"]),
        "rotor_speed": values["tsr"] * max(wind_speed, 0.1) / values["R"],
    }
