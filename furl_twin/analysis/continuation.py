"""Equilibrium branches by pseudo-arclength continuation: folds, unstable branch, v_enter / v_exit.

For every case the steady equations (furl_twin.analysis.steady) are followed in (θ, ψ[, Ω], V)
by Keller's pseudo-arclength method: predictor along the tangent, Newton corrector on the
residual plus the arclength condition, adaptive step. All cases advance together (one batch of
`Twin.derivatives` calls per Newton iteration). Where the wind speed turns back along the curve
there is a fold; stability at every point comes from the eigenvalues of the linearized system.

Dry friction: the curve for increasing wind is traced with the joints sliding the way furling
moves them (tail towards the upper stop, yaw the way the rotor force turns it), the curve for
decreasing wind with them sliding back; each is the quasi-static edge of the stick band (see
steady.py). Without dry friction both are the frictionless curve.

The quasi-static path on the wind grid then follows the stable branch it is on; where that
branch ends at a fold it jumps to the nearest stable branch in the direction of motion (more
furl going up, less going down). v_enter and v_exit are where this path crosses the threshold:
at a fold when it jumps across it, else where a branch crosses it (interpolated between traced
points). The grid points are then solved exactly by Newton at fixed wind speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from furl_twin.analysis.cases import Case, aligned_state, group_by_spec
from furl_twin.analysis.progress import NEVER, ProgressFn, StopFlag, quiet as no_progress
from furl_twin.analysis.results import Branch, Curve
from furl_twin.analysis.steady import OMEGA_SCALE, Steady, rest_furl, rotor_yaw_sign
from furl_twin.analysis import thresholds
from furl_twin.sim.twin import TurbineSpec

V_SCALE = 10.0  # m/s: the wind speed enters the arclength as V / V_SCALE


@dataclass(frozen=True)
class ContinuationOptions:
    ds0: float = 0.01
    ds_max: float = 0.04
    ds_min: float = 1e-6
    max_steps: int = 3000
    margin: float = 0.5  # m/s traced beyond the grid at both ends
    newton_iters: int = 8
    min_cos: float = 0.985  # largest turn of the tangent per step (≈ 10°)
    ds_corner: float = 2e-4  # below this step a refused step is taken for a corner of the curve
    corner_step: float = 2e-3  # rad: step across a corner, along the furl (or yaw) angle


@dataclass
class Trace:
    """One traced curve of one case: points y = (u..., V), stability per point, why it ended."""

    wind: np.ndarray
    u: np.ndarray  # (k, m)
    stable: np.ndarray
    ended: str = ""


@dataclass
class Segment:
    """A piece of a traced curve monotone in V with one stability: arrays sorted by increasing V."""

    wind: np.ndarray
    u: np.ndarray
    stable: bool

    def covers(self, v: float, tol: float = 1e-9) -> bool:
        return self.wind[0] - tol <= v <= self.wind[-1] + tol

    def at(self, v: float) -> np.ndarray:
        return np.array([np.interp(v, self.wind, self.u[:, k]) for k in range(self.u.shape[1])])


def _tangent(ju: np.ndarray, jv: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    """Unit null vectors (n, m+1) of [ju | jv·V_SCALE], oriented along prev (or increasing V)."""
    n, m, _ = ju.shape
    a = np.zeros((n, m + 1, m + 1))
    a[:, :m, :m] = ju
    a[:, :m, m] = jv * V_SCALE
    if prev is None:
        a[:, m, m] = 1.0
    else:
        a[:, m, :] = prev
    b = np.zeros((n, m + 1, 1))
    b[:, m, 0] = 1.0
    t = np.empty((n, m + 1))
    for j in range(n):
        try:
            t[j] = np.linalg.solve(a[j], b[j])[:, 0]
        except np.linalg.LinAlgError:
            t[j] = np.linalg.svd(a[j, :m])[2][-1]
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    ref = prev if prev is not None else np.eye(m + 1)[m][None, :].repeat(n, 0)
    t *= np.where(np.sum(t * ref, axis=1) < 0.0, -1.0, 1.0)[:, None]
    return t


def trace(st: Steady, u0: np.ndarray, v0: np.ndarray, direction: np.ndarray, v_lo: float, v_hi: float,
          psi_lo: np.ndarray, psi_hi: np.ndarray, opts: ContinuationOptions = ContinuationOptions(),
          stop: StopFlag = NEVER, tick=None) -> list[Trace]:
    """Follow the equilibrium curve of every case from (u0, v0), first towards V·direction > 0."""
    n, m = st.n, st.m
    y = np.concatenate([u0, (v0 / V_SCALE)[:, None]], axis=1)
    r, ju, jv = st.jacobian(u0, v0)
    t = _tangent(ju, jv, None) * np.asarray(direction, dtype=float)[:, None]
    ds = np.full(n, opts.ds0)
    active = np.ones(n, dtype=bool)
    pts: list[list[np.ndarray]] = [[y[j].copy()] for j in range(n)]
    stab: list[list[bool]] = [[bool(s)] for s in st.stable(u0, v0)]
    ended = [""] * n
    steps = np.zeros(n, dtype=int)
    while active.any():
        if stop.is_set:
            for j in np.nonzero(active)[0]:
                ended[j] = "interrupted"
            break
        pred = y + ds[:, None] * t
        z = pred.copy()
        conv = np.zeros(n, dtype=bool)
        iters = np.zeros(n, dtype=int)
        for it in range(opts.newton_iters):
            u, v = z[:, :m], z[:, m] * V_SCALE
            r, ju, jv = st.jacobian(u, v)
            a = np.zeros((n, m + 1, m + 1))
            a[:, :m, :m] = ju
            a[:, :m, m] = jv * V_SCALE
            a[:, m, :] = t
            b = np.concatenate([r, np.sum(t * (z - pred), axis=1, keepdims=True)], axis=1)
            dz = np.zeros_like(z)
            for j in np.nonzero(active & ~conv)[0]:
                try:
                    dz[j] = -np.linalg.solve(a[j], b[j])
                except np.linalg.LinAlgError:
                    dz[j] = np.nan
            z = z + dz
            iters += (active & ~conv)
            conv |= active & (np.abs(dz).max(axis=1) < 1e-10)
            if np.all(conv[active]):
                break
        u, v = z[:, :m], z[:, m] * V_SCALE
        r, ju, jv = st.jacobian(u, v)
        t_new = _tangent(ju, jv, t)
        good = active & conv & np.all(np.isfinite(z), axis=1)
        good &= np.linalg.norm(z - y, axis=1) < 2.0 * ds
        good &= np.abs(r).max(axis=1) < 1e-6
        # a sharp turn is refused (it may be a jump to another branch) unless the step is already
        # tiny: then it is a corner of the curve, where a stop engages
        good &= (np.sum(t_new * t, axis=1) > opts.min_cos) | (ds < opts.ds_corner)
        corner = active & ~good & (ds < opts.ds_corner)
        if corner.any():
            back = np.array([(pts[j][-2] - y[j]) if len(pts[j]) > 1 else -t[j] for j in range(n)])
            back /= np.maximum(np.linalg.norm(back, axis=1, keepdims=True), 1e-300)
            zc, tc, okc = _corner_step(st, y, back, corner, opts)
            use = corner & okc
            z[use], t_new[use] = zc[use], tc[use]
            good |= use
            u, v = z[:, :m], z[:, m] * V_SCALE
        stable_now = st.stable(u, v)
        for j in np.nonzero(active)[0]:
            if good[j]:
                y[j], t[j] = z[j], t_new[j]
                pts[j].append(z[j].copy())
                stab[j].append(bool(stable_now[j]))
                steps[j] += 1
                grow = 1.5 if iters[j] <= 2 else (1.15 if iters[j] <= 4 else 0.8)
                ds[j] = min(opts.ds_max, max(ds[j], opts.ds_corner) * grow) if corner[j] else \
                    min(opts.ds_max, ds[j] * grow)
                vj, th, ps = y[j, m] * V_SCALE, y[j, 0], y[j, 1]
                if vj < v_lo or vj > v_hi:
                    active[j], ended[j] = False, "left the wind range"
                elif abs(th) > math.pi or ps < psi_lo[j] - 0.5 or ps > psi_hi[j] + 0.5:
                    active[j], ended[j] = False, "left the angle range"
                elif steps[j] >= opts.max_steps:
                    active[j], ended[j] = False, "step limit"
            else:
                ds[j] *= 0.5
                if ds[j] < opts.ds_min:
                    active[j], ended[j] = False, "no convergence"
        if tick is not None:
            tick()
    out = []
    for j in range(n):
        p = np.array(pts[j])
        out.append(Trace(wind=p[:, m] * V_SCALE, u=p[:, :m], stable=np.array(stab[j]), ended=ended[j]))
    return out


def _corner_step(st: Steady, y: np.ndarray, back: np.ndarray, mask: np.ndarray, opts: ContinuationOptions):
    """Cross a corner of the curve (a stop engaging or releasing) by stepping one angle instead of arclength.

    Where the tail leaves a stop the curve can turn back on itself in a corner (a fold with no
    smooth turn), which the arclength corrector cannot pass. An angle still moves on
    monotonically there: fix the furl (or the yaw) one small step further, either way, solve for
    the rest, and keep the nearest solution that does not lead back along the way the curve came
    (`back`: unit vectors pointing to where it came from). Returns (points, tangents, ok).
    """
    n, m = st.n, st.m
    z_out = y.copy()
    t_out = np.zeros_like(y)
    best = np.full(n, np.inf)
    for k in (1, 0):
        for sign in (1.0, -1.0):
            h = sign * opts.corner_step
            z = y.copy()
            z[:, k] += h
            free = [c for c in range(m + 1) if c != k]
            conv = np.zeros(n, dtype=bool)
            for _ in range(opts.newton_iters + 4):
                u, v = z[:, :m], z[:, m] * V_SCALE
                r, ju, jv = st.jacobian(u, v)
                full = np.concatenate([ju, (jv * V_SCALE)[:, :, None]], axis=2)
                a = full[:, :, free]
                dz = np.zeros_like(z)
                for j in np.nonzero(mask & ~conv)[0]:
                    try:
                        dz[j, free] = -np.linalg.solve(a[j], r[j])
                    except np.linalg.LinAlgError:
                        dz[j] = np.nan
                big = np.abs(dz).max(axis=1)
                dz *= np.minimum(1.0, 0.05 / np.maximum(big, 1e-300))[:, None]
                z = z + dz
                conv |= mask & (big < 1e-10)
            u, v = z[:, :m], z[:, m] * V_SCALE
            r, ju, jv = st.jacobian(u, v)
            d = z - y
            dist = np.linalg.norm(d, axis=1)
            cos_back = np.sum(d * back, axis=1) / np.maximum(dist, 1e-300)
            good = mask & conv & np.all(np.isfinite(z), axis=1) & (np.abs(r).max(axis=1) < 1e-6)
            good &= (dist < 0.1) & (cos_back < 0.9) & (dist < best)
            if good.any():
                tn = _tangent(ju, jv, None)
                tn *= np.where(np.sum(tn * d, axis=1) < 0.0, -1.0, 1.0)[:, None]
                z_out[good], t_out[good], best[good] = z[good], tn[good], dist[good]
    return z_out, t_out, np.isfinite(best)


def segments(tr: Trace) -> tuple[list[Segment], list[dict]]:
    """Split a trace into V-monotone, single-stability segments, and list its folds."""
    w = tr.wind
    segs: list[Segment] = []
    folds: list[dict] = []
    if w.size < 2:
        return segs, folds
    dv = np.diff(w)
    start = 0
    for i in range(1, w.size):
        end_here = i == w.size - 1
        turn = i < w.size - 1 and dv[i] * dv[i - 1] < 0.0
        change = i < w.size - 1 and tr.stable[i + 1] != tr.stable[i]
        if turn:
            folds.append(_fold(tr, i))
        if turn or change or end_here:
            idx = np.arange(start, i + 1)
            if idx.size >= 2:
                seg_w = w[idx]
                order = np.argsort(seg_w, kind="stable")
                st = bool(np.mean(tr.stable[idx[1:-1]] if idx.size > 2 else tr.stable[idx]) >= 0.5)
                segs.append(Segment(seg_w[order], tr.u[idx][order], st))
            start = i
    return segs, folds


def _fold(tr: Trace, i: int) -> dict:
    """The fold near interior point i: vertex of the parabola V(s) through points i-1, i, i+1."""
    y = np.column_stack([tr.u[:, :2], tr.wind / V_SCALE])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(y[i - 1:i + 2], axis=0), axis=1))])
    v = tr.wind[i - 1:i + 2]
    c = np.polyfit(s, v, 2)
    if c[0] != 0.0:
        sv = float(np.clip(-c[1] / (2 * c[0]), s[0], s[2]))
        vf = float(np.polyval(c, sv))
    else:
        sv, vf = s[1], float(v[1])
    uf = np.array([np.interp(sv, s, tr.u[i - 1:i + 2, k]) for k in range(2)])
    kind = "max" if tr.wind[i] >= tr.wind[i - 1] else "min"
    return {"wind": vf, "yaw_deg": math.degrees(uf[0]), "furl_deg": math.degrees(uf[1]), "kind": kind}


@dataclass
class Path:
    """Quasi-static path: states at the grid points it visits (NaN elsewhere) and the polyline between."""

    grid_u: np.ndarray  # (len(grid), m), NaN where the path has no state
    poly_wind: np.ndarray
    poly_yaw: np.ndarray
    poly_furl: np.ndarray
    jumps: list[tuple[float, float, float]] = field(default_factory=list)  # (wind, furl before, furl after)
    complete: bool = True


def quasi_static_path(segs: list[Segment], grid: np.ndarray, up: bool, start: np.ndarray,
                      v_start: float | None = None, land: bool = False) -> Path:
    """Follow the stable segments along the grid (increasing wind if up), jumping where they end.

    The path starts at the first grid speed (or at v_start, then the grid speeds beyond it) on the
    stable segment nearest to `start`; with land=True it lands as after a jump (on the nearest
    stable segment with more furl going up, less going down).
    """
    stable = [s for s in segs if s.stable]
    order = np.arange(grid.size) if up else np.arange(grid.size)[::-1]
    if v_start is not None:
        order = order[grid[order] > v_start + 1e-12] if up else order[grid[order] < v_start - 1e-12]
        stations = [(None, float(v_start))] + [(int(k), float(grid[k])) for k in order]
    else:
        stations = [(int(k), float(grid[k])) for k in order]
    m = start.size
    res = np.full((grid.size, m), np.nan)
    pw: list[float] = []
    py: list[float] = []
    pf: list[float] = []
    jumps: list[tuple[float, float, float]] = []
    if not stations:
        return Path(res, np.zeros(0), np.zeros(0), np.zeros(0), [], True)
    v0 = stations[0][1]
    if land:
        cand = [s for s in stable if s.covers(v0, 1e-6)]
        cur = _nearest([s for s in cand if (s.at(v0)[1] > start[1]) == up], v0, start) or _nearest(cand, v0, start)
    else:
        cur = _nearest(stable, v0, start)
    cur = cur or _nearest(segs, v0, start)
    if cur is None:
        return Path(res, np.zeros(0), np.zeros(0), np.zeros(0), [], False)
    first = cur.at(v0)
    if land and abs(first[1] - start[1]) > 1e-4:
        jumps.append((v0, float(start[1]), float(first[1])))
    if stations[0][0] is not None:
        res[stations[0][0]] = first
    pw.append(v0)
    py.append(first[0])
    pf.append(first[1])
    v_now = v0
    complete = True
    for k, target in stations[1:]:
        for _ in range(100):
            end = cur.wind[-1] if up else cur.wind[0]
            reach = end >= target - 1e-12 if up else end <= target + 1e-12
            wi, yi, fi = _between(cur, v_now, target if reach else end, up)
            pw.extend(wi)
            py.extend(yi)
            pf.extend(fi)
            if reach:
                v_now = target
                break
            before = cur.at(end)
            pw.append(end)
            py.append(before[0])
            pf.append(before[1])
            nxt = _next_segment(segs, stable, cur, end, before, up)
            if nxt is None:
                complete = False
                break
            after = nxt.at(end)
            if abs(after[1] - before[1]) > 1e-4:
                jumps.append((float(end), float(before[1]), float(after[1])))
                pw.append(end)
                py.append(after[0])
                pf.append(after[1])
            cur, v_now = nxt, end
        else:
            complete = False
        if not complete:
            break
        res[k] = cur.at(target)
        pw.append(target)
        py.append(res[k][0])
        pf.append(res[k][1])
    return Path(res, np.array(pw), np.array(py), np.array(pf), jumps, complete)


def stuck_then_sliding(static: Path, sliding_segs: list[Segment], grid: np.ndarray, stop_angle: float,
                       up: bool) -> tuple[Path, np.ndarray]:
    """The path of a tail that starts pressed on a stop: static band until it leaves the stop, then sliding.

    A tail resting on a stop is stuck: it holds until the moment needed exceeds the static band,
    so the static-band path applies until the tail leaves the stop (furl passing the stop angle:
    the lower stop going up, the upper one going down) or first jumps, whichever comes first; from
    there the tail slides and the sliding-band path takes over, landing as after a jump. Returns
    the merged path and, per grid point, which path it came from (0 static, 1 sliding).
    """
    w, y, f = static.poly_wind, static.poly_yaw, static.poly_furl
    which = np.zeros(grid.size, dtype=int)
    cut = None
    off = np.nonzero(f > stop_angle + 1e-6 if up else f < stop_angle - 1e-6)[0]
    if off.size and off[0] > 0:
        i = int(off[0])
        frac = (stop_angle - f[i - 1]) / (f[i] - f[i - 1]) if f[i] != f[i - 1] else 1.0
        cut = (i, float(w[i - 1] + frac * (w[i] - w[i - 1])), float(y[i - 1] + frac * (y[i] - y[i - 1])), stop_angle)
    if static.jumps and (cut is None or (static.jumps[0][0] <= cut[1]) == up):
        vj = static.jumps[0][0]
        i = int(np.nonzero(w >= vj - 1e-12 if up else w <= vj + 1e-12)[0][0])
        cut = (i + 1, vj, float(y[i]), float(f[i]))
    if cut is None:
        return static, which
    i, v_sw, y_sw, f_sw = cut
    start = np.zeros(static.grid_u.shape[1])
    start[0], start[1] = y_sw, f_sw
    slide = quasi_static_path(sliding_segs, grid, up, start, v_start=v_sw, land=True)
    after = grid > v_sw + 1e-12 if up else grid < v_sw - 1e-12
    which[after] = 1
    grid_u = np.where(after[:, None], slide.grid_u, static.grid_u)
    poly = (np.concatenate([w[:i], [v_sw], slide.poly_wind]), np.concatenate([y[:i], [y_sw], slide.poly_yaw]),
            np.concatenate([f[:i], [f_sw], slide.poly_furl]))
    jumps = [j for j in static.jumps if (j[0] < v_sw - 1e-12 if up else j[0] > v_sw + 1e-12)] + slide.jumps
    return Path(grid_u, *poly, jumps=jumps, complete=slide.complete), which


def _between(seg: Segment, a: float, b: float, up: bool) -> tuple[list[float], list[float], list[float]]:
    """Traced points of seg strictly between winds a and b, in the order of travel."""
    lo, hi = min(a, b), max(a, b)
    inner = (seg.wind > lo) & (seg.wind < hi)
    w, y, f = seg.wind[inner], seg.u[inner][:, 0], seg.u[inner][:, 1]
    if not up:
        w, y, f = w[::-1], y[::-1], f[::-1]
    return w.tolist(), y.tolist(), f.tolist()


def _extends(seg: Segment, v: float, up: bool) -> bool:
    return (seg.wind[-1] > v + 1e-9) if up else (seg.wind[0] < v - 1e-9)


def _next_segment(segs: list[Segment], stable: list[Segment], cur: Segment, v: float, u: np.ndarray,
                  up: bool) -> Segment | None:
    """Where the path goes at the end v of segment cur.

    The same curve going on stable (a split without a fold), else the nearest stable segment in the
    direction of motion (more furl up, less down), else any stable one, else the curve going on
    unstable (past a loss of stability with nothing stable to land on).
    """
    cand = [s for s in segs if s is not cur and s.covers(v, 1e-9) and _extends(s, v, up)]
    same = [s for s in cand if np.abs(s.at(v)[:2] - u[:2]).max() < 1e-4]
    for s in same:
        if s.stable:
            return s
    st = [s for s in cand if s.stable]
    ahead = [s for s in st if (s.at(v)[1] > u[1]) == up]
    return _nearest(ahead, v, u) or _nearest(st, v, u) or (same[0] if same else None)


def _nearest(segs: list[Segment], v: float, u: np.ndarray) -> Segment | None:
    best, dist = None, math.inf
    for s in segs:
        if s.covers(v, 1e-6):
            d = float(np.linalg.norm(s.at(v)[:2] - u[:2]))
            if d < dist:
                best, dist = s, d
    return best


def _start_u(st: Steady, values: list[dict], wind: np.ndarray, furl: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    u = np.zeros((st.n, st.m))
    u[:, 0] = yaw
    u[:, 1] = furl
    if st.m == 3:
        u[:, 2] = [aligned_state(v, w)["rotor_speed"] / OMEGA_SCALE for v, w in zip(values, wind)]
    return u


def _curves_for_system(spec: TurbineSpec, overrides: list[dict], slide: np.ndarray | None, dt: float,
                       grid: np.ndarray, opts: ContinuationOptions, stop: StopFlag, tick,
                       yaw_sign: np.ndarray, rest: np.ndarray) -> tuple[Steady, list[list[Segment]], list[list[dict]]]:
    """Trace the equilibrium curves of one friction system from the bottom and, where needed, the top."""
    n = len(overrides)
    st = Steady(spec, overrides, slide, dt=dt)
    v_lo = max(0.0, grid[0] - opts.margin)
    v_hi = grid[-1] + opts.margin
    psi_lo = np.array([math.radians(v["furl_lower_deg"]) for v in st.values])
    psi_hi = np.array([math.radians(v["furl_upper_deg"]) for v in st.values])
    w0 = np.full(n, grid[0])
    u0 = _start_u(st, st.values, w0, rest, np.zeros(n))
    u0, ok0 = st.solve(u0, w0)
    segs: list[list[Segment]] = [[] for _ in range(n)]
    folds: list[list[dict]] = [[] for _ in range(n)]
    bottom = trace(st, u0, w0, np.ones(n), v_lo, v_hi, psi_lo, psi_hi, opts, stop, tick)
    need_top = []
    for j, tr in enumerate(bottom):
        if ok0[j]:
            s, f = segments(tr)
            segs[j] += s
            folds[j] += f
        reached_top = ok0[j] and tr.wind[-1] >= v_hi
        if not reached_top:
            need_top.append(j)
    if need_top and not stop.is_set:
        sub = [overrides[j] for j in need_top]
        st2 = Steady(spec, sub, None if slide is None else slide[need_top], dt=dt)
        wt = np.full(len(need_top), grid[-1])
        ut = _start_u(st2, st2.values, wt, psi_hi[need_top], yaw_sign[need_top] * psi_hi[need_top])
        ut, okt = st2.solve(ut, wt)
        top = trace(st2, ut, wt, -np.ones(len(need_top)), v_lo, v_hi, psi_lo[need_top], psi_hi[need_top], opts,
                    stop, tick)
        for k, j in enumerate(need_top):
            if okt[k]:
                s, f = segments(top[k])
                segs[j] += s
                folds[j] += f
    return st, segs, folds


def run_continuation(cases: Sequence[Case], grid: np.ndarray, threshold_deg: float, dt: float,
                     opts: ContinuationOptions = ContinuationOptions(), progress: ProgressFn = no_progress,
                     stop: StopFlag = NEVER) -> list[Curve]:
    """Up and down quasi-static paths, folds, unstable branches and thresholds of every case."""
    curves: list[Curve | None] = [None] * len(cases)
    thr = math.radians(threshold_deg)
    count = [0]
    budget = 3 * len(cases) * 300

    def tick():
        count[0] += 1
        progress(min(count[0], budget - 1), budget)

    for spec, idx in group_by_spec(cases):
        if stop.is_set:
            break
        ov = [cases[i].overrides for i in idx]
        n = len(ov)
        ovdt = [{**o, "dt": dt} for o in ov]
        rest = rest_furl(spec, ovdt)
        ysign = rotor_yaw_sign(spec, ovdt)
        values = [{**spec.values, **o} for o in ov]
        dry = any(v["furl_coulomb"] > 0.0 or v["yaw_coulomb"] > 0.0 for v in values)
        sticky = dry and any(v["static_ratio"] > 1.0 for v in values)
        psi_lo = np.array([math.radians(v["furl_lower_deg"]) for v in values])
        psi_hi = np.array([math.radians(v["furl_upper_deg"]) for v in values])
        s_up = np.column_stack([ysign, np.ones(n)])
        sys_up = _curves_for_system(spec, ov, s_up if dry else None, dt, grid, opts, stop, tick, ysign, rest)
        sys_dn = _curves_for_system(spec, ov, -s_up, dt, grid, opts, stop, tick, ysign, rest) if dry else sys_up
        if sticky:
            ov_static = [{**o, "furl_coulomb": v["furl_coulomb"] * v["static_ratio"],
                          "yaw_coulomb": v["yaw_coulomb"] * v["static_ratio"]} for o, v in zip(ov, values)]
            st_up = _curves_for_system(spec, ov_static, s_up, dt, grid, opts, stop, tick, ysign, rest)
            st_dn = _curves_for_system(spec, ov_static, -s_up, dt, grid, opts, stop, tick, ysign, rest)
        paths_up, paths_dn, which_up, which_dn = [], [], [], []
        for j in range(n):
            start = np.zeros(sys_up[0].m)
            start[1] = rest[j]
            if sticky and rest[j] < psi_lo[j]:
                pu, wu = stuck_then_sliding(quasi_static_path(st_up[1][j], grid, True, start), sys_up[1][j], grid,
                                            psi_lo[j], True)
            else:
                pu, wu = quasi_static_path(sys_up[1][j], grid, True, start), np.ones(grid.size, dtype=int)
            last = pu.grid_u[-1] if np.all(np.isfinite(pu.grid_u[-1])) else start
            if sticky and last[1] > psi_hi[j]:
                pd, wd = stuck_then_sliding(quasi_static_path(st_dn[1][j], grid, False, last), sys_dn[1][j], grid,
                                            psi_hi[j], False)
            else:
                pd, wd = quasi_static_path(sys_dn[1][j], grid, False, last), np.ones(grid.size, dtype=int)
            paths_up.append(pu)
            paths_dn.append(pd)
            which_up.append(wu)
            which_dn.append(wd)
        up_branches = _refine([st_up[0], sys_up[0]] if sticky else [sys_up[0]] * 2, [p.grid_u for p in paths_up],
                              which_up, grid)
        dn_branches = _refine([st_dn[0], sys_dn[0]] if sticky else [sys_dn[0]] * 2, [p.grid_u for p in paths_dn],
                              which_dn, grid, descending=True)
        for j, i in enumerate(idx):
            c = cases[i]
            segs_all = sys_up[1][j] + (sys_dn[1][j] if dry else [])
            unstable = [np.column_stack([s.wind, s.u[:, 0], s.u[:, 1]]) for s in segs_all if not s.stable]
            folds = [{**f, "direction": "up"} for f in sys_up[2][j]]
            if dry:
                folds += [{**f, "direction": "down"} for f in sys_dn[2][j]]
            if sticky:
                folds += [{**f, "direction": "up, static band"} for f in st_up[2][j]]
                folds += [{**f, "direction": "down, static band"} for f in st_dn[2][j]]
            curve = Curve(param=c.param, value=c.value, method="continuation", threshold=thr, rest_furl=float(rest[j]),
                          up=up_branches[j], down=dn_branches[j],
                          complete=paths_up[j].complete and paths_dn[j].complete and not stop.is_set,
                          folds=_dedupe(folds),
                          unstable=np.concatenate(unstable) if unstable else np.zeros((0, 3)))
            thresholds.analyse_path(curve, paths_up[j], paths_dn[j])
            curves[i] = curve
    progress(budget, budget)
    return [c for c in curves if c is not None]


def _dedupe(folds: list[dict]) -> list[dict]:
    """Folds sorted by wind speed, each once (the bottom and top traces can both pass one)."""
    out: list[dict] = []
    for f in sorted(folds, key=lambda f: f["wind"]):
        if not any(g["direction"] == f["direction"] and g["kind"] == f["kind"] and abs(g["wind"] - f["wind"]) < 1e-3
                   and abs(g["furl_deg"] - f["furl_deg"]) < 0.1 for g in out):
            out.append({k: (round(v, 6) if isinstance(v, float) else v) for k, v in f.items()})
    return out


def _refine(systems: list[Steady], guesses: list[np.ndarray], which: list[np.ndarray], grid: np.ndarray,
            descending: bool = False) -> list[Branch]:
    """Newton at each grid wind from the path's states, on the system each point belongs to.

    Keeps the path's interpolated state where Newton does not converge close to it.
    """
    n, m = systems[0].n, systems[0].m
    k_all = range(grid.size - 1, -1, -1) if descending else range(grid.size)
    rows: list[list[tuple]] = [[] for _ in range(n)]
    for k in k_all:
        g = np.array([gu[k] for gu in guesses])
        fin = np.all(np.isfinite(g), axis=1)
        if not fin.any():
            continue
        g0 = np.where(fin[:, None], g, 0.0)
        w = np.full(n, grid[k])
        sel = np.array([wh[k] for wh in which])
        u_out = g0.copy()
        power = np.zeros(n)
        thrust = np.zeros(n)
        stable = np.zeros(n, dtype=bool)
        for s_idx in np.unique(sel):
            st = systems[min(int(s_idx), len(systems) - 1)]
            u, ok = st.solve(g0, w, iters=12)
            close = ok & (np.abs(u[:, :2] - g0[:, :2]).max(axis=1) < 0.05)
            u = np.where(close[:, None], u, g0)
            loads = st.loads(u, w)
            stab = st.stable(u, w)
            mine = sel == s_idx
            u_out[mine], power[mine], thrust[mine], stable[mine] = u[mine], loads["power"][mine], \
                loads["thrust"][mine], stab[mine]
        for j in range(n):
            if fin[j]:
                rows[j].append((grid[k], u_out[j, 0], u_out[j, 1], power[j], thrust[j], float(stable[j]), 0.0, 0.0, 0.0))
    return [Branch.from_rows(r) for r in rows]
