"""`furl-twin compare BAG --config PATH`: the twin against an instrumented turbine's bag."""
from __future__ import annotations

from furl_twin.cli.common import add_config, add_wind, positive_float, positive_int, print_json

NAME = "compare"
ORDER = 40
HELP = "compare the twin with a bag recorded on a turbine (report, figures, side-by-side bag and .rrd)"
OUTPUTS = {"out": "dir:compare*,report.md", "learn_model_error": "file"}
INPUTS = ("bag", "model_error")
DESCRIPTION = """Replay a bag's measured wind through the twin, starting from the bag's measured yaw and furl,
and compare the joints: RMSE, bias (twin - measured), max |error|, correlation and time lag per
joint, the same for thrust (the record's aerodynamic RtAeroFxh when it has it; the channel used is
named) and rotor speed, furl events (onsets and returns matched, with timing errors) and the hysteresis loop.

The bag: bare .mcap, a .db3 or a rosbag2 folder (also split), project layout (/joint_states with
joints yaw and furl, /wind Vector3Stamped or TwistStamped, optional /rotor/thrust). Out-of-order
and repeated stamps, missing values and gaps are counted in the report; gaps longer than --max-gap
split the record and the twin restarts from the measured state after each (nothing is interpolated
across a gap).

Writes into --out (default: <bag>_compare/ next to the bag): report.md with compare_*.png figures,
compare.mcap (measured and twin side by side), compare.rrd (Rerun view) and compare.json.

--ensemble N: beside the replay (which stays as it is), N twins in N full fields drawn to pass
through the bag's hub-point /wind (constrained IEC Kaimal turbulence, spectra from the bag's own
statistics or --spectrum iec), run as one batch (--workers, --scheduler as the sweeps): per time
the median and the 5-95 % band of yaw, furl and rotor speed, coverage_90 (the share of measured
samples inside the band), the band's mean width and the furl events' distributions (JSON key
"ensemble", compare_ensemble.png, the bands in compare.rrd). The band spreads the unmeasured wind
only; --model-uncertainty prior also draws each member's uncertain turbine inputs, --model-error FILE
adds the twin's own error as learned with --wind SPEC --learn-model-error FILE on a record whose wind
is known. See docs/compare.md."""
EXAMPLES = (
    'furl-twin compare bags/swrt_edc01.mcap --config config/swrt.yaml --json',
    'furl-twin compare reference/swrt/openfast_v5_fullfield/SWRT_FF16A.mcap --config config/swrt.yaml --ensemble 50',
)



def add_bag_topics(p) -> None:
    """Topic and joint options shared by compare, calibrate and view."""
    from furl_twin.io.bag import layout as L

    yaw, furl = L.MEASURED_JOINTS
    p.add_argument("--wind-topic", default=L.WIND, metavar="TOPIC", help=f"wind topic (default {L.WIND})")
    p.add_argument("--joints-topic", default=L.JOINT_STATES, metavar="TOPIC",
                   help=f"joint states topic (default {L.JOINT_STATES})")
    p.add_argument("--yaw-joint", default=yaw, metavar="NAME", help=f"yaw joint name (default {yaw})")
    p.add_argument("--furl-joint", default=furl, metavar="NAME", help=f"furl joint name (default {furl})")
    p.add_argument("--thrust-topic", default=L.THRUST, metavar="TOPIC",
                   help=f"rotor thrust topic, used when present (default {L.THRUST})")
    p.add_argument("--max-gap", type=positive_float("--max-gap"), metavar="S",
                   help="longest interval between samples still treated as continuous (default 5 median intervals)")


def load(args):
    from furl_twin.analysis.trace import MeasuredTrace

    return MeasuredTrace.from_bag(args.bag, wind_topic=args.wind_topic, joints_topic=args.joints_topic, yaw_joint=args.yaw_joint,
                         furl_joint=args.furl_joint, thrust_topic=args.thrust_topic, max_gap_s=args.max_gap)


def warn_recovered(m) -> None:
    """Say on stderr that the bag was salvaged, how much and up to when (stdout may carry --json)."""
    import sys

    from furl_twin.analysis.trace import recovered_text

    text = recovered_text(m)
    if text:
        print(f"furl-twin: warning: {text}", file=sys.stderr)


def add_arguments(p) -> None:
    p.add_argument("bag", metavar="BAG", help="bag: .mcap, .db3 or rosbag2 folder")
    add_config(p, required=True)
    add_bag_topics(p)
    p.add_argument("-o", "--out", metavar="DIR", help="output folder (default: <bag>_compare next to the bag)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--max-lag", type=positive_float("--max-lag"), default=10.0, metavar="S",
                   help="largest lag searched by the cross-correlation (default 10 s)")
    p.add_argument("--furl-on-deg", type=float, metavar="DEG",
                   help="furl event onset threshold (default 30 %% of the way from the lower to the upper stop)")
    p.add_argument("--furl-off-deg", type=float, metavar="DEG",
                   help="furl event return threshold (default 20 %% of the way; below the onset threshold)")
    p.add_argument("--match-window", type=positive_float("--match-window"), default=10.0, metavar="S",
                   help="largest onset time difference of a matched event (default 10 s)")
    p.add_argument("--no-rrd", action="store_true", help="do not write compare.rrd")
    p.add_argument("--no-bag", action="store_true", help="do not write compare.mcap")
    add_wind(p, default=None, lead="drive the twin with this wind instead of the bag's /wind (e.g. the full field "
                                    "that made the measured run: 'log:FF16A.bts?from=25'); everything else as without it")
    p.add_argument("--ensemble", type=int, metavar="N",
                   help="also run N twins in N fields constrained to the bag's hub-point wind: bands and coverage "
                        "(N in [2, 10000])")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="the ensemble's seed (default 0)")
    p.add_argument("--spectrum", choices=("bag", "iec"), default="bag",
                   help="ensemble spectra: the bag's own mean, sigma and integral scale (default), or IEC's scales")
    p.add_argument("--model-uncertainty", choices=("none", "prior"), default="none",
                   help="with --ensemble: 'prior' also draws each member's uncertain turbine inputs "
                        "(thrust and fin force scales, hinge and yaw friction, inertias, tail mass) from the "
                        "documented prior ranges; 'none' (default) spreads the unmeasured wind only")
    p.add_argument("--model-error", metavar="FILE.json", default=None,
                   help="with --ensemble: add to each member's furl and yaw the twin's own error, learned where the "
                        "wind was known (--learn-model-error)")
    p.add_argument("--learn-model-error", metavar="OUT.json", default=None,
                   help="with --wind (the wind that made the bag): write the twin's error against the bag, its RMS "
                        "and correlation time, for --model-error")
    p.add_argument("--learn-from", type=positive_float("--learn-from"), default=None, metavar="S",
                   help="with --learn-model-error: learn from the samples from S s on only (score the rest)")
    p.add_argument("--learn-until", type=positive_float("--learn-until"), default=None, metavar="S",
                   help="with --learn-model-error: learn from the samples before S s only (score the rest)")
    p.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                   help="with --ensemble: split the members over N local worker processes (default: one batch in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="with --ensemble: run the members on this Dask distributed scheduler")


def run(args) -> int:
    import math

    from furl_twin.analysis import compare as C
    from furl_twin.analysis import report as R
    from furl_twin.io.bag import layout as L
    from furl_twin.io.config import load_config
    from furl_twin.numbers import fmt

    if args.ensemble is not None:
        from furl_twin.analysis.ensemble import check_members

        check_members(args.ensemble)
        if args.wind:
            from furl_twin.cli.common import ArgError

            raise ArgError("--ensemble: draws its fields through the bag's /wind; it cannot be given with --wind")
    error = _model_error(args)
    spec = load_config(args.config)
    m = load(args)
    warn_recovered(m)
    for name in ("furl_on_deg", "furl_off_deg"):
        v = getattr(args, name)
        if v is not None and not math.isfinite(v):
            from furl_twin.cli.common import ArgError

            raise ArgError(f"--{name.replace('_', '-')} must be a finite number of degrees, got {v!r}")
    wind = None
    if args.wind:
        from furl_twin.wind.spec import parse_wind_spec, turbine_defaults

        wind = parse_wind_spec(args.wind, duration_s=float(m.t[-1] - m.t[0]), turbine=turbine_defaults(spec.values))
    c = C.compare(m, spec, max_lag_s=args.max_lag, match_window_s=args.match_window, furl_on_deg=args.furl_on_deg,
                  furl_off_deg=args.furl_off_deg, wind=wind)
    if args.learn_model_error:
        from furl_twin.analysis.model_error import learn

        learned = learn(m, spec, wind, from_s=args.learn_from, until_s=args.learn_until,
                        label=f"{args.bag} with --wind {args.wind}" + (f" from {args.learn_from:g} s" if args.learn_from else "")
                        + (f" before {args.learn_until:g} s" if args.learn_until else ""))
        learned.save(args.learn_model_error)
        c.summary["learned_model_error"] = {**learned.as_dict(), "file": str(args.learn_model_error)}
    if args.ensemble is not None:
        _ensemble(args, m, spec, c, error)
    from furl_twin.cli.common import check_output

    out = args.out or check_output(R.default_out_dir(args.bag), "--out", args.force, directory=True,
                                   names=tuple(OUTPUTS["out"][4:].split(",")))
    R.write_outputs(c, out, bag=not args.no_bag, rrd=not args.no_rrd)
    s = c.summary
    if args.json:
        print_json(s)
        return 0
    print(f"furl-twin compare: {args.bag} vs {spec.values['name']}: {s['n_samples']} samples over {s['duration_s']:.1f} s "
          f"in {len(s['segments'])} segment(s)")
    for j in L.MEASURED_JOINTS:
        r = s[j]
        print(f"  {j:4s}: RMSE {fmt(r['rmse_deg'])} deg, bias {fmt(r['bias_deg'])} deg, max {fmt(r['max_abs_deg'])} deg, "
              f"corr {fmt(r['corr'], '.3f')}, lag {fmt(r['lag_s'], '.3f')} s")
    if s["thrust"]:
        r = s["thrust"]
        print(f"  thrust: RMSE {fmt(r['rmse_n'], '.1f')} N, bias {fmt(r['bias_n'], '.1f')} N of a measured mean "
              f"{fmt(r['measured_mean_n'], '.1f')} N ({r['channel']})")
    if s["rotor_speed"]:
        r = s["rotor_speed"]
        print(f"  rotor speed: RMSE {fmt(r['rmse_rpm'])} rpm, bias {fmt(r['bias_rpm'])} rpm")
    e = s["events"]
    print(f"  furl events: measured {e['measured']}, twin {e['twin']}, matched {e['matched']}"
          + (f", onset error mean {e['onset_error_s']['mean']:.2f} s" if e["onset_error_s"] else ""))
    bad = {k: q for k, q in s["data"].items() if q["out_of_order"] or q["duplicates"] or q["missing_values"] or q["gaps"]}
    for k, q in bad.items():
        print(f"  data {q['topic']}: {q['out_of_order']} out of order, {q['duplicates']} repeated stamps, "
              f"{q['missing_values']} missing values, {q['missing_samples']} missing samples, {len(q['gaps'])} gaps")
    if s["recovered"]:
        got = ", ".join(f"{r['messages']} messages up to {r['until_s']:.1f} s" for r in s["recovered"])
        print(f"  salvaged: {got} (the bag was cut short)")
    if c.ensemble is not None:
        e = s["ensemble"]
        print(f"  ensemble of {e['members']}: " + ", ".join(
            f"{q} coverage_90 {R.fmt(e[q]['coverage_90'])}, band {R.fmt(e[q]['mean_band_width_' + u])} {u}"
            for q, u in (("furl", "deg"), ("yaw", "deg"), ("rotor_speed", "rpm"))))
    print(f"  report: {s['outputs']['report']}")
    return 0


def _model_error(args):
    """The model-error options checked before any work (one line each), and the --model-error term or None."""
    from furl_twin.analysis.model_error import ModelError
    from furl_twin.cli.common import ArgError

    if args.model_error and args.ensemble is None:
        raise ArgError("--model-error: adds the twin's error to an ensemble's members; give --ensemble N too")
    if args.model_uncertainty != "none" and args.ensemble is None:
        raise ArgError("--model-uncertainty: draws an ensemble's members; give --ensemble N too")
    if args.learn_model_error and not args.wind:
        raise ArgError("--learn-model-error: learns against the wind that made the bag; give it with --wind SPEC")
    for name in ("learn_from", "learn_until"):
        if getattr(args, name) is not None and not args.learn_model_error:
            raise ArgError(f"--{name.replace('_', '-')}: applies only with --learn-model-error")
    return ModelError.load(args.model_error) if args.model_error else None


def _ensemble(args, m, spec, c, error) -> None:
    """`--ensemble N`: the bands beside the replay (its summary under "ensemble")."""
    from furl_twin.analysis.ensemble import ensemble
    from furl_twin.analysis.parallel import make_executor
    from furl_twin.analysis.progress import interruptible

    ex = make_executor(args.workers, args.scheduler)
    try:
        with interruptible() as stop:
            c.ensemble = ensemble(m, spec, args.ensemble, executor=ex, seed=args.seed, spectrum=args.spectrum,
                                  furl_on_deg=args.furl_on_deg, furl_off_deg=args.furl_off_deg,
                                  match_window_s=args.match_window, model_uncertainty=args.model_uncertainty,
                                  model_error=error, stop=stop)
    finally:
        ex.close()
    c.summary["ensemble"] = c.ensemble.summary
