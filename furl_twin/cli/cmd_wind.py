"""`furl-twin wind`: the wind node (`furl_twin_wind`) in this process."""
from __future__ import annotations

from furl_twin.cli.cmd_sim import add_fleet, add_ros_args, ros_argv
from furl_twin.cli.common import add_wind, add_window, positive_float

NAME = "wind"
ORDER = 41
HELP = "run the ROS 2 wind node furl_twin_wind (publishes /wind)"
DESCRIPTION = """Run the ROS 2 wind node furl_twin_wind: publishes /wind (geometry_msgs/Vector3Stamped,
ENU m/s) from a WIND SPEC. With --sim-time it follows /clock: one sample per clock tick, stamped
with it, so a sim in --fast mode replays deterministically."""
EXAMPLES = (
    'furl-twin wind --wind log:bags/field_wind.csv   # publishes /wind for a sim node',
)



def add_arguments(p) -> None:
    add_wind(p)
    add_window(p)
    p.add_argument("--rate", type=positive_float("--rate"), metavar="HZ", help="publish rate (default 100 Hz)")
    p.add_argument("--loop", action="store_true", help="repeat a finite source (a log) instead of holding its end")
    p.add_argument("--time-offset", type=float, metavar="S", help="read the source at t + S")
    p.add_argument("--sim-time", action="store_true", help="follow /clock (use_sim_time)")
    add_fleet(p)
    p.add_argument("--json", action="store_true", help="print the samples published as JSON at exit")
    add_ros_args(p)


def overrides(args) -> list:
    """The node's parameters from the command line (its table, `wind_node.NODE_PARAMS`)."""
    from furl_twin.ros.wind_node import NODE_PARAMS

    return NODE_PARAMS.overrides(args)


def run(args) -> int:
    from furl_twin.ros.entry import run_graph
    from furl_twin.ros.wind_node import WindNode

    ov = overrides(args)
    from furl_twin.cli.cmd_sim import print_status

    return run_graph("furl-twin wind", lambda: [WindNode(parameter_overrides=ov)], ros_argv("furl-twin", args),
                     multi_threaded=False, on_done=print_status if args.json else None)
