"""`furl-twin energy`: power curves with furling and hysteresis, and annual energy against a never-furling rotor."""
from __future__ import annotations

from furl_twin.cli._analysis_args import (add_out_json, add_parallel, add_param, add_steady, out_dir, print_files,
                                          run_study, steady_study)
from furl_twin.cli.common import add_config, finite_float, positive_int, print_json
from furl_twin.numbers import fmt

NAME = "energy"
ORDER = 33
HELP = "power curve with furling (up and down) and annual energy for a Weibull site, against an ideal rotor"
OUTPUTS = {"out": "dir:energy.csv,power_curves*"}
DESCRIPTION = """\
Power curves of the steady states on the way up and on the way down (rotor power at the yaw
misalignment), and the annual energy production for a Weibull site with the hysteresis counted,
beside an ideal turbine that never furls below cut-out. With --param/--values one row per value:
what a design choice costs in energy.
With --turbulence TI: the twin's mean power in IEC Kaimal turbulence at each wind bin (default
4:25:1), --seeds K runs of --duration S per bin; each seed's curve gives its annual energy, and
the bins and energies are reported with their spread over the seeds (mean, std, min, max)."""
EXAMPLES = (
    'furl-twin energy --mean 5,6,7',
    'furl-twin energy --param beta_deg --values=-2,2 --mean 6 --json',
    'furl-twin energy --turbulence 0.16 --seeds 6 --duration 600 --mean 5,6 --out out/energy',
)



def add_arguments(p) -> None:
    add_config(p)
    add_param(p)
    add_steady(p, method="continuation", wind_note="; MIN acts as cut-in")
    p.add_argument("--mean", default="6", metavar="LIST", help="annual mean wind speeds in m/s (default 6)")
    p.add_argument("--k", type=finite_float("--k", 0.5, 10.0), default=2.0,
                   help="Weibull shape (default 2 = Rayleigh)")
    p.add_argument("--cut-out", type=finite_float("--cut-out", 1.0, 80.0), default=25.0, metavar="MPS",
                   help="cut-out wind speed of both turbines (default 25 m/s)")
    p.add_argument("--turbulence", type=finite_float("--turbulence", 0.0, 1.0, lo_open=True), metavar="TI",
                   help="instead of steady states: mean power in IEC Kaimal turbulence of this intensity (a fraction)")
    p.add_argument("--seeds", type=positive_int("--seeds"), default=1, metavar="K",
                   help="with --turbulence: realisations per wind bin (default 1)")
    p.add_argument("--duration", type=finite_float("--duration", 0.0, 1e5, lo_open=True), default=600.0, metavar="S",
                   help="with --turbulence: simulated time per run (default 600 s)")
    add_parallel(p)
    add_out_json(p)


def run(args) -> int:
    from functools import partial

    from furl_twin.analysis import cases as C
    from furl_twin.analysis.energy import aep, power_curves
    from furl_twin.analysis.figures import power_figure
    from furl_twin.analysis.sweep import sweep

    if args.turbulence is not None:
        from furl_twin.io.config import load_config

        return _turbulent(args, load_config(args.config))
    spec, grid, cases, odir = steady_study(args)
    means = C.parse_range(args.mean, "--mean")
    res = run_study(args, f"energy ({args.method})", 0 if args.method == "continuation" else 2 * len(cases) * grid.size,
                    partial(sweep, cases, grid, method=args.method, threshold_deg=args.threshold_deg, tc=False))
    pcs = power_curves(res.curves, cases, grid, res.dt)
    rows = []
    for pc in pcs:
        for m in means:
            rows.append({"param": pc.param, "value": pc.value, "v_enter": pc.v_enter, "v_exit": pc.v_exit,
                         **aep(pc, float(m), args.k, args.cut_out)})
    files = []
    if odir is not None:
        import csv

        with open(odir / "energy.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        with open(odir / "power_curves.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(("param", "value", "direction", "wind_mps", "power_w"))
            for pc in pcs:
                for name, ws, ps in (("up", pc.wind_up, pc.power_up), ("down", pc.wind_down, pc.power_down),
                                     ("ideal", pc.wind_up, pc.power_ideal)):
                    for a, b in zip(ws, ps):
                        w.writerow([pc.param or "", "" if pc.value is None else f"{pc.value:g}", name, f"{a:g}",
                                    f"{b:.6g}"])
        files += [odir / "energy.csv", odir / "power_curves.csv"]
        files.append(power_figure(pcs, odir / "power_curves.png", f"{spec.values['name']}: power with furling"))
    if args.json:
        print_json({
            "config": spec.source,
            "method": args.method,
            "site": {"mean_mps": [float(m) for m in means], "k": args.k, "cut_out_mps": args.cut_out},
            "rows": rows,
            "power_curves": [{"param": pc.param, "value": pc.value,
                              "up": [[float(a), float(b)] for a, b in zip(pc.wind_up, pc.power_up)],
                              "down": [[float(a), float(b)] for a, b in zip(pc.wind_down, pc.power_down)],
                              "ideal": [[float(a), float(b)] for a, b in zip(pc.wind_up, pc.power_ideal)]}
                             for pc in pcs],
            "interrupted": res.interrupted,
            "files": [str(f) for f in files],
        })
    else:
        print(f"furl-twin energy: {spec.values['name']}, {args.method}, Weibull k = {args.k:g}, "
              f"cut-out {args.cut_out:g} m/s")
        print(f"  {'case':<20} {'mean':>5} {'v_enter':>8} {'v_exit':>7} {'ideal kWh':>10} {'AEP kWh':>9} "
              f"{'loss %':>7} {'hyst. kWh':>9}")
        for r in rows:
            label = "design point" if r["param"] is None else f"{r['param']} = {r['value']:g}"
            print(f"  {label:<20} {r['mean_mps']:>5.1f} {fmt(r['v_enter'], none='—'):>8} {fmt(r['v_exit'], none='—'):>7} "
                  f"{r['aep_ideal_kwh']:>10.0f} {r['aep_kwh']:>9.0f} {r['loss_vs_ideal_pct']:>7.2f} "
                  f"{r['hysteresis_cost_kwh']:>9.1f}")
        print_files(files)
    return 130 if res.interrupted else 0


def _turbulent(args, spec) -> int:
    """`--turbulence TI --seeds K`: power per bin and annual energy over the seeds."""
    import numpy as np

    from furl_twin.analysis import cases as C
    from furl_twin.analysis.energy import turbulent_energy
    from furl_twin.analysis.progress import bar, interruptible
    from furl_twin.cli.common import ArgError

    if args.param is not None:
        raise ArgError("--turbulence: runs the config's turbine; it cannot be given with --param")
    bins = C.parse_wind(args.wind or "4:25:1")
    means = C.parse_range(args.mean, "--mean")
    odir = out_dir(args.out)
    with interruptible() as stop, bar("energy (turbulence)", not args.no_progress) as progress:
        res = turbulent_energy(spec, np.asarray(bins, dtype=float), args.turbulence, args.seeds, args.duration,
                               [float(m) for m in means], args.k, args.cut_out, threshold_deg=args.threshold_deg,
                               progress=progress, stop=stop)
    files = []
    if odir is not None:
        from furl_twin.analysis.figures import turbulent_power_figure

        files.append(turbulent_power_figure(res, odir / "power_curves_turbulence.png",
                                            f"{spec.values['name']}: TI {args.turbulence:g}, {args.seeds} seeds per bin"))
    if args.json:
        print_json({**res, "config": spec.source, "files": [str(f) for f in files]})
        return 130 if res["interrupted"] else 0
    print(f"furl-twin energy: {spec.values['name']} in turbulence TI {args.turbulence:g}, {args.seeds} seeds x "
          f"{args.duration:g} s per bin, Weibull k = {args.k:g}")
    print(f"  {'wind':>5} {'power W: mean':>14} {'std':>8} {'min':>8} {'max':>8}")
    for b in res["bins"]:
        q = b["power_w"]
        if q:
            print(f"  {b['wind_mps']:>5.1f} {q['mean']:>14.0f} {q['std']:>8.0f} {q['min']:>8.0f} {q['max']:>8.0f}")
    for r in res["aep"]:
        a = r["aep_kwh"]
        if a:
            print(f"  mean {r['mean_mps']:g} m/s: AEP {a['mean']:.0f} kWh (std {a['std']:.0f}, {a['min']:.0f}-{a['max']:.0f} "
                  f"over the seeds), ideal {fmt(r['aep_ideal_kwh'], '.0f', none='—')} kWh")
    print_files(files)
    return 130 if res["interrupted"] else 0
