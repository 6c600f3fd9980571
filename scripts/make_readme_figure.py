"""The README picture: the paper turbine in a sinusoidal wind (yaw misalignment and furl angle)."""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from furl_twin.io.config import load_config  # noqa: E402
from furl_twin.io.wind_spec import parse_wind_spec  # noqa: E402
from furl_twin.sim.runner import run  # noqa: E402
from furl_twin.sim.twin import Twin  # noqa: E402


def main(out: Path = ROOT / "docs" / "figures" / "demo.png") -> None:
    r = run(Twin(load_config(ROOT / "config" / "paper.yaml")), parse_wind_spec("sine:12,3,50"), 200.0)
    o = r.out
    fig, ax = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    ax[0].plot(o.t, o.wind_speed[:, 0], color="tab:blue")
    ax[0].set_ylabel("wind (m/s)")
    ax[1].plot(o.t, np.degrees(o.yaw_error[:, 0]), color="tab:red")
    ax[1].set_ylabel("yaw misalignment (deg)")
    ax[2].plot(o.t, np.degrees(o.furl[:, 0]), color="tab:green")
    ax[2].set_ylabel("furl (deg)")
    ax[2].set_xlabel("time (s)")
    ax[0].set_title("furl_twin: paper turbine (config/paper.yaml) in wind sine:12,3,50")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
