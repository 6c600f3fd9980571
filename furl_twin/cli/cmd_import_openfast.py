"""`furl-twin import-openfast FST -o YAML`: an OpenFAST furling deck as a furl_twin config."""
from __future__ import annotations

NAME = "import-openfast"
ORDER = 60
HELP = "turn an OpenFAST furling-turbine deck (.fst) into a furl_twin config"
DESCRIPTION = """Read an OpenFAST deck (.fst and the ElastoDyn, furl, AeroDyn, tail fin, blade, airfoil,
ServoDyn, spd_trq.dat and InflowWind files it names) and write a furl_twin config (geometry
parametrization 'points', OpenFAST's NacYaw/TailFurl zero and sign) with a comment per value
saying where it came from. The data files the config needs (blade table, airfoils, tail fin
polar, generator table) go to a folder named like the YAML, beside it (YAML config/swrt.yaml ->
config/swrt/).

example: furl-twin import-openfast ../shared/reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.fst -o config/swrt.yaml"""


def add_arguments(p) -> None:
    p.add_argument("fst", metavar="FST", help="OpenFAST main input file (.fst)")
    p.add_argument("-o", "--output", metavar="YAML", required=True, help="config file to write")
    p.add_argument("--rotor-aero", choices=("cos2", "skewed_bem"), default="cos2",
                   help="rotor aerodynamics of the config: 'cos2' (default: aligned BEM, cos² law, the skewed-wake "
                        "moment as the paper's a_shift) or 'skewed_bem' (BEM over azimuth with the deck's skew model)")
    p.add_argument("--fit-hub-moments", nargs="+", metavar="OUTB", default=None,
                   help="with --rotor-aero skewed_bem: fit the rotor's two in-plane yaw-moment gains to these OpenFAST "
                        "results' own hub loads (RtAeroMyh/Mzh, TipClrnc1 for the azimuth) and write them to the config")


def run(args) -> int:
    from pathlib import Path

    from furl_twin.cli.common import ArgError
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import import_openfast

    out = Path(args.output)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ArgError(f"-o {args.output}: the config must be a .yaml or .yml file")
    if args.fit_hub_moments and args.rotor_aero != "skewed_bem":
        raise ArgError("--fit-hub-moments: needs --rotor-aero skewed_bem")
    extra = f" --rotor-aero {args.rotor_aero}" if args.rotor_aero != "cos2" else ""
    if args.fit_hub_moments:
        extra += " --fit-hub-moments " + " ".join(args.fit_hub_moments)
    command = f"furl-twin import-openfast {args.fst} -o {args.output}{extra}"
    imp = import_openfast(args.fst, out, command=command, rotor_aero=args.rotor_aero)
    spec = load_config(out)
    if args.fit_hub_moments:
        from furl_twin.analysis.hub_moments import fit_yaw_gains
        from furl_twin.io.openfast import read_output, rewrite_imported

        fit = fit_yaw_gains(spec, [read_output(p) for p in args.fit_hub_moments])
        note = (f"fitted to AeroDyn's hub yaw moment in {', '.join(fit.sources)} ({fit.samples} quasi-steady samples; "
                f"rms {fit.rms_before:.0f} -> {fit.rms_after:.0f} N·m)")
        rewrite_imported(imp, out, {"skew_yaw_gain_wake": round(fit.gain_wake, 4),
                                    "skew_yaw_gain_asymmetry": round(fit.gain_asymmetry, 4)},
                         {"skew_yaw_gain_wake": "skewed-wake part: " + note,
                          "skew_yaw_gain_asymmetry": "blade-asymmetry part: " + note})
        load_config(out)
        print(f"furl-twin import-openfast: hub yaw-moment gains wake {fit.gain_wake:.3f}, asymmetry "
              f"{fit.gain_asymmetry:.3f} ({note})")
    print(f"furl-twin import-openfast: wrote {out} ({len(imp.values)} values) and {out.parent / out.stem}/ "
          f"({len(imp.data_files)} files)")
    for n in imp.notes:
        print(f"  note: {n}")
    return 0
