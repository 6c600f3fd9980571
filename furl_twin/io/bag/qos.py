"""QoS profiles in the form rosbag2 (Kilted, bag metadata version 9) stores them.

rosbag2 keeps the publishers' offered QoS per topic: in an MCAP channel as the YAML text of a list
of profiles (``offered_qos_profiles`` metadata), and in ``metadata.yaml`` (version 9) as the same
list as YAML structure. Version 9 writes the policies as names (``keep_last``, ``reliable``, ...);
older bags used the rmw enum numbers, which :func:`normalize` still accepts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from furl_twin.errors import BagError
from furl_twin.io.bag.layout import Qos
from furl_twin.io.bag.yamlout import dump

#: rmw's "infinite" duration as rosbag2 writes it (RMW_DURATION_INFINITE = 2**63 - 1 ns).
INFINITE = {"sec": 9223372036, "nsec": 854775807}

_POLICIES = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown", "best_available"),
}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
_ORDER = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


def profile(
    *,
    history: str = "unknown",
    depth: int = 0,
    reliability: str = "reliable",
    durability: str = "volatile",
    liveliness: str = "automatic",
) -> dict[str, Any]:
    """One offered profile with infinite deadline, lifespan and lease, as rosbag2 records a default publisher.

    rosbag2 reads offers from the ROS graph, which carries no history, hence ``unknown`` / depth 0.
    """
    return normalize(
        [
            {
                "history": history,
                "depth": depth,
                "reliability": reliability,
                "durability": durability,
                "deadline": dict(INFINITE),
                "lifespan": dict(INFINITE),
                "liveliness": liveliness,
                "liveliness_lease_duration": dict(INFINITE),
                "avoid_ros_namespace_conventions": False,
            }
        ]
    )[0]


def _policy(name: str, value: Any) -> str:
    names = _POLICIES[name]
    if isinstance(value, bool):
        raise BagError(f"QoS {name} {value!r} is not a policy (allowed: {', '.join(names)})")
    if isinstance(value, int):
        if 0 <= value < len(names):
            return names[value]
        raise BagError(f"QoS {name} {value} is out of range 0..{len(names) - 1}")
    text = str(value).lower()
    if text not in names:
        raise BagError(f"QoS {name} {value!r} is unknown (allowed: {', '.join(names)})")
    return text


def _duration(name: str, value: Any) -> dict[str, int]:
    try:
        return {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
    except (KeyError, TypeError, ValueError):
        raise BagError(f"QoS {name} {value!r} is not a {{sec, nsec}} duration") from None


def normalize(qos: str | Mapping[str, Any] | Sequence[Mapping[str, Any]] | None) -> list[dict[str, Any]]:
    """Profiles as a list of dicts in version-9 form, from YAML text, one mapping, or a list of them."""
    if qos is None:
        return [profile()]
    if isinstance(qos, str):
        if not qos.strip():
            return []
        try:
            qos = yaml.safe_load(qos)
        except yaml.YAMLError as exc:
            raise BagError(f"offered_qos_profiles is not YAML: {str(exc).splitlines()[0]}") from None
        except (RecursionError, ValueError, OverflowError):
            raise BagError("offered_qos_profiles is not usable YAML (nested too deeply or a number out of range)") from None
        if qos is None:
            return []
    if isinstance(qos, Mapping):
        qos = [qos]
    if not isinstance(qos, Sequence):
        raise BagError(f"offered_qos_profiles must be a list of profiles, not {type(qos).__name__}")
    out = []
    for item in qos:
        if not isinstance(item, Mapping):
            raise BagError(f"a QoS profile must be a mapping, not {type(item).__name__}")
        missing = [k for k in _ORDER if k not in item]
        if missing:
            raise BagError(f"QoS profile lacks {', '.join(missing)}")
        p: dict[str, Any] = {}
        for key in _ORDER:
            value = item[key]
            if key in _POLICIES:
                p[key] = _policy(key, value)
            elif key in _DURATIONS:
                p[key] = _duration(key, value)
            elif key == "depth":
                p[key] = int(value)
            else:
                p[key] = bool(value)
        out.append(p)
    return out


def _ns_duration(value: Any) -> dict[str, int]:
    ns = int(getattr(value, "nanoseconds", value))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def from_rclpy(qos_profile: Any) -> dict[str, Any]:
    """One profile dict from an rclpy ``QoSProfile`` (e.g. ``TopicEndpointInfo.qos_profile``).

    Duck-typed, so this module still imports no ROS: policies are read as their enum numbers and
    durations through ``.nanoseconds`` (rclpy's infinite duration becomes rosbag2's INFINITE).
    """
    try:
        item = {
            "history": int(qos_profile.history),
            "depth": int(qos_profile.depth),
            "reliability": int(qos_profile.reliability),
            "durability": int(qos_profile.durability),
            "deadline": _ns_duration(qos_profile.deadline),
            "lifespan": _ns_duration(qos_profile.lifespan),
            "liveliness": int(qos_profile.liveliness),
            "liveliness_lease_duration": _ns_duration(qos_profile.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(qos_profile.avoid_ros_namespace_conventions),
        }
    except (AttributeError, TypeError, ValueError) as exc:
        raise BagError(f"not a QoS profile: {exc}") from None
    return normalize([item])[0]


def to_yaml(profiles: Sequence[Mapping[str, Any]]) -> str:
    """The ``offered_qos_profiles`` text rosbag2 writes for these (normalized) profiles."""
    return dump(list(profiles)) if profiles else ""


DEFAULT_QOS_YAML = to_yaml([profile()])


_CONCRETE = {"reliability": ("reliable", "best_effort"), "durability": ("volatile", "transient_local")}


def playback(profiles: Sequence[Mapping[str, Any]], default: Qos) -> tuple[Qos, str | None]:
    """The QoS to play a topic with, from its recorded offers (`normalize` form), as rosbag2's player
    adapts them: the offers' reliability and durability when every offer agrees on both, keep-last at
    `default`'s depth (a graph's offer carries no history); otherwise `default` and why, for the
    player to say (None when the offers were used)."""
    if not profiles:
        return default, "no offered QoS recorded"
    chosen = {}
    for key, allowed in _CONCRETE.items():
        values = {p[key] for p in profiles}
        if len(values) > 1:
            return default, f"its {len(profiles)} recorded publishers offered different {key} ({', '.join(sorted(values))})"
        (value,) = values
        if value not in allowed:
            return default, f"its recorded {key} is {value}"
        chosen[key] = value
    return Qos(default.depth, reliable=chosen["reliability"] == "reliable",
               volatile=chosen["durability"] == "volatile"), None
