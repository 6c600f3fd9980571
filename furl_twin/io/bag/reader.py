"""Read bags of the project layout (and any rosbag2 bag) into numpy arrays: :func:`open_bag`.

Storage is read with ``rosbags`` (the project's independent reader, no ROS needed): bare
``.mcap`` and ``.db3`` files, rosbag2 bag directories (``metadata.yaml`` plus one or more split
files) and lists of split files read as one bag. Messages are decoded from their raw CDR with
:mod:`furl_twin.io.bag.cdr`, whole topics at once when all messages share one layout.

An ``.mcap`` file without footer (its writer was killed) is salvaged into a temporary complete
copy first (see :func:`furl_twin.io.bag.recover`); :attr:`Bag.recovered` names such files, and
:attr:`Bag.skipped` the files of a multi-file bag that held nothing readable.
"""

from __future__ import annotations

import heapq
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from furl_twin.errors import BagError
from furl_twin.io.bag import cdr, layout, qos
from furl_twin.io.bag._mcapfile import decompress_chunk
from furl_twin.io.bag.recover import RecoveryReport, is_complete_mcap, mcap_files, recover

JOINT_STATE = layout.JOINT_STATE_TYPE
VECTOR3_STAMPED = layout.VECTOR3_STAMPED_TYPE
TWIST_STAMPED = layout.TWIST_STAMPED_TYPE
WRENCH_STAMPED = layout.WRENCH_STAMPED_TYPE
_STORAGE_SUFFIXES = (".mcap", ".db3")
MAX_TOPIC_BYTES = 4 * 1024**3  # largest total of message bytes one topic read may collect


def _bound_rosbags_decompression() -> None:
    """Make rosbags' MCAP reader decompress chunks no further than their declared size (and a cap)."""
    from rosbags.rosbag2 import storage_mcap

    for name in ("zstd", "lz4"):
        storage_mcap.DECOMPRESSORS[name] = lambda data, size, _name=name: decompress_chunk(_name, data, size)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _open_reader(path: Path, shown: Path) -> Any:
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises ReaderError, OSError, KeyError, ... on bad files
        raise BagError(f"bag {shown} cannot be read: {_one_line(exc)}") from None
    return reader


def _duration(t) -> dict[str, int]:
    """A rosbags QoS duration as rosbag2 writes it: {sec, nsec}."""
    return {"sec": int(t.sec), "nsec": int(t.nsec)}


class Bag:
    """An open bag; get one from :func:`open_bag` and close it (or use ``with``)."""

    def __init__(self, path: Path, storage: list[Path], *, whole_dir: bool = False) -> None:
        _bound_rosbags_decompression()
        self.path = path
        self.recovered: list[Path] = []
        self.recovery: dict[Path, RecoveryReport] = {}
        self.skipped: list[Path] = []
        self._tmp: Path | None = None
        self._readers: list[Any] = []
        try:
            if whole_dir:
                self._readers.append(_open_reader(path, path))
            else:
                for f in storage:
                    try:
                        readable = self._readable(f)
                    except BagError:
                        if len(storage) == 1:
                            raise
                        self.skipped.append(f)  # e.g. a split file its killed writer had only begun
                        continue
                    self._readers.append(_open_reader(readable, f))
        except BaseException:
            self.close()
            raise
        self.files = [f for f in storage if f not in self.skipped]
        self._types: dict[str, str] = {}
        for reader in self._readers:
            for c in reader.connections:
                known = self._types.setdefault(c.topic, c.msgtype)
                if known != c.msgtype:
                    self.close()
                    raise BagError(f"bag {self.path} has topic {c.topic} with two types: {known} and {c.msgtype}")

    def _readable(self, f: Path) -> Path:
        if f.suffix != ".mcap" or is_complete_mcap(f):
            return f
        if self._tmp is None:
            self._tmp = Path(tempfile.mkdtemp(prefix="furl_twin_bag_"))
        out = self._tmp / f"{len(self.recovered)}_{f.name}"
        self.recovery[f] = recover(f, out)
        self.recovered.append(f)
        return out

    def recovered_info(self) -> list[dict[str, Any]]:
        """What was salvaged from each cut-short file: messages, their log-time span (s), the last log time
        as seconds from the bag's first message (`until_s`), bytes read of the file's, and why it stopped."""
        starts = [r.start_time for r in self._readers if r.message_count]
        first = min(starts) / 1e9 if starts else 0.0
        out = []
        for f in self.recovered:
            r = self.recovery[f]
            span = (r.end_time_ns - r.start_time_ns) / 1e9 if r.message_count else 0.0
            out.append({"file": str(f), "messages": r.message_count, "covers_s": span,
                        "until_s": r.end_time_ns / 1e9 - first if r.message_count else 0.0,
                        "start_log_time_s": r.start_time_ns / 1e9 if r.message_count else None,
                        "end_log_time_s": r.end_time_ns / 1e9 if r.message_count else None,
                        "bytes_read": r.bytes_read, "file_bytes": r.file_bytes,
                        "reason": "; ".join(n.removeprefix(f"{f.name}: ") for n in r.notes) or "no summary"})
        return out

    # ------------------------------------------------------------------ basics

    def close(self) -> None:
        """Close the storage files and drop any salvaged temporary copies."""
        for reader in self._readers:
            try:
                reader.close()
            except Exception:  # a reader that failed half-way may refuse to close again
                pass
        self._readers = []
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def topics(self) -> dict[str, str]:
        """``{topic: msgtype}`` of every topic in the bag."""
        return dict(sorted(self._types.items()))

    def message_count(self, topic: str) -> int:
        """Number of messages on ``topic``."""
        self._require(topic)
        return sum(c.msgcount for r in self._readers for c in r.connections if c.topic == topic)

    def _listing(self) -> str:
        return ", ".join(f"{t} [{m}]" for t, m in self.topics().items()) or "none"

    def _require(self, topic: str, types: Sequence[str] = ()) -> str:
        msgtype = self._types.get(topic)
        if msgtype is None:
            raise BagError(f"bag {self.path} has no topic {topic} (topics: {self._listing()})")
        if types and msgtype not in types:
            raise BagError(f"bag {self.path} topic {topic} is {msgtype}, expected {' or '.join(types)}")
        return msgtype

    def raw(self, topic: str) -> Iterator[tuple[int, bytes]]:
        """``(log_time_ns, cdr_bytes)`` of every message on ``topic`` in log-time order."""
        log, raws = self._collect(topic)
        return iter(zip(log.tolist(), raws))

    def stream(self, topics: Sequence[str], start_ns: int | None = None) -> Iterator[tuple[int, str, bytes]]:
        """``(log_time_ns, topic, cdr_bytes)`` of every message on ``topics`` (logged at or after
        ``start_ns``), merged in log-time order and read as they are needed: a chunk of each file at a
        time, whatever the bag's size (what `bag play` plays from)."""
        for topic in topics:
            self._require(topic)
        wanted = set(topics)

        def one(reader: Any) -> Iterator[tuple[int, str, bytes]]:
            conns = [c for c in reader.connections if c.topic in wanted]
            if not conns:
                return
            try:
                for c, ts, data in reader.messages(connections=conns, start=start_ns):
                    yield ts, c.topic, data
            except Exception as exc:  # rosbags raises ReaderError, OSError, ... on a damaged file
                raise BagError(f"bag {self.path} is damaged while reading it: {_one_line(exc)}") from None

        return heapq.merge(*(one(r) for r in self._readers), key=lambda m: m[0])

    def offered_qos(self, topic: str) -> list[dict[str, Any]]:
        """The QoS profiles the recorded publishers of ``topic`` offered, as rosbag2 stores them (an MCAP
        channel's ``offered_qos_profiles``, a .db3's topics table, ``metadata.yaml``), in the form of
        :func:`furl_twin.io.bag.qos.normalize`; empty when the bag records none."""
        self._require(topic)
        out = []
        for reader in self._readers:
            for c in reader.connections:
                if c.topic != topic:
                    continue
                for q in getattr(c.ext, "offered_qos_profiles", None) or ():
                    out.append({"history": q.history.name.lower(), "depth": q.depth,
                                "reliability": q.reliability.name.lower(), "durability": q.durability.name.lower(),
                                "deadline": _duration(q.deadline), "lifespan": _duration(q.lifespan),
                                "liveliness": q.liveliness.name.lower(),
                                "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
                                "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions})
        return qos.normalize(out) if out else []

    def _collect(self, topic: str) -> tuple[np.ndarray, list[bytes]]:
        self._require(topic)
        times: list[int] = []
        raws: list[bytes] = []
        total = 0
        try:
            for reader in self._readers:
                conns = [c for c in reader.connections if c.topic == topic]
                if conns:
                    for _, ts, data in reader.messages(connections=conns):
                        total += len(data)
                        if total > MAX_TOPIC_BYTES:
                            raise BagError(f"bag {self.path}: topic {topic} holds more than {MAX_TOPIC_BYTES} bytes of "
                                           "messages, more than one read may collect")
                        times.append(ts)
                        raws.append(data)
        except BagError:
            raise
        except Exception as exc:
            raise BagError(f"bag {self.path} is damaged while reading {topic}: {_one_line(exc)}") from None
        log = np.asarray(times, dtype=np.int64)
        if len(log) > 1 and np.any(np.diff(log) < 0):
            order = np.argsort(log, kind="stable")
            log = log[order]
            raws = [raws[i] for i in order]
        return log, raws

    def messages(self, topic: str) -> Iterator[tuple[int, Any]]:
        """``(log_time_ns, message)`` on ``topic``: dicts for the project types, else rosbags message objects."""
        msgtype = self._require(topic)
        log, raws = self._collect(topic)
        if msgtype in cdr.FAST_TYPES:
            decode = lambda data: cdr.decode(msgtype, data)  # noqa: E731
        else:
            decode = self._bag_decoder(topic, msgtype)
        for t, data in zip(log.tolist(), raws):
            yield t, decode(data)

    def _bag_decoder(self, topic: str, msgtype: str) -> Any:
        """A decoder for a type the bag defines itself: rosbags' store built from the bag's schema text."""
        text = next(
            (c.msgdef.data for r in self._readers for c in r.connections if c.topic == topic and c.msgdef.data),
            "",
        )
        if not text:
            raise BagError(f"bag {self.path} topic {topic} ({msgtype}) carries no message definition to decode it")
        store = cdr.store_from_definition(msgtype, text, f"bag {self.path}")

        def decode(data: bytes) -> Any:
            try:
                return cdr.decode_with(store, msgtype, data)
            except BagError as exc:
                raise BagError(f"bag {self.path} topic {topic}: {exc}") from None

        return decode

    # ------------------------------------------------------------------ project layout

    def _decoded(self, topic: str, types: Sequence[str], time: str) -> tuple[str, np.ndarray, Any]:
        if time not in ("header", "log"):
            raise BagError(f"time must be 'header' or 'log', not {time!r}")
        msgtype = self._require(topic, types)
        log, raws = self._collect(topic)
        rows = cdr.decode_rows(msgtype, raws)
        if rows is None:
            msgs = [cdr.decode(msgtype, r) for r in raws]
            if time == "header":
                ns = np.array(
                    [m["header"]["stamp"]["sec"] * 1_000_000_000 + m["header"]["stamp"]["nanosec"] for m in msgs],
                    dtype=np.int64,
                )
            else:
                ns = log
            return msgtype, ns / 1e9, msgs
        first, cols = rows
        if time == "header":
            ns = cols["header.stamp.sec"][:, 0].astype(np.int64) * 1_000_000_000 + cols["header.stamp.nanosec"][:, 0]
        else:
            ns = log
        return msgtype, ns.astype(np.int64) / 1e9, (first, cols)

    def read_joint_states(
        self, topic: str = layout.JOINT_STATES, joints: Sequence[str] = layout.MEASURED_JOINTS, time: str = "header"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t_s, positions, velocities, efforts)``, each value array ``(N, len(joints))``.

        ``time='header'`` uses the header stamps, ``'log'`` the bag's log times (both as seconds).
        A joint absent from a message, or an empty velocity/effort array, reads as NaN.
        """
        _, t, data = self._decoded(topic, (JOINT_STATE,), time)
        joints = list(joints)
        n, k = len(t), len(joints)
        out = [np.full((n, k), np.nan) for _ in range(3)]
        fields = ("position", "velocity", "effort")
        if isinstance(data, tuple):
            first, cols = data
            names = first["name"]
            missing = [j for j in joints if j not in names]
            if missing:
                raise BagError(self._no_joint(topic, missing, names))
            idx = [names.index(j) for j in joints]
            for arr, name in zip(out, fields):
                if name in cols and cols[name].shape[1] == len(names):
                    arr[:] = cols[name][:, idx]
            return t, out[0], out[1], out[2]
        seen: set[str] = set()
        for i, m in enumerate(data):
            names = m["name"]
            seen.update(names)
            where = {name: j for j, name in enumerate(names)}
            for arr, name in zip(out, fields):
                values = m[name]
                if len(values) != len(names):
                    continue
                for c, joint in enumerate(joints):
                    j = where.get(joint)
                    if j is not None:
                        arr[i, c] = values[j]
        missing = [j for j in joints if j not in seen]
        if missing and n:
            raise BagError(self._no_joint(topic, missing, sorted(seen)))
        return t, out[0], out[1], out[2]

    def _no_joint(self, topic: str, missing: Sequence[str], names: Sequence[str]) -> str:
        return (
            f"bag {self.path} topic {topic} has no joint {', '.join(missing)} "
            f"(joints: {', '.join(names) or 'none'})"
        )

    def read_wind(self, topic: str = layout.WIND, time: str = "header") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t_s, vx, vy)`` horizontal wind (ENU m/s) from Vector3Stamped or TwistStamped (linear x/y)."""
        t, vx, vy, _ = self.read_wind3(topic, time)
        return t, vx, vy

    def read_wind3(
        self, topic: str = layout.WIND, time: str = "header"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t_s, vx, vy, vz)`` wind (ENU m/s, z up) from Vector3Stamped or TwistStamped (linear)."""
        msgtype, t, data = self._decoded(topic, (VECTOR3_STAMPED, TWIST_STAMPED), time)
        if isinstance(data, tuple):
            v = data[1]["vector" if msgtype == VECTOR3_STAMPED else "twist"]
            return t, v[:, 0].copy(), v[:, 1].copy(), v[:, 2].copy()
        key, sub = ("vector", None) if msgtype == VECTOR3_STAMPED else ("twist", "linear")
        vecs = [m[key] if sub is None else m[key][sub] for m in data]
        return (t, *(np.array([v[a] for v in vecs], dtype=float) for a in "xyz"))

    def read_thrust(
        self, topic: str = layout.THRUST, time: str = "header"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t_s, force, torque)`` from WrenchStamped, force and torque ``(N, 3)`` in the message frame."""
        _, t, data = self._decoded(topic, (WRENCH_STAMPED,), time)
        if isinstance(data, tuple):
            w = data[1]["wrench"]
            return t, w[:, :3].copy(), w[:, 3:].copy()
        force = np.array([[m["wrench"]["force"][a] for a in "xyz"] for m in data], dtype=float).reshape(-1, 3)
        torque = np.array([[m["wrench"]["torque"][a] for a in "xyz"] for m in data], dtype=float).reshape(-1, 3)
        return t, force, torque


def _storage_of_dir(folder: Path) -> tuple[list[Path], bool]:
    meta = folder / "metadata.yaml"
    if not meta.exists():
        files = [p for p in mcap_files(folder)] + sorted(folder.glob("*.db3"))
        if not files:
            raise BagError(f"folder {folder} is not a bag: no metadata.yaml, .mcap or .db3 file")
        return files, False
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        listed = [folder / Path(p).name for p in info["relative_file_paths"]]
        compression = str(info.get("compression_mode", "") or "").lower()
    except (yaml.YAMLError, KeyError, TypeError, OSError, UnicodeDecodeError, RecursionError, ValueError) as exc:
        raise BagError(f"bag {folder}: metadata.yaml is not rosbag2 metadata: {_one_line(exc)}") from None
    if compression not in ("", "none"):
        return listed, True
    missing = [p.name for p in listed if not p.exists()]
    if missing:
        raise BagError(f"bag {folder}: metadata.yaml lists missing files: {', '.join(missing)}")
    extra = [p for p in mcap_files(folder) if p not in listed]
    return listed + extra, False


def open_bag(path: str | Path | Sequence[str | Path]) -> Bag:
    """Open a bag: ``.mcap``/``.db3`` file, rosbag2 directory, or a list of split files read as one."""
    if isinstance(path, (str, Path)):
        p = Path(path)
        if not p.exists():
            raise BagError(f"bag {p} does not exist")
        if p.is_dir():
            files, whole = _storage_of_dir(p)
            return Bag(p, files, whole_dir=whole)
        if p.suffix not in _STORAGE_SUFFIXES:
            raise BagError(f"{p} is not a bag (expected a .mcap or .db3 file or a rosbag2 folder)")
        return Bag(p, [p])
    files = [Path(x) for x in path]
    if not files:
        raise BagError("open_bag needs at least one bag file")
    for f in files:
        if not f.is_file():
            raise BagError(f"bag file {f} does not exist")
        if f.suffix not in _STORAGE_SUFFIXES:
            raise BagError(f"{f} is not a bag file (expected .mcap or .db3)")
    return Bag(files[0], files)
