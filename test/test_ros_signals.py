"""SIGINT or SIGTERM at random moments, start-up included, to `sim`, `wind`, `record` and `up`:
exit code 0, no traceback, no publish or rosout error, and a complete bag wherever one was begun.

Each node is stopped three times: at a random moment in the first 0.5 s after its signal handlers
are installed (imports), in the next 2 s (numba kernels, node building), and at a random moment
in the second after it reported running. FURL_TWIN_SIGNAL_SEED repeats a run's moments.
"""
from __future__ import annotations

import os
import random
import signal
import time
import zlib

import pytest
import yaml

pytest.importorskip("rclpy")
pytestmark = [pytest.mark.ros, pytest.mark.slow]

from furl_twin.io.bag import is_complete_mcap  # noqa: E402
from ros_helpers import Proc, isolated_env, pick_domain_id  # noqa: E402

SEED = int(os.environ.get("FURL_TWIN_SIGNAL_SEED", time.time_ns() % 2**31))
CASES = {  # arguments, text the node prints once it runs
    "sim": (["sim", "--wind", "sine:10,3,50"], "physics step"),
    "wind": (["wind", "--wind", "sine:10,3,50"], "on 1 topic"),
    "record": (["record", "-o", "{bag}", "--split-duration", "0.3"], "recording all of the twin topics"),
    "up": (["up", "--record", "{bag}.mcap"], "recording all of the twin topics"),
}
BAD = ("Traceback", "Failed to publish", "[FATAL]", "[ERROR]", "context is not valid", "error")


def _bag_complete(path) -> bool:
    if path.suffix == ".mcap":
        return is_complete_mcap(path)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return all(is_complete_mcap(path / f) for f in meta["relative_file_paths"])


@pytest.mark.parametrize("name", list(CASES))
def test_stop_at_random_moments(name, tmp_path):
    rng = random.Random(SEED ^ zlib.crc32(name.encode()))
    args, ready = CASES[name]
    env = isolated_env(tmp_path, pick_domain_id())
    for j, when in enumerate(((0.0, 0.5), (0.5, 2.5), "running")):
        bag = tmp_path / f"bag_{j}"
        p = Proc([a.format(bag=bag) for a in args], env, tmp_path / f"{name}_{j}.log")
        try:
            assert p.wait_signal_handlers(), p.output()
            if when == "running":
                assert p.wait_for_output(ready, timeout=60), p.output()
                delay = rng.uniform(0.0, 1.0)
            else:
                delay = rng.uniform(*when)
            time.sleep(delay)  # the random moment itself
            sig = rng.choice((signal.SIGINT, signal.SIGTERM))
            p.signal(sig)
            code = p.wait(timeout=30)
        finally:
            p.stop()
        out = p.output()
        what = f"{name}: {sig.name} {delay:.2f} s into {when} (FURL_TWIN_SIGNAL_SEED={SEED}):\n{out[-3000:]}"
        assert code == 0, what
        assert not [b for b in BAD if b in out], what
        made = bag.with_suffix(".mcap") if name == "up" else bag
        if when == "running" and name in ("record", "up"):
            assert made.exists(), what
        if made.exists():
            assert _bag_complete(made), what
