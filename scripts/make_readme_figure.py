"""The README picture, docs/figures/demo.png: exactly the run `scripts/demo.sh` makes, with the
summary it prints.

    python scripts/make_readme_figure.py [--out PNG]

The run's arguments are read from scripts/demo.sh, the run goes through `furl-twin run` itself
(its CSV and its JSON summary), so the figure shows what a newcomer's first command prints.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import shlex
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from furl_twin.cli.main import main as furl_twin  # noqa: E402


def demo_args() -> list[str]:
    """The `furl-twin run` arguments of scripts/demo.sh, without its output files."""
    text = (ROOT / "scripts" / "demo.sh").read_text()
    m = re.search(r'furl-twin" run (.*?) --out ', text)
    if not m:
        raise SystemExit("make_readme_figure: no `furl-twin run ... --out` line in scripts/demo.sh")
    return ["run", *shlex.split(m.group(1))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures" / "demo.png"))
    out = Path(ap.parse_args(argv).out)
    args = demo_args()
    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "demo.csv"
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = furl_twin([*args, "--csv", str(csv), "--json"])
        if code != 0:
            raise SystemExit(f"make_readme_figure: furl-twin {' '.join(args)} failed ({code})")
        s = json.loads(buf.getvalue())
        data = np.genfromtxt(csv, delimiter=",", names=True)
    fig, ax = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    ax[0].plot(data["time_s"], data["wind_speed_mps"], color="tab:blue")
    ax[0].set_ylabel("wind (m/s)")
    ax[1].plot(data["time_s"], data["yaw_error_deg"], color="tab:red")
    ax[1].set_ylabel("yaw misalignment (deg)")
    ax[2].plot(data["time_s"], data["furl_deg"], color="tab:green")
    ax[2].set_ylabel("furl (deg)")
    ax[2].set_xlabel("time (s)")
    f = s["final"]
    ax[0].set_title(f"bash scripts/demo.sh = furl-twin {' '.join(args)}: paper turbine in {s['wind']}")
    fig.text(0.5, 0.01, f"as it prints: max furl {s['max_furl_deg']:.2f}°, max |yaw error| {s['max_abs_yaw_error_deg']:.2f}°; "
             f"final yaw {f['yaw_deg']:.2f}°, furl {f['furl_deg']:.2f}°, yaw error {f['yaw_error_deg']:.2f}°",
             ha="center", fontsize=9)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"{out}: {s['sim_time_s']:.0f} s of {s['wind']}, max furl {s['max_furl_deg']:.2f} deg, "
          f"max |yaw error| {s['max_abs_yaw_error_deg']:.2f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
