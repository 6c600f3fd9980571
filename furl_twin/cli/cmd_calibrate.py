"""`furl-twin calibrate BAG --config PATH --params LIST -o OUT.yaml`: fit parameters to a bag."""
from __future__ import annotations

from furl_twin.cli._analysis_args import add_json
from furl_twin.cli.common import add_config, add_wind, print_json

NAME = "calibrate"
ORDER = 41
HELP = "fit uncertain parameters to a bag by least squares (training part), report a held-out part"
OUTPUTS = {"output": "file", "plot": "file"}
DESCRIPTION = """Fit parameters of the config (e.g. a_shift, friction, stop stiffness, vane_cl_alpha,
wake_depth, thrust_scale) to a bag by least squares on the compare residuals (scipy.optimize,
bounded), on the first --train-fraction of the bag, and report the fit on the rest (held out).
The twin is driven as by `furl-twin compare` (measured wind, measured start state).

--params: comma-separated names, each optionally with bounds NAME=LO:HI (default [p/4, 4p] around
the config's value p, within the schema's range; a parameter that is 0 needs bounds). Alias: a =
a_shift. Several bags stack their training residuals (each bag is held out on its own last part).
Writes OUT.yaml: the config with the fitted values (paths re-based to OUT's folder)."""
EXAMPLES = (
    'furl-twin calibrate bags/swrt_edg01.mcap bags/swrt_edc01.mcap --config config/swrt.yaml --params J_gy,yaw_viscous=0:400 -o swrt_calibrated.yaml',
)



def add_arguments(p) -> None:
    from furl_twin.analysis.calibrate import DEFAULT_MAX_EVALS, DEFAULT_TRAIN_FRACTION
    from furl_twin.cli.cmd_compare import add_bag_topics

    p.add_argument("bag", metavar="BAG", nargs="+", help="bag(s): .mcap, .db3 or rosbag2 folder")
    add_config(p, required=True)
    p.add_argument("--params", required=True, metavar="LIST", help="parameters to fit: NAME[=LO:HI],...")
    p.add_argument("-o", "--out", "--output", dest="output", required=True, metavar="OUT.yaml", help="calibrated config to write")
    add_json(p, "print the result as one JSON object")
    p.add_argument("--train-fraction", type=float, default=DEFAULT_TRAIN_FRACTION, metavar="F",
                   help=f"leading fraction of each bag used for the fit (default {DEFAULT_TRAIN_FRACTION})")
    p.add_argument("--max-evals", type=int, default=DEFAULT_MAX_EVALS, metavar="N",
                   help=f"most residual evaluations of the optimizer (default {DEFAULT_MAX_EVALS})")
    p.add_argument("--plot", metavar="FILE.png", help="also draw measured, initial and calibrated twin traces")
    add_bag_topics(p)
    add_wind(p, default=None, lead="drive the twin with this wind instead of each bag's /wind (e.g. the full field "
                                    "that made the measured run)")


def run(args) -> int:
    import math
    from pathlib import Path

    from furl_twin.analysis import calibrate as K
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.cli.common import ArgError
    from furl_twin.io.config import load_config

    out = Path(args.output)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ArgError(f"-o {args.output}: the calibrated config must be a .yaml file")
    if not math.isfinite(args.train_fraction):
        raise ArgError(f"--train-fraction must be a number in [0.05, 0.95], got {args.train_fraction!r}")
    if args.plot and not args.plot.lower().endswith(".png"):
        raise ArgError(f"--plot {args.plot}: the figure must be a .png file")
    if args.max_evals < 2:
        raise ArgError(f"--max-evals must be at least 2, got {args.max_evals}")
    spec = load_config(args.config)
    params = K.parse_params(args.params, spec.values)
    bags = [MeasuredTrace.from_bag(b, wind_topic=args.wind_topic, joints_topic=args.joints_topic, yaw_joint=args.yaw_joint,
                          furl_joint=args.furl_joint, thrust_topic=args.thrust_topic, max_gap_s=args.max_gap)
            for b in args.bag]
    from furl_twin.cli.cmd_compare import warn_recovered

    for m in bags:
        warn_recovered(m)
    winds = None
    if args.wind:
        from furl_twin.wind.spec import parse_wind_spec, turbine_defaults

        winds = [parse_wind_spec(args.wind, duration_s=float(m.t[-1] - m.t[0]), turbine=turbine_defaults(spec.values))
                 for m in bags]
    res = K.calibrate(bags, spec, params, train_fraction=args.train_fraction, max_evals=args.max_evals, winds=winds)
    res["recovered"] = [r for m in bags for r in m.recovered]
    res["output"] = str(K.write_config(args.config, out, res).resolve())
    if args.plot:
        res["plot"] = str(K.plot_fit(bags, spec, params, res, args.plot).resolve())
    if args.json:
        print_json(res)
        return 0
    print(f"furl-twin calibrate: {len(params)} parameter(s) on {len(bags)} bag(s), {res['evaluations']} twin runs, "
          f"{res['wall_time_s']:.1f} s ({res['optimizer']['message']})")
    for name, p in res["params"].items():
        flag = " (at a bound)" if p["at_bound"] else ""
        print(f"  {name}: {p['initial']:g} -> {p['fitted']:g}  [{p['lower']:g}, {p['upper']:g}]{flag}")
    for part in ("train", "held_out"):
        r = res[part]
        print(f"  {part.replace('_', '-'):8s} yaw RMSE {r['before']['yaw']['rmse_deg']:.3f} -> {r['after']['yaw']['rmse_deg']:.3f} deg, "
              f"furl RMSE {r['before']['furl']['rmse_deg']:.3f} -> {r['after']['furl']['rmse_deg']:.3f} deg")
    print(f"  config: {res['output']}")
    return 0
