"""AeroDyn: the rotor's aerodynamics, its blade and airfoils, and the tail fin.

The fin frame is AeroDyn's EulerConstructZYX(TFinAngles): the file's (skew, tilt, bank) are
rotations about (x, y, z) and the fin axes the columns of R_z(a₃)R_y(a₂)R_x(a₁); the twin's vane
is R_z(vane_skew)R_y(−vane_tilt)R_x(vane_bank), so the import extracts those angles from the same
matrix (for the SWRT (0, −8, 8) gives a chord 8° to the left and 8° up at the trailing edge).
Loads act at TFinRefP_n, area TFinArea, polar TFinAFID; TFinIndMod 0 (the fin sees the free
wind) maps to wake_model 'none', 1 to 'parabolic'.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from furl_twin.io.openfast.deck import Deck, read_deck
from furl_twin.io.openfast.mapping import Mapping, rounded

AERODYN_SKEW_A = 0.06
"""The paper's a that reproduces AeroDyn's skewed-wake yaw moment: OpenFAST's SWRT EDG01 run at its
initial steady state (yaw −16.92°, 11.88 m/s) has a non-rotating hub yaw moment of 52.2 N·m (hub
loads RtAeroMyh/Mzh turned by the azimuth found from the tip-clearance minima) with 967 N of thrust:
a = 52.2 / (R sin 16.92° · 967) = 0.064; the twin's own thrust there (1017 N) gives 0.061."""


def euler_construct_zyx(theta) -> np.ndarray:
    """OpenFAST NWTC_Num EulerConstructZYX: global-to-local matrix of the 3-2-1 sequence, theta = (θx, θy, θz)."""
    cx, sx = math.cos(theta[0]), math.sin(theta[0])
    cy, sy = math.cos(theta[1]), math.sin(theta[1])
    cz, sz = math.cos(theta[2]), math.sin(theta[2])
    return np.array([
        [cy * cz, sz * cy, -sy],
        [sx * sy * cz - sz * cx, sx * sy * sz + cx * cz, sx * cy],
        [sx * sz + sy * cx * cz, -sx * cz + sy * sz * cx, cx * cy],
    ])


def tail_fin_frame(tfin_angles_rad) -> np.ndarray:
    """Fin axes (columns: chord x_tf, normal y_tf, span z_tf) in the nacelle frame, as AeroDyn builds them."""
    return euler_construct_zyx(tfin_angles_rad).T


def vane_angles_from_frame(a: np.ndarray) -> tuple[float, float, float]:
    """(vane_skew, vane_tilt, vane_bank) in rad with R_z(skew)·R_y(−tilt)·R_x(bank) = a (the twin's vane)."""
    skew = math.atan2(a[1, 0], a[0, 0])
    tilt = math.asin(max(-1.0, min(1.0, a[2, 0])))
    bank = math.atan2(a[2, 1], a[2, 2])
    return skew, tilt, bank


def blade_rows(d: Deck) -> np.ndarray:
    """The AeroDyn blade's node table (BlSpn … BlAFID), checked: straight blades, airfoil ids in the list."""
    rows = np.asarray(d.ad_blade.raw("BldAeroNodes"), dtype=float)
    d.ad_blade.need(rows.ndim == 2 and rows.shape[1] >= 7,
                    "BldAeroNodes must have BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID columns")
    d.ad_blade.need(bool(np.all(rows[:, 1] == 0.0) and np.all(rows[:, 2] == 0.0)),
                    "curved or swept blades (BlCrvAC/BlSwpAC != 0) are not supported")
    ids = rows[:, 6]
    d.ad_blade.need(bool(np.all((ids == np.round(ids)) & (ids >= 1) & (ids <= len(d.afnames)))),
                    f"BlAFID must be whole numbers in 1..NumAFfiles = {len(d.afnames)}")
    return rows


def blade_airfoils(d: Deck) -> list[Path]:
    """The airfoil files the blade's nodes use, in AFNames order."""
    ids = sorted({int(i) for i in blade_rows(d)[:, 6]})
    return [d.afnames[i - 1] for i in ids]


def write_blade(d: Deck, dest: Path) -> None:
    """The AeroDyn blade as a furl_twin blade table (r from the rotor centre, airfoils renumbered)."""
    from furl_twin.io.airfoil import write_blade_table

    rows = blade_rows(d)
    ids = sorted({int(i) for i in rows[:, 6]})
    renum = {old: new for new, old in enumerate(ids, 1)}
    hub = d.ed.num("HubRad")
    write_blade_table(
        dest, hub + rows[:, 0], rows[:, 5], np.radians(rows[:, 4]), [renum[int(i)] for i in rows[:, 6]],
        {renum[i]: d.afnames[i - 1].name for i in ids},
        comment=(f"Converted by furl-twin import-openfast from {d.ad_blade.path.name} (AeroDyn v15 blade):\n"
                 f"r = HubRad {hub:g} m ({d.ed.path.name}) + BlSpn; chord = BlChord; twist = BlTwist;\n"
                 f"airfoil ids renumbered from AFNames indices {ids} of {d.ad.path.name}."))


def default_rotor_aero(fst_path) -> str:
    """The rotor model an import chooses for a deck: 'skewed_bem' where AeroDyn's skew model is on
    (Skew_Mod / SkewMod = 1), else 'cos2'."""
    ad = read_deck(fst_path).ad
    key = "Skew_Mod" if ad.has("Skew_Mod") else "SkewMod"
    return "skewed_bem" if ad.has(key) and int(ad.num(key)) == 1 else "cos2"


# ------------------------------------------------------------------------------ import steps
def check(m: Mapping) -> None:
    """Refuse what the twin does not model: a wake other than BEMT, a fin other than polar-based."""
    ad, tf = m.deck.ad, m.deck.tfin
    ad.need(ad.num("Wake_Mod" if ad.has("Wake_Mod") else "WakeMod") == 1, "Wake_Mod must be 1 (BEMT)")
    tfmod = int(tf.num("TFinMod"))
    tf.need(tfmod == 1, f"TFinMod = {tfmod} is not supported (only 1: polar-based)")


def tail_fin(m: Mapping) -> None:
    """The vane: reference point, orientation from AeroDyn's fin frame, area, polar, induction."""
    d, v, c = m.deck, m.values, m.comments
    tf, tfn, adn = d.tfin, d.tfin.path.name, d.ad.path.name
    ref = tf.vec("TFinRefP_n")
    ang = np.radians(tf.vec("TFinAngles"))
    frame = tail_fin_frame(ang)
    skew, vtilt, bank = vane_angles_from_frame(frame)
    v["vane_x"], v["vane_y"], v["vane_z"] = (float(x) for x in ref)
    for k, axis in (("vane_x", "x"), ("vane_y", "y"), ("vane_z", "z")):
        c[k] = f"TFinRefP_n {axis} (loads act there) ({tfn})"
    v["vane_skew_deg"], v["vane_tilt_deg"], v["vane_bank_deg"] = rounded(math.degrees(skew)), rounded(math.degrees(vtilt)), rounded(math.degrees(bank))
    a_txt = ", ".join(f"{x:g}" for x in tf.vec("TFinAngles"))
    c["vane_skew_deg"] = f"chord heading of AeroDyn's fin frame EulerConstructZYX(TFinAngles = {a_txt}) ({tfn})"
    c["vane_tilt_deg"] = "chord elevation (trailing edge up) of the same frame"
    c["vane_bank_deg"] = "rotation of the span about the chord in the same frame"
    v["vane_area"] = tf.num("TFinArea")
    c["vane_area"] = f"TFinArea ({tfn})"
    afid = int(tf.num("TFinAFID"))
    tf.need(1 <= afid <= len(d.afnames), f"TFinAFID {afid} is not in 1..NumAFfiles = {len(d.afnames)}")
    fin_polar = m.fin_polar = d.afnames[afid - 1]
    v["vane_polar"] = f"{m.data_dir}/{fin_polar.name}"
    c["vane_polar"] = f"AFNames({afid}) (TFinAFID), copied ({adn})"
    v["vane_lift_scale"] = 1.0
    c["vane_lift_scale"] = "no calibration: the polar as given"
    ind = int(tf.num("TFinIndMod"))
    tf.need(ind in (0, 1), f"TFinIndMod = {ind} is not 0 or 1")
    v["wake_model"] = "none" if ind == 0 else "parabolic"
    c["wake_model"] = (f"TFinIndMod = {ind} ({tfn}): " +
                       ("the fin sees the free wind, no rotor induction" if ind == 0 else "rotor induction at the fin"))
    m.derived["vane_frame"] = frame


def rotor(m: Mapping) -> None:
    """The rotor: blades, pitch, blade table, the rotor-aerodynamics model and the BEM switches."""
    d, v, c = m.deck, m.values, m.comments
    ed, ad = d.ed, d.ad
    edn, adn, sdn = ed.path.name, ad.path.name, d.sd.path.name
    v["rotor_model"] = "free_speed"
    c["rotor_model"] = f"GenDOF = {ed.flag('GenDOF')} ({edn}): rotor speed is a DOF"
    if not ed.flag("GenDOF"):
        m.notes.append("GenDOF is False in the deck (fixed rotor speed); the twin still lets the rotor speed vary")
    v["n_blades"], v["R"], v["R_hub"] = m.n_blades, m.tip, m.hub
    c["n_blades"], c["R"], c["R_hub"] = f"NumBl ({edn})", f"TipRad ({edn})", f"HubRad ({edn})"
    v["pitch_deg"] = m.pitch_deg
    c["pitch_deg"] = f"BlPitch(1) ({edn}); PCMode = 0 ({sdn}) keeps it fixed"
    v["blade_file"] = f"{m.data_dir}/blade.dat"
    c["blade_file"] = f"{d.ad_blade.path.name}: r = HubRad + BlSpn, chord, twist; airfoils copied"
    skew_key = "Skew_Mod" if ad.has("Skew_Mod") else "SkewMod"
    skew_mod = int(ad.num(skew_key)) if ad.has(skew_key) else 0
    if m.rotor_aero == "skewed_bem":
        v["rotor_aero"] = "skewed_bem"
        c["rotor_aero"] = f"BEM over azimuth in skewed inflow, as AeroDyn ({adn}, {skew_key} = {skew_mod})"
        redistr = ad.num_or_default("SkewRedistr_Mod", 1.0)[0] if ad.has("SkewRedistr_Mod") else 1.0
        k, given = (ad.num_or_default("SkewRedistrFactor", 15.0 * math.pi / 32.0) if ad.has("SkewRedistrFactor")
                    else (15.0 * math.pi / 32.0, False))
        on = skew_mod == 1 and redistr == 1.0
        v["skew_redistribution_factor"] = rounded(k) if on else 0.0
        c["skew_redistribution_factor"] = (f"{skew_key} = {skew_mod}, SkewRedistr_Mod = {redistr:g}, SkewRedistrFactor "
                                           f"{'= ' + format(k, 'g') if given else 'default 15π/32'} ({adn})"
                                           + ("" if on else ": redistribution off"))
    else:
        v["thrust_direction"] = "axis"
        c["thrust_direction"] = "BEM loads are normal to the rotor plane (AeroDyn RotThrust is along the shaft)"
        v["a_shift"] = AERODYN_SKEW_A if skew_mod == 1 else 0.0
        c["a_shift"] = (f"{skew_key} = {skew_mod} ({adn}): " +
                        ("AeroDyn's skewed-wake (Pitt/Peters) yaw moment as the paper's shift, measured on OpenFAST's "
                         "SWRT run (hub yaw moment 52 N·m at −16.9° yaw, 967 N thrust); not in the deck"
                         if skew_mod == 1 else "no skewed-wake model, so no shift of the thrust centre"))
    v["thrust_scale"] = 1.0
    c["thrust_scale"] = "no calibration: BEM as computed"
    bem_opts = {k: ad.flag(k) for k in ("TipLoss", "HubLoss", "TanInd", "AIDrag", "TIDrag")}
    m.derived["bem_options"] = bem_opts
    for key, field in (("TipLoss", "bem_tip_loss"), ("HubLoss", "bem_hub_loss"), ("TanInd", "bem_tangential_induction"),
                       ("AIDrag", "bem_axial_drag"), ("TIDrag", "bem_tangential_drag")):
        v[field] = bool(bem_opts[key])
        c[field] = f"{key} ({adn})"


def air(m: Mapping) -> None:
    """Air density: AeroDyn's, or the .fst's where AeroDyn says default."""
    d, v, c = m.deck, m.values, m.comments
    fst, adn = d.fst, d.ad.path.name
    rho_fst = fst.num("AirDens")
    rho, given = d.ad.num_or_default("AirDens", rho_fst) if d.ad.has("AirDens") else (rho_fst, False)
    v["rho"] = m.rho = rho
    c["rho"] = f"AirDens ({adn})" if given else f"AirDens ({fst.path.name}; AeroDyn says default)"


def skewed_bem(m: Mapping) -> None:
    """skewed_bem: the airfoil loads (polars or UnsteadyAero's cycle), its time step, the end
    nodes and the speed of sound."""
    if m.rotor_aero != "skewed_bem":
        return
    d, v, c = m.deck, m.values, m.comments
    ad, fst, adn = d.ad, d.fst, d.ad.path.name
    ua_key = "UA_Mod" if ad.has("UA_Mod") else "UAMod"
    ua_mod = int(ad.num(ua_key)) if ad.has(ua_key) else 0
    flookup = ad.flag("FLookup") if ad.has("FLookup") else True
    v["skew_airfoil_loads"] = "ua_cycle" if ua_mod == 3 and flookup else "table"
    c["skew_airfoil_loads"] = (f"{ua_key} = {ua_mod}, FLookup = {flookup} ({adn}): " + (
        "AeroDyn loads the elements with UnsteadyAero (Minnema/Pierce), run through the revolution at DTAero"
        if ua_mod == 3 and flookup else "the polars" if ua_mod == 0 else "that model is not modelled: the polars"))
    if ua_mod not in (0, 3) or (ua_mod == 3 and not flookup):
        m.notes.append(f"{ua_key} = {ua_mod} with FLookup = {flookup}: only UA_Mod 3 with FLookup has a steady state "
                     "in the twin; the elements take the polars")
    dt_fst = fst.num("DT")
    dt_aero, dt_given = d.ad.num_or_default("DTAero", dt_fst) if d.ad.has("DTAero") else (dt_fst, False)
    v["ua_time_step"] = rounded(dt_aero)
    c["ua_time_step"] = f"DTAero ({adn})" if dt_given else f"DT ({fst.path.name}; AeroDyn's DTAero says default)"
    v["skew_end_nodes"] = "aerodyn"
    c["skew_end_nodes"] = ("AeroDyn's BEMT holds the induction of its tip node (and hub node with HubLoss) at a = 1 "
                           "(FixedInductions)")
    a_fst = fst.num("SpdSound") if fst.has("SpdSound") else 335.0
    a_s, a_given = d.ad.num_or_default("SpdSound", a_fst) if d.ad.has("SpdSound") else (a_fst, False)
    v["speed_of_sound"] = rounded(a_s)
    c["speed_of_sound"] = f"SpdSound ({adn})" if a_given else f"SpdSound ({fst.path.name}; AeroDyn says default)"
