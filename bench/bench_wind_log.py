#!/usr/bin/env python3
"""Benchmark of streaming a day of 20 Hz field wind log (1 728 000 rows) through `log:`.

    python bench/bench_wind_log.py [--rows 1728000] [--keep DIR] [--json]
    python bench/bench_wind_log.py --bad-last 10000000 [--keep DIR] [--json]

Writes a logger-style CSV (ISO time stamps, speed, direction, a vertical component, a `NAN` cell
every hour) with `write_day_log`, then reads it in a fresh process as `furl-twin run --wind log:...`
does (`parse_wind_spec`), whole and as a 10-minute window, and prints the wall time and the peak
resident memory of each (Linux: VmHWM of /proc/self/status, reset by clear_refs after the imports,
so it is the read's own peak), and the resident memory before reading (figures in docs/wind_logs.md).

`--bad-last ROWS` (issue 10) instead writes a plain `time_s,speed_mps,direction_deg` CSV of ROWS
rows at 20 Hz whose last speed cell is not a number, and measures how long the reader takes to
refuse it and at what peak memory; the refusal must name the last line (figures in
docs/reliability.md).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

START = "2024-03-14T00:00:00"


def write_day_log(path: Path, rows: int = 1_728_000, rate_hz: float = 20.0) -> None:
    """Up to a day at `rate_hz`: `TIMESTAMP,WS_Avg,WD,Uz` with ISO stamps from 2024-03-14T00:00:00, a
    speed of period 600 s, a direction of 3600 s, an up-wind of 7 s, and speed `NAN` in row 7 of
    every hour (the signals repeat hourly, so one hour is formatted and its stamps' hour replaced)."""
    import numpy as np

    per_hour = int(round(3600 * rate_hz))
    if rows > 24 * per_hour:
        raise ValueError(f"at most a day ({24 * per_hour} rows)")
    k = np.arange(per_hour)
    t = k / rate_hz
    stamps = (np.datetime64(START, "us") + np.rint(t * 1e6).astype(np.int64)).astype("datetime64[ms]").astype(str)
    speed = np.round(10.0 + 3.0 * np.sin(2 * np.pi * t / 600.0), 2).astype(str)
    speed[7] = "NAN"
    direction = np.round(270.0 + 20.0 * np.sin(2 * np.pi * t / 3600.0), 1).astype(str)
    uz = np.round(0.3 * np.sin(2 * np.pi * t / 7.0), 2).astype(str)
    line = stamps
    for col in (speed, direction, uz):
        line = np.strings.add(np.strings.add(line, ","), col)
    line = np.strings.add(line, "\n")
    ends = np.cumsum(np.strings.str_len(line))
    hour = "".join(line.tolist())
    with open(path, "w", encoding="utf-8") as f:
        f.write("TIMESTAMP,WS_Avg,WD,Uz\n")
        for h in range(0, rows, per_hour):
            n = min(per_hour, rows - h)
            f.write(hour[:int(ends[n - 1])].replace("T00:", f"T{h // per_hour:02d}:"))


_READ = """
import json, sys, time
sys.path.insert(0, {root!r})
from furl_twin.wind.spec import parse_wind_spec


def status(key):
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith(key + ":")) / 1024


with open("/proc/self/clear_refs", "w") as f:   # the high-water mark restarts from what is resident now
    f.write("5")
before = status("VmRSS")
t0 = time.perf_counter()
try:
    src = parse_wind_spec({spec!r})
except Exception as e:
    print(json.dumps({{"wall_s": time.perf_counter() - t0, "peak_rss_mb": status("VmHWM"), "rss_before_mb": before,
                      "error": str(e), "error_type": type(e).__name__}}))
    sys.exit(0)
wall = time.perf_counter() - t0
print(json.dumps({{"wall_s": wall, "peak_rss_mb": status("VmHWM"), "rss_before_mb": before,
                  "samples": int(src.t.size), "table_mb": (src.t.nbytes + src.vx.nbytes + src.vy.nbytes
                  + (src.vz.nbytes if src.vz is not None else 0)) / 2**20}}))
"""


def write_bad_last_log(path: Path, rows: int, rate_hz: float = 20.0, block: int = 1_000_000) -> None:
    """`time_s,speed_mps,direction_deg` at `rate_hz`, `rows` rows, the last speed cell `8.0x`."""
    import numpy as np

    with open(path, "w", encoding="utf-8") as f:
        f.write("time_s,speed_mps,direction_deg\n")
        for a in range(0, rows, block):
            k = np.arange(a, min(rows, a + block))
            t = k / rate_hz
            speed = 10.0 + 3.0 * np.sin(2 * np.pi * t / 600.0)
            direction = 270.0 + 20.0 * np.sin(2 * np.pi * t / 3600.0)
            lines = [f"{x:.2f},{v:.2f},{d:.1f}" for x, v, d in zip(t.tolist(), speed.tolist(), direction.tolist())]
            if k[-1] == rows - 1:
                lines[-1] = f"{t[-1]:.2f},8.0x,270.0"
            f.write("\n".join(lines) + "\n")


def measure(spec: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _READ.format(root=str(ROOT), spec=spec)], check=True,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_728_000)
    ap.add_argument("--keep", metavar="DIR", help="write the log here and keep it (default: a temporary folder)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--bad-last", type=int, metavar="ROWS", help="a CSV of ROWS rows with a bad last cell (issue 10)")
    a = ap.parse_args(argv)
    folder = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="furl_twin_windlog_"))
    folder.mkdir(parents=True, exist_ok=True)
    if a.bad_last:
        return bad_last(folder, a.bad_last, a.keep is not None, a.json)
    path = folder / "day_20hz.csv"
    t0 = time.perf_counter()
    if not path.exists():
        write_day_log(path, a.rows)
    made = time.perf_counter() - t0
    result = {"rows": a.rows, "file_mb": path.stat().st_size / 2**20, "write_s": made,
              "whole": measure(f"log:{path}"),
              "window_10min": measure(f"log:{path}?from=2024-03-14T12:00:00Z&to=2024-03-14T12:10:00Z")}
    if not a.keep:
        path.unlink()
        folder.rmdir()
    if a.json:
        print(json.dumps(result))
    else:
        print(f"{a.rows} rows, {result['file_mb']:.0f} MB file")
        for name in ("whole", "window_10min"):
            r = result[name]
            print(f"  {name}: {r['wall_s']:.2f} s, peak RSS {r['peak_rss_mb']:.0f} MB (before reading "
                  f"{r['rss_before_mb']:.0f} MB), {r['samples']} samples, table {r['table_mb']:.1f} MB")
    return 0


def bad_last(folder: Path, rows: int, keep: bool, as_json: bool) -> int:
    """Time and peak memory of refusing a log whose last row is bad; the error must name that line."""
    path = folder / f"bad_last_{rows}.csv"
    t0 = time.perf_counter()
    if not path.exists():
        write_bad_last_log(path, rows)
    made = time.perf_counter() - t0
    result = {"rows": rows, "file_mb": path.stat().st_size / 2**20, "write_s": made,
              "load_avg_before": os.getloadavg(), "refused": measure(f"log:{path}")}
    result["load_avg_after"] = os.getloadavg()
    err = result["refused"].get("error", "")
    result["names_last_line"] = f"{path.name}:{rows + 1}:" in err
    if not keep:
        path.unlink()
        folder.rmdir()
    if as_json:
        print(json.dumps(result))
    else:
        r = result["refused"]
        print(f"{rows} rows, {result['file_mb']:.0f} MB file: refused in {r['wall_s']:.2f} s at peak RSS "
              f"{r['peak_rss_mb']:.0f} MB (before reading {r['rss_before_mb']:.0f} MB)\n  {r.get('error_type')}: {err}")
    return 0 if result["names_last_line"] else 1


if __name__ == "__main__":
    sys.exit(main())
