"""Airfoil and blade files: AeroDyn formats, furl_twin blade tables, one-line errors."""
import math
from pathlib import Path

import numpy as np
import pytest

from furl_twin.errors import FurlTwinError
from furl_twin.io.airfoil import (
    AirfoilFileError,
    BladeFileError,
    read_aerodyn_blade,
    read_aerodyn_blade_rows,
    read_airfoil,
    read_airfoil_tables,
    read_blade_table,
    read_openfast_rotor,
    write_blade_table,
)
from furl_twin.model.polar import Polar
from paths import SWRT

AIRFOILS = Path(__file__).resolve().parents[1] / "config" / "airfoils"


def _one_line(exc):
    msg = str(exc.value)
    assert "\n" not in msg and isinstance(exc.value, FurlTwinError)
    return msg


def test_aerodyn_airfoil_file_with_several_reynolds_tables():
    f = AIRFOILS / "SH3052Mod_AllRe_Hanley.dat"
    tabs = read_airfoil_tables(f)
    assert [t.reynolds for t in tabs] == [0.3e6, 0.5e6, 1.2e6]
    assert all(t.alpha_deg.size == 65 for t in tabs)
    first = read_airfoil(f)
    assert first.alpha[0] == -np.pi and first.alpha[-1] == np.pi
    cl, cd = first.evaluate(math.radians(5.0))
    assert (cl, cd) == (pytest.approx(1.4429), pytest.approx(0.0334))
    near = read_airfoil(f, reynolds=1.0e6)
    assert near.evaluate(math.radians(5.0))[0] == pytest.approx(1.4875)
    assert read_airfoil(f, reynolds=4.5e5).evaluate(math.radians(5.0))[0] == pytest.approx(1.4621)
    tail = read_airfoil(AIRFOILS / "TailPlate.dat")
    assert tail.evaluate(math.radians(35.0))[0] == pytest.approx(1.106)


def test_plain_column_polar_is_extended_by_viterna(tmp_path):
    f = tmp_path / "section.txt"
    rows = ["! alpha_deg cl cd", "# attached range only"]
    for a in range(-10, 17):
        rows.append(f"{a} {0.3 + 0.1 * a:.3f} {0.01 + 0.0004 * a * a:.5f}")
    f.write_text("\n".join(rows) + "\n")
    p = read_airfoil(f, cd_max=1.8)
    assert isinstance(p, Polar) and p.alpha[0] == pytest.approx(-np.pi)
    assert p.evaluate(math.radians(4.0))[0] == pytest.approx(0.7)
    assert p.evaluate(np.pi / 2)[1] == pytest.approx(1.8)
    with pytest.raises(AirfoilFileError, match="not -180..180") as e:
        read_airfoil(f, extrapolate=False)
    assert str(f) in _one_line(e)


@pytest.mark.parametrize("text, match", [
    ("0 0.1 0.01\n5 0.5\n", "expected 'alpha_deg cl cd"),
    ("0 0.1 0.01\n-5 0.5 0.02\n", "alpha must increase"),
    ("     3   NumAlf\n0 0.1 0.01\n", "cannot read it .*Not enough lines in table"),  # weio's reason
    ("  x   NumAlf\n", "cannot read it"),
    ("-200 0 0.1\n0 0.1 0.01\n", "beyond -180..180"),
])
def test_bad_airfoil_files_give_one_line_errors(tmp_path, text, match):
    f = tmp_path / "bad.dat"
    f.write_text(text)
    with pytest.raises(AirfoilFileError, match=match) as e:
        read_airfoil(f)
    assert _one_line(e).startswith(str(f))


def test_missing_airfoil_file(tmp_path):
    with pytest.raises(AirfoilFileError, match="cannot read airfoil file") as e:
        read_airfoil(tmp_path / "nope.dat")
    _one_line(e)


def test_aerodyn_blade_file_matches_the_converted_table():
    ad = SWRT / "SWRT" / "SWRT_AeroDyn_blade.dat"
    rows = read_aerodyn_blade_rows(ad)
    assert rows["BlSpn"].size == 17 and rows["BlAFID"].tolist()[-3:] == [3, 4, 4]
    assert rows["BlTwist"][-1] == pytest.approx(math.radians(3.2))
    polars = [read_airfoil(AIRFOILS / n) for n in
              ("TailPlate.dat", "SH3052Mod_AllRe_Hanley.dat", "SH3052Mod_AllRe_Elem14_Hanley.dat", "SH3052Mod_AllRe_Elem15_Hanley.dat")]
    b1 = read_aerodyn_blade(ad, polars, 3, 0.303, 2.9)
    b2 = read_blade_table(AIRFOILS / "swrt_blade.dat", 3, 2.9, 0.303)
    np.testing.assert_allclose(b1.r, b2.r, atol=1e-9)
    np.testing.assert_allclose(b1.chord, b2.chord, atol=1e-9)
    np.testing.assert_allclose(b1.twist, b2.twist, atol=1e-9)
    for p1, p2 in zip(b1.polars, b2.polars):
        np.testing.assert_array_equal(p1.cl, p2.cl)
    with pytest.raises(BladeFileError, match="airfoil id 3 is not among the 2") as e:
        read_aerodyn_blade(ad, polars[:2], 3, 0.303)
    _one_line(e)


def test_openfast_rotor_reads_switches_pitch_and_geometry():
    d = SWRT / "SWRT_YFree_VS_EDG01"
    rot = read_openfast_rotor(d / "SWRT_YFree_VS_EDG01_AeroDyn.dat", d / "SWRT_YFree_VS_EDG01_ElastoDyn.dat")
    assert rot.pitch == pytest.approx(math.radians(11.44))
    assert rot.shaft_tilt == pytest.approx(math.radians(-8.0)) and rot.precone == 0.0
    assert rot.blade.n_blades == 3 and rot.blade.tip_radius == 2.9 and rot.blade.hub_radius == 0.303
    o = rot.options
    assert (o.tip_loss, o.hub_loss, o.tangential_induction, o.axial_drag, o.tangential_drag) == (True, False, True, False, False)


def test_blade_table_round_trip_and_errors(tmp_path):
    (tmp_path / "af.dat").write_text((AIRFOILS / "SH3052Mod_AllRe_Hanley.dat").read_text())
    r = np.array([0.1, 0.5, 1.0])
    write_blade_table(tmp_path / "b.dat", r, [0.1, 0.08, 0.05], np.radians([20.0, 8.0, 2.0]), [1, 1, 1],
                      {1: "af.dat re=5e5"}, comment="test blade\nsecond line")
    b = read_blade_table(tmp_path / "b.dat", 2, 1.0, 0.1)
    np.testing.assert_allclose(b.twist, np.radians([20.0, 8.0, 2.0]), atol=1e-6)
    assert b.polars[0].evaluate(math.radians(5.0))[0] == pytest.approx(1.4621)  # Re 0.5e6 table
    assert b.n_blades == 2 and b.hub_radius == 0.1

    def bad(text, match, **kw):
        f = tmp_path / "bad.dat"
        f.write_text(text)
        with pytest.raises(BladeFileError, match=match) as e:
            read_blade_table(f, 3, **kw)
        assert _one_line(e).startswith(str(f))

    head = "airfoil 1 af.dat\nr_m chord_m twist_deg airfoil\n"
    bad("airfoil 1 af.dat\nradius chord twist\n0.1 0.1 3 1\n", "column header")
    bad(head + "0.1 0.1 3 2\n0.5 0.1 3 1\n", "airfoil id 2 is not declared")
    bad(head + "0.1 0.1 3\n", "expected 4 numbers")
    bad(head + "0.1 0.1 3 1\n", "at least 2 station")
    bad(head + "0.5 0.1 3 1\n0.1 0.1 3 1\n", "strictly increasing")
    bad(head + "0.1 0.1 3 1\n0.5 -0.1 3 1\n", "chord must be > 0")
    bad(head + "0.1 0.1 3 1\n0.5 0.1 3 1\n", "must lie within hub", tip_radius=0.4)
    bad("airfoil 1 missing.dat\nr_m chord_m twist_deg airfoil\n0.1 0.1 3 1\n0.5 0.1 3 1\n", "cannot read airfoil file")
    bad("airfoil 1 af.dat mach=0.3\n", "unknown airfoil option")
