"""The sim node's logic as plain classes, tested without rclpy or DDS (injected clocks).

FixedRate (schedule, lateness, overruns, slips, stamps), WindHold (plausibility, age, lockstep
samples), Envelope (the physical check the node rolls back on and the offline runner counts),
Diagnostics (periods, levels, refused changes), WindSwap (a live wind source built off the
callback within a memory and time budget)."""
from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from furl_twin.errors import ParameterError, WindError
from furl_twin.wind.spec import estimate_values, parse_wind_spec
from furl_twin.ros.diagnostics import ERROR, OK, WARN, Diagnostics
from furl_twin.ros.wind_swap import WindSwap
from furl_twin.sim import runner
from furl_twin.sim.envelope import MAX_FURL_RATE, MAX_YAW_RATE, PENETRATION_DEG, Envelope
from furl_twin.sim.schedule import FixedRate
from furl_twin.sim.twin import OUT_NAMES, Twin
from furl_twin.sim.windhold import WindHold

ROOT = Path(__file__).resolve().parents[1]
COL = {n: i for i, n in enumerate(OUT_NAMES)}


class FakeClock:
    """A monotonic clock the test moves by hand."""

    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


def test_no_rclpy_in_the_node_parts():
    code = ("import sys, furl_twin.sim.schedule, furl_twin.sim.windhold, furl_twin.sim.envelope, "
            "furl_twin.ros.diagnostics, furl_twin.ros.wind_swap; assert 'rclpy' not in sys.modules")
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


# ---------------------------------------------------------------- FixedRate
def test_schedule_is_absolute_and_counts_overruns_and_slips():
    clock = FakeClock()
    ns = [5_000_000_000]
    s = FixedRate(100.0, max_lag_s=0.5, clock=clock, stamp_clock=lambda: ns[0])
    assert s.due(0) == 100.0 and s.due(7) == pytest.approx(100.07)
    assert s.stamp_ns(3) == 5_030_000_000
    # tick 0 on time, 2 ms of work
    start = s.begin(0)
    clock.t += 0.002
    assert not s.end(0, start)
    # tick 1 starts 3 ms late and works 25 ms: it ends after tick 2 is due, an overrun
    clock.t = s.due(1) + 0.003
    start = s.begin(1)
    clock.t += 0.025
    assert s.end(1, start) and s.overruns == 1
    assert s.lateness.values()[-1] == pytest.approx(0.003)
    # the late ticks run at once (catch-up): tick 2 is late by the overrun, no re-anchoring yet
    start = s.begin(2)
    assert s.lateness.values()[-1] == pytest.approx(clock.t - s.due(2)) and s.slips == 0
    # more than max_lag behind: the schedule starts again from now (a slip), stamps from the new anchor
    clock.t = s.due(3) + 0.8
    ns[0] = 9_000_000_000
    start = s.begin(3)
    assert s.slips == 1 and s.due(3) == clock.t and s.lateness.values()[-1] == 0.0
    assert s.stamp_ns(4) == 9_010_000_000
    assert s.percentiles()["lateness_max_ms"] == pytest.approx(max(s.lateness.values()) * 1e3)


def test_schedule_overruns_after_the_first_second_are_counted_apart():
    clock = FakeClock()
    s = FixedRate(10.0, clock=clock, stamp_clock=lambda: 0)
    for k in (0, 15):
        clock.t = s.due(k)
        start = s.begin(k)
        clock.t += 0.25
        assert s.end(k, start)
    assert s.overruns == 2 and s.overruns_after_1s == 1


def test_schedule_wait_sleeps_until_due_and_stops():
    s = FixedRate(50.0)
    stop = threading.Event()
    s.anchor(0)
    t0 = time.monotonic()
    assert s.wait(2, stop, busy_s=0.001)
    assert time.monotonic() >= s.due(2)
    stop.set()
    assert not s.wait(100, stop)
    assert time.monotonic() - t0 < 1.0  # a set stop does not sleep out the 2 s


# ---------------------------------------------------------------- WindHold
def test_wind_hold_refuses_implausible_samples_and_ages():
    h = WindHold(2, max_age_s=1.0)
    assert h.status(0, 0.0)[:2] == (WARN, "calm")
    assert h.offer(0, 8.0, 1.0, 0.5, now=10.0)
    for bad in ((math.nan, 0, 0), (0, math.inf, 0), (150.0, 0, 0)):
        assert not h.offer(0, *bad, now=10.1)
    w = h.winds[0]
    assert (w.received, w.rejected) == (1, 3)
    assert np.array_equal(h.held()[0], [8.0, 1.0, 0.5]) and np.array_equal(h.held()[1], [0, 0, 0])
    assert h.status(0, 10.5)[:2] == (OK, "/wind")
    level, source, text, age = h.status(0, 12.0)
    assert (level, source, age) == (WARN, "/wind stale", 2.0) and "holding 8.06 m/s" in text


def test_wind_hold_lockstep_takes_the_sample_of_the_stamp():
    h = WindHold(2, max_age_s=1.0, keep=4)
    for k in range(6):
        for i in range(2):
            h.offer(i, float(k), float(i), 0.0, now=k * 0.01, stamp_ns=k * 10)
    assert not h.has(10)  # only the last 4 are kept
    assert h.has(30) and not h.has(60)
    h.take(30)
    assert np.array_equal(h.held(), [[3.0, 0.0, 0.0], [3.0, 1.0, 0.0]])
    h.offer(0, 9.0, 0.0, 0.0, now=1.0, stamp_ns=60)
    assert not h.has(60)  # turbine 1 has not got it yet


# ---------------------------------------------------------------- Envelope
def _row(yaw=0.0, furl=0.0, yaw_rate=0.0, furl_rate=0.0):
    r = np.zeros(len(OUT_NAMES))
    r[COL["yaw"]], r[COL["furl"]], r[COL["yaw_rate"]], r[COL["furl_rate"]] = yaw, furl, yaw_rate, furl_rate
    return r


def test_envelope_bounds(paper_spec):
    v = paper_spec.values
    env = Envelope([v])
    lo, hi = math.radians(v["furl_lower_deg"] - PENETRATION_DEG), math.radians(v["furl_upper_deg"] + PENETRATION_DEG)
    good = [_row(), _row(furl=hi - 1e-6), _row(furl=lo + 1e-6), _row(yaw=50.0, yaw_rate=-MAX_YAW_RATE)]
    bad = [_row(furl=hi + 1e-3), _row(furl=lo - 1e-3), _row(yaw_rate=MAX_YAW_RATE * 1.01),
           _row(furl_rate=-MAX_FURL_RATE * 1.01), _row(yaw=math.radians(9.5e34)), _row(furl=math.nan)]
    data = np.array(good + bad)[:, None, :]
    assert env.inside(data)[:, 0].tolist() == [True] * 4 + [False] * 6
    assert env.count_outside(data) == 6 and env.violations == 6
    assert "yaw rate" in env.describe(bad[2]) and "not finite" in env.describe(bad[5])
    assert "beyond the stops" in env.describe(bad[0])
    env.refresh([{**v, "furl_upper_deg": v["furl_upper_deg"] + 20.0}])  # a live change of the stop
    assert env.inside(bad[0][None])[0]


def test_offline_run_reports_the_envelope_count(paper_spec):
    r = runner.run(Twin(paper_spec), parse_wind_spec("sine:10,3,50"), 5.0, 50.0)
    assert r.summary()["envelope_violations"] == 0 == r.envelope_violations
    assert Envelope([paper_spec.values]).count_outside(r.out.data) == 0


# ---------------------------------------------------------------- Diagnostics
def test_diagnostics_periods_levels_and_events():
    clock = FakeClock(50.0)
    d = Diagnostics(3, 100.0, 0.1, realtime=True, clock=clock)
    assert d.ticks_per_period == 10
    assert list(d.due(0, np.zeros(1))) == [0]  # spread: turbine i at tick i of the period
    assert list(d.due(2, np.zeros(1))) == [2] and list(d.due(5, np.zeros(1))) == []
    for _ in range(10):
        d.tick()
    d.overrun()
    d.rollback(nonfinite=False)
    clock.t += 0.1
    d.due(10, np.array([0.001, 0.002]))
    assert d.last["achieved_rate_hz"] == pytest.approx(100.0) and d.last["overruns"] == 1
    row = _row(yaw=0.1, furl=0.2)
    wind = (OK, "/wind", "/wind fresh", 0.01)
    level, text, kv = d.status(wind, row=row, wind_used=np.array([10.0, 0.0, 0.0]), t_sim=0.1, paused=False,
                               fast=False, extra={"mode": "realtime"})
    assert level == ERROR and "rolled back" in text and "overrun" in text
    assert kv["envelope_rollbacks"] == "1" and kv["integrator_faults"] == "0" and kv["mode"] == "realtime"
    assert kv["wind_direction_deg"] == "270.00" and kv["furl_deg"] == f"{math.degrees(0.2):.3f}"
    d.event("refused live change: wind_spec 'x'")
    for k in (20, 30):
        d.due(k, np.zeros(1))
    level, text, kv = d.status(wind, row=row, wind_used=np.zeros(3), t_sim=0.3, paused=True, fast=False, extra={})
    assert level == WARN and text.startswith("paused") and "refused live change" in text
    assert kv["refused_changes"] == "1"
    for k in range(40, 100, 10):
        d.due(k, np.zeros(1))
    assert d.status(wind, row=row, wind_used=np.zeros(3), t_sim=1.0, paused=False, fast=False, extra={})[0] == OK


# ---------------------------------------------------------------- WindSwap
class Answers:
    def __init__(self):
        self.got = []
        self.done = threading.Event()

    def __call__(self, spec, sources, reason):
        self.got.append((spec, sources, reason))
        self.done.set()


def test_wind_swap_builds_off_the_caller():
    a = Answers()
    gate = threading.Event()

    def build(spec):
        gate.wait(5.0)
        return [parse_wind_spec(spec)]

    swap = WindSwap(build, lambda s: 0.0, a)
    t0 = time.monotonic()
    swap.request("constant:7")
    assert time.monotonic() - t0 < 0.1 and swap.busy  # answered at once; the build waits in its thread
    with pytest.raises(ParameterError, match="still being built"):
        swap.request("constant:8")
    gate.set()
    assert swap.wait(5.0) and a.done.is_set()
    (spec, sources, reason), = a.got
    assert spec == "constant:7" and reason is None and sources[0].velocity(0.0)[0] == pytest.approx(7.0)
    assert not swap.busy and swap.built == 1


@pytest.mark.parametrize("spec, words", [
    ("turbulent:10,0.15,dt=1e-9", ["MiB", "more than the 256 MiB"]),
    ("turbulent:10,0.15,window=1e9", ["MiB"]),
])
def test_wind_swap_refuses_over_the_memory_budget_before_building(spec, words):
    built = []
    swap = WindSwap(lambda s: built.append(s), estimate_values, Answers())
    with pytest.raises(ParameterError) as e:
        swap.request(spec)
    assert all(w in str(e.value) for w in words) and not built and not swap.busy


def test_wind_swap_reports_a_failed_or_late_build():
    a = Answers()
    swap = WindSwap(parse_wind_spec, lambda s: 0.0, a)
    swap.request("bogus:1")
    assert swap.wait(5.0)
    assert a.got[-1][1] is None and "unknown kind" in a.got[-1][2]

    def crash(spec):
        raise IndexError("a library's bug")

    b = Answers()
    WindSwap(crash, lambda s: 0.0, b).request("constant:1")
    assert b.done.wait(5.0) and "IndexError" in b.got[-1][2]
    release = threading.Event()
    c = Answers()
    slow = WindSwap(lambda s: release.wait(10.0), lambda s: 0.0, c, time_s=0.2)
    t0 = time.monotonic()
    slow.request("constant:1")
    assert c.done.wait(5.0)
    assert 0.15 < time.monotonic() - t0 < 2.0 and "longer than the 0.2 s" in c.got[-1][2]
    assert slow.busy and slow.failed == 1  # the late build still runs: no second one meanwhile
    with pytest.raises(ParameterError):
        slow.request("constant:2")
    release.set()
    deadline = time.monotonic() + 5.0
    while slow.busy and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not slow.busy and len(c.got) == 1  # the late result was dropped


def test_a_live_log_is_read_hidden_and_stops_at_its_time_budget(tmp_path):
    """A live `wind_spec=log:FILE` never quotes FILE into the reason (the setter may not read it),
    and a read past the time budget stops itself instead of running on in its abandoned thread."""
    secret = tmp_path / "passwd.csv"
    secret.write_text("s3cret:x:0:0:s3cret:/home/s3cret:/bin/bash\n")
    a = Answers()
    WindSwap(parse_wind_spec, estimate_values, a).request(f"log:{secret}")
    assert a.done.wait(10.0)
    assert "passwd.csv:1" in a.got[-1][2] and "s3cret" not in a.got[-1][2]
    from furl_twin.wind.fieldlog import deadline

    big = tmp_path / "big.csv"
    big.write_text("time_s,speed_mps\n" + "".join(f"{i},8\n" for i in range(100_000)))
    with deadline(time.monotonic() - 1.0), pytest.raises(WindError, match="longer than its time budget"):
        parse_wind_spec(f"log:{big}")


def test_a_live_log_is_estimated_at_its_reading_bound(tmp_path):
    from furl_twin.wind.fieldlog import memory_bound

    p = tmp_path / "w.csv"
    p.write_text("time_s,speed_mps\n" + "".join(f"{i},8\n" for i in range(1000)))
    assert estimate_values(f"log:{p}") == pytest.approx(memory_bound(p.stat().st_size) / 8.0)
    p.write_text("time_s,speed_mps\n" + "0,8\n" * 2)
    with p.open("a") as f:  # 20 MB: 16 x 20 MB + 64 MiB is over the 256 MiB of a live change
        f.write("#" * 20_000_000 + "\n")
    with pytest.raises(ParameterError, match="MiB, more than the 256 MiB"):
        WindSwap(parse_wind_spec, estimate_values, Answers()).request(f"log:{p}")


def test_wind_estimates():
    assert estimate_values("constant:8") == 0.0 and estimate_values("bogus") == 0.0
    assert estimate_values("turbulent:10,0.15") == pytest.approx(8 * 2 * 3600 / 0.05)
    assert estimate_values("turbulent:10,0.15", duration_s=7200.0) == pytest.approx(8 * 2 * 7200 / 0.05)
    assert estimate_values("turbulent:10,0.15,dt=abc") == 0.0  # the build refuses it with the reason
    with pytest.raises(WindError):
        parse_wind_spec("turbulent:10,0.15,dt=abc")
    log = ROOT / "bags"
    assert estimate_values(f"log:{log}") > 0


def test_stops_moved_past_the_furl_now_are_refused_offline_and_live(paper_spec):
    """Twin.set_params (the node's rule too): new stops may not leave the present furl beyond them
    by more than the envelope's penetration margin; the values stay as they were."""
    twin = Twin(paper_spec)
    twin.set_state(furl=math.radians(40.0))
    with pytest.raises(ParameterError, match=r"furl_upper_deg: the furl now, 40 deg, would lie beyond the new stops"):
        twin.set_params({"furl_upper_deg": 20.0})
    assert twin.values[0]["furl_upper_deg"] == paper_spec.values["furl_upper_deg"]
    twin.set_params({"furl_upper_deg": 35.0})  # within the margin: taken
    assert twin.values[0]["furl_upper_deg"] == 35.0


def test_diagnostics_go_out_in_the_slack_before_the_next_tick():
    clock = FakeClock(10.0)
    d = Diagnostics(4, 100.0, 0.02, realtime=True, clock=clock)  # 2 ticks a period: 2 statuses a tick
    sent = []

    def send(i, stamp, t):
        clock.t += 0.001  # each status costs 1 ms
        sent.append(i)

    d.queue(0, 0, 0.0, np.zeros(1))
    assert [i for i, _, _ in d.pending] == [0, 2]
    d.flush(clock.t + 0.0015, send)  # room for one (1.2 x the cost estimate) before the next tick
    assert sent == [0] and len(d.pending) == 1
    d.flush(clock.t + 0.0005, send)  # no room: kept for later
    assert sent == [0]
    for k in range(1, 6):  # more than two periods' worth (8) queued: the excess goes out regardless
        d.queue(k, k, k / 100.0, np.zeros(1))
    assert len(d.pending) == 11
    d.flush(clock.t, send)
    assert len(d.pending) == 8 and sent == [0, 2, 1, 3]
    d.flush(None, send)  # no deadline (fast mode): all of them
    assert not d.pending and len(sent) == 12


def test_lockstep_waits_for_the_stamp_re_announcing_and_times_out():
    clock = FakeClock(0.0)
    h = WindHold(1, max_age_s=1.0)
    announced = []

    def wait(seconds):  # the sample for stamp 50 arrives at t = 0.12 s
        clock.t += seconds
        if clock.t >= 0.12 and not h.has(50):
            h.offer(0, 6.0, 0.0, 0.0, now=clock.t, stamp_ns=50)

    kw = dict(timeout_s=1.0, retry_s=0.05, clock=clock, stopped=lambda: False, announce=lambda: announced.append(clock.t))
    assert h.await_stamp(50, wait, **kw)
    assert h.held()[0, 0] == 6.0 and announced == pytest.approx([0.05, 0.10])
    clock.t = 10.0
    assert not h.await_stamp(60, lambda s: setattr(clock, "t", clock.t + s), **kw)  # never comes
    assert clock.t == pytest.approx(11.0) and h.held()[0, 0] == 6.0  # the last wind is held
    assert not h.await_stamp(70, wait, **{**kw, "stopped": lambda: True})
