"""The one parser of wind specs (`KIND:FIELDS`) used by every command and node.

See WIND_SPEC_HELP for the grammar. Optional trailing fields and `key=value` options extend the
contract forms without changing them; every bad spec is one WindError line naming the field.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

from furl_twin.errors import WindError
from furl_twin.io.fieldlog import LOG_OPTIONS_HELP, LogOptions
from furl_twin.io.windlog import load_wind_log
from furl_twin.sim.wind import (Constant, ExtremeOperatingGust, Ramp, Sine, Turbulent, UpDown,
                                WindSource)
from furl_twin.sim.wind.base import check_number
from furl_twin.sim.wind.turbulent import MAX_DT_S, MIN_WINDOW_S

WIND_SPEC_HELP = """\
wind spec (KIND:FIELDS; speeds m/s, times s; DIR_DEG is meteorological: where the wind comes
from, clockwise from north; default 270 = from the west, blowing towards +x/east):
  constant:V[,DIR_DEG]                 steady wind
  sine:V0,DV,PERIOD_S[,DIR_DEG]        V0 + DV sin(2 pi t / PERIOD_S), |DV| <= V0
  ramp:V_START,V_END,DURATION_S[,DIR_DEG]
                                       linear over DURATION_S, then holds V_END
  updown:V_LOW,V_HIGH,DURATION_S[,DIR_DEG]
                                       up over DURATION_S, down over DURATION_S, then holds V_LOW
  gust:V_HUB[,DIR_DEG][,start=S][,class=I|II|III][,category=A+|A|B|C][,diameter=M][,hub=M][,vgust=V]
                                       IEC 61400-1 extreme operating gust (T = 10.5 s); defaults
                                       start=5, class=I, category=A, diameter=2.2, hub=18
  turbulent:V_MEAN,TI[,SEED[,DIR_DEG]][,hub=M][,window=S][,dt=S]
                                       IEC Kaimal turbulence (u and v), TI a fraction in [0, 0.5],
                                       SEED an integer (default 0): same seed, same wind
  log:PATH[#/TOPIC][?KEY=VALUE&...]    field log: TOA5 or CSV/SCADA text with a header (columns,
                                       time stamps, units found from it); OpenFAST uniform wind
                                       .wnd/.hh; bag .mcap/.db3/rosbag2 dir (topic /wind)
{log_help}
examples: constant:8  sine:10,2,50  updown:4,16,300  gust:12  turbulent:10,0.15,3  log:run.csv""".format(
    log_help=textwrap.fill(LOG_OPTIONS_HELP + "; e.g. 'log:met.dat?speed=WS_80m_Avg&dir=WD_78m&tz=+01:00&gaps=hold' "
                           "(quoted: & is the shell's)", width=100, initial_indent=" " * 39,
                           subsequent_indent=" " * 39, break_on_hyphens=False))

_KINDS = {
    "constant": (("V",), ("DIR_DEG",), ()),
    "sine": (("V0", "DV", "PERIOD_S"), ("DIR_DEG",), ()),
    "ramp": (("V_START", "V_END", "DURATION_S"), ("DIR_DEG",), ()),
    "updown": (("V_LOW", "V_HIGH", "DURATION_S"), ("DIR_DEG",), ()),
    "gust": (("V_HUB",), ("DIR_DEG",), ("start", "class", "category", "diameter", "hub", "vgust")),
    "turbulent": (("V_MEAN", "TI"), ("SEED", "DIR_DEG"), ("hub", "window", "dt")),
    "log": (("PATH",), (), ()),
}


def _form(kind: str) -> str:
    required, optional, options = _KINDS[kind]
    text = f"{kind}:" + ",".join(required)
    for name in optional:
        text += f"[,{name}"
    text += "]" * len(optional)
    return text + "".join(f"[,{o}=...]" for o in options)


def _seed(text: str) -> int:
    try:
        seed = int(text)
    except ValueError:
        raise WindError(f"SEED must be an integer >= 0, got {text!r}") from None
    if seed < 0:
        raise WindError(f"SEED must be an integer >= 0, got {seed}")
    return seed


def _split(kind: str, body: str) -> tuple[dict[str, str], dict[str, str]]:
    """Positional fields by name and key=value options, checked against the kind's form."""
    required, optional, allowed = _KINDS[kind]
    names = required + optional
    fields, options = {}, {}
    parts = [p.strip() for p in body.split(",")] if body.strip() else []
    for k, part in enumerate(parts):
        if "=" in part:
            key, _, value = part.partition("=")
            key = key.strip().lower()
            if key not in allowed:
                expected = ", ".join(allowed) if allowed else "none"
                raise WindError(f"unknown option {key!r} for {kind} (options: {expected}); form {_form(kind)}")
            if key in options:
                raise WindError(f"option {key!r} given twice")
            options[key] = value.strip()
        else:
            if options:
                raise WindError(f"field {part!r} after an option; positional fields come first: {_form(kind)}")
            if len(fields) >= len(names):
                raise WindError(f"too many fields ({k + 1}); form {_form(kind)}")
            fields[names[len(fields)]] = part
    for name in required:
        if name not in fields:
            raise WindError(f"{name} is missing; form {_form(kind)}")
    return fields, options


def _build(kind: str, fields: dict[str, str], options: dict[str, str], *,
           duration_s: float | None, variant_offset_s: float) -> WindSource:
    direction = fields.get("DIR_DEG", 270.0)
    if kind == "constant":
        return Constant(fields["V"], direction, variant_offset_s=variant_offset_s)
    if kind == "sine":
        return Sine(fields["V0"], fields["DV"], fields["PERIOD_S"], direction,
                    variant_offset_s=variant_offset_s)
    if kind == "ramp":
        return Ramp(fields["V_START"], fields["V_END"], fields["DURATION_S"], direction,
                    variant_offset_s=variant_offset_s)
    if kind == "updown":
        return UpDown(fields["V_LOW"], fields["V_HIGH"], fields["DURATION_S"], direction,
                      variant_offset_s=variant_offset_s)
    if kind == "gust":
        return ExtremeOperatingGust(
            fields["V_HUB"], direction, t_start_s=options.get("start", 5.0),
            turbine_class=options.get("class", "I"), turbulence_category=options.get("category", "A"),
            rotor_diameter_m=options.get("diameter", 2.2), hub_height_m=options.get("hub", 18.0),
            v_gust_mps=options.get("vgust"), variant_offset_s=variant_offset_s)
    return Turbulent(fields["V_MEAN"], fields["TI"], _seed(fields.get("SEED", "0")), direction,
                     hub_height_m=options.get("hub", 18.0), duration_s=duration_s,
                     window_s=options.get("window"), dt_s=options.get("dt", 0.05))


def _query(text: str) -> dict[str, str]:
    """`key=value&key=value` -> dict (keys lower case); each key once."""
    items: dict[str, str] = {}
    for part in text.split("&"):
        if not part.strip():
            continue
        key, sep, value = part.partition("=")
        key = key.strip().lower()
        if not sep:
            raise WindError(f"log option {part.strip()!r} must be key=value ({LOG_OPTIONS_HELP})")
        if key in items:
            raise WindError(f"log option {key!r} given twice")
        items[key] = value.strip()
    return items


def _log(body: str, *, variant_offset_s: float, window: dict[str, str]) -> WindSource:
    """`PATH[#/TOPIC][?OPTIONS]`, PATH relative to the current directory; errors name the file."""
    bad = next((c for c in body.strip() + "".join(window.values()) if ord(c) < 32 or ord(c) == 127), None)
    if bad is not None:  # a newline in a path or a value would break the one-line error that names it
        raise WindError(f"wind spec {'log:' + body.strip()!r}: contains the control character {bad!r}")
    text = body.strip()
    items: dict[str, str] = {}
    try:
        head, sep, tail = text.rpartition("?")
        if sep and "=" in tail:
            text, items = head.strip(), _query(tail)
        for key, value in window.items():
            if key in items:
                raise WindError(f"{key}= given both in the spec and as --{key}")
            items[key] = value
        options = LogOptions.from_query(items) if items else None
    except WindError as e:
        raise WindError(f"wind spec 'log:{body.strip()}': {e}") from None
    topic = None
    head, sep, tail = text.rpartition("#")
    if sep and tail.startswith("/"):
        text, topic = head.strip(), tail
    path = Path(text).expanduser()
    if not path.is_absolute():
        path = Path.cwd() / path
    source = load_wind_log(path, topic, options)
    source.variant_offset_s = variant_offset_s
    return source


def parse_wind_spec(spec: str, *, duration_s: float | None = None,
                    variant_offset_s: float = 0.0, t_from: str | None = None,
                    t_to: str | None = None) -> WindSource:
    """Build the WindSource a spec names (grammar: WIND_SPEC_HELP).

    duration_s: the run length, so a turbulent window covers it (periodic window of at least
    max(1 h, duration_s)). variant_offset_s: the per-index time shift of `variant(i)` for every
    kind except turbulent (which draws a new realisation per index instead). t_from, t_to: the
    commands' --from/--to (a log's `from=`/`to=`: seconds or time stamps); only for `log:`.
    """
    if not isinstance(spec, str):
        raise WindError(f"wind spec must be a string like 'constant:10', got {spec!r}")
    variant_offset_s = check_number("variant_offset_s", variant_offset_s, unit="s")
    kind, sep, body = spec.strip().partition(":")
    kind = kind.strip().lower()
    if not sep:
        raise WindError(f"wind spec {spec!r}: expected KIND:FIELDS, e.g. constant:10 "
                        f"(kinds: {', '.join(_KINDS)})")
    if kind not in _KINDS:
        raise WindError(f"wind spec {spec!r}: unknown kind {kind!r}; expected one of {', '.join(_KINDS)}")
    window = {k: str(v).strip() for k, v in (("from", t_from), ("to", t_to)) if v is not None and str(v).strip()}
    if window and kind != "log":
        raise WindError(f"wind spec {spec!r}: --from/--to window a log; {kind} has no time stamps to window")
    if kind == "log" and body.strip().partition("#")[0].partition("?")[0].strip():
        return _log(body, variant_offset_s=variant_offset_s, window=window)
    try:
        if kind == "log":
            raise WindError(f"PATH is missing; form {_form(kind)}[#/TOPIC][?OPTIONS]")
        fields, options = _split(kind, body)
        return _build(kind, fields, options, duration_s=duration_s, variant_offset_s=variant_offset_s)
    except WindError as e:
        raise WindError(f"wind spec {spec!r}: {e}") from None


def estimate_values(spec: str, *, duration_s: float | None = None) -> float:
    """About how many float64 values building a spec's source holds at its peak, before building it
    (a memory budget's estimate): a turbulent window's samples times the synthesis's eight work
    arrays, a log's size in bytes divided by 8 (a sample takes more than 8 bytes of a file), 0 for
    the analytic kinds. A spec that does not parse estimates 0: building it refuses it with the reason."""
    if not isinstance(spec, str):
        return 0.0
    kind, _, body = spec.strip().partition(":")
    kind = kind.strip().lower()
    try:
        if kind == "turbulent":
            _, options = _split(kind, body)
            dt = float(options.get("dt", MAX_DT_S))
            window = float(options.get("window", max(MIN_WINDOW_S, duration_s or 0.0)))
            return 8.0 * 2.0 * window / dt if dt > 0 and window > 0 else 0.0
        if kind == "log":
            path = Path(body.strip().partition("#")[0].partition("?")[0].strip()).expanduser()
            files = [path] if path.is_file() else list(path.rglob("*")) if path.is_dir() else []
            return sum(f.stat().st_size for f in files if f.is_file()) / 8.0
    except (WindError, ValueError, OSError, OverflowError):
        return 0.0
    return 0.0
