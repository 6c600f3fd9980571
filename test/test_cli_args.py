"""CLI arguments: negative numbers in lists as users type them; outputs never overwritten without
--force and never written through a symbolic link (one line, exit code 2)."""
from __future__ import annotations

import argparse

import pytest

from furl_twin.cli import main as M
from furl_twin.cli.common import ArgError, check_output, start_time_ns


def _parse(*argv):
    p = M.build_parser()
    return p.parse_args(M.attach_negative_values(list(argv), M.value_options(p)))


@pytest.mark.parametrize("argv, dest, value", [
    (["sweep", "--param", "beta_deg", "--values", "-2,2"], "values", "-2,2"),
    (["sweep", "--param", "beta_deg", "--values", "-4:-1:1"], "values", "-4:-1:1"),
    (["sweep", "--param", "beta_deg", "--values=-2,2"], "values", "-2,2"),
    (["wind", "--time-offset", "-3.5"], "time_offset", -3.5),
    (["sim", "--fleet-offset", "-.5"], "fleet_offset", -0.5),
])
def test_negative_values_as_typed(argv, dest, value):
    assert getattr(_parse(*argv), dest) == value


def test_ros_args_and_short_options_are_left_alone():
    opts = M.value_options(M.build_parser())
    argv = ["sim", "--ros-args", "-p", "yaw0:=-0.5", "--values", "-1"]
    assert M.attach_negative_values(argv, opts) == argv
    assert M.attach_negative_values(["urdf", "-o", "-x.urdf"], opts) == ["urdf", "-o", "-x.urdf"]


def test_every_writing_command_has_force():
    p = M.build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    for mod in M._commands():
        opts = {o for a in sub.choices[mod.NAME]._actions for o in a.option_strings}
        assert ("--force" in opts) == bool(getattr(mod, "OUTPUTS", None)), mod.NAME
        for dest in getattr(mod, "OUTPUTS", {}):
            assert any(a.dest == dest for a in sub.choices[mod.NAME]._actions), (mod.NAME, dest)


def test_check_output(tmp_path):
    f = tmp_path / "a.csv"
    assert check_output(f, "--csv") == f
    f.write_text("x")
    with pytest.raises(ArgError, match="refusing to overwrite it \\(use --force\\)"):
        check_output(f, "--csv")
    assert check_output(f, "--csv", force=True) == f
    link = tmp_path / "l.csv"
    link.symlink_to(tmp_path / "nowhere.csv")
    with pytest.raises(ArgError, match="symbolic link"):
        check_output(link, "--csv", force=True)
    d = tmp_path / "out"
    assert check_output(d, "--out", directory=True, names=("sweep_*",)) == d
    d.mkdir()
    (d / "notes.txt").write_text("x")
    check_output(d, "--out", directory=True, names=("sweep_*",))  # other files are not the command's
    (d / "sweep_curves.csv").write_text("x")
    with pytest.raises(ArgError, match="sweep_curves.csv of an earlier run; refusing to overwrite"):
        check_output(d, "--out", directory=True, names=("sweep_*",))
    check_output(d, "--out", force=True, directory=True, names=("sweep_*",))
    (d / "sweep_tc.png").symlink_to(tmp_path / "elsewhere.png")
    with pytest.raises(ArgError, match="symbolic link"):
        check_output(d, "--out", force=True, directory=True, names=("sweep_*",))
    with pytest.raises(ArgError, match="not a directory"):
        check_output(f, "--out", force=True, directory=True)


@pytest.mark.parametrize("argv", [
    ["urdf", "-o", "{f}"],
    ["config-docs", "-o", "{f}"],
    ["sweep", "--param", "MT", "--values", "8", "--wind", "8:9:1", "--out", "{d}"],
])
def test_commands_refuse_existing_outputs(tmp_path, capsys, argv):
    f, d = tmp_path / "exists.txt", tmp_path / "full"
    f.write_text("keep")
    d.mkdir()
    (d / "sweep_summary.csv").write_text("keep")
    code = M.main([a.format(f=f, d=d) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and "refusing to overwrite" in err and err.count("\n") == 1
    assert f.read_text() == "keep" and (d / "sweep_summary.csv").read_text() == "keep"


def test_urdf_force_replaces(tmp_path):
    f = tmp_path / "t.urdf"
    f.write_text("old")
    assert M.main(["urdf", "-o", str(f), "--force"]) == 0
    assert f.read_text().lstrip().startswith("<?xml")


@pytest.mark.parametrize("text, ns", [
    ("2024-03-14T10:00:00Z", 1710410400 * 10**9),
    ("2024-03-14T10:00:00", 1710410400 * 10**9),
    ("2024-03-14T11:00:00+01:00", 1710410400 * 10**9),
    ("1970-01-01T00:00:00Z", 0),
])
def test_start_time(text, ns):
    assert start_time_ns(text) == ns


def test_start_time_now_and_refusals():
    import time

    assert abs(start_time_ns("now") - time.time_ns()) < 5e9
    for bad in ("yesterday", "1969-12-31T23:59:59Z"):
        with pytest.raises(argparse.ArgumentTypeError):
            start_time_ns(bad)
