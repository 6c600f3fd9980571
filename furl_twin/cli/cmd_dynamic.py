"""`furl-twin dynamic`: the paper's sinusoidal-wind study, or furling statistics in any wind."""
from __future__ import annotations

import math

from furl_twin.cli._analysis_args import add_out_json, out_dir
from furl_twin.cli.common import add_config, add_wind, finite_float, fmt, positive_int, print_json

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
yaw-rate statistics (rms, percentiles, maximum, rainflow damage-equivalent range), mean power."""
EXAMPLES = (
    'furl-twin dynamic --v0 12 --dv 1:4:1 --period 50 --out out/dyn',
    'furl-twin dynamic --wind turbulent:11,0.15,1 --duration 600 --seeds 4 --json',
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
    p.add_argument("--seeds", type=positive_int("--seeds"), default=1, metavar="N",
                   help="with --wind: independent realisations (turbulence seeds or time-shifted logs), one batch")
    p.add_argument("--threshold-deg", type=finite_float("--threshold-deg", 0.0, 180.0, lo_open=True), default=10.0,
                   metavar="DEG", help="furl above rest that counts as furled (default 10)")
    p.add_argument("--rate", type=finite_float("--rate", 1.0, 1000.0), default=20.0, metavar="HZ",
                   help="output sample rate (default 20 Hz)")
    p.add_argument("--wohler", type=finite_float("--wohler", 1.0, 20.0), default=4.0, metavar="M",
                   help="Wöhler exponent of the yaw-rate damage-equivalent range (default 4)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                   help="change a config value for this study (repeatable), e.g. --set MT=8")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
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
        d = {k: v for k, v in res.items() if k != "timelines"}
        d["config"] = spec.source
        d["files"] = [str(f) for f in files]
        print_json(d)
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
            print(f"  {r['dv']:>5.2f} {len(r['events']):>6} {fmt(e.get('t_onset_s'), '.1f'):>8} "
                  f"{fmt(e.get('wind_onset_mps')):>6} {fmt(e.get('enter_s'), '.1f'):>8} {fmt(e.get('return_s'), '.1f'):>9} "
                  f"{fmt(e.get('wind_return_mps')):>6} {per:>18} {amp:>9}")
        ms = [m for m in res["modes"] if m["tail_held_period_s"] is not None]
        if ms:
            print("  linear yaw mode with the tail held: " + ", ".join(
                f"{m['wind_mps']:g} m/s {m['tail_held_period_s']:.2f} s" for m in ms[::max(1, len(ms) // 5)]))
        for f in files:
            print(f"  wrote {f}")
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
    if args.json:
        d = {k: v for k, v in res.items() if k != "timelines"}
        d["config"] = spec.source
        d["files"] = [str(f) for f in files]
        print_json(d)
    else:
        s = res["summary"]
        print(f"furl-twin dynamic: {spec.values['name']} in {res['wind']}, {res['duration_s']:.0f} s x "
              f"{res['realisations']}")
        print(f"  time furled {100 * (s['time_fraction_furled'] or 0):.1f} %, {s['furl_events']} furl events"
              + (f" (mean {s['mean_event_s']:.1f} s)" if s.get("mean_event_s") else ""))
        print(f"  yaw rate: rms {fmt(s['yaw_rate_rms_dps'])} deg/s, p99 {fmt(s['yaw_rate_abs_p99_dps'])}, "
              f"max {fmt(s['yaw_rate_abs_max_dps'])}, DEL (m = {args.wohler:g}, 1 Hz) {fmt(s['yaw_rate_del_dps'])} deg/s")
        print(f"  mean power {fmt(s['mean_power_w'], '.0f')} W against {fmt(s['mean_power_ideal_w'], '.0f')} W "
              "for an aligned never-furling rotor")
        for f in files:
            print(f"  wrote {f}")
    return 130 if res["interrupted"] else 0
