#!/usr/bin/env python3
"""Make the sample field wind logs in bags/ (see bags/README.md) from bags/field_wind.csv: deterministic.

    python scripts/make_sample_logs.py [--out bags] [--force]

Both are synthetic: the wind of bags/field_wind.csv written the way loggers write it, so a test can
read each back to the same wind (test/test_field_logs.py).
- met_mast_toa5.dat: a Campbell Scientific TOA5 file of a sonic anemometer at 10 Hz (the log's first
  180 s): components Ux (east), Uy (north), Uz (up, a made-up 0.3 m/s oscillation) in m/s, a sonic
  temperature and a diagnostic word; the logger clock is local time (CET, UTC+01:00) with no zone;
  Uy is "NAN" in three rows (dropped samples).
- scada_gap.csv: a SCADA-style export at 1 Hz (all 600 s, every 10th sample), `;`-separated,
  stamps `dd/mm/yyyy hh:mm:ss` in Europe/Paris time, speed in km/h, the logger sentinel -9999 (and
  9999 for the vane) in a few cells, one empty cell, and a 90 s gap (t = 300..390 s) where the
  link stopped.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

START_UTC = np.datetime64("2024-03-14T10:00:00", "ms")   # bags/field_wind.mcap's first stamp
CET = np.timedelta64(3600, "s")                            # Europe/Paris in March 2024 (before DST)
TOA5_DURATION_S = 180.0
TOA5_NAN_ROWS = (400, 401, 1200)
SCADA_STEP = 10                                            # every 10th 10 Hz sample: 1 Hz
SCADA_GAP_S = (300.0, 390.0)                               # rows strictly inside are missing
SCADA_SPEED_SENTINEL_S = (50.0, 51.0)
SCADA_DIR_SENTINEL_S = (500.0,)
SCADA_EMPTY_DIR_S = (120.0,)


def field_log():
    """(t s, speed m/s, direction deg) of bags/field_wind.csv (3 comment lines, then the header)."""
    a = np.loadtxt(ROOT / "bags" / "field_wind.csv", delimiter=",", skiprows=4)
    return a[:, 0], a[:, 1], a[:, 2]


def toa5_stamp(t: np.ndarray) -> list[str]:
    """TOA5's `"2024-03-14 11:00:00.1"` (local), no fraction on whole seconds."""
    local = START_UTC + CET + np.rint(t * 1000).astype(np.int64) * np.timedelta64(1, "ms")
    out = []
    for s in local.astype(str):
        date, clock = s.split("T")
        clock = clock.rstrip("0").rstrip(".")
        out.append(f"{date} {clock}")
    return out


def write_toa5(path: Path, t, speed, direction) -> None:
    from furl_twin.model.frames import wind_velocity

    keep = t <= TOA5_DURATION_S + 1e-9
    t, speed, direction = t[keep], speed[keep], direction[keep]
    uv = wind_velocity(speed, direction)
    uz = 0.3 * np.sin(2 * np.pi * t / 7.0)
    lines = ['"TOA5","furl_twin_sample (synthetic: scripts/make_sample_logs.py)","CR3000","1234",'
             '"CR3000.Std.32","CPU:sonic.CR3","4321","ts_data"',
             '"TIMESTAMP","RECORD","Ux","Uy","Uz","Ts","diag_sonic"',
             '"TS","RN","m/s","m/s","m/s","C","unitless"',
             '"","","Smp","Smp","Smp","Smp","Smp"']
    for k, stamp in enumerate(toa5_stamp(t)):
        uy = '"NAN"' if k in TOA5_NAN_ROWS else f"{uv[k, 1]:.3f}"
        lines.append(f'"{stamp}",{k},{uv[k, 0]:.3f},{uy},{uz[k]:.3f},{11.5 + 0.01 * (k % 7):.2f},0')
    path.write_text("\r\n".join(lines) + "\r\n")


def _near(t: np.ndarray, times) -> np.ndarray:
    return np.isin(np.round(t, 6), np.round(np.asarray(times, dtype=float), 6))


def write_scada(path: Path, t, speed, direction) -> None:
    t, speed, direction = t[::SCADA_STEP], speed[::SCADA_STEP], direction[::SCADA_STEP]
    keep = ~((t > SCADA_GAP_S[0]) & (t < SCADA_GAP_S[1]))
    t, speed, direction = t[keep], speed[keep], direction[keep]
    local = START_UTC + CET + np.rint(t * 1000).astype(np.int64) * np.timedelta64(1, "ms")
    stamps = [f"{s[8:10]}/{s[5:7]}/{s[0:4]} {s[11:19]}" for s in local.astype("datetime64[s]").astype(str)]
    kmh = [f"{3.6 * v:.3f}" for v in speed]
    wd = [f"{d:.1f}" for d in direction]
    for i in np.flatnonzero(_near(t, SCADA_SPEED_SENTINEL_S)):
        kmh[i] = "-9999"
    for i in np.flatnonzero(_near(t, SCADA_DIR_SENTINEL_S)):
        wd[i] = "9999"
    for i in np.flatnonzero(_near(t, SCADA_EMPTY_DIR_S)):
        wd[i] = ""
    power = np.minimum(0.0006 * speed ** 3, 1.2)
    lines = ["# SCADA-style export, synthetic: written by scripts/make_sample_logs.py from bags/field_wind.csv",
             "Date/Time;WS_80m_Avg [km/h];WD_78m [deg];P_Avg [kW]"]
    lines += [f"{a};{b};{c};{p:.3f}" for a, b, c, p in zip(stamps, kmh, wd, power)]
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "bags"), help="folder (default bags/)")
    ap.add_argument("--force", action="store_true", help="replace existing samples")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    names = ("met_mast_toa5.dat", "scada_gap.csv")
    for n in names:
        if (out / n).exists() and not a.force:
            print(f"{out / n} exists (use --force to replace)")
            return 1
    t, speed, direction = field_log()
    write_toa5(out / names[0], t, speed, direction)
    write_scada(out / names[1], t, speed, direction)
    for n in names:
        print(f"{out / n}: {(out / n).stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
