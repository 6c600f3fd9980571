"""`furl-twin run`: the twin offline, as fast as it can, with a summary."""
from __future__ import annotations

import contextlib
import math
import sys
from pathlib import Path

import numpy as np

from furl_twin.cli import common
from furl_twin.cli.common import (add_config, add_initial, add_set, add_wind, add_window, positive_float, print_json,
                                  replace_existing, writing)
from furl_twin.model import params as P

NAME = "run"
ORDER = 10
HELP = "run the twin offline and print a summary"
EXAMPLES = (
    'furl-twin run --wind sine:12,3,50 --duration 120 -o out/run.mcap',
    'furl-twin run --config config/swrt.yaml --wind log:bags/field_wind.csv --initial furl_deg=5 --set MT=9 --json',
)

OUTPUTS = {"out": "file", "csv": "file", "rerun": "rrd"}


def add_arguments(p) -> None:
    add_config(p)
    add_wind(p)
    add_window(p)
    p.add_argument("--duration", type=positive_float("--duration"), default=300.0, metavar="SECONDS",
                   help="simulated time (default 300 s)")
    p.add_argument("--rate", type=positive_float("--rate"), default=100.0, metavar="HZ",
                   help="output (and wind sampling) rate (default 100 Hz)")
    p.add_argument("-o", "--out", metavar="FILE.mcap", help="write the run, in the format its name says: FILE.mcap an "
                   "MCAP bag, a name without extension a rosbag2 bag folder (project bag layout; a log wind with absolute "
                   "times, e.g. a time-stamped log or a bag, keeps them: t = 0 is its start), FILE.csv the time series "
                   "as --csv writes it")
    p.add_argument("--start-time", type=common.start_time_ns, default=None, metavar="TIME",
                   help=common.START_TIME_HELP.replace("(default: 0,", "(default: a time-stamped wind log's start, else 0,"))
    p.add_argument("--csv", metavar="FILE", help="write the time series as CSV")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_initial(p)
    add_set(p)
    p.add_argument("--rerun", metavar="TARGET", nargs="?", const="spawn",
                   help="stream the run to Rerun: 'spawn' (default: start a viewer), 'serve' (host it until Ctrl-C), "
                        "a rerun+http://HOST:PORT/proxy URL, or FILE.rrd")
    common.add_rerun_serve(p)


def write_csv(path: str, out, j: int = 0) -> None:
    """Time series of turbine j: angles in degrees, loads in SI."""
    from furl_twin.model.frames import heading_to_met_dir

    w = out.wind[:, j]
    cols = {
        "time_s": out.t,
        "wind_speed_mps": np.hypot(w[:, 0], w[:, 1]),
        "wind_direction_deg": heading_to_met_dir(np.arctan2(w[:, 1], w[:, 0])),
        "yaw_deg": np.degrees(out.yaw[:, j]),
        "furl_deg": np.degrees(out.furl[:, j]),
        "yaw_error_deg": np.degrees(out.yaw_error[:, j]),
        "yaw_rate_dps": np.degrees(out.yaw_rate[:, j]),
        "furl_rate_dps": np.degrees(out.furl_rate[:, j]),
        "rotor_speed_rpm": out.rotor_speed[:, j] * 30.0 / math.pi,
        "thrust_n": out.thrust[:, j],
        "power_w": out.power[:, j],
        "vane_speed_mps": out.vane_speed[:, j],
        "wake_deficit": out.wake_deficit[:, j],
        "stop_contact": out.stop_contact[:, j],
    }
    data = np.column_stack(list(cols.values()))
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")


def write_bag(path: str, out, axis: np.ndarray, j: int = 0, start_time_ns: int = 0, source=None, spec: str | None = None) -> None:
    """Turbine j's run as a bag: the values the live sim node publishes (furl_twin.io.bag.layout).
    `/wind` is the hub point's; the bag's metadata (rosbag2 custom_data) names the wind spec and the
    source it made (`furl_twin.wind_spec`, `furl_twin.wind`: a full field's file or generator)."""
    from furl_twin.io.bag import layout, write_run_bag
    from furl_twin.model.frames import rotor_frame

    d = out.data[:, j]
    pos, vel, eff = layout.joint_state_values(d)
    force, torque = layout.wrench_values(d, rotor_frame(axis))
    wind = out.wind[:, j] if out.wind_z is None else np.column_stack([out.wind[:, j], out.wind_z[:, j]])
    write_run_bag(path, out.t, wind, pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], eff[:, 0], eff[:, 1],
                  thrust_xyz=force, rotor_angle=pos[:, 2], rotor_speed=vel[:, 2], rotor_effort=eff[:, 2],
                  thrust_torque=torque, start_time_ns=start_time_ns,
                  custom_data=None if source is None else {"furl_twin.wind_spec": str(spec), "furl_twin.wind": source.describe()})


def log_start_ns(wind) -> int:
    """The bag's stamp of t = 0 when --start-time is not given: a log wind's absolute start
    (`epoch_s`), else 0."""
    epoch = getattr(wind, "epoch_s", None)
    return 0 if epoch is None else int(round(epoch * 1e9))


def thrust_in_rotor_frame(out, axis: np.ndarray, j: int = 0) -> np.ndarray:
    """Rotor force of turbine j in frame `rotor` (see frames.rotor_frame), from its N components."""
    from furl_twin.io.bag import layout
    from furl_twin.model.frames import rotor_frame

    return layout.wrench_values(out.data[:, j], rotor_frame(axis))[0]


def stream_rerun(target: str, values: dict, out, axis: np.ndarray, title: str, serve: dict | None = None) -> str:
    """Send the run to Rerun (`--rerun`); 'serve' keeps serving (on `serve`'s bind and port) until
    Ctrl-C or SIGTERM, and its server ends with this process."""
    from furl_twin.io.rerun_export import RerunStream
    from furl_twin.io.rerun_server import stop_requests

    with stop_requests() if target == "serve" else contextlib.nullcontext() as stop, \
            RerunStream(values, target, title=title, **(serve or {})) as rs:
        rs.log_arrays(out.t, out.yaw[:, 0], out.furl[:, 0], out.wind[:, 0], thrust_in_rotor_frame(out, axis),
                      out.rotor_speed[:, 0])
        if target == "serve":
            rs.serve_until(stop)
    return str(Path(target).resolve()) if target.endswith(".rrd") else target


def out_format(path: str) -> str:
    """'bag' (FILE.mcap, or a bag folder: no extension) or 'csv' (FILE.csv) from --out's name; ArgError otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix in ("", ".mcap"):
        return "bag"
    if suffix == ".csv":
        return "csv"
    raise common.ArgError(f"--out {path}: unknown output format {suffix!r}; name it FILE.mcap (MCAP bag), FOLDER "
                          "(rosbag2 bag folder) or FILE.csv (the time series)")


def initial_state(twin, wind, initial: str) -> dict:
    """Aligns the twin's yaw with the first wind sample unless --initial gives it; the state it starts from."""
    _, align = common.parse_initial(initial)
    yaw = common.aligned_yaw_deg(wind.velocity3(np.zeros(1)).reshape(-1)) if align else None
    if yaw is not None:
        twin.set_state(yaw=math.radians(yaw))
    x = twin.x[0]
    return {"yaw_deg": math.degrees(x[0]), "furl_deg": math.degrees(x[1]), "rotor_rpm": x[4] * 30.0 / math.pi,
            "yaw": "aligned with the first wind sample" if yaw is not None else
            ("--initial" if initial not in ("aligned", "config") else "the config's yaw0_deg")}


def past_the_end(wind, duration: float) -> float:
    """The run's duration for a log wind shorter than it: its end (after_end=stop, the default,
    said on stderr) or the whole --duration with its last sample held (after_end=hold, and a log
    of one row: a constant wind)."""
    end = getattr(wind, "duration", math.inf)
    if getattr(wind, "after_end", "hold") != "stop" or not math.isfinite(end) or end <= 0.0 or duration <= end + 1e-9:
        return duration
    print(f"furl-twin run: the wind log ends at {end:g} s, before --duration {duration:g} s: the run stops there "
          "(after_end=hold holds its last sample instead)", file=sys.stderr, flush=True)
    return end


def run(args) -> int:
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec, turbine_defaults
    from furl_twin.sim import kernels
    from furl_twin.sim.runner import run as run_twin
    from furl_twin.sim.twin import Twin

    if not kernels.cached():
        print(f"furl-twin run: {kernels.COMPILE_NOTICE} ...", file=sys.stderr, flush=True)
    serve = common.rerun_serve_options(args) if args.rerun == "serve" else None
    out_kind = out_format(args.out) if args.out else None
    start_values, _ = common.parse_initial(args.initial)
    spec = load_config(args.config, **{**common.config_changes(args.set), **start_values})
    wind = parse_wind_spec(args.wind, duration_s=args.duration, t_from=args.t_from, t_to=args.t_to,
                           turbine=turbine_defaults(spec.values))
    twin = Twin(spec)
    start = initial_state(twin, wind, args.initial)
    duration = past_the_end(wind, args.duration)
    r = run_twin(twin, wind, duration, rate_hz=args.rate)
    s = r.summary()
    s["config"] = spec.source
    s["wind"] = args.wind
    s["initial"] = start
    if args.set:
        s["set"] = common.config_changes(args.set)
    report = getattr(wind, "report", None)
    if report is not None:
        s["wind_log"] = report.as_dict()
    if hasattr(report, "recovered"):  # a log:BAG wind: the salvaged files of a bag cut short, [] if whole
        s["recovered"] = report.recovered
        if report.recovered:
            print(f"furl-twin run: {report.salvaged_text()}", file=sys.stderr, flush=True)
    if getattr(wind, "epoch_s", None) is not None:
        from furl_twin.wind.fieldlog import epoch_text

        s["wind_start"] = epoch_text(wind.epoch_s)
    if out_kind == "bag":
        if args.force:
            replace_existing(args.out)
        stamp0 = args.start_time if args.start_time is not None else log_start_ns(wind)
        write_bag(args.out, r.out, twin.params[0, P.RAX:P.RAX + 3], start_time_ns=stamp0, source=wind, spec=args.wind)
        s["bag"] = str(Path(args.out).resolve())
    elif out_kind == "csv":
        write_csv(args.out, r.out)
        s["csv"] = str(Path(args.out).resolve())
    if args.csv:
        with writing({"--csv": args.csv}):  # the bag of --out, written first, stays complete
            write_csv(args.csv, r.out)
        s["csv"] = str(Path(args.csv).resolve())
    if args.rerun:
        s["rerun"] = stream_rerun(args.rerun, spec.values, r.out, twin.params[0, P.RAX:P.RAX + 3], f"furl-twin run {args.wind}",
                                  serve=serve)
    if args.json:
        print_json(s)
    else:
        f = s["final"]
        print(f"furl-twin run: {spec.values['name']} in {args.wind} for {s['sim_time_s']:.1f} s "
              f"({s['realtime_factor']:.0f}x real time, physics step {twin.dt * 1e3:.2f} ms; "
              f"kernels loaded in {s['compile_time_s']:.1f} s before)")
        print(f"  final: yaw {f['yaw_deg']:.2f} deg, furl {f['furl_deg']:.2f} deg, yaw error {f['yaw_error_deg']:.2f} deg,"
              f" wind {f['wind_speed_mps']:.2f} m/s")
        print(f"  max furl {s['max_furl_deg']:.2f} deg, max |yaw error| {s['max_abs_yaw_error_deg']:.2f} deg")
        if s.get("envelope_violations"):
            print(f"  outside the physical envelope: {s['envelope_violations']} sample(s) (docs/reliability.md)")
        if report is not None:
            print(f"  wind log: {report.summary()}")
        if "wind_start" in s:
            print(f"  wind starts at {s['wind_start']}" + (" (the bag's t = 0)" if "bag" in s else ""))
        print(f"  initial: yaw {start['yaw_deg']:.2f} deg ({start['yaw']}), furl {start['furl_deg']:.2f} deg, "
              f"rotor {start['rotor_rpm']:.1f} rpm")
        if "bag" in s:
            print(f"  wrote bag: {s['bag']}")
        if "csv" in s:
            print(f"  wrote csv: {s['csv']}")
    return 0
