"""`furl-twin import-openfast-output OUT -o BAG`: an OpenFAST result as a bag of the project layout."""
from __future__ import annotations

NAME = "import-openfast-output"
ORDER = 61
HELP = "convert an OpenFAST result (.outb or text .out) into a bag of the project layout"
OUTPUTS = {"output": "file"}
DESCRIPTION = """Convert an OpenFAST (or FAST v7) time series into an MCAP bag of the project layout, so
it can be compared with the twin (`furl-twin compare`) or viewed:
  Wind1VelX/Y (or uWind/vWind, or FAST v7 TotWindV/HorWndDir/VerWndDir) -> /wind (ENU: OpenFAST X -> x, Y -> y)
  NacYawP, TailFurlP (+TailFurlV), RotSpeed -> /joint_states yaw, furl, rotor (rad, rad/s)
  RotThrust (kN) -> /rotor/thrust force x (N, along the shaft)
Units are read from the file's unit row and converted to SI."""
EXAMPLES = (
    'furl-twin import-openfast-output reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.outb -o out/swrt_edg01.mcap',
)



def add_arguments(p) -> None:
    p.add_argument("output_file", metavar="OUTB", help="OpenFAST result: .outb (binary) or .out (text)")
    from furl_twin.cli.common import add_start_time

    p.add_argument("-o", "--out", "--output", dest="output", metavar="BAG", required=True, help="bag to write (.mcap)")
    add_start_time(p)


def run(args) -> int:
    from pathlib import Path

    from furl_twin.cli.common import ArgError, replace_existing
    from furl_twin.io.openfast import output_series, output_to_bag, read_output

    bag = Path(args.output)
    if bag.suffix.lower() != ".mcap":
        raise ArgError(f"-o {args.output}: the bag must be a .mcap file")
    if args.force:
        replace_existing(bag)
    out = output_to_bag(args.output_file, bag, start_time_ns=args.start_time)
    s = output_series(read_output(args.output_file))
    print(f"furl-twin import-openfast-output: wrote {out} ({s.t.size} samples, {s.t[0]:.3f}..{s.t[-1]:.3f} s)")
    return 0
