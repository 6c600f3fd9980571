#!/usr/bin/env python3
"""MCAP container writers on one bag: the project's (io/bag/_mcapfile.py) against mcap.writer.Writer.

    python bench/bench_mcap_writer.py [--json] [--duration 3600] [--rate 100]

In one run: `furl-twin run --duration 3600 --rate 100 --out BAG.mcap` (the whole command, wall
clock), then the messages of that 3-topic bag written again, from the same serialized payloads,
(a) by BagWriter.write_rows (the project's container writer, as `run --out` uses it) and (b) by
mcap.writer.Writer one add_message per message (the library has no batch call), both with zstd
chunks of the project's chunk size, schemas, channels, rosbag2 metadata, summary and indexes.
Both files are read back and must hold every message. The rule of issue 11: use the library
unless it costs more than 2x the total time of `furl-twin run --out` for that bag.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from furl_twin import __version__  # noqa: E402
from furl_twin.io.bag import BagWriter, open_bag  # noqa: E402
from furl_twin.io.bag.writer import DEFAULT_CHUNK_SIZE  # noqa: E402


def run_out(path: Path, duration: float, rate: float) -> float:
    """Wall time of the whole `furl-twin run --out` command."""
    exe = Path(sys.executable).with_name("furl-twin")
    t0 = time.perf_counter()
    subprocess.run([str(exe), "run", "--duration", str(duration), "--rate", str(rate), "--out", str(path)],
                   check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def read_back(path: Path):
    """Topics with their schema, channel metadata, and (log times, publish times, payload rows)."""
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
        per: dict[int, tuple[list, list, list]] = {cid: ([], [], []) for cid in summary.channels}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            log, pub, data = per[channel.id]
            log.append(message.log_time)
            pub.append(message.publish_time)
            data.append(message.data)
    topics = []
    for cid, (log, pub, data) in per.items():
        channel = summary.channels[cid]
        schema = summary.schemas[channel.schema_id]
        rows = np.frombuffer(b"".join(data), dtype=np.uint8).reshape(len(data), -1)
        topics.append((channel, schema, np.array(log, dtype=np.int64), np.array(pub, dtype=np.int64), rows))
    return topics, metadata


def write_ours(path: Path, topics) -> float:
    """The project's writer, all topics' rows at once (write_run_bag's path)."""
    t0 = time.perf_counter()
    with BagWriter(path, compression="zstd") as w:
        for channel, schema, *_ in topics:
            w.add_topic(channel.topic, schema.name, channel.metadata["offered_qos_profiles"])
        log = topics[0][2]
        w.write_rows([c.topic for c, *_ in topics], log, [rows for *_, rows in topics], topics[0][3])
    return time.perf_counter() - t0


def write_library(path: Path, topics, metadata) -> float:
    """mcap.writer.Writer, one add_message per message in time order (same chunk size, zstd, full summary)."""
    t0 = time.perf_counter()
    with path.open("wb") as f:
        w = Writer(f, chunk_size=DEFAULT_CHUNK_SIZE, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library=f"furl_twin {__version__}")
        ids = []
        for channel, schema, *_ in topics:
            sid = w.register_schema(schema.name, schema.encoding, schema.data)
            ids.append(w.register_channel(channel.topic, "cdr", sid, dict(channel.metadata)))
        n = len(topics[0][2])
        payloads = [[r.tobytes() for r in rows] for *_, rows in topics]
        for i in range(n):
            for k, (_, _, log, pub, _) in enumerate(topics):
                w.add_message(ids[k], int(log[i]), payloads[k][i], int(pub[i]), i)
        for name, items in metadata:
            w.add_metadata(name, items)
        w.finish()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--rate", type=float, default=100.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        t_run = run_out(tmp / "run.mcap", args.duration, args.rate)
        topics, metadata = read_back(tmp / "run.mcap")
        if len({len(t[2]) for t in topics}) != 1 or any(not np.array_equal(t[2], topics[0][2]) for t in topics):
            raise SystemExit("the run bag's topics are not one message per step each")
        t_ours = write_ours(tmp / "ours.mcap", topics)
        t_lib = write_library(tmp / "library.mcap", topics, metadata)
        n = sum(len(t[2]) for t in topics)
        for name in ("ours.mcap", "library.mcap"):
            with open_bag(tmp / name) as b:
                got = sum(b.message_count(c.topic) for c, *_ in topics)
            if got != n:
                raise SystemExit(f"{name} holds {got} of {n} messages")
        sizes = {name: (tmp / name).stat().st_size for name in ("run.mcap", "ours.mcap", "library.mcap")}
    out = {
        "messages": n,
        "topics": [c.topic for c, *_ in topics],
        "furl_twin_run_out_s": round(t_run, 3),
        "ours_write_s": round(t_ours, 3),
        "mcap_writer_s": round(t_lib, 3),
        "library_over_ours": round(t_lib / t_ours, 1),
        "library_over_run_out": round(t_lib / t_run, 2),
        "sizes_bytes": sizes,
        "use_library": t_lib <= 2 * t_run,
        "loadavg": os.getloadavg(),
    }
    if args.json:
        print(json.dumps(out))
        return
    print(f"{n} messages on {', '.join(out['topics'])}")
    print(f"furl-twin run --out (whole command): {t_run:8.2f} s")
    print(f"project writer (write_rows):         {t_ours:8.2f} s   {sizes['ours.mcap'] / 1e6:.1f} MB")
    print(f"mcap.writer.Writer (add_message):    {t_lib:8.2f} s   {sizes['library.mcap'] / 1e6:.1f} MB")
    print(f"library / run --out = {t_lib / t_run:.2f} (rule: library unless > 2)  ->  "
          f"{'use mcap.writer.Writer' if out['use_library'] else 'keep the project writer'}")
    print(f"load average {out['loadavg']}")


if __name__ == "__main__":
    main()
