"""Steady-state hysteresis sweeps: yaw and furl against wind speed, up and down, per parameter value.

`sweep(cases, grid, method=...)` returns one `Curve` per case:
- method "transient" does what the paper did: for each wind speed of the grid, increasing and
  then decreasing, start from the previous steady state and integrate until settled (see
  transient.py for the settling criterion and how dry friction is treated). All cases run in one
  batch; with an executor of several workers the cases are split over them.
- method "continuation" follows the equilibrium branches directly (continuation.py): folds,
  unstable branch, exact v_enter / v_exit.
Both also give the characteristic time T_c (the yaw reaches 90 % of its final value after the
wind is switched on with the rotor aligned, as in the paper's Fig. 5), from a batch of runs, one
per wind speed at which the turbine furls, started from the aligned rotor with the tail at rest.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import partial
from typing import Sequence

import numpy as np

from furl_twin.analysis import thresholds
from furl_twin.analysis.cases import AnalysisError, Case, aligned_state, common_dt, group_by_spec
from furl_twin.analysis.continuation import ContinuationOptions, run_continuation
from furl_twin.analysis.parallel import InProcess, split
from furl_twin.analysis.progress import NEVER, ProgressFn, StopFlag, quiet as no_progress
from furl_twin.analysis.results import Branch, Curve
from furl_twin.analysis.steady import rest_furl
from furl_twin.analysis.transient import Program, ProgramResult, SettleOptions, run_programs

METHODS = ("transient", "continuation")


@dataclass
class SweepResult:
    """Curves of a sweep and how it ran."""

    curves: list[Curve]
    method: str
    grid: np.ndarray
    threshold_deg: float
    wall_time_s: float = 0.0
    interrupted: bool = False
    executor: str = "in-process"
    dt: float = 0.0

    def to_json(self) -> dict:
        return {
            "method": self.method,
            "threshold_deg": self.threshold_deg,
            "wind": [float(self.grid[0]), float(self.grid[-1]), float(self.grid[1] - self.grid[0])],
            "physics_dt_s": self.dt,
            "executor": self.executor,
            "wall_time_s": round(self.wall_time_s, 3),
            "interrupted": self.interrupted,
            "curves": [c.to_json() for c in self.curves],
        }


def sweep(cases: Sequence[Case], grid: np.ndarray, method: str = "transient", threshold_deg: float = 10.0,
          tc: bool = True, settle: SettleOptions = SettleOptions(),
          continuation: ContinuationOptions = ContinuationOptions(), executor=None,
          progress: ProgressFn = no_progress, stop: StopFlag = NEVER) -> SweepResult:
    """Sweep every case over the wind grid (increasing, then decreasing) with the chosen method."""
    if method not in METHODS:
        raise AnalysisError(f"--method: {method!r} is not one of {', '.join(METHODS)}")
    if not (0.0 < threshold_deg < 180.0):
        raise AnalysisError(f"--threshold-deg: {threshold_deg:g} must be in (0, 180) deg")
    grid = np.asarray(grid, dtype=float)
    if grid.size < 2 or np.any(np.diff(grid) <= 0.0):
        raise AnalysisError("wind grid: needs at least 2 increasing wind speeds")
    t0 = time.perf_counter()
    ex = executor or InProcess()
    dt = common_dt(cases)
    if method == "transient":
        curves = _transient(cases, grid, threshold_deg, dt, settle, tc, ex, progress, stop)
    else:
        curves = run_continuation(cases, grid, threshold_deg, dt, continuation, progress, stop)
        if tc and not stop.is_set:
            _attach_tc(cases, curves, grid, dt, settle, ex, stop)
    return SweepResult(curves=curves, method=method, grid=grid, threshold_deg=threshold_deg,
                       wall_time_s=time.perf_counter() - t0, interrupted=stop.is_set, executor=ex.name, dt=dt)


# ---------------------------------------------------------------------------------------- transient
def _sweep_program(case: Case, grid: np.ndarray) -> Program:
    s = aligned_state({**case.spec.values, **case.overrides}, grid[0])
    return Program(np.concatenate([grid, grid[::-1]]), dict(case.overrides), s["yaw"], s["furl"], s["rotor_speed"])


def _tc_program(case: Case, wind: float) -> Program:
    s = aligned_state({**case.spec.values, **case.overrides}, wind)
    return Program(np.array([wind]), dict(case.overrides), s["yaw"], s["furl"], s["rotor_speed"])


def _run_jobs(jobs: list[tuple[int, Program]], cases: Sequence[Case], dt: float, settle: SettleOptions, ex,
              progress: ProgressFn, stop: StopFlag, base: int = 0, total: int | None = None) -> dict[int, ProgramResult]:
    """Run (case index, program) jobs on the executor; results keyed by job position."""
    out: dict[int, ProgramResult] = {}
    if not jobs:
        return out
    total = total if total is not None else sum(len(p.winds) for _, p in jobs)
    by_spec: dict[int, list[int]] = {}
    for k, (ci, _) in enumerate(jobs):
        by_spec.setdefault(id(cases[ci].spec), []).append(k)
    tasks, members = [], []
    for ks in by_spec.values():
        spec = cases[jobs[ks[0]][0]].spec
        if ex.in_process:
            groups = [list(range(len(ks)))]
        else:
            groups = split(ks, [len(jobs[k][1].winds) + 20.0 for k in ks], 3 * ex.workers)
        for g in groups:
            kk = [ks[i] for i in g]
            progs = [jobs[k][1] for k in kk]
            tasks.append(partial(run_programs, spec, progs, dt, settle, parallel=False))
            members.append(kk)
    done = [base]
    if ex.in_process:
        for t, kk in zip(tasks, members):
            if stop.is_set:
                break
            res = t.func(*t.args, **t.keywords, progress=progress, stop=stop, progress_offset=done[0],
                         progress_total=total)
            for k, r in zip(kk, res):
                out[k] = r
            done[0] += sum(r.done for r in res)
    else:
        def on_done(i, res):
            for k, r in zip(members[i], res):
                out[k] = r
            done[0] += sum(r.done for r in res)
            progress(done[0], total)

        ex.run(tasks, on_done, stop)
    return out


def _transient(cases, grid, threshold_deg, dt, settle, tc, ex, progress, stop) -> list[Curve]:
    thr = math.radians(threshold_deg)
    rest = _rest(cases, dt)
    jobs = [(i, _sweep_program(c, grid)) for i, c in enumerate(cases)]
    n_tc = len(cases) * grid.size if tc else 0
    total = sum(len(p.winds) for _, p in jobs) + n_tc
    tc_jobs = [(i, _tc_program(c, w)) for i, c in enumerate(cases) for w in grid] if tc else []
    results = _run_jobs(jobs + tc_jobs, cases, dt, settle, ex, progress, stop, total=total)
    curves = []
    n = grid.size
    for k, (i, prog) in enumerate(jobs):
        c = cases[i]
        r = results.get(k, ProgramResult())
        rows = [row[:9] for row in r.rows]
        curve = Curve(param=c.param, value=c.value, method="transient", threshold=thr, rest_furl=float(rest[i]),
                      up=Branch.from_rows(rows[:n]), down=Branch.from_rows(rows[n:]),
                      complete=len(rows) == 2 * n)
        thresholds.analyse_grid(curve)
        curves.append(curve)
    if tc:
        tcs: dict[int, list] = {}
        for k, (i, prog) in enumerate(tc_jobs):
            r = results.get(len(jobs) + k)
            if r is not None and r.rows:
                row = r.rows[0]
                if row[2] - rest[i] > thr and math.isfinite(row[9]):
                    tcs.setdefault(i, []).append((row[0], row[9]))
        for i, curve in enumerate(curves):
            curve.tc = np.array(tcs.get(i, []), dtype=float).reshape(-1, 2)
    return curves


def _rest(cases: Sequence[Case], dt: float) -> np.ndarray:
    rest = np.zeros(len(cases))
    for spec, idx in group_by_spec(cases):
        rest[idx] = rest_furl(spec, [{**cases[i].overrides, "dt": dt} for i in idx])
    return rest


def _attach_tc(cases, curves: list[Curve], grid, dt, settle, ex, stop) -> None:
    """T_c runs for a continuation sweep, at the grid winds where the up path furls."""
    jobs = []
    for i, (c, curve) in enumerate(zip(cases, curves)):
        for w, f in zip(curve.up.wind, curve.up.furl):
            if f - curve.rest_furl > curve.threshold:
                jobs.append((i, _tc_program(c, float(w))))
    results = _run_jobs(jobs, cases, dt, settle, ex, no_progress, stop)
    tcs: dict[int, list] = {}
    for k, (i, _) in enumerate(jobs):
        r = results.get(k)
        if r is not None and r.rows:
            row = r.rows[0]
            if row[2] - curves[i].rest_furl > curves[i].threshold and math.isfinite(row[9]):
                tcs.setdefault(i, []).append((row[0], row[9]))
    for i, curve in enumerate(curves):
        curve.tc = np.array(tcs.get(i, []), dtype=float).reshape(-1, 2)
