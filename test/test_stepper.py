"""The sim node's stepping (furl_twin.sim.stepper) without rclpy or DDS: a port that records what a
tick publishes, the real Diagnostics counters, real threads. The node's own wind path (WindFeed)
is the wind node's: the same samples, held and published the same way."""
from __future__ import annotations

import dataclasses
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from furl_twin.wind.spec import parse_wind_spec
from furl_twin.ros.diagnostics import Diagnostics
from furl_twin.ros.wind_swap import WindFeed
from furl_twin.sim import runner
from furl_twin.sim.stepper import SimSettings, Stepper
from furl_twin.sim.twin import Twin
from furl_twin.sim.windhold import WindHold

ROOT = Path(__file__).resolve().parents[1]
TURBINE = {"rotor_diameter_m": 2.2, "hub_height_m": 18.0}


class Log:
    def __init__(self):
        self.lines: list[tuple[str, str]] = []

    def __getattr__(self, level):
        return lambda text: self.lines.append((level, text))


class Port:
    """Records every publish; the wind comes from a WindFeed (as the node's own wind) or a WindHold."""

    def __init__(self, feed: WindFeed | None = None, hold: WindHold | None = None, ready_after: int = 0):
        self.feed, self.hold = feed, hold
        self.states: list[tuple[int, np.ndarray]] = []
        self.winds: list[tuple[int, np.ndarray]] = []
        self.clocks: list[int] = []
        self.statuses: list[tuple[int, int, float]] = []
        self.ready_calls, self.ready_after = 0, ready_after
        self.stepper: Stepper | None = None

    def wind(self, k, t, stamp_ns):
        if self.feed is not None:
            v3, held = self.feed.sample(t)
            self.winds.append((stamp_ns, held))
            return v3
        if self.stepper.settings.lockstep:
            self.stepper.await_wind(self.hold, stamp_ns)
        return self.hold.held()

    def publish(self, stamp_ns, t, row, wind):
        self.states.append((stamp_ns, row.copy()))

    def clock(self, stamp_ns):
        self.clocks.append(stamp_ns)

    def send_status(self, i, stamp_ns, t):
        self.statuses.append((i, stamp_ns, t))

    def ready(self):
        self.ready_calls += 1
        return self.ready_calls > self.ready_after

    def closing(self):
        return False


def settings(**kw) -> SimSettings:
    return dataclasses.replace(SimSettings(), **kw)


def make(spec, port: Port, n: int = 1, **kw) -> Stepper:
    s = settings(**kw)
    st = Stepper(Twin(spec, n=n), s, port, Diagnostics(n, s.rate_hz, s.diagnostics_period_s, realtime=not s.fast,
                                                          clock=time.monotonic), log=Log(), stamp_clock=time.time_ns)
    port.stepper = st
    st.warm_up()  # as the node does: the kernels are loaded before the first tick
    return st


def run_to_end(st: Stepper, timeout: float = 120.0) -> None:
    st.start()
    assert st.finished.wait(timeout)
    st.stop()
    assert st.error is None, st.error


def test_the_stepper_imports_no_rclpy():
    code = "import sys, furl_twin.sim.stepper; assert 'rclpy' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


def test_settings_are_the_node_parameters_table():
    """One declaration: the dataclass's fields are the table's parameters, with the same defaults."""
    pytest.importorskip("rclpy")
    from furl_twin.ros.sim_node import NODE_PARAMS

    fields = {f.name: f.default for f in dataclasses.fields(SimSettings)}
    assert {name: f.default for name, f in NODE_PARAMS.items()} == fields
    assert NODE_PARAMS["rate_hz"].unit == "Hz" and NODE_PARAMS["wind_spec"].live


def test_fast_run_equals_the_offline_run_with_the_feed_wind(paper_spec):
    """Fast mode with its own wind: every state published at t_k = k/rate equals `runner.run` of the
    same spec and rate, to the bit; /clock announces each tick; the /wind published at t_k is the
    sample held over the interval that ends there (the first: its own), as offline bags have it."""
    rate, duration = 50.0, 2.0
    feed = WindFeed("sine:10,3,5", n=1, turbine=TURBINE, duration_s=duration)
    port = Port(feed=feed)
    st = make(paper_spec, port, mode="fast", rate_hz=rate, duration_s=duration, wind_spec="sine:10,3,5")
    run_to_end(st)
    ref = runner.run(Twin(paper_spec), parse_wind_spec("sine:10,3,5", duration_s=duration), duration, rate)
    n = int(duration * rate) + 1
    assert len(port.states) == n and port.clocks == [int(round(k * 1e9 / rate)) for k in range(n)]
    assert [s for s, _ in port.states] == port.clocks
    got = np.stack([row[0] for _, row in port.states])
    np.testing.assert_array_equal(got, ref.out.data[:, 0])
    published = np.stack([w[0] for _, w in port.winds])
    np.testing.assert_array_equal(published[:, :2], ref.out.wind[:, 0])
    assert st.k == n - 1 and st.status()["sim_time_s"] == pytest.approx(duration)
    assert st.diag.counters()["ticks"] == n - 1


def test_lockstep_waits_for_each_sample_and_counts_a_timeout(paper_spec):
    """Without a sample stamped at the tick the stepper waits (re-announcing), then holds the last
    wind and counts the timeout; a sample offered meanwhile is taken at once."""
    hold = WindHold(1, max_age_s=1.0)
    port = Port(hold=hold)
    st = make(paper_spec, port, mode="fast", rate_hz=100.0, duration_s=0.03, lockstep_timeout_s=0.2)

    def feeder():
        for k in (0, 1, 3):  # tick 2's sample never comes
            while not port.clocks or port.clocks[-1] < int(k * 1e7):
                time.sleep(0.001)
            with st.cond:
                hold.offer(0, 8.0 + k, 0.0, 0.0, k * 0.01, int(k * 1e7))
                st.cond.notify_all()

    threading.Thread(target=feeder, daemon=True).start()
    run_to_end(st)
    assert st.diag.lockstep_timeouts == 1 and len(port.states) == 4
    assert port.clocks.count(int(2e7)) > 1  # tick 2 re-announced while waiting


def test_realtime_ticks_on_the_stamp_grid_pause_reset_and_stop(paper_spec):
    """Real time: stamps on the exact 1/rate grid of the stamp clock; paused, no state goes out
    (statuses do); reset brings the initial state back with time going on; stop ends the thread
    at once, also in the middle of a run that would go on forever."""
    feed = WindFeed("constant:9", n=2, turbine=TURBINE)
    port = Port(feed=feed)
    st = make(paper_spec, port, n=2, rate_hz=200.0, diagnostics_period_s=0.05, wind_spec="constant:9")
    x0 = st.twin.x.copy()
    st.start()
    while len(port.states) < 20:
        time.sleep(0.005)
    st.pause(True)
    time.sleep(0.05)
    paused_at, statuses = len(port.states), len(port.statuses)
    time.sleep(0.25)
    assert len(port.states) == paused_at and len(port.statuses) > statuses
    st.reset()
    assert st.pause(False) is True
    while len(port.states) < paused_at + 5:
        time.sleep(0.005)
    t0 = time.monotonic()
    st.stop()
    assert time.monotonic() - t0 < 1.0 and st.finished.is_set() and st.error is None
    stamps = np.array([s for s, _ in port.states[:paused_at]])
    assert np.all(np.diff(stamps) == 5_000_000)
    np.testing.assert_array_equal(port.states[paused_at][1][:, :2], x0[:, :2])  # the reset state, yaw and furl
    assert {i for i, _, _ in port.statuses} == {0, 1}


def test_start_waits_for_the_port_then_starts_anyway(paper_spec):
    port = Port(feed=WindFeed("constant:9", n=1, turbine=TURBINE), ready_after=10**9)
    st = make(paper_spec, port, mode="fast", duration_s=0.02, start_timeout_s=0.1)
    run_to_end(st)
    assert port.ready_calls > 1 and len(port.states) == 3
    assert any("starting anyway" in text for level, text in st.log.lines if level == "warn")


def test_a_failing_port_stops_the_stepper_with_the_reason(paper_spec):
    port = Port(feed=WindFeed("constant:9", n=1, turbine=TURBINE))
    port.publish = lambda *a: 1 / 0
    st = make(paper_spec, port, mode="fast")
    st.start()
    assert st.finished.wait(30)
    assert st.error.startswith("stepping stopped: ZeroDivisionError")


def test_the_feed_is_the_wind_nodes_sample_rule():
    """The sim's own wind and the wind node's: one WindFeed; `sample` holds the previous value,
    `loop` and `time_offset_s` move the source's time, "" is no wind only where optional."""
    feed = WindFeed("ramp:5,15,10", n=2, turbine=TURBINE, fleet_offset_s=1.0)
    v0, p0 = feed.sample(0.0)
    v1, p1 = feed.sample(1.0)
    np.testing.assert_array_equal(p0, v0)
    np.testing.assert_array_equal(p1, v0)
    assert v1[1, 0] != v1[0, 0]  # turbine 2 reads the spec 1 s later
    looped = WindFeed("log:" + str(ROOT / "bags" / "field_wind.csv"), n=1, turbine=TURBINE, loop=True,
                      time_offset_s=5.0, optional=False)
    d = looped.base.duration
    np.testing.assert_array_equal(looped.velocity3(d), looped.velocity3(0.0))
    np.testing.assert_array_equal(looped.velocity3(0.0)[0], looped.base.velocity3(5.0).reshape(3))
    none = WindFeed("", n=1, turbine=TURBINE)
    assert not none.active
    feed.request("")
    assert not feed.active and feed.spec == ""
