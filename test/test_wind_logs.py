"""Wind log readers: CSV, OpenFAST uniform wind (pinned against OpenFAST's own output)."""
import numpy as np
import pytest
import weio

from furl_twin.errors import WindError
from furl_twin.wind.windlog import load_wind_log, read_csv_wind, read_openfast_wind
from paths import ROSBAG2, SWRT

CASES = [("SWRT_YFree_VS_EDC01", "EDC_01NR.wnd"), ("SWRT_YFree_VS_EDG01", "EOG_01_R.wnd")]


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_speed_and_direction(tmp_path):
    p = _write(tmp_path, "w.csv", "# anemometer\ntime_s,speed_mps,direction_deg\n"
                                  "0,10,270\n10,10,180\n20,4,90\n")
    src = read_csv_wind(p)
    np.testing.assert_allclose(src.velocity([0.0, 10.0, 20.0, 30.0]),
                               [[10, 0], [0, 10], [-4, 0], [-4, 0]], atol=1e-12)
    np.testing.assert_allclose(src.velocity(5.0), [5.0, 5.0], atol=1e-12)
    assert src.duration == 20.0 and "w.csv" in src.describe()


def test_csv_default_direction_any_order_extra_columns(tmp_path):
    p = _write(tmp_path, "w.csv", "\ufefftemp_c, speed_mps ,time_s\n12,3,0\n12,5,2\n")
    src = read_csv_wind(p)
    np.testing.assert_allclose(src.velocity([-1.0, 1.0, 9.0]), [[3, 0], [4, 0], [5, 0]])


def test_csv_direction_wraps_through_north_the_short_way(tmp_path):
    p = _write(tmp_path, "w.csv", "time_s,speed_mps,direction_deg\n0,10,359\n1,10,1\n")
    speed, direction = read_csv_wind(p).speed_direction(0.5)
    assert direction == pytest.approx(0.0, abs=1e-9) or direction == pytest.approx(360.0, abs=1e-9)
    assert speed == pytest.approx(10 * np.cos(np.deg2rad(1.0)))


@pytest.mark.parametrize("text, expected", [
    ("time_s,speed_mps\n0,5\n2,6\n1,7\n", "w.csv:4: time must increase strictly"),
    ("time_s,speed_mps\n0,5\n0,6\n", "w.csv:3: time must increase strictly"),
    ("time_s,speed_mps,direction_deg\n0,5,inf\n", "w.csv:2: direction_deg (column 3) must be finite"),
    ("time_s,speed_mps\n0,-5\n", "w.csv:2: speed_mps (column 2) must be >= 0"),
    ("time_s,speed_mps\n0,abc\n", "w.csv:2: speed_mps (column 2) must be a number, got 'abc'"),
    ("time_s,wind\n0,5\n", "w.csv:1: header lacks column 'speed_mps'"),
    ("speed_mps\n5\n", "w.csv:1: header lacks column 'time_s'"),
    ("time_s,speed_mps\n0,5,1\n", "w.csv:2: expected 2 columns, got 3"),
    ("time_s,speed_mps,time_s\n0,5,1\n", "appears twice"),
    ("time_s,speed_mps\n", "no data rows"),
    ("# only a comment\n", "empty"),
])
def test_csv_errors_name_file_line_and_column(tmp_path, text, expected):
    p = _write(tmp_path, "w.csv", text)
    with pytest.raises(WindError) as e:
        read_csv_wind(p)
    assert expected in str(e.value) and "\n" not in str(e.value)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(WindError, match="file not found"):
        load_wind_log(tmp_path / "nope.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(WindError, match="not a text file"):
        read_csv_wind(tmp_path / "bin.csv")
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(WindError, match="is a directory"):
        read_csv_wind(tmp_path / "d.csv")
    (tmp_path / "plain").mkdir()
    with pytest.raises(WindError, match="without metadata.yaml"):
        load_wind_log(tmp_path / "plain")


@pytest.mark.parametrize("case, wnd", CASES)
def test_wnd_reader_reproduces_openfast_wind1vel(case, wnd):
    """OpenFAST's inertial X = east, Y = north: its Wind1VelX/Y are our ENU (vx, vy)."""
    df = weio.read(f"{SWRT}/{case}/{case}.outb").toDataFrame()
    t = df["Time_[s]"].to_numpy()
    src = load_wind_log(f"{SWRT}/SWRT/Wind/{wnd}")
    v = src.velocity(t)
    np.testing.assert_allclose(v[:, 0], df["Wind1VelX_[m/s]"].to_numpy(), atol=1e-3)
    np.testing.assert_allclose(v[:, 1], df["Wind1VelY_[m/s]"].to_numpy(), atol=1e-3)
    v3 = src.velocity3(t)
    np.testing.assert_array_equal(v3[:, :2], v)
    np.testing.assert_allclose(v3[:, 2], df["Wind1VelZ_[m/s]"].to_numpy(), atol=1e-3)


def test_wnd_direction_sign_is_pinned():
    """EDC_01NR: the file's direction goes to −51.57°, and OpenFAST's wind turns towards +Y
    (north): DIR = 270 + δ = 218.4° (from the south-west)."""
    src = read_openfast_wind(f"{SWRT}/SWRT/Wind/EDC_01NR.wnd")
    speed, direction = src.speed_direction(np.array([0.0, 20.0]))
    np.testing.assert_allclose(speed, 11.883, atol=1e-9)
    np.testing.assert_allclose(direction, [270.0, 270.0 - 51.574], atol=1e-6)
    assert src.velocity(20.0)[1] > 9.0


def test_wnd_gust_column_and_upflow(tmp_path):
    p = _write(tmp_path, "u.hh", "! comment\n# other comment\n% third\n"
                                 "0 10 0 0 0 0.2 0 2\n"
                                 "10, 10, 90, 1, 0, 0.2, 0, 0, 30\n")
    src = load_wind_log(p)
    np.testing.assert_allclose(src.velocity(0.0), [12.0, 0.0], atol=1e-12)
    up = np.deg2rad(30.0)
    h = np.cos(up) * 10.0 - np.sin(up) * 1.0
    np.testing.assert_allclose(src.velocity(10.0), [0.0, -h], atol=1e-12)    # δ = 90: towards −Y
    w = np.sin(up) * 10.0 + np.cos(up) * 1.0
    np.testing.assert_allclose(src.velocity3(10.0), [0.0, -h, w], atol=1e-12)
    np.testing.assert_allclose(src.velocity3(0.0), [12.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("text, expected", [
    ("0 10 0 0 0 0 0\n", "u.wnd:1: expected 8 or 9 columns"),
    ("! c\n0 10 0 0 0 0 0 x\n", "u.wnd:2: gust speed (column 8) must be a number, got 'x'"),
    ("0 -1 0 0 0 0 0 0\n", "u.wnd:1: wind speed (column 2) must be >= 0"),
    ("0 1 0 0 0 0 0 0\n0 1 0 0 0 0 0 0\n", "u.wnd:2: time must increase strictly"),
    ("! nothing\n", "no data rows"),
])
def test_wnd_errors(tmp_path, text, expected):
    p = _write(tmp_path, "u.wnd", text)
    with pytest.raises(WindError) as e:
        read_openfast_wind(p)
    assert expected in str(e.value)


def _run_bag(path, start_time_ns=0):
    from furl_twin.io.bag import write_run_bag

    t = np.arange(0.0, 10.0, 0.5)
    n = t.size
    wind = np.column_stack([np.linspace(5.0, 10.0, n), np.linspace(0.0, -1.0, n)])
    z = np.zeros(n)
    write_run_bag(path, t, wind, z, z, z, z, z, z, np.zeros((n, 3)), start_time_ns=start_time_ns)
    return t, wind


@pytest.mark.parametrize("name", ["run.mcap", "rundir"])
def test_bag_wind_topic_via_spec(tmp_path, monkeypatch, name):
    from furl_twin.wind.spec import parse_wind_spec

    t, wind = _run_bag(tmp_path / name, start_time_ns=1_700_000_000_000_000_000)
    monkeypatch.chdir(tmp_path)
    for spec in (f"log:{name}", f"log:{name}#/wind", f"log:{tmp_path / name}"):
        src = parse_wind_spec(spec)
        np.testing.assert_allclose(src.velocity(t), wind, atol=1e-6)   # time relative to the first message
        np.testing.assert_allclose(src.velocity(100.0), wind[-1])
        assert "#/wind" in src.describe()


def test_bag_errors_are_wind_errors(tmp_path):
    from furl_twin.wind.spec import parse_wind_spec

    _run_bag(tmp_path / "run.mcap")
    with pytest.raises(WindError, match="has no topic /gusts"):
        parse_wind_spec(f"log:{tmp_path / 'run.mcap'}#/gusts")
    with pytest.raises(WindError, match="WrenchStamped, expected"):
        parse_wind_spec(f"log:{tmp_path / 'run.mcap'}#/rotor/thrust")
    with pytest.raises(WindError, match="file not found"):
        parse_wind_spec(f"log:{tmp_path / 'missing.mcap'}")
    # a real rosbag2 bag without a wind topic: the message lists what it has
    with pytest.raises(WindError, match=r"has no topic /wind \(topics: .*/topic"):
        parse_wind_spec(f"log:{ROSBAG2}/talker")
    with pytest.raises(WindError, match="has no topic /wind"):
        parse_wind_spec(f"log:{ROSBAG2}/topics_and_services/topics_and_services.db3")


def test_bag_twist_stamped_out_of_order_and_repeated_stamps(tmp_path):
    """A live recording's header stamps need not be ordered: sorted, last of equal stamps kept."""
    from furl_twin.io.bag import BagWriter
    from furl_twin.io.bag.cdr import header_of

    path = tmp_path / "live.mcap"
    samples = [(2.0, 7.0), (1.0, 6.0), (3.0, 9.0), (3.0, 8.0)]      # (stamp s, vx)
    with BagWriter(path) as w:
        for k, (stamp, vx) in enumerate(samples):
            ns = int(stamp * 1e9)
            msg = {"header": header_of(ns, "world"),
                   "twist": {"linear": {"x": vx, "y": 1.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}}
            w.write("/anemometer", "geometry_msgs/msg/TwistStamped", msg, 10 * k)
    src = load_wind_log(path, "/anemometer")
    np.testing.assert_allclose(src.t, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(src.velocity([0.0, 1.0, 2.0]), [[6.0, 1.0], [7.0, 1.0], [8.0, 1.0]])
