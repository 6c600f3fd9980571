"""`furl-twin bag recover IN OUT`: a complete copy of a bag whose writer died (cf. `ros2 bag reindex`)."""
from __future__ import annotations

import argparse

from furl_twin.cli.common import print_json

NAME = "bag"
ORDER = 45
HELP = "bag tools: recover a bag cut short (writer killed, disk full) into a complete copy"
DESCRIPTION = """bag recover IN OUT: read every intact record of IN (a .mcap file or a bag folder of split
.mcap files) and write them, in log-time order with their topics, definitions and QoS, to the new
complete bag OUT (.mcap: one file; else a bag folder). IN is never changed and OUT is never
overwritten. Prints how many messages per topic were kept, the log-time span and where IN was cut."""
EXAMPLES = (
    'furl-twin bag recover out/up.mcap out/up_recovered.mcap',
)



def add_arguments(p) -> None:
    sub = p.add_subparsers(dest="bag_command", metavar="TOOL", required=True)
    r = sub.add_parser("recover", help="write a complete copy of a bag cut short", allow_abbrev=False,
                       description="Write everything readable from IN to the new complete bag OUT.",
                       epilog="examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES),
                       formatter_class=argparse.RawTextHelpFormatter)
    r.add_argument("input", metavar="IN", help="bag cut short: .mcap file or bag folder")
    r.add_argument("output", metavar="OUT", help="new bag (.mcap file or bag folder); must not exist")
    r.add_argument("--json", action="store_true", help="print the result as one JSON object")


def run(args) -> int:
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
