"""Full, read-only and size-limited disks under every command that writes a file (issue 10).

A real short write comes from RLIMIT_FSIZE in a child process (the kernel refuses to grow a file
past the limit: EFBIG, with SIGXFSZ ignored), which works as root too, where chmod stops nothing.
A read-only folder is used where chmod binds (not root); as root an injected PermissionError at
the open call stands for it. Every failure must be one line naming the file and the reason, exit 2,
no traceback, and what was written before must stay readable.
"""
from __future__ import annotations

import errno
import io
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from furl_twin.cli.common import write_failure
from furl_twin.cli.main import main
from furl_twin.errors import OutputError
from furl_twin.io.bag import open_bag
from paths import REPO, SWRT

EDG = SWRT / "SWRT_YFree_VS_EDG01"


def _limit(nbytes: int):
    def pre() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return pre


def limited(args: list[str], nbytes: int) -> subprocess.CompletedProcess:
    """`furl-twin ARGS` in a child that cannot write a file longer than `nbytes`."""
    return subprocess.run([sys.executable, "-m", "furl_twin", *args], cwd=REPO, preexec_fn=_limit(nbytes),
                          capture_output=True, text=True, timeout=300)


def error_line(p: subprocess.CompletedProcess, command: str) -> str:
    """The command's one error line (Rerun's own Rust log lines on stderr are not furl-twin's)."""
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith(f"furl-twin {command}")]
    assert len(lines) == 1, p.stderr
    return lines[0]


CASES = {
    "run --out": (["run", "--duration", "60", "--out", "{d}/r.mcap"], "r.mcap", 20000),
    "run --rerun": (["run", "--duration", "60", "--rerun", "{d}/r.rrd"], "r.rrd", 3000),
    "run --csv": (["run", "--duration", "60", "--csv", "{d}/r.csv"], "--csv {d}/r.csv: cannot write", 20000),
    "import-openfast-output": (["import-openfast-output", str(EDG / "SWRT_YFree_VS_EDG01.outb"), "-o", "{d}/o.mcap"],
                               "o.mcap", 20000),
    "import-openfast": (["import-openfast", str(EDG / "SWRT_YFree_VS_EDG01.fst"), "--no-fit", "-o", "{d}/i.yaml"],
                        "{d}/i", 500),  # the config or a table beside it
    "bag recover": (["bag", "recover", "bags/paper_field.mcap", "{d}/rec.mcap"], "rec.mcap", 20000),
    "config-docs": (["config-docs", "-o", "{d}/c.md"], "--output {d}/c.md: cannot write", 2000),
    "urdf": (["urdf", "-o", "{d}/u.urdf"], "u.urdf: cannot write", 1000),
    "view": (["view", "bags/paper_field.mcap", "-o", "{d}/v.rrd"], "v.rrd: cannot write", 3000),
    "sweep": (["sweep", "--param", "MT", "--values", "13", "--wind", "8:10:1", "--no-progress", "--out", "{d}/s"],
              "--out {d}/s: cannot write", 100),
    "roadmap": (["roadmap", "--method", "continuation", "--only", "MT", "--range", "MT=12:13:1", "--wind", "6:12:2",
                 "--no-progress", "--out", "{d}/rm"], "--out {d}/rm: cannot write", 100),
    "energy": (["energy", "--param", "MT", "--values", "13", "--mean", "6", "--wind", "4:12:2", "--no-progress",
                "--out", "{d}/e"], "--out {d}/e: cannot write", 100),
    "calibrate": (["calibrate", "bags/paper_field.mcap", "--config", "config/paper.yaml", "--params", "thrust_scale",
                   "--max-evals", "3", "-o", "{d}/c.yaml"], "--output {d}/c.yaml: cannot write", 100),
    "dynamic": (["dynamic", "--dv", "1", "--duration", "20", "--no-progress", "--out", "{d}/dy"],
                "--out {d}/dy: cannot write", 100),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_file_size_limit_is_one_line_exit_2(name, tmp_path):
    args, words, nbytes = CASES[name]
    p = limited([a.format(d=tmp_path) for a in args], nbytes)
    line = error_line(p, args[0])
    # Rerun's flush may name no reason (it logs the OS's itself, on its own line)
    reasons = ("File too large", "file writer stopped") if name in ("view", "run --rerun") else ("File too large",)
    assert words.format(d=tmp_path) in line and any(r in line for r in reasons), line


def test_a_bag_cut_by_the_disk_is_salvaged(tmp_path):
    """`run --out` stopped by the disk leaves a bag without its summary that the reader salvages
    (and `bag recover` turns into a complete one); the messages before the cut are all there."""
    out = tmp_path / "r.mcap"
    error_line(limited(["run", "--duration", "300", "--out", str(out)], 600_000), "run")
    assert out.stat().st_size == 600_000  # two of its chunks (about 230 KB each) whole
    with open_bag(out) as b:
        (info,) = b.recovered_info()
        assert b.recovered == [out] and info["messages"] > 1000 and info["until_s"] > 10.0
    fixed = tmp_path / "fixed.mcap"
    assert main(["bag", "recover", str(out), str(fixed)]) == 0
    with open_bag(fixed) as b:
        assert b.recovered == []


def test_a_csv_refused_by_the_disk_keeps_the_bag_written_before(tmp_path, capsys, monkeypatch):
    def no_space(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savetxt", no_space)
    bag, csv = tmp_path / "r.mcap", tmp_path / "r.csv"
    assert main(["run", "--duration", "5", "--out", str(bag), "--csv", str(csv)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"furl-twin run: error: --csv {csv}: cannot write (No space left on device)"
    with open_bag(bag) as b:
        assert b.recovered == [] and b.message_count("/joint_states") == 501


def _read_only(folder: Path, monkeypatch) -> None:
    """Make `folder` unwritable: chmod where it binds, else (root) PermissionError at open()."""
    folder.chmod(0o500)
    probe = folder / ".probe"
    try:
        probe.write_text("x")
    except PermissionError:
        return
    probe.unlink()
    real = io.open

    def refuse(file, mode="r", *a, **k):
        if any(c in mode for c in "wax+") and isinstance(file, (str, os.PathLike)) \
                and Path(file).resolve().parent == folder.resolve():
            raise PermissionError(errno.EACCES, "Permission denied", os.fspath(file))
        return real(file, mode, *a, **k)

    monkeypatch.setattr(io, "open", refuse)
    monkeypatch.setattr("builtins.open", refuse)


@pytest.mark.parametrize("args, option", [
    (["config-docs", "-o", "{d}/c.md"], "--output"),
    (["run", "--duration", "2", "--csv", "{d}/r.csv"], "--csv"),
    (["sweep", "--param", "MT", "--values", "13", "--wind", "8:9:1", "--no-progress", "--out", "{d}/s"], "--out"),
])
def test_a_read_only_folder_is_one_line(args, option, tmp_path, capsys, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    if args[0] == "sweep":
        (ro / "s").mkdir()
        ro = ro / "s"
    _read_only(ro, monkeypatch)
    try:
        code = main([a.format(d=tmp_path / "ro") for a in args])
    finally:
        ro.chmod(0o700)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"{option} {tmp_path / 'ro'}" in err and "Permission denied" in err, err


def test_write_failure_names_the_option_the_error_is_about(tmp_path):
    outs = {"--out": str(tmp_path / "a.mcap"), "--csv": str(tmp_path / "d")}
    e = write_failure(outs, PermissionError(errno.EACCES, "Permission denied", str(tmp_path / "d" / "x.csv")))
    assert isinstance(e, OutputError) and str(e) == f"--csv {tmp_path / 'd'}: cannot write x.csv (Permission denied)"
    e = write_failure(outs, OSError(errno.ENOSPC, "No space left on device"))
    assert str(e) == f"--out {outs['--out']} or --csv {outs['--csv']}: cannot write (No space left on device)"
    # an error about another file (an input that vanished), or not about writing, is not an output's
    assert write_failure(outs, FileNotFoundError(errno.ENOENT, "No such file", "/elsewhere/in.csv")) is None
    assert write_failure(outs, OSError(errno.EIO, "Input/output error")) is None
    assert write_failure({}, OSError(errno.ENOSPC, "No space left on device")) is None
