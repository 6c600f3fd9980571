"""`furl-twin import-openfast FST -o YAML`: an OpenFAST furling deck as a furl_twin config."""
from __future__ import annotations

NAME = "import-openfast"
ORDER = 60
HELP = "turn an OpenFAST furling-turbine deck (.fst) into a furl_twin config"
OUTPUTS = {"output": "file"}
DESCRIPTION = """Read an OpenFAST deck (.fst and the ElastoDyn, furl, AeroDyn, tail fin, blade, airfoil,
ServoDyn, spd_trq.dat and InflowWind files it names) and write a furl_twin config (geometry
parametrization 'points', OpenFAST's NacYaw/TailFurl zero and sign) with a comment per value
saying where it came from. The data files the config needs (blade table, airfoils, tail fin
polar, generator table) go to a folder named like the YAML, beside it (YAML config/swrt.yaml ->
config/swrt/)."""
EXAMPLES = (
    'furl-twin import-openfast reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.fst -o out/swrt.yaml',
)



def add_arguments(p) -> None:
    p.add_argument("fst", metavar="FST", help="OpenFAST main input file (.fst)")
    p.add_argument("-o", "--out", "--output", dest="output", metavar="YAML", required=True, help="config file to write")
    p.add_argument("--rotor-aero", choices=("auto", "cos2", "skewed_bem"), default="auto",
                   help="rotor aerodynamics of the config: 'skewed_bem' (BEM over azimuth in skewed inflow with AeroDyn's "
                        "skewed-wake model), 'cos2' (aligned BEM, cos² law, the skewed-wake moment as the paper's "
                        "a_shift) or 'auto' (default: skewed_bem where the deck's AeroDyn has Skew_Mod = 1)")
    p.add_argument("--fit-hub-moments", nargs="+", metavar="OUTB", default=None,
                   help="skewed_bem: fit the rotor's two in-plane yaw-moment gains to these OpenFAST results' own hub "
                        "loads (RtAeroMyh/Mzh, TipClrnc1 for the azimuth); default: the deck's own .outb beside the "
                        ".fst if there is one, else the gains stay 1 (rigid quasi-steady rotor)")
    p.add_argument("--blade-flap", choices=("auto", "rigid", "spring_hinge"), default="auto",
                   help="skewed_bem: 'spring_hinge' lets the blades flap (the deck's first flap mode as a spring-hinged "
                        "blade: 1P flapping tilts the thrust, turns the hub moments, damps yaw), 'rigid' keeps them rigid, "
                        "'auto' (default): spring_hinge where ElastoDyn's FlapDOF1 is True")
    p.add_argument("--no-fit", action="store_true", help="skewed_bem: keep the gains at 1, even if the deck has an .outb")


def run(args) -> int:
    from pathlib import Path

    from furl_twin import schema
    from furl_twin.analysis.hub_moments import GAIN_FIELD
    from furl_twin.cli.common import ArgError, check_output
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import default_rotor_aero, own_output
    from furl_twin.io.openfast_import import import_openfast

    out = Path(args.output)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ArgError(f"-o {args.output}: the config must be a .yaml or .yml file")
    check_output(out.parent / out.stem, "data folder", args.force, directory=True)  # all of it is the import's
    aero = default_rotor_aero(args.fst) if args.rotor_aero == "auto" else args.rotor_aero
    gains = schema.field_active({"rotor_aero": aero}, GAIN_FIELD)  # the model has the in-plane gains a fit sets
    if args.fit_hub_moments and not gains:
        raise ArgError("--fit-hub-moments: needs rotor aerodynamics 'skewed_bem' (--rotor-aero skewed_bem)")
    fit_from = None if args.no_fit or not gains else (args.fit_hub_moments or
                                                                 ([str(own_output(args.fst))] if own_output(args.fst) else None))
    extra = f" --rotor-aero {args.rotor_aero}" if args.rotor_aero != "auto" else ""
    extra += " --fit-hub-moments " + " ".join(args.fit_hub_moments) if args.fit_hub_moments else ""
    extra += " --no-fit" if args.no_fit else ""
    extra += f" --blade-flap {args.blade_flap}" if args.blade_flap != "auto" else ""
    command = f"furl-twin import-openfast {args.fst} -o {args.output}{extra}"
    if fit_from:
        args.fit_hub_moments = fit_from
        from furl_twin.analysis.hub_moments import import_fitted

        imp, fit = import_fitted(args.fst, out, args.fit_hub_moments, command=command, blade_flap=args.blade_flap)
        print(f"furl-twin import-openfast: hub yaw-moment gains wake {fit.gain_wake:.3f}, asymmetry "
              f"{fit.gain_asymmetry:.3f}, side force {fit.gain_force:.3f} from {fit.samples} samples of {', '.join(fit.sources)} "
              f"(rms {fit.rms_before:.0f} -> {fit.rms_after:.0f} N·m)")
    else:
        imp = import_openfast(args.fst, out, command=command, rotor_aero=aero, blade_flap=args.blade_flap)
        load_config(out)
        if gains:
            print(f"  note: {aero} with its in-plane load gains at 1 (the deck's physics alone); "
                  "--fit-hub-moments OUTB fits them to an OpenFAST run")
    print(f"furl-twin import-openfast: wrote {out} ({len(imp.values)} values) and {out.parent / out.stem}/ "
          f"({len(imp.data_files)} files)")
    for n in imp.notes:
        print(f"  note: {n}")
    return 0
