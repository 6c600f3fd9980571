"""`furl_twin_sim`: steps the twin (one turbine or a fleet batch) and publishes its state.

Wiring only: the settings and loops are furl_twin.sim.stepper's (`SimSettings`, `Stepper`: real time
or fast in lockstep on /clock), the held /wind `WindHold`, the own wind (`wind_spec`) the wind node's
`WindFeed`, the statuses `Diagnostics`, topics and QoS the bag layout's (furl_twin.ros.topics).
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger

from furl_twin.errors import ConfigError, FurlTwinError, ParameterError
from furl_twin.io.bag import layout
from furl_twin.ros import messages as M
from furl_twin.ros import params as RP
from furl_twin.ros import topics
from furl_twin.ros.diagnostics import Diagnostics
from furl_twin.ros.wind_swap import WindFeed
from furl_twin.sim.stepper import SimSettings, Stepper
from furl_twin.sim.twin import Twin
from furl_twin.sim.windhold import OK, WindHold

NODE_NAME = "furl_twin_sim"


#: The node's own parameters (SimSettings' fields; the turbine's come from furl_twin.schema) and their flags.
NODE_PARAMS = RP.Table.of(NODE_NAME, SimSettings, {
    "config": RP.Flag("config", RP.resolved_path), "rate_hz": "rate", "mode": RP.Flag("fast", lambda on: "fast"),
    "wind_spec": "wind", "duration_s": "duration", "fleet": "fleet", "fleet_offset_s": "fleet_offset"})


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
        fixed = {} if fleet is None else {"fleet": int(fleet)}
        s = self.settings = SimSettings(**RP.declare_own(self, NODE_PARAMS, fixed=fixed))
        self.n = s.fleet
        from furl_twin.io.config import build_spec
        from furl_twin.wind.spec import turbine_defaults
        from furl_twin.sim import kernels

        if not kernels.cached():
            self.get_logger().info(kernels.COMPILE_NOTICE)
        values, self.config_source = RP.initial_values(s.config, RP.overrides_of(self))
        self.twin = Twin(build_spec(values, source=self.config_source), n=self.n)
        self.diag = Diagnostics(self.n, s.rate_hz, s.diagnostics_period_s, realtime=not s.fast, clock=time.monotonic)
        clock = self.get_clock()
        self.stepper = Stepper(self.twin, s, self, self.diag, log=self.get_logger(),
                               stamp_clock=lambda: clock.now().nanoseconds)
        self.stepper.warm_up()
        self.turbine_names = set(RP.declare_turbine(self, self.twin.values[0]))
        self.turbine_label = str(values.get("name", "turbine"))
        self.hold = WindHold(self.n, max_age_s=s.wind_max_age_s)
        if wind_link is not None and wind_link.n != self.n:
            raise ConfigError(f"wind node serves {wind_link.n} turbine(s), the sim has {self.n}")
        self._wind_link, self._tap = wind_link, tap
        self._own_out, self._own_held = None, None  # the own wind's /wind (made when first needed), its next sample
        self._wind_used = np.zeros((self.n, 3))  # the wind (n, 3) the current tick is driven by
        self.feed = WindFeed(s.wind_spec, n=self.n, fleet_offset_s=s.fleet_offset_s, duration_s=s.duration_s or None,
                             turbine=turbine_defaults(self.twin.values[0]), lock=self.stepper.cond, name="wind_spec",
                             on_change=self._wind_changed, prepare=self._ensure_wind_outlets)
        self.ns = [""] if self.n == 1 else [layout.fleet_namespace(i) for i in range(self.n)]
        self._state = topics.StateOutlets(self, self.n, s.rate_hz, self.twin.params, tap)
        self._pub_diag = topics.outlets(self, self.n, DiagnosticArray, M.DIAGNOSTIC_ARRAY, layout.DIAGNOSTICS,
                                        layout.DIAGNOSTICS_QOS, tap)
        self._pub_clock = (M.Outlet(self, Clock, M.CLOCK, layout.CLOCK, topics.profile(layout.CLOCK_QOS), tap,
                                    self.n > 1) if s.fast else None)
        group, events = MutuallyExclusiveCallbackGroup(), SubscriptionEventCallbacks(use_default_callbacks=False)
        self._subs = [] if wind_link is not None else [
            self.create_subscription(Vector3Stamped, layout.fleet_topic(layout.WIND, i, self.n), self._wind_cb(i),
                                     topics.profile(layout.WIND_IN_QOS), callback_group=group,
                                     event_callbacks=events if self.n > 1 else None) for i in range(self.n)]
        if self.feed.active:
            self._ensure_wind_outlets()
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        RP.check_unknown(self)
        self.add_pre_set_parameters_callback(RP.number_coercer(self))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(
            f"{self.turbine_label} ({self.config_source}): {self.n} turbine(s), {s.mode} at {s.rate_hz:g} Hz, "
            f"physics step {self.twin.dt * 1e3:.3g} ms, wind {s.wind_spec or 'from /wind'}")

    @property
    def error(self) -> str | None:
        return self.stepper.error

    @property
    def finished(self):
        return self.stepper.finished

    def _ensure_wind_outlets(self) -> None:
        """/wind for the sim's own wind, as the wind node's (not with an in-process wind node, which publishes it)."""
        if self._own_out is None and self._wind_link is None:
            self._own_out = topics.WindOutlets(self, self.n, self.settings.rate_hz, self._tap)

    # ================================================================= the stepper's port (lock held)
    def wind(self, k: int, t: float, stamp_ns: int) -> np.ndarray:
        """The wind (n, 3) to hold over interval k: the own wind (a field: its linear field about the
        hub point, (n, 12), as runner.sample_wind), the linked wind node's, or the held /wind."""
        if self.feed.active:
            v3, self._own_held = self.feed.sample(t)
            if self.feed.spatial:
                v = self.twin.values[0]
                return self.feed.field(t, float(v["hub_height"]), float(v["R"]))
            return v3
        if self._wind_link is not None:
            xy = self._wind_link.sample(t, stamp_ns)
            self.hold.set_all(xy, self._now(t))
            return xy
        if self.settings.fast and self.settings.lockstep and any(s.get_publisher_count() for s in self._subs):
            self.stepper.await_wind(self.hold, stamp_ns)
        return self.hold.held()

    def publish(self, stamp_ns: int, t: float, row: np.ndarray, wind: np.ndarray) -> None:
        """joint_states and thrust at stamp_ns; the own wind held over the interval ending there on /wind."""
        self._wind_used = wind[:, :3]
        self._state.send(stamp_ns, row)
        if self._own_held is not None and self._own_out is not None:
            self._own_out.send(stamp_ns, self._own_held)
        self._own_held = None

    def clock(self, stamp_ns: int) -> None:
        if self._pub_clock is not None:
            self._pub_clock.send(M.clock_bytes(stamp_ns), stamp_ns)

    def send_status(self, i: int, stamp_ns: int, t: float) -> None:
        """Publish turbine i's status at stamp_ns, sim time t."""
        st, s = self.stepper, self.settings
        wind = (OK, "wind_spec", f"own wind {self.feed.spec}", 0.0) if self.feed.active else self.hold.status(i, self._now(t))
        extra = {**st.status_keys(), "wind_messages": str(self.hold.winds[i].received),
                 "wind_rejected": str(self.hold.winds[i].rejected)}
        level, message, kv = self.diag.status(wind, row=st.row[i], wind_used=self._wind_used[i], t_sim=t,
                                              paused=st.paused, fast=s.fast, extra=extra)
        status = {"level": level, "name": f"{self.get_fully_qualified_name()}{self.ns[i]}: twin",
                  "message": message, "hardware_id": f"{self.turbine_label}{self.ns[i]}", "values": kv}
        self._pub_diag[i].send(M.diagnostics_bytes(stamp_ns, [status]), stamp_ns)

    def ready(self) -> bool:
        w, own = self.settings.wait_subscribers, 1 if self._subs else 0  # own: its /wind subscription matches
        outputs = self._state.js + self._state.th + ([self._pub_clock] if self._pub_clock else [])
        if any(p.get_subscription_count() < w for p in outputs) or any(
                p.get_subscription_count() < w + own for p in (self._own_out.outlets if self._own_out else ())):
            return False
        return not (self.settings.fast and self.settings.lockstep and not self.feed.active and self._subs and (
            any(s.get_publisher_count() < 1 for s in self._subs) or self._pub_clock.get_subscription_count() < 1))

    def closing(self) -> bool:
        return not self.context.ok()

    def _now(self, t_sim: float) -> float:
        """The clock wind ages are measured on: sim time (fast) or the monotonic clock (realtime)."""
        return t_sim if self.settings.fast else time.monotonic()

    # ================================================================= callbacks
    def _wind_cb(self, i: int):
        def cb(msg: Vector3Stamped) -> None:
            if self.feed.active:
                return  # making its own wind (and publishing it on /wind): the topic is not an input now
            v = msg.vector
            with self.stepper.cond:
                if self.settings.fast:
                    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                    if self.hold.offer(i, v.x, v.y, v.z, stamp * 1e-9, stamp):
                        self.stepper.cond.notify_all()
                else:
                    self.hold.offer(i, v.x, v.y, v.z, time.monotonic())
        return cb

    def _wind_changed(self, spec: str, reason: str | None) -> None:
        """The feed's answer to a live `wind_spec`: taken, or the old wind kept and the parameter reverted."""
        if reason is None:
            self.get_logger().info(f"wind_spec {spec!r}: new wind source in use")
            return
        kept = self.feed.spec or "from /wind"
        with self.stepper.cond:
            self.diag.event(f"refused live change: {reason}; kept wind {kept}")
        self.get_logger().error(f"{reason}; keeping wind {kept}")
        RP.revert(self, "wind_spec", spec, self.feed.spec)

    def _on_reset(self, request, response):
        self.stepper.reset()
        response.success, response.message = True, "twin back to its initial state (time continues)"
        return response

    def _on_pause(self, request, response):
        same = self.stepper.pause(request.data) == request.data
        response.success, response.message = True, ("paused" if request.data else "running") + (" (unchanged)" * same)
        return response

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Live changes: turbine values through `Twin.set_params` (the offline rule, all or none), a
        new wind source through the WindFeed (answered now, built off this callback)."""
        try:
            RP.check_declared(self, params)
            changes = RP.changes_of(params, self.turbine_names)
            own = {p.name: p.value for p in params if p.name in NODE_PARAMS}
            spec = own.get("wind_spec", self.feed.spec)
            if spec != self.feed.spec and self.feed.swap.busy:
                raise ParameterError(f"wind_spec {spec!r}: another wind source is still being built; try again")
            with self.stepper.cond:
                if changes:
                    self.stepper.set_params(changes)
                    self._state.refresh(self.twin.params)
                for name in {"wind_max_age_s", "lockstep_timeout_s"} & set(own):
                    setattr(self.settings, name, float(own[name]))
                self.hold.max_age_s = self.settings.wind_max_age_s
            self.feed.request(spec)
        except FurlTwinError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    # ================================================================= lifecycle and introspection
    def start(self) -> None:
        """Start stepping (call once the node is added to an executor)."""
        self.stepper.start()

    def stop(self) -> None:
        """Stop stepping and wait for the step thread."""
        self.stepper.stop()

    def status(self) -> dict[str, Any]:
        """Counters for benchmarks and `furl-twin up`'s summary."""
        c = self.diag.counters()
        return {**self.stepper.status(), "ticks": c["ticks"], "faults": c["faults"], "envelope_rollbacks": c["rollbacks"],
                "refused_changes": c["refused_changes"], "lockstep_timeouts": c["lockstep_timeouts"]}

    def outlets(self) -> list:
        """Every topic this node publishes (messages.Outlet)."""
        return (self._state.js + self._state.th + self._pub_diag + (self._own_out.outlets if self._own_out else [])
                + ([self._pub_clock] if self._pub_clock else []))
