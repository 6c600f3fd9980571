"""Hostile bags: decompression bombs are refused in bounded memory, any byte string raises only the
project's errors, and a bag cut short is said to be so by compare, view and `bag recover`."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zstandard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furl_twin.cli.main import main
from furl_twin.errors import BagError, FurlTwinError
from furl_twin.io.bag import open_bag, write_run_bag
from furl_twin.io.bag._mcapfile import MAX_CHUNK_BYTES, Channel, McapFile, Schema, salvage
from furl_twin.io.bag.msgdefs import schema_text
from paths import PAPER_CONFIG

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(PAPER_CONFIG)
BOMB_BYTES = 3 * 1024**3  # what a bomb chunk would inflate to


def _zstd_sizeless(nbytes: int) -> bytes:
    c = zstandard.ZstdCompressor(write_content_size=False).compressobj()
    block = bytes(1 << 20)
    return b"".join(c.compress(block) for _ in range(nbytes >> 20)) + c.flush()


def _lz4(nbytes: int) -> bytes:
    import lz4.frame

    c = lz4.frame.LZ4FrameCompressor()
    block = bytes(1 << 20)
    return c.begin() + b"".join(c.compress(block) for _ in range(nbytes >> 20)) + c.flush()


class _Fixed:
    """A compressor stand-in that emits a prepared payload (the bomb) whatever it is given."""

    def __init__(self, payload: bytes) -> None:
        self.payload = payload

    def compress(self, data: bytes) -> bytes:
        return self.payload


def _bomb_bag(path: Path, compression: str, payload: bytes | None, close: bool = True) -> Path:
    """A bag with one /joint_states message in a chunk whose compressed data is `payload` (None: honest)."""
    f = McapFile(path, profile="ros2", library="test", chunk_size=1 << 20, compression=compression)
    if payload is not None:
        f._zstd = _Fixed(payload)
    f.add_schema(Schema(1, "sensor_msgs/msg/JointState", "ros2msg", schema_text("sensor_msgs/msg/JointState").encode()))
    f.add_channel(Channel(1, 1, "/joint_states", "cdr", {}))
    f.add_schema(Schema(2, "geometry_msgs/msg/Vector3Stamped", "ros2msg", schema_text("geometry_msgs/msg/Vector3Stamped").encode()))
    f.add_channel(Channel(2, 2, "/wind", "cdr", {}))
    f.write_message(1, 0, 1, 1, bytes(64))
    if close:
        f.close()
    else:
        f.flush()
        f.abandon()
    return path


BOMBS = {
    "zstd-sized": lambda: zstandard.ZstdCompressor().compress(bytes(64 << 20)),
    "zstd-sizeless": lambda: _zstd_sizeless(BOMB_BYTES),
    "lz4": lambda: _lz4(BOMB_BYTES),
}


@pytest.fixture(scope="module", params=sorted(BOMBS))
def bomb(request, tmp_path_factory):
    kind = request.param
    payload = BOMBS[kind]()
    d = tmp_path_factory.mktemp("bomb")
    return kind, payload, d


def _rss_of(code: str) -> tuple[int, str]:
    """Run code in a fresh interpreter; (peak RSS MB, its stderr). The peak is the process's own
    VmHWM: getrusage's ru_maxrss keeps the forking parent's peak across exec (Linux)."""
    wrapper = code + ("\nimport sys\nhwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM:')][0]"
                      "\nprint(int(hwm.split()[1]) // 1024, file=sys.stdout)\n")
    r = subprocess.run([sys.executable, "-c", wrapper], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    return int(r.stdout.strip().splitlines()[-1]), r.stderr


@pytest.mark.parametrize("close", [True, False], ids=["complete", "cut-short"])
def test_decompression_bombs_are_refused_in_bounded_memory(bomb, close):
    kind, payload, d = bomb
    compression = "zstd" if kind.startswith("zstd") else "lz4"
    path = _bomb_bag(d / f"{kind}_{close}.mcap", compression, payload, close=close)
    assert path.stat().st_size < 20 << 20  # MBs on disk that would inflate to GBs
    code = ("from furl_twin.io.bag import open_bag\nfrom furl_twin.errors import BagError\n"
            f"try:\n    b = open_bag({str(path)!r}); b.read_joint_states(joints=('a',))\n"
            "except BagError as e:\n    print('REFUSED', e)\n")
    peak, err = _rss_of(code)
    assert "Traceback" not in err, err
    assert peak < 600, f"{kind}: peak RSS {peak} MB"
    with pytest.raises(BagError, match="inflates beyond the 95 bytes it declares") as e:
        with open_bag(path) as b:
            b.read_joint_states(joints=("a",))
    assert "\n" not in str(e.value)


def test_a_chunk_declaring_more_than_the_cap_is_refused(tmp_path):
    path = _bomb_bag(tmp_path / "big.mcap", "zstd", None, close=False)
    data = bytearray(path.read_bytes())
    assert salvage(path).messages  # the honest file salvages
    # declare more than the cap in the chunk header: opcode, length, start, end, then uncompressed size
    pos = 8 + 9 + int.from_bytes(data[9:17], "little")  # after magic and the header record
    while data[pos] != 0x06:
        pos += 9 + int.from_bytes(data[pos + 1:pos + 9], "little")
    data[pos + 9 + 16:pos + 9 + 24] = (MAX_CHUNK_BYTES + 1).to_bytes(8, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(BagError, match=f"declares {MAX_CHUNK_BYTES + 1} decompressed bytes"):
        with open_bag(path) as b:
            b.read_joint_states()


def test_cli_refuses_a_bomb_with_one_line(bomb, tmp_path, capsys):
    kind, payload, d = bomb
    path = _bomb_bag(tmp_path / f"{kind}.mcap", "zstd" if kind.startswith("zstd") else "lz4", payload)
    assert main(["compare", str(path), "--config", PAPER, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "inflates beyond" in err


# ------------------------------------------------------------------ any bytes: only the project's errors
@pytest.fixture(scope="module")
def good_bag(tmp_path_factory) -> bytes:
    n = 120
    t = np.arange(n) * 0.05
    z = np.sin(t)
    p = tmp_path_factory.mktemp("good") / "good.mcap"
    write_run_bag(p, t, np.column_stack([z, z]), z, z, z, z, z, z, np.ones((n, 3)), chunk_size=1024)
    return p.read_bytes()


def _read_everything(path: Path) -> None:
    with open_bag(path) as b:
        for topic in b.topics():
            list(b.raw(topic))
        if "/joint_states" in b.topics():
            b.read_joint_states()
        if "/wind" in b.topics():
            b.read_wind()
        if "/rotor/thrust" in b.topics():
            b.read_thrust()


_SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@_SETTINGS
@given(data=st.binary(max_size=4096))
def test_random_bytes_raise_only_bag_errors(tmp_path, data):
    p = tmp_path / "random.mcap"
    p.write_bytes(data)
    try:
        _read_everything(p)
    except FurlTwinError:
        pass
    p.unlink()


@_SETTINGS
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.integers(0, 255)), min_size=1, max_size=12),
       cut=st.one_of(st.none(), st.integers(min_value=0)))
def test_mutated_bags_raise_only_bag_errors(tmp_path, good_bag, edits, cut):
    data = bytearray(good_bag)
    for pos, byte in edits:
        data[pos % len(data)] = byte
    if cut is not None:
        data = data[:cut % len(data)]
    p = tmp_path / "mutated.mcap"
    p.write_bytes(bytes(data))
    try:
        _read_everything(p)
    except FurlTwinError:
        pass
    p.unlink()


# ------------------------------------------------------------------ bags cut short are said to be so
@pytest.fixture(scope="module")
def cut_bag(tmp_path_factory, paper_spec):
    """A 600 s 20 Hz twin run written as a bag, then cut at 30 % of its bytes (a writer killed)."""
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    o = run(Twin(paper_spec), parse_wind_spec("sine:12,3,50"), 600.0, rate_hz=20.0).out
    d = tmp_path_factory.mktemp("cut")
    full = d / "full.mcap"
    force = np.column_stack([o.force_x[:, 0], o.force_y[:, 0], o.force_z[:, 0]])
    write_run_bag(full, o.t, o.wind[:, 0], o.yaw[:, 0], o.furl[:, 0], o.yaw_rate[:, 0], o.furl_rate[:, 0],
                  o.yaw_moment[:, 0], o.furl_moment[:, 0], force, chunk_size=64 * 1024)
    cut = d / "cut.mcap"
    data = full.read_bytes()
    cut.write_bytes(data[:int(0.3 * len(data))])
    return full, cut


def test_compare_names_a_salvaged_bag(cut_bag, tmp_path, capsys):
    full, cut = cut_bag
    assert main(["compare", str(cut), "--config", PAPER, "--out", str(tmp_path / "c"), "--json", "--no-rrd"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    (r,) = s["recovered"]
    assert r["file"] == str(cut) and 0 < r["messages"] < 3 * 12000
    assert 100.0 < r["until_s"] < 300.0 and r["bytes_read"] <= r["file_bytes"] == cut.stat().st_size
    assert s["duration_s"] == pytest.approx(r["until_s"], abs=1.0)
    assert "was cut short" in cap.err and f"up to {r['until_s']:.1f} s" in cap.err and len(cap.err.strip().splitlines()) == 1
    assert "## Bag cut short" in (tmp_path / "c" / "report.md").read_text()
    assert json.loads((tmp_path / "c" / "compare.json").read_text())["recovered"] == s["recovered"]
    assert main(["compare", str(full), "--config", PAPER, "--out", str(tmp_path / "f"), "--json", "--no-rrd", "--no-bag"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["recovered"] == [] and "cut short" not in cap.err


def test_view_names_a_salvaged_bag(cut_bag, tmp_path, capsys):
    _, cut = cut_bag
    assert main(["view", str(cut), "--config", PAPER, "-o", str(tmp_path / "v.rrd")]) == 0
    cap = capsys.readouterr()
    assert "cut short, salvaged" in cap.out and "was cut short" in cap.err and "up to" in cap.err


def test_bag_recover_command_writes_a_complete_copy(cut_bag, tmp_path, capsys):
    full, cut = cut_bag
    out = tmp_path / "fixed.mcap"
    assert main(["bag", "recover", str(cut), str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert not s["input_complete"] and s["messages"] > 0 and out.exists()
    with open_bag(out) as b:
        assert b.recovered == [] and b.message_count("/joint_states") == s["topics"]["/joint_states"]
        t, _, _, _ = b.read_joint_states()
    with open_bag(full) as b:
        tf, _, _, _ = b.read_joint_states()
    assert np.array_equal(t, tf[:t.size]) and s["covers_s"] == pytest.approx(t[-1] - t[0], abs=0.06)
    assert main(["bag", "recover", str(cut), str(out)]) == 2  # never overwrites
    assert "never overwrites" in capsys.readouterr().err
    assert main(["bag", "recover", str(tmp_path / "none.mcap"), str(tmp_path / "x.mcap")]) == 2
    r = subprocess.run([sys.executable, "-m", "furl_twin", "bag", "recover", str(cut), str(tmp_path / "y.mcap")],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert r.returncode == 0 and "was cut short" in r.stdout and "/joint_states" in r.stdout


def test_calibrate_names_a_salvaged_bag(cut_bag, tmp_path, capsys):
    _, cut = cut_bag
    assert main(["calibrate", str(cut), "--config", PAPER, "--params", "a", "--max-evals", "3",
                 "-o", str(tmp_path / "fit.yaml"), "--json"]) == 0
    cap = capsys.readouterr()
    (r,) = json.loads(cap.out)["recovered"]
    assert r["file"] == str(cut) and r["messages"] > 0 and "was cut short" in cap.err


@pytest.mark.parametrize("text", ["[" * 100_000, "a: " + "{b: " * 3000 + "1" + "}" * 3000, "x: " + "9" * 5000])
def test_hostile_metadata_and_qos_yaml(tmp_path, text):
    from furl_twin.io.bag import qos

    folder = tmp_path / "bag"
    folder.mkdir()
    (folder / "metadata.yaml").write_text(text)
    with pytest.raises(BagError):
        open_bag(folder)
    with pytest.raises(BagError):
        qos.normalize(text)


def test_every_cut_is_reported(tmp_path, good_bag):
    """20 cuts through a bag (5 % apart, the last one dropping only the footer's magic): each is read as
    salvaged, keeping more of the bag the later the cut, and the whole bag once only the summary is lost."""
    got = []
    for k in range(1, 21):
        cut = tmp_path / f"cut{k}.mcap"
        cut.write_bytes(good_bag[:len(good_bag) * k // 20 - (1 if k == 20 else 0)])
        with open_bag(cut) as b:
            (info,) = b.recovered_info()
            assert b.recovered == [cut] and info["bytes_read"] <= info["file_bytes"] == cut.stat().st_size
            got.append((info["messages"], info["until_s"]))
    messages = [m for m, _ in got]
    assert messages == sorted(messages) and messages[0] < messages[-1] == 3 * 120
    assert got[-1][1] == pytest.approx(119 * 0.05)


def test_compare_out_on_a_full_disk_is_one_line(cut_bag, tmp_path, capsys, monkeypatch):
    """The disk fills while compare writes its report: one line, exit 2, the figures written before intact."""
    import errno

    full, _ = cut_bag
    real = Path.write_text

    def no_space(self, *a, **k):
        if self.name == "report.md":
            raise OSError(errno.ENOSPC, "No space left on device", str(self))
        return real(self, *a, **k)

    monkeypatch.setattr(Path, "write_text", no_space)
    out = tmp_path / "c"
    assert main(["compare", str(full), "--config", PAPER, "--out", str(out), "--no-rrd", "--no-bag"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot write report.md (No space left on device)" in err
    from PIL import Image

    assert Image.open(out / "compare_traces.png").size[0] > 100
