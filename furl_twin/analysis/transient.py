"""Settle-until-steady runs in one batch: what the paper did, on the shared step API.

A *program* is one turbine's list of constant wind speeds; the turbine starts from a given state,
and at each wind speed integrates from the previous state until it has settled, then records the
steady state and moves on to the next speed. Every program of a study runs in one `Twin` batch
(each turbine its own wind, its own settling), advanced chunk by chunk; finished turbines are
dropped from the batch as it empties.

Settling criterion (per turbine): after at least `t_min`, both yaw and furl rates stay below
`rate_tol_deg` for `quiet` seconds, or both angles stay within a `ptp_tol_deg` band for that long
(a vibration too small to matter, such as a tail buzzing on its stop, is steady). A joint held by dry friction is stuck (Karnopp's law brings
its rate to zero), so it passes the rate test at once: a stuck tail is steady wherever friction
holds it, and the sweep does not creep back to the frictionless answer. A turbine still moving
after `t_max` is recorded as not settled, with the mean over the last `avg_window` seconds and
half the peak-to-peak swing there as its oscillation amplitude.

The result of a program depends only on its own inputs and on the physics step: all cases of a
study run with one common `dt` (cases.common_dt), so a program gives the same bits alone, in any
batch, in another process or on a Dask worker.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from furl_twin.analysis.progress import NEVER, ProgressFn, StopFlag, quiet as no_progress
from furl_twin.sim.twin import OUT_NAMES, Twin, TurbineSpec

_C = {name: OUT_NAMES.index(name) for name in ("yaw_error", "furl", "yaw_rate", "furl_rate", "power", "thrust")}


@dataclass(frozen=True)
class SettleOptions:
    """How a transient run decides a turbine is steady (seconds, degrees per second)."""

    interval: float = 0.05  # output sample: rates are checked at this resolution
    chunk: float = 0.25  # batch advance between settling checks
    quiet: float = 1.0  # both rates below tolerance for this long
    rate_tol_deg: float = 0.01
    ptp_tol_deg: float = 0.002  # ... or both angles within this peak-to-peak band for `quiet` seconds
    t_min: float = 1.0
    t_max: float = 120.0
    avg_window: float = 20.0  # unsettled: mean and amplitude over this last stretch


@dataclass
class Program:
    """One turbine: wind speeds to visit in order, starting state and value overrides."""

    winds: np.ndarray
    overrides: dict[str, Any]
    yaw: float = 0.0
    furl: float = 0.0
    rotor_speed: float = 0.0


@dataclass
class ProgramResult:
    """Rows (wind, yaw_err, furl, power, thrust, settled, amp_yaw, amp_furl, t_settle, t90) per visited wind."""

    rows: list[tuple] = field(default_factory=list)

    @property
    def done(self) -> int:
        return len(self.rows)


def run_programs(spec: TurbineSpec, programs: Sequence[Program], dt: float, opts: SettleOptions = SettleOptions(),
                 progress: ProgressFn = no_progress, stop: StopFlag = NEVER, parallel: bool | None = None,
                 progress_offset: int = 0, progress_total: int | None = None) -> list[ProgramResult]:
    """Run every program to the end (or until `stop` is set); one result per program, in order.

    t90 is the time from the wind step until the yaw error first covered 90 % of its change from
    the state before the step to the steady one (the paper's characteristic time T_c).
    """
    n = len(programs)
    results = [ProgramResult() for _ in range(n)]
    if n == 0:
        return results
    total = progress_total if progress_total is not None else sum(len(p.winds) for p in programs)
    steps = max(1, int(round(opts.chunk / opts.interval)))
    chunk = steps * opts.interval
    cap = int(math.ceil(opts.t_max / opts.interval)) + 2 * steps
    tol = math.radians(opts.rate_tol_deg)
    ptp_tol = math.radians(opts.ptp_tol_deg)
    nq = max(2, int(round(opts.quiet / opts.interval)))
    navg = max(1, int(round(opts.avg_window / opts.interval)))

    rows = np.arange(n)  # program of each batch row
    twin = _make_twin(spec, programs, rows, dt)
    twin.set_state(yaw=np.array([p.yaw for p in programs]), furl=np.array([p.furl for p in programs]),
                   yaw_rate=0.0, furl_rate=0.0, rotor_speed=np.array([p.rotor_speed for p in programs]))
    ptr = np.zeros(n, dtype=int)
    t_in = np.zeros(n)
    quiet = np.zeros(n)
    start_err = np.array([p.yaw for p in programs], dtype=float)
    trace = np.zeros((3, n, cap))  # yaw error, furl, power since the step
    fill = np.zeros(n, dtype=int)
    done_count = 0
    winds = [np.asarray(p.winds, dtype=float) for p in programs]
    active = np.array([w.size > 0 for w in winds])
    wind = np.zeros((steps, n, 2))
    speed = np.array([w[0] if w.size else 0.0 for w in winds])

    while active[rows].any():
        if stop.is_set:
            break
        if rows.size >= 8 and np.count_nonzero(active[rows]) < 0.6 * rows.size:
            keep = active[rows]
            x = twin.x[keep].copy()
            rows = rows[keep]
            twin = _make_twin(spec, programs, rows, dt)
            twin.set_state(yaw=x[:, 0], furl=x[:, 1], yaw_rate=x[:, 2], furl_rate=x[:, 3], rotor_speed=x[:, 4])
            wind = np.zeros((steps, rows.size, 2))
        m = rows.size
        wind[:, :, 0] = speed[rows][None, :]
        out = twin.advance(wind, opts.interval, parallel=parallel)
        d = out.data  # (steps, m, NOUT)
        err = d[:, :, _C["yaw_error"]]
        rate_max = np.maximum(np.abs(d[:, :, _C["yaw_rate"]]).max(axis=0), np.abs(d[:, :, _C["furl_rate"]]).max(axis=0))
        j_all = rows
        # traces of the running step (t_in <= t_max keeps them inside `cap`)
        idx = np.minimum(fill[j_all][:, None] + np.arange(steps)[None, :], cap - 1)
        trace[0, j_all[:, None], idx] = err.T
        trace[1, j_all[:, None], idx] = d[:, :, _C["furl"]].T
        trace[2, j_all[:, None], idx] = d[:, :, _C["power"]].T
        fill[j_all] = np.minimum(fill[j_all] + steps, cap)
        t_in[j_all] += chunk
        still = rate_max < tol
        quiet[j_all] = np.where(still, quiet[j_all] + chunk, 0.0)
        settled = (quiet[j_all] >= opts.quiet - 1e-9) & (t_in[j_all] >= opts.t_min - 1e-9)
        # a vibration too small to matter (e.g. on a stop) also counts as settled
        late = ~settled & (fill[j_all] >= nq) & (t_in[j_all] >= opts.t_min - 1e-9)
        if late.any():
            jl = j_all[late]
            win = fill[jl][:, None] - nq + np.arange(nq)[None, :]
            band = np.maximum(np.ptp(trace[0, jl[:, None], win], axis=1), np.ptp(trace[1, jl[:, None], win], axis=1))
            settled[np.nonzero(late)[0][band < ptp_tol]] = True
        timeout = t_in[j_all] >= opts.t_max - 1e-9
        for r in np.nonzero((settled | timeout) & active[j_all])[0]:
            j = j_all[r]
            wv = winds[j][ptr[j]]
            f = fill[j]
            if settled[r]:
                row = (wv, err[-1, r], d[-1, r, _C["furl"]], d[-1, r, _C["power"]], d[-1, r, _C["thrust"]], 1.0,
                       0.0, 0.0, t_in[j])
                final = err[-1, r]
            else:
                lo = max(0, f - navg)
                ye, fu, pw = trace[0, j, lo:f], trace[1, j, lo:f], trace[2, j, lo:f]
                row = (wv, float(ye.mean()), float(fu.mean()), float(pw.mean()), d[-1, r, _C["thrust"]], 0.0,
                       0.5 * float(np.ptp(ye)), 0.5 * float(np.ptp(fu)), t_in[j])
                final = float(ye.mean())
            t90 = _t90(trace[0, j, :f], start_err[j], final, opts.interval)
            results[j].rows.append(row + (t90,))
            done_count += 1
            start_err[j] = final
            ptr[j] += 1
            t_in[j] = 0.0
            quiet[j] = 0.0
            fill[j] = 0
            if ptr[j] >= winds[j].size:
                active[j] = False
            else:
                speed[j] = winds[j][ptr[j]]
        progress(progress_offset + done_count, total)
    return results


def _make_twin(spec: TurbineSpec, programs: Sequence[Program], rows: np.ndarray, dt: float) -> Twin:
    return Twin(spec, int(rows.size), [{**programs[j].overrides, "dt": dt} for j in rows])


def _t90(err: np.ndarray, start: float, final: float, interval: float) -> float:
    """Time for err to first cover 90 % of the way from start to final (nan if there was no change)."""
    change = final - start
    if err.size == 0 or abs(change) < math.radians(0.05):
        return math.nan
    frac = (err - start) / change
    hit = np.nonzero(frac >= 0.9)[0]
    return float((hit[0] + 1) * interval) if hit.size else math.nan
