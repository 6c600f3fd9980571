"""`furl-twin up --record` when the bag can no longer be written (issue 10): a full disk, a file size
limit, a read-only folder. One line, exit 2, no traceback; what was written before is readable."""
from __future__ import annotations

import errno
import resource
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.ros

from furl_twin.errors import BagError  # noqa: E402
from furl_twin.io.bag import open_bag  # noqa: E402
from ros_helpers import REPO, isolated_env, pick_domain_id  # noqa: E402

UP = ["up", "--fast", "--wind", "sine:10,3,50", "--rate", "100", "--duration", "300"]


def _one_line_exit_2(p: subprocess.CompletedProcess, *words: str) -> str:
    out = p.stdout + p.stderr
    errors = [ln for ln in out.splitlines() if ln.startswith("furl-twin") and "error:" in ln]
    assert p.returncode == 2 and len(errors) == 1, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
    for w in words:
        assert w in errors[0], errors[0]
    return errors[0]


def _readable_from_the_start(bag, rate: float = 100.0) -> int:
    with open_bag(bag) as b:
        t, q, *_ = b.read_joint_states()
    assert len(t) > 100 and np.all(np.isfinite(q))
    assert np.allclose(np.diff(t), 1.0 / rate)  # every message up to the cut, none missing
    return len(t)


def _limit_file_size(limit: int):
    def preexec() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


def test_file_size_limit_mid_run_is_one_line_and_the_bag_stays_readable(tmp_path):
    """RLIMIT_FSIZE (EFBIG, as a quota or a full small disk) hits while recording."""
    env = isolated_env(tmp_path, pick_domain_id())
    bag = tmp_path / "big.mcap"
    # the limit leaves room for the first chunks: in --fast mode half a second of wall time between
    # flushes can be a few thousand messages on a loaded machine (a 120 KB limit then cut the first chunk)
    p = subprocess.run([sys.executable, "-m", "furl_twin", *UP, "--record", str(bag)], env=env, cwd=REPO,
                       capture_output=True, text=True, timeout=240, preexec_fn=_limit_file_size(400_000))
    line = _one_line_exit_2(p, "recording stopped", "File too large", str(bag))
    assert bag.stat().st_size <= 400_000
    n = _readable_from_the_start(bag)
    print(f"EFBIG: {line}; {n} joint states readable")


_PATCHED = textwrap.dedent("""
    import errno, sys
    from furl_twin.io.bag import _mcapfile

    class Full:
        '''A file on a disk with `room` bytes left: a write beyond it writes what fits, then ENOSPC.'''
        def __init__(self, f, room):
            self.f, self.room = f, room
        def write(self, b):
            if len(b) > self.room:
                self.f.write(bytes(b[:self.room]))
                self.room = 0
                raise OSError(errno.ENOSPC, "No space left on device")
            self.room -= len(b)
            return self.f.write(b)
        def __getattr__(self, name):
            return getattr(self.f, name)

    real_open = open
    MODE = sys.argv.pop(1)

    def fake_open(path, mode="r", *a, **k):
        if MODE == "readonly":
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return Full(real_open(path, mode, *a, **k), 150_000)

    _mcapfile.open = fake_open
    from furl_twin.cli.main import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("mode, words", [
    ("full", ["recording stopped", "No space left on device"]),
    ("readonly", ["Read-only file system"]),
])
def test_full_disk_and_read_only_folder(tmp_path, mode, words):
    """ENOSPC mid-run (the write that does not fit is cut, as the kernel does) and EROFS at the start."""
    env = isolated_env(tmp_path, pick_domain_id())
    bag = tmp_path / f"{mode}.mcap"
    p = subprocess.run([sys.executable, "-c", _PATCHED, mode, *UP, "--record", str(bag)], env=env, cwd=REPO,
                       capture_output=True, text=True, timeout=240)
    _one_line_exit_2(p, *words)
    if mode == "full":
        assert bag.stat().st_size == 150_000
        _readable_from_the_start(bag)
    else:
        assert not bag.exists()


class _Full:
    """A file on a disk with `room` bytes left: a write beyond it writes what fits, then ENOSPC."""

    def __init__(self, f, room: int):
        self.f, self.room = f, room

    def write(self, b):
        if len(b) > self.room:
            self.f.write(bytes(b[:self.room]))
            self.room = 0
            raise OSError(errno.ENOSPC, "No space left on device")
        self.room -= len(b)
        return self.f.write(b)

    def __getattr__(self, name):
        return getattr(self.f, name)


def test_a_full_disk_loses_at_most_the_last_chunk_however_fast(tmp_path, monkeypatch):
    """The recorder's writer as on a machine infinitely fast: messages come with no time passing, so no
    flush period ever ends and only the chunk size closes chunks. A disk full at 150 kB then keeps all
    but the last chunk (rosbag2's 768 KiB chunk, reached within one flush period by a fast `up --fast`,
    kept none)."""
    from furl_twin.io.bag import _mcapfile, cdr, layout, writer
    from furl_twin.ros import recorder

    real_open = open
    own = {k: f.default for k, f in recorder.NODE_PARAMS.items()}
    bag = tmp_path / "fast.mcap"
    n = 100_000
    stamps = np.arange(n, dtype=np.int64) * 10_000_000
    rows = cdr.joint_state_rows(stamps, layout.JOINTS, np.random.default_rng(1).normal(size=(n, 3)))
    written = 0
    with monkeypatch.context() as m:
        m.setattr(_mcapfile, "open", lambda path, mode="r", *a, **k: _Full(real_open(path, mode, *a, **k), 150_000),
                  raising=False)
        m.setattr(writer.time, "monotonic", lambda: 0.0)
        w = recorder.bag_writer(bag, own)
        w.add_topic(layout.JOINT_STATES, layout.JOINT_STATE_TYPE)
        with pytest.raises(BagError, match="No space left on device"):
            for i in range(n):
                w.write_raw(layout.JOINT_STATES, rows[i].tobytes(), int(stamps[i]))
                written += 1
        with pytest.raises((BagError, OSError)):
            w.close()
    kept = _readable_from_the_start(bag)
    assert kept >= written - own["chunk_size_kb"] * 1024 // rows.shape[1] - 1
