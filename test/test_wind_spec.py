"""Wind spec parser: every contract form, the optional extras, and one-line errors."""
import numpy as np
import pytest

from furl_twin.errors import FurlTwinError, WindError
from furl_twin.wind.spec import WIND_SPEC_HELP, parse_wind_spec
from furl_twin.wind import (Constant, ExtremeOperatingGust, Ramp, Sine, Tabulated, Turbulent,
                                UpDown, iec_v_gust)


def test_constant_forms():
    src = parse_wind_spec("constant:10")
    assert isinstance(src, Constant)
    np.testing.assert_allclose(src.velocity([0.0, 100.0]), [[10, 0], [10, 0]])
    np.testing.assert_allclose(parse_wind_spec("constant:10,180").velocity(5.0), [0, 10], atol=1e-12)
    np.testing.assert_allclose(parse_wind_spec(" constant: 4 , 90 ").velocity(5.0), [-4, 0], atol=1e-12)


def test_sine_form():
    src = parse_wind_spec("sine:10,2,50")
    assert isinstance(src, Sine)
    np.testing.assert_allclose(src.speed_direction([0.0, 12.5, 37.5])[0], [10, 12, 8], atol=1e-12)
    np.testing.assert_allclose(parse_wind_spec("sine:10,2,50,180").velocity(12.5), [0, 12], atol=1e-12)


def test_ramp_and_updown_forms():
    ramp = parse_wind_spec("ramp:5,15,100")
    assert isinstance(ramp, Ramp) and ramp.duration == 100.0
    np.testing.assert_allclose(ramp.speed_direction([0, 50, 100, 500])[0], [5, 10, 15, 15])
    up = parse_wind_spec("updown:4,16,300")
    assert isinstance(up, UpDown) and up.duration == 600.0
    np.testing.assert_allclose(up.speed_direction([0, 150, 300, 450, 600, 900])[0], [4, 10, 16, 10, 4, 4])
    np.testing.assert_allclose(parse_wind_spec("updown:4,16,300,0").velocity(300.0), [0, -16], atol=1e-12)


def test_gust_form_and_options():
    g = parse_wind_spec("gust:12")
    assert isinstance(g, ExtremeOperatingGust)
    assert g.v_gust_mps == pytest.approx(iec_v_gust(12.0))
    assert g.speed_direction(g.t_start_s + 5.25)[0] == pytest.approx(12 + 0.74 * g.v_gust_mps)
    g2 = parse_wind_spec("gust:12,200,start=8,class=iii,category=C,diameter=5.8,hub=34.6")
    assert (g2.direction_deg, g2.t_start_s, g2.turbine_class, g2.turbulence_category) == (200.0, 8.0, "III", "C")
    assert g2.v_gust_mps == pytest.approx(iec_v_gust(12.0, "III", "C", 5.8, 34.6))
    assert parse_wind_spec("gust:12,vgust=3").v_gust_mps == 3.0


def test_turbulent_forms():
    a = parse_wind_spec("turbulent:10,0.15")
    assert isinstance(a, Turbulent) and a.seed == 0 and a.direction_deg == 270.0
    b = parse_wind_spec("turbulent:10,0.15,3")
    np.testing.assert_array_equal(b.velocity(np.arange(100.0)), Turbulent(10, 0.15, 3).velocity(np.arange(100.0)))
    c = parse_wind_spec("turbulent:10,0.15,3,180,hub=40,dt=0.02")
    assert (c.direction_deg, c.hub_height_m, c.dt_s) == (180.0, 40.0, 0.02)
    d = parse_wind_spec("turbulent:10,0.15,3", duration_s=7200.0)
    assert d.window_s >= 7200.0 and d.duration == 7200.0


def test_log_relative_path_resolves_against_cwd(tmp_path, monkeypatch):
    (tmp_path / "w.csv").write_text("time_s,speed_mps\n0,5\n10,7\n")
    monkeypatch.chdir(tmp_path)
    src = parse_wind_spec("log:w.csv")
    assert isinstance(src, Tabulated)
    np.testing.assert_allclose(src.velocity(5.0), [6.0, 0.0])
    shifted = parse_wind_spec("log:w.csv", variant_offset_s=2.0)
    np.testing.assert_allclose(shifted.variant(1).velocity(5.0), [6.4, 0.0])


def test_variant_offset_applies_to_deterministic_kinds():
    r = parse_wind_spec("ramp:0,10,10", variant_offset_s=1.0)
    np.testing.assert_allclose(r.variant(2).velocity(3.0), [5.0, 0.0])
    t = parse_wind_spec("turbulent:10,0.1,5", variant_offset_s=1.0)
    assert t.variant(1).spawn_key == (1,)


@pytest.mark.parametrize("spec, expected", [
    ("sine:10,x,50", "wind spec 'sine:10,x,50': DV must be a number, got 'x'"),
    ("sine:10,2", "PERIOD_S is missing"),
    ("ramp:5", "V_END is missing"),
    ("constant:", "V is missing"),
    ("constant:-3", "V must be in [0, 100] m/s"),
    ("ramp:-1,5,10", "V_START must be in [0, 100] m/s"),
    ("updown:5,-15,10", "V_HIGH must be in [5, 100] m/s"),
    ("sine:10,2,-5", "PERIOD_S must be > 0"),
    ("constant:nan", "V must be a finite number"),
    ("constant:10,north", "DIR_DEG must be a number"),
    ("constant:10,270,5", "too many fields"),
    ("turbulent:10,15", "TI must be in [0, 0.5]"),
    ("turbulent:10,-0.1", "TI must be in [0, 0.5]"),
    ("turbulent:10,0.1,1.5", "SEED must be an integer"),
    ("turbulent:10,0.1,dt=1", "dt must be in [0.001, 0.05] s"),
    ("gust:80", "V_HUB must be in (0, 56)"),
    ("gust:12,class=IV", "class must be one of"),
    ("gust:12,start=-1", "start must be >= 0"),
    ("gust:12,foo=1", "unknown option 'foo'"),
    ("gust:12,start=5,200", "after an option"),
    ("gust:12,start=5,start=6", "given twice"),
    ("storm:10", "unknown kind 'storm'"),
    ("10", "expected KIND:FIELDS"),
    ("", "expected KIND:FIELDS"),
    ("log:", "PATH is missing"),
    ("log:/no/such/file.csv", "file not found"),
])
def test_bad_specs_are_one_line_wind_errors(spec, expected):
    with pytest.raises(WindError) as e:
        parse_wind_spec(spec)
    msg = str(e.value)
    assert isinstance(e.value, FurlTwinError)
    assert expected in msg and "\n" not in msg


def test_non_string_spec():
    with pytest.raises(WindError, match="must be a string"):
        parse_wind_spec(10)


def test_log_errors_name_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.xyz").write_text("1 2\n")
    with pytest.raises(WindError, match=r"w\.xyz: unknown kind '\.xyz'"):
        parse_wind_spec("log:w.xyz")
    (tmp_path / "w.csv").write_text("time_s,speed_mps\n0,5\n")
    with pytest.raises(WindError, match="only for bags"):
        parse_wind_spec("log:w.csv#/wind")


def test_help_lists_every_kind():
    for kind in ("constant:", "sine:", "ramp:", "updown:", "gust:", "turbulent:", "log:"):
        assert kind in WIND_SPEC_HELP
    for example in [w for w in WIND_SPEC_HELP.splitlines()[-1].split()[1:] if not w.startswith("log:")]:
        parse_wind_spec(example)
