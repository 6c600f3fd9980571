"""Low-level MCAP v0 file writing and salvage scanning (https://mcap.dev/spec).

:class:`McapFile` writes one indexed, chunked MCAP file: header, schema and channel records in the
data section, messages in (optionally zstd-compressed) chunks each followed by its message
indexes, metadata records, then DataEnd, the summary (schemas, channels, statistics, chunk and
metadata indexes, summary offsets) and the footer. Whole trajectories go in through
:meth:`McapFile.write_rows`, which lays out many fixed-length messages with numpy at once.

:func:`salvage` reads a file record by record and keeps everything up to the first truncated or
corrupt record, which is what is left of a file whose writer was killed.
"""

from __future__ import annotations

import contextlib
import mmap
import os
import struct
import zlib
from array import array
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import zstandard

from furl_twin.errors import BagError

MAGIC = b"\x89MCAP0\r\n"

OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_STATISTICS = 0x0B
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<BQHIQQ")
_MSG_FIELDS = struct.Struct("<HIQQ")
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
MSG_HEADER_SIZE = _MSG.size  # 31 bytes before the payload


def _str(text: str) -> bytes:
    data = text.encode("utf-8")
    return _U32.pack(len(data)) + data


def _bytes(data: bytes) -> bytes:
    return _U32.pack(len(data)) + data


def _strmap(items: Mapping[str, str]) -> bytes:
    body = b"".join(_str(k) + _str(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


def record(op: int, body: bytes) -> bytes:
    """One MCAP record: opcode, u64 length, body."""
    return _REC.pack(op, len(body)) + body


@dataclass
class Schema:
    """An MCAP Schema record (the rosbag2 message definition of one type)."""

    id: int
    name: str
    encoding: str
    data: bytes

    def body(self) -> bytes:
        return _U16.pack(self.id) + _str(self.name) + _str(self.encoding) + _bytes(self.data)


@dataclass
class Channel:
    """An MCAP Channel record (one topic, its schema, encoding and metadata)."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]

    def body(self) -> bytes:
        return _U16.pack(self.id) + _U16.pack(self.schema_id) + _str(self.topic) + _str(self.message_encoding) + _strmap(self.metadata)


class McapFile:
    """One MCAP file being written; the caller decides what goes in it (see BagWriter)."""

    def __init__(
        self,
        path: Path,
        *,
        profile: str,
        library: str,
        chunk_size: int,
        compression: str | None,
        compression_level: int = 1,
    ) -> None:
        self.path = path
        self._f = open(path, "xb")  # noqa: SIM115 - closed in close()
        self._pos = 0
        self._crc = 0
        self.chunk_size = int(chunk_size)
        self.compression = compression or ""
        self._zstd = zstandard.ZstdCompressor(level=compression_level) if self.compression == "zstd" else None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self._chunk = bytearray()
        self._index: dict[int, array] = {}
        self._chunk_start = 2**64 - 1
        self._chunk_end = 0
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self.message_count = 0
        self.channel_counts: dict[int, int] = {}
        self.start_time = 2**64 - 1
        self.end_time = 0
        self.chunk_count = 0
        self.metadata_count = 0
        self._summary_size = 0
        self.closed = False
        self._write(MAGIC + record(OP_HEADER, _str(profile) + _str(library)))

    # ------------------------------------------------------------------ plumbing

    def _write(self, data: bytes | bytearray | memoryview) -> None:
        self._f.write(data)
        self._pos += len(data)
        self._crc = zlib.crc32(data, self._crc)

    @property
    def size(self) -> int:
        """Bytes the file would have if closed now: on disk, the open chunk (uncompressed) and the summary."""
        open_chunk = len(self._chunk) + sum(15 + 8 * len(idx) for idx in self._index.values()) + 100
        return self._pos + open_chunk + self._summary_size + 300  # + statistics, offsets, footer

    # ------------------------------------------------------------------ records

    def add_schema(self, schema: Schema) -> None:
        self.schemas[schema.id] = schema
        rec = record(OP_SCHEMA, schema.body())
        self._summary_size += len(rec)
        self._write(rec)

    def add_channel(self, channel: Channel) -> None:
        self.channels[channel.id] = channel
        self.channel_counts.setdefault(channel.id, 0)
        rec = record(OP_CHANNEL, channel.body())
        self._summary_size += len(rec)
        self._write(rec)

    def write_message(self, channel_id: int, sequence: int, log_time: int, publish_time: int, data: bytes) -> None:
        """Append one message to the open chunk; the chunk closes itself once it reaches chunk_size."""
        chunk = self._chunk
        offset = len(chunk)
        chunk += _MSG.pack(OP_MESSAGE, 22 + len(data), channel_id, sequence, log_time, publish_time)
        chunk += data
        idx = self._index.get(channel_id)
        if idx is None:
            idx = self._index[channel_id] = array("Q")
        idx.append(log_time)
        idx.append(offset)
        if log_time < self._chunk_start:
            self._chunk_start = log_time
        if log_time > self._chunk_end:
            self._chunk_end = log_time
        if len(chunk) >= self.chunk_size:
            self.close_chunk()

    def write_rows(
        self,
        channel_ids: Sequence[int],
        sequences: Sequence[int],
        log_time: np.ndarray,
        publish_time: np.ndarray,
        payloads: Sequence[np.ndarray],
    ) -> None:
        """Write N time steps at once, each one message per channel, in time order.

        ``payloads[k]`` is an ``(N, L_k)`` uint8 array of fixed-length CDR messages for
        ``channel_ids[k]``, whose sequence numbers start at ``sequences[k]``. The open chunk is
        closed first; then each block of rows up to ``chunk_size`` becomes one chunk.
        """
        n = len(log_time)
        if n == 0:
            return
        self.close_chunk()
        widths = [MSG_HEADER_SIZE + p.shape[1] for p in payloads]
        starts = np.concatenate([[0], np.cumsum(widths)[:-1]]).astype(np.int64)
        row = int(sum(widths))
        rows = np.empty((n, row), dtype=np.uint8)
        log = np.asarray(log_time, dtype=np.uint64)
        pub = np.asarray(publish_time, dtype=np.uint64)
        for cid, seq0, start, payload in zip(channel_ids, sequences, starts, payloads):
            s = int(start)
            rows[:, s] = OP_MESSAGE
            rows[:, s + 1 : s + 9].view("<u8")[:, 0] = 22 + payload.shape[1]
            rows[:, s + 9 : s + 11].view("<u2")[:, 0] = cid
            rows[:, s + 11 : s + 15].view("<u4")[:, 0] = (seq0 + np.arange(n, dtype=np.int64)) & 0xFFFFFFFF
            rows[:, s + 15 : s + 23].view("<u8")[:, 0] = log
            rows[:, s + 23 : s + 31].view("<u8")[:, 0] = pub
            rows[:, s + 31 : s + 31 + payload.shape[1]] = payload
        per_chunk = max(1, self.chunk_size // row)
        for a in range(0, n, per_chunk):
            b = min(n, a + per_chunk)
            block = rows[a:b]
            offsets = np.arange(b - a, dtype=np.uint64) * np.uint64(row)
            index = {}
            for cid, start in zip(channel_ids, starts):
                pairs = np.empty((b - a, 2), dtype="<u8")
                pairs[:, 0] = log[a:b]
                pairs[:, 1] = offsets + np.uint64(start)
                index[cid] = pairs.tobytes()
            counts = {cid: b - a for cid in channel_ids}
            self._emit_chunk(block.tobytes(), int(log[a:b].min()), int(log[a:b].max()), index, counts)

    def close_chunk(self) -> None:
        """Compress and write the open chunk and its message indexes (nothing when it holds no message)."""
        if not self._index:
            return
        index = {cid: idx.tobytes() for cid, idx in self._index.items()}
        counts = {cid: len(idx) // 2 for cid, idx in self._index.items()}
        data = bytes(self._chunk)
        start, end = self._chunk_start, self._chunk_end
        self._chunk = bytearray()
        self._index = {}
        self._chunk_start, self._chunk_end = 2**64 - 1, 0
        self._emit_chunk(data, start, end, index, counts)

    def _emit_chunk(
        self, data: bytes, start: int, end: int, index: dict[int, bytes], counts: dict[int, int]
    ) -> None:
        compressed = self._zstd.compress(data) if self._zstd is not None else data
        body = (
            struct.pack("<QQQI", start, end, len(data), zlib.crc32(data))
            + _str(self.compression)
            + _U64.pack(len(compressed))
        )
        chunk_start = self._pos
        self._write(_REC.pack(OP_CHUNK, len(body) + len(compressed)))
        self._write(body)
        self._write(compressed)
        chunk_length = self._pos - chunk_start
        offsets = {}
        index_start = self._pos
        for cid in sorted(index):
            offsets[cid] = self._pos
            self._write(record(OP_MESSAGE_INDEX, _U16.pack(cid) + _bytes(index[cid])))
        offset_map = b"".join(_U16.pack(c) + _U64.pack(o) for c, o in offsets.items())
        self._chunk_indexes.append(
            struct.pack("<QQQQ", start, end, chunk_start, chunk_length)
            + _U32.pack(len(offset_map))
            + offset_map
            + _U64.pack(self._pos - index_start)
            + _str(self.compression)
            + struct.pack("<QQ", len(compressed), len(data))
        )
        self._summary_size += 9 + len(self._chunk_indexes[-1])
        self.chunk_count += 1
        for cid, count in counts.items():
            self.channel_counts[cid] = self.channel_counts.get(cid, 0) + count
            self.message_count += count
        self.start_time = min(self.start_time, start)
        self.end_time = max(self.end_time, end)

    def add_metadata(self, name: str, items: Mapping[str, str]) -> None:
        """A Metadata record (after closing the open chunk, since metadata lives outside chunks)."""
        self.close_chunk()
        start = self._pos
        self._write(record(OP_METADATA, _str(name) + _strmap(items)))
        self._metadata_indexes.append(struct.pack("<QQ", start, self._pos - start) + _str(name))
        self.metadata_count += 1

    def flush(self, sync: bool = False) -> None:
        """Close the open chunk and hand everything to the OS (``sync`` also fsyncs to the disk)."""
        self.close_chunk()
        self._f.flush()
        if sync:
            os.fsync(self._f.fileno())

    # ------------------------------------------------------------------ summary

    def close(self) -> None:
        """Write DataEnd, the summary section and the footer, then close the file."""
        if self.closed:
            return
        self.close_chunk()
        self._write(record(OP_DATA_END, _U32.pack(self._crc)))
        summary_start = self._pos
        groups: list[tuple[int, int, int]] = []
        out = bytearray()

        def group(op: int, bodies: list[bytes]) -> None:
            if not bodies:
                return
            start = summary_start + len(out)
            for body in bodies:
                out.extend(record(op, body))
            groups.append((op, start, summary_start + len(out) - start))

        group(OP_SCHEMA, [s.body() for s in self.schemas.values()])
        group(OP_CHANNEL, [c.body() for c in self.channels.values()])
        counts = b"".join(_U16.pack(c) + _U64.pack(n) for c, n in sorted(self.channel_counts.items()))
        has = self.message_count > 0
        group(
            OP_STATISTICS,
            [
                struct.pack(
                    "<QHIIIIQQ",
                    self.message_count,
                    len(self.schemas),
                    len(self.channels),
                    0,
                    self.metadata_count,
                    self.chunk_count,
                    self.start_time if has else 0,
                    self.end_time if has else 0,
                )
                + _U32.pack(len(counts))
                + counts
            ],
        )
        group(OP_CHUNK_INDEX, self._chunk_indexes)
        group(OP_METADATA_INDEX, self._metadata_indexes)
        offsets_start = summary_start + len(out)
        for op, start, length in groups:
            out.extend(record(OP_SUMMARY_OFFSET, struct.pack("<BQQ", op, start, length)))
        footer_head = _REC.pack(OP_FOOTER, 20) + struct.pack("<QQ", summary_start, offsets_start)
        crc = zlib.crc32(footer_head, zlib.crc32(out))
        self._f.write(out)
        self._f.write(footer_head + _U32.pack(crc) + MAGIC)
        self._f.close()
        self.closed = True

    def abandon(self) -> None:
        """Close the file handle without a summary (used when writing failed). The buffered bytes
        may fail to be written too (a full disk): the handle is released all the same."""
        if not self.closed:
            with contextlib.suppress(OSError):
                self._f.close()
            self.closed = True


# ---------------------------------------------------------------------- salvage


@dataclass
class Salvage:
    """What :func:`salvage` could read from a possibly truncated MCAP file."""

    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[tuple[int, int, int, int, bytes]] = field(default_factory=list)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    complete: bool = False
    stopped_at: int = 0
    reason: str = ""


class _Truncated(Exception):
    pass


def _read_str(buf: memoryview | bytes, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise _Truncated
    return bytes(buf[pos + 4 : end]).decode("utf-8"), end


def _read_map(buf: memoryview | bytes, pos: int) -> tuple[dict[str, str], int]:
    (n,) = _U32.unpack_from(buf, pos)
    end = pos + 4 + n
    out = {}
    p = pos + 4
    while p < end:
        k, p = _read_str(buf, p)
        v, p = _read_str(buf, p)
        out[k] = v
    return out, end


def _records(buf: memoryview, pos: int, end: int) -> Iterator[tuple[int, int, int]]:
    """(opcode, body_start, body_end) of each complete record in buf[pos:end]."""
    while pos < end:
        if pos + 9 > end:
            raise _Truncated
        op, length = _REC.unpack_from(buf, pos)
        body = pos + 9
        if body + length > end:
            raise _Truncated
        yield op, body, body + length
        pos = body + length


MAX_CHUNK_BYTES = 512 * 1024 * 1024  # largest decompressed chunk any reader accepts


class ChunkBomb(ValueError):
    """A chunk whose declared or actual decompressed size is beyond what may be read."""


def decompress_chunk(compression: str, data: bytes | memoryview, size: int) -> bytes:
    """A chunk's records, decompressed to at most its declared `size` (<= MAX_CHUNK_BYTES) bytes.

    A chunk that declares more than MAX_CHUNK_BYTES, or whose data inflates beyond what it declares,
    raises ChunkBomb before the excess is produced; damaged data raises ValueError."""
    if size > MAX_CHUNK_BYTES:
        raise ChunkBomb(f"a chunk declares {size} decompressed bytes, more than the {MAX_CHUNK_BYTES} allowed")
    if compression == "":
        return bytes(data)
    if compression == "zstd":
        try:
            with zstandard.ZstdDecompressor().stream_reader(bytes(data), read_across_frames=True) as r:
                out = r.read(size + 1)
                while len(out) <= size:
                    more = r.read(size + 1 - len(out))
                    if not more:
                        break
                    out += more
        except zstandard.ZstdError as exc:
            raise ValueError(f"damaged zstd chunk: {exc}") from None
    elif compression == "lz4":
        import lz4.frame

        try:
            out = lz4.frame.LZ4FrameDecompressor().decompress(bytes(data), max_length=size + 1)
        except RuntimeError as exc:
            raise ValueError(f"damaged lz4 chunk: {exc}") from None
    else:
        raise ValueError(f"unknown chunk compression {compression[:20]!r}")
    if len(out) > size:
        raise ChunkBomb(f"a {compression} chunk of {len(data)} bytes inflates beyond the {size} bytes it declares")
    return out


def _decompress(compression: str, data: bytes | memoryview, size: int) -> bytes:
    return decompress_chunk(compression, data, size)


def salvage(path: Path) -> Salvage:
    """Read every complete, intact record of an MCAP file, stopping at the first damaged one."""
    out = Salvage()
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        if size < len(MAGIC) or f.seek(0) != 0 or f.read(len(MAGIC)) != MAGIC:
            out.reason = "no MCAP magic at the start"
            return out
        refused = ""
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            buf = memoryview(mm)
            try:
                _salvage_into(out, buf, len(MAGIC), size)
            except (ChunkBomb, MemoryError, OverflowError) as exc:
                refused = str(exc) or type(exc).__name__
            finally:
                buf.release()
    if refused:
        raise BagError(f"{path}: {refused}")
    return out


def _salvage_into(out: Salvage, buf: memoryview, pos: int, size: int) -> None:
    out.stopped_at = pos
    try:
        for op, a, b in _records(buf, pos, size):
            if op == OP_HEADER:
                out.profile, p = _read_str(buf, a)
                out.library, _ = _read_str(buf, p)
            elif op in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
                _salvage_record(out, out.messages, op, buf, a, b)
            elif op == OP_CHUNK:
                _salvage_chunk(out, buf, a, b)
            elif op == OP_METADATA:
                name, p = _read_str(buf, a)
                meta, _ = _read_map(buf, p)
                out.metadata.append((name, meta))
            elif op == OP_DATA_END:
                out.complete = True
                out.stopped_at = b
                return
            out.stopped_at = b
    except _Truncated:
        out.reason = f"truncated record at byte {out.stopped_at}"
    except ChunkBomb:
        raise
    except (struct.error, ValueError, zstandard.ZstdError, UnicodeDecodeError) as exc:
        out.reason = f"damaged record at byte {out.stopped_at}: {exc}"


def _salvage_chunk(out: Salvage, buf: memoryview, a: int, b: int) -> None:
    _, _, usize, crc = struct.unpack_from("<QQQI", buf, a)
    compression, p = _read_str(buf, a + 28)
    (csize,) = _U64.unpack_from(buf, p)
    if p + 8 + csize > b:
        raise _Truncated
    data = _decompress(compression, bytes(buf[p + 8 : p + 8 + csize]), usize)
    if len(data) != usize or (crc and zlib.crc32(data) != crc):
        raise ValueError("chunk checksum or size mismatch")
    inner = memoryview(data)
    found: list = []
    for op, x, y in _records(inner, 0, len(data)):
        _salvage_record(out, found, op, inner, x, y)
    out.messages.extend(found)


def _salvage_record(out: Salvage, messages: list, op: int, buf: memoryview, a: int, b: int) -> None:
    """A schema, channel or message record (at file level or inside a chunk) into `out` / `messages`."""
    if op == OP_MESSAGE:
        cid, seq, log, pub = _MSG_FIELDS.unpack_from(buf, a)
        messages.append((cid, seq, log, pub, bytes(buf[a + 22 : b])))
    elif op == OP_SCHEMA:
        (sid,) = _U16.unpack_from(buf, a)
        name, p = _read_str(buf, a + 2)
        enc, p = _read_str(buf, p)
        (n,) = _U32.unpack_from(buf, p)
        out.schemas[sid] = Schema(sid, name, enc, bytes(buf[p + 4 : p + 4 + n]))
    elif op == OP_CHANNEL:
        cid, sid = struct.unpack_from("<HH", buf, a)
        topic, p = _read_str(buf, a + 4)
        enc, p = _read_str(buf, p)
        meta, _ = _read_map(buf, p)
        out.channels[cid] = Channel(cid, sid, topic, enc, meta)
