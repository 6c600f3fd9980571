"""`furl-twin sweep`: steady yaw and furl against wind speed, up and down; v_enter, v_exit, T_c."""
from __future__ import annotations

from furl_twin.cli._analysis_args import (add_out_json, add_parallel, add_param, add_steady, print_files, print_result,
                                          run_study, steady_study)
from furl_twin.cli.common import add_config, finite_float
from furl_twin.numbers import fmt

NAME = "sweep"
ORDER = 30
HELP = "steady-state hysteresis sweep (v_enter, v_exit, T_c) over wind speed and a parameter"
OUTPUTS = {"out": "dir:sweep_*"}
DESCRIPTION = """\
Steady yaw error and furl angle against wind speed, for increasing then decreasing wind, at the
design point or for each value of one parameter; v_enter, v_exit, hysteresis and the
characteristic time T_c per wind speed.

  --method transient     what the paper did: settle at each wind speed from the previous state
  --method continuation  follow the equilibrium branches (folds, unstable branch, exact thresholds)

LIST is a,b,c or start:stop:step (stop included); negative values are taken as they are
(--values -6:4:2, or --values=-6:4:2).
"""
EXAMPLES = (
    "furl-twin sweep --json",
    "furl-twin sweep --param MT --values 7:14:1 --out out/mt",
    "furl-twin sweep --param beta_deg --values -6,-2,0,2,4 --method continuation",
)


def add_arguments(p) -> None:
    add_config(p)
    add_param(p)
    add_steady(p)
    p.add_argument("--no-tc", action="store_true", help="skip the characteristic-time runs")
    p.add_argument("--t-max", type=finite_float("--t-max", 1.0, 3600.0), default=120.0, metavar="SECONDS",
                   help="transient: longest settling time per wind speed before a point counts as not settled (default 120)")
    add_parallel(p)
    add_out_json(p)


def run(args) -> int:
    from functools import partial

    from furl_twin.analysis.figures import sweep_figure, tc_figure, thresholds_figure
    from furl_twin.analysis.results import write_curves_csv, write_summary_csv, write_tc_csv
    from furl_twin.analysis.sweep import sweep
    from furl_twin.analysis.transient import SettleOptions

    spec, grid, cases, odir = steady_study(args)
    work = 0 if args.method == "continuation" else len(cases) * grid.size * (2 if args.no_tc else 3)
    res = run_study(args, f"sweep ({args.method})", work,
                    partial(sweep, cases, grid, method=args.method, threshold_deg=args.threshold_deg, tc=not args.no_tc,
                            settle=SettleOptions(t_max=args.t_max)))
    files = []
    if odir is not None:
        write_curves_csv(odir / "sweep_curves.csv", res.curves)
        write_summary_csv(odir / "sweep_summary.csv", res.curves)
        files += [odir / "sweep_curves.csv", odir / "sweep_summary.csv"]
        if not args.no_tc:
            write_tc_csv(odir / "sweep_tc.csv", res.curves)
            files.append(odir / "sweep_tc.csv")
        title = f"{spec.values['name']}: {args.method} sweep" + (f" of {args.param}" if args.param else "")
        files.append(sweep_figure(res.curves, odir / "sweep_yaw_furl.png", title))
        for f in (tc_figure(res.curves, odir / "sweep_tc.png", title),
                  thresholds_figure(res.curves, odir / "sweep_thresholds.png", title)):
            if f is not None:
                files.append(f)
    if args.json:
        print_result(res.to_json(), spec, files)
    else:
        print(f"furl-twin sweep: {spec.values['name']}, {args.method}, wind {grid[0]:g}..{grid[-1]:g} m/s "
              f"step {grid[1] - grid[0]:g}, threshold {args.threshold_deg:g} deg ({res.wall_time_s:.1f} s, {res.executor})")
        print(f"  {'case':<22} {'v_enter':>8} {'v_exit':>8} {'hyst.':>7}  transition")
        for c in res.curves:
            label = "design point" if c.param is None else f"{c.param} = {c.value:g}"
            print(f"  {label:<22} {fmt(c.v_enter, none='—'):>8} {fmt(c.v_exit, none='—'):>8} {fmt(c.hysteresis, none='—'):>7}  {c.transition}"
                  + ("" if c.complete else "  (incomplete)"))
        print_files(files)
    return 130 if res.interrupted else 0
