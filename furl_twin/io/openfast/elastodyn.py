"""ElastoDyn: the turbine's structure (its main file, the furl file and the blade structure file).

Derivations (ElastoDyn's own): the shaft axis c1 and the rotor apex rVP, the tail-furl axis tfa,
the blade's mass integrals and flap modes over BldNodes equal elements. Steps of the import
(`turbine`, `tail`, `masses`, `stops_and_friction`, `blade_flap`, `initial_state`) map them onto the
schema; how each value is derived is written next to it in the YAML.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from furl_twin.io.openfast.aerodyn import blade_rows
from furl_twin.io.openfast.deck import OpenFastError, input_file
from furl_twin.io.openfast.mapping import Mapping, rounded
from furl_twin.io.weiofile import InputFile
from furl_twin.model.rotor.modal_blade import MODE_NAMES, BladeModes, mode_shape


def shaft_axis(tilt_rad: float) -> np.ndarray:
    """ElastoDyn's c1 with no shaft skew: (cos tilt, 0, sin tilt) in the nacelle frame."""
    return np.array([math.cos(tilt_rad), 0.0, math.sin(tilt_rad)])


def furl_axis(skew_rad: float, tilt_rad: float) -> np.ndarray:
    """ElastoDyn's tail-furl axis tfa in the nacelle frame (x downwind, y left, z up)."""
    return np.array([math.cos(tilt_rad) * math.cos(skew_rad), math.cos(tilt_rad) * math.sin(skew_rad),
                     math.sin(tilt_rad)])


@dataclass(frozen=True)
class BladeMass:
    """ElastoDyn's blade integrals: mass (kg), first and second mass moment about the apex."""

    mass: float
    first_moment: float
    second_moment: float


def blade_mass(blade_struct: InputFile, tip_radius: float, hub_radius: float, n_nodes: int) -> BladeMass:
    """Blade mass properties integrated as ElastoDyn does (equal elements, midpoint density)."""
    prop = np.asarray(blade_struct.raw("BldProp"), dtype=float)
    blade_struct.need(prop.ndim == 2 and prop.shape[1] >= 4 and prop.shape[0] >= 1,
                      "BldProp must be a table with BlFract, PitchAxis, StrcTwst, BMassDen columns")
    frac, dens = prop[:, 0], prop[:, 3]
    blade_struct.need(bool(np.all(np.diff(frac) > 0)) or frac.size == 1, "BlFract must increase")
    blade_struct.need(bool(np.all(dens >= 0)), "BMassDen must not be negative")
    adj = blade_struct.num("AdjBlMs") if blade_struct.has("AdjBlMs") else 1.0
    length = tip_radius - hub_radius
    dr = length / n_nodes
    r_nodes = (np.arange(n_nodes) + 0.5) * dr
    m_el = adj * np.interp(r_nodes / length, frac, dens) * dr
    r = r_nodes + hub_radius
    return BladeMass(float(m_el.sum()), float((m_el * r).sum()), float((m_el * r * r).sum()))


@dataclass(frozen=True)
class BladeFlap:
    """The blade's first flap mode as a spring-hinged rigid blade (the schema's blade_flap_* fields)."""

    inertia: float  # kg·m², ∫m r² dr about the apex
    frequency: float  # Hz, at rest
    centrifugal: float  # K_cf/M of the mode
    lock_number: float  # 8πρ∫c r³ dr / inertia
    damping_ratio: float  # of critical, at rest
    shape_damping: float = 1.0  # (∫c r φ²/∫m φ²)/(∫c r³/∫m r²)
    shape_gyro: float = 1.0  # ∫m r φ·∫c r² φ/(∫m r²·∫c r φ²)
    shape_load: float = 1.0  # (∫c r² φ)²/(∫c r³·∫c r φ²)
    axis_deg: float = 0.0  # the mode's direction off the shaft axis: BlPitch(1) + mass-weighted StrcTwst
    first_moment: float = 0.0  # kg·m, ∫m r dr about the apex
    shape_gravity: float = 1.0  # ∫m φ·∫c r² φ/(∫m r·∫c r φ²)
    shape_coning: float = 1.0  # (∫c r² φ/∫m φ²)/(∫c r³/∫m r²)·∫c r² φ'/∫c r²


def blade_flap_mode(blade_struct: InputFile, tip_radius: float, hub_radius: float, n_nodes: int,
               chord_r: np.ndarray, chord: np.ndarray, rho: float, pitch_deg: float = 0.0) -> BladeFlap:
    """ElastoDyn's first flap mode (BldFl1Sh polynomial, BMassDen, FlpStff with AdjBlMs, AdjFlSt,
    FlStTunr(1)) integrated over BldNodes equal elements as ElastoDyn does: generalized mass ∫m φ²,
    elastic stiffness ∫EI φ''², centrifugal stiffness ∫N φ'² with the tension N(r) = ∫_r m s ds;
    and the AeroDyn chord (chord at radius chord_r from the apex) for the Lock number. The shape's
    integrals against the hinge's (φ = r) weigh the aerodynamic damping as the Lock number does
    (c r per unit flap velocity) and the rigid 1P load as c r²; ElastoDyn turns the mode shapes
    with the blade pitch and the structural twist, so the mode's axis is pitch_deg (BlPitch) plus
    the φ²-mass-weighted StrcTwst."""
    prop = np.asarray(blade_struct.raw("BldProp"), dtype=float)
    blade_struct.need(prop.ndim == 2 and prop.shape[1] >= 5, "BldProp must have BlFract, PitchAxis, StrcTwst, BMassDen, FlpStff columns")
    frac, dens, ei = prop[:, 0], prop[:, 3], prop[:, 4]
    blade_struct.need(bool(np.all(ei > 0)), "FlpStff must be > 0")
    coef = [blade_struct.num(f"BldFl1Sh({k})") for k in range(2, 7)]
    blade_struct.need(abs(sum(coef) - 1.0) < 1e-3, f"BldFl1Sh(2..6) must sum to 1 (they sum to {sum(coef):.4g})")

    def adj(key):
        return blade_struct.num(key) if blade_struct.has(key) else 1.0

    length = tip_radius - hub_radius
    dr = length / n_nodes
    x = (np.arange(n_nodes) + 0.5) / n_nodes
    m_el = adj("AdjBlMs") * np.interp(x, frac, dens) * dr
    ei_el = adj("AdjFlSt") * np.interp(x, frac, ei)
    phi, d1, d2 = mode_shape(coef, x, length)
    r = hub_radius + x * length
    mass = float((m_el * phi * phi).sum())
    k_el = adj("FlStTunr(1)") * float((ei_el * d2 * d2).sum() * dr)
    tension = np.cumsum((m_el * r)[::-1])[::-1] - 0.5 * m_el * r
    k_cf = float((tension * d1 * d1).sum() * dr)
    inertia = float((m_el * r * r).sum())
    c_el = np.interp(r, chord_r, chord)
    lock = 8.0 * math.pi * rho * float((c_el * r ** 3).sum() * dr) / inertia
    zeta = blade_struct.num("BldFlDmp(1)") / 100.0
    blade_struct.need(mass > 0.0 and inertia > 0.0, "the blade has no mass")
    cr = c_el * r
    c_phi2, c_r3, c_r2phi = float((cr * phi * phi).sum()), float((cr * r * r).sum()), float((cr * r * phi).sum())
    gyro = float((m_el * r * phi).sum())
    twist = float((m_el * phi * phi * np.interp(x, frac, prop[:, 2])).sum()) / mass
    first = float((m_el * r).sum())
    return BladeFlap(inertia, math.sqrt(k_el / mass) / (2.0 * math.pi), k_cf / mass, lock, zeta,
                     (c_phi2 / mass) / (c_r3 / inertia), gyro * c_r2phi / (inertia * c_phi2),
                     c_r2phi * c_r2phi / (c_r3 * c_phi2), pitch_deg + twist, first,
                     float((m_el * phi).sum()) * c_r2phi / (first * c_phi2),
                     (c_r2phi / mass) / (c_r3 / inertia) * float((cr * r * d1).sum()) / float((cr * r).sum()))


def blade_modes(blade_struct: InputFile, tip_radius: float, hub_radius: float, n_nodes: int) -> BladeModes:
    """The ElastoDyn blade's three modes (BldFl1Sh, BldFl2Sh, BldEdgSh with BldFlDmp, BldEdDmp,
    FlStTunr) and distributed mass and stiffness (BMassDen, FlpStff, EdgStff with AdjBlMs, AdjFlSt,
    AdjEdSt) on BldNodes equal elements, as ElastoDyn integrates them."""
    prop = np.asarray(blade_struct.raw("BldProp"), dtype=float)
    blade_struct.need(prop.ndim == 2 and prop.shape[1] >= 6,
                      "BldProp must have BlFract, PitchAxis, StrcTwst, BMassDen, FlpStff, EdgStff columns")
    frac = prop[:, 0]
    blade_struct.need(bool(np.all(prop[:, 4:6] > 0)), "FlpStff and EdgStff must be > 0")

    def num(key, default=1.0):
        return blade_struct.num(key) if blade_struct.has(key) else default

    coefficients = {}
    for name, key in zip(MODE_NAMES, ("BldFl1Sh", "BldFl2Sh", "BldEdgSh")):
        c = tuple(blade_struct.num(f"{key}({k})") for k in range(2, 7))
        blade_struct.need(abs(sum(c) - 1.0) < 1e-3, f"{key}(2..6) must sum to 1 (they sum to {sum(c):.4g})")
        coefficients[name] = c
    length = tip_radius - hub_radius
    x = (np.arange(n_nodes) + 0.5) / n_nodes
    return BladeModes(
        hub_radius, length, hub_radius + x * length, num("AdjBlMs") * np.interp(x, frac, prop[:, 3]) * length / n_nodes,
        num("AdjFlSt") * np.interp(x, frac, prop[:, 4]), num("AdjEdSt") * np.interp(x, frac, prop[:, 5]),
        coefficients, {"flap1": "flap", "flap2": "flap", "edge": "edge"},
        {"flap1": num("BldFlDmp(1)", 0.0) / 100.0, "flap2": num("BldFlDmp(2)", 0.0) / 100.0,
         "edge": num("BldEdDmp(1)", 0.0) / 100.0},
        {"flap1": num("FlStTunr(1)"), "flap2": num("FlStTunr(2)"), "edge": 1.0})


def read_blade_modes(path, tip_radius: float, hub_radius: float, n_nodes: int) -> BladeModes:
    """`blade_modes` of the ElastoDyn blade file at `path` (OpenFastError naming the file and key)."""
    return blade_modes(input_file(Path(path), "ElastoDyn blade file"), tip_radius, hub_radius, n_nodes)


# ------------------------------------------------------------------------------ import steps
def check(m: Mapping) -> None:
    """Refuse what the twin does not model: fixed yaw or furl, rotor furling, shaft skew, a furl
    spring, more than one pitch."""
    ed, fu = m.deck.ed, m.deck.furl
    ed.need(ed.flag("YawDOF"), "YawDOF is False: the twin's yaw is always free")
    fu.need(fu.flag("TFrlDOF"), "TFrlDOF is False: the twin's tail always furls")
    fu.need(not fu.flag("RFrlDOF"), "RFrlDOF is True: rotor furling is not modelled")
    fu.need(fu.num("RFrlMass") == 0.0 and fu.num("RFrlIner") == 0.0,
            "RFrlMass/RFrlIner must be 0 (no structure furls with the rotor in the twin)")
    fu.need(fu.num("ShftSkew") == 0.0, "ShftSkew must be 0 (the twin's shaft has tilt only)")
    fu.need(int(fu.num("TFrlMod")) == 1, "TFrlMod must be 1 (standard tail-furl spring/damper/stops)")
    fu.need(fu.num("TFrlSpr") == 0.0, "TFrlSpr must be 0 (the twin has stops but no linear furl spring)")
    nbl = int(ed.num("NumBl"))
    ed.need(nbl == ed.num("NumBl") and 1 <= nbl <= 10, f"NumBl {ed.num('NumBl'):g} must be a whole number 1..10")
    pitches = [ed.num(f"BlPitch({i})") for i in range(1, min(nbl, 3) + 1)]
    ed.need(max(pitches) - min(pitches) < 1e-9, f"blade pitches differ ({pitches}); the twin has one pitch")
    m.n_blades, m.pitch_deg = nbl, pitches[0]


def turbine(m: Mapping) -> None:
    """Geometry of the points parametrization: rotor apex, hub height, shaft tilt."""
    d, v, c = m.deck, m.values, m.comments
    ed, fu, fst = d.ed, d.furl, d.fst
    edn, fun = ed.path.name, fu.path.name
    m.tilt = math.radians(ed.num("ShftTilt"))
    m.shaft = shaft_axis(m.tilt)
    overhang, twr2shft, yaw2shft = ed.num("OverHang"), ed.num("Twr2Shft"), fu.num("Yaw2Shft")
    apex = m.apex = np.array([0.0, yaw2shft, twr2shft]) + overhang * m.shaft
    m.tip, m.hub = ed.num("TipRad"), ed.num("HubRad")
    m.precone = math.radians(ed.num("PreCone(1)"))
    if m.precone != 0.0:
        m.notes.append(f"PreCone(1) = {math.degrees(m.precone):g} deg is ignored by the twin's BEM")
    v["name"] = "swrt" if "swrt" in fst.path.stem.lower() else fst.path.stem.lower()
    c["name"] = f"from the .fst name {fst.path.name}"
    v["parametrization"] = "points"
    c["parametrization"] = "OpenFAST points and axes in the nacelle frame"
    v["rotor_x"], v["rotor_y"], v["rotor_z"] = rounded(apex[0]), rounded(apex[1]), rounded(apex[2])
    c["rotor_x"] = f"rotor apex: OverHang·cos(ShftTilt) = {overhang:g}·cos({ed.num('ShftTilt'):g}°) ({edn})"
    c["rotor_y"] = f"rotor apex: Yaw2Shft ({fun})"
    c["rotor_z"] = f"rotor apex: Twr2Shft + OverHang·sin(ShftTilt) = {twr2shft:g} + {overhang:g}·sin({ed.num('ShftTilt'):g}°) ({edn})"
    v["hub_height"] = rounded(ed.num("TowerHt") + apex[2])
    c["hub_height"] = f"TowerHt + rotor apex z = {ed.num('TowerHt'):g} + {rounded(apex[2]):g} ({edn})"
    v["shaft_tilt_deg"] = ed.num("ShftTilt")
    c["shaft_tilt_deg"] = f"ShftTilt ({edn}); < 0 lifts the upwind end"
    v["dL4"] = 0.0
    c["dL4"] = "aerodynamic centre at the apex (no precone: the rotor plane passes through it)"


def tail(m: Mapping) -> None:
    """The furl axis and the tail's mass, centre of mass and own inertia about that axis."""
    fu, v, c = m.deck.furl, m.values, m.comments
    fun = fu.path.name
    hinge = fu.vec("TFrlPnt_n")
    v["hinge_x"], v["hinge_y"], v["hinge_z"] = (float(x) for x in hinge)
    for k, axis in (("hinge_x", "x"), ("hinge_y", "y"), ("hinge_z", "z")):
        c[k] = f"TFrlPnt_n {axis} ({fun})"
    v["furl_skew_deg"], v["furl_tilt_deg"] = fu.num("TFrlSkew"), fu.num("TFrlTilt")
    c["furl_skew_deg"] = f"TFrlSkew ({fun})"
    c["furl_tilt_deg"] = f"TFrlTilt ({fun})"
    k_axis = furl_axis(math.radians(v["furl_skew_deg"]), math.radians(v["furl_tilt_deg"]))
    m_boom, m_fin = fu.num("BoomMass"), fu.num("TFinMass")
    boom_cm, fin_cm = fu.vec("BoomCM_n"), fu.vec("TFinCM_n")
    m_tail = m_boom + m_fin
    fu.need(m_tail > 0.0, "BoomMass + TFinMass must be > 0")
    tail_cm = (m_boom * boom_cm + m_fin * fin_cm) / m_tail

    def axis_dist2(p: np.ndarray) -> float:
        r = p - hinge
        return float(r @ r - (r @ k_axis) ** 2)

    j_ot = fu.num("TFrlIner") - m_boom * axis_dist2(boom_cm) - m_fin * axis_dist2(fin_cm)
    fu.need(j_ot >= 0.0, f"TFrlIner {fu.num('TFrlIner'):g} kg·m² is less than the tail masses' own "
            f"{fu.num('TFrlIner') - j_ot:.4g} kg·m² about the tail-furl axis")
    v["tail_cm_x"], v["tail_cm_y"], v["tail_cm_z"] = (rounded(x) for x in tail_cm)
    for k, axis in (("tail_cm_x", "x"), ("tail_cm_y", "y"), ("tail_cm_z", "z")):
        c[k] = f"combined COM of BoomMass at BoomCM_n and TFinMass at TFinCM_n, {axis} ({fun})"
    v["MT"] = m_tail
    c["MT"] = f"BoomMass {m_boom:g} + TFinMass {m_fin:g} ({fun})"
    v["J_ot"] = rounded(j_ot)
    c["J_ot"] = (f"TFrlIner {fu.num('TFrlIner'):g} − Σ m·d² of boom and fin about the tail-furl axis "
                 f"(d_boom = {math.sqrt(axis_dist2(boom_cm)):.4f} m) ({fun})")
    m.derived.update(tail_cm=tail_cm, furl_axis=k_axis)


def masses(m: Mapping) -> None:
    """Rotor inertia about the shaft (blades, hub, generator through the gearbox) and the yawing
    inertia without the tail."""
    d, v, c = m.deck, m.values, m.comments
    ed, edn = d.ed, d.ed.path.name
    nbl, apex = m.n_blades, m.apex
    n_nodes = m.n_nodes = int(ed.num("BldNodes"))
    ed.need(n_nodes >= 1, "BldNodes must be >= 1")
    bm = blade_mass(d.blade_struct, m.tip, m.hub, n_nodes)
    tip_masses = [ed.num(f"TipMass({i})") for i in range(1, min(nbl, 3) + 1)]
    ed.need(all(x == 0.0 for x in tip_masses), "TipMass must be 0 (not modelled)")
    hub_mass, hub_iner, gen_iner = ed.num("HubMass"), ed.num("HubIner"), ed.num("GenIner")
    gb = ed.num("GBRatio")
    ed.need(gb > 0.0, "GBRatio must be > 0")
    polar_blades = nbl * bm.second_moment * math.cos(m.precone) ** 2
    j_rot = hub_iner + polar_blades + gen_iner * gb * gb
    v["J_rot"] = rounded(j_rot)
    c["J_rot"] = (f"HubIner {hub_iner:g} + {nbl} blades × {bm.second_moment:.4g} (ElastoDyn second mass moment) + "
                  f"GenIner {gen_iner:g} × GBRatio² ({edn}, {d.blade_struct.path.name})")
    v["gear_ratio"] = gb
    c["gear_ratio"] = f"GBRatio ({edn})"
    if ed.num("GBoxEff") != 100.0:
        m.notes.append(f"GBoxEff = {ed.num('GBoxEff'):g} % is not modelled (torque passes without loss)")
    hub_cm = apex + ed.num("HubCM") * m.shaft
    st2 = math.sin(m.tilt) ** 2
    j_nac = ed.num("NacYIner")
    j_hub = hub_mass * (hub_cm[0] ** 2 + hub_cm[1] ** 2) + hub_iner * st2
    rotor_mass = nbl * bm.mass
    transverse = 0.5 * polar_blades if nbl >= 3 else polar_blades
    j_blades = rotor_mass * (apex[0] ** 2 + apex[1] ** 2) + transverse * (1.0 - st2) + polar_blades * st2
    j_gy = j_nac + j_hub + j_blades
    v["J_gy"] = rounded(j_gy)
    c["J_gy"] = (f"NacYIner {j_nac:g} + hub {j_hub:.4g} (HubMass at apex+HubCM, HubIner·sin²tilt) + blades "
                 f"{j_blades:.4g} ({nbl}×{bm.mass:.4g} kg at the apex, rotor inertia about the tilted shaft); tail excluded")
    m.derived.update(blade_mass=bm.mass, blade_second_moment=bm.second_moment, apex=apex, hub_cm=hub_cm,
                     j_nacelle=j_nac, j_hub=j_hub, j_blades=j_blades)


def stops_and_friction(m: Mapping) -> None:
    """The tail-furl stops and dampers, the furl and yaw friction (YawDamp from ServoDyn)."""
    d, v, c = m.deck, m.values, m.comments
    ed, fu, sd = d.ed, d.furl, d.sd
    edn, fun, sdn = ed.path.name, fu.path.name, sd.path.name
    v["furl_lower_deg"], v["furl_upper_deg"] = fu.num("TFrlDSSP"), fu.num("TFrlUSSP")
    c["furl_lower_deg"], c["furl_upper_deg"] = f"TFrlDSSP ({fun})", f"TFrlUSSP ({fun})"
    v["k_lower"], v["k_upper"] = fu.num("TFrlDSSpr"), fu.num("TFrlUSSpr")
    c["k_lower"], c["k_upper"] = f"TFrlDSSpr ({fun})", f"TFrlUSSpr ({fun})"
    v["c_lower"], v["c_upper"] = fu.num("TFrlDSDmp"), fu.num("TFrlUSDmp")
    c["c_lower"], c["c_upper"] = f"TFrlDSDmp ({fun})", f"TFrlUSDmp ({fun})"
    v["furl_lower_damper_deg"], v["furl_upper_damper_deg"] = fu.num("TFrlDSDP"), fu.num("TFrlUSDP")
    c["furl_lower_damper_deg"] = f"TFrlDSDP ({fun}): the down-stop damper acts below it"
    c["furl_upper_damper_deg"] = f"TFrlUSDP ({fun}): the up-stop damper acts above it"
    v["furl_preload"] = 0.0
    c["furl_preload"] = "none in OpenFAST's standard tail-furl model"
    v["furl_viscous"] = fu.num("TFrlDmp")
    c["furl_viscous"] = f"TFrlDmp ({fun})"
    v["furl_coulomb"] = 0.0
    c["furl_coulomb"] = "none in OpenFAST's standard tail-furl model"
    frict = int(ed.num("YawFrctMod"))
    yaw_damp = sd.num("YawDamp")
    if frict == 0:
        v["yaw_viscous"] = yaw_damp
        c["yaw_viscous"] = f"YawDamp ({sdn}); YawFrctMod = 0 ({edn})"
        v["yaw_coulomb"] = 0.0
        c["yaw_coulomb"] = f"YawFrctMod = 0 ({edn}): no yaw friction"
    elif frict == 1:
        m_cd, m_cs = ed.num("M_CD"), ed.num("M_CSmax")
        v["yaw_viscous"] = yaw_damp + ed.num("sig_v")
        c["yaw_viscous"] = f"YawDamp ({sdn}) + sig_v ({edn})"
        v["yaw_coulomb"] = m_cd
        c["yaw_coulomb"] = f"M_CD, YawFrctMod = 1 ({edn})"
        if m_cd > 0.0:
            v["static_ratio"] = rounded(min(5.0, max(1.0, m_cs / m_cd)))
            c["static_ratio"] = f"M_CSmax / M_CD ({edn})"
    else:
        raise OpenFastError(f"ElastoDyn file {ed.path}: YawFrctMod = {frict} is not supported (0 or 1)")


def blade_flap(m: Mapping) -> None:
    """skewed_bem: rigid blades, or ElastoDyn's first flap mode as a spring-hinged blade (FlapDOF1;
    both flap modes tabulated where FlapDOF2 and UnsteadyAero's cycle are on)."""
    if m.rotor_aero != "skewed_bem":
        return
    d, v, c = m.deck, m.values, m.comments
    ed, edn = d.ed, d.ed.path.name
    flap_dof = ed.flag("FlapDOF1")
    flap = ("spring_hinge" if flap_dof else "rigid") if m.blade_flap == "auto" else m.blade_flap
    v["blade_flap"] = flap
    c["blade_flap"] = (f"FlapDOF1 = {flap_dof} ({edn}): " + ("the first flap mode as a spring-hinged blade"
                       if flap == "spring_hinge" else "rigid blades")) + ("" if m.blade_flap == "auto" else " (--blade-flap)")
    if flap == "spring_hinge":
        rows = blade_rows(d)
        bf = blade_flap_mode(d.blade_struct, m.tip, m.hub, m.n_nodes, m.hub + rows[:, 0], rows[:, 5], m.rho,
                             ed.num("BlPitch(1)"))
        bsn = d.blade_struct.path.name
        v["blade_flap_inertia"], v["blade_flap_frequency"] = rounded(bf.inertia), rounded(bf.frequency)
        v["blade_flap_centrifugal"], v["blade_lock_number"] = rounded(bf.centrifugal), rounded(bf.lock_number)
        v["blade_flap_damping_ratio"] = rounded(bf.damping_ratio)
        v["blade_flap_shape_damping"], v["blade_flap_shape_gyro"] = rounded(bf.shape_damping), rounded(bf.shape_gyro)
        v["blade_flap_shape_load"], v["blade_flap_axis_deg"] = rounded(bf.shape_load), rounded(bf.axis_deg)
        v["blade_flap_first_moment"], v["blade_flap_shape_gravity"] = rounded(bf.first_moment), rounded(bf.shape_gravity)
        v["blade_flap_coning"], v["blade_flap_shape_coning"] = True, rounded(bf.shape_coning)
        with_ua = v.get("skew_airfoil_loads") == "ua_cycle"
        v["blade_flap_aero_damping"] = "ua" if with_ua else "resolved"
        two_modes = ed.flag("FlapDOF2")
        if two_modes and with_ua:
            # ElastoDyn's blade itself for the steady response: both flap modes, from its own file
            v["blade_flap_static"] = "modes"
            v["blade_modes_file"] = f"{m.data_dir}/elastodyn_blade.dat"
            v["blade_modes_nodes"] = m.n_nodes
            c["blade_flap_static"] = (f"FlapDOF1 = FlapDOF2 = True ({edn}): the steady response of both flap modes, "
                                      "tabulated; the hinge adds what the weight and the yaw rate make")
            c["blade_modes_file"] = f"{bsn}, copied (its BldFl1Sh, BldFl2Sh, BMassDen, FlpStff, BldFlDmp)"
            c["blade_modes_nodes"] = f"BldNodes ({edn})"
        else:
            v["blade_flap_static"] = "hinge"
            c["blade_flap_static"] = (f"FlapDOF2 = {two_modes} ({edn})" if not two_modes else
                                      "the modal tables need UnsteadyAero's cycle (UA_Mod 3)") + ": the hinge's own response"
        c.update({
            "blade_flap_inertia": f"∫m r² dr about the apex, BMassDen ({bsn}), BldNodes elements",
            "blade_flap_frequency": f"first flap mode at rest: ∫EI φ''² / ∫m φ², BldFl1Sh, FlpStff ({bsn})",
            "blade_flap_centrifugal": f"K_cf/M of the same mode shape ({bsn})",
            "blade_lock_number": f"8πρ∫c r³ dr / inertia: BlChord ({d.ad_blade.path.name}), AirDens",
            "blade_flap_damping_ratio": f"BldFlDmp(1) ({bsn}) / 100",
            "blade_flap_aero_damping": ("AeroDyn re-solves every element's induction each step, so the flap rate's "
                                        "damping is the skewed BEM's own, not the frozen-induction Lock number's"
                                        + ("; its elements are loaded by UnsteadyAero, whose lag acts on it too"
                                           if with_ua else "")),
            "blade_flap_shape_damping": f"BldFl1Sh φ, BMassDen ({bsn}), BlChord: (∫c r φ²/∫m φ²)/(∫c r³/∫m r²)",
            "blade_flap_shape_gyro": f"∫m r φ·∫c r² φ/(∫m r²·∫c r φ²) of the same shape ({bsn})",
            "blade_flap_shape_load": f"(∫c r² φ)²/(∫c r³·∫c r φ²) of the same shape ({bsn})",
            "blade_flap_axis_deg": f"BlPitch(1) ({edn}) + φ²-mass-weighted StrcTwst ({bsn}): ElastoDyn turns its modes with them",
            "blade_flap_first_moment": f"∫m r dr about the apex, BMassDen ({bsn}), BldNodes elements",
            "blade_flap_shape_gravity": f"∫m φ·∫c r² φ/(∫m r·∫c r φ²) of the same shape ({bsn})",
            "blade_flap_shape_coning": f"(∫c r² φ/∫m φ²)/(∫c r³/∫m r²)·∫c r² φ'/∫c r² of the same shape ({bsn})",
            "blade_flap_coning": ("ElastoDyn deflects the blades under their thrust and AeroDyn loads the deflected "
                                  "elements, so a coned blade takes the in-plane wind along it"),
        })


def initial_state(m: Mapping) -> None:
    """Gravity and the initial yaw, furl and rotor speed."""
    d, v, c = m.deck, m.values, m.comments
    ed, fu, fst = d.ed, d.furl, d.fst
    edn, fun = ed.path.name, fu.path.name
    v["g"] = fst.num("Gravity")
    c["g"] = f"Gravity ({fst.path.name})"
    v["yaw0_deg"] = ed.num("NacYaw")
    c["yaw0_deg"] = f"NacYaw ({edn})"
    v["furl0_deg"] = fu.num("TailFurl")
    c["furl0_deg"] = f"TailFurl ({fun})"
    v["rpm0"] = ed.num("RotSpeed")
    c["rpm0"] = f"RotSpeed ({edn})"
