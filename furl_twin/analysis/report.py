"""The compare report: Markdown with its figures, the side-by-side bag and .rrd, the JSON summary."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from furl_twin.analysis.compare import Comparison, CompareError
from furl_twin.analysis.replay import MIN_SEGMENT_S, twin_samples
from furl_twin.analysis.trace import recovered_text
from furl_twin.io.bag import layout as L
from furl_twin.model.frames import wrap_angle
from furl_twin.numbers import fmt


def default_out_dir(bag: str | Path) -> Path:
    """Next to the bag: <bag name>_compare/."""
    p = Path(bag)
    return p.parent / f"{p.stem if p.suffix else p.name}_compare"


def write_bag(c: Comparison, path: Path) -> Path:
    """Measured and twin traces side by side on the compared samples' stamps (gaps stay gaps).

    /joint_states (measured), /twin/joint_states, /wind (the wind that drove the twin, at the
    samples), /twin/rotor/thrust and, when the bag had it, /rotor/thrust (measured, at the samples).
    """
    from furl_twin.io.bag import BagWriter, cdr

    m, run = c.measured, c.run
    t = m.t[run.idx]
    stamps = int(round(m.start_s * 1e9)) + np.rint(t * 1e9).astype(np.int64)
    tw = twin_samples(c.spec, c.measured, c.segments, c.run)
    nan = np.full(t.size, np.nan)
    meas_js = cdr.joint_state_rows(stamps, list(L.MEASURED_JOINTS), np.column_stack([m.yaw[run.idx], m.furl[run.idx]]),
                                   np.column_stack([m.yaw_rate[run.idx], m.furl_rate[run.idx]]),
                                   np.column_stack([nan, nan]))
    # the twin's fields as furl_twin.io.bag.layout maps them (its yaw wrapped, as a yaw sensor reports it)
    position = [np.atleast_1d(wrap_angle(tw[L.POSITION[0]]))] + [tw[n] for n in L.POSITION[1:]]
    twin_js = cdr.joint_state_rows(stamps, list(L.JOINTS), np.column_stack(position),
                                   np.column_stack([tw[n] for n in L.VELOCITY]), np.column_stack([tw[n] for n in L.EFFORT]))
    wind = cdr.vector3_stamped_rows(stamps, np.ascontiguousarray(c.wind_at_samples), L.WIND_FRAME)
    twin_th = cdr.wrench_stamped_rows(stamps, tw["thrust"], np.column_stack([tw[L.TORQUE_X], np.zeros((t.size, 2))]),
                                      L.THRUST_FRAME)
    topics = [(L.JOINT_STATES, meas_js), (L.twin_topic(L.JOINT_STATES), twin_js), (L.WIND, wind),
              (L.twin_topic(L.THRUST), twin_th)]
    if m.thrust is not None and m.thrust_t is not None and m.thrust_t.size > 1:
        f = np.column_stack([np.interp(t, m.thrust_t, m.thrust[:, k]) for k in range(3)])
        topics.append((L.THRUST, cdr.wrench_stamped_rows(stamps, f, None, L.THRUST_FRAME)))
    if path.exists():
        path.unlink()
    with BagWriter(path) as w:
        for name, _ in topics:
            w.add_topic(name, L.TOPIC_TYPES[name.removeprefix(L.TWIN_PREFIX)])
        w.write_rows([x[0] for x in topics], stamps, [x[1] for x in topics])
    return path


def write_rrd(c: Comparison, path: Path) -> Path:
    """The Rerun view of measured and twin side by side."""
    from furl_twin.io import rerun_export as rx

    m, run = c.measured, c.run
    t = m.t[run.idx]
    tw = twin_samples(c.spec, c.measured, c.segments, c.run)
    rot = m.rotor_speed[run.idx]
    meas = rx.JointTrace(t, np.unwrap(m.yaw)[run.idx], m.furl[run.idx], rot if np.isfinite(rot).any() else None,
                         m.thrust_t, m.thrust)
    twin = rx.JointTrace(t, tw["yaw"], tw["furl"], tw["rotor_speed"], t, tw["thrust"])
    bands = None
    if c.ensemble is not None:  # the ensemble's 5 %, median and 95 % curves in the plots' units (yaw wrapped, as plotted)
        e = c.ensemble
        unit = {"yaw": lambda x: np.degrees(wrap_angle(x)), "furl": np.degrees, "rotor_speed": lambda x: x * 30.0 / np.pi}
        bands = {q: (e.t, unit[q](b.lo), unit[q](b.median), unit[q](b.hi)) for q, b in e.bands.items()}
    return rx.write_recording(path, c.spec.values, rx.WindTrace(m.wind_t, m.wind_xy), {"measured": meas, "twin": twin},
                              title=f"compare {Path(m.path).name}", bands=bands)


def load_lines(s: dict) -> list[str]:
    """The thrust and rotor-speed rows of the report (and the text summary), naming the measured thrust channel."""
    th, rs = s.get("thrust"), s.get("rotor_speed")
    out = ["| quantity | RMSE | bias | max abs | measured mean | corr | lag [s] |", "|---|---|---|---|---|---|---|"]
    if th:
        out.append(f"| thrust [N] | {fmt(th['rmse_n'], '.1f')} | {fmt(th['bias_n'], '.1f')} | {fmt(th['max_abs_n'], '.1f')} | "
                   f"{fmt(th['measured_mean_n'], '.1f')} | {fmt(th['corr'], '.3f')} | {fmt(th['lag_s'], '.3f')} |")
    if rs:
        out.append(f"| rotor speed [rpm] | {fmt(rs['rmse_rpm'])} | {fmt(rs['bias_rpm'])} | {fmt(rs['max_abs_rpm'])} | "
                   f"{fmt(rs['measured_mean_rpm'], '.1f')} | {fmt(rs['corr'], '.3f')} | {fmt(rs['lag_s'], '.3f')} |")
    out.append("")
    out.append(f"Measured thrust: {th['channel']} (the twin's: its rotor force along the shaft, frame rotor x)." if th else
               "The record has no thrust.")
    if not rs:
        out.append("The record has no rotor speed.")
    return out


def report_markdown(c: Comparison, files: dict[str, str]) -> str:
    s = c.summary
    m = c.measured
    lines = [f"# Twin vs measured: {Path(m.path).name}", "",
             f"- bag: `{m.path}`", f"- config: `{c.spec.source}` ({c.spec.values.get('name', '')})",
             f"- compared: {s['n_samples']} joint samples over {s['duration_s']:.1f} s in {len(c.segments)} segment(s); "
             f"twin step {s['twin_step_s'] * 1e3:.1f} ms, started from the measured yaw/furl of each segment", ""]
    if m.recovered:
        lines += ["## Bag cut short", "", f"**{recovered_text(m)}.** Only what was recovered is compared.", ""]
    lines += ["## Joints", "", "| joint | RMSE [deg] | bias [deg] | max abs [deg] | corr | lag [s] |", "|---|---|---|---|---|---|"]
    for j in L.MEASURED_JOINTS:
        r = s[j]
        lines.append(f"| {j} | {fmt(r['rmse_deg'])} | {fmt(r['bias_deg'])} | {fmt(r['max_abs_deg'])} | "
                     f"{fmt(r['corr'], '.3f')} | {fmt(r['lag_s'], '.3f')} |")
    lines += ["", "## Thrust and rotor speed", ""] + load_lines(s)
    e = s["events"]
    lines += ["", "Bias is twin − measured; lag > 0 means the twin is late.", "",
              "## Furl events", "",
              f"Onset when the furl angle rises through {e['threshold_on_deg']:.1f} deg, return when it falls back through "
              f"{e['threshold_off_deg']:.1f} deg; onsets matched within {e['match_window_s']:g} s.", "",
              f"- measured onsets {e['measured']}, twin onsets {e['twin']}, matched {e['matched']}, "
              f"missed by the twin {e['missed']}, extra in the twin {e['extra']}"]
    for key, label in (("onset_error_s", "onset"), ("return_error_s", "return")):
        st = e[key]
        if st:
            lines.append(f"- {label} timing (twin − measured): mean {st['mean']:.2f} s, rms {st['rms']:.2f} s, "
                         f"max abs {st['max_abs']:.2f} s")
    h = s["hysteresis"]
    lines += ["", "## Hysteresis", "", "| | v_enter [m/s] | v_exit [m/s] | onsets | returns |", "|---|---|---|---|---|"]
    for name in ("measured", "twin"):
        r = h[name]
        lines.append(f"| {name} | {fmt(r['v_enter_mps'])} | {fmt(r['v_exit_mps'])} | {r['n_onsets']} | {r['n_returns']} |")
    lines += ["", f"Wind speed: {h['window_s']:g} s centred moving mean.", "", "## Data quality", "",
              "| topic | messages | used | out of order | repeated stamps | missing values | missing samples | gaps | median dt [s] | time |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for q in s["data"].values():
        lines.append(f"| {q['topic']} | {q['messages']} | {q['used']} | {q['out_of_order']} | {q['duplicates']} | "
                     f"{q['missing_values']} | {q['missing_samples']} | {len(q['gaps'])} | {fmt(q['median_dt_s'], '.4f')} | "
                     f"{q['time_source']} |")
    gaps = [g for q in s["data"].values() for g in q["gaps"]]
    if gaps:
        lines += ["", "Gaps (not interpolated across; the twin restarts from the measured state after each): " +
                  ", ".join(f"{a:.2f}–{b:.2f} s" for a, b in gaps[:20]) + (" …" if len(gaps) > 20 else "")]
    if s["skipped_segments"]:
        lines.append("Skipped (shorter than %g s): " % MIN_SEGMENT_S +
                     ", ".join(f"{a:.2f}–{b:.2f} s" for a, b in s["skipped_segments"][:20]))
    if c.ensemble is not None:
        en = s["ensemble"]
        lines += ["", "## Ensemble", "",
                  f"{en['members']} twins in fields through the hub-point wind (spectra: {en['field']['source']}): "
                  + "; ".join(f"{q.replace('_', ' ')} coverage_90 {fmt(en[q]['coverage_90'])}, mean 5–95 % band "
                              f"{fmt(en[q]['mean_band_width_' + u])} {u} (measured spread {fmt(en[q]['measured_spread_' + u])})"
                              for q, u in (("furl", "deg"), ("yaw", "deg"), ("rotor_speed", "rpm"))) + "."]
        own = [f"turbine inputs drawn from the prior ({', '.join(f['name'] for f in en['model_uncertainty']['fields'])})"
               if en["model_uncertainty"]["mode"] == "prior" else "",
               f"the model-error term learned from {en['model_error']['learned_from']}" if en["model_error"] else ""]
        lines += ["", "The twin's own uncertainty in the band: " + ("; ".join(o for o in own if o) or
                                                                    "none (the unmeasured wind only)") + "."]
    lines += ["", "## Figures", ""]
    for key, title in (("traces", "Traces"), ("ensemble", "Ensemble"), ("hysteresis", "Hysteresis"),
                       ("xcorr", "Cross-correlation")):
        if key in files:
            lines.append(f"![{title}]({Path(files[key]).name})")
            lines.append("")
    if "bag" in files or "rrd" in files:
        lines += ["## Side by side", ""]
        if "bag" in files:
            lines.append(f"- `{Path(files['bag']).name}`: /joint_states (measured), /twin/joint_states, /wind, "
                         "/twin/rotor/thrust (and /rotor/thrust) on the compared samples' stamps")
        if "rrd" in files:
            lines.append(f"- `{Path(files['rrd']).name}`: Rerun view (`rerun {Path(files['rrd']).name}`)")
    return "\n".join(lines) + "\n"


def write_outputs(c: Comparison, out_dir: str | Path, *, figures: bool = True, bag: bool = True,
                  rrd: bool = True) -> dict[str, str]:
    """Report (Markdown + PNGs), the side-by-side bag and .rrd, and the JSON summary in out_dir.

    A full or read-only disk is one CompareError line; the files written before it stay intact."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CompareError(f"--out {out}: cannot create the folder ({e.strerror})") from None
    try:
        return _write_outputs(c, out, figures, bag, rrd)
    except OSError as e:  # a full or read-only disk: the files written before stay as they are
        raise CompareError(f"--out {out}: cannot write {Path(e.filename).name if e.filename else 'the outputs'} "
                           f"({e.strerror or e})") from None


def _write_outputs(c: Comparison, out: Path, figures: bool, bag: bool, rrd: bool) -> dict[str, str]:
    import json

    files: dict[str, str] = {}
    if figures:
        from furl_twin.analysis.plots import plot_hysteresis, plot_traces, plot_xcorr

        plot_traces(c, out / "compare_traces.png")
        plot_hysteresis(c, out / "compare_hysteresis.png")
        plot_xcorr(c, out / "compare_xcorr.png")
        files.update(traces=str(out / "compare_traces.png"), hysteresis=str(out / "compare_hysteresis.png"),
                     xcorr=str(out / "compare_xcorr.png"))
        if c.ensemble is not None:
            from furl_twin.analysis.plots import plot_ensemble

            plot_ensemble(c, out / "compare_ensemble.png")
            files["ensemble"] = str(out / "compare_ensemble.png")
    if bag:
        files["bag"] = str(write_bag(c, out / "compare.mcap"))
    if rrd:
        files["rrd"] = str(write_rrd(c, out / "compare.rrd"))
    (out / "report.md").write_text(report_markdown(c, files))
    files["report"] = str(out / "report.md")
    c.summary["outputs"] = files
    (out / "compare.json").write_text(json.dumps(c.summary, indent=1, allow_nan=False))
    files["json"] = str(out / "compare.json")
    return files
