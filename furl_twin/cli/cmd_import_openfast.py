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
config/swrt/).

example: furl-twin import-openfast reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.fst -o out/swrt.yaml"""


def add_arguments(p) -> None:
    p.add_argument("fst", metavar="FST", help="OpenFAST main input file (.fst)")
    p.add_argument("-o", "--output", metavar="YAML", required=True, help="config file to write")


def run(args) -> int:
    from pathlib import Path

    from furl_twin.cli.common import ArgError, check_output
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import import_openfast

    out = Path(args.output)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ArgError(f"-o {args.output}: the config must be a .yaml or .yml file")
    check_output(out.parent / out.stem, "data folder", args.force, directory=True)  # all of it is the import's
    imp = import_openfast(args.fst, out, command=f"furl-twin import-openfast {args.fst} -o {args.output}")
    load_config(out)
    print(f"furl-twin import-openfast: wrote {out} ({len(imp.values)} values) and {out.parent / out.stem}/ "
          f"({len(imp.data_files)} files)")
    for n in imp.notes:
        print(f"  note: {n}")
    return 0
