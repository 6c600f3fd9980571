"""`furl-twin record`: the recorder node (`furl_twin_recorder`) in this process."""
from __future__ import annotations

from furl_twin.cli.cmd_sim import add_ros_args, ros_argv
from furl_twin.cli.common import positive_float

NAME = "record"
ORDER = 42
HELP = "record topics into a rosbag2-compatible MCAP bag (ROS 2 node furl_twin_recorder)"
DESCRIPTION = """Record topics (default: all of the twin's, any fleet namespace, and /clock) as raw
messages into MCAP as rosbag2 writes it. OUT ending in .mcap is one file; any other name is a
bag directory (needed to split). Flushed every 0.5 s; Ctrl-C/SIGTERM finish the file; an
existing OUT is never overwritten."""
EXAMPLES = (
    'furl-twin record -o out/twin.mcap   # beside a running sim and wind node',
)



def add_arguments(p) -> None:
    p.add_argument("-o", "--out", metavar="PATH", help="bag to write (default furl_twin_YYYYmmdd-HHMMSS/)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to record (default: the twin's)")
    p.add_argument("--split-size", type=positive_float("--split-size"), metavar="MB", help="new file after MB megabytes")
    p.add_argument("--split-duration", type=positive_float("--split-duration"), metavar="S", help="new file after S seconds")
    p.add_argument("--sim-time", action="store_true", help="log times from /clock (use_sim_time)")
    p.add_argument("--json", action="store_true", help="print the messages recorded per topic as JSON at exit")
    add_ros_args(p)


def overrides(args) -> list:
    """The node's parameters from the command line (its table, `recorder.NODE_PARAMS`)."""
    from furl_twin.ros.recorder import NODE_PARAMS

    return NODE_PARAMS.overrides(args)


def run(args) -> int:
    from furl_twin.ros.entry import run_graph
    from furl_twin.ros.recorder import RecorderNode

    from furl_twin.cli.cmd_sim import print_status

    ov = overrides(args)
    return run_graph("furl-twin record", lambda: [RecorderNode(parameter_overrides=ov)], ros_argv("furl-twin", args),
                     multi_threaded=False, on_done=print_status if args.json else None)
