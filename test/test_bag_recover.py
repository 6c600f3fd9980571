"""A bag whose writer was killed still yields every message written before its last flush."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader, ReaderError

from furl_twin.errors import BagError
from furl_twin.io.bag import BagWriter, is_complete_mcap, open_bag, recover, write_run_bag

ROOT = Path(__file__).resolve().parents[1]

CHILD = textwrap.dedent(
    """
    import sys, time
    from furl_twin.io.bag import BagWriter
    path, split = sys.argv[1], sys.argv[2] == "split"
    options = {"flush_period_s": None, "chunk_size": 10**8}
    if split:
        options["split_duration_s"] = 1.0
    w = BagWriter(path, **options)
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    w.add_topic("/wind", "geometry_msgs/msg/Vector3Stamped")
    i = 0
    while True:
        stamp = i * 10_000_000
        head = {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": ""}
        w.write("/joint_states", "sensor_msgs/msg/JointState",
                {"header": head, "name": ["yaw", "furl"], "position": [i, -i], "velocity": [0.5 * i, 0],
                 "effort": [1, 2]}, stamp)
        w.write("/wind", "geometry_msgs/msg/Vector3Stamped",
                {"header": {**head, "frame_id": "world"}, "vector": {"x": i, "y": 2 * i, "z": 0}}, stamp)
        i += 1
        if i % 50 == 0:
            w.flush()
            print("FLUSHED", i, flush=True)
        time.sleep(0.0005)
    """
)


def _kill_after(path: Path, split: bool, flushed_at_least: int) -> int:
    """Run the writer child, SIGKILL it once it reported a flush of >= N steps; return the last flushed N."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), "split" if split else "one"],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    last = 0
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            last = int(line.split()[1])
            if last >= flushed_at_least:
                break
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert last >= flushed_at_least
    return last


def _check_prefix(t, pos, vel, vx, vy, flushed):
    n = len(t)
    assert n >= flushed
    i = np.arange(n)
    assert np.array_equal(t, i / 100)
    assert np.array_equal(pos, np.column_stack([i, -i]).astype(float))
    assert np.array_equal(vel[:, 0], 0.5 * i)
    assert np.array_equal(vx, i.astype(float)) and np.array_equal(vy, 2.0 * i)


def test_sigkilled_bare_file(tmp_path):
    path = tmp_path / "killed.mcap"
    flushed = _kill_after(path, split=False, flushed_at_least=300)
    assert not is_complete_mcap(path)
    with pytest.raises(ReaderError, match="magic"), Reader(path):  # rosbags alone cannot read it
        pass
    report = recover(path, tmp_path / "fixed.mcap")
    assert not report.complete
    assert report.topics["/joint_states"] >= flushed and report.topics["/wind"] >= flushed
    assert is_complete_mcap(tmp_path / "fixed.mcap")
    with AnyReader([tmp_path / "fixed.mcap"]) as r:
        assert r.message_count == report.message_count
    with open_bag(tmp_path / "fixed.mcap") as b:
        t, pos, vel, _ = b.read_joint_states()
        _, vx, vy = b.read_wind()
        assert b.recovered == []
    _check_prefix(t, pos, vel, vx, vy, flushed)
    with open_bag(path) as b:  # the reader salvages the killed file by itself
        assert b.recovered == [path]
        t2, pos2, vel2, _ = b.read_joint_states()
        _, vx2, vy2 = b.read_wind()
    _check_prefix(t2, pos2, vel2, vx2, vy2, flushed)


def test_sigkilled_split_directory(tmp_path):
    bag = tmp_path / "killed_dir"
    flushed = _kill_after(bag, split=True, flushed_at_least=350)
    files = sorted(bag.glob("*.mcap"))
    assert len(files) >= 4
    meta = (bag / "metadata.yaml").read_text()
    assert "killed_dir_0.mcap" in meta
    report = recover(bag, tmp_path / "fixed_dir")
    assert report.topics["/joint_states"] >= flushed
    with AnyReader([tmp_path / "fixed_dir"]) as r:
        assert r.message_count == report.message_count
    with open_bag(tmp_path / "fixed_dir") as b:
        t, pos, vel, _ = b.read_joint_states()
        _, vx, vy = b.read_wind()
    _check_prefix(t, pos, vel, vx, vy, flushed)
    with open_bag(bag) as b:
        assert b.recovered and b.recovered[-1] == files[-1]
        t2, pos2, vel2, _ = b.read_joint_states()
        _, vx2, vy2 = b.read_wind()
    _check_prefix(t2, pos2, vel2, vx2, vy2, flushed)


def test_split_file_killed_at_creation_is_skipped(tmp_path):
    bag = tmp_path / "bag"
    write_run_bag(bag, np.arange(60) / 10, np.zeros((60, 2)), *([np.arange(60.0)] * 6), np.zeros((60, 3)),
                  split_duration_s=2.0)
    (bag / "bag_3.mcap").write_bytes(b"\x89MCAP0\r\n\x01\x05")  # header record cut short
    with open_bag(bag) as b:
        _, pos, _, _ = b.read_joint_states()
        assert b.skipped == [bag / "bag_3.mcap"] and len(b.files) == 3
    assert pos[:, 0].tolist() == list(range(60))
    report = recover(bag, tmp_path / "fixed.mcap")
    assert report.message_count == 180 and not report.complete and "bag_3.mcap" in report.notes[0]


def test_truncated_file_keeps_whole_chunks(tmp_path):
    n = 1000
    t = np.arange(n) / 50
    z = np.arange(n, dtype=float)
    path = tmp_path / "full.mcap"
    write_run_bag(path, t, np.column_stack([z, z]), z, z, z, z, z, z, np.zeros((n, 3)), chunk_size=8192)
    with path.open("rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    cut = chunks[5].chunk_start_offset + chunks[5].chunk_length // 2
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(path.read_bytes()[:cut])
    report = recover(broken, tmp_path / "saved.mcap")
    assert not report.complete and "truncated" in report.notes[0]
    stamps = np.rint(t * 1e9).astype(np.int64)
    expect = 3 * int(np.sum(stamps <= chunks[4].message_end_time))  # rows of the five whole chunks
    assert report.message_count == expect
    with open_bag(tmp_path / "saved.mcap") as b:
        tj, pos, _, _ = b.read_joint_states()
    k = len(tj)
    assert k > 0 and np.array_equal(pos[:, 0], z[:k]) and np.array_equal(tj, t[:k])


def test_recover_of_a_complete_bag_keeps_everything(tmp_path):
    n = 200
    t = np.arange(n) * 0.05
    z = np.sin(t)
    path = tmp_path / "ok.mcap"
    write_run_bag(path, t, np.column_stack([z, z]), z, z, z, z, z, z, np.ones((n, 3)))
    report = recover(path, tmp_path / "copy.mcap")
    assert report.complete and report.message_count == 3 * n
    with open_bag(path) as a, open_bag(tmp_path / "copy.mcap") as b:
        for topic in a.topics():
            assert list(a.raw(topic)) == list(b.raw(topic))


def test_recover_errors(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        recover(junk, tmp_path / "out.mcap")
    with pytest.raises(BagError, match="does not exist"):
        recover(tmp_path / "nothing.mcap", tmp_path / "out.mcap")
    good = tmp_path / "good.mcap"
    with BagWriter(good) as w:
        w.write("/s", "std_msgs/msg/String", {"data": "x"}, 1)
    (tmp_path / "taken.mcap").write_bytes(b"")
    with pytest.raises(BagError, match="already exists"):
        recover(good, tmp_path / "taken.mcap")


def test_recover_refuses_a_fifo_and_an_output_inside_its_input(tmp_path, capsys):
    """`bag recover` on a FIFO used to block for ever in open(); `bag recover DIR DIR/x.mcap` wrote
    into its input folder, which then held every message twice."""
    from furl_twin.cli.main import main

    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    done = subprocess.run([sys.executable, "-m", "furl_twin", "bag", "recover", str(fifo), str(tmp_path / "o.mcap")],
                          capture_output=True, text=True, timeout=60, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 2 and "is not a regular file or a folder (a FIFO" in done.stderr
    folder = tmp_path / "bag"
    folder.mkdir()
    with BagWriter(folder / "bag_0.mcap") as w:
        w.write("/s", "std_msgs/msg/String", {"data": "x"}, 1)
    before = sorted(p.name for p in folder.iterdir())
    for out in (folder / "x.mcap", folder / "sub"):
        assert main(["bag", "recover", str(folder), str(out)]) == 2
        assert "lies inside the bag folder" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == before
