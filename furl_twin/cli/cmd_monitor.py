"""`furl-twin monitor`: the twin beside a turbine: tracking, residuals, health and alarms."""
from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

from furl_twin.cli.cmd_sim import add_ros_args, ros_argv
from furl_twin.cli.common import ArgError, positive_float, positive_int, print_json

NAME = "monitor"
ORDER = 37
HELP = "the twin beside a turbine: tracking observer, residuals, health and alarms, over bags"
DESCRIPTION = """Run the twin beside a measured turbine: an extended Kalman filter keeps it on the measured yaw,
furl and rotor speed, driven by the measured wind; it estimates the rotor-effective wind speed, the
horizontal shear across the disk, the thrust and the tail hinge moment, and turns the residuals
(measured - twin) into alarms with a probable cause (tail seized, fin damaged, yaw-bearing
friction, a sensor stuck or offset). docs/monitor.md.

  monitor --config C --learn HEALTHY.mcap -o thresholds.yaml   learn the thresholds on a healthy bag
  monitor --config C --thresholds T.yaml --bag BAG --json      one bag: {"alarms", "residual", "estimates"}
  monitor --config C --thresholds T.yaml --bag DIR|BAG BAG...  one summary line per bag (--workers, --scheduler)
  monitor --config C --thresholds T.yaml [--ros-args ...]        live: the ROS node furl_twin_monitor (docs/monitor.md)

Alarm times t_s are seconds from the bag's first message; levels OK, WARN, ERROR."""
EXAMPLES = (
    "furl-twin monitor --config config/paper.yaml --learn healthy.mcap -o thresholds.yaml",
    "furl-twin monitor --config config/paper.yaml --thresholds thresholds.yaml --bag field.mcap --json",
    "furl-twin monitor --config config/paper.yaml --thresholds thresholds.yaml --bag bags/ --workers 2",
)
OUTPUTS = {"output": "file"}
BAG_SUFFIXES = (".mcap", ".db3")


def add_arguments(p) -> None:
    from furl_twin.cli.common import add_config
    from furl_twin.io.bag import layout

    add_config(p)
    p.add_argument("--bag", nargs="+", metavar="BAG", help="measured bag(s) of the project layout, or folders of them")
    p.add_argument("--thresholds", metavar="T.yaml", help="thresholds learned with --learn (default: built-in ones)")
    p.add_argument("--tuning", metavar="TUNING.yaml",
                   help="the observer's noise levels: a YAML mapping of sigma_yaw, sigma_furl (rad), sigma_rotor (-), "
                        "sigma_anemometer (m/s), q_yaw_acc, q_furl_acc ((rad/s2)2 s), q_wind ((m/s)2/s), spread_mps (m/s), "
                        "sigma_shear (1/s), q_shear ((1/s)2/s), horizon_s (s), seized_furl_coulomb (N m, the "
                        "seized-tail signature's hinge friction); "
                        "those not given keep their defaults (docs/monitor.md)")
    p.add_argument("--learn", metavar="HEALTHY", help="learn thresholds from this healthy bag (write them with -o)")
    p.add_argument("-o", "--output", metavar="T.yaml", help="where --learn writes the thresholds")
    p.add_argument("--json", action="store_true", help="print JSON (one object; one line per bag for several)")
    p.add_argument("--wind-topic", default=layout.WIND, help=f"measured wind topic (default {layout.WIND})")
    p.add_argument("--joints-topic", default=layout.JOINT_STATES,
                   help=f"measured joint states topic (default {layout.JOINT_STATES})")
    p.add_argument("--yaw-joint", default=layout.MEASURED_JOINTS[0], help="yaw joint name (default yaw)")
    p.add_argument("--furl-joint", default=layout.MEASURED_JOINTS[1], help="furl joint name (default furl)")
    p.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                   help="local worker processes for several bags (default: one per core; 1 = in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="screen the bags on this Dask distributed scheduler instead")
    p.add_argument("--wind-type", choices=("vector3", "twist", "speed_direction"), default="vector3",
                   help="live: the measured wind's messages: Vector3Stamped, TwistStamped, or an anemometer's speed "
                        "and direction (std_msgs/Float64 m/s and meteorological deg on --wind-speed-topic and "
                        "--wind-direction-topic)")
    p.add_argument("--wind-speed-topic", default="/wind/speed", help="live: anemometer speed topic")
    p.add_argument("--wind-direction-topic", default="/wind/direction", help="live: anemometer direction topic")
    p.add_argument("--duration", type=positive_float("--duration"), default=None, metavar="SECONDS",
                   help="live: stop after this long (default: until Ctrl-C or SIGTERM)")
    p.add_argument("--realtime-priority", type=priority, default=None, metavar="1..99",
                   help="live: run the node's threads on SCHED_FIFO at this priority (needs CAP_SYS_NICE): a "
                        "measurement's residual then does not wait for a core on a loaded machine")
    add_ros_args(p)


def priority(text: str) -> int:
    """A SCHED_FIFO priority, 1..99."""
    v = positive_int("--realtime-priority")(text)
    if v > 99:
        raise argparse.ArgumentTypeError(f"--realtime-priority must be 1..99, got {text!r}")
    return v


def _topics(args) -> dict[str, str]:
    return {"wind_topic": args.wind_topic, "joints_topic": args.joints_topic, "yaw_joint": args.yaw_joint,
            "furl_joint": args.furl_joint}


def expand_bags(items: list[str]) -> list[Path]:
    """Bags named, and the bags in named folders (files ending .mcap/.db3, rosbag2 folders)."""
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if not p.exists():
            raise ArgError(f"--bag {item}: no such file or folder")
        if p.is_dir() and not (p / "metadata.yaml").exists():
            found = sorted(c for c in p.iterdir() if (c.is_file() and c.suffix in BAG_SUFFIXES)
                           or (c.is_dir() and (c / "metadata.yaml").exists()))
            if not found:
                raise ArgError(f"--bag {item}: a folder with no bags (.mcap, .db3 or rosbag2 folders) in it")
            out.extend(found)
        else:
            out.append(p)
    return out


def load_tuning(path: str | None):
    """The observer tuning of --tuning (None: the defaults)."""
    import yaml

    from furl_twin.analysis.observer import ObserverTuning

    if not path:
        return None
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ArgError(f"--tuning {path}: cannot be read ({' '.join(str(e).split())})") from None
    if not isinstance(doc, dict):
        raise ArgError(f"--tuning {path}: not a mapping of tuning fields")
    return ObserverTuning.from_mapping(doc)


def screen_one(config: str | None, thresholds: str | None, topics: dict[str, str], tuning: str | None,
               bag: str) -> dict:
    """One bag's summary, or {"bag", "error"} (a task of the executor: module level, picklable)."""
    from furl_twin.analysis.health import Thresholds
    from furl_twin.analysis.monitor import read_trace, run_trace
    from furl_twin.errors import FurlTwinError
    from furl_twin.io.config import load_config

    try:
        spec = load_config(config)
        th = Thresholds.load(thresholds) if thresholds else None
        return run_trace(spec, read_trace(bag, **topics), th, load_tuning(tuning)).summary()
    except FurlTwinError as e:
        return {"bag": bag, "error": str(e)}


def _line(s: dict) -> str:
    if "error" in s:
        return f"{s['bag']}: error: {s['error']}"
    first = next((a for a in s["alarms"] if a["level"] != "OK"), None)
    r = s["residual"]
    alarm = f", first {first['level']} {first['code']} at {first['t_s']:.1f} s" if first else ""
    rms = lambda k: "—" if r[k]["rms"] is None else f"{r[k]['rms']:.2f}"  # noqa: E731
    return (f"{s['bag']}: {s['level']}, {sum(a['level'] != 'OK' for a in s['alarms'])} alarm(s){alarm}; "
            f"{s['duration_s']:.0f} s, residual rms yaw {rms('yaw_deg')} deg, furl {rms('furl_deg')} deg; "
            f"wind {s['estimates']['wind_speed_mps']['mean']:.2f} m/s mean")


def run(args) -> int:
    from furl_twin.analysis.health import Thresholds
    from furl_twin.analysis.monitor import learn, read_trace, run_trace
    from furl_twin.io.config import load_config

    if args.learn:
        if not args.output:
            raise ArgError("--learn: give -o THRESHOLDS.yaml to write them to")
        if args.bag:
            raise ArgError("--learn and --bag: learn first, then monitor with --thresholds")
        spec = load_config(args.config)
        th = learn(spec, read_trace(args.learn, **_topics(args)), load_tuning(args.tuning), config=spec.source)
        th.save(args.output)
        out = {"thresholds": str(Path(args.output).resolve()), "learned_from": args.learn,
               "duration_s": th.learned_duration_s, "cusum_warn": th.cusum_warn, "cusum_error": th.cusum_error,
               "residual_warn": th.residual_warn, "residual_error": th.residual_error, "stuck_s": th.stuck_s}
        if args.json:
            print_json(out)
        else:
            print(f"furl-twin monitor: learned from {args.learn} ({th.learned_duration_s:.0f} s): fault CUSUM limits "
                  f"{th.cusum_warn:.0f}/{th.cusum_error:.0f}, residual CUSUM {th.residual_warn:.0f}/{th.residual_error:.0f}; "
                  f"wrote {out['thresholds']}")
        return 0
    if args.output:
        raise ArgError("-o: only with --learn")
    if not args.bag:
        return live(args)
    th = Thresholds.load(args.thresholds) if args.thresholds else None
    tuning = load_tuning(args.tuning)
    bags = expand_bags(args.bag)
    if len(bags) == 1 and not Path(args.bag[0]).is_dir():
        spec = load_config(args.config)
        s = run_trace(spec, read_trace(bags[0], **_topics(args)), th, tuning).summary()
        if args.json:
            print_json(s)
            return 0
        print(_line(s))
        for a in s["alarms"]:
            print(f"  {a['t_s']:9.2f} s  {a['level']:5s}  {a['code']}: {a['message']}")
        e = s["estimates"]
        print(f"  estimates: wind {e['wind_speed_mps']['mean']:.2f} m/s mean, thrust {e['thrust_n']['max']:.0f} N max, "
              f"tail hinge moment {e['tail_hinge_moment_nm']['max']:.0f} N·m max")
        return 0
    return _screen(args, bags)


def _screen(args, bags: list[Path]) -> int:
    from furl_twin.analysis.parallel import InProcess, LocalProcesses, cpu_count, make_executor

    load_config_check(args.config)
    if args.scheduler:
        ex = make_executor(scheduler=args.scheduler)
    elif args.workers == 1:
        ex = InProcess()
    else:
        ex = LocalProcesses(min(args.workers or cpu_count(), len(bags)))
    task = functools.partial(screen_one, args.config, args.thresholds, _topics(args), args.tuning)
    results: dict[int, dict] = {}

    def done(i: int, s: dict) -> None:
        results[i] = s
        if args.json:
            print_json(s)
        else:
            print(_line(s), flush=True)

    try:
        ex.run([functools.partial(task, str(b)) for b in bags], done)
    finally:
        ex.close()
    bad = sum("error" in s for s in results.values())
    if bad:
        print(f"furl-twin monitor: {bad} of {len(bags)} bag(s) could not be screened", file=sys.stderr)
    return 2 if bad else 0


def load_config_check(config: str | None) -> None:
    """Fail on a bad config once, here, rather than once per bag."""
    from furl_twin.io.config import load_config

    load_config(config)


# ---------------------------------------------------------------------------------- live
def make_core(config: str, thresholds: str, tuning: str | None = None):
    """The analysis core the node runs: the Monitor of a config (default: the paper turbine)."""
    from furl_twin.analysis.health import Thresholds
    from furl_twin.analysis.monitor import Monitor
    from furl_twin.io.config import load_config

    return Monitor(load_config(config or None), Thresholds.load(thresholds) if thresholds else None,
                   load_tuning(tuning))


def live(args) -> int:
    """The node furl_twin_monitor until Ctrl-C, SIGTERM or --duration (furl_twin.ros.entry.run_graph)."""
    from furl_twin import signals

    signals.install()  # from here on a stop is clean, also during the imports below
    from furl_twin.ros.entry import run_graph

    given = {"config": args.config or "", "thresholds": args.thresholds or "", "joints_topic": args.joints_topic,
             "wind_topic": args.wind_topic, "wind_type": args.wind_type, "wind_speed_topic": args.wind_speed_topic,
             "wind_direction_topic": args.wind_direction_topic, "yaw_joint": args.yaw_joint,
             "furl_joint": args.furl_joint}

    def make() -> list:
        from furl_twin.ros.monitor_node import MonitorNode

        return [MonitorNode(functools.partial(make_core, tuning=args.tuning), **given)]

    return run_graph("furl-twin monitor", make, ros_argv("furl-twin", args), duration_s=args.duration,
                     multi_threaded=False, realtime_priority=args.realtime_priority)


def ros_main(argv=None) -> int:
    """`ros2 run furl_twin monitor [--ros-args -p config:=... -p thresholds:=...]`: the node alone."""
    from furl_twin import signals

    signals.install()
    from furl_twin.ros.entry import run_graph

    def make() -> list:
        from furl_twin.ros.monitor_node import MonitorNode

        return [MonitorNode(make_core)]

    return run_graph("monitor", make, sys.argv if argv is None else argv, multi_threaded=False)
