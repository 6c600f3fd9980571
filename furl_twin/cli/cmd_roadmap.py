"""`furl-twin roadmap`: the paper's Table 4 for this turbine (Markdown, CSV, figures, JSON rows)."""
from __future__ import annotations

from furl_twin.cli._analysis_args import (add_out_json, add_parallel, add_steady, out_dir, print_files, print_result,
                                          run_study, spec_loader)
from furl_twin.cli.common import add_config
from furl_twin.numbers import fmt

NAME = "roadmap"
ORDER = 31
HELP = "design roadmap (the paper's Table 4): how each parameter moves v_enter, v_exit and the transition"
OUTPUTS = {"out": "dir:roadmap*"}
DESCRIPTION = """\
Sweeps every design parameter of the paper's Table 3 over its range (MT 7..14 kg, beta -6..4 deg,
gamma 5..21 deg, L1 -0.13..0.05 m, L2 0.03..0.15 m, L3 0.5..1.2 m, L4 0.1..0.3 m, L5 0.05..0.2 m)
and reports per parameter: v_enter and v_exit and their slopes (m/s per kg, per m, per degree),
the hysteresis range and the character of the transition (jump or gradual, trapped in furl)."""
EXAMPLES = (
    'furl-twin roadmap --out out/roadmap',
    'furl-twin roadmap --method continuation --json',
    'furl-twin roadmap --range MT=6:16:1 --range L3=0.8:1.4:0.1 --only MT,L3',
)



def add_arguments(p) -> None:
    add_config(p)
    add_steady(p)
    p.add_argument("--range", action="append", metavar="NAME=LIST",
                   help="values of one parameter instead of the paper's (repeatable; may add a parameter)")
    p.add_argument("--only", metavar="NAMES", help="comma-separated subset of the parameters")
    add_parallel(p)
    add_out_json(p)


def run(args) -> int:
    from furl_twin.analysis import cases as C
    from furl_twin.analysis import roadmap as R
    from furl_twin.analysis.figures import roadmap_figure, sweep_figure
    from furl_twin.analysis.results import write_curves_csv
    from furl_twin.io.config import load_config

    spec = load_config(args.config)
    grid = C.parse_wind(args.wind)
    ranges = R.parse_ranges(args.range, spec)
    if args.only:
        names = [s.strip() for s in args.only.split(",") if s.strip()]
        unknown = [n for n in names if n not in ranges]
        if unknown:
            raise C.AnalysisError(f"--only: {', '.join(unknown)} not in the roadmap ({', '.join(ranges)}); "
                                  "add one with --range NAME=LIST")
        ranges = {n: ranges[n] for n in names}
    odir = out_dir(args.out)
    work = 0 if args.method == "continuation" else 2 * grid.size * sum(len(v) for v in ranges.values())
    rm = run_study(args, f"roadmap ({args.method})", work,
                   lambda **run: R.roadmap(spec, ranges, grid, method=args.method, threshold_deg=args.threshold_deg,
                                           spec_loader=spec_loader(args.config), **run))
    title = f"Design roadmap of {spec.values['name']} ({args.method})"
    md = R.markdown(rm, title)
    files = []
    if odir is not None:
        (odir / "roadmap.md").write_text(md)
        R.write_csv(rm, odir / "roadmap.csv")
        write_curves_csv(odir / "roadmap_curves.csv", rm.result.curves)
        files += [odir / "roadmap.md", odir / "roadmap.csv", odir / "roadmap_curves.csv"]
        files.append(roadmap_figure(rm.rows, odir / "roadmap.png", title))
        for row in rm.rows:
            cs = [c for c in rm.result.curves if c.param == row.param]
            files.append(sweep_figure(cs, odir / f"roadmap_{row.param}.png", f"{title}: {row.param}"))
    if args.json:
        print_result(rm.to_json(), spec, files)
    else:
        print(f"furl-twin roadmap: {spec.values['name']}, {args.method}, {len(rm.cases)} cases "
              f"({rm.result.wall_time_s:.1f} s, {rm.result.executor})")
        print(f"  {'param':<10} {'dv_enter':>9} {'dv_exit':>9} {'hyst. min..max':>15}  transition")
        for r in rm.rows:
            hy = f"{fmt(r.hysteresis_min, none='—')}..{fmt(r.hysteresis_max, none='—')}"
            print(f"  {r.param:<10} {fmt(r.dv_enter_dparam, '+.3f', none='—'):>9} {fmt(r.dv_exit_dparam, '+.3f', none='—'):>9} "
                  f"{hy:>15}  {r.transition}")
        print("  slopes in m/s per unit of the parameter (kg, m, deg)")
        print_files(files)
    return 130 if rm.result.interrupted else 0
