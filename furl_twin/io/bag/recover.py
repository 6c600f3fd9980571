"""Repair bags whose writer died: keep every message that reached the disk, write a complete bag.

A writer killed between flushes leaves an MCAP file without summary and footer, possibly ending in
a half-written chunk. :func:`recover` reads all intact records of such a file (or of every
``.mcap`` file of a bag directory) and writes them, in log-time order, to a new complete bag.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from furl_twin.errors import BagError
from furl_twin.io.bag import qos
from furl_twin.io.bag._mcapfile import MAGIC, salvage
from furl_twin.io.bag.writer import BagWriter


@dataclass
class RecoveryReport:
    """What :func:`recover` wrote: where, how many messages per topic, and what stopped the scan."""

    path: Path
    message_count: int
    topics: dict[str, int] = field(default_factory=dict)
    complete: bool = True
    notes: list[str] = field(default_factory=list)
    start_time_ns: int = 0  # log-time span of the messages written
    end_time_ns: int = 0
    bytes_read: int = 0  # bytes of the input scanned up to where the salvage stopped
    file_bytes: int = 0  # bytes of the input


def is_complete_mcap(path: Path) -> bool:
    """True when ``path`` ends with an MCAP footer and magic (its writer closed it)."""
    try:
        with open(path, "rb") as f:
            size = f.seek(0, 2)
            if size < 2 * len(MAGIC) + 29:
                return False
            f.seek(size - 37)
            tail = f.read(37)
    except OSError:
        return False
    return tail[-8:] == MAGIC and tail[0] == 0x02


def _index(path: Path) -> tuple[int, str]:
    m = re.search(r"_(\d+)$", path.stem)
    return (int(m.group(1)) if m else -1, path.name)


def mcap_files(folder: Path) -> list[Path]:
    """The ``.mcap`` files of a bag directory in split order (``NAME_0``, ``NAME_1``, ...)."""
    return sorted((p for p in folder.glob("*.mcap") if p.is_file()), key=_index)


def recover(path_in: str | Path, path_out: str | Path, **writer_options: object) -> RecoveryReport:
    """Write everything readable from ``path_in`` (a ``.mcap`` file or bag directory) to a new bag ``path_out``.

    ``path_out`` follows :class:`BagWriter` (``.mcap``: one file; else a bag directory) and must
    not exist. Topics, definitions, type hashes and QoS are kept; messages are written in log-time
    order with their original log and publish times.
    """
    src = Path(path_in)
    if not src.exists():
        raise BagError(f"bag {src} does not exist")
    if not (src.is_dir() or src.is_file()):
        raise BagError(f"bag {src} is not a regular file or a folder (a FIFO, socket or device); nothing to recover")
    out = Path(path_out).expanduser().resolve()
    if src.is_dir() and (out == src.resolve() or src.resolve() in out.parents):
        raise BagError(f"{path_out} lies inside the bag folder {src}; write the recovered bag elsewhere")
    files = mcap_files(src) if src.is_dir() else [src]
    if not files:
        raise BagError(f"bag folder {src} holds no .mcap file to recover")
    found, unusable, read_bytes = [], [], []
    for f in files:
        s = salvage(f)
        if not s.profile and not s.messages and s.reason:
            unusable.append(f"{f.name}: not an MCAP file ({s.reason})")
        else:
            found.append((f, s))
        report_bytes = (s.stopped_at if not s.complete else f.stat().st_size, f.stat().st_size)
        read_bytes.append(report_bytes)
    if not found:
        raise BagError(f"{files[0] if len(files) == 1 else src} is not an MCAP file ({unusable[0].split('(', 1)[1]}")
    options = {"flush_period_s": None, **writer_options}
    report = RecoveryReport(Path(path_out), 0, notes=unusable, bytes_read=sum(b for b, _ in read_bytes),
                            file_bytes=sum(t for _, t in read_bytes))
    if unusable:
        report.complete = False
    with BagWriter(path_out, **options) as w:  # type: ignore[arg-type]
        messages = []
        for f, s in found:
            if not s.complete:
                report.complete = False
                report.notes.append(f"{f.name}: {s.reason or 'no summary'}")
            topic_of = {}
            for cid, ch in sorted(s.channels.items()):
                schema = s.schemas.get(ch.schema_id)
                if schema is None:
                    report.notes.append(f"{f.name}: channel {ch.topic} has no schema; skipped")
                    continue
                try:
                    profiles = qos.normalize(ch.metadata.get("offered_qos_profiles", ""))
                except BagError:
                    profiles = None
                w.add_topic(
                    ch.topic,
                    schema.name,
                    profiles,
                    msgdef=schema.data.decode("utf-8", errors="replace"),
                    type_hash=ch.metadata.get("topic_type_hash", ""),
                    schema_encoding=schema.encoding or "ros2msg",
                )
                topic_of[cid] = ch.topic
                report.topics.setdefault(ch.topic, 0)
            for cid, _seq, log, pub, data in s.messages:
                topic = topic_of.get(cid)
                if topic is not None:
                    messages.append((log, len(messages), topic, pub, data))
        messages.sort(key=lambda m: (m[0], m[1]))
        for log, _, topic, pub, data in messages:
            w.write_raw(topic, data, log, pub)
            report.topics[topic] = report.topics.get(topic, 0) + 1
        report.message_count = len(messages)
        if messages:
            report.start_time_ns, report.end_time_ns = messages[0][0], messages[-1][0]
    return report
