"""Field wind logs (TOA5, CSV/SCADA text): every format and option reads to the same wind as the
equivalent plain CSV; missing values and gaps are reported and handled by policy; windows keep the
log's absolute time; a 1.7 M-row log streams with bounded memory."""
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from furl_twin.errors import WindError
from furl_twin.wind.fieldlog import LogOptions, read_field_log
from furl_twin.wind.spec import parse_wind_spec
from furl_twin.wind.windlog import read_csv_wind
from furl_twin.model.frames import wind_velocity

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
EPOCH = 1710410400.0                       # 2024-03-14T10:00:00Z
T = np.arange(61) * 0.5                    # 30 s at 2 Hz
SPEED = np.round(8.0 + 2.0 * np.sin(T / 3.0), 2)
DIR = np.round(250.0 + 30.0 * np.sin(T / 5.0), 1)
TQ = np.linspace(-1.0, 31.0, 321)


def _plain(tmp_path, t=T, speed=SPEED, direction=DIR, name="plain.csv"):
    rows = "\n".join(f"{a:g},{b:.2f},{c:.1f}" for a, b, c in zip(t, speed, direction))
    p = tmp_path / name
    p.write_text("time_s,speed_mps,direction_deg\n" + rows + "\n")
    return read_csv_wind(p, LogOptions(max_gap=1e9))


def _stamps(fmt: str, offset_h: float = 0.0) -> list[str]:
    """The rows' times as text: `iso`, `iso_z`, `iso_off` (+HH:MM), `dmy`, `dotted`, `us`."""
    local = np.datetime64("2024-03-14T10:00:00", "ms") + np.rint((T + 3600 * offset_h) * 1000).astype(np.int64)
    out = []
    for s in local.astype(str):
        date, clock = s.split("T")
        y, m, d = date.split("-")
        if fmt == "iso":
            out.append(f"{date} {clock}")
        elif fmt == "iso_z":
            out.append(f"{date}T{clock}Z")
        elif fmt == "iso_off":
            out.append(f"{date}T{clock}{'+' if offset_h >= 0 else '-'}{int(abs(offset_h)):02d}:00")
        elif fmt == "dmy":
            out.append(f"{d}/{m}/{y} {clock}")
        elif fmt == "dotted":
            out.append(f"{d}.{m}.{y} {clock}")
        else:
            out.append(f"{m}/{d}/{y} {clock}")
    return out


def _write(tmp_path, name, header, rows, comment=""):
    p = tmp_path / name
    p.write_text(comment + header + "\n" + "\n".join(rows) + "\n")
    return p


def _same(src, ref, epoch=None):
    np.testing.assert_allclose(src.velocity(TQ), ref.velocity(TQ), atol=2e-6)
    assert src.epoch_s == epoch


def _uv(speed=SPEED, direction=DIR):
    return wind_velocity(speed, direction)


# ------------------------------------------------------------------ formats and options
def _variants():
    sd = list(zip(SPEED, DIR))
    uv = _uv()
    v = {}
    v["iso_z"] = ("a.csv", "TIMESTAMP,WS,WD", [f"{s},{a:.2f},{b:.1f}" for s, (a, b) in zip(_stamps("iso_z"), sd)], "", EPOCH)
    v["iso_offset"] = ("a.csv", "Timestamp,Wind speed,Wind direction",
                       [f"{s},{a:.2f},{b:.1f}" for s, (a, b) in zip(_stamps("iso_off", 2), sd)], "", EPOCH)
    v["iso_naive_tz"] = ("a.csv", "datetime,ws,wd", [f"{s},{a:.2f},{b:.1f}" for s, (a, b) in zip(_stamps("iso", 2), sd)],
                         "tz=+02:00", EPOCH)
    v["dmy_tz_name"] = ("a.csv", "Date/Time;WS_80m_Avg;WD_78m",
                        [f"{s};{a:.2f};{b:.1f}" for s, (a, b) in zip(_stamps("dmy", 1), sd)], "tz=Europe/Paris", EPOCH)
    v["dotted_utc"] = ("a.txt", "time\twind_speed\twind_direction",
                       [f"{s}\t{a:.2f}\t{b:.1f}" for s, (a, b) in zip(_stamps("dotted"), sd)], "", EPOCH)
    v["time_format"] = ("a.csv", "when,speed,dir", [f"{s},{a:.2f},{b:.1f}" for s, (a, b) in zip(_stamps("us"), sd)],
                        "time=when&time_format=%m/%d/%Y %H:%M:%S.%f", EPOCH)
    v["dmy_unpadded"] = ("a.csv", "Date/Time,WS,WD", [f"{s.lstrip('0').replace('/03/', '/3/')},{a:.2f},{b:.1f}"
                                                      for s, (a, b) in zip(_stamps("dmy"), sd)], "", EPOCH)
    v["unix_seconds"] = ("a.csv", "epoch,WS,WD", [f"{EPOCH + t:.1f},{a:.2f},{b:.1f}" for t, (a, b) in zip(T, sd)],
                         "time=epoch&time_format=unix", EPOCH)
    v["date_and_time"] = ("a.csv", "Date;Time;WS;WD", [f"{s.replace(' ', ';')};{a:.2f};{b:.1f}" for s, (a, b) in
                                                       zip(_stamps("dmy"), sd)], "", EPOCH)
    v["date_plus_time"] = ("a.csv", "Day,Clock,WS,WD", [f"{s.replace(' ', ',')},{a:.2f},{b:.1f}" for s, (a, b) in
                                                      zip(_stamps("iso"), sd)], "time=Day+Clock", EPOCH)
    v["kmh_in_name"] = ("a.csv", "time_s,WS [km/h],WD [deg]", [f"{t:g},{3.6 * a:.6f},{b:.1f}" for t, (a, b) in zip(T, sd)],
                        "", None)
    v["kmh_suffix"] = ("a.csv", "time_s,speed_kmh,direction_deg",
                       [f"{t:g},{3.6 * a:.6f},{b:.1f}" for t, (a, b) in zip(T, sd)], "", None)
    v["mph_option"] = ("a.csv", "time_s,WS,WD", [f"{t:g},{a / 0.44704:.7f},{b:.1f}" for t, (a, b) in zip(T, sd)],
                       "units=mph", None)
    v["knots_in_name"] = ("a.csv", "time_s,WS (kn),WD",
                          [f"{t:g},{a * 3600 / 1852:.7f},{b:.1f}" for t, (a, b) in zip(T, sd)], "", None)
    v["towards"] = ("a.csv", "time_s,speed_mps,direction_deg",
                    [f"{t:g},{a:.2f},{(b + 180) % 360:.1f}" for t, (a, b) in zip(T, sd)], "dir_convention=towards", None)
    v["vane_offset"] = ("a.csv", "time_s,speed_mps,direction_deg",
                        [f"{t:g},{a:.2f},{(b - 12.5) % 360:.1f}" for t, (a, b) in zip(T, sd)], "dir_offset=12.5", None)
    v["components"] = ("a.csv", "time_s,Ux,Uy", [f"{t:g},{x:.7f},{y:.7f}" for t, (x, y) in zip(T, uv)], "", None)
    rot = _uv(SPEED, DIR - 30.0)
    v["components_offset"] = ("a.csv", "time_s,Ux,Uy", [f"{t:g},{x:.7f},{y:.7f}" for t, (x, y) in zip(T, rot)],
                              "dir_offset=30", None)
    v["by_name"] = ("a.csv", "TIMESTAMP;RECORD;WS_80m_Avg;WS_60m_Avg;WD_78m;WD_58m",
                    [f"{s};{k};{a:.2f};{a - 1:.2f};{b:.1f};{b + 3:.1f}" for k, (s, (a, b)) in
                     enumerate(zip(_stamps("iso_z"), sd))], "speed=WS_80m_Avg&dir=WD_78m", EPOCH)
    v["stats_columns"] = ("a.csv", "TIMESTAMP,WS_80m_Avg,WS_80m_Std,WS_80m_Max,WD_78m,WD_78m_SD",
                          [f"{s},{a:.2f},0.5,{a + 2:.2f},{b:.1f},3.0" for s, (a, b) in zip(_stamps("iso_z"), sd)], "", EPOCH)
    v["toa5"] = ("a.dat", None, None, "", EPOCH)
    return v


VARIANTS = _variants()


def _toa5(tmp_path, extra_rows=()):
    lines = ['"TOA5","mast","CR1000","1","CR1000.Std.32","CPU:x.CR1","2","Table1"',
             '"TIMESTAMP","RECORD","WS_80m_Avg","WD_78m","T_air"', '"TS","RN","km/h","Deg","Deg C"',
             '"","","Avg","Smp","Avg"']
    stamps = [s.rstrip("0").rstrip(".") for s in _stamps("iso")]
    lines += [f'"{s}",{k},{3.6 * a:.6f},{b:.1f},12.1' for k, (s, a, b) in enumerate(zip(stamps, SPEED, DIR))]
    p = tmp_path / "a.dat"
    p.write_text("\r\n".join(lines + list(extra_rows)) + "\r\n")
    return p


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_each_format_reads_to_the_plain_csv_wind(tmp_path, monkeypatch, name):
    ref = _plain(tmp_path)
    fname, header, rows, query, epoch = VARIANTS[name]
    p = _toa5(tmp_path) if name == "toa5" else _write(tmp_path, fname, header, rows)
    monkeypatch.chdir(tmp_path)
    src = parse_wind_spec(f"log:{p.name}" + (f"?{query}" if query else ""))
    _same(src, ref, epoch)
    assert src.report.rows == T.size and src.report.missing_values == 0


def test_vertical_column_and_sonic_components(tmp_path):
    uv = _uv()
    w = np.round(0.2 * np.sin(T), 3)
    p = _write(tmp_path, "s.csv", "time_s,Ux,Uy,Uz", [f"{t:g},{x:.7f},{y:.7f},{z:.3f}" for t, (x, y), z in zip(T, uv, w)])
    src = read_csv_wind(p)
    v3 = src.velocity3(T)
    np.testing.assert_allclose(v3[:, :2], uv, atol=1e-6)
    np.testing.assert_allclose(v3[:, 2], w, atol=1e-12)
    np.testing.assert_array_equal(src.velocity(T), v3[:, :2])
    q = _write(tmp_path, "q.csv", "time_s,speed_mps,direction_deg,updraft",
               [f"{t:g},{a:.2f},{b:.1f},{z:.3f}" for t, a, b, z in zip(T, SPEED, DIR, w)])
    np.testing.assert_allclose(parse_wind_spec(f"log:{q}?w=updraft").velocity3(T)[:, 2], w)
    assert read_csv_wind(q).vz is None and np.all(read_csv_wind(q).velocity3(T)[:, 2] == 0.0)


# ------------------------------------------------------------------ missing values and gaps
def _with_missing(tmp_path):
    """The plain rows with sentinels, NAN and an empty cell in rows 5, 6 (speed), 20 (dir), 40 (both)."""
    rows = [f"{t:g},{a:.2f},{b:.1f}" for t, a, b in zip(T, SPEED, DIR)]
    rows[5] = f"{T[5]:g},-9999,{DIR[5]:.1f}"
    rows[6] = f"{T[6]:g},NAN,{DIR[6]:.1f}"
    rows[20] = f"{T[20]:g},{SPEED[20]:.2f},9999"
    rows[40] = f"{T[40]:g},,"
    return _write(tmp_path, "m.csv", "time_s,speed_mps,direction_deg", rows, comment="# logger export\n")


def test_sentinels_nan_and_empty_cells_are_reported_and_bridged(tmp_path):
    p = _with_missing(tmp_path)
    src = read_csv_wind(p)
    keep = np.setdiff1d(np.arange(T.size), [5, 6, 20, 40])
    ref = _plain(tmp_path, T[keep], SPEED[keep], DIR[keep])
    _same(src, ref)
    r = src.report
    assert r.rows == 61 and r.missing_values == 4
    assert r.missing_by_column == {"speed_mps": 3, "direction_deg": 2}
    assert [(s.line, s.rows) for s in r.spans] == [(8, 2), (23, 1), (43, 1)]       # file lines (comment, header)
    assert r.longest().length_s == pytest.approx(1.5) and r.gaps == []
    assert r.max_gap_s == pytest.approx(2.5)                                        # 5 median intervals
    assert "4 missing values, 3 missing spans (longest 1.5 s at line 8" in src.describe()
    with pytest.raises(WindError, match=r"m\.csv:8: missing wind \(2 rows, 1\.5 s; 3 missing spans in all\) and gaps=stop"):
        parse_wind_spec(f"log:{p}?gaps=stop")
    assert parse_wind_spec(f"log:{p}?missing=-9999,9999,1234.5").report.missing_values == 4
    with pytest.raises(WindError, match=r"m\.csv:8: speed_mps \(column 2\) must be >= 0, got -9999"):
        parse_wind_spec(f"log:{p}?missing=1234.5")                              # the list is replaced


def _with_gap(tmp_path):
    """The plain rows without t = 10.5 .. 19.5 s (a 10 s gap) and with row 50 NAN."""
    keep = (T <= 10.0) | (T >= 20.0)
    rows = [f"{t:g},{a:.2f},{b:.1f}" for t, a, b in zip(T[keep], SPEED[keep], DIR[keep])]
    k50 = int(np.flatnonzero(T[keep] == 25.0)[0])
    rows[k50] = "25,NAN,NAN"
    return _write(tmp_path, "g.csv", "time_s,speed_mps,direction_deg", rows), keep


def test_a_long_gap_stops_by_default_holds_or_interpolates_on_request(tmp_path):
    p, keep = _with_gap(tmp_path)
    with pytest.raises(WindError) as e:
        parse_wind_spec(f"log:{p}")
    msg = str(e.value)
    assert "g.csv:23: gap of 10 s in the wind (line 23, 10..20 s) is longer than max_gap=2.5 s" in msg
    assert "1 such gaps, longest 10 s at line 23" in msg and "gaps=hold" in msg and "\n" not in msg
    good = keep & (T != 25.0)
    ref = _plain(tmp_path, T[good], SPEED[good], DIR[good])
    _same(parse_wind_spec(f"log:{p}?max_gap=12"), ref)                 # interpolated up to 12 s
    held = parse_wind_spec(f"log:{p}?gaps=hold")
    np.testing.assert_allclose(held.velocity([10.0, 12.0, 19.5]), np.repeat(ref.velocity([10.0]), 3, axis=0))
    np.testing.assert_allclose(held.velocity([20.0, 30.0]), ref.velocity([20.0, 30.0]))
    np.testing.assert_allclose(held.velocity(24.8), ref.velocity(24.5))   # the NAN row held too
    r = held.report.as_dict()
    assert r["missing_spans"] == 2 and r["missing_values"] == 1 and r["policy"] == "hold"
    assert r["gaps"] == [{"start_s": 10.0, "end_s": 20.0, "length_s": 10.0, "line": 23}]
    assert r["longest_s"] == 10.0 and r["longest_line"] == 23
    json.dumps(r)


# ------------------------------------------------------------------ windows and absolute time
def test_from_to_windows_seconds_and_stamps(tmp_path):
    rows = [f"{s},{a:.2f},{b:.1f}" for s, a, b in zip(_stamps("iso_z"), SPEED, DIR)]
    p = _write(tmp_path, "w.csv", "TIMESTAMP,WS,WD", rows)
    ref = _plain(tmp_path)
    for lo, hi in (("5", "20"), ("2024-03-14T10:00:05Z", "2024-03-14 11:00:20+01:00"), ("14/03/2024 10:00:05", "20")):
        src = parse_wind_spec(f"log:{p}", t_from=lo, t_to=hi)
        assert src.epoch_s == EPOCH + 5.0 and src.t[0] == 0.0 and src.t[-1] == 15.0
        np.testing.assert_allclose(src.velocity(np.linspace(0, 15, 31)), ref.velocity(np.linspace(5, 20, 31)), atol=2e-6)
    assert parse_wind_spec(f"log:{p}?from=5&to=20").t.size == 31
    with pytest.raises(WindError, match="given both in the spec and as --from"):
        parse_wind_spec(f"log:{p}?from=5", t_from="6")
    q = tmp_path / "plain.csv"
    src = parse_wind_spec(f"log:{q}", t_from="5", t_to="20")
    assert src.epoch_s is None and src.t[0] == 0.0
    np.testing.assert_allclose(src.velocity(3.0), ref.velocity(8.0))
    with pytest.raises(WindError, match="time is in seconds; give --from in seconds"):
        parse_wind_spec(f"log:{q}", t_from="2024-03-14T10:00:05Z")
    with pytest.raises(WindError, match=r"--from 100 is after the log's end \(the log covers 2024-03-14T10:00:00.000Z"):
        parse_wind_spec(f"log:{p}", t_from="100")
    with pytest.raises(WindError, match="window a log"):
        parse_wind_spec("constant:8", t_from="5")


def test_run_bag_keeps_the_logs_absolute_time(tmp_path, capsys):
    from furl_twin.cli.main import main
    from furl_twin.wind.windlog import read_bag_wind

    p = _write(tmp_path, "w.csv", "TIMESTAMP,WS,WD", [f"{s},{a:.2f},{b:.1f}" for s, a, b in zip(_stamps("iso_z"), SPEED, DIR)])
    out = tmp_path / "run.mcap"
    assert main(["run", "--wind", f"log:{p}", "--from", "5", "--to", "25", "--duration", "10", "--rate", "10",
                 "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["wind_start"] == "2024-03-14T10:00:05.000Z" and s["wind_log"]["rows"] == 41
    back = read_bag_wind(out)
    assert back.epoch_s == pytest.approx(EPOCH + 5.0)
    ref = _plain(tmp_path)
    k = np.arange(101) / 10.0                               # a bag's wind stamped t is the wind held over the
    np.testing.assert_allclose(back.velocity(k), ref.velocity(5.0 + np.maximum(k - 0.1, 0.0)), atol=1e-6)  # step before t
    replay = parse_wind_spec(f"log:{out}", t_from="2024-03-14T10:00:07Z")       # a bag's window by stamp
    assert replay.epoch_s == pytest.approx(EPOCH + 7.0)


def test_one_row_log_runs_with_json(tmp_path, capsys):
    from furl_twin.cli.main import main

    p = _write(tmp_path, "one.csv", "TIMESTAMP,WS", ["2024-03-14T10:00:00Z,7.5"])
    assert main(["run", "--wind", f"log:{p}", "--duration", "1", "--rate", "10", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["wind_log"]["max_gap_s"] is None and s["final"]["wind_speed_mps"] == 7.5


def test_bag_vertical_wind(tmp_path):
    from furl_twin.io.bag import BagWriter, cdr

    stamps = 1_700_000_000_000_000_000 + np.arange(5, dtype=np.int64) * 100_000_000
    xyz = np.column_stack([np.full(5, 8.0), np.zeros(5), np.linspace(0.0, 0.4, 5)])
    with BagWriter(tmp_path / "w.mcap") as w:
        w.add_topic("/wind", "geometry_msgs/msg/Vector3Stamped")
        w.write_rows(["/wind"], stamps, [cdr.vector3_stamped_rows(stamps, xyz, "world")])
    src = parse_wind_spec(f"log:{tmp_path / 'w.mcap'}")
    np.testing.assert_allclose(src.velocity3([0.0, 0.2, 0.4]), xyz[[0, 2, 4]], atol=1e-6)
    assert src.epoch_s == pytest.approx(1.7e9)


# ------------------------------------------------------------------ the samples in bags/
def _field():
    a = np.loadtxt(BAGS / "field_wind.csv", delimiter=",", skiprows=4)
    return a[:, 0], wind_velocity(a[:, 1], a[:, 2])


def test_sample_toa5_is_the_field_wind():
    t, v = _field()
    src = parse_wind_spec(f"log:{BAGS / 'met_mast_toa5.dat'}?tz=+01:00")
    assert src.epoch_s == EPOCH and src.duration == 180.0
    assert src.report.columns == {"time": "TIMESTAMP", "u": "Ux", "v": "Uy", "w": "Uz"}
    assert src.report.missing_values == 3 and len(src.report.spans) == 2
    k = np.flatnonzero(t <= 180.0)
    k = np.setdiff1d(k, [400, 401, 1200])
    np.testing.assert_allclose(src.velocity(t[k]), v[k], atol=1e-3)
    np.testing.assert_allclose(src.velocity3(t[k])[:, 2], 0.3 * np.sin(2 * np.pi * t[k] / 7.0), atol=1e-3)


def test_sample_scada_with_a_gap():
    t, v = _field()
    with pytest.raises(WindError, match=r"scada_gap\.csv:304: gap of 90 s"):
        parse_wind_spec(f"log:{BAGS / 'scada_gap.csv'}?tz=Europe/Paris")
    src = parse_wind_spec(f"log:{BAGS / 'scada_gap.csv'}?tz=Europe/Paris&gaps=hold")
    r = src.report
    assert src.epoch_s == EPOCH and r.units == "km/h" and r.columns["speed"] == "WS_80m_Avg [km/h]"
    assert r.missing_values == 4 and [g.length_s for g in r.gaps] == [90.0]
    k = np.arange(0, t.size, 10)
    k = k[~((t[k] > 300) & (t[k] < 390)) & ~np.isin(t[k], [50.0, 51.0, 120.0, 500.0])]
    np.testing.assert_allclose(src.velocity(t[k]), v[k], atol=1e-9)
    window = parse_wind_spec(f"log:{BAGS / 'scada_gap.csv'}?tz=Europe/Paris", t_from="14/03/2024 11:06:30")
    assert window.report.gaps == [] and window.epoch_s == EPOCH + 390.0


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("text, query, expected", [
    ("time_s,WS,Ux,Uy\n0,1,1,0\n", "", "a.csv:1: both a speed column (WS) and components (Ux, Uy)"),
    ("time_s,WS_80m_Avg,WS_60m_Avg\n0,1,1\n", "", "a.csv:1: more than one speed column (WS_80m_Avg, WS_60m_Avg)"),
    ("time_s,WS\n0,1\n", "speed=WS_10", "a.csv:1: speed=WS_10: no such column (columns: time_s,WS)"),
    ("time_s,WS [furlongs/fortnight]\n0,1\n", "", "unknown speed unit 'furlongs/fortnight'"),
    ("time_s,WS\n0,1\n", "units=beaufort", "unknown speed unit 'beaufort'"),
    ("time_s,WS\n0,1\n", "tz=Mars/Olympus", "tz=Mars/Olympus: unknown time zone"),
    ("time_s,WS\n0,1\n", "colour=red", "unknown log option 'colour'"),
    ("time_s,WS\n0,1\n", "gaps=guess", "gaps must be one of interpolate, hold, stop"),
    ("time_s,WS\n0,1\n", "u=WS", "u= and v= go together"),
    ("TIMESTAMP,WS\n2024-03-14 10:00:00,1\n2024-03-14 10:00:01,1\n14/03/2024 10:00:02,1\n", "",
     "a.csv:4: TIMESTAMP (column 1): time stamp '14/03/2024 10:00:02' is not like the first one"),
    ("TIMESTAMP,WS\n2024-03-14 10:00:01,1\n2024-03-14 10:00:00,1\n", "",
     "a.csv:3: time must increase strictly, got 2024-03-14T10:00:00.000Z after 2024-03-14T10:00:01.000Z"),
    ("TIMESTAMP,WS\nyesterday,1\n", "", "a.csv:2: TIMESTAMP (column 1): time 'yesterday' is neither seconds nor a time stamp"),
    ("TIMESTAMP,WS\n2024-02-30 10:00:00,1\n", "", "a.csv:2: TIMESTAMP (column 1): time stamp '2024-02-30 10:00:00'"),
    ("time_s,WS\n0,1\n1,-3\n", "", "a.csv:3: WS (column 2) must be >= 0, got -3"),
    ("time_s,WS\n0,1\n1,fast\n", "", "a.csv:3: WS (column 2) must be a number, got 'fast'"),
    ("time_s,WS\n0,1\n1,NAN\n", "", "a.csv: no row with every wind value present"),
])
def test_bad_logs_are_one_line_errors(tmp_path, text, query, expected):
    p = tmp_path / "a.csv"
    p.write_text(text)
    if "no row" in expected:
        p.write_text("time_s,WS\n0,NAN\n1,NAN\n")
    with pytest.raises(WindError) as e:
        parse_wind_spec(f"log:{p}" + (f"?{query}" if query else ""))
    assert expected in str(e.value) and "\n" not in str(e.value)


def test_bad_row_is_reported_when_reached(tmp_path):
    """Chunks are checked as they are read: a bad row ends the read before the rest is looked at."""
    rows = [f"{k * 0.05:.2f},8.0,270" for k in range(5000)]
    rows[1234] = "61.70,8.0,27O"
    p = tmp_path / "big.csv"
    p.write_bytes(("time_s,speed_mps,direction_deg\n" + "\n".join(rows) + "\n").encode() + b"\xff\xfe broken tail\n")
    with pytest.raises(WindError, match=r"big\.csv:1236: direction_deg \(column 3\) must be a number, got '27O'"):
        read_field_log(p, LogOptions(), chunk_rows=1000)
    with pytest.raises(WindError, match=r"big\.csv: not a text file"):
        read_field_log(p, LogOptions(t_to="10"), chunk_rows=100_000)


# ------------------------------------------------------------------ streaming a day at 20 Hz
def _bench():
    spec = importlib.util.spec_from_file_location("bench_wind_log", ROOT / "bench" / "bench_wind_log.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_day_at_20_hz_streams_with_bounded_memory(tmp_path):
    """1 728 000 rows (68 MB of text), read in a fresh process (bench/bench_wind_log.py): the whole
    day's peak resident memory grows by a small multiple of its table (4 float64 columns, 53 MB),
    a 10-minute window's by a few chunks, whatever the file's length."""
    bench = _bench()
    rows = 1_728_000
    path = tmp_path / "day.csv"
    bench.write_day_log(path, rows)
    whole = bench.measure(f"log:{path}")
    assert whole["samples"] == rows - 24                                          # a NAN in every hour
    grew = whole["peak_rss_mb"] - whole["rss_before_mb"]
    assert grew < 3.5 * whole["table_mb"], f"{grew:.0f} MB for a {whole['table_mb']:.0f} MB table"
    part = bench.measure(f"log:{path}?from=2024-03-14T12:00:00Z&to=2024-03-14T12:10:00Z")
    assert part["samples"] == 12001 - 1                                         # 12:00:00.35 is NAN
    grew = part["peak_rss_mb"] - part["rss_before_mb"]
    assert grew < 40.0, f"{grew:.0f} MB for a 10-minute window"


def test_wind_node_replays_a_field_log_with_the_same_options(tmp_path):
    """The wind node builds its source with the same parser: spec options, and from/to parameters."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from furl_twin.ros.wind_node import WindNode

    spec = f"log:{BAGS / 'scada_gap.csv'}?tz=Europe/Paris&gaps=hold"
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = WindNode(context=ctx, linked=True, parameter_overrides=[
            Parameter("spec", value=spec), Parameter("from", value="14/03/2024 11:01:00"), Parameter("to", value="510")])
        try:
            src = parse_wind_spec(spec, t_from="14/03/2024 11:01:00", t_to="510")
            assert src.epoch_s == EPOCH + 60.0 and src.duration == 450.0
            for t in (0.0, 12.3, 250.0, 439.9):
                np.testing.assert_array_equal(node.velocity(t)[0], src.velocity(t))
            np.testing.assert_array_equal(node.sample(12.3, 1)[0], src.velocity3(12.3))
        finally:
            node.destroy_node()
        sonic = f"log:{BAGS / 'met_mast_toa5.dat'}?tz=+01:00"
        node = WindNode(context=ctx, linked=True, parameter_overrides=[Parameter("spec", value=sonic)])
        try:
            src = parse_wind_spec(sonic)
            np.testing.assert_array_equal(node.velocity3(1.7)[0], src.velocity3(1.7))
            assert abs(node.velocity3(1.7)[0, 2]) > 0.25                         # published as /wind's z
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_decimal_commas(tmp_path):
    p = tmp_path / "scada.csv"
    p.write_text("time;speed_mps;direction_deg\n2024-03-14 10:00:00;8,5;270,0\n2024-03-14 10:00:01;9,25;270\n")
    src = parse_wind_spec(f"log:{p}?decimal=,")
    assert src.velocity(1.0)[0] == pytest.approx(9.25) and src.report.decimal == ","
    with pytest.raises(WindError, match="speed_mps \\(column 2\\) must be a number, got '8,5'"):
        parse_wind_spec(f"log:{p}")
    with pytest.raises(WindError, match="decimal=, needs another column separator"):
        parse_wind_spec(f"log:{p}?decimal=,&sep=,")


@pytest.mark.parametrize("rows", [["0,8", "1,9", "1,11", "2,10"], ["0,8", "2,9", "1,11", "3,10"]])
def test_repeated_or_swapped_stamps(tmp_path, rows):
    """duplicates=error (default) names the line; drop keeps the first of a stamp and drops rows
    that go back; mean averages the rows of one stamp."""
    p = tmp_path / "d.csv"
    p.write_text("time_s,speed_mps\n" + "\n".join(rows) + "\n")
    with pytest.raises(WindError, match=r"d.csv:4: time must increase strictly, got 1 after .*duplicates=drop"):
        parse_wind_spec(f"log:{p}")
    drop = parse_wind_spec(f"log:{p}?duplicates=drop")
    assert drop.report.dropped == 1 and drop.t.size == 3 and "1 rows dropped" in drop.report.summary()
    if rows[2] == "1,11":
        if rows[1] == "1,9":
            assert drop.velocity(1.0)[0] == pytest.approx(9.0)
            mean = parse_wind_spec(f"log:{p}?duplicates=mean")
            assert mean.velocity(1.0)[0] == pytest.approx(10.0) and mean.report.dropped == 1
        else:
            with pytest.raises(WindError, match="d.csv:4: time must not go back"):
                parse_wind_spec(f"log:{p}?duplicates=mean")


def test_the_summary_states_the_columns_units_and_zone_it_assumed(tmp_path, capsys):
    from furl_twin.cli.main import main
    from paths import PAPER_CONFIG

    p = tmp_path / "z.csv"
    p.write_text("TIMESTAMP,WS_kmh,WD\n2024-03-14 10:00:00,36,270\n2024-03-14 10:00:10,36,270\n")
    assert main(["run", "--config", str(PAPER_CONFIG), "--wind", f"log:{p}?tz=Europe/Paris", "--duration", "5"]) == 0
    out = capsys.readouterr().out
    assert "read time=TIMESTAMP, speed=WS_kmh, dir=WD; speeds in km/h; stamps in Europe/Paris; decimal '.'" in out
    s = parse_wind_spec(f"log:{p}").report.as_dict()
    assert (s["tz"], s["units"], s["columns"]["speed"]) == ("UTC", "km/h", "WS_kmh")


def test_from_past_the_end_says_so(tmp_path):
    p = tmp_path / "s.csv"
    p.write_text("time_s,speed_mps\n0,8\n1,8\n2,8\n")
    with pytest.raises(WindError) as e:
        parse_wind_spec(f"log:{p}", t_from="5")
    assert "--from 5 is after the log's end (the log covers 0 .. 2)" in str(e.value) and "None" not in str(e.value)


@pytest.mark.parametrize("suffix, text", [
    ("csv", "time_s,speed_mps\n0,8\n5,9\n10,10\n"),
    ("wnd", "! t V dir Vz Hsh Vsh LVsh gust\n0 8 0 0 0 0 0 0\n5 9 0 0 0 0 0 0\n10 10 0 0 0 0 0 0\n"),
])
def test_past_the_logs_end_a_run_stops_or_holds(tmp_path, capsys, suffix, text):
    """A stated rule past the log's end: after_end=stop (default, one line) or hold (the last sample)."""
    from furl_twin.cli.main import main
    from paths import PAPER_CONFIG

    p = tmp_path / f"w.{suffix}"
    p.write_text(text)
    run = ["run", "--config", str(PAPER_CONFIG), "--duration", "30", "--json", "--wind"]
    assert main([*run, f"log:{p}"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["sim_time_s"] == pytest.approx(10.0)
    assert "the wind log ends at 10 s, before --duration 30 s: the run stops there" in err and len(err.splitlines()) == 1
    assert main([*run, f"log:{p}?after_end=hold"]) == 0
    out, err = capsys.readouterr()
    s = json.loads(out)
    assert s["sim_time_s"] == pytest.approx(30.0) and s["final"]["wind_speed_mps"] == pytest.approx(10.0) and not err
    with pytest.raises(WindError, match="after_end must be stop or hold"):
        parse_wind_spec(f"log:{p}?after_end=loop")
