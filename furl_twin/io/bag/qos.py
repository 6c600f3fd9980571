"""QoS profiles in the form rosbag2 (Kilted, bag metadata version 9) stores them.

rosbag2 keeps the publishers' offered QoS per topic: in an MCAP channel as the YAML text of a list
of profiles (``offered_qos_profiles`` metadata), and in ``metadata.yaml`` (version 9) as the same
list as YAML structure. Version 9 writes the policies as names (``keep_last``, ``reliable``, ...);
older bags used the rmw enum numbers, which :func:`normalize` still accepts.

`playback` adapts a topic's recorded offers to the one a player offers (as ``ros2 bag play``);
`overrides` checks a ``--qos-profile-overrides-path`` file's document, whose offers replace those.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from furl_twin.errors import BagError, ConfigError
from furl_twin.io.bag.layout import Qos
from furl_twin.io.bag.yamlout import dump

#: rmw's "infinite" duration as rosbag2 writes it (RMW_DURATION_INFINITE = 2**63 - 1 ns).
INFINITE = {"sec": 9223372036, "nsec": 854775807}
#: rmw's "unspecified" duration: the middleware's default (infinite for a deadline, lifespan or lease).
UNSPECIFIED = {"sec": 0, "nsec": 0}
#: The "infinite" each middleware reported before RMW_DURATION_INFINITE (Foxy bags carry them); rosbag2
#: reads them as INFINITE, since another middleware refuses them as out of range.
_FOXY_INFINITE = ({"sec": 2147483647, "nsec": 4294967295}, {"sec": 2147483647, "nsec": 2147483647})
_MAX_NS = 2**63 - 1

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


def duration_ns(d: Mapping[str, int]) -> int:
    """A {sec, nsec} duration in nanoseconds (INFINITE and beyond: 2**63 - 1)."""
    return min(int(d["sec"]) * 1_000_000_000 + int(d["nsec"]), _MAX_NS)


def _played_duration(d: Mapping[str, int]) -> dict[str, int]:
    return dict(INFINITE) if dict(d) in _FOXY_INFINITE or duration_ns(d) >= _MAX_NS else dict(d)


def default_offer(default: Qos) -> dict[str, Any]:
    """`default` as a full offer: keep-last its depth, its reliability and durability, the rest unspecified."""
    return {"history": "keep_last", "depth": default.depth,
            "reliability": "reliable" if default.reliable else "best_effort",
            "durability": "volatile" if default.volatile else "transient_local",
            "deadline": dict(UNSPECIFIED), "lifespan": dict(UNSPECIFIED), "liveliness": "system_default",
            "liveliness_lease_duration": dict(UNSPECIFIED), "avoid_ros_namespace_conventions": False}


#: The recorded values played as they are, per policy: ``unknown`` cannot be offered, ``manual_by_node``
#: is deprecated, and ``system_default`` or ``best_available`` reliability or durability is not what a
#: recorded publisher was seen to offer (the graph shows the resolved policy).
_OFFERABLE = {"reliability": ("reliable", "best_effort"), "durability": ("volatile", "transient_local"),
              "liveliness": ("system_default", "automatic", "manual_by_topic")}
#: The policies rosbag2 requires every recorded offer to agree on (history and lifespan are not among them).
_AGREE = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")


def playback(profiles: Sequence[Mapping[str, Any]], default: Qos) -> tuple[dict[str, Any], str | None]:
    """The offer (`normalize` form) to play a topic with, from its recorded offers, as rosbag2's player
    adapts them (``adapt_offer_to_recorded_offers``): when every offer agrees on reliability,
    durability, deadline, liveliness and its lease, the first offer's policies, lifespan included;
    Foxy's middleware "infinite" durations read as INFINITE. History: the offers' when they all
    agree on keep-last N (N > 0) or keep-all, else keep-last `default.depth` (a graph's offer
    carries none). Otherwise `default_offer(default)` and why, for the player to say (None when
    the offers were used)."""
    if not profiles:
        return default_offer(default), "no offered QoS recorded"
    offers = [{k: _played_duration(v) if k in _DURATIONS else v for k, v in p.items()} for p in profiles]
    for key in _AGREE:
        values = {duration_ns(p[key]) if key in _DURATIONS else p[key] for p in offers}
        if len(values) > 1:
            shown = sorted({_text(p[key]) for p in offers})
            return default_offer(default), (f"its {len(offers)} recorded publishers offered different "
                                            f"{key.replace('_', ' ')} ({', '.join(shown)})")
    first = offers[0]
    for key, allowed in _OFFERABLE.items():
        if first[key] not in allowed:
            return default_offer(default), f"its recorded {key} is {first[key]}"
    out = dict(first)
    histories = {(p["history"], p["depth"]) for p in offers}
    history, depth = next(iter(histories)) if len(histories) == 1 else ("unknown", 0)
    if history == "keep_all":
        out["history"], out["depth"] = "keep_all", depth or default.depth
    elif history == "keep_last" and depth > 0:
        out["history"], out["depth"] = "keep_last", depth
    else:
        out["history"], out["depth"] = "keep_last", default.depth
    return out, None


def _text(value: Any) -> str:
    return f"{duration_ns(value) / 1e9:g} s" if isinstance(value, Mapping) else str(value)


def describe(offer: Mapping[str, Any]) -> str:
    """An offer in words: reliability, durability, history, each finite deadline or lifespan, and the
    liveliness when it is not automatic or has a finite lease."""
    words = ["reliable" if offer["reliability"] == "reliable" else offer["reliability"].replace("_", " "),
             offer["durability"].replace("_", " "),
             f"keep last {offer['depth']}" if offer["history"] == "keep_last" else offer["history"].replace("_", " ")]
    for key in ("deadline", "lifespan"):
        if 0 < duration_ns(offer[key]) < _MAX_NS:
            words.append(f"{key} {_text(offer[key])}")
    if offer["liveliness"] not in ("system_default", "automatic") or 0 < duration_ns(offer["liveliness_lease_duration"]) < _MAX_NS:
        lease = offer["liveliness_lease_duration"]
        words.append(f"liveliness {offer['liveliness'].replace('_', ' ')}"
                     + (f" lease {_text(lease)}" if 0 < duration_ns(lease) < _MAX_NS else ""))
    return ", ".join(words)


# ------------------------------------------------------------------ --qos-profile-overrides-path
#: The policies and values ``ros2 bag play --qos-profile-overrides-path`` reads (rclpy's short keys,
#: any case), less ``unknown``, which no publisher can be created with, and the deprecated ``manual_by_node``.
_OVERRIDE_POLICIES = {k: tuple(v for v in values if v not in ("unknown", "manual_by_node"))
                      for k, values in _POLICIES.items()}
_OVERRIDE_KEYS = tuple(_ORDER)
#: rmw's default profile, which an override's unnamed policies take (as rclpy's QoSProfile does).
_RMW_DEFAULT = Qos(depth=10)


def _override_duration(where: str, value: Any) -> dict[str, int]:
    if value is None or value == {}:
        return dict(UNSPECIFIED)  # as ros2bag: an empty duration is the unspecified one
    if not isinstance(value, Mapping) or set(value) != {"sec", "nsec"}:
        raise ConfigError(f"{where}: a duration is a mapping of both sec and nsec (integers), not {value!r}")
    sec, nsec = value["sec"], value["nsec"]
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in (sec, nsec)):
        raise ConfigError(f"{where}: sec and nsec must be integers, not {sec!r} and {nsec!r}")
    ns = sec * 1_000_000_000 + nsec
    if ns < 0:
        raise ConfigError(f"{where}: a duration may not be negative ({ns} ns)")
    if ns > _MAX_NS:
        raise ConfigError(f"{where}: {ns} ns is longer than the infinite duration {INFINITE} (2**63 - 1 ns)")
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def override(where: str, policies: Any) -> dict[str, Any]:
    """One topic's override (`normalize` form), read as ros2bag reads it: the named policies replace
    rmw's default profile whole (not the recorded offer); history or depth must be named (keep-last
    needs a depth); an empty or null duration is unspecified, and a duration names both sec and nsec."""
    if not isinstance(policies, Mapping) or not policies:
        raise ConfigError(f"{where}: expected a mapping of QoS policies ({', '.join(_OVERRIDE_KEYS)})")
    out = default_offer(_RMW_DEFAULT)
    for key, value in policies.items():
        at = f"{where}: {key}"
        if key in _OVERRIDE_POLICIES:
            allowed = _OVERRIDE_POLICIES[key]
            if not isinstance(value, str) or value.lower() not in allowed:
                raise ConfigError(f"{at}: {value!r} is not one of {', '.join(allowed)}")
            out[key] = value.lower()
        elif key in _DURATIONS:
            out[key] = _override_duration(at, value)
        elif key == "depth":
            if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 2**31 - 1:
                raise ConfigError(f"{at}: {value!r} is not an integer >= 0")
            out[key] = value
        elif key == "avoid_ros_namespace_conventions":
            if not isinstance(value, bool):
                raise ConfigError(f"{at}: {value!r} is not true or false")
            out[key] = value
        else:
            raise ConfigError(f"{at}: unknown QoS policy (known: {', '.join(_OVERRIDE_KEYS)})")
    if "history" not in policies and "depth" not in policies:
        raise ConfigError(f"{where}: names neither history nor depth (one is required)")
    if out["history"] == "keep_last" and "depth" not in policies:
        raise ConfigError(f"{where}: history keep_last needs a depth")
    if out["history"] == "keep_last" and out["depth"] == 0:
        raise ConfigError(f"{where}: depth: keep_last needs a depth of at least 1")
    return out


def overrides(doc: Any, where: str) -> dict[str, dict[str, Any]]:
    """The per-topic offers of a ``--qos-profile-overrides-path`` document (rosbag2's format: topic
    name -> policies, see `override`), checked strictly: each problem is one ConfigError naming
    `where`, the topic and the field."""
    if not isinstance(doc, Mapping) or not doc:
        raise ConfigError(f"{where}: expected a mapping of topic names to QoS policies")
    out = {}
    for topic, policies in doc.items():
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise ConfigError(f"{where}: {topic!r} is not a topic name (e.g. /chatter)")
        out[topic] = override(f"{where}: {topic}", policies)
    return out
