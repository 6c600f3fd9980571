"""`furl-twin sim`: the simulator node (`furl_twin_sim`) in this process."""
from __future__ import annotations

import argparse

from furl_twin.cli.common import add_config, add_initial, add_wind, aligned_yaw_deg, parse_initial, positive_float

NAME = "sim"
ORDER = 40
HELP = "run the ROS 2 simulator node furl_twin_sim"
DESCRIPTION = """Run the ROS 2 simulator node furl_twin_sim: publishes /joint_states, /rotor/thrust,
/diagnostics (and /clock with --fast), listens to /wind unless --wind is given; services
~/reset and ~/pause; every turbine parameter is a live ROS parameter. Anything after
--ros-args goes to ROS (e.g. --ros-args --params-file config/paper.yaml -p MT:=9.0)."""
EXAMPLES = (
    'furl-twin sim --wind sine:12,3,50 --duration 60',
    'furl-twin sim --config config/paper.yaml --ros-args -p MT:=9.0   # listens to /wind',
)



def add_ros_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="everything after this goes to ROS (-p NAME:=VALUE, --params-file FILE, -r ...)")


def add_fleet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fleet", type=int, metavar="N", help="N turbines in namespaces /turbine_001 ... (default 1)")
    p.add_argument("--fleet-offset", type=float, metavar="S",
                   help="turbine i sees the wind shifted by i*S seconds (turbulent: its own realisation)")


def ros_argv(prog: str, args) -> list[str]:
    return [prog] + (["--ros-args", *args.ros_args] if args.ros_args else [])


def add_arguments(p) -> None:
    add_config(p)
    add_wind(p, None, lead="make the wind itself from this WIND SPEC (default: listen to /wind)")
    p.add_argument("--rate", type=positive_float("--rate"), metavar="HZ", help="step and publish rate (default 100 Hz)")
    p.add_argument("--fast", action="store_true", help="as fast as possible, publishing /clock (default: real time)")
    p.add_argument("--duration", type=positive_float("--duration"), metavar="SECONDS",
                   help="stop after this much simulated time (default: run until Ctrl-C)")
    add_fleet(p)
    p.add_argument("--json", action="store_true", help="print the node's counters as one JSON object at exit")
    add_initial(p, "initial state: yaw_deg=DEG,furl_deg=DEG[,rotor_rpm=RPM] (any of them), 'aligned' (default: with "
                   "--wind, the yaw faces its first sample; listening to /wind, the config's yaw0_deg) or 'config' "
                   "(the config's yaw0_deg, furl0_deg, rpm0)")
    add_ros_args(p)


def overrides(args) -> list:
    """The node's parameters from the command line (its table, `sim_node.NODE_PARAMS`), and the initial state."""
    from rclpy.parameter import Parameter

    from furl_twin.ros.sim_node import NODE_PARAMS

    out = NODE_PARAMS.overrides(args)
    start, align = parse_initial(getattr(args, "initial", "aligned"))
    if align and args.wind:
        from furl_twin.wind.spec import parse_wind_spec, turbine_defaults
        from furl_twin.ros import params as RP

        config = RP.resolved_path(args.config) if args.config else ""
        wind = parse_wind_spec(args.wind, duration_s=args.duration,
                               turbine=turbine_defaults(RP.initial_values(config, {})[0]))
        yaw = aligned_yaw_deg(wind.velocity3(0.0).reshape(-1))
        if yaw is not None:
            start["yaw0_deg"] = yaw
    out += [Parameter(name, value=float(value)) for name, value in start.items()]
    return out


def print_status(nodes) -> None:
    """`--json`: one object with the node's counters and the process's peak memory."""
    import json

    from furl_twin.cli.common import peak_rss_mb

    for n in nodes:
        if hasattr(n, "status"):
            s = dict(n.status(), max_rss_mb=peak_rss_mb())
            print(json.dumps(s, allow_nan=False, default=str), flush=True)


def run(args) -> int:
    from furl_twin.ros.entry import run_graph
    from furl_twin.ros.sim_node import SimNode

    ov = overrides(args)
    return run_graph("furl-twin sim", lambda: [SimNode(parameter_overrides=ov)], ros_argv("furl-twin", args),
                     multi_threaded=False, on_done=print_status if args.json else None)
