"""Hostile config files: every one is refused with one ConfigError line naming the field or the file."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from furl_twin.errors import ConfigError, FurlTwinError
from furl_twin.io.config import load_config, read_values

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "paper.yaml"
TEXT = PAPER.read_text()


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "airfoils").symlink_to(ROOT / "config" / "airfoils")
    return tmp_path


def _cfg(folder: Path, old: str = "", new: str = "", data: bytes | None = None) -> Path:
    p = folder / "c.yaml"
    if data is not None:
        p.write_bytes(data)
    else:
        assert old in TEXT
        p.write_text(TEXT.replace(old, new, 1))
    return p


def _refused(path: Path, match: str, err=ConfigError) -> str:
    with pytest.raises(err, match=match) as e:
        load_config(path)
    assert "\n" not in str(e.value)
    return str(e.value)


def test_duplicate_key_is_refused_naming_key_and_lines(folder):
    p = _cfg(folder, "    MT: 13.0", "    MT: 13.0\n    MT: 700")
    line = next(i for i, ln in enumerate(TEXT.splitlines(), 1) if ln.startswith("    MT: 13.0"))
    _refused(p, rf"line {line + 1}: duplicate key 'MT' \(first given on line {line}\)")
    q = _cfg(folder, "    MT: 13.0", "    MT: 13.0\n    extra: {a: 1, a: 2}")
    _refused(q, "duplicate key 'a'")


@pytest.mark.parametrize("text,value", [("1.3e1", 13.0), ("13e0", 13.0), ("1.3E+1", 13.0), ("+13.", 13.0)])
def test_yaml_1_2_numbers_are_numbers(folder, text, value):
    assert load_config(_cfg(folder, "    MT: 13.0", f"    MT: {text}")).values["MT"] == value


def test_yaml_1_2_numbers_in_every_reader(folder):
    p = _cfg(folder, "    MT: 13.0", "    MT: 1e1")
    assert read_values(p)["MT"] == 10.0
    from furl_twin.io.urdf import config_urdf

    assert "<robot" in config_urdf(p)
    from furl_twin.ros.params import initial_values

    assert initial_values(str(p), {})[0]["MT"] == 10.0
    v = load_config(_cfg(folder, "furl_viscous: 2.0", "furl_viscous: .5")).values
    assert v["furl_viscous"] == 0.5


@pytest.mark.parametrize("old,new,match", [
    ("    MT: 13.0", "    MT: .inf", r"tail\.MT: value inf is not finite"),
    ("    MT: 13.0", "    MT: " + "9" * 400, r"tail\.MT: value of 400 digits is out of range \[0\.1, 1000\]"),
    ("    MT: 13.0", "    MT: -" + "9" * 400, r"tail\.MT: value of 400 digits is out of range"),
    ("    MT: 13.0", "    MT: 1e400", r"tail\.MT: value inf is not finite"),
    ("    MT: 13.0", "    MT: " + "9" * 5000, r"a value cannot be read \(an integer with too many digits\)"),
])
def test_overflowing_numbers(folder, old, new, match):
    _refused(_cfg(folder, old, new), match)


@pytest.mark.parametrize("value,match", [
    (".inf", r"rotor\.n_blades: value inf is not finite"),
    ("-.inf", r"rotor\.n_blades: value -inf is not finite"),
    (".nan", r"rotor\.n_blades: value nan is not finite"),
    ("9" * 400, r"rotor\.n_blades: value of 400 digits is out of range \[1, 10\]"),
    ("2.5", r"rotor\.n_blades: expected a whole number"),
])
def test_int_field_hostile_values(folder, value, match):
    line = next(ln for ln in TEXT.splitlines() if ln.strip().startswith("n_blades:"))
    _refused(_cfg(folder, line, f"    n_blades: {value}"), match)


def test_encodings_and_binary_are_refused_by_name(folder):
    _refused(_cfg(folder, data=TEXT.encode("utf-16")), "config is UTF-16 or UTF-32 text; save it as UTF-8")
    _refused(_cfg(folder, data=TEXT.encode("utf-16-be")), "binary file")
    _refused(_cfg(folder, data=TEXT.replace("# ", "# é ", 1).encode("latin-1")), r"config is not UTF-8 text \(byte 0xe9")
    _refused(_cfg(folder, data=bytes(range(256)) * 8), "binary file")
    _refused(_cfg(folder, data=b"a: 1\n" * 300_000), "larger than the 1000000 bytes a config may have")
    assert load_config(_cfg(folder, data=b"\xef\xbb\xbf" + TEXT.encode())).values["MT"] == 13.0  # UTF-8 BOM


@pytest.mark.parametrize("text", [
    "furl_twin_sim:\n  ros__parameters:\n    MT: " + "[" * 100_000 + "]" * 100_000 + "\n",
    "a:\n" + "".join("  " * i + f"b{i}:\n" for i in range(1, 300)),
    "furl_twin_sim:\n  ros__parameters:\n    MT: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n",
])
def test_deep_nesting_is_one_line(folder, text):
    _refused(_cfg(folder, data=text.encode()), "nested deeper than 32 levels")


@pytest.mark.parametrize("ref", ["/etc/passwd", "../../../../etc/passwd", "airfoils/../../x.dat", "~/x.dat"])
def test_file_references_must_stay_in_the_config_folder(folder, ref):
    msg = _refused(_cfg(folder, "blade_file: airfoils/paper_blade.dat", f"blade_file: {ref}"), r"rotor\.blade_file: file .* is outside the config's folder")
    assert "root:x" not in msg


def test_a_named_folder_allows_files_outside(folder, tmp_path_factory, monkeypatch):
    other = tmp_path_factory.mktemp("shared")
    (other / "blade.dat").write_text((ROOT / "config" / "airfoils" / "paper_blade.dat").read_text())
    for f in (ROOT / "config" / "airfoils").glob("SH3052*.dat"):
        (other / f.name).symlink_to(f)
    p = _cfg(folder, "blade_file: airfoils/paper_blade.dat", f"blade_file: {other / 'blade.dat'}")
    _refused(p, "outside the config's folder")
    assert load_config(p, data_path=[other]).values["blade_file"] == str((other / "blade.dat").resolve())
    assert load_config(p, allow_outside=True).values["MT"] == 13.0
    monkeypatch.setenv("FURL_TWIN_DATA_PATH", str(other))
    assert load_config(p).values["MT"] == 13.0


def test_errors_never_echo_a_file_that_is_not_a_table(folder):
    secret = folder / "secret.txt"
    secret.write_text("rootx:0:0:hunter2 password line\nsecondxyz line\n")
    for old, new in (("blade_file: airfoils/paper_blade.dat", "blade_file: secret.txt"), ("vane_polar: flat_plate", "vane_polar: secret.txt")):
        with pytest.raises(FurlTwinError) as e:
            load_config(_cfg(folder, old, new))
        assert "hunter2" not in str(e.value) and "rootx" not in str(e.value), str(e.value)
    gen = _cfg(folder, "    MT: 13.0", "    MT: 13.0\n    generator_model: table\n    generator_table: secret.txt")
    with pytest.raises(FurlTwinError) as e:
        load_config(gen)
    assert "secondxyz" not in str(e.value) and ":2:" in str(e.value)


def test_blade_table_airfoil_files_stay_beside_it(folder):
    (folder / "blade.dat").write_text("airfoil 1 /etc/passwd\nr_m chord_m twist_deg airfoil\n0.1 0.1 1 1\n1 0.1 1 1\n")
    with pytest.raises(FurlTwinError, match="airfoil 1: the file must lie in the blade table's folder"):
        load_config(_cfg(folder, "blade_file: airfoils/paper_blade.dat", "blade_file: blade.dat"))


def test_cli_one_line_exit_2_for_hostile_configs(folder):
    cases = [_cfg(folder, data=TEXT.encode("utf-16"))]
    for i, (old, new) in enumerate([("    MT: 13.0", "    MT: 13.0\n    MT: 700"),
                                     ("blade_file: airfoils/paper_blade.dat", "blade_file: /etc/passwd")]):
        p = folder / f"h{i}.yaml"
        p.write_text(TEXT.replace(old, new, 1))
        cases.append(p)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for p in cases:
        r = subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(p), "--duration", "1"],
                           capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
        assert r.returncode == 2, r.stderr
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


# ------------------------------------------------------------------ any bytes: only the project's errors
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _only_project_errors(fn, *args) -> None:
    try:
        fn(*args)
    except FurlTwinError as e:
        assert "\n" not in str(e)


@_SETTINGS
@given(data=st.binary(max_size=2048))
def test_random_bytes_as_config_raise_only_config_errors(folder, data):
    _only_project_errors(load_config, _cfg(folder, data=data))


@_SETTINGS
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.sampled_from(list(b"{}[]:-&*!|>'\"#%@`,?\n\t .0e9"))),
                      min_size=1, max_size=8))
def test_mutated_configs_raise_only_config_errors(folder, edits):
    data = bytearray(TEXT.encode())
    for pos, byte in edits:
        data[pos % len(data)] = byte
    _only_project_errors(read_values, _cfg(folder, data=bytes(data)))


@_SETTINGS
@given(data=st.binary(max_size=2048))
def test_random_bytes_as_tables_raise_only_table_errors(tmp_path, data):
    from furl_twin.io.airfoil import read_airfoil, read_blade_table
    from furl_twin.io.generator_table import read_speed_torque_table

    p = tmp_path / "t.dat"
    p.write_bytes(data)
    _only_project_errors(read_airfoil, p)
    _only_project_errors(read_blade_table, p, 3)
    _only_project_errors(read_speed_torque_table, p)


def test_yaml_aliases_are_refused_before_they_expand(folder):
    """A 'billion laughs' alias bomb took 60 s and 2.7 GB before anything answered."""
    bomb = ["furl_twin_sim:\n  ros__parameters:\n    name: x\n", "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"]
    bomb += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 12)]
    import time

    t0 = time.monotonic()
    msg = _refused(_cfg(folder, data="".join(bomb).encode()), r"line 5: YAML aliases \(\*name\) are not allowed")
    assert time.monotonic() - t0 < 5.0 and "lol" not in msg
    _refused(_cfg(folder, "    MT: 13.0", "    MT: &m 13.0\n    MR: *m"), "YAML aliases")


def test_a_symbolic_link_inside_the_folder_to_a_file_outside_is_outside(folder, tmp_path_factory):
    outside = tmp_path_factory.mktemp("elsewhere") / "blade.dat"
    outside.write_text((ROOT / "config" / "airfoils" / "paper_blade.dat").read_text())
    for f in (ROOT / "config" / "airfoils").glob("SH3052*.dat"):
        (outside.parent / f.name).symlink_to(f)
    (folder / "blade.dat").symlink_to(outside)
    (folder / "linked").symlink_to(outside.parent, target_is_directory=True)
    for ref in ("blade.dat", "linked/blade.dat"):
        _refused(_cfg(folder, "blade_file: airfoils/paper_blade.dat", f"blade_file: {ref}"),
                 r"rotor\.blade_file: file .* is outside the config's folder")
    assert load_config(_cfg(folder, "blade_file: airfoils/paper_blade.dat", "blade_file: blade.dat"),
                       data_path=[outside.parent]).values["MT"] == 13.0


@pytest.mark.parametrize("row, expected", [
    ("10 1e300 0.1", r"cl 1e\+300 at alpha 10 deg is outside -5..5"),
    ("10 1.0 -3", r"cd -3 at alpha 10 deg is outside -0.5..5"),
    ("10 1.0 0.1 400", r"cm 400 at alpha 10 deg is outside -5..5"),
])
def test_polar_values_are_bounded_at_load(folder, row, expected):
    """A vane polar with cl = 1e300 used to load."""
    (folder / "vane.dat").write_text(f"-180 0 0.1 0\n0 0 0.01 0\n{row}{' 0' if row.count(' ') == 2 else ''}\n180 0 0.1 0\n")
    _refused(_cfg(folder, "vane_polar: flat_plate", "vane_polar: vane.dat"), expected, err=FurlTwinError)
