"""The physics core's speed against another commit, in one run: `python bench/bench_against.py REV`.

Checks out REV (default HEAD~1) into a temporary git worktree, and alternates ROUNDS rounds of the
same measurement in fresh processes of this checkout and of REV: one twin of each shipped config
through 3000 s of `sine:10,3,50`, best of 8, in CPU seconds (`time.process_time`: a VM's stolen
time is not in it) after the kernels are loaded. Each side uses its own numba cache folder. Prints
the per-round figures, each side's best and the ratio (this checkout / REV; < 1 is faster). Figures
in docs/performance.md.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("paper.yaml", "swrt.yaml")
MEASURE = r"""
import json, sys, time
import numpy as np
from furl_twin.io.config import load_config
try:  # the wind's home since the one-package move; REV may predate it
    from furl_twin.wind.spec import parse_wind_spec
except ImportError:
    from furl_twin.wind.spec import parse_wind_spec
from furl_twin.sim.twin import Twin
out = {}
for name in sys.argv[1:]:
    tw = Twin(load_config(f"config/{name}"))
    w = np.asarray(parse_wind_spec("sine:10,3,50").velocity3(np.arange(0.0, 3000.0, 0.05)))[:, None, :]
    tw.advance(w[:10], 0.05)
    best = float("inf")
    for _ in range(8):
        tw.reset()
        t0 = time.process_time()
        tw.advance(w, 0.05)
        best = min(best, time.process_time() - t0)
    out[name] = best
print(json.dumps(out))
"""


def _env(src: Path, cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return env


def _measure(src: Path, cache: Path) -> dict:
    r = subprocess.run([sys.executable, "-c", MEASURE, *CONFIGS], cwd=src, env=_env(src, cache),
                       capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        raise SystemExit(f"bench_against: the measurement failed in {src}: {r.stderr.strip().splitlines()[-1:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", nargs="?", default="HEAD~1", help="the commit to compare with (default HEAD~1)")
    ap.add_argument("--rounds", type=int, default=3, help="alternated rounds (default 3)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="furl_twin_bench_") as tmp:
        tmp = Path(tmp)
        peer = tmp / "peer"
        r = subprocess.run(["git", "worktree", "add", "--detach", str(peer), args.rev], cwd=ROOT,
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"bench_against: cannot check out {args.rev!r}: {r.stderr.strip()}")
        try:
            sides = {"this": (ROOT, tmp / "cache_this"), args.rev: (peer, tmp / "cache_peer")}
            for src, cache in sides.values():
                _measure(src, cache)  # compile and cache the kernels once per side
            rounds = {k: [] for k in sides}
            for i in range(args.rounds):
                for k, (src, cache) in sides.items():
                    rounds[k].append(_measure(src, cache))
                    print(f"round {i + 1} {k:>10}: " + ", ".join(f"{c} {s:.3f} s" for c, s in rounds[k][-1].items()))
            best = {k: {c: min(r[c] for r in v) for c in CONFIGS} for k, v in rounds.items()}
            ratio = {c: best["this"][c] / best[args.rev][c] for c in CONFIGS}
            print(json.dumps({"cpu_s_best_of_rounds": best, "ratio_this_over_peer": ratio,
                              "sim_s": 3000.0, "rounds": args.rounds}, indent=1))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(peer)], cwd=ROOT, capture_output=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
