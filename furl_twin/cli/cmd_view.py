"""`furl-twin view BAG`: a bag as a Rerun recording (3D turbine and time series)."""
from __future__ import annotations

from furl_twin.cli.common import add_config, bind_address

NAME = "view"
ORDER = 42
HELP = "turn a bag into a Rerun recording (.rrd) with a 3D turbine and time series; open or serve it"
OUTPUTS = {"output": "file", "screenshot": "file"}
DESCRIPTION = """Write a Rerun recording of a bag of the project layout (bare .mcap, .db3 or rosbag2 folder):
a 3D view of the turbine built from the config (tower, nacelle on its yaw, rotor disk with the
thrust arrow, tail folding about the furl axis, the wind arrow, the near-wake region while the vane
is in it) and time series of wind speed and direction, yaw misalignment, furl, thrust and rotor
speed. A bag written by `furl-twin compare` shows measured and twin side by side.

Without -o the .rrd goes next to the bag (<bag>.rrd). --spawn opens it in the Rerun viewer;
--serve hosts it for a browser (web viewer) and a native viewer until Ctrl-C or SIGTERM, on this
machine only unless --bind names another address; the Rerun server ends with this command."""
EXAMPLES = (
    'furl-twin view bags/paper_field.mcap --config config/paper.yaml -o out/paper_field.rrd',
    'furl-twin view bags/paper_field.mcap --config config/paper.yaml --spawn   # on a machine with a display',
)



def add_arguments(p) -> None:
    from furl_twin.cli.cmd_compare import add_bag_topics

    p.add_argument("bag", metavar="BAG", help="bag: .mcap, .db3 or rosbag2 folder")
    p.add_argument("-o", "--out", "--output", dest="output", metavar="OUT.rrd", help="recording to write (default: next to the bag)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--spawn", action="store_true", help="open the recording in the Rerun viewer")
    g.add_argument("--serve", action="store_true", help="serve the recording (web viewer + gRPC) until Ctrl-C")
    p.add_argument("--web-port", type=int, default=9090, metavar="PORT", help="web viewer port for --serve (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876, metavar="PORT", help="gRPC port for --serve (default 9876)")
    p.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                   help="address --serve listens on (default 127.0.0.1, this machine only; 0.0.0.0 or :: for every interface)")
    p.add_argument("--screenshot", metavar="FILE.png",
                   help="also save a screenshot of the view from a headless Rerun viewer (needs Vulkan, e.g. Mesa lavapipe)")
    p.add_argument("--at", type=float, default=0.0, metavar="S", help="time of the screenshot, s from the start (default 0)")
    add_config(p)
    add_bag_topics(p)


def default_rrd(bag: str):
    from pathlib import Path

    p = Path(bag)
    return p.with_suffix(".rrd") if p.suffix in (".mcap", ".db3") else p.parent / f"{p.name}.rrd"


def write_view(args, out) -> dict:
    """Read the bag and write the recording; returns what was drawn."""
    import numpy as np

    from furl_twin.cli.cmd_compare import load, warn_recovered
    from furl_twin.io import rerun_export as rx
    from furl_twin.io.config import load_config

    spec = load_config(args.config)
    m = load(args)
    warn_recovered(m)
    rot = m.rotor_speed if np.isfinite(m.rotor_speed).any() else None
    traces = {"measured": rx.JointTrace(m.t, m.yaw, m.furl, rot, m.thrust_t, m.thrust)}
    if m.twin is not None:
        tw = m.twin
        traces["twin"] = rx.JointTrace(tw["t"], tw["yaw"], tw["furl"],
                                       tw["rotor_speed"] if np.isfinite(tw["rotor_speed"]).any() else None,
                                       tw.get("thrust_t"), tw.get("thrust"))
    rx.write_recording(out, spec.values, rx.WindTrace(m.wind_t, m.wind_xy), traces, title=f"{m.path}")
    return {"rrd": str(out), "traces": list(traces), "samples": int(m.t.size), "duration_s": m.duration_s,
            "recovered": m.recovered}


def screenshot(rrd, png, at_s: float) -> None:
    """Open the recording in a headless Rerun viewer, put the time cursor at `at_s` and save the window."""
    import os
    import socket
    import time
    from pathlib import Path

    from furl_twin.io.rerun_export import TIMELINE, RerunError
    from furl_twin.io.rerun_server import rerun_executable

    try:
        from rerun.experimental import ViewerClient
    except ImportError as e:
        raise RerunError(f"--screenshot needs rerun-sdk's viewer client ({e})") from None
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    viewer = None
    os.environ.setdefault("RUST_LOG", "error")  # the viewer inherits it: keep its start-up chatter off the terminal
    try:
        viewer = ViewerClient.spawn(headless=True, port=port, hide_welcome_screen=True, executable_path=rerun_executable())
        viewer.open(str(Path(rrd).resolve()))
        viewer.set_time(TIMELINE, duration=float(at_s), play_state="paused")
        time.sleep(1.0)  # let the views settle on the new time
        viewer.save_screenshot(str(Path(png).resolve()))
    except RerunError:
        raise
    except Exception as e:
        raise RerunError(f"--screenshot {png}: the headless viewer failed ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    finally:
        if viewer is not None:
            try:
                viewer.quit()
            except Exception:
                pass


def run(args) -> int:
    from pathlib import Path

    from furl_twin.cli.common import ArgError, check_output
    from furl_twin.io.rerun_server import rerun_executable

    out = Path(args.output) if args.output else check_output(default_rrd(args.bag), "--output", args.force)
    if out.suffix != ".rrd":
        raise ArgError(f"-o {out}: the recording must end in .rrd")
    if args.screenshot and Path(args.screenshot).suffix.lower() != ".png":
        raise ArgError(f"--screenshot {args.screenshot}: the screenshot must be a .png file")
    bind = bind_address(args.bind)
    info = write_view(args, out)
    salvaged = " of a bag cut short, salvaged" if info["recovered"] else ""
    print(f"furl-twin view: wrote {out} ({', '.join(info['traces'])}, {info['samples']} samples, "
          f"{info['duration_s']:.1f} s{salvaged})")
    if args.screenshot:
        screenshot(out, args.screenshot, args.at)
        print(f"  screenshot at {args.at:g} s: {args.screenshot}")
    if args.spawn:
        return spawn_viewer(out, rerun_executable())
    elif args.serve:
        return serve(out, bind, args.web_port, args.grpc_port)
    return 0


def spawn_viewer(rrd, executable: str, settle_s: float = 2.0) -> int:
    """Open `rrd` in a Rerun viewer of its own; say so only if it is still running after `settle_s`
    (on a headless machine it dies at once: that is one RerunError, exit 2, naming why)."""
    import subprocess

    from furl_twin.io.rerun_export import RerunError, no_display

    why = no_display()
    if why:
        raise RerunError(f"--spawn: {why}; the recording is written: open it with `rerun {rrd}` on a machine "
                         "with a display, or use --serve")
    proc = subprocess.Popen([executable, str(rrd)], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        code = proc.wait(timeout=settle_s)
    except subprocess.TimeoutExpired:
        print(f"  opened in the Rerun viewer (pid {proc.pid})")
        return 0
    last = (proc.stderr.read().decode("utf-8", "replace").strip().splitlines() or [""])[-1][:160]
    raise RerunError(f"--spawn: the Rerun viewer exited at once (code {code}{': ' + last if last else ''}); the "
                     f"recording is written: {rrd}")


def serve(rrd, bind: str, web_port: int, grpc_port: int) -> int:
    """Host `rrd` with the Rerun CLI's web viewer and gRPC server on `bind` until Ctrl-C or SIGTERM;
    the server (`io.rerun_server.RerunServer`) ends with this command, however it ends."""
    from furl_twin.io.rerun_server import RerunServer, sigterm_interrupts

    host = "localhost" if bind in ("127.0.0.1", "::1") else bind
    print(f"  serving on {bind}: open http://{host}:{web_port} (Ctrl-C stops)", flush=True)
    server = RerunServer.web(rrd, bind, web_port, grpc_port)
    try:
        with sigterm_interrupts():
            return server.wait()
    finally:
        server.stop()
