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
from furl_twin.io.wind_spec import parse_wind_spec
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
