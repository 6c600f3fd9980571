"""The paper's Table 4 for any turbine: how each design parameter moves v_enter, v_exit and the transition.

Every parameter of the paper's Table 3 is swept over the paper's range (at least 7 values), all
cases in one study (one batch per worker), with the transient or the continuation method. Per
parameter: v_enter and v_exit per value, their least-squares slopes (per the parameter's unit:
m/s per kg, per m, per degree), the range of the hysteresis and the character of the transition
(threshold jump or gradual, trapped in furl) by value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from furl_twin import schema
from furl_twin.analysis import thresholds
from furl_twin.analysis.cases import AnalysisError, Case, make_cases, parse_range
from furl_twin.analysis.sweep import SweepResult, sweep
from furl_twin.sim.twin import TurbineSpec

# the paper's Table 3 ranges (design value inside), at least 7 values each
PAPER_RANGES: dict[str, tuple[float, ...]] = {
    "MT": (7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0),
    "beta_deg": (-6.0, -4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0),
    "gamma_deg": (5.0, 7.0, 9.0, 11.0, 13.0, 15.0, 17.0, 18.75, 21.0),
    "L1": (-0.13, -0.10, -0.07, -0.04, -0.01, 0.02, 0.05),
    "L2": (0.03, 0.05, 0.07, 0.09, 0.11, 0.13, 0.15),
    "L3": (0.5, 0.6, 0.7, 0.8, 0.9, 1.01, 1.1, 1.2),
    "L4": (0.1, 0.125, 0.15, 0.175, 0.2, 0.22, 0.25, 0.3),
    "L5": (0.05, 0.075, 0.1, 0.11, 0.125, 0.15, 0.175, 0.2),
}


@dataclass
class RoadmapRow:
    """One parameter of the roadmap."""

    param: str
    unit: str
    values: list[float]
    v_enter: list[float | None]
    v_exit: list[float | None]
    hysteresis: list[float | None]
    transitions: list[str]
    dv_enter_dparam: float | None = None
    dv_exit_dparam: float | None = None
    hysteresis_min: float | None = None
    hysteresis_max: float | None = None
    transition: str = ""

    def to_json(self) -> dict:
        r = lambda x: None if x is None else round(float(x), 6)  # noqa: E731
        return {
            "param": self.param,
            "unit": self.unit,
            "dv_enter_dparam": r(self.dv_enter_dparam),
            "dv_exit_dparam": r(self.dv_exit_dparam),
            "hysteresis_min": r(self.hysteresis_min),
            "hysteresis_max": r(self.hysteresis_max),
            "transition": self.transition,
            "values": self.values,
            "v_enter": [r(v) for v in self.v_enter],
            "v_exit": [r(v) for v in self.v_exit],
            "hysteresis": [r(v) for v in self.hysteresis],
            "transitions": self.transitions,
        }


@dataclass
class Roadmap:
    rows: list[RoadmapRow]
    result: SweepResult
    cases: list[Case] = field(default_factory=list)

    def to_json(self) -> dict:
        return {
            "method": self.result.method,
            "threshold_deg": self.result.threshold_deg,
            "wind": [float(self.result.grid[0]), float(self.result.grid[-1]),
                     float(self.result.grid[1] - self.result.grid[0])],
            "cases": len(self.cases),
            "wall_time_s": round(self.result.wall_time_s, 3),
            "executor": self.result.executor,
            "interrupted": self.result.interrupted,
            "rows": [r.to_json() for r in self.rows],
        }


def parse_ranges(items: Sequence[str] | None, spec: TurbineSpec) -> dict[str, tuple[float, ...]]:
    """The roadmap's parameters and values: the paper's ranges, changed or extended by NAME=LIST items."""
    par = spec.values.get("parametrization", "paper")
    ranges = {k: v for k, v in PAPER_RANGES.items() if schema.applies(schema.field(k), par)}
    for item in items or ():
        name, sep, lst = item.partition("=")
        if not sep:
            raise AnalysisError(f"--range {item!r}: expected NAME=LIST, e.g. MT=7:14:1")
        ranges[name.strip()] = tuple(float(x) for x in parse_range(lst, f"--range {name.strip()}"))
    return ranges


def build_cases(spec: TurbineSpec, ranges: dict[str, Sequence[float]], spec_loader=None) -> list[Case]:
    out: list[Case] = []
    for name, vals in ranges.items():
        out += make_cases(spec, name, list(vals), spec_loader)
    return out


def roadmap(spec: TurbineSpec, ranges: dict[str, Sequence[float]] | None = None, grid: np.ndarray | None = None,
            method: str = "transient", threshold_deg: float = 10.0, spec_loader=None, executor=None,
            progress=None, stop=None, settle=None) -> Roadmap:
    """Sweep every roadmap parameter over its range in one study and summarise it row by row."""
    from furl_twin.analysis.cases import parse_wind
    from furl_twin.analysis.progress import NEVER, quiet
    from furl_twin.analysis.transient import SettleOptions

    ranges = ranges if ranges is not None else parse_ranges(None, spec)
    grid = grid if grid is not None else parse_wind(None)
    cases = build_cases(spec, ranges, spec_loader)
    res = sweep(cases, grid, method=method, threshold_deg=threshold_deg, tc=False,
                settle=settle or SettleOptions(), executor=executor, progress=progress or quiet,
                stop=stop or NEVER)
    rows = []
    for name in ranges:
        cs = [c for c in res.curves if c.param == name]
        if not cs:
            continue
        unit = schema.field(name).unit
        row = RoadmapRow(param=name, unit=unit, values=[float(c.value) for c in cs],
                         v_enter=[c.v_enter for c in cs], v_exit=[c.v_exit for c in cs],
                         hysteresis=[c.hysteresis for c in cs], transitions=[c.transition for c in cs])
        row.dv_enter_dparam = thresholds.slope(row.values, row.v_enter)
        row.dv_exit_dparam = thresholds.slope(row.values, row.v_exit)
        hy = [h for h in row.hysteresis if h is not None]
        row.hysteresis_min = min(hy) if hy else None
        row.hysteresis_max = max(hy) if hy else None
        row.transition = summarise_transitions(row.values, row.transitions)
        rows.append(row)
    return Roadmap(rows=rows, result=res, cases=cases)


def summarise_transitions(values: Sequence[float], kinds: Sequence[str]) -> str:
    """'jump (7..14)' or 'jump, trapped (-6); jump (-4..0); gradual (1..4)': runs of equal character."""
    if not values:
        return ""
    parts = []
    start = 0
    for i in range(1, len(values) + 1):
        if i == len(values) or kinds[i] != kinds[start]:
            a, b = values[start], values[i - 1]
            span = f"{a:g}" if i - 1 == start else f"{a:g}..{b:g}"
            parts.append(f"{kinds[start]} ({span})")
            start = i
    return "; ".join(parts)


def _slope_text(x: float | None, unit: str) -> str:
    if x is None:
        return "—"
    if unit == "m":
        return f"{x:+.2f} m/s per m ({x / 10:+.2f} per 10 cm)"
    return f"{x:+.2f} m/s per {unit}"


def markdown(rm: Roadmap, title: str = "") -> str:
    """Table 4 of the paper, for this turbine, in Markdown."""
    f = lambda x: "—" if x is None else f"{x:.2f}"  # noqa: E731
    lines = []
    if title:
        lines += [f"# {title}", ""]
    g = rm.result.grid
    lines.append(f"Method: {rm.result.method}; wind {g[0]:g}..{g[-1]:g} m/s in steps of {g[1] - g[0]:g}; "
                 f"furled = furl more than {rm.result.threshold_deg:g}° above rest.")
    lines.append("")
    lines.append("| parameter | values | v_enter (m/s) | dv_enter/dparam | v_exit (m/s) | dv_exit/dparam | hysteresis (m/s) | transition |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for r in rm.rows:
        ve = [v for v in r.v_enter if v is not None]
        vx = [v for v in r.v_exit if v is not None]
        rng = lambda a: "—" if not a else (f"{min(a):.2f}..{max(a):.2f}")  # noqa: E731
        vals = f"{r.values[0]:g}..{r.values[-1]:g} {r.unit} ({len(r.values)})"
        hy = "—" if r.hysteresis_min is None else f"{f(r.hysteresis_min)}..{f(r.hysteresis_max)}"
        lines.append(f"| {r.param} | {vals} | {rng(ve)} | {_slope_text(r.dv_enter_dparam, r.unit)} | {rng(vx)} | "
                     f"{_slope_text(r.dv_exit_dparam, r.unit)} | {hy} | {r.transition} |")
    lines.append("")
    lines.append("Per value:")
    lines.append("")
    lines.append("| parameter | value | v_enter | v_exit | hysteresis | transition |")
    lines.append("|---|---|---|---|---|---|")
    for r in rm.rows:
        for v, a, b, h, t in zip(r.values, r.v_enter, r.v_exit, r.hysteresis, r.transitions):
            lines.append(f"| {r.param} | {v:g} | {f(a)} | {f(b)} | {f(h)} | {t} |")
    return "\n".join(lines) + "\n"


def write_csv(rm: Roadmap, path: str | Path) -> None:
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("param", "unit", "value", "v_enter_mps", "v_exit_mps", "hysteresis_mps", "transition",
                    "dv_enter_dparam", "dv_exit_dparam"))
        for r in rm.rows:
            for v, a, b, h, t in zip(r.values, r.v_enter, r.v_exit, r.hysteresis, r.transitions):
                w.writerow([r.param, r.unit, f"{v:g}", _c(a), _c(b), _c(h), t, _c(r.dv_enter_dparam),
                            _c(r.dv_exit_dparam)])


def _c(x: float | None) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.4f}"
