"""`furl_twin_sim`: steps the twin (one turbine or a fleet batch) and publishes its state.

Glue: the physics is `Twin.advance`, the schedule `furl_twin.sim.schedule.FixedRate`, the held
wind `furl_twin.sim.windhold.WindHold`, the physical check `furl_twin.sim.envelope.Envelope`,
the statuses `furl_twin.ros.diagnostics.Diagnostics`, a live wind source `furl_twin.ros.wind_swap`
and the wire bytes furl_twin.ros.messages. Stepping runs in its own thread so the executor keeps
serving /wind, parameters and services while the twin runs on an absolute schedule.

Modes (parameter `mode`, fixed at start):
- `realtime`: tick k is due at start + k/rate_hz on the monotonic clock (FixedRate: no drift,
  overruns counted, late ticks run at once, more than `MAX_LAG_S` behind re-anchors: a slip).
  Stamps: the tick's due time.
- `fast`: as fast as possible; sim time starts at 0 and is published on /clock. With `lockstep`
  (default) and no `wind_spec`, each step waits for the /wind sample stamped with the current sim
  time (the wind node answers every /clock tick), so a replay is deterministic and equals an
  offline `furl-twin run` of the same wind and rate.

Per tick k (sim time t_k = k/rate_hz): take the wind, publish the state at t_k, advance one
interval holding that wind (as the offline runner does). A step whose result leaves the physical
envelope (not finite, furl beyond the stops plus penetration, rates beyond their bounds) is
rolled back (ERROR on /diagnostics, counted), so the node never publishes an unphysical value.
Live changes: turbine parameters through `Twin.set_params` (the offline rule), a new `wind_spec`
built off the callback within a memory and time budget (refused changes keep the old source).
"""
from __future__ import annotations

import gc
import os
import sys
import threading
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from furl_twin.errors import ConfigError, FurlTwinError, ParameterError
from furl_twin.io.bag import layout
from furl_twin.model import params as P
from furl_twin.ros import messages as M
from furl_twin.ros import params as RP
from furl_twin.ros.diagnostics import Diagnostics
from furl_twin.ros.wind_swap import WindSwap
from furl_twin.sim.envelope import Envelope
from furl_twin.sim.runner import guarded_step, initial_outputs
from furl_twin.sim.schedule import FixedRate
from furl_twin.sim.twin import OUT_NAMES, Twin
from furl_twin.sim.windhold import OK, WindHold

NODE_NAME = "furl_twin_sim"
MODES = ("realtime", "fast")
MAX_LAG_S = 0.5
LOCKSTEP_RETRY_S = 0.05
SWITCH_INTERVAL_S = 0.0005


def fleet_namespace(i: int) -> str:
    """Namespace of fleet member i (0-based): /turbine_001, /turbine_002, ..."""
    return f"/turbine_{i + 1:03d}"


def _p(name: str, default: Any, text: str, **kw):
    return RP.node_field(NODE_NAME, name, default, text, **kw)


#: The node's own parameters (the turbine's come from furl_twin.schema).
NODE_PARAMS = {f.name: f for f in (
    _p("config", "", "Turbine config file (a ROS 2 params file); empty: the shipped paper turbine"),
    _p("rate_hz", 100.0, "Step and publish rate", unit="Hz", lo=1.0, hi=1000.0),
    _p("mode", "realtime", "'realtime': wall-clock paced, drift-free; 'fast': as fast as possible, publishing /clock",
       choices=MODES),
    _p("wind_spec", "", "WIND SPEC (e.g. sine:10,3,50); when set the sim makes its own wind, publishes it on /wind "
                        "and does not listen to /wind (a live change is built off the callback within a budget)",
       live=True),
    _p("wind_max_age_s", 1.0, "Age after which the held /wind is stale (WARN; the last value is kept)", unit="s",
       lo=0.001, hi=3600.0, live=True),
    _p("duration_s", 0.0, "Stop after this much simulated time; 0 runs until stopped", unit="s", lo=0.0, hi=1e9),
    _p("fleet", 1, "Number of turbines stepped as one batch, in namespaces /turbine_001 ... (1: no namespace)",
       lo=1, hi=999),
    _p("fleet_offset_s", 0.0, "Fleet wind: turbine i sees the wind spec shifted by i times this (turbulent: its own "
                              "realisation per turbine)", unit="s", lo=-1e6, hi=1e6),
    _p("wait_subscribers", 0, "Before the first step wait until every output topic has this many subscribers",
       lo=0, hi=1000),
    _p("start_timeout_s", 10.0, "Longest wait at start for those subscribers and (fast lockstep) the /wind publisher",
       unit="s", lo=0.0, hi=3600.0),
    _p("lockstep", True, "fast mode: step only with the /wind sample stamped at the current sim time"),
    _p("lockstep_timeout_s", 2.0, "fast mode: longest wait for that sample before holding the last wind (WARN)",
       unit="s", lo=0.001, hi=3600.0, live=True),
    _p("busy_wait_s", 0.0, "realtime mode: spin instead of sleeping for the last this-many seconds before each tick "
                           "(costs CPU; removes wake-up latency, e.g. of a virtual machine)", unit="s", lo=0.0, hi=0.01),
    _p("realtime_priority", 0, "realtime mode: SCHED_FIFO priority of the step thread (needs root or CAP_SYS_NICE); "
                               "0 keeps the normal scheduler", lo=0, hi=99),
    _p("diagnostics_period_s", 1.0, "Period of /diagnostics (sim time in fast mode)", unit="s", lo=0.01, hi=3600.0),
)}


class SimNode(Node):
    """The simulator node; `fleet` > 1 (or parameter `fleet`) steps that many turbines as one batch."""

    def __init__(self, *, node_name: str = NODE_NAME, namespace: str | None = None,
                 parameter_overrides: list | None = None, context=None, fleet: int | None = None,
                 wind_link=None, tap=None):
        """`wind_link`: an in-process WindNode that supplies (and publishes) the wind at each tick
        instead of /wind subscriptions; `tap(outlet, bytes, time_ns)`: also receives every message
        published (furl-twin up records through it)."""
        super().__init__(node_name, namespace=namespace, context=context, parameter_overrides=parameter_overrides,
                         **RP.NODE_OPTIONS)
        own = RP.declare_own(self, NODE_PARAMS, fixed={} if fleet is None else {"fleet": int(fleet)})
        self.mode = own["mode"]
        self.rate_hz = float(own["rate_hz"])
        self.period = 1.0 / self.rate_hz
        self.n = int(own["fleet"])
        self.duration_s = float(own["duration_s"])
        self.fleet_offset_s = float(own["fleet_offset_s"])
        self.wait_subscribers = int(own["wait_subscribers"])
        self.start_timeout_s = float(own["start_timeout_s"])
        self.lockstep = bool(own["lockstep"])
        self.lockstep_timeout_s = float(own["lockstep_timeout_s"])
        self.realtime_priority = int(own["realtime_priority"])
        self.busy_wait_s = float(own["busy_wait_s"])

        from furl_twin.io.config import build_spec
        from furl_twin.wind.spec import estimate_values
        from furl_twin.sim import kernels

        if not kernels.cached():
            self.get_logger().info(kernels.COMPILE_NOTICE)
        values, self.config_source = RP.initial_values(own["config"], RP.overrides_of(self))
        self.spec = build_spec(values, source=self.config_source)
        self.twin = Twin(self.spec, n=self.n)
        self._warm_up()
        self.turbine_names = set(RP.declare_turbine(self, self.twin.values[0]))
        self.turbine_label = str(values.get("name", "turbine"))
        self.envelope = Envelope(self.twin.values)

        self._lock = threading.RLock()
        self._cond = threading.Condition(self._lock)
        self.hold = WindHold(self.n, max_age_s=own["wind_max_age_s"])
        self._sources = self._make_sources(own["wind_spec"]) if own["wind_spec"] else None
        self.wind_spec = own["wind_spec"]
        self._swap = WindSwap(self._make_sources, lambda spec: self.n * estimate_values(spec, duration_s=self.duration_s or None),
                              self._wind_built)
        self.diag = Diagnostics(self.n, self.rate_hz, float(own["diagnostics_period_s"]),
                                realtime=self.mode == "realtime", clock=time.monotonic)
        self.schedule: FixedRate | None = None
        self._paused = False
        self._fresh = True  # the state was (re)set: compute its loads before publishing
        self._out_row: np.ndarray | None = None  # (n, NOUT) state and loads at the current tick
        self._wind_used = np.zeros((self.n, 3))
        self.k = 0
        self._stop = threading.Event()
        self.finished = threading.Event()
        self.error: str | None = None
        self._started_at = time.monotonic()
        self.first_publish_s: float | None = None

        # ------------------------------------------------------------- topics and services
        self.ns = [""] if self.n == 1 else [fleet_namespace(i) for i in range(self.n)]
        depth = max(10, int(2 * self.rate_hz))  # two seconds: a subscriber may stall that long and lose nothing
        self.qos_out = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                                  reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        qos_wind = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)

        def topic(i: int, name: str) -> str:
            return name if self.n == 1 else f"{self.ns[i]}/{name}"

        js_name, th_name, wind_name = (layout.relative(t) for t in (layout.JOINT_STATES, layout.THRUST, layout.WIND))

        quiet = self.n > 1
        qos_diag = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._pub_js = [M.Outlet(self, JointState, M.JOINT_STATE, topic(i, js_name), self.qos_out, tap, quiet)
                        for i in range(self.n)]
        self._pub_th = [M.Outlet(self, WrenchStamped, M.WRENCH_STAMPED, topic(i, th_name), self.qos_out, tap, quiet)
                        for i in range(self.n)]
        self._pub_diag = [M.Outlet(self, DiagnosticArray, M.DIAGNOSTIC_ARRAY, topic(i, "diagnostics"), qos_diag, tap, quiet)
                          for i in range(self.n)]
        self._pub_clock = (M.Outlet(self, Clock, M.CLOCK, "/clock",
                                    QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                                               reliability=ReliabilityPolicy.RELIABLE), tap, quiet)
                           if self.mode == "fast" else None)
        self._wind_link = wind_link
        if wind_link is not None and wind_link.n != self.n:
            raise ConfigError(f"wind node serves {wind_link.n} turbine(s), the sim has {self.n}")
        self._wind_group = MutuallyExclusiveCallbackGroup()
        sub_events = SubscriptionEventCallbacks(use_default_callbacks=False) if quiet else None
        self._subs = [] if wind_link is not None else [
            self.create_subscription(Vector3Stamped, topic(i, wind_name), self._wind_cb(i), qos_wind,
                                     callback_group=self._wind_group, event_callbacks=sub_events)
            for i in range(self.n)]
        self._topic, self._tap = topic, tap
        self._pub_wind: list = []  # /wind of the sim's own wind (wind_spec), made when first needed
        self._pk_wind = M.vector3_packer([layout.WIND_FRAME] * self.n)
        self._wind_vec = self._pk_wind.view("vector")
        self._wind_vec[...] = 0.0
        self._own_held: np.ndarray | None = None  # the own wind held over the tick now running
        if self._sources is not None:
            self._ensure_wind_outlets()
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)

        frames = [layout.THRUST_FRAME] * self.n if self.n == 1 else [f"{ns[1:]}/{layout.THRUST_FRAME}" for ns in self.ns]
        self._pk_js = M.joint_state_packer(self.n)
        self._pk_th = M.wrench_packer(frames)
        self._js_views = [self._pk_js.view(name) for name in ("position", "velocity", "effort")]
        self._th_view = self._pk_th.view("wrench")
        self._th_view[...] = 0.0
        self._update_rotor_frames()

        RP.check_unknown(self)
        self.add_pre_set_parameters_callback(RP.number_coercer(self))
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._thread = threading.Thread(target=self._run, name="furl_twin_sim_step", daemon=True)
        self.get_logger().info(
            f"{self.turbine_label} ({self.config_source}): {self.n} turbine(s), {self.mode} at {self.rate_hz:g} Hz, "
            f"physics step {self.twin.dt * 1e3:.3g} ms, wind {self.wind_spec or 'from /wind'}")

    # ================================================================= lifecycle
    def _warm_up(self) -> None:
        """Load the compiled kernels (numba cache) now, so the first ticks are on time."""
        x, t = self.twin.x.copy(), self.twin.t
        w = np.zeros((self.n, 3))
        w[:, 0] = 8.0
        initial_outputs(self.twin, w)
        self.twin.advance(w[None], self.period, parallel=False)
        self.twin.x[:] = x
        self.twin.t = t

    def start(self) -> None:
        """Start stepping (call once the node is added to an executor).

        Shortens the interpreter's thread switch interval (process-wide) so the step thread gets
        the GIL back within ~0.5 ms when an executor thread holds it, and freezes the objects made
        so far out of the cyclic collector, whose full passes otherwise stall a tick by ~50 ms."""
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
        gc.freeze()  # what exists now (modules, tables, nodes) is never traversed again by the collector
        self._started_at = time.monotonic()
        self._thread.start()

    def stop(self) -> None:
        """Stop stepping and wait for the step thread."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    # ================================================================= wind
    def _make_sources(self, spec: str) -> list:
        from furl_twin.wind.spec import parse_wind_spec, turbine_defaults

        base = parse_wind_spec(spec, duration_s=self.duration_s or None, variant_offset_s=self.fleet_offset_s,
                               turbine=turbine_defaults(self.twin.values[0]))
        return [base.variant(i) for i in range(self.n)]

    def _wind_built(self, spec: str, sources, reason: str | None) -> None:
        """WindSwap's answer (its worker thread): take the new source, or keep the old one and revert."""
        if sources is not None:
            with self._cond:
                self._ensure_wind_outlets()
                self._sources = sources
                self.wind_spec = spec
            self.get_logger().info(f"wind_spec {spec!r}: new wind source in use")
            return
        with self._cond:
            self.diag.event(f"refused live change: {reason}; kept wind {self.wind_spec or 'from /wind'}")
        self.get_logger().error(f"{reason}; keeping wind {self.wind_spec or 'from /wind'}")
        RP.revert(self, "wind_spec", spec, self.wind_spec)

    def _ensure_wind_outlets(self) -> None:
        """Publishers of /wind for the sim's own wind (not with an in-process wind node, which publishes it)."""
        if self._pub_wind or self._wind_link is not None:
            return
        name = layout.relative(layout.WIND)
        self._pub_wind = [M.Outlet(self, Vector3Stamped, M.VECTOR3_STAMPED, self._topic(i, name), self.qos_out,
                                   self._tap, self.n > 1) for i in range(self.n)]

    def _publish_own_wind(self, stamp_ns: int, wind: np.ndarray) -> None:
        """Publish the own wind held over the interval that ends at stamp_ns on /wind, as a linked wind
        node does (lock held)."""
        self._pk_wind.stamp(stamp_ns)
        self._wind_vec[...] = wind
        rows = self._pk_wind.rows
        for i, o in enumerate(self._pub_wind):
            o.send(rows[i].tobytes(), stamp_ns)

    def _wind_cb(self, i: int):
        def cb(msg: Vector3Stamped) -> None:
            if self._sources is not None:
                return  # making its own wind (and publishing it on /wind): the topic is not an input now
            v = msg.vector
            with self._cond:
                if self.mode == "fast":
                    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                    if self.hold.offer(i, v.x, v.y, v.z, stamp * 1e-9, stamp):
                        self._cond.notify_all()
                else:
                    self.hold.offer(i, v.x, v.y, v.z, time.monotonic())
        return cb

    def _sim_time(self, k: int) -> float:
        return k / self.rate_hz

    def _stamp_ns(self, k: int) -> int:
        return int(round(k * 1e9 / self.rate_hz))

    def _now(self, t_sim: float) -> float:
        """The clock wind ages are measured on: sim time (fast) or the monotonic clock (realtime)."""
        return t_sim if self.mode == "fast" else time.monotonic()

    def _wind_for(self, k: int, stamp_ns: int) -> np.ndarray:
        """The wind (n, 3) to hold over interval k, which starts at stamp_ns (lock held); the sim's own
        wind that varies in space as its linear field about the hub point (n, 12), as runner.sample_wind."""
        t = self._sim_time(k)
        if self._sources is not None:
            if any(getattr(s, "spatial", False) for s in self._sources):
                v = self.twin.values[0]
                return np.concatenate([s.linear_field(np.array([t]), (0.0, 0.0, float(v["hub_height"])), float(v["R"]))
                                       for s in self._sources])
            return np.stack([np.asarray(s.velocity3(t), dtype=float).reshape(3) for s in self._sources])
        if self._wind_link is not None:
            xy = self._wind_link.sample(t, stamp_ns)
            self.hold.set_all(xy, self._now(t))
            return xy
        if self.mode == "fast" and self.lockstep and any(s.get_publisher_count() for s in self._subs):
            self._await_lockstep(k)
        return self.hold.held()

    def _await_lockstep(self, k: int) -> None:
        """Hold every turbine's /wind sample stamped t_k, re-announcing the tick if slow (lock held)."""
        stamp = self._stamp_ns(k)
        if not self.hold.await_stamp(stamp, self._cond.wait, timeout_s=self.lockstep_timeout_s,
                                     retry_s=LOCKSTEP_RETRY_S, clock=time.monotonic, stopped=self._stop.is_set,
                                     announce=lambda: self._publish_clock(stamp)) and not self._stop.is_set():
            self.diag.lockstep_timeouts += 1

    # ================================================================= stepping
    def _run(self) -> None:
        try:
            self._wait_start()
            if self.mode == "fast":
                self._loop_fast()
            else:
                self._set_priority()
                self._loop_realtime()
        except Exception as e:  # the step thread must not die silently: say why and stop the process
            if self._stop.is_set() and not self.context.ok():
                return  # the process is shutting down under the last tick
            self.error = f"stepping stopped: {type(e).__name__}: {e}"
            self.get_logger().fatal(self.error)
        finally:
            self.finished.set()

    def _set_priority(self) -> None:
        """Run the step thread under SCHED_FIFO when asked: the OS then wakes it on time and does
        not preempt it for ordinary processes (its duty is a few percent of a core)."""
        if self.realtime_priority <= 0:
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.realtime_priority))
        except (OSError, AttributeError) as e:
            self.get_logger().warn(f"realtime_priority {self.realtime_priority}: not granted ({e}); "
                                   "stepping with the normal scheduler")

    def _n_steps(self) -> int | None:
        return int(round(self.duration_s * self.rate_hz)) if self.duration_s > 0 else None

    def _wait_start(self) -> None:
        """Wait (bounded) for `wait_subscribers` on every output and, in fast lockstep, for the wind source."""
        deadline = time.monotonic() + self.start_timeout_s
        outputs = self._pub_js + self._pub_th + ([self._pub_clock] if self._pub_clock else [])
        own = 1 if self._subs else 0  # the sim's own /wind subscription matches its /wind publisher

        def ready() -> bool:
            if any(p.get_subscription_count() < self.wait_subscribers for p in outputs):
                return False
            if any(p.get_subscription_count() < self.wait_subscribers + own for p in self._pub_wind):
                return False
            if self.mode == "fast" and self._sources is None and self._wind_link is None and self.lockstep:
                if any(s.get_publisher_count() < 1 for s in self._subs) or self._pub_clock.get_subscription_count() < 1:
                    return False
            return True

        while not self._stop.is_set() and not ready():
            if time.monotonic() >= deadline:
                self.get_logger().warn(f"start: not all subscribers / wind publishers present after "
                                       f"{self.start_timeout_s:g} s; starting anyway")
                return
            time.sleep(0.01)

    def _tick(self, k: int, stamp: int, n_steps: int | None) -> bool:
        """Tick k at stamp: take the wind, publish the state, then advance; False once the run is done.

        Diagnostics due at this tick are queued; `_flush_diagnostics` publishes them (in real time:
        in the slack before the next tick, so they never delay the state)."""
        wind = self._wind_for(k, stamp)
        self._publish_state(stamp, wind)
        if self._sources is not None and self._pub_wind:
            # stamped at the end of the interval it was held over, as offline bags (and the linked wind node);
            # a field's hub point, as runner.run records it
            hub = wind if wind.shape[1] == 3 else np.stack(
                [np.asarray(s.velocity3(self._sim_time(k)), dtype=float).reshape(3) for s in self._sources])
            held = self._own_held if self._own_held is not None else hub
            self._publish_own_wind(stamp, held)
            self._own_held = hub
        t = self._sim_time(k)
        self.diag.queue(k, stamp, t, self.schedule.lateness.values() if self.schedule is not None else np.zeros(1))
        if n_steps is not None and k >= n_steps:
            return False
        self._step(wind)
        self.k = k + 1
        return True

    def _loop_fast(self) -> None:
        n_steps = self._n_steps()
        while not self._stop.is_set():
            with self._cond:
                while self._paused and not self._stop.is_set():
                    self._cond.wait(timeout=0.1)
                if self._stop.is_set():
                    break
                stamp = self._stamp_ns(self.k)
                self._publish_clock(stamp)
                go_on = self._tick(self.k, stamp, n_steps)
                self._flush_diagnostics(None)
                if not go_on:
                    break

    def _loop_realtime(self) -> None:
        n_steps = self._n_steps()
        clock = self.get_clock()
        sched = self.schedule = FixedRate(self.rate_hz, max_lag_s=MAX_LAG_S, clock=time.monotonic,
                                          stamp_clock=lambda: clock.now().nanoseconds)
        self.diag.period.start = sched.anchor_s
        next_paused_diag = 0.0
        while not self._stop.is_set():
            with self._cond:
                if self._paused:
                    self._cond.wait(timeout=0.1)
                    now = time.monotonic()
                    if not self._paused:  # resumed: the schedule starts again from now
                        sched.anchor(self.k)
                    elif now >= next_paused_diag:
                        for i in range(self.n):
                            self._publish_diagnostic(i, clock.now().nanoseconds, self._sim_time(self.k))
                        next_paused_diag = now + self.diag.period_s
                    continue
                k = self.k
            if not sched.wait(k, self._stop, self.busy_wait_s):
                break
            with self._cond:
                if self._paused:
                    continue
                started = sched.begin(k)
                go_on = self._tick(k, sched.stamp_ns(k), n_steps)
            if sched.end(k, started):
                self.diag.overrun()
            self._flush_diagnostics(sched.due(k) + self.period - self.busy_wait_s)
            if not go_on:
                self._flush_diagnostics(None)
                break

    def _step(self, wind: np.ndarray) -> None:
        """Advance one interval holding `wind` (lock held) through `guarded_step`, so that no
        unphysical value is ever published; a step rolled back is counted and logged.

        Serial kernel: for a single interval numba's thread pool costs more than it saves (100
        turbines: 0.3 ms serial against 10 ms parallel per 20 ms tick on the shared 2-core machine)."""
        step = guarded_step(self.twin, self.envelope, wind, self.period)
        if step.outside.size:
            j = int(step.outside[0])
            self.diag.rollback(nonfinite=step.nonfinite.size > 0)
            how = "to the state before it" if j in step.nonfinite else "onto the envelope"
            self.get_logger().error(f"turbine {j + 1}: step to t = {self.twin.t:.6g} s left the physical envelope "
                                    f"({self.envelope.describe(step.stepped[j])}); rolled back {how}",
                                    throttle_duration_sec=1.0)
        self._out_row = step.row
        self.diag.tick()

    def _publish_clock(self, stamp_ns: int) -> None:
        if self._pub_clock is not None:
            self._pub_clock.send(M.clock_bytes(stamp_ns), stamp_ns)

    def _publish_state(self, stamp_ns: int, wind: np.ndarray) -> None:
        """Publish joint_states and thrust of the current state at stamp_ns (lock held)."""
        if self._fresh or self._out_row is None:
            self._out_row = initial_outputs(self.twin, wind).data[0]
            self._fresh = False
        self._wind_used = wind[:, :3]
        d = self._out_row
        js = self._pk_js.rows
        th = self._pk_th.rows
        self._pk_js.stamp(stamp_ns)
        self._pk_th.stamp(stamp_ns)
        layout.fill_joint_state(d, *self._js_views)
        layout.fill_wrench(d, self._rotor_frames, self._th_view[:, :3], self._th_view[:, 3:])
        for i in range(self.n):
            self._pub_js[i].send(js[i].tobytes(), stamp_ns)
            self._pub_th[i].send(th[i].tobytes(), stamp_ns)
        if self.first_publish_s is None:
            self.first_publish_s = time.monotonic() - self._started_at

    def _update_rotor_frames(self) -> None:
        """Axes of frame `rotor` in N per turbine (they move only when a geometry parameter does)."""
        self._rotor_frames = M.rotor_frames(self.twin.params[:, P.RAX:P.RAX + 3])

    # ================================================================= diagnostics
    def _flush_diagnostics(self, before: float | None) -> None:
        """Publish queued statuses (in real time: in the slack before `before`, monotonic s)."""
        def send(i: int, stamp: int, t: float) -> None:
            with self._cond:
                self._publish_diagnostic(i, stamp, t)
        self.diag.flush(before, send)

    def _publish_diagnostic(self, i: int, stamp_ns: int, t_sim: float) -> None:
        """Publish turbine i's status (lock held)."""
        d = self._out_row if self._out_row is not None else np.zeros((self.n, len(OUT_NAMES)))
        if self._sources is not None:
            wind = (OK, "wind_spec", f"own wind {self.wind_spec}", 0.0)
        else:
            wind = self.hold.status(i, self._now(t_sim))
        sched = self.schedule
        extra = {"mode": self.mode, "rate_hz": f"{self.rate_hz:g}",
                 "overruns": str(sched.overruns if sched else 0), "slips": str(sched.slips if sched else 0),
                 "wind_messages": str(self.hold.winds[i].received), "wind_rejected": str(self.hold.winds[i].rejected),
                 "integrator": "RK4", "physics_dt_s": f"{self.twin.dt:.6g}",
                 "substeps": str(max(1, int(np.ceil(self.period / self.twin.dt - 1e-9))))}
        level, message, kv = self.diag.status(wind, row=d[i], wind_used=self._wind_used[i], t_sim=t_sim,
                                              paused=self._paused, fast=self.mode == "fast", extra=extra)
        status = {"level": level, "name": f"{self.get_fully_qualified_name()}{self.ns[i]}: twin",
                  "message": message, "hardware_id": f"{self.turbine_label}{self.ns[i]}", "values": kv}
        self._pub_diag[i].send(M.diagnostics_bytes(stamp_ns, [status]), stamp_ns)

    # ================================================================= services and parameters
    def _on_reset(self, request, response):
        with self._cond:
            self.twin.reset()
            self._fresh = True
        response.success = True
        response.message = "twin back to its initial state (time continues)"
        return response

    def _on_pause(self, request, response):
        with self._cond:
            was = self._paused
            self._paused = bool(request.data)
            self._cond.notify_all()
        response.success = True
        response.message = ("paused" if self._paused else "running") + (" (unchanged)" if was == self._paused else "")
        return response

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Live changes: turbine values through `Twin.set_params` (the offline rule, all or none), a
        new wind source through WindSwap (answered now, built off this callback)."""
        try:
            RP.check_declared(self, params)
            changes = RP.changes_of(params, self.turbine_names)
            own = {p.name: p.value for p in params if p.name in NODE_PARAMS}
            spec = own.get("wind_spec", self.wind_spec)
            if spec != self.wind_spec and self._swap.busy:
                raise ParameterError(f"wind_spec {spec!r}: another wind source is still being built; try again")
            with self._cond:
                if changes:
                    self.twin.set_params(changes)
                    self.envelope.refresh(self.twin.values)
                    self._update_rotor_frames()
                if "wind_max_age_s" in own:
                    self.hold.max_age_s = float(own["wind_max_age_s"])
                if "lockstep_timeout_s" in own:
                    self.lockstep_timeout_s = float(own["lockstep_timeout_s"])
                if spec != self.wind_spec and not spec:
                    self._sources = None
                    self._own_held = None
                    self.wind_spec = ""
            if spec != self.wind_spec:
                self._swap.request(spec)
        except FurlTwinError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    # ================================================================= introspection
    def outlets(self) -> list:
        """Every topic this node publishes (messages.Outlet)."""
        return (self._pub_js + self._pub_th + self._pub_diag + self._pub_wind
                + ([self._pub_clock] if self._pub_clock else []))

    def status(self) -> dict[str, Any]:
        """Counters for benchmarks and `furl-twin up`'s summary."""
        with self._cond:
            sched = self.schedule or FixedRate(self.rate_hz)
            c = self.diag.counters()
            return {**sched.percentiles(), "overruns_after_1s": sched.overruns_after_1s,
                    "mode": self.mode, "rate_hz": self.rate_hz, "ticks": c["ticks"], "overruns": sched.overruns,
                    "slips": sched.slips, "faults": c["faults"], "envelope_rollbacks": c["rollbacks"],
                    "refused_changes": c["refused_changes"], "lockstep_timeouts": c["lockstep_timeouts"],
                    "sim_time_s": self._sim_time(self.k), "first_publish_s": self.first_publish_s, "turbines": self.n}
