"""`furl-twin dynamic`: the paper's sinusoidal-wind study, or furling statistics in any wind."""
from __future__ import annotations

import math

from furl_twin.cli._analysis_args import add_out_json, add_progress, add_threshold, out_dir, print_files, print_result
from furl_twin.cli.common import add_config, add_wind, finite_float, positive_int
from furl_twin.numbers import fmt

NAME = "dynamic"
ORDER = 32
HELP = "dynamic response: sinusoidal-wind study (onset/return times, oscillations) or statistics in any wind"
OUTPUTS = {"out": "dir:dynamic_*"}
DESCRIPTION = """\
Without --wind: the paper's study (Figs. 13-14): wind v0 + dv sin(2 pi t / period) for each
amplitude dv, all in one batch; furl events (onset and return times, entering and returning
durations), oscillation period and amplitude below threshold against mean wind speed, and the
linear modes of the unfurled equilibrium.
With --wind SPEC (e.g. turbulent:10,0.15,3 or log:run.csv): time fraction furled, furl events,
yaw-rate statistics (rms, percentiles, maximum, rainflow damage-equivalent range), mean power;
with --seeds K, K realisations and each statistic's spread over them (mean, std, min, max).
With --bins LIST: the same in IEC Kaimal turbulence (--ti) at each mean wind speed of the list,
--seeds K per bin, each bin's statistics over its seeds (JSON "bins", dynamic_bins.png)."""
EXAMPLES = (
    'furl-twin dynamic --v0 12 --dv 1:4:1 --period 50 --out out/dyn',
    'furl-twin dynamic --wind turbulent:11,0.15,1 --duration 600 --seeds 4 --json',
    'furl-twin dynamic --bins 8:16:2 --ti 0.16 --seeds 6 --duration 600 --out out/bins',
)



def add_arguments(p) -> None:
    add_config(p)
    p.add_argument("--v0", type=finite_float("--v0", 0.0, 80.0, lo_open=True), default=10.0, metavar="MPS",
                   help="mean wind speed of the sinusoidal study (default 10)")
    p.add_argument("--dv", default="1:3.5:0.5", metavar="LIST", help="amplitudes, a,b,c or start:stop:step (default 1:3.5:0.5)")
    p.add_argument("--period", type=finite_float("--period", 0.0, 3600.0, lo_open=True), default=50.0, metavar="S",
                   help="period of the sine (default 50 s)")
    add_wind(p, None, lead="instead of the sine study: statistics in this wind spec")
    p.add_argument("--duration", type=finite_float("--duration", 0.0, 1e6, lo_open=True), default=None, metavar="S",
                   help="simulated time (default: 3 periods; with --wind 600 s or the log's length)")
    p.add_argument("--seeds", type=positive_int("--seeds"), default=1, metavar="K",
                   help="with --wind: independent realisations (turbulence seeds or time-shifted logs), one batch; "
                        "with --bins: seeds per wind bin")
    p.add_argument("--bins", metavar="LIST", help="mean wind speeds (m/s) of turbulent runs, a,b,c or start:stop:step: "
                                                  "per-bin statistics over --seeds K")
    p.add_argument("--ti", type=finite_float("--ti", 0.0, 1.0, lo_open=True), default=0.16, metavar="TI",
                   help="with --bins: turbulence intensity, a fraction (default 0.16, IEC class A at 15 m/s)")
    p.add_argument("--seed", type=positive_int("--seed"), default=1, metavar="S", help="with --bins: the first seed (default 1)")
    add_threshold(p)
    p.add_argument("--rate", type=finite_float("--rate", 1.0, 1000.0), default=20.0, metavar="HZ",
                   help="output sample rate (default 20 Hz)")
    p.add_argument("--wohler", type=finite_float("--wohler", 1.0, 20.0), default=4.0, metavar="M",
                   help="Wöhler exponent of the yaw-rate damage-equivalent range (default 4)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                   help="change a config value for this study (repeatable), e.g. --set MT=8")
    add_progress(p)
    add_out_json(p)


def run(args) -> int:
    from furl_twin.analysis import cases as C
    from furl_twin.analysis import dynamic as D
    from furl_twin.analysis.progress import bar, interruptible
    from furl_twin.io.config import load_config

    spec = load_config(args.config)
    changes = _changes(args.set)
    if changes:
        spec = load_config(args.config, **changes)
    odir = out_dir(args.out)
    if args.bins is not None:
        from furl_twin.cli.common import ArgError

        if args.wind:
            raise ArgError("--bins: runs its own turbulence at each bin; it cannot be given with --wind")
        bins = C.parse_range(args.bins, "--bins")
        with interruptible() as stop, bar("dynamic (bins)", not args.no_progress) as progress:
            res = D.binned_study(spec, bins, args.ti, args.seeds, args.duration or 600.0, seed=args.seed,
                                 threshold_deg=args.threshold_deg, rate_hz=args.rate, wohler_m=args.wohler,
                                 progress=progress, stop=stop)
        return _report_bins(args, spec, res, odir)
    if args.wind:
        from furl_twin.wind.spec import parse_wind_spec, turbine_defaults

        src = parse_wind_spec(args.wind, duration_s=args.duration, variant_offset_s=0.0, turbine=turbine_defaults(spec.values))
        duration = args.duration or (src.duration if src.duration else 600.0)
        with interruptible() as stop, bar("dynamic (wind)", not args.no_progress) as progress:
            res = D.wind_study(spec, src, duration, args.seeds, args.threshold_deg, args.rate,
                               wohler_m=args.wohler, progress=progress, stop=stop)
        return _report_wind(args, spec, res, odir)
    dvs = C.parse_range(args.dv, "--dv")
    with interruptible() as stop, bar("dynamic (sine)", not args.no_progress) as progress:
        res = D.sine_study(spec, args.v0, dvs, args.period, args.duration, args.threshold_deg, args.rate,
                           progress=progress, stop=stop)
    files = []
    if odir is not None:
        from furl_twin.analysis.figures import oscillation_figure, timelines_figure

        _write_timelines(odir / "dynamic_timelines.csv", res["timelines"])
        files.append(odir / "dynamic_timelines.csv")
        files.append(timelines_figure(res["timelines"], odir / "dynamic_timelines.png",
                                      f"{spec.values['name']}: v0 = {args.v0:g} m/s, period {args.period:g} s"))
        osc = {r["dv"]: r["oscillation_yaw"] for r in res["runs"]}
        furl_osc = {r["dv"]: r["oscillation_furl"] for r in res["runs"]}
        merged = {dv: [{**q, "yaw_period_s": q["period_s"], "furl_period_s": None} for q in osc[dv]] +
                  [{**q, "yaw_period_s": None, "furl_period_s": q["period_s"]} for q in furl_osc[dv]] for dv in osc}
        files.append(oscillation_figure(merged, res["modes"], odir / "dynamic_oscillations.png",
                                        f"{spec.values['name']}: oscillations below threshold"))
    if args.json:
        print_result({k: v for k, v in res.items() if k != "timelines"}, spec, files)
    else:
        print(f"furl-twin dynamic: {spec.values['name']}, v0 {args.v0:g} m/s, period {args.period:g} s, "
              f"{res['duration_s']:.0f} s simulated")
        print(f"  {'dv':>5} {'events':>6} {'onset s':>8} {'v_on':>6} {'enter s':>8} {'return s':>9} {'v_ret':>6} "
              f"{'yaw osc. period s':>18} {'amp. deg':>9}")
        for r in res["runs"]:
            e = r["events"][0] if r["events"] else {}
            oy = r["oscillation_yaw"]
            per = fmt(sum(q["period_s"] for q in oy) / len(oy), ".2f") if oy else "—"
            amp = fmt(sum(q["amplitude_deg"] for q in oy) / len(oy), ".2f") if oy else "—"
            print(f"  {r['dv']:>5.2f} {len(r['events']):>6} {fmt(e.get('t_onset_s'), '.1f', none='—'):>8} "
                  f"{fmt(e.get('wind_onset_mps'), none='—'):>6} {fmt(e.get('enter_s'), '.1f', none='—'):>8} {fmt(e.get('return_s'), '.1f', none='—'):>9} "
                  f"{fmt(e.get('wind_return_mps'), none='—'):>6} {per:>18} {amp:>9}")
        ms = [m for m in res["modes"] if m["tail_held_period_s"] is not None]
        if ms:
            print("  linear yaw mode with the tail held: " + ", ".join(
                f"{m['wind_mps']:g} m/s {m['tail_held_period_s']:.2f} s" for m in ms[::max(1, len(ms) // 5)]))
        print_files(files)
    return 130 if res["interrupted"] else 0


#: the statistics drawn per bin, with their axis labels
BIN_FIGURE = (("time_fraction_furled", "time furled (fraction)"), ("furl_events", "furl events"),
              ("yaw_rate_rms_dps", "yaw rate rms (deg/s)"), ("mean_power_w", "mean power (W)"))


def _report_bins(args, spec, res, odir) -> int:
    files = []
    if odir is not None:
        from furl_twin.analysis.figures import seeds_figure

        files.append(seeds_figure(res["bins"], BIN_FIGURE, odir / "dynamic_bins.png",
                                  f"{spec.values['name']}: TI {args.ti:g}, {args.seeds} seeds per bin, "
                                  f"{res['duration_s']:g} s each"))
    if args.json:
        print_result(dict(res), spec, files)
    else:
        print(f"furl-twin dynamic: {spec.values['name']} in turbulence TI {args.ti:g}, {args.seeds} seeds x "
              f"{res['duration_s']:g} s per bin (mean, with min-max over the seeds)")
        print(f"  {'wind':>5} {'furled %':>16} {'events':>12} {'yaw rate rms':>18} {'power W':>20}")
        for b in res["bins"]:
            cells = []
            for key, k in (("time_fraction_furled", 100.0), ("furl_events", 1.0), ("yaw_rate_rms_dps", 1.0),
                           ("mean_power_w", 1.0)):
                q = b["spread"][key]
                cells.append("—" if q is None else f"{k * q['mean']:.1f} ({k * q['min']:.1f}-{k * q['max']:.1f})")
            print(f"  {b['wind_mps']:>5.1f} {cells[0]:>16} {cells[1]:>12} {cells[2]:>18} {cells[3]:>20}")
        print_files(files)
    return 130 if res["interrupted"] else 0


def _changes(items) -> dict:
    from furl_twin.analysis.cases import AnalysisError, numeric_field

    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise AnalysisError(f"--set {item!r}: expected NAME=VALUE, e.g. MT=8")
        f = numeric_field(name)
        try:
            out[name] = int(text) if f.kind == "int" else float(text)
        except ValueError:
            raise AnalysisError(f"--set {name}: {text!r} is not a number") from None
    return out


def _write_timelines(path, lines) -> None:
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("run", "time_s", "wind_mps", "yaw_error_deg", "furl_deg", "yaw_rate_dps", "power_w"))
        for tl in lines:
            for i in range(tl.t.size):
                w.writerow([f"{tl.dv:g}", f"{tl.t[i]:.3f}", f"{tl.wind[i]:.4f}", f"{math.degrees(tl.yaw[i]):.4f}",
                            f"{math.degrees(tl.furl[i]):.4f}", f"{math.degrees(tl.yaw_rate[i]):.4f}",
                            f"{tl.power[i]:.2f}"])


def _report_wind(args, spec, res, odir) -> int:
    files = []
    if odir is not None:
        from furl_twin.analysis.figures import timelines_figure

        _write_timelines(odir / "dynamic_wind_timelines.csv", res["timelines"])
        files.append(odir / "dynamic_wind_timelines.csv")
        files.append(timelines_figure(res["timelines"], odir / "dynamic_wind.png", f"{spec.values['name']}: {args.wind}"))
        if res["realisations"] > 1:
            from furl_twin.analysis.figures import seeds_figure

            one = [{"wind_mps": res["summary"]["mean_wind_mps"], "spread": res["spread"], "per_seed": res["per_realisation"]}]
            files.append(seeds_figure(one, BIN_FIGURE, odir / "dynamic_seeds.png",
                                      f"{spec.values['name']}: {args.wind}, {res['realisations']} seeds"))
    if args.json:
        print_result({k: v for k, v in res.items() if k != "timelines"}, spec, files)
    else:
        s = res["summary"]
        print(f"furl-twin dynamic: {spec.values['name']} in {res['wind']}, {res['duration_s']:.0f} s x "
              f"{res['realisations']}")
        print(f"  time furled {100 * (s['time_fraction_furled'] or 0):.1f} %, {s['furl_events']} furl events"
              + (f" (mean {s['mean_event_s']:.1f} s)" if s.get("mean_event_s") else ""))
        print(f"  yaw rate: rms {fmt(s['yaw_rate_rms_dps'], none='—')} deg/s, p99 {fmt(s['yaw_rate_abs_p99_dps'], none='—')}, "
              f"max {fmt(s['yaw_rate_abs_max_dps'], none='—')}, DEL (m = {args.wohler:g}, 1 Hz) {fmt(s['yaw_rate_del_dps'], none='—')} deg/s")
        print(f"  mean power {fmt(s['mean_power_w'], '.0f', none='—')} W against {fmt(s['mean_power_ideal_w'], '.0f', none='—')} W "
              "for an aligned never-furling rotor")
        print_files(files)
    return 130 if res["interrupted"] else 0
