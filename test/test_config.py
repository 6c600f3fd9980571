"""Strict config loading: one line naming the field, value and range for every bad input."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from furl_twin.errors import ConfigError
from furl_twin.io.config import load_config, read_values
from furl_twin.io.tables import rotor_inputs

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "paper.yaml"


def _write(tmp_path, text: str) -> Path:
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


def _paper_with(tmp_path, old: str, new: str) -> Path:
    text = PAPER.read_text()
    assert old in text
    p = tmp_path / "paper.yaml"
    p.write_text(text.replace(old, new))
    (tmp_path / "airfoils").symlink_to(ROOT / "config" / "airfoils")
    return p


def test_paper_config_loads_and_is_a_ros_params_file():
    spec = load_config(PAPER)
    assert spec.values["MT"] == 13.0 and spec.values["gamma_deg"] == 18.75
    assert spec.rotor_ct.max() > 0.5
    assert list(read_values(PAPER))  # flat names under furl_twin_sim.ros__parameters


@pytest.mark.parametrize("old,new,msg", [
    ("    MT: 13.0", "    MT: -1.0", r"tail\.MT: value -1 kg is out of range \[0\.1, 1000\]"),
    ("    MT: 13.0", "    MT: .nan", r"tail\.MT: value nan is not finite"),
    ("    MT: 13.0", "    MT: heavy", r"tail\.MT: expected a number in kg, got 'heavy'"),
    ("    MT: 13.0", "    MT: 13.0\n    MTT: 1.0", r"unknown key 'MTT'"),
    ("    L3: 1.01           # [m]\n", "", r"geometry\.L3: missing"),
    ("    furl_upper_deg: 66.0", "    furl_upper_deg: -5.0", r"furl_upper_deg: -5 deg must be above"),
    ("    rotor_model: fixed_tsr", "    rotor_model: magic", r"rotor_model: 'magic' is not one of fixed_tsr, free_speed"),
])
def test_bad_values_are_refused_with_one_line(tmp_path, old, new, msg):
    with pytest.raises(ConfigError, match=msg) as e:
        load_config(_paper_with(tmp_path, old, new))
    assert "\n" not in str(e.value)


def test_bad_yaml_and_layout(tmp_path):
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(_write(tmp_path, "furl_twin_sim: [\n"))
    with pytest.raises(ConfigError, match="top level"):
        load_config(_write(tmp_path, "MT: 3\n"))
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "missing.yaml")


def test_cli_exit_code_2_and_no_traceback(tmp_path):
    bad = _paper_with(tmp_path, "    MT: 13.0", "    MT: 1e9")
    r = subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(bad), "--duration", "1"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "tail.MT" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_config_reference_is_generated_from_the_schema():
    from furl_twin.cli.cmd_config_docs import render

    assert (ROOT / "docs" / "config.md").read_text() == render()


def test_config_reference_rows_stay_readable():
    """A description longer than LONG_DESCRIPTION goes, wrapped, in a list below its section's
    table; every field still has its row and every line stays short."""
    from furl_twin import schema
    from furl_twin.cli.cmd_config_docs import LONG_DESCRIPTION, render

    text = render()
    assert max(len(line) for line in text.splitlines()) < 600
    long = [f for f in schema.FIELDS if len(f.description) > LONG_DESCRIPTION]
    assert long, "no field with a long description: the test checks nothing"
    for f in schema.FIELDS:
        assert f"| `{f.name}` |" in text
    for f in long:
        assert f"| `{f.name}` |" in text and f"- `{f.name}`: " in text
        assert f"| {f.description}" not in text


def test_rotor_tables_cache_gives_the_solved_tables(tmp_path, monkeypatch):
    """build_spec keeps the BEM tables on disk; what it reads back is what the solver gives."""
    import math

    from furl_twin.io.tables import TSR_GRID
    from furl_twin.model.rotor import bem

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    first = load_config()
    assert len(list((tmp_path / "furl_twin" / "rotor_tables").glob("*.pickle"))) == 1
    again = load_config()
    v = first.values
    blade, opts, _ = rotor_inputs(v)
    solved = bem.rotor_tables(blade, TSR_GRID, pitch=math.radians(v["pitch_deg"]), rho=v["rho"], options=opts)
    for spec in (first, again):
        assert np.array_equal(spec.rotor_ct, solved.ct) and np.array_equal(spec.rotor_cq, solved.cq)
    pitched = load_config(pitch_deg=v["pitch_deg"] + 2.0)
    assert len(list((tmp_path / "furl_twin" / "rotor_tables").glob("*.pickle"))) == 2
    assert not np.array_equal(pitched.rotor_ct, first.rotor_ct)
