"""Wind logs as a hostile user would write them (issue 10): random and mutated bytes through every
wind-log reader (Campbell TOA5, delimited CSV/SCADA text, OpenFAST `.wnd`), a bad row late in a
large log, and `log:BAG` of a bag that was cut short."""
from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furl_twin.cli.main import main
from furl_twin.errors import FurlTwinError
from furl_twin.wind.spec import parse_wind_spec
from paths import REPO, SWRT

BAGS = REPO / "bags"
_SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _head(path, lines: int) -> bytes:
    return b"".join(path.read_bytes().splitlines(keepends=True)[:lines])


# (file name, the spec's options, a valid file's first lines) for each reader
VALID = {
    "toa5": ("mast.dat", "?tz=+01:00", _head(BAGS / "met_mast_toa5.dat", 40)),
    "scada": ("scada.csv", "?tz=Europe/Paris&gaps=hold", _head(BAGS / "scada_gap.csv", 40)),
    "csv": ("field.csv", "", _head(BAGS / "field_wind.csv", 40)),
    "wnd": ("steady.wnd", "", (SWRT / "SWRT" / "Wind" / "EOG_01_R.wnd").read_bytes()),
}
# bytes a mutation writes: the logs' own syntax, digits, sentinels' letters, NUL and non-UTF-8
SYNTAX = list(b",;\t \"'\n\r-+.:/eENAT9075!#%") + [0, 0xE9, 0xFF]


def _only_wind_errors(tmp_path, name: str, options: str, data: bytes) -> None:
    p = tmp_path / name
    p.write_bytes(data)
    try:
        src = parse_wind_spec(f"log:{p}{options}")
    except FurlTwinError as e:
        assert "\n" not in str(e) and str(e).strip(), repr(str(e))
    else:
        src.velocity3(0.0)  # a log that is accepted can be sampled


@_SETTINGS
@given(kind=st.sampled_from(sorted(VALID)), data=st.binary(max_size=2048))
def test_random_bytes_raise_only_wind_errors(tmp_path, kind, data):
    name, options, _ = VALID[kind]
    _only_wind_errors(tmp_path, name, options, data)


@_SETTINGS
@given(data=st.binary(max_size=1024))
def test_a_toa5_header_then_random_bytes_raise_only_wind_errors(tmp_path, data):
    """The first line picks the TOA5 reader (whatever the suffix); what follows is random."""
    head = b"".join(VALID["toa5"][2].splitlines(keepends=True)[:4])
    _only_wind_errors(tmp_path, "mast.txt", "?tz=+01:00", head + data)


@_SETTINGS
@pytest.mark.filterwarnings("error::UserWarning")  # e.g. numpy's deprecated zone parsing: none reaches a user
@given(kind=st.sampled_from(sorted(VALID)),
       edits=st.lists(st.tuples(st.integers(min_value=0), st.sampled_from(SYNTAX)), min_size=1, max_size=12),
       cut=st.one_of(st.none(), st.floats(min_value=0.0, max_value=1.0)))
def test_mutated_logs_raise_only_wind_errors(tmp_path, kind, edits, cut):
    name, options, valid = VALID[kind]
    data = bytearray(valid)
    for pos, byte in edits:
        data[pos % len(data)] = byte
    if cut is not None:
        data = data[:int(cut * len(data))]
    _only_wind_errors(tmp_path, name, options, bytes(data))


KEYS = ["time", "speed", "dir", "w", "u", "v", "tz", "gaps", "max_gap", "units", "speed_units", "missing", "from",
        "to", "sep", "decimal", "dayfirst", "format", "convention", "bogus", ""]


@_SETTINGS
@given(kind=st.sampled_from(sorted(VALID)),
       options=st.lists(st.tuples(st.sampled_from(KEYS), st.text(max_size=12)), min_size=1, max_size=4))
def test_random_options_raise_only_wind_errors(tmp_path, kind, options):
    """The `?key=value&...` of a valid log: known and unknown keys with any text as the value."""
    name, _, valid = VALID[kind]
    query = "&".join(f"{k}={v}" for k, v in options)
    _only_wind_errors(tmp_path, name, "?" + query, valid)


@pytest.mark.parametrize("spec, window", [
    (f"log:{BAGS / 'field_wind.csv'}?time=0\n0", None),  # found by the test above: the value was echoed
    (f"log:{BAGS}/field\nwind.csv", None),
    (f"log:{BAGS / 'field_wind.csv'}", "0\r5"),
])
def test_control_characters_in_a_log_spec_are_refused_on_one_line(spec, window):
    with pytest.raises(FurlTwinError) as e:
        parse_wind_spec(spec, t_from=window)
    assert "control character" in str(e.value) and "\n" not in str(e.value) and "\r" not in str(e.value)


def test_a_log_spec_with_surrounding_white_space_is_still_read():
    assert parse_wind_spec(f" log:{BAGS / 'field_wind.csv'} \n").duration == pytest.approx(600.0, abs=0.2)


def test_a_bad_cell_late_in_a_large_log_is_reported_with_its_line(tmp_path):
    """Streaming: a non-number in the last row of a 200 000-row CSV is refused naming that line
    (bench/bench_wind_log.py --bad-last measures the 10-million-row case)."""
    import numpy as np

    n = 200_000
    p = tmp_path / "big.csv"
    t = np.arange(n) * 0.05
    with open(p, "w") as f:
        f.write("time_s,speed_mps,direction_deg\n")
        np.savetxt(f, np.column_stack([t, 8 + np.sin(t), np.full(n, 270.0)])[:-1], fmt="%.2f", delimiter=",")
        f.write(f"{t[-1]:.2f},8.0x,270\n")
    with pytest.raises(FurlTwinError) as e:
        parse_wind_spec(f"log:{p}")
    assert f"big.csv:{n + 1}" in str(e.value) and "speed_mps" in str(e.value) and "\n" not in str(e.value)


@pytest.fixture(scope="module")
def cut_wind_bag(tmp_path_factory):
    d = tmp_path_factory.mktemp("cutwind")
    data = (BAGS / "paper_field.mcap").read_bytes()  # 600 s in several chunks
    cut = d / "cut.mcap"
    cut.write_bytes(data[:int(0.3 * len(data))])
    return cut


def test_log_bag_names_a_salvaged_bag(cut_wind_bag, capsys):
    assert main(["run", "--wind", f"log:{cut_wind_bag}", "--duration", "5", "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    (r,) = s["recovered"]
    assert r["file"] == str(cut_wind_bag) and 0 < r["messages"] < 3 * 12001 and r["bytes_read"] <= r["file_bytes"]
    assert 60.0 < r["until_s"] < 600.0 and s["wind_log"]["recovered"] == s["recovered"]
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and "was cut short" in err[0] and f"up to {r['until_s']:.1f} s" in err[0], cap.err
    # what the wind node logs at start (`WindSource.describe`) says so too
    assert "cut short and salvaged" in parse_wind_spec(f"log:{cut_wind_bag}").describe()


def test_log_bag_of_a_whole_bag_says_nothing_was_salvaged(capsys):
    assert main(["run", "--wind", f"log:{BAGS / 'field_wind.mcap'}", "--duration", "5", "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    assert s["recovered"] == [] and s["wind_log"]["messages"] == 6001 and cap.err == ""


# ---------------------------------------------------------------- round two (issue 24)
def _log_peak(path, spec_options: str = "") -> tuple[int, BaseException | None]:
    """tracemalloc's peak while reading a log (numpy's buffers are traced), and its error if any."""
    import tracemalloc

    tracemalloc.start()
    err = None
    try:
        parse_wind_spec(f"log:{path}{spec_options}")
    except FurlTwinError as e:
        err = e
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak, err


SHAPES = {  # name -> (header, a row's text from its index), every row within the line cap
    "short rows": ("t,ws", lambda i: f"{i},1"),
    "u v w": ("time_s,u,v,w", lambda i: f"{i},1,1,1"),
    "every line 60 000 characters": ("time_s,speed_mps,pad", lambda i: f"{i},8,{'x' * 60_000}"),
    "one wide line in a thousand": ("time_s,speed_mps,pad", lambda i: f"{i},8,{'x' * (60_000 if i % 1000 == 0 else 1)}"),
}


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_reading_a_log_of_any_shape_stays_within_its_memory_bound(tmp_path, shape):
    """numpy pads a chunk's lines to the widest: one wide line in a 16k-row chunk used to ask for
    rows x width x 4 bytes (74.5 GiB for a 4 MB CSV); now chunks are cut to CHUNK_CHARS."""
    from furl_twin.wind.fieldlog import memory_bound

    header, row = SHAPES[shape]
    n = 300 if "every" in shape else 40_000
    p = tmp_path / "log.csv"
    p.write_text(header + "\n" + "".join(row(i) + "\n" for i in range(n)))
    peak, err = _log_peak(p)
    assert err is None
    assert peak <= memory_bound(p.stat().st_size), (peak, p.stat().st_size)


@pytest.mark.parametrize("where", ["a cell", "the header", "a file of one line"])
def test_a_line_longer_than_the_cap_is_one_line_and_read_no_further(tmp_path, where):
    from furl_twin.wind.fieldlog import MAX_LINE_CHARS

    huge = "1" * (4 * MAX_LINE_CHARS)
    text = {"a cell": "time_s,speed_mps\n0,8\n1," + huge + "\n2,8\n",
            "the header": "time_s,speed_mps," + huge + "\n0,8\n",
            "a file of one line": "x" * 5_000_000}[where]
    p = tmp_path / "wide.csv"
    p.write_text(text)
    peak, err = _log_peak(p)
    line = 1 if where != "a cell" else 3
    assert isinstance(err, FurlTwinError) and f"wide.csv:{line}: line longer than {MAX_LINE_CHARS}" in str(err)
    assert "\n" not in str(err) and len(str(err)) < 300
    assert peak < 32 * 2**20  # the line is refused before it is read whole


def test_a_cell_longer_than_the_cap_is_refused_naming_its_column(tmp_path):
    from furl_twin.wind.fieldlog import MAX_CELL_CHARS

    p = tmp_path / "cell.csv"
    p.write_text("time_s,speed_mps\n0,8\n1,8" + "0" * MAX_CELL_CHARS + "\n")
    with pytest.raises(FurlTwinError, match=rf"cell.csv:3: speed_mps \(column 2\): a cell longer than {MAX_CELL_CHARS}"):
        parse_wind_spec(f"log:{p}")


STAMPED = "time,speed_mps\n2024-01-01T00:00:00,8\n2024-01-01T00:00:01,8\n"


@pytest.mark.parametrize("text, options, expected", [
    (STAMPED + "NaT,8\n", "", "bad.csv:4: time (column 1): time stamp 'NaT' is not like the first one"),
    (STAMPED + "now,8\n", "", "time stamp 'now' is not like the first one"),
    (STAMPED + "today,8\n", "", "time stamp 'today' is not like the first one"),
    (STAMPED + "2025,8\n", "", "time stamp '2025' is not like the first one"),
    (STAMPED + "2024-04,8\n", "", "time stamp '2024-04' is not like the first one"),
    (STAMPED + "0000-01-01T00:00:00,8\n", "", "bad.csv:4"),
    ("time,speed_mps\n1e19,8\n1e20,8\n", "?time_format=unix", "bad.csv:2: time (column 1): unix time 1e+19 s is outside"),
    ("time,speed_mps\n1e300,8\n1e301,8\n", "?time_format=unix", "unix time 1e+300 s is outside the years 1..9999"),
    ("time,speed_mps\n-1e15,8\n-1e14,8\n", "?time_format=unix", "unix time -1e+15 s is outside"),
    (STAMPED, "?tz=" + "A" * 300, "tz=: 300 characters, longer than any time zone name"),
    (STAMPED, "?to=1e308", "--to 1e308: seconds must be within"),
    ("time_s,speed_mps\n0,8\n1,8\n", "?to=1e308", "--to 1e308: seconds must be within"),
])
def test_stamps_and_windows_that_were_tracebacks_or_wrong_successes(tmp_path, text, options, expected):
    """A NaT, `now`, `today`, `2025` or `2024-04` stamp (numpy's datetime64 reads them all; `now`
    as the wall clock), unix times beyond int64 microseconds, a 300-character tz= (ZoneInfo's
    OSError) and --to 1e308: one WindError line each."""
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(FurlTwinError) as e:
        parse_wind_spec(f"log:{p}{options}")
    assert expected in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("header, row, expected", [
    ("time_s,speed_mps", "1e6", "speed_mps (column 2): 1e+06 m/s is beyond the ±100 m/s"),
    ("time_s,speed_kmh", "400", "speed_kmh (column 2): 111.111 m/s is beyond"),
    ("time_s,u,v", "1e300,0", "u (column 2): 1e+300 m/s is beyond"),
    ("time_s,u,v,w", "1,1,-150", "w (column 4): -150 m/s is beyond"),
    ("time_s,speed_mps,direction_deg", "8,1e300", "direction_deg (column 3): direction 1e+300° is outside -360..720°"),
])
def test_every_wind_column_of_a_field_log_is_bounded(tmp_path, header, row, expected):
    p = tmp_path / "b.csv"
    p.write_text(f"{header}\n0,{row}\n1,{row}\n")
    with pytest.raises(FurlTwinError, match="b.csv:2: " + expected.replace("(", r"\(").replace(")", r"\)")
                       .replace("+", r"\+")):
        parse_wind_spec(f"log:{p}")


def test_errors_of_a_hidden_read_never_quote_the_file(tmp_path):
    """A live change's reader (`contents_hidden`) names the line, not its text."""
    from furl_twin.wind.fieldlog import contents_hidden

    p = tmp_path / "secret.csv"
    p.write_text("s3cret:x:0:0:s3cret:/home/s3cret:/bin/bash\ndaemon:x:1:1\n")
    with pytest.raises(FurlTwinError) as shown:
        parse_wind_spec(f"log:{p}")
    assert "s3cret:x" in str(shown.value)
    with contents_hidden(), pytest.raises(FurlTwinError) as hidden:
        parse_wind_spec(f"log:{p}")
    assert "secret.csv:1" in str(hidden.value) and "s3cret" not in str(hidden.value)
    p.write_text("time,speed_mps\nhunter2-password,8\n")
    with contents_hidden(), pytest.raises(FurlTwinError) as hidden:
        parse_wind_spec(f"log:{p}")
    assert "secret.csv:2" in str(hidden.value) and "hunter2" not in str(hidden.value)
    w = tmp_path / "secret.wnd"
    w.write_text("0 8 0 0 0 0 0 hunter2\n")
    with contents_hidden(), pytest.raises(FurlTwinError) as hidden:
        parse_wind_spec(f"log:{w}")
    assert "secret.wnd:1: gust speed (column 8) must be a number" in str(hidden.value)
    assert "hunter2" not in str(hidden.value)


@pytest.mark.parametrize("row, expected", [
    ("1 10 0 0 0 0.2 0 -100", "wind speed + gust speed (columns 2 + 8) is -90 m/s, outside 0..100 m/s"),
    ("1 10 0 0 0 0.2 0 95", "wind speed + gust speed (columns 2 + 8) is 105 m/s"),
    ("1 1e6 0 0 0 0.2 0 0", "wind speed (column 2) 1e+06 is outside 0..100"),
    ("1 10 1e300 0 0 0.2 0 0", "wind direction (column 3) 1e+300 is outside -720..720"),
    ("1 10 0 500 0 0.2 0 0", "vertical speed (column 4) 500 is outside -100..100"),
    ("1 10 0 0 1e9 0.2 0 0", "horizontal shear (column 5) 1e+09 is outside -5..5"),
    ("1 10 0 0 0 99 0 0", "vertical shear (column 6) 99 is outside -2..2"),
    ("1 10 0 0 0 0.2 -50 0", "linear vertical shear (column 7) -50 is outside -5..5"),
    ("1 10 0 0 0 0.2 0 0 135", "upflow angle (column 9) 135 is outside -90..90"),
])
def test_every_column_of_an_openfast_wind_file_is_bounded(tmp_path, row, expected):
    """A `.wnd` gust of -100 m/s was accepted and the run 'succeeded' at 177° of yaw error."""
    p = tmp_path / "g.wnd"
    p.write_text(f"! time V dir Vz Hsh Vsh LVsh gust\n0 10 0 0 0 0.2 0 0{' 0' if row.count(' ') == 8 else ''}\n{row}\n")
    with pytest.raises(FurlTwinError) as e:
        parse_wind_spec(f"log:{p}")
    assert f"g.wnd:3: {expected}" in str(e.value)


def test_a_bag_wind_beyond_the_bound_is_refused(tmp_path):
    import numpy as np

    from furl_twin.io.bag import BagWriter, cdr

    stamps = np.arange(5, dtype=np.int64) * 50_000_000
    w3 = np.column_stack([np.full(5, 8.0), np.zeros(5), np.zeros(5)])
    w3[3, 0] = 1e6
    bag = tmp_path / "w.mcap"
    with BagWriter(bag) as w:
        w.add_topic("/wind", "geometry_msgs/msg/Vector3Stamped")
        w.write_rows(["/wind"], stamps, [cdr.vector3_stamped_rows(stamps, w3, "world")])
    with pytest.raises(FurlTwinError, match=r"/wind message 4: x \(column 1\) 1e\+06 is outside -100..100"):
        parse_wind_spec(f"log:{bag}")
