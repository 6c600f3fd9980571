"""The one parser of wind specs (`KIND:FIELDS`) used by every command and node.

Every kind is declared once in `KINDS` (a `WindKind`: its name, its positional fields and
`key=value` options as `Arg`s with unit, default and bounds, one line of help, an example and its
constructor). The parser (`parse_wind_spec`), the `--wind` help of every command (`WIND_SPEC_HELP`),
the wind node's `spec` description (`SPEC_SUMMARY`) and the docs table (`spec_markdown`, in
docs/wind_logs.md) are made from it. Optional trailing fields and options extend the contract forms
without changing them; every bad spec is one WindError line naming the field.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from furl_twin.errors import WindError
from furl_twin.wind.fieldlog import LOG_OPTIONS_HELP, LogOptions, memory_bound
from furl_twin.wind.windlog import load_wind_log
from furl_twin.wind import (IEC_CATEGORY_IREF, IEC_CLASS_VREF, Constant, ExtremeOperatingGust, Ramp, Sine,
                                Turbulent, UpDown, WindSource)
from furl_twin.wind.base import MAX_WIND_MPS, check_number
from furl_twin.wind.fullfield import MAX_POINTS, FullField
from furl_twin.wind.shear import LAWS, MAX_ALPHA, MIN_ALPHA, Profile, Sheared, make_profile
from furl_twin.wind.turbulent import MAX_DT_S, MAX_TI, MIN_DT_S, MIN_WINDOW_S

REQUIRED = object()

#: What the gust and turbulence defaults take from a turbine when one is known (run, up, sim):
#: key -> (unit, the value without a turbine, what it is). `turbine_defaults` fills it from a config.
TURBINE_KEYS = {
    "rotor_diameter_m": ("m", 2.2, "rotor diameter 2 R (config rotor.R)"),
    "hub_height_m": ("m", 18.0, "hub height above the ground (config turbine.hub_height)"),
}


@dataclass(frozen=True)
class Arg:
    """One field of a spec: a positional (upper case) or a `key=value` option (lower case).

    `lo`/`hi` (open with `lo_open`/`hi_open`) state the range the constructor enforces (test
    test_wind_spec_table checks that it does); `bounds` says it in words when it depends on another
    field. `turbine`: a TURBINE_KEYS key whose value replaces `default` when a turbine is known.
    `convert` turns the spec's text into the constructor's value (default: the text itself; the
    constructors check numbers and name the field)."""

    name: str
    unit: str = "-"
    default: Any = REQUIRED
    text: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    bounds: str = ""
    metavar: str = ""
    turbine: str | None = None
    convert: Callable[[str], Any] | None = None

    def range_text(self) -> str:
        if self.bounds:
            return self.bounds
        if self.lo is None and self.hi is None:
            return ""
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"{'(' if self.lo_open or self.lo is None else '['}{lo}, {hi}{')' if self.hi_open or self.hi is None else ']'}"

    def default_text(self) -> str:
        if self.default is REQUIRED:
            return "required"
        shown = "none" if self.default is None else format(self.default, ".4g") if isinstance(self.default, float) else str(self.default)
        if self.turbine:
            return f"the turbine's {TURBINE_KEYS[self.turbine][2].split(' (')[0]} ({shown} without one)"
        return shown


@dataclass(frozen=True)
class WindKind:
    """One wind source kind of the spec grammar, declared once (see the module doc).

    `build(values, ctx)` gets every field and option by name (given or default) and the build
    context (`BuildContext`). `raw(spec, body, ctx)` replaces the comma grammar for a kind with its
    own (log: a path, a topic and a query); `form_tail` completes its form in messages."""

    name: str
    positional: tuple[Arg, ...]
    optional: tuple[Arg, ...] = ()
    options: tuple[Arg, ...] = ()
    help: str = ""
    example: str = ""
    build: Callable[[dict, "BuildContext"], WindSource] | None = None
    raw: Callable[[str, str, "BuildContext"], WindSource] | None = None
    form_tail: str = ""
    windowed: bool = False  # accepts --from/--to
    common: tuple[Arg, ...] = ()  # the options every such kind shares (the shear profile), not repeated in its form

    def args(self) -> tuple[Arg, ...]:
        return self.positional + self.optional + self.options + self.common

    def form(self) -> str:
        """The form errors quote: `gust:V_HUB[,DIR_DEG][,start=...]...`."""
        return self.usage(options="...") + self.form_tail

    def usage(self, options: str | None = None) -> str:
        """`KIND:REQ,...[,OPT[,OPT]]` and its options as `[,key=METAVAR]` (or `[,key=<options>]`)."""
        text = f"{self.name}:" + ",".join(a.name for a in self.positional)
        text += "".join(f"[,{a.name}" for a in self.optional) + "]" * len(self.optional)
        return text + "".join(f"[,{a.name}={options or a.metavar or '...'}]" for a in self.options)


@dataclass(frozen=True)
class BuildContext:
    """What a constructor may need besides the spec: the run length, the fleet's time shift, a
    log's --from/--to, and the turbine's TURBINE_KEYS values (empty: the declared defaults)."""

    duration_s: float | None = None
    variant_offset_s: float = 0.0
    window: Mapping[str, str] = field(default_factory=dict)
    turbine: Mapping[str, float] = field(default_factory=dict)


def turbine_defaults(values: Mapping[str, Any]) -> dict[str, float]:
    """TURBINE_KEYS from a validated config's values (`load_config(...).values`)."""
    return {"rotor_diameter_m": 2.0 * float(values["R"]), "hub_height_m": float(values["hub_height"])}


def _seed(text: str) -> int:
    try:
        seed = int(text)
    except ValueError:
        raise WindError(f"SEED must be an integer >= 0, got {text!r}") from None
    if seed < 0:
        raise WindError(f"SEED must be an integer >= 0, got {seed}")
    return seed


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


def _log(spec: str, body: str, ctx: BuildContext) -> WindSource:
    """`PATH[#/TOPIC][?OPTIONS]`, PATH relative to the current directory; errors name the file."""
    if not body.strip().partition("#")[0].partition("?")[0].strip():
        raise WindError(f"wind spec {spec!r}: PATH is missing; form {KINDS['log'].form()}")
    window = ctx.window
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
        ours = {k: items.pop(k) for k in [k for k in items if k in SPACE_OPTIONS]}
        for key in ("refht", "reflength"):
            if key in ours:
                ours[key] = check_number(key, _float(key, ours[key]), lo=0.0, lo_open=True, unit="m")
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
    suffix = path.suffix.lower()
    try:
        given = [k for k in ("refht", "reflength") if k in ours]
        if given and suffix not in (".wnd", ".hh"):
            raise WindError(f"{given[0]}= is for OpenFAST uniform wind files (.wnd, .hh)")
        source = load_wind_log(path, topic, options, uniform={"refht": ours.get("refht"), "reflength": ours.get("reflength"),
                                                                 "defaults": dict(ctx.turbine)})
        source.variant_offset_s = ctx.variant_offset_s
        shear = {a.name: (a.convert(ours[a.name]) if a.convert else ours[a.name]) for a in SHEAR_ARGS if a.name in ours}
        if shear and suffix in (".wnd", ".hh", ".bts"):
            raise WindError(f"{next(iter(shear))}=: a {suffix} file gives its own shear; remove the option")
        out = _with_shear(source, shear, ctx)
        out.after_end = (options or LogOptions()).after_end  # what a run longer than the log does (cli run)
        return out
    except WindError as e:
        if str(e).startswith(("wind log", str(path))):
            raise
        raise WindError(f"wind spec 'log:{body.strip()}': {e}") from None


def _float(name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise WindError(f"{name} must be a number, got {text!r}") from None


def _points(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise WindError(f"points must be an integer in [3, {MAX_POINTS}], got {text!r}") from None


def _law(text: str) -> str:
    law = text.strip().lower()
    if law not in LAWS:
        raise WindError(f"shear_law must be one of {', '.join(LAWS)}, got {text!r}")
    return law


#: The shear profile's options, the same for every kind (wind/shear.py); `hub=` is the profile's
#: reference height (the hub: the source's wind is the hub point's).
SHEAR_ARGS = (
    Arg("shear", "-", None, "vertical power-law shear exponent (none: no shear)", lo=MIN_ALPHA, hi=MAX_ALPHA, metavar="ALPHA",
        convert=lambda v: _float("shear", v)),
    Arg("shear_law", "-", None, "shear profile: power (with shear=) or log (with z0=)", bounds="one of " + ", ".join(LAWS),
        metavar="|".join(LAWS), convert=_law),
    Arg("z0", "m", None, "log-law roughness length (none: 0.03 m)", lo=0.0, lo_open=True, bounds="(0, hub)", metavar="M",
        convert=lambda v: _float("z0", v)),
)
_HUB = Arg("hub", "m", 18.0, "hub height: the shear profile's reference height", lo=0.0, lo_open=True, metavar="M",
           turbine="hub_height_m")
#: What a log: query takes besides the field-log options: the shear profile and a .wnd file's references.
SPACE_OPTIONS = ("shear", "shear_law", "z0", "hub", "refht", "reflength")


def _with_shear(source: WindSource, values: Mapping[str, Any], ctx: "BuildContext") -> WindSource:
    """`source` with the shear profile its spec's shear options name, or `source` itself."""
    hub = values.get("hub", ctx.turbine.get("hub_height_m", TURBINE_KEYS["hub_height_m"][1]))
    hub = check_number("hub", _float("hub", hub) if isinstance(hub, str) else hub, lo=0.0, lo_open=True, unit="m")
    profile = make_profile(values.get("shear"), values.get("shear_law"), values.get("z0"), hub)
    return source if profile is None else Sheared(source, profile)


_DIR = Arg("DIR_DEG", "deg", 270.0, "meteorological direction: where the wind comes from, clockwise from north")
_SPEED = dict(unit="m/s", lo=0.0, hi=MAX_WIND_MPS)

#: Every wind source kind, in the order the help lists them. Add a kind: one WindKind here (docs/architecture.md).
KINDS: dict[str, WindKind] = {k.name: k for k in (
    WindKind("constant", (Arg("V", text="speed", **_SPEED),), (_DIR,), common=(_HUB,) + SHEAR_ARGS, help="steady wind", example="constant:8",
             build=lambda a, c: Constant(a["V"], a["DIR_DEG"], variant_offset_s=c.variant_offset_s)),
    WindKind("sine", (Arg("V0", text="mean speed", **_SPEED),
                      Arg("DV", "m/s", text="amplitude", bounds="|DV| <= V0, V0 + |DV| <= 100"),
                      Arg("PERIOD_S", "s", text="period", lo=0.0, lo_open=True)), (_DIR,), common=(_HUB,) + SHEAR_ARGS,
             help="V0 + DV sin(2 pi t / PERIOD_S), |DV| <= V0", example="sine:10,2,50",
             build=lambda a, c: Sine(a["V0"], a["DV"], a["PERIOD_S"], a["DIR_DEG"], variant_offset_s=c.variant_offset_s)),
    WindKind("ramp", (Arg("V_START", text="speed at t = 0", **_SPEED), Arg("V_END", text="speed from DURATION_S on", **_SPEED),
                      Arg("DURATION_S", "s", text="ramp length", lo=0.0, lo_open=True)), (_DIR,), common=(_HUB,) + SHEAR_ARGS,
             help="linear over DURATION_S, then holds V_END", example="ramp:6,12,20",
             build=lambda a, c: Ramp(a["V_START"], a["V_END"], a["DURATION_S"], a["DIR_DEG"],
                                     variant_offset_s=c.variant_offset_s)),
    WindKind("updown", (Arg("V_LOW", text="speed at the start and the end", **_SPEED),
                        Arg("V_HIGH", "m/s", text="speed at DURATION_S", bounds=f"[V_LOW, {MAX_WIND_MPS:g}]"),
                        Arg("DURATION_S", "s", text="length of each leg", lo=0.0, lo_open=True)), (_DIR,), common=(_HUB,) + SHEAR_ARGS,
             help="up over DURATION_S, down over DURATION_S, then holds V_LOW", example="updown:4,16,300",
             build=lambda a, c: UpDown(a["V_LOW"], a["V_HIGH"], a["DURATION_S"], a["DIR_DEG"],
                                       variant_offset_s=c.variant_offset_s)),
    WindKind("gust", (Arg("V_HUB", "m/s", text="hub speed", bounds="(0, V_e1) (V_e1 = 1.12 V_ref of the class: 56 m/s for I)"),),
             (_DIR,),
             (Arg("start", "s", 5.0, "gust start", lo=0.0, metavar="S"),
              Arg("class", "-", "I", "IEC turbine class (V_ref)", bounds="one of " + ", ".join(IEC_CLASS_VREF),
                  metavar="|".join(IEC_CLASS_VREF)),
              Arg("category", "-", "A", "IEC turbulence category (I_ref)", bounds="one of " + ", ".join(IEC_CATEGORY_IREF),
                  metavar="|".join(IEC_CATEGORY_IREF)),
              Arg("diameter", "m", 2.2, "rotor diameter D", lo=0.0, lo_open=True, metavar="M", turbine="rotor_diameter_m"),
              Arg("hub", "m", 18.0, "hub height (turbulence scale 0.7 hub up to 60 m)", lo=0.0, lo_open=True, metavar="M",
                  turbine="hub_height_m"),
              Arg("vgust", "m/s", None, "V_gust instead of the class formula", lo=0.0, metavar="V")), common=SHEAR_ARGS,
             help="IEC 61400-1 extreme operating gust (T = 10.5 s)", example="gust:12",
             build=lambda a, c: ExtremeOperatingGust(
                 a["V_HUB"], a["DIR_DEG"], t_start_s=a["start"], turbine_class=a["class"],
                 turbulence_category=a["category"], rotor_diameter_m=a["diameter"], hub_height_m=a["hub"],
                 v_gust_mps=a["vgust"], variant_offset_s=c.variant_offset_s)),
    WindKind("turbulent", (Arg("V_MEAN", text="mean speed", unit="m/s", lo=0.0, hi=MAX_WIND_MPS, lo_open=True),
                           Arg("TI", "-", text="turbulence intensity, a fraction", lo=0.0, hi=MAX_TI)),
             (Arg("SEED", "-", 0, "random seed: same seed, same wind", bounds="an integer >= 0", convert=_seed), _DIR),
             (Arg("hub", "m", 18.0, "hub height (Kaimal length scales)", lo=0.0, lo_open=True, metavar="M",
                  turbine="hub_height_m"),
              Arg("window", "s", None, f"periodic window (none: max({MIN_WINDOW_S:g} s, the run))", lo=0.0, lo_open=True,
                  bounds=f"(0, inf), at most 2^24 samples of dt", metavar="S"),
              Arg("dt", "s", MAX_DT_S, "sample interval", lo=MIN_DT_S, hi=MAX_DT_S, metavar="S")), common=SHEAR_ARGS,
             help="IEC Kaimal turbulence (u and v), TI a fraction in [0, 0.5], SEED an integer (default 0): "
                  "same seed, same wind", example="turbulent:10,0.15,3",
             build=lambda a, c: Turbulent(a["V_MEAN"], a["TI"], a["SEED"], a["DIR_DEG"], hub_height_m=a["hub"],
                                          duration_s=c.duration_s, window_s=a["window"], dt_s=a["dt"])),
    WindKind("fullfield", (Arg("V_MEAN", text="mean speed at the hub", unit="m/s", lo=0.0, hi=MAX_WIND_MPS, lo_open=True),
                           Arg("TI", "-", text="turbulence intensity at the hub, a fraction", lo=0.0, hi=MAX_TI)),
             (Arg("SEED", "-", 0, "random seed: same seed, same field", bounds="an integer >= 0", convert=_seed), _DIR),
             (Arg("hub", "m", 18.0, "hub height: grid centre, length scales, the profile's reference", lo=0.0, lo_open=True,
                  metavar="M", turbine="hub_height_m"),
              Arg("diameter", "m", 2.2, "rotor diameter (the grid is 1.4 D square)", lo=0.0, lo_open=True, metavar="M",
                  turbine="rotor_diameter_m", convert=lambda v: check_number("diameter", _float("diameter", v), lo=0.0,
                                                                              lo_open=True, unit="m")),
              Arg("size", "m", None, "grid width and height instead of 1.4 D", lo=0.0, lo_open=True, bounds="(0, 2 hub)",
                  metavar="M"),
              Arg("points", "-", 7, "grid points a side", bounds=f"an integer in [3, {MAX_POINTS}]", metavar="N",
                  convert=_points),
              Arg("dt", "s", 0.05, "frame interval", lo=1e-3, hi=1.0, metavar="S"),
              Arg("window", "s", None, "periodic window (none: max(600 s, the run))", lo=0.0, lo_open=True, metavar="S"),
              Arg("shear", "-", 0.2, "mean profile: power-law exponent (IEC's 0.2)", lo=MIN_ALPHA, hi=MAX_ALPHA, metavar="ALPHA",
                  convert=lambda v: _float("shear", v)),
              Arg("shear_law", "-", "power", "mean profile: power (shear=) or log (z0=)", bounds="one of " + ", ".join(LAWS),
                  metavar="|".join(LAWS), convert=_law),
              Arg("z0", "m", 0.03, "log-law roughness length", lo=0.0, lo_open=True, bounds="(0, hub)", metavar="M",
                  convert=lambda v: _float("z0", v))),
             help="IEC 61400-1 Kaimal full field with IEC coherence (Veers) on a grid over the rotor, u, v, w; "
                  "same seed, same field", example="fullfield:10,0.15,3",
             build=lambda a, c: FullField(a["V_MEAN"], a["TI"], a["SEED"], a["DIR_DEG"], hub_height_m=a["hub"],
                                          size_m=1.4 * a["diameter"] if a["size"] is None else a["size"],
                                          points=a["points"], dt_s=a["dt"],
                                          window_s=a["window"] if a["window"] is not None else max(600.0, c.duration_s or 0.0),
                                          profile=Profile(a["shear_law"], a["hub"], alpha=a["shear"] if a["shear_law"] == "power" else 0.0,
                                                          z0_m=a["z0"]))),
    WindKind("log", (Arg("PATH", text="the log file or bag, relative to the current directory"),),
             help="field log: TOA5 or CSV/SCADA text with a header (columns, time stamps, units found from it); "
                  "OpenFAST uniform wind .wnd/.hh (its shear columns about refht=M, reflength=M, else its _InflowWind.dat's, "
                  "else the turbine's hub height and diameter); TurbSim full field .bts; bag .mcap/.db3/rosbag2 dir (topic /wind)",
             example="log:run.csv", raw=_log, form_tail="[#/TOPIC][?OPTIONS]", windowed=True),
)}


def _split(kind: WindKind, body: str) -> tuple[dict[str, str], dict[str, str]]:
    """Positional fields by name and key=value options, checked against the kind's form."""
    names = [a.name for a in kind.positional + kind.optional]
    allowed = [a.name for a in kind.options + kind.common]
    fields, options = {}, {}
    parts = [p.strip() for p in body.split(",")] if body.strip() else []
    for k, part in enumerate(parts):
        if "=" in part:
            key, _, value = part.partition("=")
            key = key.strip().lower()
            if key not in allowed:
                expected = ", ".join(allowed) if allowed else "none"
                raise WindError(f"unknown option {key!r} for {kind.name} (options: {expected}); form {kind.form()}")
            if key in options:
                raise WindError(f"option {key!r} given twice")
            options[key] = value.strip()
        else:
            if options:
                raise WindError(f"field {part!r} after an option; positional fields come first: {kind.form()}")
            if len(fields) >= len(names):
                raise WindError(f"too many fields ({k + 1}); form {kind.form()}")
            fields[names[len(fields)]] = part
    for a in kind.positional:
        if a.name not in fields:
            raise WindError(f"{a.name} is missing; form {kind.form()}")
    return fields, options


def _values(kind: WindKind, given: dict[str, str], ctx: BuildContext) -> dict[str, Any]:
    """Every field and option of `kind` by name: the spec's (converted) or its default."""
    values = {}
    for a in kind.args():
        if a.name in given:
            values[a.name] = a.convert(given[a.name]) if a.convert else given[a.name]
        elif a.turbine and a.turbine in ctx.turbine:
            values[a.name] = ctx.turbine[a.turbine]
        else:
            values[a.name] = a.default
    return values


def parse_wind_spec(spec: str, *, duration_s: float | None = None,
                    variant_offset_s: float = 0.0, t_from: str | None = None,
                    t_to: str | None = None, turbine: Mapping[str, float] | None = None,
                    kinds: Mapping[str, WindKind] | None = None) -> WindSource:
    """Build the WindSource a spec names (grammar: KINDS, WIND_SPEC_HELP).

    duration_s: the run length, so a turbulent window covers it (periodic window of at least
    max(1 h, duration_s)). variant_offset_s: the per-index time shift of `variant(i)` for every
    kind except turbulent (which draws a new realisation per index instead). t_from, t_to: the
    commands' --from/--to (a log's `from=`/`to=`: seconds or time stamps); only for `log:`.
    turbine: TURBINE_KEYS values (`turbine_defaults(config values)`) for the defaults that follow
    the turbine. kinds: the table to parse with (default KINDS; a test extends it).
    """
    kinds = KINDS if kinds is None else kinds
    if not isinstance(spec, str):
        raise WindError(f"wind spec must be a string like 'constant:10', got {spec!r}")
    variant_offset_s = check_number("variant_offset_s", variant_offset_s, unit="s")
    name, sep, body = spec.strip().partition(":")
    name = name.strip().lower()
    if not sep:
        raise WindError(f"wind spec {spec!r}: expected KIND:FIELDS, e.g. constant:10 "
                        f"(kinds: {', '.join(kinds)})")
    if name not in kinds:
        raise WindError(f"wind spec {spec!r}: unknown kind {name!r}; expected one of {', '.join(kinds)}")
    kind = kinds[name]
    window = {k: str(v).strip() for k, v in (("from", t_from), ("to", t_to)) if v is not None and str(v).strip()}
    if window and not kind.windowed:
        raise WindError(f"wind spec {spec!r}: --from/--to window a log; {name} has no time stamps to window")
    ctx = BuildContext(duration_s, variant_offset_s, window, dict(turbine or {}))
    if kind.raw is not None:
        return kind.raw(spec, body, ctx)
    try:
        fields, options = _split(kind, body)
        values = _values(kind, {**fields, **options}, ctx)
        source = kind.build(values, ctx)
        return _with_shear(source, values, ctx) if kind.common else source
    except WindError as e:
        raise WindError(f"wind spec {spec!r}: {e}") from None


def estimate_values(spec: str, *, duration_s: float | None = None) -> float:
    """About how many float64 values building a spec's source holds at its peak, before building it
    (a memory budget's estimate): a turbulent window's samples times the synthesis's eight work
    arrays, a log's reading bound (`furl_twin.wind.fieldlog.memory_bound` of its size) divided by 8, 0 for
    the analytic kinds (a TurbSim .bts: its int16 values held twice as float64, a generated field its
    values times four). A spec that does not parse estimates 0: building it refuses it with the reason."""
    if not isinstance(spec, str):
        return 0.0
    kind, _, body = spec.strip().partition(":")
    kind = kind.strip().lower()
    try:
        if kind == "turbulent":
            _, options = _split(KINDS[kind], body)
            dt = float(options.get("dt", MAX_DT_S))
            window = float(options.get("window", max(MIN_WINDOW_S, duration_s or 0.0)))
            return 8.0 * 2.0 * window / dt if dt > 0 and window > 0 else 0.0
        if kind == "fullfield":
            _, options = _split(KINDS[kind], body)
            dt = float(options.get("dt", 0.05))
            window = float(options.get("window", max(600.0, duration_s or 0.0)))
            n = int(options.get("points", 7))
            return 4.0 * 3.0 * n * n * window / dt if dt > 0 and window > 0 else 0.0
        if kind == "log":
            path = Path(body.strip().partition("#")[0].partition("?")[0].strip()).expanduser()
            files = [path] if path.is_file() else list(path.rglob("*")) if path.is_dir() else []
            if path.suffix.lower() == ".bts" and path.is_file():  # int16 values read as float64, twice (weio's, the field's)
                return path.stat().st_size
            return memory_bound(sum(f.stat().st_size for f in files if f.is_file())) / 8.0
    except (WindError, ValueError, OSError, OverflowError):
        return 0.0
    return 0.0


_COL = 39  # the help's second column


def turbine_options(key: str, kinds: Mapping[str, WindKind] | None = None) -> str:
    """The spec options whose default is this TURBINE_KEYS value, e.g. 'gust: hub=, turbulent: hub='."""
    kinds = KINDS if kinds is None else kinds
    return ", ".join(f"{k.name}: {a.name}=" for k in kinds.values() for a in k.args() if a.turbine == key)


def spec_help(kinds: Mapping[str, WindKind] | None = None) -> str:
    """The `--wind` help of every command: each kind's usage, help line and option defaults."""
    kinds = KINDS if kinds is None else kinds
    lines = ["wind spec (KIND:FIELDS; speeds m/s, times s; DIR_DEG is meteorological: where the wind comes",
             "from, clockwise from north; default 270 = from the west, blowing towards +x/east):"]
    wrap = dict(width=100, initial_indent=" " * _COL, subsequent_indent=" " * _COL, break_on_hyphens=False)
    for kind in kinds.values():
        usage = "  " + kind.usage() + kind.form_tail
        text = kind.help
        if kind.options:
            text += "; defaults " + ", ".join(f"{a.name}={a.default_text()}" for a in kind.options)
        body = textwrap.fill(text, **wrap)
        if len(usage) < _COL - 1:
            lines.append(usage.ljust(_COL) + body[_COL:])
        else:
            lines += [usage, body]
        if kind.name == "log":
            lines.append(textwrap.fill(LOG_OPTIONS_HELP + "; e.g. 'log:met.dat?speed=WS_80m_Avg&dir=WD_78m&tz=+01:00"
                                       "&gaps=hold' (quoted: & is the shell's)", **wrap))
    lines.append(textwrap.fill("every kind above also takes a vertical shear profile about its hub point: shear=ALPHA "
                               "(power law), or shear_law=log and z0=M (log law), and hub=M (the turbine's hub height); "
                               "a log: takes them in its query (not a .wnd/.hh or .bts file: they carry their own)",
                               width=100, initial_indent="  ", subsequent_indent="  "))
    lines.append("examples: " + "  ".join(k.example for k in kinds.values() if k.example))
    return "\n".join(lines)


def spec_summary(kinds: Mapping[str, WindKind] | None = None) -> str:
    """One line of every kind's form (the wind node's `spec` parameter description)."""
    kinds = KINDS if kinds is None else kinds
    return "WIND SPEC: " + " ".join(k.usage(options="...") + k.form_tail for k in kinds.values())


def spec_markdown(kinds: Mapping[str, WindKind] | None = None) -> str:
    """The docs table of every kind and field (docs/wind_logs.md, checked by a test)."""
    kinds = KINDS if kinds is None else kinds

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| kind | field | unit | default | range | meaning |", "|---|---|---|---|---|---|"]
    for kind in kinds.values():
        lines.append(f"| `{kind.usage(options='...') + kind.form_tail}` | | | | | {cell(kind.help)} |")
        for a in kind.args():
            name = f"`{a.name}=`" if a in kind.options + kind.common else f"`{a.name}`"
            lines.append(f"| | {name} | {a.unit} | {cell(a.default_text())} | {cell(a.range_text())} | {cell(a.text)} |")
    return "\n".join(lines)


WIND_SPEC_HELP = spec_help()
SPEC_SUMMARY = spec_summary()
