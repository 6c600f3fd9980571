"""A first start says what it builds: table builds announce themselves and their progress on stderr
(never on stdout, which `--json` owns), `furl-twin compile` builds and caches the configs' tables, and
the test suite's pytest-xdist workers keep their ROS nodes apart."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time

import pytest
from conftest import MAX_DOMAIN_ID, worker_domain_id
from paths import PAPER_CONFIG, REPO, SWRT_CONFIG

from furl_twin.io import progress


def _furl_twin(*args: str, cache) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO), "XDG_CACHE_HOME": str(cache)}
    return subprocess.run([sys.executable, "-m", "furl_twin", *args], env=env, cwd=REPO, capture_output=True,
                          text=True, timeout=600)


def test_steps_say_what_runs_and_when_it_is_done(capsys):
    assert list(progress.counted(["a", "b", "c"], "three things")) == ["a", "b", "c"]
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert lines[0] == "furl-twin: three things ..." and lines[-1].startswith("furl-twin: three things: done in ")
    assert len(lines) == 2
    with progress.phase("one phase", " (a note)"):
        pass
    assert capsys.readouterr().err.splitlines() == ["furl-twin: one phase (a note) ...", "furl-twin: one phase: done in 0.0 s"]


def test_a_long_step_still_says_how_far_it_is(capsys, monkeypatch):
    """Off a terminal (stderr here is none) a line every PLAIN_PERIOD_S, however long one step takes."""
    monkeypatch.setattr(progress, "PLAIN_PERIOD_S", 0.05)
    update = progress.steps("slow work")
    update(1, 4)
    time.sleep(0.4)
    update(4, 4)
    time.sleep(0.2)
    lines = capsys.readouterr().err.splitlines()
    beats = [ln for ln in lines if ln.startswith("furl-twin: slow work: 1 of 4 after ")]
    assert lines[0] == "furl-twin: slow work ..." and len(beats) >= 3, lines
    assert lines[-1].startswith("furl-twin: slow work: done in ")  # and no beat after it


def test_a_failed_phase_does_not_say_done_and_ends_its_steps(capsys, monkeypatch):
    monkeypatch.setattr(progress, "PLAIN_PERIOD_S", 0.05)
    with pytest.raises(ValueError), progress.phase("doomed"):
        for _ in progress.counted(range(3), "loop"):
            progress.steps("inner")(1, 2)
            raise ValueError
    time.sleep(0.2)
    assert "done" not in capsys.readouterr().err and not progress._OPEN  # no line after the failure
    time.sleep(0.2)
    assert capsys.readouterr().err == ""


def test_a_cold_table_build_says_what_it_builds_on_stderr_only(tmp_path):
    """config/paper.yaml with an empty cache: `run --json` keeps stdout to the JSON and names the build
    on stderr; the next start finds the tables cached and says nothing of them."""
    r = _furl_twin("run", "--config", str(PAPER_CONFIG), "--duration", "1", "--json", cache=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["sim_time_s"] == pytest.approx(1.0)
    built = [ln for ln in r.stderr.splitlines() if "BEM rotor tables" in ln]
    assert built[0].startswith("furl-twin: building paper's BEM rotor tables (401 tip-speed ratios), once (cached in "
                               f"{tmp_path / 'furl_twin' / 'rotor_tables'})"), r.stderr
    assert built[-1].startswith("furl-twin: building paper's BEM rotor tables (401 tip-speed ratios): done in "), r.stderr
    again = _furl_twin("run", "--config", str(PAPER_CONFIG), "--duration", "1", "--json", cache=tmp_path)
    assert again.returncode == 0 and "building" not in again.stderr, again.stderr


def test_compile_builds_and_caches_a_configs_tables(tmp_path):
    r = _furl_twin("compile", "--config", str(PAPER_CONFIG), "--json", cache=tmp_path)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert [(t["config"], t["built"]) for t in s["tables"]] == [(str(PAPER_CONFIG), True)]
    assert s["table_cache_dir"] == str(tmp_path / "furl_twin") and s["cached"] is True
    assert len(list((tmp_path / "furl_twin" / "rotor_tables").glob("*.pickle"))) == 1
    assert "building paper's BEM rotor tables" in r.stderr
    again = json.loads(_furl_twin("compile", "--config", str(PAPER_CONFIG), "--json", cache=tmp_path).stdout)
    assert [t["built"] for t in again["tables"]] == [False]


def test_compile_refuses_a_missing_config_in_one_line(tmp_path):
    r = _furl_twin("compile", "--config", str(tmp_path / "nothing.yaml"), cache=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr


@pytest.mark.slow
def test_compile_builds_every_shipped_config_so_no_start_builds():
    """Plain `furl-twin compile` (what setup runs) on the suite's cache: every shipped config's tables
    are then cached, so the SWRT's start builds nothing (minutes on a cold cache; the suite's cache is
    scripts/test.sh's per-checkout .cache/, filled by its own compile)."""
    cache = os.environ["XDG_CACHE_HOME"]
    r = _furl_twin("compile", "--json", cache=cache)
    assert r.returncode == 0, r.stderr
    shipped = sorted(str(p) for p in PAPER_CONFIG.parent.glob("*.yaml"))
    assert sorted(t["config"] for t in json.loads(r.stdout)["tables"]) == shipped and str(SWRT_CONFIG) in shipped
    start = _furl_twin("run", "--config", str(SWRT_CONFIG), "--duration", "0.5", "--json", cache=cache)
    assert start.returncode == 0 and "building" not in start.stderr, start.stderr


def test_xdist_workers_get_domains_of_their_own():
    ids = [worker_domain_id(base, f"gw{k}") for base in (0, 23, 150, MAX_DOMAIN_ID) for k in range(2)]
    assert all(0 <= d <= MAX_DOMAIN_ID for d in ids)
    for base in (0, 23, 150, MAX_DOMAIN_ID):
        assert worker_domain_id(base, None) == worker_domain_id(base, "gw0") == base
        assert worker_domain_id(base, "gw1") != base


@pytest.mark.skipif(platform.machine() != "x86_64", reason="another x86-64 CPU target is named")
def test_kernels_cached_for_this_cpu_only():
    """`kernels.cached()` (what `compile` and the nodes' compile notice go by) holds for the machine
    the suite's kernels were compiled on, and not for another CPU target (NUMBA_CPU_NAME, as CI's
    AVX2 records run sets), whose start compiles: it must say so, not "already cached"."""
    probe = "from furl_twin.sim import kernels; print(kernels.cached())"
    load = ("from furl_twin.io.config import load_config; from furl_twin.sim import kernels; "
            f"kernels.load(load_config({str(PAPER_CONFIG)!r}), batch=False); print(kernels.cached())")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("NUMBA_CPU_NAME", None)
    env.pop("NUMBA_CPU_FEATURES", None)
    here = subprocess.run([sys.executable, "-c", load], env=env, capture_output=True, text=True, timeout=300)
    other = subprocess.run([sys.executable, "-c", probe], env={**env, "NUMBA_CPU_NAME": "x86-64-v3"},
                           capture_output=True, text=True, timeout=120)
    assert here.stdout.strip() == "True", here.stderr
    assert other.stdout.strip() == "False", other.stderr
