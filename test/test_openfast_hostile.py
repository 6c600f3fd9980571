"""Every OpenFAST reader raises only the project's errors, in one line, for any byte string.

Property tests (hypothesis): random bytes and mutated copies of the reference files (bytes
flipped, runs deleted, junk inserted, the file cut) for the `.fst` deck import, `.outb`, text
`.out`, `.wnd` uniform wind, AeroDyn/ElastoDyn blade files, airfoil tables and blade tables.
A reader may accept a mutated file (a changed digit is often still a valid file); it may not
raise anything but a FurlTwinError, and its message is one line.
"""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furl_twin.errors import FurlTwinError
from furl_twin.io.airfoil import (read_aerodyn_blade_rows, read_airfoil, read_airfoil_tables, read_blade_table,
                                  read_openfast_rotor)
from furl_twin.io.openfast import import_deck, read_output
from furl_twin.wind.windlog import read_openfast_wind
from paths import REPO, SWRT

EDG01 = "SWRT_YFree_VS_EDG01"
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

_MUTATION = st.tuples(
    st.sampled_from(["flip", "delete", "insert", "cut", "digit"]),
    st.floats(0.0, 1.0),
    st.integers(1, 64),
    st.binary(min_size=1, max_size=16),
)
_JUNK = [b"nan", b"inf", b"-1e400", b"1e308", b"\x00", b"\xff\xfe", b'"', b"\n", b"!", b"===", b"  ", b"9" * 40]


def mutate(data: bytes, mutations) -> bytes:
    """Apply (kind, where in 0..1, length, bytes) edits to a file's bytes."""
    buf = bytearray(data)
    for kind, where, n, junk in mutations:
        i = int(where * len(buf)) if buf else 0
        if kind == "flip" and buf:
            for k in range(i, min(len(buf), i + n)):
                buf[k] ^= junk[k % len(junk)] or 0x20
        elif kind == "delete":
            del buf[i:i + n]
        elif kind == "insert":
            buf[i:i] = junk if n % 2 else _JUNK[n % len(_JUNK)]
        elif kind == "cut":
            del buf[i:]
        elif kind == "digit":
            k = next((j for j in range(i, len(buf)) if 48 <= buf[j] <= 57), None)
            if k is not None:
                buf[k:k + 1] = _JUNK[n % len(_JUNK)]
    return bytes(buf)


def only_project_errors(read, path: Path) -> None:
    """`read(path)` returns, or raises a FurlTwinError whose message is one line."""
    try:
        read(path)
    except FurlTwinError as e:
        text = str(e)
        assert text and "\n" not in text and "\r" not in text, repr(text)


@pytest.fixture(scope="module")
def swrt_copy():
    """A private copy of reference/swrt (the deck names files by relative paths)."""
    with tempfile.TemporaryDirectory() as d:
        dest = Path(d) / "swrt"
        shutil.copytree(SWRT, dest)
        yield dest


class _Scratch:
    """One file in a temp folder rewritten per example (hypothesis does not mix with tmp_path)."""

    def __init__(self, folder: Path, name: str):
        self.path = folder / name

    def write(self, data: bytes) -> Path:
        self.path.write_bytes(data)
        return self.path


@pytest.fixture(scope="module")
def scratch():
    """A temp folder holding a copy of config/swrt, so a blade table finds its airfoil files."""
    with tempfile.TemporaryDirectory() as d:
        shutil.copytree(REPO / "config" / "swrt", Path(d), dirs_exist_ok=True)
        yield Path(d)


def _head(path: Path, n_lines: int = 60) -> bytes:
    """The first lines of a long file: a smaller valid source, so each example stays quick."""
    return b"".join(path.read_bytes().splitlines(keepends=True)[:n_lines])


#: reader, scratch file name, bytes of a valid file of its kind
READERS = {
    "out": (lambda p: read_output(p), "x.out", _head(SWRT / "SWRT" / "FAST7_results" / "Test15.out")),
    "outb": (lambda p: read_output(p), "x.outb", (SWRT / EDG01 / f"{EDG01}.outb").read_bytes()),
    "wnd": (lambda p: read_openfast_wind(p), "x.wnd", (SWRT / "SWRT" / "Wind" / "EOG_01_R.wnd").read_bytes()),
    "airfoil": (lambda p: read_airfoil(p), "x.dat",
                (SWRT / "SWRT" / "Airfoils" / "SH3052Mod_AllRe_Hanley.dat").read_bytes()),
    "airfoil_tables": (lambda p: read_airfoil_tables(p), "x.dat",
                       (SWRT / "SWRT" / "Airfoils" / "TailPlate.dat").read_bytes()),
    "aerodyn_blade": (lambda p: read_aerodyn_blade_rows(p), "x.dat",
                      (SWRT / "SWRT" / "SWRT_AeroDyn_blade.dat").read_bytes()),
    "blade_table": (lambda p: read_blade_table(p, 3), "x.txt", (REPO / "config" / "swrt" / "blade.dat").read_bytes()),
}


@pytest.mark.parametrize("kind", sorted(READERS))
@SETTINGS
@given(data=st.binary(max_size=2048))
def test_random_bytes(scratch, kind, data):
    read, name, _ = READERS[kind]
    only_project_errors(read, _Scratch(scratch, name).write(data))


@pytest.mark.parametrize("kind", sorted(READERS))
@SETTINGS
@given(mutations=st.lists(_MUTATION, min_size=1, max_size=4))
def test_mutated_valid_file(scratch, kind, mutations):
    read, name, source = READERS[kind]
    only_project_errors(read, _Scratch(scratch, name).write(mutate(source, mutations)))


_DECK_FILES = [
    f"{EDG01}/{EDG01}.fst", f"{EDG01}/{EDG01}_ElastoDyn.dat", f"{EDG01}/{EDG01}_AeroDyn.dat",
    f"{EDG01}/{EDG01}_ServoDyn.dat", f"{EDG01}/{EDG01}_InflowWind.dat", f"{EDG01}/spd_trq.dat",
    "SWRT/SWRT_ED_Furl.dat", "SWRT/SWRT_Blade.dat", "SWRT/SWRT_AeroDyn_TFin.dat", "SWRT/SWRT_AeroDyn_blade.dat",
    "SWRT/Airfoils/TailPlate.dat", "SWRT/Airfoils/SH3052Mod_AllRe_Hanley.dat",
]


def _with_file(root: Path, rel: str, data: bytes, read) -> None:
    """Run `read` with one file of the deck replaced by `data`, then put the original back."""
    target = root / rel
    original = target.read_bytes()
    target.write_bytes(data)
    try:
        only_project_errors(read, root / EDG01 / f"{EDG01}.fst")
    finally:
        target.write_bytes(original)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.sampled_from(_DECK_FILES), mutations=st.lists(_MUTATION, min_size=1, max_size=3))
def test_deck_import_with_a_mutated_file(swrt_copy, which, mutations):
    """The `.fst` import (every file it reads) with one of its files mutated."""
    data = mutate((swrt_copy / which).read_bytes(), mutations)
    _with_file(swrt_copy, which, data, lambda p: import_deck(p, "x"))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.sampled_from(_DECK_FILES), data=st.binary(max_size=1024))
def test_deck_import_with_a_random_file(swrt_copy, which, data):
    _with_file(swrt_copy, which, data, lambda p: import_deck(p, "x"))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.sampled_from([f"{EDG01}/{EDG01}_AeroDyn.dat", f"{EDG01}/{EDG01}_ElastoDyn.dat",
                              "SWRT/SWRT_AeroDyn_blade.dat", "SWRT/Airfoils/SH3052Mod_AllRe_Hanley.dat"]),
       mutations=st.lists(_MUTATION, min_size=1, max_size=3))
def test_openfast_rotor_with_a_mutated_file(swrt_copy, which, mutations):
    """The AeroDyn + ElastoDyn rotor reader (blade file, airfoils) with one of its files mutated."""
    ad = swrt_copy / EDG01 / f"{EDG01}_AeroDyn.dat"
    ed = swrt_copy / EDG01 / f"{EDG01}_ElastoDyn.dat"
    target = swrt_copy / which
    original = target.read_bytes()
    target.write_bytes(mutate(original, mutations))
    try:
        only_project_errors(lambda _: read_openfast_rotor(ad, ed), ad)
    finally:
        target.write_bytes(original)


def test_the_valid_files_read(swrt_copy, scratch):
    """The unmutated sources read without error (so the mutations above start from valid files)."""
    for read, name, source in READERS.values():
        read(_Scratch(scratch, name).write(source))
    import_deck(swrt_copy / EDG01 / f"{EDG01}.fst", "x")
    read_openfast_rotor(swrt_copy / EDG01 / f"{EDG01}_AeroDyn.dat", swrt_copy / EDG01 / f"{EDG01}_ElastoDyn.dat")


def test_weio_says_nothing_on_stdout(capsys):
    """weio's warnings (duplicate labels in every multi-table airfoil file) stay off the CLI's stdout."""
    read_airfoil_tables(SWRT / "SWRT" / "Airfoils" / "SH3052Mod_AllRe_Hanley.dat")
    read_output(SWRT / EDG01 / f"{EDG01}.outb")
    assert capsys.readouterr().out == ""
