"""The paper's turbine against every number it publishes: targets, the inputs it leaves unknown, a fit.

Audierne et al. (2010) give the geometry of their turbine (Table 3) but not its rotor, vane, stops or
friction. `TARGETS` are the numbers they report that a steady-state or linear study can measure;
`UNKNOWNS` the inputs they leave open, each inside bounds with the physical reason. `evaluate`
measures every target for many candidate inputs in one batched study (continuation: exact folds,
so v_enter and v_exit move smoothly with the inputs). `fit` is a bounded Gauss–Newton on the
targets' scaled misses: one finite-difference Jacobian per iteration (all perturbed candidates in
one batch), a bounded linear least-squares step (scipy's lsq_linear), and the best of a few step
lengths, evaluated for real. `reachability` then asks of each target alone how close the inputs
can bring it (the linearised solo optimum, evaluated for real): a target missed alone is not
reproducible within the bounds; one reached alone but not with the others conflicts with them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from furl_twin.analysis.cases import AnalysisError, Case, aligned_state, common_dt, parse_wind
from furl_twin.analysis.dynamic import linear_modes
from furl_twin.analysis.progress import ProgressFn, quiet
from furl_twin.analysis.steady import rest_furl
from furl_twin.analysis.sweep import sweep
from furl_twin.analysis.transient import Program, run_programs
from furl_twin.sim.twin import TurbineSpec


@dataclass(frozen=True)
class Target:
    """One published number: `goal` in `unit`; met within `met`, near within `near` (same unit).
    `kind` 'value' scores |measured − goal|; 'at_most' scores max(0, measured − goal)."""

    key: str
    what: str
    paper: str
    goal: float
    met: float
    near: float
    unit: str
    kind: str = "value"

    def miss(self, measured: float | None) -> float:
        """Distance from the goal (unit of the target); inf when the study could not measure it."""
        if measured is None or not math.isfinite(measured):
            return math.inf
        if self.kind == "at_most":
            return max(0.0, measured - self.goal)
        return abs(measured - self.goal)

    def status(self, measured: float | None) -> str:
        m = self.miss(measured)
        return "met" if m <= self.met else "near" if m <= self.near else "not met"


#: Every published number the studies measure (paper §3, Table 4, Figs. 5, 13; MODEL_NOTES.md).
TARGETS: tuple[Target, ...] = (
    Target("v_enter_8kg", "v_enter at M_T = 8 kg", "≈ 10.5 m/s", 10.5, 0.25, 0.5, "m/s"),
    Target("v_exit_8kg", "v_exit at M_T = 8 kg", "≈ 9.5 m/s", 9.5, 0.25, 0.5, "m/s"),
    Target("v_enter_13kg", "design point (13 kg) v_enter", "14.0–14.2 m/s", 14.1, 0.15, 0.4, "m/s"),
    Target("dv_dmt", "dv_enter/dM_T, 8 → 13 kg", "≈ 0.6 (m/s)/kg", 0.6, 0.05, 0.1, "(m/s)/kg"),
    Target("tc_threshold", "characteristic time 0.1 m/s above the design point's v_enter", "≈ 10 s", 10.0, 2.0, 4.0,
           "s"),
    Target("misalignment_low", "low-wind misalignment (yaw error magnitude), 5–8 m/s, design point", "≈ 3°", 3.0, 1.0, 2.5, "deg"),
    Target("misalignment_l5", "low-wind misalignment (yaw error magnitude) at L5 = 0.2 m", "≈ 20°", 20.0, 3.0, 6.0, "deg"),
    Target("beta_m2_exit", "β = −2°: v_exit", "≈ 11 m/s", 11.0, 0.5, 1.0, "m/s"),
    Target("beta_m6_exit", "β = −6°: trapped furled (v_exit at or below the sweep's 4 m/s)", "trapped", 4.0, 0.0, 1.0,
           "m/s", "at_most"),
    Target("hyst_l3", "hysteresis at L3 = 0.5 m minus at 1.2 m", "2.0 → 1.5: +0.5 m/s", 0.5, 0.2, 0.4, "m/s"),
    Target("hyst_l4_min", "hysteresis at L4 = 0.2 m minus the lower of L4 = 0.1 and 0.3 m (minimum at 0.2: < 0)",
           "minimum at 0.2 m", 0.0, 0.0, 0.25, "m/s", "at_most"),
    Target("hyst_l5_min", "hysteresis at L5 = 0.1 m minus the lower of L5 = 0.05 and 0.2 m (minimum at 0.1: < 0)",
           "minimum at 0.1 m", 0.0, 0.0, 0.25, "m/s", "at_most"),
    Target("dv_dgamma", "dv_enter/dγ over 7–21°", "≈ 0.5 (m/s)/°", 0.5, 0.05, 0.1, "(m/s)/deg"),
    Target("yaw_damping", "yaw mode's damping ratio below the threshold (8 kg, 9 m/s, tail held): sustained 2–3° "
           "oscillation needs ≈ 0", "sustained", 0.0, 0.02, 0.1, "-", "at_most"),
)
BY_KEY = {t.key: t for t in TARGETS}


@dataclass(frozen=True)
class Unknown:
    """An input the paper does not give: config field `name` inside [lo, hi], for the reason `why`."""

    name: str
    lo: float
    hi: float
    why: str


#: The inputs the paper leaves open, with physically defended bounds (the fit's catalogue).
CATALOGUE: tuple[Unknown, ...] = (
    Unknown("thrust_scale", 0.85, 1.15, "BEM thrust of an unknown rotor: ±15 % covers the spread of BEM against "
            "measured small rotors at the operating tip-speed ratio"),
    Unknown("a_shift", 0.0, 0.3, "the rotor's aerodynamic-centre shift in yaw: 0 (none) to 0.3 (well below a flat "
            "plate's 0.5; the paper used 0.15)"),
    Unknown("vane_area", 0.45, 1.5, "a vane for a 2.2 m rotor: 0.45 m² (a common ~10 % of the swept area) to 1.5 m²"),
    Unknown("vane_lift_scale", 0.7, 1.3, "vane lift slope against the flat plate's: a thin cambered or a "
            "low-aspect-ratio plate"),
    Unknown("wake_depth", 0.0, 1.0, "near-wake deficit at the vane as a multiple of 2a: none to the full far-wake value"),
    Unknown("furl_coulomb", 0.5, 4.0, "dry friction of a bushed furl hinge carrying a 7–14 kg tail"),
    Unknown("furl_viscous", 0.5, 10.0, "viscous friction of the furl hinge: a greased bushing"),
    Unknown("k_lower", 5000.0, 50000.0, "the lower stop's stiffness: a rubber pad (5 kN·m/rad, ~1° under the tail's weight) "
            "to steel on steel"),
    Unknown("yaw_viscous", 0.0, 10.0, "yaw bearing's viscous friction (greased roller bearing: small)"),
    Unknown("J_gy", 2.0, 8.0, "yaw inertia of a 2.2 m, 3-blade rotor at L4 ≈ 0.22 m plus nacelle"),
    Unknown("J_ot", 0.8, 3.0, "boom and vane about their centre of mass"),
)
#: What `fit` moves by default: the catalogue less the furl hinge's viscous friction and the lower
#: stop's stiffness, which move no steady target (their Jacobian columns, docs/validation.md §1).
UNKNOWNS: tuple[Unknown, ...] = tuple(u for u in CATALOGUE if u.name not in ("furl_viscous", "k_lower"))


def choose(names: str | None) -> tuple[Unknown, ...]:
    """The fit's inputs from a comma-separated list of catalogue names ('all': the whole catalogue)."""
    if names is None:
        return UNKNOWNS
    if names.strip() == "all":
        return CATALOGUE
    by = {u.name: u for u in CATALOGUE}
    want = [n.strip() for n in names.split(",") if n.strip()]
    bad = [n for n in want if n not in by]
    if bad or not want:
        raise AnalysisError(f"--inputs: {', '.join(bad) or 'nothing given'} not among {', '.join(by)} (or 'all')")
    return tuple(by[n] for n in dict.fromkeys(want))

# the cases every evaluation needs: (parameter, value); None = the design point
CASES: tuple[tuple[str | None, float | None], ...] = (
    (None, None), ("MT", 8.0),
    ("L3", 0.5), ("L3", 1.2),
    ("L4", 0.1), ("L4", 0.2), ("L4", 0.3),
    ("L5", 0.05), ("L5", 0.1), ("L5", 0.2),
    ("beta_deg", -2.0), ("beta_deg", -6.0),
    ("gamma_deg", 7.0), ("gamma_deg", 14.0), ("gamma_deg", 21.0),
)
_LOW_WIND = (5.0, 8.0)  # m/s: the span over which the low-wind misalignment is read
_TC_ABOVE = 0.1  # m/s above the design point's v_enter: where "just above the threshold" T_c is read
_DAMPING_WIND = 9.0  # m/s, below the 8 kg threshold: the paper's sinusoidal study (v0 = 10 m/s, M_T = 8 kg)


@dataclass
class Measured:
    """Every target's measured value for one candidate (None where the study could not tell), by
    analysis method (`by_method`; `values` is the first method's)."""

    overrides: dict[str, float]
    values: dict[str, float | None]
    by_method: dict[str, dict[str, float | None]] = field(default_factory=dict)

    def __post_init__(self):
        if not self.by_method:
            self.by_method = {"continuation": self.values}

    def worst(self, t: Target) -> float | None:
        """The target's value in the method that misses it most (a target is met when every method meets it)."""
        vals = [v.get(t.key) for v in self.by_method.values()]
        return max(vals, key=t.miss)

    def misses(self, targets: Sequence[Target] = TARGETS) -> np.ndarray:
        """Each target's miss over its `near` tolerance (1 = at the edge of near), per method."""
        return np.array([t.miss(v.get(t.key)) / max(t.near, 1e-9) for t in targets for v in self.by_method.values()])

    def cost(self, targets: Sequence[Target] = TARGETS) -> float:
        m = self.misses(targets)
        return float(np.sum(np.minimum(m, 10.0) ** 2))

    def to_json(self) -> dict[str, Any]:
        return {"overrides": {k: round(v, 6) for k, v in self.overrides.items()},
                "targets": {t.key: {"measured": {m: _r(v.get(t.key)) for m, v in self.by_method.items()},
                                    "status": t.status(self.worst(t))} for t in TARGETS}}


def _r(x):
    return None if x is None or not math.isfinite(x) else round(float(x), 4)


def _slope(xs, ys) -> float | None:
    pts = [(x, y) for x, y in zip(xs, ys) if y is not None]
    if len(pts) < 2:
        return None
    return float(np.polyfit([p[0] for p in pts], [p[1] for p in pts], 1)[0])


def _diff(a, b) -> float | None:
    return None if a is None or b is None else a - b


METHODS = ("continuation", "transient")


def evaluate(spec: TurbineSpec, candidates: Sequence[dict[str, float]], grid: np.ndarray | None = None,
             progress: ProgressFn = quiet, methods: Sequence[str] = METHODS) -> list[Measured]:
    """Measure every target for each candidate (overrides of the spec's values), one study per method:
    continuation (exact folds) and transient (settling at each grid speed, as the paper did)."""
    per = [_evaluate(spec, candidates, grid, progress, m) for m in methods]
    return [Measured(dict(ov), per[0][i], {m: per[k][i] for k, m in enumerate(methods)})
            for i, ov in enumerate(candidates)]


def _evaluate(spec: TurbineSpec, candidates, grid, progress, method: str) -> list[dict[str, float | None]]:
    grid = parse_wind(None) if grid is None else grid
    cases = []
    for ov in candidates:
        for param, value in CASES:
            o = dict(ov) if param is None else {**ov, param: value}
            cases.append(Case(param, value, spec, o))
    res = sweep(cases, grid, method=method, tc=False, progress=progress)
    k = len(CASES)
    tcs = _tc_above(spec, candidates, [res.curves[i * k] for i in range(len(candidates))])
    out = []
    for i, ov in enumerate(candidates):
        cs = {(c.param, c.value): c for c in res.curves[i * k:(i + 1) * k]}
        h = lambda p, v: cs[(p, v)].hysteresis  # noqa: E731
        design_c, mt8 = cs[(None, None)], cs[("MT", 8.0)]
        vals: dict[str, float | None] = {
            "v_enter_8kg": mt8.v_enter, "v_exit_8kg": mt8.v_exit, "v_enter_13kg": design_c.v_enter,
            "dv_dmt": None if design_c.v_enter is None or mt8.v_enter is None else (design_c.v_enter - mt8.v_enter) / 5.0,
            "misalignment_low": _low_wind_yaw(design_c), "misalignment_l5": _low_wind_yaw(cs[("L5", 0.2)]),
            "beta_m2_exit": cs[("beta_deg", -2.0)].v_exit,
            "beta_m6_exit": _exit_or_floor(cs[("beta_deg", -6.0)], grid),
            "hyst_l3": _diff(h("L3", 0.5), h("L3", 1.2)),
            "hyst_l4_min": _min_gap(h("L4", 0.2), h("L4", 0.1), h("L4", 0.3)),
            "hyst_l5_min": _min_gap(h("L5", 0.1), h("L5", 0.05), h("L5", 0.2)),
            "dv_dgamma": _slope((7.0, 14.0, 21.0), [cs[("gamma_deg", g)].v_enter for g in (7.0, 14.0, 21.0)]),
            "tc_threshold": tcs[i],
            "yaw_damping": _yaw_damping(spec, {**ov, "MT": 8.0}),
        }
        out.append(vals)
    return out


def _tc_above(spec: TurbineSpec, candidates, design_curves) -> list[float | None]:
    """T_c (the yaw reaching 90 % of its final value from the aligned rotor, as the paper's Fig. 5) at
    _TC_ABOVE over each candidate's v_enter: T_c grows without bound towards the fold, so a fixed
    distance from it, not the next grid speed, makes "just above the threshold" one number."""
    idx, progs = [], []
    for i, (ov, c) in enumerate(zip(candidates, design_curves)):
        if c.v_enter is None:
            continue
        w = c.v_enter + _TC_ABOVE
        s = aligned_state({**spec.values, **ov}, w)
        idx.append(i)
        progs.append(Program(np.array([w]), dict(ov), s["yaw"], s["furl"], s["rotor_speed"]))
    out: list[float | None] = [None] * len(candidates)
    if progs:
        dt = common_dt([Case(None, None, spec, p.overrides) for p in progs])
        for i, r in zip(idx, run_programs(spec, progs, dt)):
            row = r.rows[0] if r.rows else None
            furled = row is not None and row[2] - design_curves[i].rest_furl > design_curves[i].threshold
            out[i] = float(row[9]) if furled and math.isfinite(row[9]) else None
    return out


def _low_wind_yaw(c) -> float | None:
    """Mean |yaw error| (deg) of the unfurled, settled up-branch states between _LOW_WIND's speeds."""
    w = c.up.wind
    sel = (w >= _LOW_WIND[0]) & (w <= _LOW_WIND[1]) & c.up.ok & (c.up.furl - c.rest_furl < c.threshold)
    return float(np.degrees(np.mean(np.abs(c.up.yaw[sel])))) if sel.any() else None


def _exit_or_floor(c, grid) -> float | None:
    """v_exit, or the sweep's lowest wind when the tail stays furled down to it (trapped)."""
    if c.trapped or (c.v_enter is not None and c.v_exit is None):
        return float(grid[0])
    return c.v_exit


def _min_gap(mid, lo, hi) -> float | None:
    if mid is None or lo is None or hi is None:
        return None
    return mid - min(lo, hi)


def _yaw_damping(spec: TurbineSpec, ov: dict[str, float]) -> float | None:
    rest = float(rest_furl(spec, [ov])[0])
    m = linear_modes(spec, ov, np.array([_DAMPING_WIND]), rest)[0]
    return m["tail_held_damping_ratio"]


def yaw_damping_terms(spec: TurbineSpec, ov: dict[str, float], wind: float = _DAMPING_WIND) -> dict[str, float]:
    """The tail-held yaw mode's damping (N·m·s/rad, -∂M_yaw/∂θ̇ at the unfurled equilibrium, M_T = 8 kg)
    split by source: the yaw bearing (yaw_viscous), the vane (its lift on the rate-induced angle of
    attack: the vane shrunk to 0.01 m²) and the rotor disk (the rest): every one dissipates."""
    from furl_twin.sim.twin import Twin

    base = {**ov, "MT": 8.0}
    variants = [base, {**base, "yaw_viscous": 0.0}, {**base, "yaw_viscous": 0.0, "vane_area": 0.01}]
    rest = float(rest_furl(spec, [base])[0])
    tw = Twin(spec, len(variants), [{**v, "furl_coulomb": 1e5, "yaw_coulomb": 0.0} for v in variants])
    x = np.zeros((len(variants), tw.x.shape[1]))
    for j, v in enumerate(variants):
        s = aligned_state({**spec.values, **v}, wind)
        x[j, 0], x[j, 1], x[j, 4] = s["yaw"], rest, s["rotor_speed"]
    w = np.tile([wind, 0.0], (len(variants), 1))
    h = 1e-5
    xr = x.copy()
    xr[:, 2] += h
    j1 = np.array([tw.mass_terms(rest, j)["yaw_inertia"] for j in range(len(variants))])
    c = -(tw.derivatives(xr, w)[0][:, 2] - tw.derivatives(x, w)[0][:, 2]) / h * j1
    return {"total": float(c[0]), "bearing": float(c[0] - c[1]), "vane": float(c[1] - c[2]), "rotor": float(c[2])}


# ------------------------------------------------------------------------------------------- the fit
@dataclass
class FitResult:
    start: Measured
    best: Measured
    history: list[dict[str, Any]] = field(default_factory=list)
    jacobian: np.ndarray | None = None  # (targets, unknowns): scaled misses' change per unit of each unknown's range
    solo: dict[str, Measured] = field(default_factory=dict)
    unknowns: tuple[Unknown, ...] = UNKNOWNS
    evaluations: int = 0
    seen: list[Measured] = field(default_factory=list)  # every candidate evaluated

    def ranges(self) -> dict[str, tuple[float, float] | None]:
        """Per target, the least and greatest value any evaluated candidate gave (any method): how far
        the inputs within their bounds move it."""
        out = {}
        for t in TARGETS:
            vals = [v.get(t.key) for m in self.seen for v in m.by_method.values()]
            vals = [x for x in vals if x is not None and math.isfinite(x)]
            out[t.key] = (min(vals), max(vals)) if vals else None
        return out

    def verdicts(self) -> dict[str, dict[str, Any]]:
        """Per target: measured at the start and at the best fit, status, and reproducibility."""
        out = {}
        for t in TARGETS:
            b = self.best.worst(t)
            status = t.status(b)
            solo = self.solo.get(t.key)
            solo_status = t.status(solo.worst(t)) if solo else None
            if status == "met":
                verdict = "met"
            elif solo_status in ("met", "near") and status != solo_status:
                verdict = "conflicts"  # reachable alone, not with the others
            elif status == "near":
                verdict = "near"
            elif solo is not None and solo_status == "not met":
                verdict = "not reproducible"
            else:
                verdict = status
            out[t.key] = {"what": t.what, "paper": t.paper, "unit": t.unit,
                          "start": {m: _r(v.get(t.key)) for m, v in self.start.by_method.items()},
                          "fitted": {m: _r(v.get(t.key)) for m, v in self.best.by_method.items()},
                          "status": status, "alone": _r(solo.worst(t)) if solo else None,
                          "alone_status": solo_status, "verdict": verdict,
                          "conflicts_with": self.conflicts(t.key) if verdict == "conflicts" else [],
                          "range_seen": [_r(x) for x in rng] if (rng := self.ranges().get(t.key)) else None}
        return out

    def conflicts(self, key: str) -> list[str]:
        """Targets whose scaled misses grow most when the inputs move to this target's solo optimum."""
        solo = self.solo.get(key)
        if solo is None:
            return []
        before = np.array([t.miss(self.best.worst(t)) / t.near for t in TARGETS])
        after = np.array([t.miss(solo.worst(t)) / t.near for t in TARGETS])
        worse = [(after[i] - before[i], t.key) for i, t in enumerate(TARGETS) if t.key != key
                 and after[i] > max(before[i], 1.0) and t.status(solo.worst(t)) != "met"]
        return [k for _, k in sorted(worse, reverse=True)[:3]]

    def sensitivity(self) -> dict[str, dict[str, float]]:
        """The last Jacobian per target and input: the change of the target's scaled miss (over its
        'near' tolerance; each method's mean) when the input moves across its whole range."""
        if self.jacobian is None:
            return {}
        k = len(self.best.by_method)
        j = np.nan_to_num(self.jacobian.reshape(len(TARGETS), k, -1).mean(axis=1))
        return {t.key: {u.name: round(float(j[i, n]), 3) for n, u in enumerate(self.unknowns)}
                for i, t in enumerate(TARGETS)}

    def to_json(self) -> dict[str, Any]:
        return {"unknowns": [{"name": u.name, "lo": u.lo, "hi": u.hi, "why": u.why,
                              "start": _r(self.start.overrides.get(u.name)), "fitted": _r(self.best.overrides.get(u.name))}
                             for u in self.unknowns],
                "cost_start": round(self.start.cost(), 4), "cost_fitted": round(self.best.cost(), 4),
                "sensitivity": self.sensitivity(),
                "evaluations": self.evaluations, "targets": self.verdicts(), "history": self.history}


def _to_unit(u: Unknown, x: float) -> float:
    return (x - u.lo) / (u.hi - u.lo)


def _from_unit(u: Unknown, s: float) -> float:
    return u.lo + min(max(s, 0.0), 1.0) * (u.hi - u.lo)


def fit(spec: TurbineSpec, unknowns: Sequence[Unknown] = UNKNOWNS, iterations: int = 2, step: float = 0.08,
        evaluator: Callable[[Sequence[dict[str, float]]], list[Measured]] | None = None,
        progress: Callable[[str], None] = lambda s: None, solo: bool = True) -> FitResult:
    """Bounded Gauss–Newton on every target's scaled miss (see the module docstring).

    `step` is the finite-difference step as a share of each unknown's range; `iterations` Jacobians
    are taken; each iteration tries the full step and its half and quarter and keeps the best."""
    from scipy.optimize import lsq_linear

    unknowns = tuple(unknowns)
    for u in unknowns:
        lo_hi = spec.values.get(u.name)
        if lo_hi is None:
            raise AnalysisError(f"fit: {u.name} is not a value of this config")
    raw_ev = evaluator or (lambda cands: evaluate(spec, cands))
    seen: list[Measured] = []

    def ev(cands):
        ms = raw_ev(cands)
        seen.extend(ms)
        return ms
    x = np.array([_to_unit(u, float(np.clip(spec.values[u.name], u.lo, u.hi))) for u in unknowns])
    start_ov = {u.name: _from_unit(u, s) for u, s in zip(unknowns, x)}
    start = ev([start_ov])[0]
    best, n_eval = start, 1
    result = FitResult(start=start, best=start, unknowns=unknowns)
    signed = lambda m: _signed(m)  # noqa: E731
    jac = None
    for it in range(iterations):
        progress(f"iteration {it + 1}/{iterations}: Jacobian over {len(unknowns)} inputs")
        cands, hs = [], []
        for j, u in enumerate(unknowns):
            h = step if x[j] + step <= 1.0 else -step
            xs = x.copy()
            xs[j] += h
            cands.append({v.name: _from_unit(v, s) for v, s in zip(unknowns, xs)})
            hs.append(h)
        pert = ev(cands)
        n_eval += len(cands)
        r0 = signed(best)
        jac = np.column_stack([(signed(p) - r0) / h for p, h in zip(pert, hs)])
        ok = np.isfinite(r0) & np.all(np.isfinite(jac), axis=1)
        sol = lsq_linear(jac[ok], -r0[ok], bounds=(-x, 1.0 - x))
        trials = [x + a * sol.x for a in (1.0, 0.5, 0.25)]
        progress(f"iteration {it + 1}/{iterations}: trying 3 step lengths")
        tried = ev([{u.name: _from_unit(u, s) for u, s in zip(unknowns, xt)} for xt in trials])
        n_eval += len(trials)
        k = int(np.argmin([m.cost() for m in tried]))
        result.history.append({"iteration": it + 1, "cost_before": round(best.cost(), 4),
                               "cost_tried": [round(m.cost(), 4) for m in tried]})
        if tried[k].cost() < best.cost():
            best, x = tried[k], np.clip(trials[k], 0.0, 1.0)
        else:
            break
    result.best, result.jacobian = best, jac
    if solo and jac is not None:
        progress(f"each target alone: {len(TARGETS)} candidates")
        result.solo = _solo(best, x, jac, unknowns, ev)
        n_eval += len(result.solo)
    result.evaluations = n_eval
    result.seen = seen
    return result


def _signed(m: Measured) -> np.ndarray:
    """Signed scaled misses (measured − goal over near; 'at_most' targets only above the goal), each
    target's methods side by side."""
    out = []
    for t, v in ((t, vals.get(t.key)) for t in TARGETS for vals in m.by_method.values()):
        if v is None or not math.isfinite(v):
            out.append(np.nan)
        elif t.kind == "at_most":
            out.append(max(0.0, v - t.goal) / t.near)
        else:
            out.append((v - t.goal) / t.near)
    return np.array(out)


_SOLO_STEPS = (0.5, 1.0, 2.0)  # shares of the linearised step tried for each target alone (the closest kept)


def _solo(best: Measured, x: np.ndarray, jac: np.ndarray, unknowns, ev) -> dict[str, Measured]:
    """Each target alone: the inputs that the linearised model says bring it closest, evaluated."""
    k = len(best.by_method)
    r_all = _signed(best).reshape(len(TARGETS), k)
    j_all = jac.reshape(len(TARGETS), k, -1)
    cands, keys = [], []
    for i, t in enumerate(TARGETS):
        r, g = float(np.mean(r_all[i])), np.mean(j_all[i], axis=0)  # the target's mean over the methods
        if not np.isfinite(r) or not np.all(np.isfinite(g)) or not np.any(g) or r == 0.0:
            continue
        # move along the direction that cuts this miss fastest, clipped to the box
        d = -np.sign(r) * g / np.linalg.norm(g)
        need = -r / (g @ d)
        for frac in _SOLO_STEPS:
            xs = np.clip(x + frac * max(need, 0.0) * d, 0.0, 1.0)
            cands.append({u.name: _from_unit(u, s) for u, s in zip(unknowns, xs)})
            keys.append(t.key)
    out: dict[str, Measured] = {}
    for key, m in zip(keys, ev(cands) if cands else []):
        t = BY_KEY[key]
        if key not in out or t.miss(m.worst(t)) < t.miss(out[key].worst(t)):
            out[key] = m
    return out


def write_config(config_path, out_path, res: FitResult):
    """The config with the fitted inputs, each commented with its bounds and their reason, paths re-based."""
    import os
    from pathlib import Path

    from furl_twin.io.config import PATH_FIELDS, dump_values, read_values

    src, out = Path(config_path), Path(out_path)
    raw = read_values(src)
    for k in PATH_FIELDS:
        v = raw.get(k)
        if isinstance(v, str) and v and v != "flat_plate":
            q = Path(v) if Path(v).is_absolute() else (src.parent / v).resolve()
            here = out.parent.resolve()
            raw[k] = str(q) if os.path.commonpath([q, here]) == os.sep else os.path.relpath(q, here)
    raw["name"] = f"{raw.get('name', 'paper')}_fitted"
    comments = {}
    for u in res.unknowns:
        raw[u.name] = round(float(res.best.overrides[u.name]), 6)
        comments[u.name] = (f"fitted to the paper's results (was {res.start.overrides[u.name]:g}); "
                            f"bounds {u.lo:g}..{u.hi:g}: {u.why}")
    met = [k for k, d in res.verdicts().items() if d["verdict"] == "met"]
    header = (f"Fitted by furl-twin fit-paper from {src}: {', '.join(u.name for u in res.unknowns)}\n"
              f"cost {res.start.cost():.2f} -> {res.best.cost():.2f}; targets met: {', '.join(met) or 'none'}\n"
              f"every other value is {src.name}'s, with its reason there; docs/validation.md section 1 tables every target")
    out.write_text(dump_values(raw, comments=comments, header=header))
    return out


def markdown(res: FitResult) -> str:
    """The per-target table and the unknowns, in Markdown."""
    v = res.verdicts()
    f = lambda x: "—" if x is None else f"{x:.3g}"  # noqa: E731
    both = lambda d: " / ".join(f(x) for x in d.values())  # noqa: E731
    methods = " / ".join(res.best.by_method)
    lines = [f"| result | paper | start ({methods}) | fitted ({methods}) | alone (worse method) | range seen | verdict |",
             "|---|---|---|---|---|---|---|"]
    for t in TARGETS:
        d = v[t.key]
        extra = f" (with {', '.join(d['conflicts_with'])})" if d["conflicts_with"] else ""
        seen = "—" if not d["range_seen"] else f"{f(d['range_seen'][0])} … {f(d['range_seen'][1])}"
        lines.append(f"| {t.what} | {t.paper} | {both(d['start'])} | {both(d['fitted'])} | {f(d['alone'])} | {seen} | "
                     f"{d['verdict']}{extra} |")
    lines += ["", "| input | bounds | start | fitted | why these bounds |", "|---|---|---|---|---|"]
    for u in res.unknowns:
        lines.append(f"| {u.name} | {u.lo:g}–{u.hi:g} | {f(res.start.overrides.get(u.name))} | "
                     f"{f(res.best.overrides.get(u.name))} | {u.why} |")
    lines += ["", f"Cost (sum of squared misses over each target's 'near' tolerance): start {res.start.cost():.2f}, "
              f"fitted {res.best.cost():.2f}; {res.evaluations} candidate turbines evaluated."]
    return "\n".join(lines) + "\n"
