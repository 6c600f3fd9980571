"""PNG figures of the studies, in the manner of the paper's Figs. 4-14 (matplotlib, Agg backend)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path, dpi: int = 110, suptitle: str | None = None) -> Path:
    """Title, lay out, write and close a figure; the written path."""
    if suptitle is not None:
        fig.suptitle(suptitle)
    fig.tight_layout()
    p = Path(path)
    fig.savefig(p, dpi=dpi)
    _plt().close(fig)
    return p


def _label(param: str | None, value: float | None) -> str:
    if param is None:
        return "design point"
    unit = {"MT": " kg", "beta_deg": "°", "gamma_deg": "°"}.get(param, " m" if param.startswith(("L", "dL")) else "")
    name = {"beta_deg": "β", "gamma_deg": "γ", "MT": "M_T"}.get(param, param)
    return f"{name} = {value:g}{unit}"


def _colors(n: int):
    plt = _plt()
    cmap = plt.get_cmap("viridis")
    return [cmap(x) for x in (np.linspace(0.0, 0.9, n) if n > 1 else [0.3])]


def sweep_figure(curves, path: str | Path, title: str = "") -> Path:
    """Yaw error and furl against wind speed, increasing (left) and decreasing (right), one line per value."""
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(11, 8), sharex=True, sharey="row")
    cols = _colors(len(curves))
    for c, col in zip(curves, cols):
        lab = _label(c.param, c.value)
        for k, b in enumerate((c.up, c.down)):
            if len(b) == 0:
                continue
            ax[0, k].plot(b.wind, np.degrees(b.yaw), "-", color=col, lw=1.4, label=lab)
            ax[1, k].plot(b.wind, np.degrees(b.furl), "-", color=col, lw=1.4, label=lab)
            bad = ~b.ok
            if bad.any():
                ax[0, k].plot(b.wind[bad], np.degrees(b.yaw[bad]), "x", color=col, ms=4)
                ax[1, k].plot(b.wind[bad], np.degrees(b.furl[bad]), "x", color=col, ms=4)
        if c.unstable.size:
            for k in (0, 1):
                ax[0, k].plot(c.unstable[:, 0], np.degrees(c.unstable[:, 1]), ".", color=col, ms=1.5, alpha=0.5)
                ax[1, k].plot(c.unstable[:, 0], np.degrees(c.unstable[:, 2]), ".", color=col, ms=1.5, alpha=0.5)
        for k, v in ((0, c.v_enter), (1, c.v_exit)):
            if v is not None:
                ax[1, k].axvline(v, color=col, lw=0.6, ls=":")
    for k, name in enumerate(("wind increasing (onset of furling)", "wind decreasing (return)")):
        ax[0, k].set_title(name)
        ax[1, k].set_xlabel("wind speed (m/s)")
    ax[0, 0].set_ylabel("yaw error θ − φ_w (deg)")
    ax[1, 0].set_ylabel("furl angle ψ (deg)")
    for a in ax.flat:
        a.grid(alpha=0.3)
    ax[0, 1].legend(fontsize=8, loc="best")
    if any(c.unstable.size for c in curves):
        fig.text(0.01, 0.005, "dots: unstable equilibria; x: not settled", fontsize=8)
    return _save(fig, path, dpi=110, suptitle=title)


def tc_figure(curves, path: str | Path, title: str = "") -> Path | None:
    """Characteristic time T_c against wind speed (a) and against v − v_enter (b), as the paper's Fig. 5."""
    withtc = [c for c in curves if c.tc.size]
    if not withtc:
        return None
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for c, col in zip(withtc, _colors(len(withtc))):
        lab = _label(c.param, c.value)
        ax[0].plot(c.tc[:, 0], c.tc[:, 1], "o-", ms=3, color=col, label=lab)
        if c.v_enter is not None:
            ax[1].plot(c.tc[:, 0] - c.v_enter, c.tc[:, 1], "o-", ms=3, color=col, label=lab)
    ax[0].set_xlabel("wind speed (m/s)")
    ax[1].set_xlabel("v − v_enter (m/s)")
    for a in ax:
        a.set_ylabel("T_c (s): yaw at 90 % of its final value")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    vals = [(c.value, c.v_enter) for c in withtc if c.value is not None and c.v_enter is not None]
    if len(vals) > 1:
        ins = ax[1].inset_axes([0.58, 0.55, 0.38, 0.4])
        v = np.array(vals)
        ins.plot(v[:, 0], v[:, 1], "ko-", ms=3)
        ins.set_xlabel(withtc[0].param, fontsize=7)
        ins.set_ylabel("v_enter", fontsize=7)
        ins.tick_params(labelsize=7)
    return _save(fig, path, dpi=110, suptitle=title)


def thresholds_figure(curves, path: str | Path, title: str = "") -> Path | None:
    """v_enter and v_exit against the parameter value."""
    pts = [(c.value, c.v_enter, c.v_exit) for c in curves if c.value is not None]
    if len(pts) < 2:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.array([p[0] for p in pts])
    ve = np.array([np.nan if p[1] is None else p[1] for p in pts])
    vx = np.array([np.nan if p[2] is None else p[2] for p in pts])
    ax.plot(x, ve, "o-", label="v_enter")
    ax.plot(x, vx, "s-", label="v_exit")
    ax.fill_between(x, vx, ve, alpha=0.15, label="hysteresis")
    ax.set_xlabel(curves[0].param)
    ax.set_ylabel("wind speed (m/s)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    return _save(fig, path, dpi=110)


def roadmap_figure(rows, path: str | Path, title: str = "") -> Path:
    """One panel per parameter: v_enter and v_exit against its value (the roadmap at a glance)."""
    plt = _plt()
    k = len(rows)
    ncol = 4
    nrow = int(math.ceil(k / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 3.0 * nrow), squeeze=False)
    for a, row in zip(axs.flat, rows):
        x = np.array(row.values)
        ve = np.array([np.nan if v is None else v for v in row.v_enter])
        vx = np.array([np.nan if v is None else v for v in row.v_exit])
        a.plot(x, ve, "o-", ms=3, label="v_enter")
        a.plot(x, vx, "s-", ms=3, label="v_exit")
        a.fill_between(x, vx, ve, alpha=0.15)
        for xi, tr in zip(x, row.transitions):
            if "trapped" in tr:
                a.annotate("T", (xi, np.nanmax(ve) if np.isfinite(ve).any() else 0), fontsize=7, color="r")
        a.set_xlabel(f"{row.param} ({row.unit})")
        a.grid(alpha=0.3)
    for a in list(axs.flat)[k:]:
        a.axis("off")
    axs[0, 0].set_ylabel("wind speed (m/s)")
    axs[0, 0].legend(fontsize=7)
    return _save(fig, path, dpi=100, suptitle=title)


def timelines_figure(runs, path: str | Path, title: str = "") -> Path:
    """Wind, yaw error and furl against time, one row per amplitude (the paper's Fig. 13)."""
    plt = _plt()
    k = len(runs)
    fig, axs = plt.subplots(k, 1, figsize=(10, 2.0 * k + 0.6), sharex=True, squeeze=False)
    for a, r in zip(axs[:, 0], runs):
        a.plot(r.t, np.degrees(r.yaw), lw=0.9, label="yaw error (deg)")
        a.plot(r.t, np.degrees(r.furl), lw=0.9, label="furl (deg)")
        a2 = a.twinx()
        a2.plot(r.t, r.wind, color="0.6", lw=0.7)
        a2.set_ylabel("wind (m/s)", fontsize=8)
        a.set_ylabel(f"Δv = {r.dv:g}", fontsize=9)
        a.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7, loc="upper left")
    axs[-1, 0].set_xlabel("time (s)")
    return _save(fig, path, dpi=100, suptitle=title)


def oscillation_figure(osc, modes, path: str | Path, title: str = "") -> Path:
    """Oscillation period below threshold against mean wind speed (the paper's Fig. 14)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, a, col in (("furl", ax[0], "furl_period_s"), ("yaw", ax[1], "yaw_period_s")):
        for (dv, pts), c in zip(sorted(osc.items()), _colors(len(osc))):
            if pts:
                p = np.array([(q["wind_mps"], q[col]) for q in pts if q[col] is not None], dtype=float).reshape(-1, 2)
                a.plot(p[:, 0], p[:, 1], "o", ms=3, color=c, label=f"Δv = {dv:g} m/s")
        if modes:
            m = np.array([(q["wind_mps"], q["period_s"]) for q in modes if q["period_s"] is not None],
                         dtype=float).reshape(-1, 2)
            a.plot(m[:, 0], m[:, 1], "k-", lw=1, label="linear mode (eigenvalues)")
        a.set_xlabel("mean wind speed over the cycle (m/s)")
        a.set_ylabel(f"{name} oscillation period (s)")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    return _save(fig, path, dpi=100, suptitle=title)


def power_figure(curves_power: Sequence, path: str | Path, title: str = "") -> Path:
    """Power curves with furling, up and down, against the never-furling ideal turbine."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    cols = _colors(len(curves_power))
    for pc, col in zip(curves_power, cols):
        ax.plot(pc.wind_up, pc.power_up / 1e3, "-", color=col, label=f"{pc.label}: up")
        ax.plot(pc.wind_down, pc.power_down / 1e3, "--", color=col, label=f"{pc.label}: down")
    if curves_power:
        pc = curves_power[0]
        ax.plot(pc.wind_up, pc.power_ideal / 1e3, "k:", lw=1, label="ideal (never furls)")
    ax.set_xlabel("wind speed (m/s)")
    ax.set_ylabel("rotor power (kW)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title)
    return _save(fig, path, dpi=110)


def _seed_spread(ax, wind, per_bin, at, spread, label: str, color=None) -> None:
    """Each wind bin's seeds as dots (per_bin: one list of values per bin, at wind), and at winds
    `at` their mean with the min–max range (spread: {"mean", "min", "max"} per bin)."""
    for w, pts in zip(wind, per_bin):
        ax.plot(np.full(len(pts), w), pts, ".", color="0.6", ms=4)
    if spread:
        mean = np.array([q["mean"] for q in spread])
        lo = mean - np.array([q["min"] for q in spread])
        hi = np.array([q["max"] for q in spread]) - mean
        ax.errorbar(at, mean, yerr=[lo, hi], fmt="o-", color=color, ms=4, lw=1, capsize=3, label=label)


def seeds_figure(bins, stats, path: str | Path, title: str = "") -> Path:
    """Per wind bin, each statistic's value for every seed (dots) and their mean with the min–max
    range over the seeds (bars): how much one realisation tells."""
    plt = _plt()
    fig, axs = plt.subplots(1, len(stats), figsize=(3.6 * len(stats), 3.6), squeeze=False)
    v = np.array([b["wind_mps"] for b in bins], dtype=float)
    for a, (key, label) in zip(axs[0], stats):
        sp = [b["spread"][key] for b in bins]
        ok = np.array([q is not None for q in sp])
        _seed_spread(a, v, [[r[key] for r in b["per_seed"] if r[key] is not None] for b in bins],
                     v[ok], [q for q in sp if q is not None], "mean, min–max", color="C0")
        a.set_xlabel("mean wind speed (m/s)")
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7)
    return _save(fig, path, dpi=100, suptitle=title)


def turbulent_power_figure(res: dict, path: str | Path, title: str = "") -> Path:
    """Mean power in turbulence per wind bin: every seed (dots), their mean and min–max (bars), the ideal rotor."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    bins = [b for b in res["bins"] if b["power_w"]]
    v = np.array([b["wind_mps"] for b in bins])
    _seed_spread(ax, v, [[p / 1e3 for p in b["per_seed_power_w"] if p is not None] for b in bins], v,
                 [{q: b["power_w"][q] / 1e3 for q in ("mean", "min", "max")} for b in bins],
                 "mean over the seeds, min–max")
    ax.plot(v, np.array([b["power_ideal_w"] for b in bins]) / 1e3, "k:", lw=1, label="ideal (never furls), same wind")
    ax.set_xlabel("mean wind speed (m/s)")
    ax.set_ylabel("mean rotor power (kW)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title)
    return _save(fig, path, dpi=110)
