"""`furl-twin up`: the whole graph in one process: sim + wind + recorder on a multi-threaded executor."""
from __future__ import annotations

import json
import math
import resource
import sys
import time
from pathlib import Path

from furl_twin.cli.cmd_sim import add_fleet, add_ros_args, ros_argv
from furl_twin.cli.common import (add_config, add_initial, add_rerun_serve, add_wind, add_window, aligned_yaw_deg,
                                   parse_initial, peak_rss_mb, positive_float, rerun_serve_options)

NAME = "up"
ORDER = 39
HELP = "run the whole twin graph (sim + wind + recorder) in one process"
OUTPUTS = {"rerun": "rrd"}
DESCRIPTION = """Run the whole graph in one process: furl_twin_sim, furl_twin_wind publishing the wind spec
on /wind, and with --record a furl_twin_recorder writing the bag. Real time by default; --fast
runs as fast as possible in lockstep on /clock. --fleet N runs N twins as one batch in namespaces
/turbine_001 ... with per-turbine wind. Stops after --duration seconds or on Ctrl-C."""
EXAMPLES = (
    'furl-twin up --fast --duration 60 --wind sine:12,3,50 -o out/up.mcap',
    'furl-twin up --wind log:bags/field_wind.csv --rerun   # real time, in the Rerun viewer',
)



def add_arguments(p) -> None:
    add_config(p)
    add_wind(p)
    add_window(p)
    p.add_argument("--duration", type=positive_float("--duration"), metavar="SECONDS",
                   help="simulated time to run (default: until Ctrl-C)")
    p.add_argument("-o", "--out", "--record", dest="record", metavar="PATH",
                   help="record the twin's topics into this bag (.mcap file or directory)")
    p.add_argument("--rate", type=positive_float("--rate"), default=100.0, metavar="HZ",
                   help="sim and wind rate (default 100 Hz)")
    p.add_argument("--fast", action="store_true", help="as fast as possible in lockstep on /clock")
    add_fleet(p)
    p.add_argument("--json", action="store_true", help="print a JSON summary at the end")
    add_initial(p)
    p.add_argument("--monitor", action="store_true", help="also run the monitor on the twin's topics (docs/monitor.md)")
    p.add_argument("--rerun", metavar="TARGET", nargs="?", const="spawn",
                   help="stream the (first) turbine to Rerun as it runs: 'spawn' (default), 'serve', a "
                        "rerun+http:// URL, or a FILE.rrd written as it goes")
    add_rerun_serve(p)
    add_ros_args(p)


def build(args):
    """The nodes of the graph for these arguments (sim first)."""
    from rclpy.parameter import Parameter

    from furl_twin.wind.spec import turbine_defaults
    from furl_twin.ros import params as RP
    from furl_twin.ros import sim_node, wind_node
    from furl_twin.ros.recorder import RecorderNode
    from furl_twin.ros.sim_node import SimNode
    from furl_twin.ros.wind_node import WindNode

    sim_ov = sim_node.NODE_PARAMS.overrides(args, skip=("wind_spec",))  # --wind is the wind node's
    wind_ov = wind_node.NODE_PARAMS.overrides(args)
    config = RP.resolved_path(args.config) if args.config else ""
    wind_ov += [Parameter(key, value=value) for key, value in turbine_defaults(RP.initial_values(config, {})[0]).items()]
    recorder = {}
    live = RerunTap(args.rerun, getattr(args, "_rerun_serve", None)) if getattr(args, "rerun", None) else None
    args._rerun_tap = live

    def tap(outlet, data, time_ns):
        if "node" in recorder:
            recorder["node"].record_local(outlet, data, time_ns)
        if live is not None:
            live(outlet, data, time_ns)

    kw = {"tap": tap} if (args.record or live is not None) else {}
    wind = WindNode(parameter_overrides=wind_ov, linked=True, **kw)
    start, align = parse_initial(getattr(args, "initial", "aligned"))
    yaw = aligned_yaw_deg(wind.velocity3(0.0).reshape(-1, 3)[0]) if align else None
    if yaw is not None:
        start["yaw0_deg"] = yaw
    sim_ov += [Parameter(name, value=float(value)) for name, value in start.items()]
    sim = SimNode(parameter_overrides=sim_ov, wind_link=wind, **kw)
    if live is not None:
        live.attach(sim)
    nodes = [sim, wind]
    if args.record:
        local = [o.topic for o in sim.outlets() + wind.outlets()]
        recorder["node"] = RecorderNode(parameter_overrides=[
            Parameter("path", value=str(Path(args.record).expanduser().resolve())),
            Parameter("use_sim_time", value=bool(args.fast))], local_topics=local)
        nodes.append(recorder["node"])
    if getattr(args, "monitor", False):
        from furl_twin.cli.cmd_monitor import make_core
        from furl_twin.ros.monitor_node import MonitorNode

        nodes.append(MonitorNode(make_core, config=config))
    return nodes


class RerunTap:
    """Streams the first turbine's published joint states, wind and thrust to Rerun (`up --rerun`)."""

    def __init__(self, target: str, serve: dict | None = None):
        """`serve`: RerunStream's bind and port for the target 'serve'."""
        self.target = target
        self.serve = serve or {}
        self.stream = None
        self.wind = None
        self.thrust = None
        self.prefix = ""

    def attach(self, sim) -> None:
        from furl_twin.io.rerun_export import RerunStream

        self.prefix = "/turbine_001/" if sim.n > 1 else "/"
        self.stream = RerunStream(sim.twin.values[0], self.target, title="furl-twin up", **self.serve)

    def __call__(self, outlet, data, time_ns: int) -> None:
        import numpy as np

        from furl_twin.io.bag import cdr, layout

        if self.stream is None:
            return
        topic = outlet.topic
        if topic == self.prefix + layout.relative(layout.WIND):
            v = cdr.decode(outlet.msgtype, data)["vector"]
            self.wind = np.array([v["x"], v["y"]])
        elif topic == self.prefix + layout.relative(layout.THRUST):
            f = cdr.decode(outlet.msgtype, data)["wrench"]["force"]
            self.thrust = np.array([f["x"], f["y"], f["z"]])
        elif topic == self.prefix + layout.relative(layout.JOINT_STATES):
            m = cdr.decode(outlet.msgtype, data)
            pos, vel = list(m["position"]), list(m["velocity"])
            wind = self.wind if self.wind is not None else np.zeros(2)
            self.stream.log(time_ns * 1e-9, pos[0], pos[1], wind, thrust=self.thrust,
                            rotor_speed=vel[2] if len(vel) > 2 else None)

    def close(self) -> None:
        if self.stream is not None:
            self.stream.close()
            self.stream = None


def run(args) -> int:
    from furl_twin.ros.entry import run_graph
    from furl_twin.ros.recorder import RecorderNode
    from furl_twin.ros.sim_node import SimNode

    if args.fleet is not None and not 1 <= args.fleet <= 999:
        from furl_twin.cli.common import ArgError

        raise ArgError(f"--fleet {args.fleet}: must be in [1, 999]")
    if args.monitor and (args.fleet or 1) > 1:
        from furl_twin.cli.common import ArgError

        raise ArgError("--monitor: watches one turbine's topics; not with --fleet")
    args._rerun_serve = rerun_serve_options(args) if args.rerun == "serve" else None
    summary = {}
    t0 = time.monotonic()
    r0 = resource.getrusage(resource.RUSAGE_SELF)

    def done(nodes) -> None:
        wall = time.monotonic() - t0
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        sim = next(n for n in nodes if isinstance(n, SimNode))
        st = sim.status()
        ticks = max(st["ticks"], 1)
        summary.update({
            "config": sim.config_source, "wind": args.wind, "mode": sim.settings.mode, "rate_hz": sim.settings.rate_hz,
            "turbines": sim.n, "sim_time_s": st["sim_time_s"], "wall_time_s": wall, "ticks": st["ticks"],
            "overruns": st["overruns"], "overrun_fraction": st["overruns"] / ticks, "slips": st["slips"],
            "lateness_p99_ms": st["lateness_p99_ms"], "tick_work_p99_ms": st["work_p99_ms"],
            "tick_work_max_ms": st["work_max_ms"], "integrator_faults": st["faults"],
            "lockstep_timeouts": st["lockstep_timeouts"], "first_publish_s": st["first_publish_s"],
            "envelope_rollbacks": st["envelope_rollbacks"], "refused_changes": st["refused_changes"],
            "cpu_s": cpu, "cpu_percent_per_turbine": 100.0 * cpu / wall / sim.n if wall > 0 else math.nan,
            "max_rss_mb": peak_rss_mb(),
        })
        live = getattr(args, "_rerun_tap", None)
        if live is not None:
            live.close()
            summary["rerun"] = str(Path(live.target).resolve()) if live.target.endswith(".rrd") else live.target
        for n in nodes:
            if isinstance(n, RecorderNode):
                summary["bag"] = str(n.path)
                summary["recorded_messages"] = sum(n.counts.values())
                summary["recorded_topics"] = len(n.counts)

    code = run_graph("furl-twin up", lambda: build(args), ros_argv("furl-twin", args),
                     duration_s=None, on_done=done)
    if code == 0 and summary:
        if args.json:
            print(json.dumps(summary, allow_nan=False, default=str))
        else:
            s = summary
            print(f"furl-twin up: {s['turbines']} turbine(s), {s['mode']} at {s['rate_hz']:g} Hz: {s['sim_time_s']:.2f} s "
                  f"simulated in {s['wall_time_s']:.2f} s, {s['ticks']} steps, {s['overruns']} overruns, "
                  f"CPU {s['cpu_percent_per_turbine']:.2f} % per turbine")
            if "bag" in s:
                print(f"  bag: {s['bag']} ({s['recorded_messages']} messages on {s['recorded_topics']} topics)")
        sys.stdout.flush()
    return code
