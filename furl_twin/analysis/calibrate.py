"""Fit uncertain turbine parameters to a bag: least squares on the compare residuals, with bounds.

The bag is split in time: the first `train_fraction` is the training part, the rest is held out.
On each part the twin is driven exactly as `furl-twin compare` drives it (segments, measured start
state, measured wind). The residuals are the wrapped yaw error and the furl error at every
measured joint sample of the training part, each joint divided by max(its measured standard
deviation over the training parts, 1 deg) so both joints count, and by sqrt(N). Several bags
(runs in different winds) stack their training residuals; each is held out on its own last part. `scipy.optimize.least_squares` (trust region
reflective, bounds) works on parameters scaled to [0, 1] between their bounds; its Jacobian comes
from forward differences, all perturbed parameter sets integrated at once as one batch of twins.
Parameters that only change the model's tables (live = False in the schema, e.g. vane_cl_alpha)
get a rebuilt turbine spec per value.

Default bounds: [p/4, 4p] (within the schema's range) around the config's value p; a parameter
that is 0 in the config needs explicit bounds (`name=LO:HI`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from furl_twin import schema
from furl_twin.analysis.metrics import metrics_for
from furl_twin.analysis.replay import Segment, TwinRun, plan_segments, run_twin, twin_yaw_unwrapped
from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.errors import ConfigError
from furl_twin.io.bag.layout import MEASURED_JOINTS
from furl_twin.io.progress import Steps
from furl_twin.sim.twin import TurbineSpec

ALIASES = {"a": "a_shift", "lift_slope": "vane_cl_alpha", "wake": "wake_depth"}
MIN_SIGMA = math.radians(1.0)
FD_STEP = 2e-3  # forward-difference step in the [0, 1]-scaled parameters
DEFAULT_TRAIN_FRACTION = 0.7
DEFAULT_MAX_EVALS = 40


class CalibrationError(CompareError):
    """Calibration cannot run with these arguments (parameters, bounds, split)."""


@dataclass
class FitParam:
    """One parameter to fit: its bounds and whether it needs a rebuilt spec (table parameter)."""

    name: str
    initial: float
    lower: float
    upper: float
    table: bool

    def to_unit(self, v: float) -> float:
        return (v - self.lower) / (self.upper - self.lower)

    def from_unit(self, u: float) -> float:
        return self.lower + float(u) * (self.upper - self.lower)


def parse_params(text: str | Sequence[str], values: dict[str, Any]) -> list[FitParam]:
    """`a_shift,thrust_scale,yaw_viscous=0:20` -> FitParams (aliases: a = a_shift)."""
    items = text.split(",") if isinstance(text, str) else list(text)
    items = [i.strip() for i in items if i and i.strip()]
    if not items:
        raise CalibrationError("--params: give at least one parameter, e.g. --params a_shift,thrust_scale")
    out: list[FitParam] = []
    for item in items:
        name, _, rng = item.partition("=")
        name = ALIASES.get(name.strip(), name.strip())
        try:
            f = schema.field(name)
        except ConfigError:
            numeric = [x.name for x in schema.FIELDS if x.kind == "float" and x.name in values]
            raise CalibrationError(f"--params {item}: unknown parameter {name!r} (real-valued parameters of this "
                                   f"config: {', '.join(numeric)}; aliases: " +
                                   ", ".join(f"{k}={v}" for k, v in ALIASES.items()) + ")") from None
        if f.kind != "float":
            raise CalibrationError(f"--params {name}: only real-valued parameters can be fitted ({name} is {f.kind})")
        if name not in values or values[name] is None:
            raise CalibrationError(f"--params {name}: does not apply to this config (geometry parametrization "
                                   f"{values.get('parametrization')!r})")
        if any(p.name == name for p in out):
            raise CalibrationError(f"--params {name}: given twice")
        p0 = float(values[name])
        slo = -math.inf if f.lo is None else f.lo
        shi = math.inf if f.hi is None else f.hi
        if rng:
            lo_t, sep, hi_t = rng.partition(":")
            try:
                lo, hi = float(lo_t), float(hi_t)
            except ValueError:
                raise CalibrationError(f"--params {item}: bounds must be LO:HI numbers, e.g. {name}=0:20") from None
            if not sep or not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
                raise CalibrationError(f"--params {item}: bounds must be LO:HI with LO < HI, e.g. {name}=0:20")
            if lo < slo or hi > shi:
                raise CalibrationError(f"--params {item}: bounds must lie within {name}'s range {f.range_text()} {f.unit}")
        else:
            if p0 == 0.0:
                raise CalibrationError(f"--params {name}: the config's value is 0, give bounds as {name}=LO:HI "
                                       f"(range {f.range_text()} {f.unit})")
            lo, hi = sorted((p0 / 4.0, p0 * 4.0))
            lo, hi = max(lo, slo), min(hi, shi)
        init = min(max(p0, lo), hi)
        out.append(FitParam(name=name, initial=init, lower=lo, upper=hi, table=not f.live))
    return out


@dataclass
class Part:
    """Training or held-out part of one bag: its segments."""

    name: str
    segments: list[Segment]
    t_from: float
    t_to: float


def _part(m: MeasuredTrace, name: str, t_from: float | None, t_to: float | None, wind=None, spec=None) -> Part:
    segs, _ = plan_segments(m, t_from=t_from, t_to=t_to, wind=wind, spec=spec)
    return Part(name=name, segments=segs, t_from=segs[0].start, t_to=segs[-1].end)


class Evaluator:
    """Residuals of many parameter sets on one part, batching sets that share the model's tables."""

    def __init__(self, spec: TurbineSpec, m: MeasuredTrace, part: Part, params: Sequence[FitParam]):
        self.spec, self.m, self.part, self.params = spec, m, part, list(params)
        self.sigma_yaw = self.sigma_furl = 1.0
        self.scale = 1.0
        self._specs: dict[tuple, TurbineSpec] = {}
        self.evaluations = 0
        idx = np.concatenate([s.idx for s in part.segments])
        self.yaw_m = np.unwrap(m.yaw)[idx]
        self.furl_m = m.furl[idx]
        self.n = idx.size

    def _spec_for(self, values: dict[str, float]) -> TurbineSpec:
        key = tuple((p.name, values[p.name]) for p in self.params if p.table)
        if not key:
            return self.spec
        if key not in self._specs:
            from furl_twin.io.config import build_spec

            if len(self._specs) > 8:
                self._specs.clear()
            self._specs[key] = build_spec(schema.validate_values({**self.spec.values, **dict(key)}, given=dict(key)),
                                          source=self.spec.source)
        return self._specs[key]

    def runs(self, sets: Sequence[dict[str, float]]) -> list[tuple[TwinRun, int]]:
        """TwinRun and column for each parameter set (sets sharing tables share one batch)."""
        groups: dict[tuple, list[int]] = {}
        for i, v in enumerate(sets):
            key = tuple((p.name, v[p.name]) for p in self.params if p.table)
            groups.setdefault(key, []).append(i)
        out: list[Any] = [None] * len(sets)
        for key, members in groups.items():
            spec = self._spec_for(sets[members[0]])
            live = [{p.name: sets[i][p.name] for p in self.params if not p.table} for i in members]
            run = run_twin(spec, self.m, self.part.segments, live)
            for j, i in enumerate(members):
                out[i] = (run, j)
        self.evaluations += len(sets)
        return out

    def residuals(self, sets: Sequence[dict[str, float]]) -> np.ndarray:
        """(len(sets), 2N) weighted residuals."""
        res = np.empty((len(sets), 2 * self.n))
        for i, (run, j) in enumerate(self.runs(sets)):
            yaw_t = twin_yaw_unwrapped(self.m, self.part.segments, run, j)
            ey = np.atleast_1d(np.mod(yaw_t - self.yaw_m + math.pi, 2 * math.pi) - math.pi)
            ef = run.furl[j] - self.furl_m
            res[i, :self.n] = ey / self.sigma_yaw
            res[i, self.n:] = ef / self.sigma_furl
        return res * self.scale

    def metrics(self, values: dict[str, float]) -> dict[str, Any]:
        run, j = self.runs([values])[0]
        return metrics_for(self.m, self.part.segments, run, j)


def calibrate(bags: MeasuredTrace | Sequence[MeasuredTrace], spec: TurbineSpec, params: Sequence[FitParam], *,
              train_fraction: float = DEFAULT_TRAIN_FRACTION, max_evals: int = DEFAULT_MAX_EVALS,
              fd_step: float = FD_STEP, winds: Sequence | None = None) -> dict[str, Any]:
    """Fit `params` on the training part of each bag; report both parts before and after (the `--json` object).
    `winds`: one WindSource per bag (`calibrate --wind SPEC`) driving the twin instead of the bag's wind.

    With several bags (e.g. runs in different winds) the residuals of their training parts are
    stacked, each bag weighted equally; the held-out parts are reported per bag and combined.
    """
    from scipy.optimize import least_squares

    bags = [bags] if isinstance(bags, MeasuredTrace) else list(bags)
    if not bags:
        raise CalibrationError("calibrate needs at least one bag")
    if not 0.05 <= train_fraction <= 0.95:
        raise CalibrationError(f"--train-fraction {train_fraction:g} is out of range [0.05, 0.95]")
    wall0 = time.perf_counter()
    trains, helds = [], []
    winds = list(winds) if winds is not None else [None] * len(bags)
    for m, wind in zip(bags, winds):
        lo = max(m.t[0], m.wind_t[0]) if wind is None else m.t[0]
        hi = min(m.t[-1], m.wind_t[-1]) if wind is None else m.t[-1]
        split = lo + train_fraction * (hi - lo)
        try:
            train = _part(m, "train", None, split, wind, spec)
            held = _part(m, "held_out", split, None, wind, spec)
        except CompareError as e:
            raise CalibrationError(f"cannot split bag {m.path} at {split:.2f} s into training and held-out parts: {e}") from None
        trains.append(Evaluator(spec, m, train, params))
        helds.append(Evaluator(spec, m, held, params))
    # one weight per joint for all bags: a degree of error counts the same everywhere
    yaw_all = np.concatenate([ev.yaw_m - ev.yaw_m.mean() for ev in trains])
    furl_all = np.concatenate([ev.furl_m - ev.furl_m.mean() for ev in trains])
    sigma_yaw = max(float(np.sqrt(np.mean(yaw_all ** 2))), MIN_SIGMA)
    sigma_furl = max(float(np.sqrt(np.mean(furl_all ** 2))), MIN_SIGMA)
    n_total = sum(ev.n for ev in trains)
    for ev in trains:
        ev.sigma_yaw, ev.sigma_furl, ev.scale = sigma_yaw, sigma_furl, 1.0 / math.sqrt(n_total)
    base = {p.name: p.initial for p in params}
    u0 = np.array([p.to_unit(p.initial) for p in params])

    def values_of(u: np.ndarray) -> dict[str, float]:
        return {p.name: p.from_unit(min(max(x, 0.0), 1.0)) for p, x in zip(params, u)}

    def stacked(sets: list[dict[str, float]]) -> np.ndarray:
        return np.concatenate([ev.residuals(sets) for ev in trains], axis=1)

    cache: dict[bytes, np.ndarray] = {}
    evaluations = [0]

    def fun(u: np.ndarray) -> np.ndarray:
        key = np.asarray(u, dtype=float).tobytes()
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = stacked([values_of(u)])[0]
            evaluations[0] += 1
            progress(min(evaluations[0], max_evals - 1), max_evals)
        return cache[key]

    def jac(u: np.ndarray) -> np.ndarray:
        r0 = fun(u)
        steps, sets = [], []
        for k in range(len(params)):
            du = fd_step if u[k] + fd_step <= 1.0 else -fd_step
            v = np.array(u, dtype=float)
            v[k] += du
            steps.append(du)
            sets.append(values_of(v))
        r = stacked(sets)
        return ((r - r0[None, :]) / np.asarray(steps)[:, None]).T

    progress = Steps(f"calibrating {', '.join(p.name for p in params)} on {len(bags)} bag(s) "
                     f"(at most {max_evals} evaluations)")
    try:
        r_before = fun(u0)
        sol = least_squares(fun, u0, jac=jac, bounds=(np.zeros(len(params)), np.ones(len(params))), method="trf",
                            x_scale=1.0, max_nfev=max_evals, ftol=1e-10, xtol=1e-8, gtol=1e-10)
    except BaseException:
        progress.close()
        raise
    progress(max_evals, max_evals)  # its end line
    fitted = {k: float(f"{v:.6g}") for k, v in values_of(sol.x).items()}
    r_after = stacked([fitted])[0]
    out_params = {}
    for p in params:
        v = fitted[p.name]
        out_params[p.name] = {"initial": p.initial, "fitted": v, "lower": p.lower, "upper": p.upper,
                              "change_pct": 100.0 * (v - p.initial) / p.initial if p.initial else None,
                              "at_bound": bool(math.isclose(v, p.lower, rel_tol=1e-6, abs_tol=1e-12)
                                               or math.isclose(v, p.upper, rel_tol=1e-6, abs_tol=1e-12))}

    def part_report(evs: list[Evaluator], with_cost: bool) -> dict[str, Any]:
        per = []
        for ev in evs:
            per.append({"bag": ev.m.path, "interval_s": [ev.part.t_from, ev.part.t_to], "n_samples": ev.n,
                        "before": ev.metrics(base), "after": ev.metrics(fitted)})
        rep: dict[str, Any] = {"interval_s": per[0]["interval_s"], "n_samples": sum(p["n_samples"] for p in per),
                               "before": _combined([p["before"] for p in per], [p["n_samples"] for p in per]),
                               "after": _combined([p["after"] for p in per], [p["n_samples"] for p in per])}
        if len(per) > 1:
            rep["bags"] = per
        if with_cost:
            rep["cost_before"] = float(0.5 * r_before @ r_before)
            rep["cost_after"] = float(0.5 * r_after @ r_after)
        return rep

    return {
        "params": out_params,
        "train": part_report(trains, True),
        "held_out": part_report(helds, False),
        "weights": {"sigma_yaw_deg": math.degrees(sigma_yaw), "sigma_furl_deg": math.degrees(sigma_furl)},
        "train_fraction": train_fraction,
        "evaluations": sum(ev.evaluations for ev in trains),
        "optimizer": {"success": bool(sol.success), "status": int(sol.status), "message": str(sol.message),
                      "nfev": int(sol.nfev), "njev": int(sol.njev or 0)},
        "wall_time_s": time.perf_counter() - wall0,
        "bag": bags[0].path if len(bags) == 1 else [m.path for m in bags],
        "config": spec.source,
    }


def _combined(metrics: list[dict[str, Any]], weights: list[int]) -> dict[str, Any]:
    """One bag's metrics as they are; several bags: RMSE pooled over samples, the rest sample-weighted means."""
    if len(metrics) == 1:
        return metrics[0]
    w = np.asarray(weights, dtype=float)
    out: dict[str, Any] = {}
    for j in MEASURED_JOINTS:
        rows = [m[j] for m in metrics]
        r = {"rmse_deg": math.sqrt(float(np.sum(w * np.array([x["rmse_deg"] for x in rows]) ** 2) / w.sum())),
             "max_abs_deg": max(x["max_abs_deg"] for x in rows)}
        for k in ("bias_deg", "corr", "lag_s"):
            vals = [(x[k], wi) for x, wi in zip(rows, w) if x[k] is not None]
            r[k] = float(sum(v * wi for v, wi in vals) / sum(wi for _, wi in vals)) if vals else None
        out[j] = r
    return out


def write_config(config_path: str | Path, out_path: str | Path, result: dict[str, Any]) -> Path:
    """The config with the fitted values, file paths re-based to the output's folder, provenance in comments."""
    import os

    from furl_twin.io.config import PATH_FIELDS, dump_values, read_values

    src, out = Path(config_path), Path(out_path)
    if not out.parent.is_dir():
        raise CalibrationError(f"-o {out}: folder {out.parent} does not exist")
    raw = read_values(src)
    for k in PATH_FIELDS:
        v = raw.get(k)
        if isinstance(v, str) and v and v != "flat_plate":
            q = Path(v)
            if not q.is_absolute():
                q = (src.parent / q).resolve()
            here = out.parent.resolve()
            raw[k] = str(q) if os.path.commonpath([q, here]) == os.sep else os.path.relpath(q, here)
    comments = {}
    for name, p in result["params"].items():
        raw[name] = p["fitted"]
        comments[name] = f"calibrated (was {p['initial']:g}; bounds {p['lower']:g}..{p['upper']:g})"
    h, tr = result["held_out"], result["train"]
    bags = result["bag"] if isinstance(result["bag"], list) else [result["bag"]]
    header = (f"Calibrated by furl-twin calibrate from {src} on {'bags' if len(bags) > 1 else 'bag'} {', '.join(bags)}\n"
              f"fitted: {', '.join(result['params'])}; the first {100 * result['train_fraction']:.0f} % of each bag "
              f"trained, the rest held out\n"
              f"held-out yaw RMSE {h['before']['yaw']['rmse_deg']:.3f} -> {h['after']['yaw']['rmse_deg']:.3f} deg, "
              f"furl RMSE {h['before']['furl']['rmse_deg']:.3f} -> {h['after']['furl']['rmse_deg']:.3f} deg")
    out.write_text(dump_values(raw, comments=comments, header=header))
    return out


def plot_fit(bags: Sequence[MeasuredTrace], spec: TurbineSpec, params: Sequence[FitParam], result: dict[str, Any],
             path: str | Path) -> Path:
    """Measured, initial and calibrated twin (yaw and furl) over each bag; the held-out part shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = {p.name: p.initial for p in params}
    fitted = {k: v["fitted"] for k, v in result["params"].items()}
    bags = list(bags)
    fig, axes = plt.subplots(2, len(bags), figsize=(6.5 * len(bags), 6.5), squeeze=False, constrained_layout=True)
    split = result["train_fraction"]
    for col, m in enumerate(bags):
        lo, hi = max(m.t[0], m.wind_t[0]), min(m.t[-1], m.wind_t[-1])
        cut = lo + split * (hi - lo)
        for part in (_part(m, "train", None, cut), _part(m, "held_out", cut, None)):
            ev = Evaluator(spec, m, part, params)
            idx = np.concatenate([s.idx for s in part.segments])
            t = m.t[idx]
            (r0, j0), (r1, j1) = ev.runs([base, fitted])
            first = part.name == "train"
            for row, meas, twin0, twin1 in (
                    (0, ev.yaw_m, twin_yaw_unwrapped(m, part.segments, r0, j0), twin_yaw_unwrapped(m, part.segments, r1, j1)),
                    (1, ev.furl_m, r0.furl[j0], r1.furl[j1])):
                ax = axes[row, col]
                ax.plot(t, np.degrees(meas), color="#1f77b4", lw=1.6, label="measured" if first else None)
                ax.plot(t, np.degrees(twin0), color="0.55", lw=1.0, ls="--", label="twin, config" if first else None)
                ax.plot(t, np.degrees(twin1), color="#ff7f0e", lw=1.1, label="twin, calibrated" if first else None)
        for row in (0, 1):
            ax = axes[row, col]
            ax.axvspan(cut, hi, color="0.92", lw=0, zorder=0)
            ax.grid(alpha=0.3)
            ax.set_ylabel(("yaw" if row == 0 else "furl") + " [deg]")
        axes[0, col].set_title(f"{Path(m.path).name} (shaded: held out)")
        axes[1, col].set_xlabel("time [s]")
        axes[0, col].legend(fontsize=8)
    fig.suptitle("calibrated: " + ", ".join(f"{k} {v['initial']:g} -> {v['fitted']:g}" for k, v in result["params"].items()))
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
