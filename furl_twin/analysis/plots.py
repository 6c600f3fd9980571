"""The compare figures: traces, hysteresis loop and cross-correlation of twin and measured."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from furl_twin.analysis.compare import Comparison
from furl_twin.analysis.metrics import DEFAULT_MAX_LAG_S, HYSTERESIS_WINDOW_S, cross_correlation_lag, hysteresis_loop
from furl_twin.analysis.replay import twin_samples, twin_yaw_unwrapped
from furl_twin.model.frames import wrap_angle
from furl_twin.numbers import fmt

MEASURED_COLOR, TWIN_COLOR, WIND_COLOR = "#1f77b4", "#ff7f0e", "#2ca02c"
PLOT_POINTS = 20000


def _pyplot():
    """matplotlib's pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, ax, path: Path) -> None:
    """Grid and legend on a one-axes figure, written to `path` and closed."""
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, int(math.ceil(n / PLOT_POINTS))))


def _shade_gaps(ax, c: Comparison) -> None:
    for (a, b) in _gap_spans(c):
        ax.axvspan(a, b, color="0.85", lw=0)


def _gap_spans(c: Comparison) -> list[tuple[float, float]]:
    spans, prev = [], None
    for s in c.segments:
        if prev is not None and s.start > prev:
            spans.append((prev, s.start))
        prev = s.end
    return spans


def plot_traces(c: Comparison, path: Path) -> None:
    plt = _pyplot()
    m, run = c.measured, c.run
    t = m.t[run.idx]
    d = _decimate(t.size)
    tw = twin_samples(c.spec, c.measured, c.segments, c.run)
    speed = np.hypot(c.wind_at_samples[:, 0], c.wind_at_samples[:, 1])
    from furl_twin.model.frames import heading_to_met_dir

    direction = heading_to_met_dir(np.arctan2(c.wind_at_samples[:, 1], c.wind_at_samples[:, 0]))
    yaw_m = np.degrees(np.unwrap(m.yaw)[run.idx])
    yaw_t = np.degrees(tw["yaw"])
    fig, ax = plt.subplots(5, 1, figsize=(11, 11), sharex=True, constrained_layout=True)
    ax[0].plot(t[d], speed[d], color=WIND_COLOR, lw=0.6, label="wind speed")
    ax[0].plot(t[d], c.speed_smoothed[d], color="k", lw=0.9, label=f"{HYSTERESIS_WINDOW_S:g} s mean")
    ax[0].set_ylabel("wind [m/s]")
    _min_span(ax[0], speed, 1.0)
    ax0b = ax[0].twinx()
    ax0b.plot(t[d], direction[d], color="0.5", lw=0.6, ls=":")
    ax0b.set_ylabel("direction [deg, from]", color="0.4")
    _min_span(ax0b, direction, 5.0)
    ax[0].legend(loc="upper left", fontsize=8)
    ax[1].plot(t[d], yaw_m[d], color=MEASURED_COLOR, lw=1.6, label="measured")
    ax[1].plot(t[d], yaw_t[d], color=TWIN_COLOR, lw=0.8, label="twin")
    ax[1].set_ylabel("yaw [deg]")
    ax[1].legend(loc="upper left", fontsize=8)
    ax[2].plot(t[d], np.degrees(m.furl[run.idx])[d], color=MEASURED_COLOR, lw=1.6, label="measured")
    ax[2].plot(t[d], np.degrees(tw["furl"])[d], color=TWIN_COLOR, lw=0.8, label="twin")
    on, off = c.thresholds
    ax[2].axhline(math.degrees(on), color="0.4", lw=0.6, ls="--")
    ax[2].axhline(math.degrees(off), color="0.6", lw=0.6, ls="--")
    ax[2].set_ylabel("furl [deg]")
    ax[2].legend(loc="upper left", fontsize=8)
    e_yaw = np.degrees(np.atleast_1d(wrap_angle(tw["yaw"] - np.unwrap(m.yaw)[run.idx])))
    e_furl = np.degrees(tw["furl"] - m.furl[run.idx])
    ax[3].plot(t[d], e_yaw[d], color="#9467bd", lw=0.7, label="yaw")
    ax[3].plot(t[d], e_furl[d], color="#8c564b", lw=0.7, label="furl")
    ax[3].axhline(0.0, color="0.5", lw=0.5)
    ax[3].set_ylabel("twin − measured [deg]")
    ax[3].legend(loc="upper left", fontsize=8)
    if m.thrust is not None and m.thrust_t is not None and m.thrust_t.size:
        ds = _decimate(m.thrust_t.size)
        ax[4].plot(m.thrust_t[ds], m.thrust[ds, 0], color=MEASURED_COLOR, lw=1.4, label="measured")
    ax[4].plot(t[d], tw["thrust"][d, 0], color=TWIN_COLOR, lw=0.7, label="twin")
    ax[4].set_ylabel("thrust [N]")
    ax[4].set_xlabel("time [s]")
    ax[4].legend(loc="upper left", fontsize=8)
    for a in ax:
        _shade_gaps(a, c)
        a.grid(alpha=0.3)
    s = c.summary
    fig.suptitle(f"{Path(m.path).name}: twin vs measured (yaw RMSE {fmt(s['yaw']['rmse_deg'])} deg, "
                 f"furl RMSE {fmt(s['furl']['rmse_deg'])} deg)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _min_span(ax, values: np.ndarray, span: float) -> None:
    """Keep the y range at least `span` wide, so a constant signal is not drawn as float noise."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and float(v.max() - v.min()) < span:
        mid = 0.5 * float(v.max() + v.min())
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def plot_hysteresis(c: Comparison, path: Path) -> None:
    plt = _pyplot()
    m, run = c.measured, c.run
    t = m.t[run.idx]
    v = c.speed_smoothed
    d = _decimate(t.size)
    lo, hi = float(np.floor(v.min())), float(np.ceil(v.max()))
    bins = np.arange(lo, hi + 0.5, 0.5) if hi > lo else np.array([lo, lo + 1.0])
    centres = 0.5 * (bins[1:] + bins[:-1])
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    for name, furl, color, ev in (("measured", m.furl[run.idx], MEASURED_COLOR, c.summary["hysteresis"]["measured"]),
                                  ("twin", run.furl[0], TWIN_COLOR, c.summary["hysteresis"]["twin"])):
        ax.scatter(v[d], np.degrees(furl[d]), s=2, color=color, alpha=0.15, lw=0)
        loop = hysteresis_loop(v, furl, t, run.seg_of, bins)
        lw = 3.4 if name == "measured" else 1.6  # measured drawn wider, so it shows under an identical twin
        ax.plot(centres, np.degrees(loop["rising"]), color=color, lw=lw, label=f"{name}, wind rising")
        ax.plot(centres, np.degrees(loop["falling"]), color=color, lw=lw, ls="--", label=f"{name}, wind falling")
        for key, marker in (("v_enter_mps", ">"), ("v_exit_mps", "<")):
            if ev[key] is not None:
                ax.axvline(ev[key], color=color, lw=0.8, ls=":")
                ax.plot([ev[key]], [math.degrees(c.thresholds[0 if key == "v_enter_mps" else 1])], marker=marker,
                        color=color, ms=9)
    ax.set_xlabel(f"wind speed, {HYSTERESIS_WINDOW_S:g} s mean [m/s]")
    ax.set_ylabel("furl angle [deg]")
    ax.set_title("hysteresis: furl vs wind (markers: mean onset / return speed)")
    _save(fig, ax, path)


def plot_xcorr(c: Comparison, path: Path, max_lag_s: float = DEFAULT_MAX_LAG_S) -> None:
    plt = _pyplot()
    m, run = c.measured, c.run
    t = m.t[run.idx]
    step = c.segments[0].step
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    for name, meas, twin, color in (("yaw", np.unwrap(m.yaw)[run.idx], twin_yaw_unwrapped(m, c.segments, run), "#9467bd"),
                                    ("furl", m.furl[run.idx], run.furl[0], "#8c564b")):
        lag, lags, r = cross_correlation_lag(t, meas, twin, run.seg_of, step, max_lag_s)
        if lags.size:
            ax.plot(lags, r, color=color, label=f"{name} (lag {fmt(lag, '.3f')} s)")
            if lag is not None:
                ax.axvline(lag, color=color, lw=0.8, ls=":")
    ax.set_xlabel("lag [s] (> 0: twin late)")
    ax.set_ylabel("normalised cross-correlation")
    _save(fig, ax, path)


def plot_ensemble(c: Comparison, path: Path) -> None:
    """`compare --ensemble N`: the 5–95 % band and median of yaw, furl and rotor speed, the measured
    trace over it, the replay beside them, and the wind that constrained the fields."""
    from furl_twin.analysis.ensemble import QUANTITIES

    plt = _pyplot()
    e = c.ensemble
    d = _decimate(e.t.size)
    t = e.t[d]
    tw = twin_samples(c.spec, c.measured, c.segments, c.run)
    replay = {"yaw": tw["yaw"], "furl": tw["furl"], "rotor_speed": tw["rotor_speed"]}
    fig, ax = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    speed = np.hypot(c.wind_at_samples[:, 0], c.wind_at_samples[:, 1])
    ax[0].plot(t, speed[d], color=WIND_COLOR, lw=0.6, label="hub-point wind (the constraint)")
    ax[0].set_ylabel("wind [m/s]")
    ax[0].legend(loc="upper left", fontsize=8)
    s = e.summary
    for a, (q, unit, k) in zip(ax[1:], QUANTITIES):
        b = e.bands[q]
        a.fill_between(t, k * b.lo[d], k * b.hi[d], color=TWIN_COLOR, alpha=0.3, lw=0, label="ensemble 5–95 %")
        a.plot(t, k * b.median[d], color=TWIN_COLOR, lw=0.9, label="ensemble median")
        a.plot(t, k * replay[q][d], color="0.35", lw=0.6, ls=":", label="replay (hub wind over the disk)")
        if np.isfinite(e.measured[q]).any():
            a.plot(t, k * e.measured[q][d], color=MEASURED_COLOR, lw=1.1, label="measured")
        r = s[q]
        cov = "n/a" if r["coverage_90"] is None else f"{r['coverage_90']:.2f}"
        a.set_ylabel(f"{q.replace('_', ' ')} [{unit}]")
        a.set_title(f"coverage_90 {cov}, mean band width {r['mean_band_width_' + unit]:.2f} {unit}"
                    + (f" (measured 5–95 % spread {r['measured_spread_' + unit]:.2f})" if r["coverage_90"] is not None else ""),
                    fontsize=9, loc="left")
        a.legend(loc="upper left", fontsize=7)
    for a in ax:
        _shade_gaps(a, c)
        a.grid(alpha=0.3)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle(f"{Path(c.measured.path).name}: {s['members']} twins in fields through the hub-point wind")
    fig.savefig(path, dpi=110)
    plt.close(fig)
