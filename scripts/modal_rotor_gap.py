"""What separates the twin's flapping blades from OpenFAST's at its furling states: ElastoDyn's
blade modes as a reference (docs/validation.md, appendix F).

At each OpenFAST v5 steady state (reference/swrt/openfast_v5_furling: its yaw, rotor speed and
wind), the yaw moment the rotor must make there (minus the twin's fin's) is set beside the twin's
(config/swrt.yaml, its spring-hinge blade) and beside the periodic state of the SWRT deck's own
ElastoDyn blade modes (furl_twin.model.rotor.modal_blade: flap 1, flap 2 and the edge mode, pitched
with the blade, its weight on them, the skewed BEM's elements at their deflected slope and
velocity, loaded by UnsteadyAero through the revolution at AeroDyn's 1 ms, AeroDyn's tip node). Then
the reference is split by mode and harmonic, and the hinge against the one-mode reference piece by
piece (the blade's weight, the mode's pitch). Prints markdown tables; ≈ 1 min (the twin's tables
from the disk cache).

    python scripts/modal_rotor_gap.py
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))
sys.path.insert(0, str(REPO))

from rotor_torque_gap import RPM, RTEST, setup, shaft_wind  # noqa: E402
from validate_furling import SPEEDS, openfast_steady  # noqa: E402

FLAPS = ("flap1", "flap2")
ALL = ("flap1", "flap2", "edge")


class Reference:
    """The deck's rotor and modes, and the twin's yaw-moment bookkeeping at OpenFAST's states."""

    def __init__(self):
        from furl_twin.io.config import load_config
        from furl_twin.io.openfast import blade_modes, read_deck
        from furl_twin.model import geometry

        self.v, self.blade, self.opt, self.pitch, self.ua, self.frame, self.a_s = setup()
        deck = read_deck(RTEST / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst")
        self.modes = blade_modes(deck.blade_struct, deck.ed.num("TipRad"), deck.ed.num("HubRad"),
                                 int(deck.ed.num("BldNodes")))
        self.axis = math.radians(self.v["blade_flap_axis_deg"])
        g = geometry.from_values(self.v)
        self.rc, self.ax = np.asarray(g.rotor_center), np.asarray(g.rotor_axis)
        self.gravity = self.frame @ np.array([0.0, 0.0, -self.v["g"]])
        self.spec = load_config(REPO / "config" / "swrt.yaml")

    def state(self, v: int):
        of = openfast_steady(v)
        return of, shaft_wind(self.frame, of["yaw"], (float(v), 0.0, 0.0)), of["rpm"] / RPM

    def twin(self, v: int, spec=None, hinge: bool = False) -> dict[str, float]:
        """The twin's yaw moments (N·m) at OpenFAST's state of wind v: rotor, fin, generator torque;
        hinge: its steady response the spring hinge's (blade_flap_static 'hinge'), not the modal tables'."""
        from furl_twin.model.rotor import spring_hinge
        from furl_twin.sim.twin import OUT_NAMES, Twin

        of = openfast_steady(v)
        x = np.array([[math.radians(of["yaw"]), math.radians(of["furl"]), 0.0, 0.0, of["rpm"] / RPM, 0.0]])
        tw = Twin(spec or self.spec)
        if hinge:
            tw.params[:, spring_hinge.STATIC] = 0.0  # the same tables hold the hinge's rows
        a = dict(zip(OUT_NAMES[6:], tw.derivatives(x, np.array([[float(v), 0.0, 0.0]]))[1][0]))
        return {"rotor": float(a["yaw_moment_rotor"]), "needed": -float(a["yaw_moment_vane"]),
                "generator": float(a["generator_torque"])}

    def yaw_moment(self, force, moment, generator: float) -> float:
        """The twin's rotor yaw moment of a hub load (shaft frame, about the apex): the force at the apex,
        the in-plane moment, the generator's reaction on the tilted shaft (disk.yaw_terms)."""
        f, m = self.frame.T @ force, self.frame.T @ moment
        m_ip = m - (m @ self.ax) * self.ax
        return float(self.rc[0] * f[1] - self.rc[1] * f[0] + m_ip[2] + self.ax[2] * generator)

    def periodic(self, v: int, names, linear=False, harmonics=2, rigid=False, axis=None, weight=True):
        _, wind, omega = self.state(v)
        return self.periodic_at(wind, omega, names, linear, harmonics, rigid, axis, weight)

    def periodic_at(self, wind, omega: float, names, linear=True, harmonics=1, rigid=False, axis=None, weight=True):
        """The modes' periodic state at shaft-frame wind `wind` and rotor speed Ω (rad/s)."""
        from furl_twin.model.rotor import modal_blade as mr

        system = mr.modal_system(self.modes, names, self.axis if axis is None else axis, self.blade.r)
        res = mr.periodic_rotor(self.blade, system, wind, omega, self.gravity if weight else np.zeros(3), self.pitch,
                                self.v["rho"], self.opt, self.v["skew_redistribution_factor"], True, None, 72,
                                harmonics, linear=linear, rigid=rigid, unsteady=(self.ua, self.a_s, self.v["ua_time_step"]))
        return res


def main() -> int:
    ref = Reference()
    twin = {v: ref.twin(v, hinge=True) for v in SPEEDS}
    modal = {v: ref.twin(v) for v in SPEEDS}

    def moment(v, res):
        return ref.yaw_moment(res.force, res.moment, twin[v]["generator"])

    print("## The rotor's yaw moment (N·m) at OpenFAST's steady states: OpenFAST's, the twin's, ElastoDyn's modes\n")
    print("| wind (m/s) | needed (OpenFAST) | twin, spring hinge | twin, modal tables (config/swrt.yaml) | modes: rigid | "
          "flap 1 | flaps 1 + 2 | flaps 1 + 2, edge | flaps 1 + 2, linear |")
    print("|---|---|---|---|---|---|---|---|---|")
    split = {}
    for v in SPEEDS:
        cells = [moment(v, ref.periodic(v, ("flap1",), rigid=True))]
        cells += [moment(v, ref.periodic(v, names)) for names in (("flap1",), FLAPS, ALL)]
        lin = ref.periodic(v, FLAPS, linear=True, harmonics=1)
        cells.append(moment(v, lin))
        split[v] = lin
        print(f"| {v} | {twin[v]['needed']:+.1f} | {twin[v]['rotor']:+.1f} | {modal[v]['rotor']:+.1f} | "
              + " | ".join(f"{c:+.1f}" for c in cells) + " |")

    print("\n## Flaps 1 + 2 (linear, one harmonic), split by mode and harmonic: the hub's yaw moment (N·m) "
          "each part of the deflection makes\n")
    print("| wind (m/s) | flap 1 mean (coning) | flap 1 1P | flap 2 mean | flap 2 1P | tip deflection flap 1 / flap 2: "
          "mean, 1P (mm) |")
    print("|---|---|---|---|---|---|")
    from furl_twin.model.rotor import modal_blade as mr

    system = mr.modal_system(ref.modes, FLAPS, ref.axis, ref.blade.r)
    for v in SPEEDS:
        lin = split[v]
        _, wind, omega = ref.state(v)
        x = lin.harmonics

        def hub(y):
            return mr.hub_loads(ref.blade, system, wind, omega, y, ref.pitch, ref.v["rho"], ref.opt,
                                ref.v["skew_redistribution_factor"], True,
                                unsteady=(ref.ua, ref.a_s, ref.v["ua_time_step"]))

        parts = []
        for i in range(2):
            for cols in ((0,), (1, 2)):
                y = np.zeros_like(x)
                y[i, list(cols)] = x[i, list(cols)]
                parts.append(ref.yaw_moment(*hub(0.5 * y), twin[v]["generator"])
                             - ref.yaw_moment(*hub(-0.5 * y), twin[v]["generator"]))
        defl = " / ".join(f"{1e3 * x[i, 0]:+.1f}, {1e3 * math.hypot(x[i, 1], x[i, 2]):.1f}" for i in range(2))
        print(f"| {v} | " + " | ".join(f"{p:+.1f}" for p in parts) + f" | {defl} |")

    print("\n## The spring hinge against the one-mode reference (linear, one harmonic), piece by piece (N·m)\n")
    print("| wind (m/s) | mode along the shaft (ϑ = 0): hinge / mode 1 | the pitch's share (ϑ = 11.44° less ϑ = 0): "
          "hinge / mode 1 | of it the weight's: hinge / mode 1 |")
    print("|---|---|---|---|")
    flat, weightless = ref.spec.with_values(blade_flap_axis_deg=0.0), ref.spec.with_values(blade_flap_first_moment=0.0)
    for v in SPEEDS:
        h_full, h_flat, h_nog = (twin[v]["rotor"], ref.twin(v, flat, hinge=True)["rotor"],
                                 ref.twin(v, weightless, hinge=True)["rotor"])
        m_full = moment(v, ref.periodic(v, ("flap1",), linear=True, harmonics=1))
        m_flat = moment(v, ref.periodic(v, ("flap1",), linear=True, harmonics=1, axis=0.0))
        m_nog = moment(v, ref.periodic(v, ("flap1",), linear=True, harmonics=1, weight=False))
        print(f"| {v} | {h_flat:+.1f} / {m_flat:+.1f} | {h_full - h_flat:+.1f} / {m_full - m_flat:+.1f} | "
              f"{h_full - h_nog:+.1f} / {m_full - m_nog:+.1f} |")

    print("\n## Against AeroDyn's own in-plane hub yaw moment over EDG01's quasi-steady samples (N·m; the modes "
          "linear, one harmonic, with the twin's yaw-rate part added)\n")
    print("| rotor | samples | mean (model − AeroDyn) | rms |")
    print("|---|---|---|---|")
    for row in edg01_rows(ref):
        print(row)
    return 0


def edg01_rows(ref) -> list[str]:
    """The hinge and the modes against AeroDyn's hub yaw moment (analysis.hub_moments.quasi_steady_samples)."""
    from furl_twin.analysis import hub_moments
    from furl_twin.io.openfast import read_output

    out = read_output(RTEST / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")
    samples = hub_moments.quasi_steady_samples(ref.spec, out)
    of = np.array([s["openfast"] for s in samples])
    models = {"twin, modal tables (config/swrt.yaml)": np.array([s["twin"] for s in samples])}
    for label, names in (("flap 1", ("flap1",)), ("flaps 1 + 2", FLAPS)):
        made = []
        for s in samples:
            res = ref.periodic_at(shaft_wind(ref.frame, math.degrees(s["yaw"]), s["wind"]), s["rotor_speed"], names)
            m = ref.frame.T @ res.moment
            made.append(float((m - (m @ ref.ax) * ref.ax)[2]) + s["twin_rate_part"])
        models[label] = np.array(made)
    return [f"| {k} | {of.size} | {np.mean(m - of):+.1f} | {np.sqrt(np.mean((m - of) ** 2)):.1f} |" for k, m in models.items()]


if __name__ == "__main__":
    sys.exit(main())
