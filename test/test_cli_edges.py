"""The daily-use rough edges of the CLI (issue 24 §2), each pinned: the ROS domain, output formats,
initial states, run --set, flag conventions, help examples, and what commands say they did."""
from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from furl_twin.cli.main import main
from paths import PAPER_CONFIG, REPO

PAPER = str(PAPER_CONFIG)


@pytest.mark.parametrize("command", [["up", "--fast", "--duration", "1"], ["sim", "--duration", "1"]])
@pytest.mark.parametrize("domain", ["240", "abc"])
def test_an_unusable_ros_domain_id_is_one_line_and_exit_2(command, domain):
    """Fast DDS's raw error and exit 1 before; now one line, before any config is loaded or rclpy starts."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "ROS_DOMAIN_ID": domain}
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "furl_twin", *command], capture_output=True, text=True, env=env,
                          timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and f"ROS_DOMAIN_ID={domain!r}: must be a whole number in 0..232" in lines[0]
    assert time.monotonic() - t0 < 60


def test_run_graph_checks_the_domain_before_rclpy(monkeypatch, capsys):
    """`ros2 run furl_twin sim` goes through run_graph, not the CLI: the same check."""
    from furl_twin.ros import entry

    monkeypatch.setenv("ROS_DOMAIN_ID", "240")
    assert entry.run_graph("sim", lambda: pytest.fail("nodes built")) == 2
    assert "ROS_DOMAIN_ID='240'" in capsys.readouterr().err
    monkeypatch.setenv("ROS_DOMAIN_ID", "232")
    assert entry.domain_id_problem() is None


def _run_json(capsys, *argv) -> dict:
    import json

    assert main(["run", "--config", PAPER, "--duration", "2", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


def test_run_out_chooses_the_format_by_extension(tmp_path, capsys):
    """`run --out x.csv` used to make a bag folder named x.csv/."""
    import numpy as np

    from furl_twin.io.bag import open_bag

    s = _run_json(capsys, "--out", str(tmp_path / "x.csv"))
    assert (tmp_path / "x.csv").is_file() and s["csv"] == str(tmp_path / "x.csv")
    data = np.loadtxt(tmp_path / "x.csv", delimiter=",", skiprows=1)
    assert data.shape == (201, 14)
    _run_json(capsys, "-o", str(tmp_path / "x.mcap"))
    with open_bag(tmp_path / "x.mcap") as b:
        assert b.read_joint_states("/joint_states", ("yaw", "furl"))[0].size == 201
    assert main(["run", "--config", PAPER, "--duration", "2", "--out", str(tmp_path / "x.txt")]) == 2
    err = capsys.readouterr().err
    assert "unknown output format '.txt'" in err and not (tmp_path / "x.txt").exists()


def test_run_starts_aligned_with_the_first_wind_sample_unless_told(tmp_path, capsys):
    """The twin always started at yaw 0, whatever the wind's direction; a west wind (270°, every
    default spec) is yaw 0, so those runs are unchanged."""
    s = _run_json(capsys, "--wind", "constant:8,200")
    assert s["initial"]["yaw_deg"] == pytest.approx(70.0) and "aligned" in s["initial"]["yaw"]
    assert abs(s["max_abs_yaw_error_deg"]) < 10.0  # from 0 it would start 70° off
    s = _run_json(capsys, "--wind", "constant:8,200", "--initial", "yaw_deg=10,furl_deg=5,rotor_rpm=100")
    assert s["initial"] == {"yaw_deg": pytest.approx(10.0), "furl_deg": pytest.approx(5.0),
                            "rotor_rpm": pytest.approx(100.0), "yaw": "--initial"}
    s = _run_json(capsys, "--wind", "constant:8,200", "--initial", "furl_deg=5")
    assert s["initial"]["yaw_deg"] == pytest.approx(70.0) and s["initial"]["furl_deg"] == pytest.approx(5.0)
    s = _run_json(capsys, "--wind", "constant:8,200", "--initial", "config")
    assert s["initial"]["yaw_deg"] == 0.0
    west = _run_json(capsys, "--wind", "constant:8")
    assert west["initial"]["yaw_deg"] == 0.0
    for bad, words in (("yaw=1", "expected 'aligned', 'config' or yaw_deg="),
                       ("yaw_deg=abc", "--initial yaw_deg must be a number, got 'abc'"), ("yaw_deg=9999", "yaw0_deg")):
        assert main(["run", "--config", PAPER, "--duration", "1", "--initial", bad]) == 2
        assert words in capsys.readouterr().err


def test_run_set_changes_a_config_value(capsys):
    base = _run_json(capsys, "--wind", "constant:14")
    s = _run_json(capsys, "--wind", "constant:14", "--set", "MT=9", "--set", "wake_model=none")
    assert s["set"] == {"MT": 9.0, "wake_model": "none"} and s["final"] != base["final"]
    for bad, words in (("MT", "expected NAME=VALUE"), ("XX=1", "no such config field"), ("MT=abc", "not a float"),
                       ("MT=-5", "MT")):
        assert main(["run", "--config", PAPER, "--duration", "1", "--set", bad]) == 2
        assert words in capsys.readouterr().err


def test_up_starts_aligned_with_its_wind(tmp_path):
    from furl_twin.io.bag import open_bag

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for initial, yaw in (("aligned", 70.0), ("yaw_deg=10", 10.0)):
        bag = tmp_path / f"{yaw:g}.mcap"
        done = subprocess.run([sys.executable, "-m", "furl_twin", "up", "--config", PAPER, "--fast", "--duration", "1",
                               "--wind", "constant:8,200", "--initial", initial, "--record", str(bag)],
                              capture_output=True, text=True, env=env, timeout=300)
        assert done.returncode == 0, done.stderr
        with open_bag(bag) as b:
            _, pos, _, _ = b.read_joint_states("/joint_states", ("yaw", "furl"))
        assert pos[0, 0] == pytest.approx(yaw * 3.141592653589793 / 180.0, abs=1e-9)


def _subparsers():
    import argparse

    from furl_twin.cli.main import build_parser

    root = build_parser()
    out = {"": root}

    def walk(p, prefix):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sp in a.choices.items():
                    out[(prefix + " " + name).strip()] = sp
                    walk(sp, prefix + " " + name)
    walk(root, "")
    return out


def test_no_command_takes_an_abbreviated_flag(tmp_path, capsys):
    """`compare BAG --wind log:F` was read as --wind-topic log:F."""
    assert all(p.allow_abbrev is False for p in _subparsers().values())
    with pytest.raises(SystemExit) as e:
        main(["compare", str(tmp_path / "b.mcap"), "--config", PAPER, "--wind-top", "/w"])
    assert e.value.code == 2 and "unrecognized arguments: --wind-top" in capsys.readouterr().err


WRITERS = ["run", "compare", "calibrate", "config-docs", "import-openfast", "import-openfast-output", "view", "urdf",
           "record", "sweep", "roadmap", "energy", "dynamic", "up"]


@pytest.mark.parametrize("command", WRITERS)
def test_every_writing_command_takes_o_and_out(command):
    """One output convention, -o/--out; the old spellings (--output, up's --record) still work."""
    p = _subparsers()[command]
    opts = {o for a in p._actions for o in a.option_strings}
    assert {"-o", "--out"} <= opts, command
    dest = next(a.dest for a in p._actions if "--out" in a.option_strings)
    for old in ("--output", "--record"):
        if old in opts:
            assert next(a.dest for a in p._actions if old in a.option_strings) == dest


@pytest.mark.parametrize("command", sorted(set(_subparsers()) - {"", "compile", "bag"}))
def test_every_help_ends_with_an_example_of_its_command(command, capsys):
    with pytest.raises(SystemExit):
        main([*command.split(), "--help"])
    lines = [ln for ln in capsys.readouterr().out.rstrip().splitlines()]
    tail = lines[lines.index("examples:") + 1:] if "examples:" in lines else []
    assert tail and all(ln.startswith(f"  furl-twin {command.split()[0]} ") for ln in tail), (command, lines[-3:])


def test_help_states_a_default_config_only_where_there_is_one(capsys):
    for command, required in (("compare", True), ("run", False)):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert ("default: the paper turbine" in text) is not required
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    assert "for negative values write" not in capsys.readouterr().out


def test_the_first_dynamic_example_gives_a_study_with_events(tmp_path, monkeypatch, capsys):
    """`dynamic --help`'s first example used to give an empty study (no furl event) with the shipped config."""
    import json
    import shlex

    from furl_twin.cli import cmd_dynamic

    argv = shlex.split(cmd_dynamic.EXAMPLES[0])[1:]
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert sum(len(r["events"]) for r in s["runs"]) > 0


def test_spawning_a_viewer_without_a_display_says_so(tmp_path, monkeypatch, capsys):
    """`view --spawn` printed "opened in the Rerun viewer" though the viewer died, and `run --rerun`
    blamed "a full or read-only disk?"."""
    from furl_twin.cli import cmd_view
    from furl_twin.errors import FurlTwinError

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "--config", PAPER, "--duration", "1", "--rerun"]) == 2
    err = capsys.readouterr().err
    assert "--rerun spawn: no display here" in err and "disk" not in err and len(err.strip().splitlines()) == 1
    bag = tmp_path / "r.mcap"
    assert main(["run", "--config", PAPER, "--duration", "2", "-o", str(bag)]) == 0
    capsys.readouterr()
    assert main(["view", str(bag), "--config", PAPER, "-o", str(tmp_path / "r.rrd"), "--spawn"]) == 2
    out, err = capsys.readouterr()
    assert "wrote" in out and "opened" not in out and "--spawn: no display here" in err and (tmp_path / "r.rrd").is_file()
    monkeypatch.setenv("DISPLAY", ":99")
    dying = tmp_path / "viewer"
    dying.write_text("#!/bin/sh\necho 'Error: winit EventLoopError' >&2\nexit 1\n")
    dying.chmod(0o755)
    with pytest.raises(FurlTwinError, match=r"--spawn: the Rerun viewer exited at once \(code 1: Error: winit"):
        cmd_view.spawn_viewer(tmp_path / "r.rrd", str(dying))
    assert "opened" not in capsys.readouterr().out


def test_commands_that_write_files_say_what_they_wrote(tmp_path, capsys):
    from paths import SWRT

    outb = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb"
    cases = [
        (["run", "--config", PAPER, "--duration", "1", "-o", "{d}/r.csv"], "r.csv"),
        (["run", "--config", PAPER, "--duration", "1", "-o", "{d}/r.mcap"], "r.mcap"),
        (["config-docs", "-o", "{d}/c.md"], "c.md"),
        (["urdf", "--config", PAPER, "-o", "{d}/t.urdf"], "t.urdf"),
        (["import-openfast-output", str(outb), "-o", "{d}/o.mcap"], "o.mcap"),
        (["bag", "recover", "{d}/r.mcap", "{d}/copy.mcap"], "copy.mcap"),
        (["view", "{d}/r.mcap", "--config", PAPER, "-o", "{d}/r.rrd"], "r.rrd"),
    ]
    for argv, name in cases:
        assert main([a.replace("{d}", str(tmp_path)) for a in argv]) == 0, argv
        out = capsys.readouterr().out
        assert "wrote" in out and name in out and (tmp_path / name).exists(), (argv, out)


def test_sim_initial_state_parameters():
    """`sim --wind SPEC` aligns with its first sample; `--initial` values become the config parameters;
    listening to /wind (no --wind) the config's yaw stays."""
    pytest.importorskip("rclpy")
    from furl_twin.cli import cmd_sim
    from furl_twin.cli.main import build_parser

    def params(*argv):
        args = build_parser().parse_args(["sim", "--config", PAPER, *argv])
        return {p.name: p.value for p in cmd_sim.overrides(args)}

    assert params("--wind", "constant:8,200")["yaw0_deg"] == pytest.approx(70.0)
    got = params("--wind", "constant:8,200", "--initial", "yaw_deg=5,rotor_rpm=300")
    assert got["yaw0_deg"] == 5.0 and got["rpm0"] == 300.0
    assert "yaw0_deg" not in params() and "yaw0_deg" not in params("--wind", "constant:8,200", "--initial", "config")
