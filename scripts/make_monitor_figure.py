"""docs/figures/monitor_tail_locked.png: the monitor over a fault bag (`python scripts/make_monitor_figure.py`).

Thresholds learned on 400 s of a healthy turbine (seed 1), then a turbine of seed 2 whose tail
locks at 40 s while the mean wind is 8 m/s, rising to 12.5 m/s from 60 s to 90 s: measured furl
and yaw against the tracked twin and against the same turbine healthy, the residual, the fault
CUSUMs and the residual CUSUM against their learned limits, the wind soft sensor against the hub
wind and the anemometer, and the alarms. Prints the alarms.
"""
from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from furl_twin.analysis.monitor import Monitor, learn, read_trace
    from furl_twin.analysis.monitor_synth import make_turbine, write_bag
    from furl_twin.io.config import load_config

    spec = load_config(ROOT / "config" / "paper.yaml")
    with tempfile.TemporaryDirectory() as d:
        th = learn(spec, read_trace(write_bag(Path(d) / "h.mcap", make_turbine(spec, "healthy", duration_s=400.0, seed=1))))
        s = make_turbine(spec, "tail_locked", duration_s=150.0, seed=2)
        m = read_trace(write_bag(Path(d) / "f.mcap", s))
    mon = Monitor(spec, th)
    iw = np.clip(np.searchsorted(m.wind_t, m.t, side="right") - 1, 0, m.wind_t.size - 1)
    rows = []
    for i in range(m.t.size):
        x = mon.push(float(m.t[i]), m.wind[iw[i]], float(m.yaw[i]), float(m.furl[i]), float(m.rotor_speed[i]))
        if x is not None:
            rows.append((x.t, *x.state[:2], *x.residual[:2], x.wind_speed, *mon.health.g, mon.health.g0))
    r = np.array(rows)
    t = r[:, 0]
    deg = math.degrees(1.0)
    fig, ax = plt.subplots(5, 1, figsize=(10, 13), sharex=True)
    ax[0].plot(s.t, s.healthy_furl * deg, color="0.6", lw=1, label="the same turbine healthy")
    ax[0].plot(m.t, m.furl * deg, lw=0.8, label="measured")
    ax[0].plot(t, r[:, 2] * deg, lw=0.8, label="tracked twin")
    ax[0].set_ylabel("furl (deg)")
    ax[1].plot(m.t, np.unwrap(m.yaw) * deg, lw=0.8, label="measured")
    ax[1].plot(t, r[:, 1] * deg, lw=0.8, label="tracked twin")
    ax[1].set_ylabel("yaw (deg)")
    ax[2].plot(t, r[:, 3] * deg, lw=0.6, label="yaw")
    ax[2].plot(t, r[:, 4] * deg, lw=0.6, label="furl")
    ax[2].set_ylabel("residual (deg)\nmeasured − twin")
    for k, name in enumerate(mon.health.hyp):
        ax[3].plot(t, r[:, 6 + k], lw=1, label=f"fault CUSUM: {name}")
    ax[3].plot(t, r[:, -1], lw=1, color="k", label="residual CUSUM")
    ax[3].axhline(th.cusum_warn, color="orange", ls="--", lw=1, label="WARN (fault)")
    ax[3].axhline(th.cusum_error, color="red", ls="--", lw=1, label="ERROR (fault)")
    ax[3].set_yscale("symlog", linthresh=10.0)
    ax[3].set_ylim(bottom=0.0)
    ax[3].set_ylabel("CUSUM (nats)")
    ax[4].plot(s.t, np.hypot(s.anemometer[:, 0], s.anemometer[:, 1]), color="0.7", lw=0.6, label="anemometer")
    ax[4].plot(s.t, s.wind_speed, lw=0.8, label="hub wind (truth)")
    ax[4].plot(t, r[:, 5], lw=0.8, label="soft sensor")
    ax[4].set_ylabel("wind speed (m/s)")
    ax[4].set_xlabel("time from the bag's first message (s)")
    for a in mon.alarms:
        for x in ax:
            x.axvline(a.t_s, color="red" if a.level == "ERROR" else "orange", lw=0.8, alpha=0.7)
        print(f"{a.t_s:8.2f} s {a.level:5s} {a.code}: {a.message}")
    ax[0].axvline(s.fault_s, color="k", ls=":", lw=1)
    ax[0].text(s.fault_s, ax[0].get_ylim()[1] * 0.9, " tail locks", fontsize=8)
    for x in ax:
        x.legend(fontsize=7, loc="upper left")
        x.grid(alpha=0.3)
    ax[0].set_title("furl-twin monitor over a bag whose tail locks at 40 s (paper turbine, turbulence 12 %)")
    fig.tight_layout()
    out = ROOT / "docs" / "figures" / "monitor_tail_locked.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
