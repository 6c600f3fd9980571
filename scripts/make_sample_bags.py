#!/usr/bin/env python3
"""Make the small sample bags in bags/ (see bags/README.md): deterministic, a few MB in all.

    python scripts/make_sample_bags.py [--out bags] [--force]

- field_wind.csv / field_wind.mcap: a field-style 10-minute anemometer log at 10 Hz (IEC Kaimal
  turbulence, TI 15 %, on a mean that rises through two gust fronts, with two direction changes),
  rounded as a cup anemometer and vane logger would (0.01 m/s, 0.1 deg). The bag holds /wind only
  (Vector3Stamped, stamped from 2024-03-14 10:00:00 UTC).
- paper_field.mcap: the paper turbine (config/paper.yaml) driven by that log, the output of
  `furl-twin run --config config/paper.yaml --wind log:bags/field_wind.csv --duration 600 --rate 20`.
- swrt_edg01.mcap / swrt_edc01.mcap: OpenFAST's SWRT gust and direction-change results converted by
  `furl-twin import-openfast-output` (/wind, /joint_states yaw furl rotor, /rotor/thrust).
"""
from __future__ import annotations

import argparse
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))

from paths import SWRT  # noqa: E402  (the repository's reference/swrt)

FIELD_DURATION_S = 600.0
FIELD_RATE_HZ = 10.0
FIELD_SEED = 2024
FIELD_TI = 0.15
FIELD_START_NS = 1710410400 * 1_000_000_000  # 2024-03-14 10:00:00 UTC
SWRT_CASES = {"swrt_edg01.mcap": "SWRT_YFree_VS_EDG01", "swrt_edc01.mcap": "SWRT_YFree_VS_EDC01"}


def _step(t: np.ndarray, t0: float, width: float) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh((t - t0) / width))


def field_mean(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean speed (m/s) and meteorological direction (deg) of the field log: fronts and veers."""
    speed = (8.0 + 6.5 * (_step(t, 150.0, 12.0) - _step(t, 260.0, 20.0))
             + 8.0 * (_step(t, 420.0, 8.0) - _step(t, 500.0, 15.0)) + 1.5 * np.sin(2 * math.pi * t / 230.0))
    direction = 262.0 + 35.0 * _step(t, 120.0, 10.0) - 60.0 * _step(t, 330.0, 15.0) + 6.0 * np.sin(2 * math.pi * t / 170.0)
    return speed, direction


def field_wind(duration_s: float = FIELD_DURATION_S, rate_hz: float = FIELD_RATE_HZ, seed: int = FIELD_SEED):
    """(t s, speed m/s, direction deg) of the field-style log, rounded like a logger."""
    from furl_twin.model.frames import heading_to_met_dir, met_dir_to_heading
    from furl_twin.wind import Turbulent

    t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
    v_mean, d_mean = field_mean(t)
    # unit-mean Kaimal turbulence (u along, v across the mean wind), scaled by the local mean speed
    turb = Turbulent(10.0, FIELD_TI, seed, 270.0, duration_s=duration_s).velocity(t) / 10.0
    u, v = turb[:, 0] - 1.0, turb[:, 1]
    h = met_dir_to_heading(d_mean)
    along = v_mean * (1.0 + u)
    across = v_mean * v
    vx = along * np.cos(h) - across * np.sin(h)
    vy = along * np.sin(h) + across * np.cos(h)
    speed = np.round(np.hypot(vx, vy), 2)
    direction = np.round(heading_to_met_dir(np.arctan2(vy, vx)), 1) % 360.0
    return t, speed, direction


def write_field_csv(path: Path, t, speed, direction) -> None:
    head = ("# field-style anemometer log made by scripts/make_sample_bags.py (synthetic: IEC Kaimal turbulence,\n"
            f"# TI {FIELD_TI:.2f}, seed {FIELD_SEED}, two gust fronts and two direction changes); 10 Hz,\n"
            "# speed rounded to 0.01 m/s, direction (meteorological: from, clockwise from north) to 0.1 deg\n")
    rows = "\n".join(f"{a:.1f},{b:.2f},{c:.1f}" for a, b, c in zip(t, speed, direction))
    path.write_text(head + "time_s,speed_mps,direction_deg\n" + rows + "\n")


def write_field_bag(path: Path, t, speed, direction) -> None:
    from furl_twin.io.bag import BagWriter, cdr, layout
    from furl_twin.model.frames import wind_velocity

    stamps = FIELD_START_NS + np.rint(t * 1e9).astype(np.int64)
    xy = wind_velocity(speed, direction)
    rows = cdr.vector3_stamped_rows(stamps, np.column_stack([xy, np.zeros(t.size)]), layout.WIND_FRAME)
    with BagWriter(path) as w:
        w.add_topic(layout.WIND, layout.TOPIC_TYPES[layout.WIND])
        w.write_rows([layout.WIND], stamps, [rows])


def furl_twin(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "furl_twin", *args], cwd=ROOT, check=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "bags"), help="folder (default bags/)")
    ap.add_argument("--force", action="store_true", help="replace existing samples")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    names = ["field_wind.csv", "field_wind.mcap", "paper_field.mcap", *SWRT_CASES]
    for n in names:
        if (out / n).exists():
            if not a.force:
                print(f"{out / n} exists (use --force to replace)")
                return 1
            (out / n).unlink()
    t, speed, direction = field_wind()
    write_field_csv(out / "field_wind.csv", t, speed, direction)
    write_field_bag(out / "field_wind.mcap", t, speed, direction)
    furl_twin("run", "--config", str(ROOT / "config" / "paper.yaml"), "--wind", f"log:{out / 'field_wind.csv'}",
              "--duration", f"{FIELD_DURATION_S:g}", "--rate", "20", "--out", str(out / "paper_field.mcap"))
    for name, case in SWRT_CASES.items():
        furl_twin("import-openfast-output", str(SWRT / case / f"{case}.outb"), "-o", str(out / name))
    for n in names:
        print(f"{out / n}: {(out / n).stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
