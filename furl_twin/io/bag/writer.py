"""rosbag2-compatible MCAP bag writing without ROS: :class:`BagWriter` and :func:`write_run_bag`.

The files follow what rosbag2's MCAP storage (Kilted) writes: profile ``ros2``, one ``ros2msg``
schema per type (rosbag2's concatenated definition), one ``cdr`` channel per topic with
``offered_qos_profiles`` and ``topic_type_hash`` metadata, messages with log and publish time in
chunks, and a ``rosbag2`` metadata record (``serialized_metadata``: bag metadata version 9).

A path ending in ``.mcap`` is written as that one bare file. Any other path becomes a rosbag2 bag
directory ``NAME/NAME_0.mcap`` (``NAME_1.mcap``, ... when split by size or duration) with a
``metadata.yaml``, rewritten at every split and at close. Nothing is ever overwritten.

Durability: messages sit in memory until their chunk is closed. A chunk closes when it reaches
``chunk_size``, on :meth:`BagWriter.flush`, and on its own from the write calls once
``flush_period_s`` has passed since the last flush; each close hands the chunk to the OS, so a
writer killed by SIGKILL loses at most the last period. Such a file has no summary: read it with
:func:`furl_twin.io.bag.open_bag` (which salvages it) or repair it with
:func:`furl_twin.io.bag.recover`.
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from furl_twin import __version__
from furl_twin.errors import BagError
from furl_twin.io.bag import cdr, layout, msgdefs, qos
from furl_twin.io.bag._mcapfile import Channel, McapFile, Schema
from furl_twin.io.bag.yamlout import dump

#: rosbag2's default MCAP chunk size.
DEFAULT_CHUNK_SIZE = 786432
METADATA_VERSION = 9
ROS_DISTRO = "kilted"
_NO_START = 2**63 - 1


@dataclass
class _Topic:
    name: str
    msgtype: str
    channel_id: int
    schema_id: int
    msgdef: str
    type_hash: str
    profiles: list[dict[str, Any]]
    schema_encoding: str = "ros2msg"
    sequence: int = 0
    count: int = 0
    store: Any = None

    @property
    def metadata(self) -> dict[str, str]:
        return {"offered_qos_profiles": qos.to_yaml(self.profiles), "topic_type_hash": self.type_hash}


@dataclass
class _FileStats:
    path: str
    start: int = _NO_START
    end: int = 0
    count: int = 0
    counts: dict[int, int] = field(default_factory=dict)

    def add(self, channel_id: int, n: int, t0: int, t1: int) -> None:
        self.count += n
        self.counts[channel_id] = self.counts.get(channel_id, 0) + n
        self.start = min(self.start, t0)
        self.end = max(self.end, t1)

    def info(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "starting_time": {"nanoseconds_since_epoch": self.start if self.count else _NO_START},
            "duration": {"nanoseconds": self.end - self.start if self.count else 0},
            "message_count": self.count,
        }


def _locked(method: Any) -> Any:
    """Serialise a BagWriter method: a recorder may flush from a timer while callbacks write."""

    @functools.wraps(method)
    def wrapper(self: BagWriter, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)

    return wrapper


def _positive(name: str, value: Any, *, integer: bool = False) -> Any:
    if value is None:
        return None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
    if not ok or (integer and int(value) != value):
        kind = "a positive integer" if integer else "a positive number"
        raise BagError(f"BagWriter {name} must be {kind} or None, not {value!r}")
    return int(value) if integer else float(value)


class BagWriter:
    """Write a rosbag2-compatible MCAP bag (bare ``.mcap`` file or bag directory); see the module doc.

    ``BagWriter(path, *, chunk_size=786432, compression='zstd', compression_level=1,
    flush_period_s=1.0, split_size_bytes=None, split_duration_s=None, custom_data=None)``;
    ``compression`` is ``'zstd'`` or None, ``flush_period_s=None`` turns the automatic flush off,
    splitting needs a directory path. Use as a context manager or call :meth:`close`.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str | None = "zstd",
        compression_level: int = 1,
        flush_period_s: float | None = 1.0,
        split_size_bytes: int | None = None,
        split_duration_s: float | None = None,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        self.chunk_size = _positive("chunk_size", chunk_size, integer=True)
        if compression not in ("zstd", None, ""):
            raise BagError(f"BagWriter compression must be 'zstd' or None, not {compression!r}")
        self.compression = compression or None
        self.compression_level = int(compression_level)
        self.flush_period_s = _positive("flush_period_s", flush_period_s)
        self.split_size_bytes = _positive("split_size_bytes", split_size_bytes, integer=True)
        split_s = _positive("split_duration_s", split_duration_s)
        self._split_ns = None if split_s is None else int(round(split_s * 1e9))
        self.custom_data = dict(custom_data) if custom_data else None
        self.is_directory = self.path.suffix != ".mcap"
        if not self.is_directory and (self.split_size_bytes or self._split_ns):
            raise BagError(
                f"bag {self.path}: splitting writes a bag directory; give a path without the .mcap suffix"
            )
        if self.path.exists() or self.path.is_symlink():
            raise BagError(f"bag {self.path} already exists; refusing to overwrite it")
        if not self.path.parent.is_dir():
            raise BagError(f"bag {self.path}: folder {self.path.parent} does not exist")
        if self.is_directory:
            try:
                self.path.mkdir()
            except OSError as exc:
                raise BagError(f"bag {self.path}: cannot create the bag directory: {exc.strerror}") from None
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._files: list[_FileStats] = []
        self._file: McapFile | None = None
        self._stats: _FileStats | None = None
        self._last_flush = time.monotonic()
        self._tail = 0
        self._lock = threading.RLock()
        self.closed = False
        self._open_file()

    # ------------------------------------------------------------------ files

    @property
    def files(self) -> list[Path]:
        """The MCAP files written so far (one for a bare bag)."""
        base = self.path if self.is_directory else self.path.parent
        return [base / f.path for f in self._files]

    def _file_name(self, index: int) -> str:
        return f"{self.path.name}_{index}.mcap" if self.is_directory else self.path.name

    def _open_file(self) -> None:
        name = self._file_name(len(self._files))
        target = (self.path / name) if self.is_directory else self.path
        try:
            self._file = McapFile(
                target,
                profile="ros2",
                library=f"furl_twin {__version__}",
                chunk_size=self.chunk_size,
                compression=self.compression,
                compression_level=self.compression_level,
            )
        except FileExistsError:
            raise BagError(f"bag file {target} already exists; refusing to overwrite it") from None
        except OSError as exc:
            raise BagError(f"cannot create bag file {target}: {exc.strerror}") from None
        self._stats = _FileStats(name)
        self._files.append(self._stats)
        for t in self._topics.values():
            self._register(t)
        self._estimate_tail()

    def _estimate_tail(self) -> None:
        """Size of the rosbag2 metadata record still to come, which size-based splitting reserves."""
        self._tail = 0
        if self.split_size_bytes is not None:
            self._tail = 512 + len(dump(self.metadata()).encode("utf-8"))

    def _register(self, t: _Topic) -> None:
        assert self._file is not None
        if t.schema_id not in self._file.schemas:
            self._file.add_schema(Schema(t.schema_id, t.msgtype, t.schema_encoding, t.msgdef.encode("utf-8")))
        self._file.add_channel(Channel(t.channel_id, t.schema_id, t.name, "cdr", t.metadata))

    def _close_file(self) -> None:
        assert self._file is not None
        try:
            self._file.add_metadata("rosbag2", {"serialized_metadata": dump(self.metadata())})
            self._file.close()
        except OSError as exc:
            self._file.abandon()
            raise BagError(f"cannot finish bag file {self._file.path}: {exc.strerror}") from None

    def _split(self) -> None:
        self._close_file()
        self._write_metadata_yaml()
        self._open_file()

    def _write_metadata_yaml(self) -> None:
        if not self.is_directory:
            return
        text = dump({"rosbag2_bagfile_information": self.metadata()}) + "\n"
        tmp = self.path / "metadata.yaml.tmp"
        try:
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(self.path / "metadata.yaml")
        except OSError as exc:
            raise BagError(f"cannot write {self.path / 'metadata.yaml'}: {exc.strerror}") from None

    # ------------------------------------------------------------------ metadata

    def metadata(self) -> dict[str, Any]:
        """rosbag2 bag metadata (version 9) of everything written so far."""
        files = [f for f in self._files if f.count or f is self._stats]
        count = sum(f.count for f in self._files)
        start = min((f.start for f in self._files if f.count), default=_NO_START)
        end = max((f.end for f in self._files if f.count), default=0)
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": end - start if count else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.profiles,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in files],
            "files": [f.info() for f in files],
            "custom_data": self.custom_data,
            "ros_distro": ROS_DISTRO,
        }

    # ------------------------------------------------------------------ topics

    @_locked
    def add_topic(
        self,
        topic: str,
        msgtype: str,
        qos_yaml: str | Sequence[Mapping[str, Any]] | None = None,
        *,
        msgdef: str | None = None,
        type_hash: str | None = None,
        schema_encoding: str = "ros2msg",
    ) -> int:
        """Declare ``topic`` of ``msgtype``; returns its channel id (the same id again for a known topic).

        ``qos_yaml`` is the offered QoS (``offered_qos_profiles`` YAML text or a list of profile
        dicts; None: a default reliable/volatile publisher). ``msgdef``/``type_hash`` are needed
        only for types outside the bundle (:data:`furl_twin.io.bag.msgdefs.BUNDLED_TYPES`);
        ``schema_encoding`` is ``ros2msg`` unless ``msgdef`` is rosbag2's ``ros2idl`` form.
        """
        self._check_open()
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise BagError(f"topic name {topic!r} must be a string starting with '/'")
        known = self._topics.get(topic)
        if known is not None:
            if known.msgtype != msgtype:
                raise BagError(f"topic {topic} is already {known.msgtype}, cannot add it as {msgtype}")
            return known.channel_id
        if msgdef is None:
            msgdef = msgdefs.schema_text(msgtype)
        if type_hash is None:
            type_hash = msgdefs.type_hash(msgtype) if msgdefs.is_bundled(msgtype) else ""
        schema_id = self._schemas.setdefault(msgtype, len(self._schemas) + 1)
        t = _Topic(
            name=topic,
            msgtype=msgtype,
            channel_id=len(self._topics) + 1,
            schema_id=schema_id,
            msgdef=msgdef,
            type_hash=type_hash,
            profiles=qos.normalize(qos_yaml),
            schema_encoding=schema_encoding,
        )
        self._topics[topic] = t
        self._register(t)
        self._estimate_tail()
        return t.channel_id

    def topics(self) -> dict[str, str]:
        """``{topic: msgtype}`` of the declared topics."""
        return {name: t.msgtype for name, t in self._topics.items()}

    # ------------------------------------------------------------------ writing

    def _check_open(self) -> None:
        if self.closed:
            raise BagError(f"bag {self.path} is already closed")

    def _topic(self, topic: str) -> _Topic:
        t = self._topics.get(topic)
        if t is None:
            raise BagError(f"bag {self.path}: topic {topic} was not added (call add_topic first)")
        return t

    def _maybe_split(self, log_time: int, size: int) -> None:
        assert self._file is not None and self._stats is not None
        if not self._stats.count:
            return
        if self._split_ns is not None and log_time - self._stats.start >= self._split_ns:
            self._split()
        elif self.split_size_bytes is not None and self._file.size + self._tail + size > self.split_size_bytes:
            self._split()

    def _maybe_flush(self) -> None:
        if self.flush_period_s is not None:
            now = time.monotonic()
            if now - self._last_flush >= self.flush_period_s:
                self.flush()

    @_locked
    def write_raw(
        self, topic: str, cdr_bytes: bytes, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Append one already-serialized CDR message (e.g. from a ``raw=True`` subscription)."""
        self._check_open()
        t = self._topic(topic)
        log = int(log_time_ns)
        pub = log if publish_time_ns is None else int(publish_time_ns)
        if log < 0 or pub < 0:
            raise BagError(f"bag {self.path}: message time {min(log, pub)} ns on {topic} is negative")
        data = bytes(cdr_bytes)
        self._maybe_split(log, len(data) + 31)
        assert self._file is not None and self._stats is not None
        try:
            self._file.write_message(t.channel_id, t.sequence & 0xFFFFFFFF, log, pub, data)
        except OSError as exc:
            raise BagError(f"cannot write bag file {self._file.path}: {exc.strerror}") from None
        t.sequence += 1
        t.count += 1
        self._stats.add(t.channel_id, 1, log, log)
        self._maybe_flush()

    @_locked
    def write(
        self, topic: str, msgtype: str, msg: Any, time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Serialize ``msg`` (mapping or object with ROS field names) and append it; adds the topic if new."""
        self.add_topic(topic, msgtype)
        t = self._topics[topic]
        if msgtype in cdr.FAST_TYPES:
            data = cdr.encode(msgtype, msg)
        else:
            if t.store is None:
                t.store = cdr.store_from_definition(msgtype, t.msgdef, f"topic {topic}")
            try:
                data = cdr.encode_with(t.store, msgtype, msg)
            except BagError as exc:
                raise BagError(f"{exc} (topic {topic})") from None
        self.write_raw(topic, data, time_ns, publish_time_ns)

    @_locked
    def write_rows(
        self,
        topics: Sequence[str],
        log_time_ns: np.ndarray,
        rows: Sequence[np.ndarray],
        publish_time_ns: np.ndarray | None = None,
    ) -> None:
        """Append N time steps at once: at step i one message per topic, ``rows[k][i]`` on ``topics[k]``.

        ``rows[k]`` is an ``(N, L_k)`` uint8 array of fixed-length CDR messages (see the
        ``*_rows`` helpers of :mod:`furl_twin.io.bag.cdr`); ``log_time_ns`` must not decrease.
        """
        self._check_open()
        ts = [self._topic(name) for name in topics]
        log = np.asarray(log_time_ns, dtype=np.int64).reshape(-1)
        n = len(log)
        pub = log if publish_time_ns is None else np.asarray(publish_time_ns, dtype=np.int64).reshape(-1)
        if len(pub) != n or any(np.ndim(r) != 2 or len(r) != n for r in rows) or len(rows) != len(ts):
            raise BagError(f"bag {self.path}: write_rows needs one (N, L) row array per topic and N times")
        if n == 0:
            return
        if log.min() < 0 or pub.min() < 0:
            raise BagError(f"bag {self.path}: message times must not be negative")
        if n > 1 and np.any(np.diff(log) < 0):
            raise BagError(f"bag {self.path}: write_rows log times must not decrease")
        payloads = [np.ascontiguousarray(r, dtype=np.uint8) for r in rows]
        row_bytes = sum(31 + p.shape[1] for p in payloads)
        a = 0
        while a < n:
            assert self._file is not None and self._stats is not None
            b = n
            if self._split_ns is not None:
                start = self._stats.start if self._stats.count else int(log[a])
                b = min(b, int(np.searchsorted(log, start + self._split_ns, side="left")))
            if self.split_size_bytes is not None:
                room = (self.split_size_bytes - self._file.size - self._tail) // row_bytes
                b = min(b, a + max(int(room), 0))
            if b <= a:
                if self._stats.count:
                    self._split()
                    continue
                b = a + 1
            try:
                self._file.write_rows(
                    [t.channel_id for t in ts],
                    [t.sequence for t in ts],
                    log[a:b],
                    pub[a:b],
                    [p[a:b] for p in payloads],
                )
            except OSError as exc:
                raise BagError(f"cannot write bag file {self._file.path}: {exc.strerror}") from None
            for t in ts:
                t.sequence += b - a
                t.count += b - a
                self._stats.add(t.channel_id, b - a, int(log[a]), int(log[b - 1]))
            a = b
        self._maybe_flush()

    @_locked
    def flush(self, sync: bool = False) -> None:
        """Close the open chunk and hand it to the OS, so it survives the process (``sync``: fsync too)."""
        self._check_open()
        assert self._file is not None
        try:
            self._file.flush(sync)
        except OSError as exc:
            raise BagError(f"cannot write bag file {self._file.path}: {exc.strerror}") from None
        self._last_flush = time.monotonic()

    @_locked
    def close(self) -> None:
        """Finish the bag: summary and footer of the last file, then ``metadata.yaml`` for a directory."""
        if self.closed:
            return
        self.closed = True
        self._close_file()
        self._write_metadata_yaml()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _column(name: str, values: Any, n: int | None) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 1 or (n is not None and len(arr) != n):
        want = "1-D" if n is None else f"of length {n}"
        raise BagError(f"write_run_bag {name} must be {want}, got shape {arr.shape}")
    return arr


def write_run_bag(
    path: str | Path,
    t_s: Any,
    wind_xy: Any,
    yaw: Any,
    furl: Any,
    yaw_rate: Any,
    furl_rate: Any,
    yaw_effort: Any,
    furl_effort: Any,
    thrust_xyz: Any,
    rotor_angle: Any = None,
    rotor_speed: Any = None,
    start_time_ns: int = 0,
    *,
    rotor_effort: Any = None,
    thrust_torque: Any = None,
    **writer_options: Any,
) -> Path:
    """Write a run in the project bag layout from numpy arrays; returns the bag path.

    ``/joint_states`` (joints ``yaw``, ``furl`` and, when ``rotor_angle`` or ``rotor_speed`` is
    given, ``rotor``: rad, rad/s, N·m; a missing rotor column is NaN), ``/wind`` (Vector3Stamped,
    frame ``world``, from ``wind_xy`` (N, 2) m/s, or (N, 3) with the vertical wind as z) and ``/rotor/thrust`` (WrenchStamped, frame
    ``rotor``, force ``thrust_xyz`` (N, 3) N, torque ``thrust_torque`` (N, 3) N·m or zero). Header stamps and log times are
    ``start_time_ns + round(t_s * 1e9)``. ``writer_options`` go to :class:`BagWriter`.
    """
    t = _column("t_s", t_s, None)
    n = len(t)
    if not np.all(np.isfinite(t)):
        raise BagError("write_run_bag t_s must be finite")
    stamps = int(start_time_ns) + np.rint(t * 1e9).astype(np.int64)
    wind = np.asarray(wind_xy, dtype=np.float64)
    thrust = np.asarray(thrust_xyz, dtype=np.float64)
    if wind.shape not in ((n, 2), (n, 3)):
        raise BagError(f"write_run_bag wind_xy must have shape ({n}, 2) or ({n}, 3), got {wind.shape}")
    if thrust.shape != (n, 3):
        raise BagError(f"write_run_bag thrust_xyz must have shape ({n}, 3), got {thrust.shape}")
    names = list(layout.MEASURED_JOINTS)
    pos = [_column("yaw", yaw, n), _column("furl", furl, n)]
    vel = [_column("yaw_rate", yaw_rate, n), _column("furl_rate", furl_rate, n)]
    eff = [_column("yaw_effort", yaw_effort, n), _column("furl_effort", furl_effort, n)]
    if rotor_angle is not None or rotor_speed is not None or rotor_effort is not None:
        nan = np.full(n, np.nan)
        names.append(layout.JOINTS[2])
        pos.append(nan if rotor_angle is None else _column("rotor_angle", rotor_angle, n))
        vel.append(nan if rotor_speed is None else _column("rotor_speed", rotor_speed, n))
        eff.append(nan if rotor_effort is None else _column("rotor_effort", rotor_effort, n))
    js = cdr.joint_state_rows(stamps, names, np.column_stack(pos), np.column_stack(vel), np.column_stack(eff))
    wv = cdr.vector3_stamped_rows(stamps, wind if wind.shape[1] == 3 else np.column_stack([wind, np.zeros(n)]),
                                  layout.WIND_FRAME)
    torque = None if thrust_torque is None else np.asarray(thrust_torque, dtype=np.float64)
    if torque is not None and torque.shape != (n, 3):
        raise BagError(f"write_run_bag thrust_torque must have shape ({n}, 3), got {torque.shape}")
    th = cdr.wrench_stamped_rows(stamps, thrust, torque, layout.THRUST_FRAME)
    with BagWriter(path, **writer_options) as w:
        topics = [layout.JOINT_STATES, layout.WIND, layout.THRUST]
        for topic in topics:
            w.add_topic(topic, layout.TOPIC_TYPES[topic])
        w.write_rows(topics, stamps, [js, wv, th])
    return Path(path)
