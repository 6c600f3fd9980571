"""The twin: a batch of turbines, their state, and the one step API (`Twin.advance`).

The ROS node, the offline runner, the sweeps and the comparison all drive the physics through
`advance`; nothing else integrates the equations of motion.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
from numba import get_num_threads

from furl_twin import schema
from furl_twin.errors import ConfigError, ParameterError
from furl_twin.model import geometry, params as P, tables
from furl_twin.model.component import Component
from furl_twin.model.dynamics import lagrange as L
from furl_twin.sim import integrator
from furl_twin.sim.envelope import PENETRATION_DEG, Envelope


@dataclass(frozen=True)
class TurbineSpec:
    """Everything the model needs: validated values and the tables built from the config's files.

    `rotor` holds non-dimensional BEM tables on a uniform tip-speed-ratio grid (tsr, ct, cq, a);
    `vane` the vane polar on a uniform angle grid over [−π, π] (alpha, cl, cd). The chosen models'
    own tables (furl_twin.io.tables, one set per Component.table_sets), empty when none needs them:
    `gen_*` the generator-side (speed rad/s, torque N·m) table; `skew_*` the skewed-BEM hub-load
    tables (skew_bem.SkewTables: tsr and skew grids, coef[c, skew, tsr] or coef[c, tip Mach, skew,
    tsr] in model.tables' row order, the tip Mach numbers). Each model puts its own into the
    kernel's tables (Component.kernel_tables).
    """

    values: dict[str, Any]
    rotor_tsr: np.ndarray
    rotor_ct: np.ndarray
    rotor_cq: np.ndarray
    rotor_a: np.ndarray
    vane_alpha: np.ndarray
    vane_cl: np.ndarray
    vane_cd: np.ndarray
    gen_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gen_torque: np.ndarray = field(default_factory=lambda: np.zeros(0))
    source: str = ""
    skew_tsr: np.ndarray = field(default_factory=lambda: np.zeros(0))
    skew_chi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    skew_coef: np.ndarray = field(default_factory=lambda: np.zeros((9, 0, 0)))
    skew_mach: np.ndarray = field(default_factory=lambda: np.zeros(1))

    def with_values(self, **changes) -> "TurbineSpec":
        """A copy with some values changed (validated); fields that feed the tables need a rebuilt spec."""
        for name, value in changes.items():
            if schema.field(name).tables and value != self.values.get(name):
                raise ConfigError(f"{name}: feeds the start-up tables; rebuild the spec "
                                  f"(furl_twin.io.tables.build_spec or load_config(path, {name}=...))")
        return replace(self, values=schema.validate_values({**self.values, **changes}, given=changes))


OUT_NAMES = L.OUT_NAMES  # state then loads, declared once in the kernel module


@dataclass
class Outputs:
    """Samples at the end of each interval: `data[:, j, c]` for turbine j and column c (OUT_NAMES)."""

    t: np.ndarray  # (steps,) s
    data: np.ndarray  # (steps, n, NOUT)
    wind: np.ndarray  # (steps, n, 2) horizontal ENU m/s held over each interval
    wind_z: np.ndarray | None = None  # (steps, n) vertical m/s (up) held over each interval

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            i = OUT_NAMES.index(name)
        except ValueError:
            raise AttributeError(name) from None
        return self.data[:, :, i]


#: wind channels Twin.advance takes: horizontal ENU, with the vertical, or a linear field about the
#: hub point (its velocity, then ∂(u, v, w)/∂x, /∂y, /∂z: wind.base.FIELD_CHANNELS)
WIND_CHANNELS = (2, 3, 12)


def _wind3(wind, n: int) -> np.ndarray | None:
    """(steps, n, 3) C-contiguous wind from (steps, 2|3) or (steps, n, 2|3), (steps, n, 12) from a
    linear field's (steps, [n,] 12) (its first 3 if it has no gradient: the uniform path, the same
    bits); None if misshapen."""
    w = np.asarray(wind, dtype=float)
    if w.ndim == 2 and w.shape[1] in WIND_CHANNELS:
        w = w[:, None, :]
    if w.ndim != 3 or w.shape[1] not in (1, n) or w.shape[2] not in WIND_CHANNELS:
        return None
    field = w.shape[2] == 12 and bool(np.any(w[..., 3:]))  # a field with no gradient is a uniform wind
    out = np.zeros((w.shape[0], n, 12 if field else 3))
    out[..., :min(w.shape[2], out.shape[2])] = w[..., :out.shape[2]]
    return out


def _ctv(spec: TurbineSpec) -> np.ndarray:
    """2 C_T − λ dC_T/dλ on the TSR grid: ∂T/∂V at constant rotor speed is ½ρπR²V times this."""
    ct = np.asarray(spec.rotor_ct, dtype=float)
    return 2.0 * ct - np.asarray(spec.rotor_tsr) * np.gradient(ct, spec.rotor_tsr)


MIN_DT = schema.BY_NAME["dt"].lo  # s: the smallest physics step the twin integrates
RK4_MARGIN = 0.5  # fraction of RK4's stability limit the physics step may use
VANE_WIND_REF = 30.0  # m/s: the wind at which the envelope resolves the aerodynamic damping of vane and rotor
RK4_REAL_LIMIT = 2.785  # RK4's stability limit h·|λ| on the negative real axis


def _rk4_radius_table(n: int = 721) -> tuple[np.ndarray, np.ndarray]:
    """RK4's stability limit |z| along rays z = r e^{iθ}, θ over [π/2, π] (first r with |R(z)| > 1)."""
    theta = np.linspace(0.5 * math.pi, math.pi, n)
    r = np.linspace(0.0, 3.0, 6001)[1:]
    z = r[None, :] * np.exp(1j * theta)[:, None]
    bad = np.abs(1.0 + z + z * z / 2.0 + z ** 3 / 6.0 + z ** 4 / 24.0) > 1.0 + 1e-9
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), r.size)
    return theta, r[np.maximum(first - 1, 0)]


_RK4_THETA, _RK4_RADIUS = _rk4_radius_table()


def _rk4_limits(m_inv: np.ndarray, damping: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """Largest h for which RK4 is stable on q'' = -M⁻¹(C q' + K q), for stacks (k, 2, 2) of the three
    matrices: every eigenvalue λ times h inside RK4's stability region |1 + z + z²/2 + z³/6 + z⁴/24| <= 1
    (inf where nothing limits it)."""
    k = m_inv.shape[0]
    a = np.zeros((k, 4, 4))
    a[:, 0, 2] = a[:, 1, 3] = 1.0
    a[:, 2:, :2] = -m_inv @ stiffness
    a[:, 2:, 2:] = -m_inv @ damping
    lam = np.linalg.eigvals(a)
    size = np.abs(lam)
    theta = np.angle(np.minimum(lam.real, 0.0) + 1j * np.abs(lam.imag))
    with np.errstate(divide="ignore"):
        h = np.where(size > 1e-12, np.interp(theta, _RK4_THETA, _RK4_RADIUS) / np.maximum(size, 1e-300), np.inf)
    return h.min(axis=1)


class Twin:
    """A batch of `n` turbines of one spec; per-turbine value overrides allowed (sweeps, fleets)."""

    def __init__(self, spec: TurbineSpec, n: int = 1, overrides: Sequence[dict] | None = None):
        self.spec = spec
        self.n = int(n)
        if overrides is not None and len(overrides) != self.n:
            raise ConfigError(f"overrides: {len(overrides)} given for {self.n} turbines")
        for o in overrides or ():
            for name in o:
                if schema.field(name).tables and o[name] != spec.values.get(name):
                    raise ConfigError(f"{name}: feeds the start-up tables, so it cannot differ within one batch "
                                      "(build a spec per value: furl_twin.io.tables.build_spec or load_config)")
        self.values = [schema.validate_values({**spec.values, **(overrides[j] if overrides else {})},
                                              given=overrides[j] if overrides else ())
                       for j in range(self.n)]
        da = tables.uniform_step(spec.vane_alpha, "vane polar")
        dtsr = tables.uniform_step(spec.rotor_tsr, "rotor tables")
        rows = {tables.VANE_CL: spec.vane_cl, tables.VANE_CD: spec.vane_cd, tables.CT: spec.rotor_ct,
                tables.CQ: spec.rotor_cq, tables.AIND: spec.rotor_a, tables.CTV: _ctv(spec)}
        # each chosen model's own tables: its rows of the kernel's tables and the grids it reads them on
        self._slots: dict[Component, dict[int, float]] = {}
        for c in dict.fromkeys(c for v in self.values for c in schema.models(v)):
            if c.kernel_tables is not None:
                own, self._slots[c] = c.kernel_tables(spec.values, spec)
                rows.update(own)
        self._T = tables.stack(rows)
        self._grids = (float(spec.vane_alpha[0]), da, float(spec.vane_alpha.size),
                       float(spec.rotor_tsr[0]), dtsr, float(spec.rotor_tsr.size))
        self.params = np.empty((self.n, P.NP))
        dts = []
        for j, v in enumerate(self.values):
            g = geometry.from_values(v)
            self.params[j] = self._pack(v, g, v["dt"])
            dts.append(self.check_envelope(v, self.params[j], g))
        self.dt = min(dts)
        self.params[:, P.DT] = self.dt
        self.x = np.zeros((self.n, L.NX))
        self.t = 0.0
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _pack(self, v: dict, g: geometry.Geometry, dt: float) -> np.ndarray:
        """The parameter row of values `v`: params.pack, then the grids of the chosen models' own tables."""
        row = P.pack(v, g, dt, self._grids)
        for c in schema.models(v):
            for slot, x in self._slots.get(c, {}).items():
                row[slot] = x
        return row

    def stable_dt(self, v: dict, row: np.ndarray | None = None, g: geometry.Geometry | None = None) -> float:
        """The configured step, reduced so the stiffest stop and its damper stay well resolved and the
        linearised yaw/furl dynamics (viscous friction, stop springs and dampers against the coupled
        inertias, the chosen models' damping) stay inside RK4's stability region with a margin (RK4_MARGIN)."""
        g = geometry.from_values(v) if g is None else g
        j2 = v["MT"] * g.tail_radius() ** 2 + v["J_ot"]
        k = max(v["k_lower"], v["k_upper"], 1e-9)
        c = max(v["c_lower"], v["c_upper"], v["furl_viscous"], 1e-9)
        limits = self._stability_limits(v, g, row)
        return min(v["dt"], 0.5 / math.sqrt(k / j2), 1.5 * j2 / c, RK4_MARGIN * min(limits.values()))

    def _stability_limits(self, v: dict, g, row: np.ndarray | None = None) -> dict[str, float]:
        """Largest stable RK4 step (s) of the yaw damping alone, the furl damping and stops alone, and both,
        over the furl range and at either stop; of the vane's aerodynamic damping; of a rotor-speed DOF."""
        if row is None:
            row = self._pack(v, g, v["dt"])
        furl = [math.radians(deg) for deg in np.linspace(v["furl_lower_deg"], v["furl_upper_deg"], 5)]
        m_inv = []
        for psi in furl:
            j1, j2, j3 = L.mass_terms(row, psi)[:3]
            m_inv.append(np.linalg.inv(np.array([[j1, j3], [j3, j2]])))
        b1, b2 = v["yaw_viscous"] + sum(d for d, _, _ in self._yaw_damping(v, g)), v["furl_viscous"]
        cases = {"yaw": [((b1, 0.0), 0.0)],
                 "furl": [((0.0, b2 + v["c_lower"]), v["k_lower"]), ((0.0, b2 + v["c_upper"]), v["k_upper"])],
                 "both": [((b1, b2 + v["c_lower"]), v["k_lower"]), ((b1, b2 + v["c_upper"]), v["k_upper"])]}
        flat = [(name, c, kk) for name, rows in cases.items() for c, kk in rows]
        mi = np.array([m for m in m_inv for _ in flat])
        damp = np.array([np.diag(c) for _ in m_inv for _, c, _ in flat])
        stiff = np.array([np.diag((0.0, kk)) for _ in m_inv for _, _, kk in flat])
        h = _rk4_limits(mi, damp, stiff).reshape(len(m_inv), len(flat)).min(axis=0)
        out = {name: math.inf for name in cases}
        for (name, _, _), hk in zip(flat, h):
            out[name] = min(out[name], float(hk))
        vane = sum((c.aero_damping(v, g, VANE_WIND_REF, furl) for c in schema.models(v) if c.aero_damping),
                   np.zeros((len(furl), 2, 2)))
        out["vane"] = float(_rk4_limits(np.array(m_inv), vane, np.zeros((len(m_inv), 2, 2))).min())
        rotor = self._rotor_speed(v)
        out["rotor"] = RK4_REAL_LIMIT * rotor[0] / rotor[1] if rotor is not None and rotor[1] > 0.0 else math.inf
        return out

    def _rotor_speed(self, v: dict) -> tuple[float, float, str] | None:
        """(inertia kg·m², largest |∂(Q_aero − Q_gen)/∂Ω| N·m·s/rad at winds up to VANE_WIND_REF, the field
        holding the inertia) of a rotor whose speed is a DOF (its model's speed_damping and the
        generator's torque_slope), None if the chosen rotor-speed model makes it none."""
        models = schema.models(v)
        own = [c.speed_damping(v, self.spec, VANE_WIND_REF) for c in models if c.speed_damping]
        if not own:
            return None
        inertia, aero, name = own[0]
        return inertia, aero + sum(c.torque_slope(v, self.spec) for c in models if c.torque_slope), name

    @staticmethod
    def _yaw_damping(v: dict, g) -> list[tuple[float, str, str]]:
        """The chosen models' largest yaw damping (N·m·s/rad), each with the field to name and what it is."""
        return [c.yaw_damping(v, g) for c in schema.models(v) if c.yaw_damping]

    def check_envelope(self, v: dict, row: np.ndarray | None = None, g: geometry.Geometry | None = None) -> float:
        """The stable step for values `v` (`row`, `g`: their packed parameters and geometry, if at hand), or
        a ConfigError naming what needs a step below MIN_DT."""
        g = geometry.from_values(v) if g is None else g
        need = self.stable_dt(v, row, g)
        if need >= MIN_DT:
            return need
        lim = self._stability_limits(v, g, row)
        furl = (f"furl_viscous = {v['furl_viscous']:g} N·m·s/rad with stop dampers {v['c_lower']:g}/{v['c_upper']:g} "
                f"N·m·s/rad and stop springs {v['k_lower']:g}/{v['k_upper']:g} N·m/rad")
        yaw = max(self._yaw_damping(v, g), default=(0.0, "", ""))
        rotor = self._rotor_speed(v)
        if lim["rotor"] * RK4_MARGIN < MIN_DT:
            name = rotor[2]
            where, what = f"{schema.BY_NAME[name].section}.{name}", (
                f"{name} = {v[name]:g} kg·m² against the rotor's and generator's torque slopes ({rotor[1]:.3g} N·m·s/rad)")
        elif lim["vane"] * RK4_MARGIN < MIN_DT:
            where, what = "vane.vane_area", (f"a vane of {v['vane_area']:g} m² this far from the axes (its aerodynamic "
                                             f"damping at {VANE_WIND_REF:g} m/s against the tail's inertia)")
        elif lim["yaw"] * RK4_MARGIN < MIN_DT and yaw[0] > v["yaw_viscous"]:
            where, what = f"{schema.BY_NAME[yaw[1]].section}.{yaw[1]}", yaw[2]
        elif lim["yaw"] * RK4_MARGIN < MIN_DT:
            where, what = "friction.yaw_viscous", f"yaw_viscous = {v['yaw_viscous']:g} N·m·s/rad"
        elif lim["both"] * RK4_MARGIN < MIN_DT and lim["furl"] * RK4_MARGIN >= MIN_DT:
            where, what = "friction.yaw_viscous", f"yaw_viscous = {v['yaw_viscous']:g} N·m·s/rad together with {furl}"
        else:
            where, what = "friction.furl_viscous", furl
        raise ConfigError(f"{where}: {what} needs a physics step of {need:.3g} s, below the smallest the twin "
                          f"integrates ({MIN_DT:g} s); lower it")

    def reset(self) -> None:
        """Back to the configured initial state at t = 0."""
        self.t = 0.0
        for j, v in enumerate(self.values):
            self.x[j] = 0.0
            self.x[j, 0] = math.radians(v["yaw0_deg"])
            self.x[j, 1] = math.radians(v["furl0_deg"])
            self.x[j, 4] = v["rpm0"] * math.pi / 30.0

    def set_state(self, yaw=None, furl=None, yaw_rate=None, furl_rate=None, rotor_speed=None, index=None) -> None:
        """Overwrite parts of the state (rad, rad/s) of one turbine or all."""
        sel = slice(None) if index is None else index
        for col, val in ((0, yaw), (1, furl), (2, yaw_rate), (3, furl_rate), (4, rotor_speed)):
            if val is not None:
                self.x[sel, col] = val

    def set_params(self, changes: dict[str, Any], index: int | None = None) -> None:
        """Change parameters while running; refuses (ParameterError) and keeps the old values if any is bad:
        invalid values, values needing a shorter physics step than the running one, and stops that would
        leave the furl now beyond them by more than the envelope's penetration margin."""
        targets = range(self.n) if index is None else [index]
        new = {}
        for name in changes:
            try:
                f = schema.field(name)
            except ConfigError as e:
                raise ParameterError(str(e)) from None
            if not f.live:
                raise ParameterError(f"{name}: cannot be changed while the twin runs (restart with a new config)")
        if not changes:
            return
        for j in targets:
            try:
                v = schema.validate_values({**self.values[j], **changes}, given=changes)
                g = geometry.from_values(v)
                row = self._pack(v, g, self.dt)
                need = self.check_envelope(v, row, g)
            except ConfigError as e:
                raise ParameterError(str(e)) from None
            if need < self.dt * (1.0 - 1e-12):
                raise ParameterError(f"{', '.join(sorted(changes))}: needs a physics step of {need * 1e3:.3g} ms, below the "
                                     f"running {self.dt * 1e3:.3g} ms (restart the twin with the new value in its config)")
            if not Envelope.furl_allowed(v, float(self.x[j, 1])):
                raise ParameterError(f"{', '.join(sorted(changes))}: the furl now, {math.degrees(self.x[j, 1]):.3g} deg, "
                                     f"would lie beyond the new stops [{v['furl_lower_deg']:g}, {v['furl_upper_deg']:g}] deg "
                                     f"by more than the {PENETRATION_DEG:g} deg a stop may be penetrated")
            new[j] = (v, row)
        for j, (v, row) in new.items():
            self.values[j] = v
            self.params[j] = row

    # ------------------------------------------------------------------ stepping
    def output_buffer(self, steps: int) -> np.ndarray:
        """A reusable buffer for `advance(..., out=)` (n, steps, columns): no allocation per call."""
        return np.empty((self.n, int(steps), integrator.NOUT))

    def advance(self, wind_xy: np.ndarray, interval: float, parallel: bool | None = None,
                out: np.ndarray | None = None) -> Outputs:
        """Integrate len(wind_xy) intervals; wind_xy (steps, k) for all turbines or (steps, n, k),
        k = 2 (horizontal ENU wind), 3 (with the vertical component, up) or 12 (a linear field about
        the hub point, WindSource.linear_field: the rotor takes it at its centre and across its disk,
        the vane at its own point).

        `out`: optional buffer from `output_buffer(steps)`, filled and viewed by the result."""
        w = _wind3(wind_xy, self.n)
        if w is None:
            raise ValueError(f"wind_xy must be (steps, 2|3|12) or (steps, {self.n}, 2|3|12), got {np.shape(wind_xy)}")
        if not np.all(np.isfinite(w)):
            raise ValueError("wind_xy contains non-finite values")
        nsub = max(1, int(math.ceil(interval / self.dt - 1e-9)))
        if out is None:
            out = np.empty((self.n, w.shape[0], integrator.NOUT))
        elif out.shape != (self.n, w.shape[0], integrator.NOUT) or out.dtype != np.float64 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a float64 C-contiguous buffer of shape {(self.n, w.shape[0], integrator.NOUT)}")
        # threads pay off only for enough work (thread start-up dominates short advances)
        par = (self.n >= 4 and w.shape[0] * self.n >= 50_000) if parallel is None else parallel
        work = np.empty((get_num_threads() if par else 1, integrator.NWORK))
        if par:
            integrator.advance_parallel(self.x, w, float(interval), nsub, self.params, self._T, out, work)
        else:
            integrator.advance_serial(self.x, w, float(interval), nsub, self.params, self._T, out, work)
        t = self.t + interval * np.arange(1, w.shape[0] + 1)
        self.t = float(t[-1]) if t.size else self.t
        return Outputs(t=t, data=out.transpose(1, 0, 2), wind=w[..., :2], wind_z=w[..., 2])

    def warm_up(self) -> None:
        """Load (or compile) the numba kernels now, leaving state and time untouched."""
        x, t = self.x.copy(), self.t
        self.advance(np.zeros((1, 3)), self.dt)
        self.derivatives(self.x, np.zeros((self.n, 3)))
        self.x[:], self.t = x, t

    def derivatives(self, x: np.ndarray, wind_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State derivatives and loads of states x (n, NX) in wind (n, 2|3|12), without stepping."""
        x = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(self.n, L.NX))
        w = np.asarray(wind_xy, dtype=float).reshape(self.n, -1)
        if w.shape[1] not in WIND_CHANNELS:
            raise ValueError(f"wind_xy must be (n, 2|3|12), got {np.shape(wind_xy)}")
        if w.shape[1] == 2:
            w = np.concatenate([w, np.zeros((self.n, 1))], axis=1)
        elif w.shape[1] == 12 and not np.any(w[:, 3:]):  # a field with no gradient is a uniform wind
            w = w[:, :3]
        w = np.ascontiguousarray(w)
        dx, aux = np.empty((self.n, L.NX)), np.empty((self.n, L.NAUX))
        integrator.derivatives(x, w, self.params, self._T, dx, aux)
        return dx, aux

    def loads(self, x: np.ndarray, wind_xy: np.ndarray) -> dict[str, np.ndarray]:
        """The loads of `derivatives` by output name (the load columns of OUT_NAMES), one value per turbine."""
        aux = self.derivatives(x, wind_xy)[1]
        return {name: aux[:, i] for i, name in enumerate(L.AUX_NAMES)}

    def mass_terms(self, furl: float, index: int = 0) -> dict[str, float]:
        """The yaw/furl mass terms of turbine `index` at furl angle `furl` (rad) by name: the inertias
        (kg·m²) about the yaw axis, the furl axis and their coupling, the tail's potential energy (J) and
        its gravity moment dV/dψ (N·m), as the equations of motion use them."""
        j1, j2, j3, _, _, dvdpsi, pot = L.mass_terms(self.params[index], float(furl))
        return {"yaw_inertia": j1, "furl_inertia": j2, "coupling_inertia": j3, "potential": pot,
                "gravity_moment": dvdpsi}

    def energy(self, x: np.ndarray | None = None) -> np.ndarray:
        """Kinetic + potential energy of the yaw/furl system (J) per turbine."""
        x = self.x if x is None else np.asarray(x).reshape(self.n, L.NX)
        e = np.empty(self.n)
        for j in range(self.n):
            j1, j2, j3, _, _, _, pot = L.mass_terms(self.params[j], x[j, 1])
            e[j] = 0.5 * j1 * x[j, 2] ** 2 + j3 * x[j, 2] * x[j, 3] + 0.5 * j2 * x[j, 3] ** 2 + pot
        return e
