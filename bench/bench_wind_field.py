"""The wind field's speed targets (issue 21): `python bench/bench_wind_field.py [--json]`.

- reading reference/swrt/openfast_v5_fullfield/FF16A.bts (4 MB, 15 x 15 points, 3010 frames):
  `log:` spec to a GridField, in a process where the readers are already imported (best of 5, wall s),
  and the first read in a fresh process after importing the spec parser (the read imports weio and
  pandas itself; target <= 1 s);
- generating a 600 s SWRT full field (`fullfield:16,0.176,1` with the SWRT's hub and diameter:
  7 x 7 points over 8.1 m, 0.05 s; best of 3, wall s; target <= 5 s);
- one replay's worth of linear fields: 12,500 disk fits (125 s at 100 Hz) of FF16A.
Figures in docs/wind_logs.md.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BTS = ROOT / "reference" / "swrt" / "openfast_v5_fullfield" / "FF16A.bts"
SWRT = {"rotor_diameter_m": 5.8, "hub_height_m": 34.61888}
COLD = f"import time; from furl_twin.wind.spec import parse_wind_spec; t0 = time.perf_counter(); " \
       f"parse_wind_spec('log:{BTS}'); print(time.perf_counter() - t0)"


def best(f, n: int) -> float:
    out = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t0)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import numpy as np

    from furl_twin.wind.spec import parse_wind_spec

    cold = float(subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True,
                                cwd=ROOT).stdout.strip())
    warm = best(lambda: parse_wind_spec(f"log:{BTS}"), 5)
    gen = best(lambda: parse_wind_spec("fullfield:16,0.176,1", turbine=SWRT), 3)
    field = parse_wind_spec(f"log:{BTS}?from=25")
    t = np.arange(0.0, 125.0, 0.01)
    fits = best(lambda: field.linear_field(t, (0.0, 0.0, 34.61888), 2.9), 3)
    res = {"bts_read_warm_s": warm, "bts_read_cold_s": cold, "fullfield_600s_swrt_s": gen,
           "linear_field_12500_s": fits, "targets": {"bts_read_s": 1.0, "fullfield_600s_s": 5.0}}
    if args.json:
        print(json.dumps(res))
    else:
        print(f"FF16A.bts read: {warm:.3f} s warm, {cold:.3f} s first in a fresh process (weio's import included); target <= 1 s")
        print(f"600 s SWRT full field generated: {gen:.2f} s; target <= 5 s")
        print(f"12,500 linear fields of FF16A: {fits:.3f} s")
    return 0 if max(warm, cold) <= 1.0 and gen <= 5.0 else 1


if __name__ == "__main__":
    sys.exit(main())
