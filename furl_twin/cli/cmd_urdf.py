"""`furl-twin urdf`: the turbine's URDF, generated from its config."""
from __future__ import annotations

from furl_twin.cli.common import add_config, positive_float

NAME = "urdf"
ORDER = 45
HELP = "write the URDF of a turbine config (for robot_state_publisher, RViz, Foxglove)"
EXAMPLES = (
    'furl-twin urdf --config config/swrt.yaml -o out/swrt.urdf',
)

OUTPUTS = {"out": "file"}


def add_arguments(p) -> None:
    add_config(p)
    p.add_argument("-o", "--out", metavar="FILE.urdf", help="write here (default: print it)")
    p.add_argument("--tower-height", type=positive_float("--tower-height"), default=None, metavar="M",
                   help="yaw bearing height above the ground (the config has none; default 18 m)")


def run(args) -> int:
    from furl_twin.io.urdf import DEFAULT_TOWER_HEIGHT_M, config_urdf, write_urdf

    height = args.tower_height or DEFAULT_TOWER_HEIGHT_M
    if args.out:
        out = write_urdf(args.config, args.out, tower_height_m=height)
        print(f"furl-twin urdf: wrote {out.resolve()}")
    else:
        print(config_urdf(args.config, tower_height_m=height), end="")
    return 0
