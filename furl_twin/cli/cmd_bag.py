"""`furl-twin bag recover|info|play`: the rosbag2 verbs users reach for, without a ROS install.

`recover IN OUT`: a complete copy of a bag whose writer died (cf. `ros2 bag reindex`); `info BAG`:
its files, span and topics (cf. `ros2 bag info`); `play BAG`: its messages published at their
recorded timing (cf. `ros2 bag play`; furl_twin.ros.bag_player)."""
from __future__ import annotations

import argparse
import math
import sys

from furl_twin.cli.common import print_json

NAME = "bag"
ORDER = 45
HELP = "bag tools: info, play (as ros2 bag does), recover a bag cut short into a complete copy"
DESCRIPTION = """bag info BAG [--json]: files, storage, start, end, duration and per topic its type, messages and rate.
bag play BAG [--rate R] [--clock] [--loop] [--start S] [--delay S] [--topics T ...]
[--qos-profile-overrides-path FILE]: publish the bag's messages at their recorded timing (R times as
fast), /clock from the log times with --clock, from S seconds into it, each topic with the QoS its
recorded publishers agree on or FILE's (rosbag2's format); ends when played (or Ctrl-C).
bag recover IN OUT: read every intact record of IN (a .mcap file or a bag folder of split
.mcap files) and write them, in log-time order with their topics, definitions and QoS, to the new
complete bag OUT (.mcap: one file; else a bag folder). IN is never changed and OUT is never
overwritten. Prints how many messages per topic were kept, the log-time span and where IN was cut.

Bags: the project's MCAP and rosbag2's (.mcap, .db3, bag folders, split bags)."""
EXAMPLES = (
    "furl-twin bag info out/up.mcap --json",
    "furl-twin bag play bags/paper_field.mcap --rate 2 --clock",
    "furl-twin bag recover out/up.mcap out/up_recovered.mcap",
)


def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="bag_command", metavar="TOOL", required=True)
    r = sub.add_parser("recover", help="write a complete copy of a bag cut short", allow_abbrev=False,
                       description="Write everything readable from IN to the new complete bag OUT.",
                       epilog="examples:\n  " + EXAMPLES[2], formatter_class=argparse.RawTextHelpFormatter)
    r.add_argument("input", metavar="IN", help="bag cut short: .mcap file or bag folder")
    r.add_argument("output", metavar="OUT", help="new bag (.mcap file or bag folder); must not exist")
    r.add_argument("--json", action="store_true", help="print the result as one JSON object")
    i = sub.add_parser("info", help="a bag's files, span and topics", description="A bag's files, span and topics.",
                       allow_abbrev=False, epilog="examples:\n  " + EXAMPLES[0],
                       formatter_class=argparse.RawTextHelpFormatter)
    i.add_argument("bag", metavar="BAG", help=".mcap or .db3 file, or a bag folder")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    from furl_twin.cli.cmd_sim import add_ros_args
    from furl_twin.cli.common import finite_float, positive_float

    pl = sub.add_parser("play", help="publish a bag's messages at their recorded timing",
                        description="Publish a bag's messages at their recorded timing (ROS 2, loopback as configured).",
                        allow_abbrev=False, epilog="examples:\n  " + EXAMPLES[1],
                        formatter_class=argparse.RawTextHelpFormatter)
    pl.add_argument("bag", metavar="BAG", help=".mcap or .db3 file, or a bag folder")
    pl.add_argument("--rate", type=positive_float("--rate"), default=1.0, help="playback speed factor (default 1)")
    pl.add_argument("--clock", action="store_true", help="also publish /clock with the messages' log times")
    pl.add_argument("--loop", action="store_true", help="play again from the start when done (until Ctrl-C)")
    pl.add_argument("--start", type=finite_float("--start", lo=0.0), default=0.0, metavar="SECONDS",
                    help="start this far into the bag (default 0)")
    pl.add_argument("--delay", type=finite_float("--delay", lo=0.0), default=0.0, metavar="SECONDS",
                    help="wait this long before each pass, for subscribers to connect (default 0)")
    pl.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    pl.add_argument("--qos-profile-overrides-path", metavar="FILE",
                    help="YAML of topic -> QoS policies (history, depth, reliability, durability, deadline, lifespan, "
                         "liveliness, liveliness_lease_duration: as ros2 bag play's) offered instead of the recorded ones")
    add_ros_args(pl)


def run(args) -> int:
    if args.bag_command == "info":
        return info(args)
    if args.bag_command == "play":
        return play(args)
    from pathlib import Path

    from furl_twin.cli.common import ArgError
    from furl_twin.io.bag import recover

    if Path(args.output).exists():
        raise ArgError(f"{args.output}: exists; recover writes a new bag and never overwrites")
    if Path(args.output).resolve() == Path(args.input).resolve():
        raise ArgError("OUT must differ from IN")
    r = recover(args.input, args.output)
    span = (r.end_time_ns - r.start_time_ns) / 1e9 if r.message_count else 0.0
    summary = {"input": args.input, "output": str(r.path), "messages": r.message_count, "topics": r.topics,
               "input_complete": r.complete, "covers_s": span,
               "end_log_time_s": r.end_time_ns / 1e9 if r.message_count else None,
               "bytes_read": r.bytes_read, "file_bytes": r.file_bytes, "notes": r.notes}
    if args.json:
        print_json(summary)
        return 0
    state = "was complete" if r.complete else f"was cut short ({'; '.join(r.notes) or 'no summary'})"
    print(f"furl-twin bag recover: {args.input} {state}; wrote {r.path}: {r.message_count} messages over {span:.3f} s "
          f"({r.bytes_read} of {r.file_bytes} bytes read)")
    for topic, n in sorted(r.topics.items()):
        print(f"  {topic}: {n}")
    return 0


def bag_info(path: str) -> dict:
    """Files, storage, span and topics of a bag (any form open_bag reads)."""
    from pathlib import Path

    from furl_twin.io.bag import open_bag

    with open_bag(path) as bag:
        topics = bag.topics()
        rows, first, last, total = [], math.inf, -math.inf, 0
        for name, msgtype in topics.items():
            log = [t for t, _ in bag.raw(name)]
            n = len(log)
            total += n
            if n:
                first, last = min(first, log[0]), max(last, log[-1])
            span = (log[-1] - log[0]) / 1e9 if n > 1 else 0.0
            rows.append({"name": name, "type": msgtype, "messages": n,
                         "rate_hz": (n - 1) / span if span > 0 else None})
        files = [str(f) for f in bag.files]
        recovered = bag.recovered_info()
    storage = sorted({Path(f).suffix.lstrip(".") or "folder" for f in files})
    dur = (last - first) / 1e9 if total else 0.0
    return {"bag": str(path), "files": files, "storage": storage, "messages": total,
            "start_ns": int(first) if total else None, "end_ns": int(last) if total else None,
            "duration_s": dur, "topics": rows, "recovered": recovered}


def info(args) -> int:
    from furl_twin.wind.fieldlog import epoch_text

    s = bag_info(args.bag)
    if args.json:
        print_json(s)
        return 0
    print(f"bag {s['bag']}: {s['messages']} messages over {s['duration_s']:.3f} s in {len(s['files'])} "
          f"{'/'.join(s['storage'])} file(s)")
    if s["messages"]:
        print(f"  start {epoch_text(s['start_ns'] / 1e9)}  end {epoch_text(s['end_ns'] / 1e9)}")
    for r in s["topics"]:
        rate = f"{r['rate_hz']:.2f} Hz" if r["rate_hz"] else "-"
        print(f"  {r['name']}  [{r['type']}]  {r['messages']} messages, {rate}")
    if s["recovered"]:
        print("  cut short (its writer did not close it): read as far as it is intact; furl-twin bag recover copies it")
    return 0


def read_qos_overrides(path: str) -> dict:
    """The offers of a --qos-profile-overrides-path file (rosbag2's format), read and checked strictly."""
    from furl_twin.errors import ConfigError
    from furl_twin.io.bag.qos import overrides
    from furl_twin.io.config import parse_yaml
    from furl_twin.io.textfile import read_text

    where = f"QoS overrides {path}"
    return overrides(parse_yaml(read_text(path, ConfigError, "QoS override file", 1_000_000, shown=where), path), where)


def play(args) -> int:
    """The bag player node until it has played (or Ctrl-C / SIGTERM)."""
    from furl_twin import signals
    from furl_twin.io.bag.qos import describe

    overrides = read_qos_overrides(args.qos_profile_overrides_path) if args.qos_profile_overrides_path else {}
    signals.install()
    from furl_twin.cli.cmd_sim import ros_argv
    from furl_twin.ros.entry import run_graph

    def make() -> list:
        from furl_twin.ros.bag_player import BagPlayer

        p = BagPlayer(args.bag, rate=args.rate, clock=args.clock, loop=args.loop, start_s=args.start,
                      delay_s=args.delay, topics=args.topics, qos_overrides=overrides)
        print(f"furl-twin bag play: playing {args.bag}: {p.message_count} messages on {len(p.pubs)} topic(s) "
              f"at {args.rate:g}x", flush=True)
        for t, (offer, why) in p.qos.items():
            said = {None: " (as recorded)", "override": " (override)"}.get(why, "")
            print(f"  {t}: {describe(offer)}{said}", flush=True)
        return [p]

    def done(nodes: list) -> int:
        for n in nodes:
            n.join()
            print(f"furl-twin bag play: published {n.published} messages in {n.passes} pass(es)", flush=True)
            if n.error:
                print(f"furl-twin bag play: {n.error}", file=sys.stderr, flush=True)
                return 2
        return 0

    return run_graph("furl-twin bag play", make, ros_argv("furl-twin", args), multi_threaded=False, on_done=done)
