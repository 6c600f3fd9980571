"""ROS 2 message definitions (rosbag2 ``ros2msg`` schema text) and RIHS01 type hashes.

Bags written without ROS still need, per topic, the complete message definition that rosbag2
stores in the MCAP Schema record and the type hash it stores as ``topic_type_hash``. The hashes
come from rosbags' Kilted type store (``Stores.ROS2_KILTED``), which gives the values the ROS
packages generate. The schema text rosbag2 writes keeps the ``.msg`` comments, which rosbags'
store drops, so that text is taken once from the installed ROS packages
(``share/<pkg>/msg/<Type>.msg``) and kept as data in ``_msgdefs_data.py``; nothing here imports
ROS at run time.

The schema text is built the way rosbag2's local message definition source builds it: the type's
own ``.msg`` text, then every dependency not yet emitted (sorted per level, depth first), each
preceded by a newline, a line of 80 ``=`` and ``MSG: pkg/Type``.

Regenerate the bundle after a ROS upgrade with ``python -m furl_twin.io.bag.msgdefs``; the test
``test/test_bag_msgdefs.py`` fails when the bundle differs from the installed packages.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path
from typing import Any

from rosbags.typesys import Stores, get_typestore

from furl_twin.errors import BagError
from furl_twin.io.bag._msgdefs_data import DEFINITIONS

#: The types the bundle holds (topic layout of the project, plus what the ROS suite records).
BUNDLED_TYPES = (
    "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/Vector3Stamped",
    "geometry_msgs/msg/WrenchStamped",
    "geometry_msgs/msg/TwistStamped",
    "rosgraph_msgs/msg/Clock",
    "diagnostic_msgs/msg/DiagnosticArray",
    "std_msgs/msg/String",
    "rcl_interfaces/msg/Log",
)

_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string".split()
)
_DELIMITER = "=" * 80 + "\n"


def _build_typestore() -> Any:
    store = get_typestore(Stores.ROS2_KILTED)
    for msgtype in BUNDLED_TYPES:
        store.get_msgdef(msgtype)  # generates the type's (de)serializers now
    return store


#: rosbags' type store of ROS 2 Kilted with the bundled types' codecs generated, built when this
#: module is imported (0.1-0.3 s): a real-time node's first /diagnostics or /clock message must not
#: pay for it inside its loop, and every bag read or written needs the store anyway (hashes, CDR).
_TYPESTORE = _build_typestore()


def typestore() -> Any:
    """rosbags' type store of ROS 2 Kilted (``Stores.ROS2_KILTED``)."""
    return _TYPESTORE


def schema_text(msgtype: str) -> str:
    """The bundled rosbag2 ``ros2msg`` schema text of ``msgtype`` (e.g. ``sensor_msgs/msg/JointState``)."""
    try:
        return DEFINITIONS[msgtype]
    except KeyError:
        raise BagError(_unknown(msgtype)) from None


def type_hash(msgtype: str) -> str:
    """The RIHS01 type hash of a bundled ``msgtype`` (``RIHS01_<64 hex>``), from rosbags' Kilted store."""
    if msgtype not in DEFINITIONS:
        raise BagError(_unknown(msgtype))
    return typestore().hash_rihs01(msgtype)


def is_bundled(msgtype: str) -> bool:
    """True when the bundle knows ``msgtype``."""
    return msgtype in DEFINITIONS


def _unknown(msgtype: str) -> str:
    return (
        f"message type {msgtype!r} has no bundled definition (bundled: {', '.join(sorted(DEFINITIONS))}); "
        "pass msgdef= and type_hash= to add_topic"
    )


def _split_name(name: str) -> tuple[str, str, str]:
    parts = name.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise BagError(f"message type {name!r} is not of the form pkg/Type or pkg/msg/Type")


def default_share_dirs() -> list[Path]:
    """Where installed ROS packages keep ``share/<pkg>``: each ``AMENT_PREFIX_PATH`` prefix, then ``sys.prefix``."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return list(dict.fromkeys(Path(p) / "share" for p in prefixes))


def _find(share_dirs: list[Path], pkg: str, ns: str, typ: str, ext: str) -> Path:
    for share in share_dirs:
        path = share / pkg / ns / f"{typ}{ext}"
        if path.is_file():
            return path
    raise BagError(f"no {pkg}/{ns}/{typ}{ext} in {', '.join(str(s) for s in share_dirs)}")


def full_text_from_share(msgtype: str, share_dirs: list[Path] | None = None) -> str:
    """Build rosbag2's complete ``ros2msg`` definition of ``msgtype`` from installed ``.msg`` files."""
    shares = default_share_dirs() if share_dirs is None else share_dirs
    seen: set[str] = set()

    def dependencies(text: str, pkg: str) -> list[str]:
        found = set()
        for match in _FIELD_TYPE.finditer(text):
            name = match.group(1)
            if name in _PRIMITIVES:
                continue
            found.add(name if "/" in name else f"{pkg}/{name}")
        return sorted(found)

    def emit(name: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f"definition of {msgtype} nests too deeply")
        pkg, ns, typ = _split_name(name)
        text = _find(shares, pkg, ns, typ, ".msg").read_text(encoding="utf-8")
        out = text
        for dep in dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + _DELIMITER + f"MSG: {dep}\n" + emit(dep, depth - 1)
        return out

    return emit(msgtype, 50)


def type_hash_from_share(msgtype: str, share_dirs: list[Path] | None = None) -> str:
    """Read the RIHS01 hash of ``msgtype`` from the generated type-description JSON of its package."""
    shares = default_share_dirs() if share_dirs is None else share_dirs
    pkg, ns, typ = _split_name(msgtype)
    data = json.loads(_find(shares, pkg, ns, typ, ".json").read_text(encoding="utf-8"))
    for entry in data["type_hashes"]:
        if entry["type_name"] == f"{pkg}/{ns}/{typ}":
            return entry["hash_string"]
    raise BagError(f"{pkg}/{ns}/{typ}.json lists no hash for its own type")


def build_bundle(share_dirs: list[Path] | None = None) -> dict[str, str]:
    """``{msgtype: schema_text}`` for :data:`BUNDLED_TYPES` from the installed packages."""
    return {t: full_text_from_share(t, share_dirs) for t in BUNDLED_TYPES}


def write_bundle(path: Path, share_dirs: list[Path] | None = None) -> None:
    """Write the bundle as the Python data module ``path`` (normally ``_msgdefs_data.py``)."""
    bundle = build_bundle(share_dirs)
    lines = [
        '"""Generated by ``python -m furl_twin.io.bag.msgdefs`` from the installed ROS packages: do not edit."""',
        "",
        "DEFINITIONS: dict[str, str] = {",
    ]
    for name, text in bundle.items():
        lines.append(f"    {name!r}: (")
        lines.append(f"        {text!r}")
        lines.append("    ),")
    lines.append("}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    write_bundle(Path(__file__).with_name("_msgdefs_data.py"))
