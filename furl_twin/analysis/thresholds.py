"""v_enter, v_exit, hysteresis and the character of the transition, from steady-state branches.

Definitions (issue 3): with `rest` the furl of the zero-wind equilibrium and `threshold` an angle,
- v_enter: the lowest wind speed on the increasing branch where furl − rest > threshold;
- v_exit: the lowest wind speed on the decreasing branch still above it (going down from the top,
  the last one before the furl first drops below);
- hysteresis = v_enter − v_exit.
On a grid of wind speeds (transient sweeps) these are grid values; along a continuation path they
are exact: the fold where the path jumps across the threshold, or where a branch crosses it.

Transition character: "jump" when the up path has a discontinuity of at least JUMP_DEG of furl
(on a grid: one step raising the furl by at least max(JUMP_DEG, JUMP_SLOPE × step), so a steep but
continuous rise on a coarse grid is not taken for a jump), else "gradual"; ", trapped" when the
down path is still furled at the lowest wind speed; "none" when the up path never passes the
threshold; "incomplete" when the study was stopped before the curve was finished (thresholds
found on its finished part are kept).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from furl_twin.analysis.results import Curve

JUMP_DEG = 10.0  # deg of furl in one discontinuity
JUMP_SLOPE = 20.0  # deg of furl per m/s: steeper than this on a grid step counts as a jump


def _enter_index(excess: np.ndarray) -> int | None:
    hit = np.nonzero(excess > 0.0)[0]
    return int(hit[0]) if hit.size else None


def analyse_grid(curve: Curve) -> Curve:
    """Fill v_enter, v_exit, transition, trapped and jump_deg of a curve from its grid branches."""
    up, dn, thr, rest = curve.up, curve.down, curve.threshold, curve.rest_furl
    curve.v_enter = curve.v_exit = None
    curve.trapped = False
    if len(up):
        i = _enter_index(up.furl - rest - thr)
        curve.v_enter = float(up.wind[i]) if i is not None else None
        steps = np.diff(up.furl)
        curve.jump_deg = float(math.degrees(steps.max())) if steps.size else 0.0
    if len(dn):
        above = dn.furl - rest - thr > 0.0
        if above[0]:
            below = np.nonzero(~above)[0]
            if below.size:
                curve.v_exit = float(dn.wind[below[0] - 1])
            elif dn.wind[-1] <= dn.wind[0]:
                curve.trapped = bool(curve.complete)
    grid_step = float(np.median(np.abs(np.diff(up.wind)))) if len(up) > 1 else 0.25
    jump_limit = max(JUMP_DEG, JUMP_SLOPE * grid_step)
    curve.transition = _character(curve.v_enter is not None, curve.jump_deg >= jump_limit, curve.trapped,
                                  curve.complete)
    return curve


def analyse_path(curve: Curve, up_path, down_path) -> Curve:
    """Fill the thresholds of a continuation curve from its quasi-static paths (exact crossings)."""
    thr, rest = curve.threshold, curve.rest_furl
    curve.v_enter = _crossing(up_path.poly_wind, up_path.poly_furl - rest - thr, rising=True)
    jumps = [after - before for _, before, after in up_path.jumps]
    curve.jump_deg = float(math.degrees(max(jumps))) if jumps else 0.0
    curve.v_exit = None
    curve.trapped = False
    w, e = down_path.poly_wind, down_path.poly_furl - rest - thr
    if w.size and e[0] > 0.0:
        below = np.nonzero(e <= 0.0)[0]
        if below.size:
            curve.v_exit = _crossing(w, e, rising=False)
        else:
            curve.trapped = bool(down_path.complete)
    curve.transition = _character(curve.v_enter is not None, curve.jump_deg >= JUMP_DEG, curve.trapped,
                                  curve.complete)
    return curve


def _crossing(w: np.ndarray, e: np.ndarray, rising: bool) -> float | None:
    """First wind speed along a polyline where e turns > 0 (rising) or <= 0 (falling), interpolated."""
    if w.size == 0:
        return None
    cond = e > 0.0 if rising else e <= 0.0
    hit = np.nonzero(cond)[0]
    if not hit.size:
        return None
    i = int(hit[0])
    if i == 0:
        return float(w[0])
    w0, w1, e0, e1 = w[i - 1], w[i], e[i - 1], e[i]
    if w0 == w1 or e1 == e0:
        return float(w1)
    return float(w0 + (w1 - w0) * (0.0 - e0) / (e1 - e0))


def _character(furls: bool, jump: bool, trapped: bool, complete: bool = True) -> str:
    if not complete:
        return "incomplete"
    if not furls:
        return "none"
    return ("jump" if jump else "gradual") + (", trapped" if trapped else "")


def slope(x: Sequence[float], y: Sequence[float | None]) -> float | None:
    """Least-squares slope dy/dx over the points where y is defined (None with fewer than 2)."""
    pts = [(a, b) for a, b in zip(x, y) if b is not None and math.isfinite(b)]
    if len(pts) < 2 or len({a for a, _ in pts}) < 2:
        return None
    a = np.array(pts, dtype=float)
    return float(np.polyfit(a[:, 0], a[:, 1], 1)[0])
