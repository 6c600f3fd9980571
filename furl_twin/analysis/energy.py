"""What furling costs: power curves with furling, up and down, and annual energy with the hysteresis counted.

Power: the rotor power of each steady state of a sweep (the BEM rotor at the turbine's yaw
misalignment, from the physics core), on the increasing and on the decreasing branch. The
reference is an ideal turbine that never furls below cut-out: the same rotor held aligned with
the wind (yaw error 0) at every wind speed of the grid up to cut-out.

Annual energy for a Weibull site (shape k, k = 2 is Rayleigh; scale from the mean speed): below
v_exit the turbine is unfurled, above v_enter furled; in the hysteresis band between them it is
on the decreasing (furled) branch with probability h(v), the probability that the wind last left
the band through its top. For a wind speed that is a monotone transform of a stationary
Ornstein-Uhlenbeck process (a Gaussian-copula wind model: Weibull marginal, any correlation
time) the time-reversal argument gives h(v) = (S(z(v)) − S(z_a)) / (S(z_b) − S(z_a)) with
z = Φ⁻¹(F_Weibull(v)), a = v_exit, b = v_enter and the OU scale function
S(z) = ∫ exp(u²/2) du = √(π/2) erfi(z/√2): it does not depend on the correlation time.
A curve trapped in furl (no return within the grid) is counted furled below v_enter.
The wind speeds below the grid count as no power (the grid's lowest speed acts as cut-in).

In turbulence (`turbulent_energy`, `energy --turbulence TI --seeds K`): at each wind bin the
twin's mean power over K realisations of IEC Kaimal turbulence (analysis.dynamic.binned_study);
each seed's power curve gives its own annual energy (Weibull-weighted, as above without the
branch split: the runs carry their own furling history), and the bins and the energies are
reported with their spread over the seeds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import special, stats

from furl_twin.analysis.cases import AnalysisError, Case, group_by_spec
from furl_twin.analysis.results import Curve
from furl_twin.analysis.steady import Steady

HOURS_PER_YEAR = 8760.0


@dataclass
class PowerCurve:
    """Rotor power (W) on the up and down branches of one curve, and of the never-furling rotor."""

    label: str
    param: str | None
    value: float | None
    wind_up: np.ndarray
    power_up: np.ndarray
    wind_down: np.ndarray
    power_down: np.ndarray
    power_ideal: np.ndarray  # on wind_up
    v_enter: float | None
    v_exit: float | None
    trapped: bool


def ideal_power(cases: Sequence[Case], grid: np.ndarray, dt: float | None = None) -> np.ndarray:
    """(len(cases), len(grid)) rotor power of each case's rotor held aligned, tail at rest, at the grid speeds."""
    out = np.zeros((len(cases), grid.size))
    for spec, idx in group_by_spec(cases):
        ov = [{**cases[i].overrides, **({"dt": dt} if dt else {})} for i in idx for _ in grid]
        st = Steady(spec, ov)
        u = np.zeros((st.n, st.m))
        u[:, 1] = [math.radians(v["furl0_deg"]) for v in st.values]
        w = np.tile(grid, len(idx))
        if st.m == 3:
            u[:, 2] = np.array([v["tsr"] / v["R"] for v in st.values]) * w / 10.0
            u, _ = st.solve(u, w)
        p = st.loads(u, w)["power"].reshape(len(idx), grid.size)
        out[idx] = np.maximum(p, 0.0)
    return out


def power_curves(curves: Sequence[Curve], cases: Sequence[Case], grid: np.ndarray, dt: float | None = None
                 ) -> list[PowerCurve]:
    ideal = ideal_power(cases, grid, dt)
    out = []
    for c, pi in zip(curves, ideal):
        lab = "design point" if c.param is None else f"{c.param} = {c.value:g}"
        down_order = np.argsort(c.down.wind)
        out.append(PowerCurve(lab, c.param, c.value, c.up.wind, np.maximum(c.up.power, 0.0),
                              c.down.wind[down_order], np.maximum(c.down.power[down_order], 0.0),
                              np.interp(c.up.wind, grid, pi), c.v_enter, c.v_exit, c.trapped))
    return out


def weibull_scale(mean: float, k: float) -> float:
    return mean / math.gamma(1.0 + 1.0 / k)


def weibull_pdf(v: np.ndarray, mean: float, k: float) -> np.ndarray:
    c = weibull_scale(mean, k)
    v = np.asarray(v, dtype=float)
    return np.where(v > 0.0, (k / c) * (np.maximum(v, 1e-300) / c) ** (k - 1.0) * np.exp(-(v / c) ** k), 0.0)


def _z(v: np.ndarray, mean: float, k: float) -> np.ndarray:
    c = weibull_scale(mean, k)
    f = 1.0 - np.exp(-(np.maximum(np.asarray(v, dtype=float), 0.0) / c) ** k)
    return stats.norm.ppf(np.clip(f, 1e-15, 1.0 - 1e-15))


def _scale_fn(z: np.ndarray) -> np.ndarray:
    return math.sqrt(math.pi / 2.0) * special.erfi(np.asarray(z) / math.sqrt(2.0))


def furled_probability(v: np.ndarray, v_exit: float | None, v_enter: float | None, mean: float, k: float,
                       trapped: bool = False) -> np.ndarray:
    """Probability h(v) of being on the furled (decreasing) branch at wind speed v (see the module text)."""
    v = np.asarray(v, dtype=float)
    if v_enter is None:
        return np.zeros_like(v)
    if trapped or v_exit is None:
        return np.ones_like(v)
    h = np.where(v >= v_enter, 1.0, 0.0)
    if v_exit >= v_enter:
        return h
    band = (v > v_exit) & (v < v_enter)
    if band.any():
        za, zb = _z(np.array([v_exit, v_enter]), mean, k)
        sa, sb = _scale_fn(za), _scale_fn(zb)
        sv = _scale_fn(_z(v[band], mean, k))
        h[band] = np.clip((sv - sa) / (sb - sa), 0.0, 1.0) if sb > sa else 0.5
    return h


def aep(pc: PowerCurve, mean: float, k: float = 2.0, cut_out: float = 25.0) -> dict:
    """Annual energy (kWh) with furling and hysteresis, its bounds, and the never-furling ideal."""
    if not (mean > 0.0 and math.isfinite(mean)):
        raise AnalysisError(f"--mean: {mean!r} must be a positive wind speed in m/s")
    if not (0.5 <= k <= 10.0):
        raise AnalysisError(f"--k: Weibull shape {k:g} out of range [0.5, 10]")
    v = pc.wind_up
    keep = v <= cut_out + 1e-9
    v = v[keep]
    if v.size < 2:
        raise AnalysisError(f"--cut-out: {cut_out:g} m/s leaves fewer than 2 wind speeds of the grid")
    f = weibull_pdf(v, mean, k)
    p_up = pc.power_up[keep]
    p_dn = np.interp(v, pc.wind_down, pc.power_down)
    p_id = pc.power_ideal[keep]
    h = furled_probability(v, pc.v_exit, pc.v_enter, mean, k, pc.trapped)
    p_hyst = p_up * (1.0 - h) + p_dn * h
    e = lambda p: float(np.trapezoid(p * f, v) * HOURS_PER_YEAR / 1e3)  # noqa: E731
    ideal, up, down, hyst = e(p_id), e(p_up), e(p_dn), e(p_hyst)
    return {
        "mean_mps": mean,
        "k": k,
        "cut_out_mps": cut_out,
        "aep_ideal_kwh": ideal,
        "aep_up_kwh": up,
        "aep_down_kwh": down,
        "aep_kwh": hyst,
        "loss_vs_ideal_pct": 100.0 * (ideal - hyst) / ideal if ideal > 0 else 0.0,
        "hysteresis_cost_kwh": up - hyst,
    }


def turbulent_energy(spec, bins: np.ndarray, ti: float, seeds: int, duration: float, means: Sequence[float],
                     k: float = 2.0, cut_out: float = 25.0, *, seed: int = 1, threshold_deg: float = 10.0,
                     progress=None, stop=None) -> dict:
    """Power per wind bin over `seeds` turbulent runs and the annual energy of each seed's curve (module doc)."""
    from furl_twin.analysis.dynamic import binned_study, spread
    from furl_twin.analysis.progress import NEVER, quiet

    if bins.size < 2:
        raise AnalysisError("--wind: turbulence needs at least 2 wind bins")
    res = binned_study(spec, bins, ti, seeds, duration, seed=seed, threshold_deg=threshold_deg,
                       progress=progress or quiet, stop=stop or NEVER)
    done = res["bins"]
    v = np.array([b["wind_mps"] for b in done])
    power = np.array([[r["mean_power_w"] if r["mean_power_w"] is not None else 0.0 for r in b["per_seed"]]
                      for b in done])  # (bins, seeds)
    ideal = np.array([b["spread"]["mean_power_ideal_w"]["mean"] for b in done])
    keep = v <= cut_out + 1e-9
    rows = []
    for m in means:
        if not (m > 0.0 and math.isfinite(m)):
            raise AnalysisError(f"--mean: {m!r} must be a positive wind speed in m/s")
        f = weibull_pdf(v[keep], float(m), k)
        e = lambda p: float(np.trapezoid(p * f, v[keep]) * HOURS_PER_YEAR / 1e3)  # noqa: E731
        per_seed = [e(power[keep, j]) for j in range(power.shape[1])] if keep.sum() >= 2 else []
        rows.append({"mean_mps": float(m), "k": k, "cut_out_mps": cut_out, "aep_kwh": spread(per_seed),
                     "aep_ideal_kwh": e(ideal[keep]) if keep.sum() >= 2 else None, "per_seed_kwh": per_seed})
    return {"ti": ti, "seeds": seeds, "duration_s": duration,
            "bins": [{"wind_mps": b["wind_mps"], "power_w": b["spread"]["mean_power_w"],
                      "power_ideal_w": b["spread"]["mean_power_ideal_w"]["mean"],
                      "time_fraction_furled": b["spread"]["time_fraction_furled"],
                      "per_seed_power_w": [r["mean_power_w"] for r in b["per_seed"]]} for b in done],
            "aep": rows, "interrupted": res["interrupted"]}
