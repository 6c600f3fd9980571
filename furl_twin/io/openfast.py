"""OpenFAST decks in, OpenFAST results out: the SWRT (or any deck of its kind) as a furl_twin config,
and OpenFAST/FAST v7 time series as arrays and project bags.

Deck import (`import_deck`, `write_imported`)
    reads the .fst and the files it names (ElastoDyn + furl file + blade structure, AeroDyn + tail
    fin + blade + airfoils, ServoDyn + spd_trq.dat, InflowWind) with `weio` and maps them onto the
    schema with the 'points' geometry. OpenFAST's nacelle frame is the twin's N and its NacYaw and
    TailFurl keep their zero and sign (TailFurl is right-handed about the tail-furl axis, positive
    towards the up-stop), so traces compare directly. How each value is derived is written next to
    it in the YAML; the physics behind the less obvious ones:

    * rotor apex = (0, Yaw2Shft, Twr2Shft) + OverHang·c1 with the shaft axis
      c1 = (cos ShftTilt, 0, sin ShftTilt) (ElastoDyn's rVP);
    * furl axis (cos TFrlTilt cos TFrlSkew, cos TFrlTilt sin TFrlSkew, sin TFrlTilt) (ElastoDyn's tfa);
    * tail mass BoomMass + TFinMass at their combined centre of mass; ElastoDyn gives the tail boom
      only a point mass and an inertia about the tail-furl axis, so
      J_ot = TFrlIner − BoomMass·d_B² − TFinMass·d_F² (d: distance from the axis; ElastoDyn's AtfaIner);
    * J_gy (everything that yaws except the tail) = NacYIner (ElastoDyn: about the yaw axis) + hub
      point mass at apex + HubCM·c1 + HubIner·sin²ShftTilt + blades (mass at the apex, rotor inertia
      about the tilted shaft: ½ΣI_b transverse, ΣI_b polar); generator inertia about the yaw axis
      and rotor-furl parts are not included (GenIner·sin²tilt is 1e-2 kg·m²; RFrlMass must be 0);
    * blade mass and second moment as ElastoDyn integrates them: BldNodes equal elements, density
      interpolated at element centres, times AdjBlMs;
    * J_rot = HubIner + Σ blade second moments·cos²PreCone + GenIner·GBRatio² (ElastoDyn RotIner +
      generator);
    * tail fin: AeroDyn builds the fin frame with EulerConstructZYX(TFinAngles), i.e. the file's
      (skew, tilt, bank) become rotations about (x, y, z), fin axes = columns of
      R_z(a₃)R_y(a₂)R_x(a₁); the twin's vane is R_z(vane_skew)R_y(−vane_tilt)R_x(vane_bank), so the
      import extracts those angles from the same matrix (for the SWRT (0, −8, 8) gives a chord 8°
      to the left and 8° up at the trailing edge). Loads act at TFinRefP_n, area TFinArea,
      polar TFinAFID;
    * TFinIndMod = 0 (the fin sees the free wind) -> wake_model 'none'; 1 -> 'parabolic'.

Results (`read_output`, `output_series`, `output_to_bag`)
    .outb and text .out (OpenFAST and FAST v7 alike; FAST v7's unit row is not UTF-8) through
    weio's FASTOutputFile, any weio failure one OpenFastError line (`io/weiofile.py`). Units come from
    the file's unit row (as weio gives them: no parentheses) and are converted to SI. Wind: OpenFAST's inertial
    X, Y (X downwind at zero wind direction, Y left) are the twin's world x (east), y (north); from
    Wind1VelX/Y, uWind/vWind, or FAST v7's TotWindV/HorWndDir/VerWndDir (HorWndDir is FAST's
    counter-clockwise direction the wind blows to).
"""
from __future__ import annotations

import math
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from furl_twin.errors import FurlTwinError
from furl_twin.io.weiofile import weio_call
from furl_twin.model.rotor.modal_blade import MODE_NAMES, BladeModes, mode_shape


AERODYN_SKEW_A = 0.06
"""The paper's a that reproduces AeroDyn's skewed-wake yaw moment: OpenFAST's SWRT EDG01 run at its
initial steady state (yaw −16.92°, 11.88 m/s) has a non-rotating hub yaw moment of 52.2 N·m (hub
loads RtAeroMyh/Mzh turned by the azimuth found from the tip-clearance minima) with 967 N of thrust:
a = 52.2 / (R sin 16.92° · 967) = 0.064; the twin's own thrust there (1017 N) gives 0.061."""


class OpenFastError(FurlTwinError, ValueError):
    """An OpenFAST input or output file is missing, unreadable, or uses a feature the twin lacks."""


# ----------------------------------------------------------------------------------------- files
def _clean(v: Any) -> Any:
    return v.strip().strip('"').strip("'") if isinstance(v, str) else v


def read_input(path: Path, what: str):
    """One OpenFAST input file through weio, or a one-line OpenFastError."""
    import weio

    if not path.is_file():
        raise OpenFastError(f"{what} {path}: no such file")
    return weio_call(lambda: weio.read(str(path)), f"{what} {path}", OpenFastError)


class _File:
    """A weio file with checked access: `num`, `flag`, `text`, `vec` name the file and key on error."""

    def __init__(self, path: Path, what: str):
        self.path = path
        self.what = what
        self.f = read_input(path, what)

    def _raw(self, key: str):
        try:
            return self.f[key]
        except Exception:
            raise OpenFastError(f"{self.what} {self.path}: missing {key}") from None

    def has(self, key: str) -> bool:
        try:
            self.f[key]
            return True
        except Exception:
            return False

    def num(self, key: str) -> float:
        v = _clean(self._raw(key))
        if isinstance(v, bool):
            raise OpenFastError(f"{self.what} {self.path}: {key} must be a number, got {v!r}")
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise OpenFastError(f"{self.what} {self.path}: {key} must be a number, got {v!r}") from None
        if not math.isfinite(x):
            raise OpenFastError(f"{self.what} {self.path}: {key} is not finite ({v!r})")
        return x

    def num_or_default(self, key: str, default: float) -> tuple[float, bool]:
        """(value, True) or (default, False) when the file says "default"."""
        v = _clean(self._raw(key))
        if isinstance(v, str) and v.lower() == "default":
            return default, False
        return self.num(key), True

    def flag(self, key: str) -> bool:
        v = _clean(self._raw(key))
        if isinstance(v, bool):
            return v
        if isinstance(v, str) and v.lower() in ("true", "t", "false", "f"):
            return v.lower() in ("true", "t")
        raise OpenFastError(f"{self.what} {self.path}: {key} must be True or False, got {v!r}")

    def text(self, key: str) -> str:
        return str(_clean(self._raw(key)))

    def vec(self, key: str, n: int = 3) -> np.ndarray:
        v = self._raw(key)
        try:
            a = np.asarray(v, dtype=float).ravel()
        except (TypeError, ValueError):
            raise OpenFastError(f"{self.what} {self.path}: {key} must be {n} numbers, got {v!r}") from None
        if a.size != n or not np.all(np.isfinite(a)):
            raise OpenFastError(f"{self.what} {self.path}: {key} must be {n} finite numbers, got {v!r}")
        return a

    def file(self, key: str, what: str) -> Path:
        """A file named by `key`, relative to this file's folder (OpenFAST's rule)."""
        name = self.text(key)
        if not name or name.lower() == "unused":
            raise OpenFastError(f"{self.what} {self.path}: {key} names no file")
        p = Path(name)
        p = p if p.is_absolute() else self.path.parent / p
        if not p.is_file():
            raise OpenFastError(f"{self.what} {self.path}: {key} {name!r}: {what} {p} not found")
        return p


def _need(cond: bool, f: _File, text: str) -> None:
    if not cond:
        raise OpenFastError(f"{f.what} {f.path}: {text}")


# ------------------------------------------------------------------------------------ the deck
@dataclass
class Deck:
    """The files of one OpenFAST model, read."""

    fst: _File
    ed: _File
    furl: _File
    blade_struct: _File
    ad: _File
    tfin: _File
    ad_blade: _File
    afnames: list[Path]
    sd: _File
    spd_trq: Path
    ifw: _File | None


def read_deck(fst_path) -> Deck:
    """Read the .fst and every file the import needs (paths relative to the file naming them)."""
    fst = _File(Path(fst_path), "OpenFAST input")
    _need(int(fst.num("CompElast")) == 1, fst, "CompElast must be 1 (ElastoDyn)")
    _need(int(fst.num("CompAero")) == 2, fst, "CompAero must be 2 (AeroDyn v15): the twin needs its rotor and tail fin")
    _need(int(fst.num("CompServo")) == 1, fst, "CompServo must be 1 (ServoDyn): the twin needs the generator")
    ed = _File(fst.file("EDFile", "ElastoDyn file"), "ElastoDyn file")
    _need(ed.flag("Furling"), ed, "Furling is False: not a furling turbine")
    furl = _File(ed.file("FurlFile", "furl file"), "furl file")
    blade_struct = _File(ed.file("BldFile(1)", "blade structure file"), "ElastoDyn blade file")
    ad = _File(fst.file("AeroFile", "AeroDyn file"), "AeroDyn file")
    _need(ad.flag("TFinAero"), ad, "TFinAero is False: the tail fin has no aerodynamics")
    tfin = _File(ad.file("TFinFile", "tail fin file"), "tail fin file")
    ad_blade = _File(ad.file("ADBlFile(1)", "AeroDyn blade file"), "AeroDyn blade file")
    names = ad._raw("AFNames")
    names = [names] if isinstance(names, str) else list(names)
    n_af = int(ad.num("NumAFfiles"))
    _need(len(names) == n_af, ad, f"AFNames lists {len(names)} files, NumAFfiles is {n_af}")
    afnames = []
    for nm in names:
        p = Path(_clean(nm))
        p = p if p.is_absolute() else ad.path.parent / p
        _need(p.is_file(), ad, f"airfoil file {p} not found")
        afnames.append(p)
    sd = _File(fst.file("ServoFile", "ServoDyn file"), "ServoDyn file")
    spd = None
    for folder in (sd.path.parent, fst.path.parent):
        if (folder / "spd_trq.dat").is_file():
            spd = folder / "spd_trq.dat"
            break
    if int(sd.num("VSContrl")) == 3 and spd is None:
        raise OpenFastError(f"ServoDyn file {sd.path}: VSContrl = 3 needs spd_trq.dat next to it or next to the .fst; none found")
    ifw = None
    if int(fst.num("CompInflow")) == 1:
        ifw = _File(fst.file("InflowFile", "InflowWind file"), "InflowWind file")
    return Deck(fst, ed, furl, blade_struct, ad, tfin, ad_blade, afnames, sd, spd, ifw)


# -------------------------------------------------------------------------------- derivations
def shaft_axis(tilt_rad: float) -> np.ndarray:
    """ElastoDyn's c1 with no shaft skew: (cos tilt, 0, sin tilt) in the nacelle frame."""
    return np.array([math.cos(tilt_rad), 0.0, math.sin(tilt_rad)])


def furl_axis(skew_rad: float, tilt_rad: float) -> np.ndarray:
    """ElastoDyn's tail-furl axis tfa in the nacelle frame (x downwind, y left, z up)."""
    return np.array([math.cos(tilt_rad) * math.cos(skew_rad), math.cos(tilt_rad) * math.sin(skew_rad),
                     math.sin(tilt_rad)])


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


@dataclass(frozen=True)
class BladeMass:
    """ElastoDyn's blade integrals: mass (kg), first and second mass moment about the apex."""

    mass: float
    first_moment: float
    second_moment: float


def blade_mass(blade_struct: _File, tip_radius: float, hub_radius: float, n_nodes: int) -> BladeMass:
    """Blade mass properties integrated as ElastoDyn does (equal elements, midpoint density)."""
    prop = np.asarray(blade_struct._raw("BldProp"), dtype=float)
    _need(prop.ndim == 2 and prop.shape[1] >= 4 and prop.shape[0] >= 1, blade_struct,
          "BldProp must be a table with BlFract, PitchAxis, StrcTwst, BMassDen columns")
    frac, dens = prop[:, 0], prop[:, 3]
    _need(bool(np.all(np.diff(frac) > 0)) or frac.size == 1, blade_struct, "BlFract must increase")
    _need(bool(np.all(dens >= 0)), blade_struct, "BMassDen must not be negative")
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


def blade_flap_mode(blade_struct: _File, tip_radius: float, hub_radius: float, n_nodes: int,
               chord_r: np.ndarray, chord: np.ndarray, rho: float, pitch_deg: float = 0.0) -> BladeFlap:
    """ElastoDyn's first flap mode (BldFl1Sh polynomial, BMassDen, FlpStff with AdjBlMs, AdjFlSt,
    FlStTunr(1)) integrated over BldNodes equal elements as ElastoDyn does: generalized mass ∫m φ²,
    elastic stiffness ∫EI φ''², centrifugal stiffness ∫N φ'² with the tension N(r) = ∫_r m s ds;
    and the AeroDyn chord (chord at radius chord_r from the apex) for the Lock number. The shape's
    integrals against the hinge's (φ = r) weigh the aerodynamic damping as the Lock number does
    (c r per unit flap velocity) and the rigid 1P load as c r²; ElastoDyn turns the mode shapes
    with the blade pitch and the structural twist, so the mode's axis is pitch_deg (BlPitch) plus
    the φ²-mass-weighted StrcTwst."""
    prop = np.asarray(blade_struct._raw("BldProp"), dtype=float)
    _need(prop.ndim == 2 and prop.shape[1] >= 5, blade_struct, "BldProp must have BlFract, PitchAxis, StrcTwst, BMassDen, FlpStff columns")
    frac, dens, ei = prop[:, 0], prop[:, 3], prop[:, 4]
    _need(bool(np.all(ei > 0)), blade_struct, "FlpStff must be > 0")
    coef = [blade_struct.num(f"BldFl1Sh({k})") for k in range(2, 7)]
    _need(abs(sum(coef) - 1.0) < 1e-3, blade_struct, f"BldFl1Sh(2..6) must sum to 1 (they sum to {sum(coef):.4g})")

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
    _need(mass > 0.0 and inertia > 0.0, blade_struct, "the blade has no mass")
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




def blade_modes(blade_struct: _File, tip_radius: float, hub_radius: float, n_nodes: int) -> BladeModes:
    """The ElastoDyn blade's three modes (BldFl1Sh, BldFl2Sh, BldEdgSh with BldFlDmp, BldEdDmp,
    FlStTunr) and distributed mass and stiffness (BMassDen, FlpStff, EdgStff with AdjBlMs, AdjFlSt,
    AdjEdSt) on BldNodes equal elements, as ElastoDyn integrates them."""
    prop = np.asarray(blade_struct._raw("BldProp"), dtype=float)
    _need(prop.ndim == 2 and prop.shape[1] >= 6, blade_struct,
          "BldProp must have BlFract, PitchAxis, StrcTwst, BMassDen, FlpStff, EdgStff columns")
    frac = prop[:, 0]
    _need(bool(np.all(prop[:, 4:6] > 0)), blade_struct, "FlpStff and EdgStff must be > 0")

    def num(key, default=1.0):
        return blade_struct.num(key) if blade_struct.has(key) else default

    coefficients = {}
    for name, key in zip(MODE_NAMES, ("BldFl1Sh", "BldFl2Sh", "BldEdgSh")):
        c = tuple(blade_struct.num(f"{key}({k})") for k in range(2, 7))
        _need(abs(sum(c) - 1.0) < 1e-3, blade_struct, f"{key}(2..6) must sum to 1 (they sum to {sum(c):.4g})")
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
    return blade_modes(_File(Path(path), "ElastoDyn blade file"), tip_radius, hub_radius, n_nodes)


# ------------------------------------------------------------------------------------- import
@dataclass
class ImportedDeck:
    """A deck mapped onto the schema: flat values, a where-it-came-from note per value, and the
    data files to write next to the config (name in the data folder -> writer)."""

    values: dict[str, Any]
    comments: dict[str, str]
    source: str
    data_files: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    derived: dict[str, Any] = field(default_factory=dict)


def _fmt(x: float) -> float:
    """Round a derived value for the YAML (well below any physical tolerance)."""
    return float(f"{x:.7g}")


def import_deck(fst_path, data_dir: str, rotor_aero: str = "cos2", blade_flap: str = "auto") -> ImportedDeck:
    """Map the deck at `fst_path` onto the schema; files are referenced as `data_dir/<name>`.

    rotor_aero 'cos2' (default) maps AeroDyn's skewed-wake model onto the paper's centre shift
    a_shift; 'skewed_bem' uses the twin's skewed BEM with the deck's SkewRedistr settings."""
    if rotor_aero not in ("cos2", "skewed_bem"):
        raise OpenFastError(f"rotor_aero {rotor_aero!r} must be 'cos2' or 'skewed_bem'")
    if blade_flap not in ("auto", "rigid", "spring_hinge"):
        raise OpenFastError(f"blade_flap {blade_flap!r} must be 'auto', 'rigid' or 'spring_hinge'")
    d = read_deck(fst_path)
    ed, fu, ad, tf, sd, fst = d.ed, d.furl, d.ad, d.tfin, d.sd, d.fst
    v: dict[str, Any] = {}
    c: dict[str, str] = {}
    notes: list[str] = []
    der: dict[str, Any] = {}
    edn, fun, adn, tfn, sdn = ed.path.name, fu.path.name, ad.path.name, tf.path.name, sd.path.name

    # ---- checks of features the twin does not model
    _need(ed.flag("YawDOF"), ed, "YawDOF is False: the twin's yaw is always free")
    _need(fu.flag("TFrlDOF"), fu, "TFrlDOF is False: the twin's tail always furls")
    _need(not fu.flag("RFrlDOF"), fu, "RFrlDOF is True: rotor furling is not modelled")
    _need(fu.num("RFrlMass") == 0.0 and fu.num("RFrlIner") == 0.0, fu,
          "RFrlMass/RFrlIner must be 0 (no structure furls with the rotor in the twin)")
    _need(fu.num("ShftSkew") == 0.0, fu, "ShftSkew must be 0 (the twin's shaft has tilt only)")
    _need(int(fu.num("TFrlMod")) == 1, fu, "TFrlMod must be 1 (standard tail-furl spring/damper/stops)")
    _need(fu.num("TFrlSpr") == 0.0, fu, "TFrlSpr must be 0 (the twin has stops but no linear furl spring)")
    nbl = int(ed.num("NumBl"))
    _need(nbl == ed.num("NumBl") and 1 <= nbl <= 10, ed, f"NumBl {ed.num('NumBl'):g} must be a whole number 1..10")
    pitches = [ed.num(f"BlPitch({i})") for i in range(1, min(nbl, 3) + 1)]
    _need(max(pitches) - min(pitches) < 1e-9, ed, f"blade pitches differ ({pitches}); the twin has one pitch")
    _need(int(sd.num("PCMode")) == 0, sd, "PCMode must be 0 (fixed pitch): the twin has no pitch control")
    vs = int(sd.num("VSContrl"))
    _need(vs == 3, sd, f"VSContrl = {vs} is not supported (only 3: the spd_trq.dat torque-speed table)")
    _need(sd.num("YawSpr") == 0.0, sd, "YawSpr must be 0 (the twin's yaw has no spring)")
    _need(int(sd.num("YCMode")) == 0, sd, "YCMode must be 0 (no active yaw control in the twin)")
    _need(ad.num("Wake_Mod" if ad.has("Wake_Mod") else "WakeMod") == 1, ad, "Wake_Mod must be 1 (BEMT)")
    tfmod = int(tf.num("TFinMod"))
    _need(tfmod == 1, tf, f"TFinMod = {tfmod} is not supported (only 1: polar-based)")

    # ---- turbine and rotor
    tilt = math.radians(ed.num("ShftTilt"))
    c1 = shaft_axis(tilt)
    overhang, twr2shft, yaw2shft = ed.num("OverHang"), ed.num("Twr2Shft"), fu.num("Yaw2Shft")
    apex = np.array([0.0, yaw2shft, twr2shft]) + overhang * c1
    tip, hub = ed.num("TipRad"), ed.num("HubRad")
    precone = math.radians(ed.num("PreCone(1)"))
    if precone != 0.0:
        notes.append(f"PreCone(1) = {math.degrees(precone):g} deg is ignored by the twin's BEM")
    v["name"] = "swrt" if "swrt" in fst.path.stem.lower() else fst.path.stem.lower()
    c["name"] = f"from the .fst name {fst.path.name}"
    v["parametrization"] = "points"
    c["parametrization"] = "OpenFAST points and axes in the nacelle frame"
    v["rotor_x"], v["rotor_y"], v["rotor_z"] = _fmt(apex[0]), _fmt(apex[1]), _fmt(apex[2])
    c["rotor_x"] = f"rotor apex: OverHang·cos(ShftTilt) = {overhang:g}·cos({ed.num('ShftTilt'):g}°) ({edn})"
    c["rotor_y"] = f"rotor apex: Yaw2Shft ({fun})"
    c["rotor_z"] = f"rotor apex: Twr2Shft + OverHang·sin(ShftTilt) = {twr2shft:g} + {overhang:g}·sin({ed.num('ShftTilt'):g}°) ({edn})"
    v["hub_height"] = _fmt(ed.num("TowerHt") + apex[2])
    c["hub_height"] = f"TowerHt + rotor apex z = {ed.num('TowerHt'):g} + {_fmt(apex[2]):g} ({edn})"
    v["shaft_tilt_deg"] = ed.num("ShftTilt")
    c["shaft_tilt_deg"] = f"ShftTilt ({edn}); < 0 lifts the upwind end"
    v["dL4"] = 0.0
    c["dL4"] = "aerodynamic centre at the apex (no precone: the rotor plane passes through it)"

    # ---- furl axis and tail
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
    _need(m_tail > 0.0, fu, "BoomMass + TFinMass must be > 0")
    tail_cm = (m_boom * boom_cm + m_fin * fin_cm) / m_tail

    def axis_dist2(p: np.ndarray) -> float:
        r = p - hinge
        return float(r @ r - (r @ k_axis) ** 2)

    j_ot = fu.num("TFrlIner") - m_boom * axis_dist2(boom_cm) - m_fin * axis_dist2(fin_cm)
    _need(j_ot >= 0.0, fu, f"TFrlIner {fu.num('TFrlIner'):g} kg·m² is less than the tail masses' own "
          f"{fu.num('TFrlIner') - j_ot:.4g} kg·m² about the tail-furl axis")
    v["tail_cm_x"], v["tail_cm_y"], v["tail_cm_z"] = (_fmt(x) for x in tail_cm)
    for k, axis in (("tail_cm_x", "x"), ("tail_cm_y", "y"), ("tail_cm_z", "z")):
        c[k] = f"combined COM of BoomMass at BoomCM_n and TFinMass at TFinCM_n, {axis} ({fun})"
    v["MT"] = m_tail
    c["MT"] = f"BoomMass {m_boom:g} + TFinMass {m_fin:g} ({fun})"
    v["J_ot"] = _fmt(j_ot)
    c["J_ot"] = (f"TFrlIner {fu.num('TFrlIner'):g} − Σ m·d² of boom and fin about the tail-furl axis "
                 f"(d_boom = {math.sqrt(axis_dist2(boom_cm)):.4f} m) ({fun})")

    # ---- tail fin
    ref = tf.vec("TFinRefP_n")
    ang = np.radians(tf.vec("TFinAngles"))
    frame = tail_fin_frame(ang)
    skew, vtilt, bank = vane_angles_from_frame(frame)
    v["vane_x"], v["vane_y"], v["vane_z"] = (float(x) for x in ref)
    for k, axis in (("vane_x", "x"), ("vane_y", "y"), ("vane_z", "z")):
        c[k] = f"TFinRefP_n {axis} (loads act there) ({tfn})"
    v["vane_skew_deg"], v["vane_tilt_deg"], v["vane_bank_deg"] = _fmt(math.degrees(skew)), _fmt(math.degrees(vtilt)), _fmt(math.degrees(bank))
    a_txt = ", ".join(f"{x:g}" for x in tf.vec("TFinAngles"))
    c["vane_skew_deg"] = f"chord heading of AeroDyn's fin frame EulerConstructZYX(TFinAngles = {a_txt}) ({tfn})"
    c["vane_tilt_deg"] = "chord elevation (trailing edge up) of the same frame"
    c["vane_bank_deg"] = "rotation of the span about the chord in the same frame"
    v["vane_area"] = tf.num("TFinArea")
    c["vane_area"] = f"TFinArea ({tfn})"
    afid = int(tf.num("TFinAFID"))
    _need(1 <= afid <= len(d.afnames), tf, f"TFinAFID {afid} is not in 1..NumAFfiles = {len(d.afnames)}")
    fin_polar = d.afnames[afid - 1]
    v["vane_polar"] = f"{data_dir}/{fin_polar.name}"
    c["vane_polar"] = f"AFNames({afid}) (TFinAFID), copied ({adn})"
    v["vane_lift_scale"] = 1.0
    c["vane_lift_scale"] = "no calibration: the polar as given"
    ind = int(tf.num("TFinIndMod"))
    _need(ind in (0, 1), tf, f"TFinIndMod = {ind} is not 0 or 1")
    v["wake_model"] = "none" if ind == 0 else "parabolic"
    c["wake_model"] = (f"TFinIndMod = {ind} ({tfn}): " +
                       ("the fin sees the free wind, no rotor induction" if ind == 0 else "rotor induction at the fin"))

    # ---- rotor aerodynamics
    v["rotor_model"] = "free_speed"
    c["rotor_model"] = f"GenDOF = {ed.flag('GenDOF')} ({edn}): rotor speed is a DOF"
    if not ed.flag("GenDOF"):
        notes.append("GenDOF is False in the deck (fixed rotor speed); the twin still lets the rotor speed vary")
    v["n_blades"], v["R"], v["R_hub"] = nbl, tip, hub
    c["n_blades"], c["R"], c["R_hub"] = f"NumBl ({edn})", f"TipRad ({edn})", f"HubRad ({edn})"
    v["pitch_deg"] = pitches[0]
    c["pitch_deg"] = f"BlPitch(1) ({edn}); PCMode = 0 ({sdn}) keeps it fixed"
    v["blade_file"] = f"{data_dir}/blade.dat"
    c["blade_file"] = f"{d.ad_blade.path.name}: r = HubRad + BlSpn, chord, twist; airfoils copied"
    skew_key = "Skew_Mod" if ad.has("Skew_Mod") else "SkewMod"
    skew_mod = int(ad.num(skew_key)) if ad.has(skew_key) else 0
    if rotor_aero == "skewed_bem":
        v["rotor_aero"] = "skewed_bem"
        c["rotor_aero"] = f"BEM over azimuth in skewed inflow, as AeroDyn ({adn}, {skew_key} = {skew_mod})"
        redistr = ad.num_or_default("SkewRedistr_Mod", 1.0)[0] if ad.has("SkewRedistr_Mod") else 1.0
        k, given = (ad.num_or_default("SkewRedistrFactor", 15.0 * math.pi / 32.0) if ad.has("SkewRedistrFactor")
                    else (15.0 * math.pi / 32.0, False))
        on = skew_mod == 1 and redistr == 1.0
        v["skew_redistribution_factor"] = _fmt(k) if on else 0.0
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
    der["bem_options"] = bem_opts
    for key, field in (("TipLoss", "bem_tip_loss"), ("HubLoss", "bem_hub_loss"), ("TanInd", "bem_tangential_induction"),
                       ("AIDrag", "bem_axial_drag"), ("TIDrag", "bem_tangential_drag")):
        v[field] = bool(bem_opts[key])
        c[field] = f"{key} ({adn})"

    # ---- masses and inertias
    n_nodes = int(ed.num("BldNodes"))
    _need(n_nodes >= 1, ed, "BldNodes must be >= 1")
    bm = blade_mass(d.blade_struct, tip, hub, n_nodes)
    tip_masses = [ed.num(f"TipMass({i})") for i in range(1, min(nbl, 3) + 1)]
    _need(all(m == 0.0 for m in tip_masses), ed, "TipMass must be 0 (not modelled)")
    hub_mass, hub_iner, gen_iner = ed.num("HubMass"), ed.num("HubIner"), ed.num("GenIner")
    gb = ed.num("GBRatio")
    _need(gb > 0.0, ed, "GBRatio must be > 0")
    polar_blades = nbl * bm.second_moment * math.cos(precone) ** 2
    j_rot = hub_iner + polar_blades + gen_iner * gb * gb
    v["J_rot"] = _fmt(j_rot)
    c["J_rot"] = (f"HubIner {hub_iner:g} + {nbl} blades × {bm.second_moment:.4g} (ElastoDyn second mass moment) + "
                  f"GenIner {gen_iner:g} × GBRatio² ({edn}, {d.blade_struct.path.name})")
    v["gear_ratio"] = gb
    c["gear_ratio"] = f"GBRatio ({edn})"
    if ed.num("GBoxEff") != 100.0:
        notes.append(f"GBoxEff = {ed.num('GBoxEff'):g} % is not modelled (torque passes without loss)")
    hub_cm = apex + ed.num("HubCM") * c1
    st2 = math.sin(tilt) ** 2
    j_nac = ed.num("NacYIner")
    j_hub = hub_mass * (hub_cm[0] ** 2 + hub_cm[1] ** 2) + hub_iner * st2
    rotor_mass = nbl * bm.mass
    transverse = 0.5 * polar_blades if nbl >= 3 else polar_blades
    j_blades = rotor_mass * (apex[0] ** 2 + apex[1] ** 2) + transverse * (1.0 - st2) + polar_blades * st2
    j_gy = j_nac + j_hub + j_blades
    v["J_gy"] = _fmt(j_gy)
    c["J_gy"] = (f"NacYIner {j_nac:g} + hub {j_hub:.4g} (HubMass at apex+HubCM, HubIner·sin²tilt) + blades "
                 f"{j_blades:.4g} ({nbl}×{bm.mass:.4g} kg at the apex, rotor inertia about the tilted shaft); tail excluded")
    der.update(blade_mass=bm.mass, blade_second_moment=bm.second_moment, apex=apex, hub_cm=hub_cm,
               j_nacelle=j_nac, j_hub=j_hub, j_blades=j_blades, tail_cm=tail_cm, furl_axis=k_axis,
               vane_frame=frame)

    # ---- stops and friction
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
            v["static_ratio"] = _fmt(min(5.0, max(1.0, m_cs / m_cd)))
            c["static_ratio"] = f"M_CSmax / M_CD ({edn})"
    else:
        raise OpenFastError(f"ElastoDyn file {ed.path}: YawFrctMod = {frict} is not supported (0 or 1)")

    # ---- generator
    v["generator_model"] = "table"
    c["generator_model"] = f"VSContrl = 3 ({sdn}): torque from spd_trq.dat"
    v["generator_table"] = f"{data_dir}/spd_trq.dat"
    c["generator_table"] = f"copied from {d.spd_trq.parent.name}/spd_trq.dat (rpm, N·m on the generator shaft)"

    # ---- environment and initial state
    rho_fst = fst.num("AirDens")
    rho, given = d.ad.num_or_default("AirDens", rho_fst) if d.ad.has("AirDens") else (rho_fst, False)
    v["rho"] = rho
    c["rho"] = f"AirDens ({adn})" if given else f"AirDens ({fst.path.name}; AeroDyn says default)"
    if rotor_aero == "skewed_bem":
        ua_key = "UA_Mod" if ad.has("UA_Mod") else "UAMod"
        ua_mod = int(ad.num(ua_key)) if ad.has(ua_key) else 0
        flookup = ad.flag("FLookup") if ad.has("FLookup") else True
        v["skew_airfoil_loads"] = "ua_cycle" if ua_mod == 3 and flookup else "table"
        c["skew_airfoil_loads"] = (f"{ua_key} = {ua_mod}, FLookup = {flookup} ({adn}): " + (
            "AeroDyn loads the elements with UnsteadyAero (Minnema/Pierce), run through the revolution at DTAero"
            if ua_mod == 3 and flookup else "the polars" if ua_mod == 0 else "that model is not modelled: the polars"))
        if ua_mod not in (0, 3) or (ua_mod == 3 and not flookup):
            notes.append(f"{ua_key} = {ua_mod} with FLookup = {flookup}: only UA_Mod 3 with FLookup has a steady state "
                         "in the twin; the elements take the polars")
        dt_fst = fst.num("DT")
        dt_aero, dt_given = d.ad.num_or_default("DTAero", dt_fst) if d.ad.has("DTAero") else (dt_fst, False)
        v["ua_time_step"] = _fmt(dt_aero)
        c["ua_time_step"] = f"DTAero ({adn})" if dt_given else f"DT ({fst.path.name}; AeroDyn's DTAero says default)"
        v["skew_end_nodes"] = "aerodyn"
        c["skew_end_nodes"] = ("AeroDyn's BEMT holds the induction of its tip node (and hub node with HubLoss) at a = 1 "
                               "(FixedInductions)")
        a_fst = fst.num("SpdSound") if fst.has("SpdSound") else 335.0
        a_s, a_given = d.ad.num_or_default("SpdSound", a_fst) if d.ad.has("SpdSound") else (a_fst, False)
        v["speed_of_sound"] = _fmt(a_s)
        c["speed_of_sound"] = f"SpdSound ({adn})" if a_given else f"SpdSound ({fst.path.name}; AeroDyn says default)"
        flap_dof = ed.flag("FlapDOF1")
        flap = ("spring_hinge" if flap_dof else "rigid") if blade_flap == "auto" else blade_flap
        v["blade_flap"] = flap
        c["blade_flap"] = (f"FlapDOF1 = {flap_dof} ({edn}): " + ("the first flap mode as a spring-hinged blade"
                           if flap == "spring_hinge" else "rigid blades")) + ("" if blade_flap == "auto" else " (--blade-flap)")
        if flap == "spring_hinge":
            rows = _blade_rows(d)
            bf = blade_flap_mode(d.blade_struct, tip, hub, n_nodes, hub + rows[:, 0], rows[:, 5], rho,
                                 ed.num("BlPitch(1)"))
            bsn = d.blade_struct.path.name
            v["blade_flap_inertia"], v["blade_flap_frequency"] = _fmt(bf.inertia), _fmt(bf.frequency)
            v["blade_flap_centrifugal"], v["blade_lock_number"] = _fmt(bf.centrifugal), _fmt(bf.lock_number)
            v["blade_flap_damping_ratio"] = _fmt(bf.damping_ratio)
            v["blade_flap_shape_damping"], v["blade_flap_shape_gyro"] = _fmt(bf.shape_damping), _fmt(bf.shape_gyro)
            v["blade_flap_shape_load"], v["blade_flap_axis_deg"] = _fmt(bf.shape_load), _fmt(bf.axis_deg)
            v["blade_flap_first_moment"], v["blade_flap_shape_gravity"] = _fmt(bf.first_moment), _fmt(bf.shape_gravity)
            v["blade_flap_coning"], v["blade_flap_shape_coning"] = True, _fmt(bf.shape_coning)
            with_ua = v.get("skew_airfoil_loads") == "ua_cycle"
            v["blade_flap_aero_damping"] = "ua" if with_ua else "resolved"
            two_modes = ed.flag("FlapDOF2")
            if two_modes and with_ua:
                # ElastoDyn's blade itself for the steady response: both flap modes, from its own file
                v["blade_flap_static"] = "modes"
                v["blade_modes_file"] = f"{data_dir}/elastodyn_blade.dat"
                v["blade_modes_nodes"] = n_nodes
                c["blade_flap_static"] = (f"FlapDOF1 = FlapDOF2 = True ({edn}): the steady response of both flap modes, "
                                          "tabulated; the hinge adds what the weight and the yaw rate make")
                c["blade_modes_file"] = f"{bsn}, copied (its BldFl1Sh, BldFl2Sh, BMassDen, FlpStff, BldFlDmp)"
                c["blade_modes_nodes"] = f"BldNodes ({edn})"
            else:
                v["blade_flap_static"] = "hinge"
                c["blade_flap_static"] = (f"FlapDOF2 = {two_modes} ({edn})" if not two_modes else
                                          "the modal tables need UnsteadyAero's cycle (UA_Mod 3)") + ": the hinge's own response"
            c["blade_flap_inertia"] = f"∫m r² dr about the apex, BMassDen ({bsn}), BldNodes elements"
            c["blade_flap_frequency"] = f"first flap mode at rest: ∫EI φ''² / ∫m φ², BldFl1Sh, FlpStff ({bsn})"
            c["blade_flap_centrifugal"] = f"K_cf/M of the same mode shape ({bsn})"
            c["blade_lock_number"] = f"8πρ∫c r³ dr / inertia: BlChord ({d.ad_blade.path.name}), AirDens"
            c["blade_flap_damping_ratio"] = f"BldFlDmp(1) ({bsn}) / 100"
            c["blade_flap_aero_damping"] = ("AeroDyn re-solves every element's induction each step, so the flap rate's "
                                              "damping is the skewed BEM's own, not the frozen-induction Lock number's"
                                              + ("; its elements are loaded by UnsteadyAero, whose lag acts on it too"
                                                 if with_ua else ""))
            c["blade_flap_shape_damping"] = f"BldFl1Sh φ, BMassDen ({bsn}), BlChord: (∫c r φ²/∫m φ²)/(∫c r³/∫m r²)"
            c["blade_flap_shape_gyro"] = f"∫m r φ·∫c r² φ/(∫m r²·∫c r φ²) of the same shape ({bsn})"
            c["blade_flap_shape_load"] = f"(∫c r² φ)²/(∫c r³·∫c r φ²) of the same shape ({bsn})"
            c["blade_flap_axis_deg"] = f"BlPitch(1) ({edn}) + φ²-mass-weighted StrcTwst ({bsn}): ElastoDyn turns its modes with them"
            c["blade_flap_first_moment"] = f"∫m r dr about the apex, BMassDen ({bsn}), BldNodes elements"
            c["blade_flap_shape_gravity"] = f"∫m φ·∫c r² φ/(∫m r·∫c r φ²) of the same shape ({bsn})"
            c["blade_flap_shape_coning"] = f"(∫c r² φ/∫m φ²)/(∫c r³/∫m r²)·∫c r² φ'/∫c r² of the same shape ({bsn})"
            c["blade_flap_coning"] = ("ElastoDyn deflects the blades under their thrust and AeroDyn loads the deflected "
                                      "elements, so a coned blade takes the in-plane wind along it")
    v["g"] = fst.num("Gravity")
    c["g"] = f"Gravity ({fst.path.name})"
    v["yaw0_deg"] = ed.num("NacYaw")
    c["yaw0_deg"] = f"NacYaw ({edn})"
    v["furl0_deg"] = fu.num("TailFurl")
    c["furl0_deg"] = f"TailFurl ({fun})"
    v["rpm0"] = ed.num("RotSpeed")
    c["rpm0"] = f"RotSpeed ({edn})"

    files = {
        "blade.dat": lambda dest: _write_blade(d, dest),
        fin_polar.name: lambda dest: shutil.copyfile(fin_polar, dest),
        "spd_trq.dat": lambda dest: shutil.copyfile(d.spd_trq, dest),
    }
    for p in _blade_airfoils(d):
        files.setdefault(p.name, (lambda src: (lambda dest: shutil.copyfile(src, dest)))(p))
    if v.get("blade_flap_static") == "modes":
        files["elastodyn_blade.dat"] = lambda dest: shutil.copyfile(d.blade_struct.path, dest)
    if d.ifw is not None:
        der["inflow_wind_type"] = int(d.ifw.num("WindType"))
        if der["inflow_wind_type"] == 2:
            der["wind_file"] = d.ifw.file("FileName_Uni", "uniform wind file")
    return ImportedDeck(values=v, comments=c, source=str(fst_path), data_files=files, notes=notes, derived=der)


def _blade_rows(d: Deck) -> np.ndarray:
    rows = np.asarray(d.ad_blade._raw("BldAeroNodes"), dtype=float)
    _need(rows.ndim == 2 and rows.shape[1] >= 7, d.ad_blade,
          "BldAeroNodes must have BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID columns")
    _need(bool(np.all(rows[:, 1] == 0.0) and np.all(rows[:, 2] == 0.0)), d.ad_blade,
          "curved or swept blades (BlCrvAC/BlSwpAC != 0) are not supported")
    ids = rows[:, 6]
    _need(bool(np.all((ids == np.round(ids)) & (ids >= 1) & (ids <= len(d.afnames)))), d.ad_blade,
          f"BlAFID must be whole numbers in 1..NumAFfiles = {len(d.afnames)}")
    return rows


def _blade_airfoils(d: Deck) -> list[Path]:
    ids = sorted({int(i) for i in _blade_rows(d)[:, 6]})
    return [d.afnames[i - 1] for i in ids]


def _write_blade(d: Deck, dest: Path) -> None:
    from furl_twin.io.airfoil import write_blade_table

    rows = _blade_rows(d)
    ids = sorted({int(i) for i in rows[:, 6]})
    renum = {old: new for new, old in enumerate(ids, 1)}
    hub = d.ed.num("HubRad")
    write_blade_table(
        dest, hub + rows[:, 0], rows[:, 5], np.radians(rows[:, 4]), [renum[int(i)] for i in rows[:, 6]],
        {renum[i]: d.afnames[i - 1].name for i in ids},
        comment=(f"Converted by furl-twin import-openfast from {d.ad_blade.path.name} (AeroDyn v15 blade):\n"
                 f"r = HubRad {hub:g} m ({d.ed.path.name}) + BlSpn; chord = BlChord; twist = BlTwist;\n"
                 f"airfoil ids renumbered from AFNames indices {ids} of {d.ad.path.name}."))


def write_imported(imp: ImportedDeck, yaml_path, header: str = "") -> Path:
    """Write the config YAML and its data folder (`<yaml stem>/` beside it); returns the YAML path."""
    from furl_twin.io.config import dump_values

    yaml_path = Path(yaml_path)
    folder = yaml_path.parent / yaml_path.stem
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name, writer in imp.data_files.items():
            writer(folder / name)
        text = dump_values(imp.values, imp.comments, header=header)
        yaml_path.write_text(text, encoding="utf-8")
    except OSError as e:
        raise OpenFastError(f"cannot write {yaml_path} or {folder}: {e.strerror or e}") from None
    return yaml_path


def default_rotor_aero(fst_path) -> str:
    """The rotor model an import chooses for a deck: 'skewed_bem' where AeroDyn's skew model is on
    (Skew_Mod / SkewMod = 1), else 'cos2'."""
    ad = read_deck(fst_path).ad
    key = "Skew_Mod" if ad.has("Skew_Mod") else "SkewMod"
    return "skewed_bem" if ad.has(key) and int(ad.num(key)) == 1 else "cos2"


def own_output(fst_path) -> Path | None:
    """The deck's own OpenFAST result beside it (same stem, .outb), as OpenFAST's r-test keeps it."""
    p = Path(fst_path).with_suffix(".outb")
    return p if p.is_file() else None


def rewrite_imported(imp: ImportedDeck, yaml_path, values: dict[str, Any], comments: dict[str, str]) -> Path:
    """Add or change values (with their comments) of an imported config and write it again."""
    imp.values.update(values)
    imp.comments.update(comments)
    return write_imported(imp, yaml_path, header=imp.derived.get("header", ""))


def import_openfast(fst_path, yaml_path, command: str = "", rotor_aero: str = "cos2",
                    blade_flap: str = "auto") -> ImportedDeck:
    """Import the deck at `fst_path` and write `yaml_path` plus its data folder ('auto': the deck's
    own choice, default_rotor_aero)."""
    yaml_path = Path(yaml_path)
    if rotor_aero == "auto":
        rotor_aero = default_rotor_aero(fst_path)
    imp = import_deck(fst_path, yaml_path.stem, rotor_aero=rotor_aero, blade_flap=blade_flap)
    lines = [
        f"{imp.values['name'].upper()} imported from the OpenFAST deck {imp.source}",
        f"by: {command}" if command else "by furl-twin import-openfast",
        f"Data files (blade table, airfoils, fin polar, generator table) are in {yaml_path.stem}/.",
        "Frames and signs are OpenFAST's: NacYaw and TailFurl compare directly with yaw0/furl0 and the twin's traces.",
        "BEM switches of the deck: " + ", ".join(f"{k}={val}" for k, val in imp.derived["bem_options"].items()),
    ]
    lines += [f"Note: {n}" for n in imp.notes]
    imp.derived["header"] = "\n".join(lines)
    write_imported(imp, yaml_path, header=imp.derived["header"])
    return imp


# ------------------------------------------------------------------------------------ results
_UNIT = {
    # unit (normalized) -> (dimension, factor to SI)
    "s": ("time", 1.0), "sec": ("time", 1.0),
    "deg": ("angle", math.pi / 180.0), "rad": ("angle", 1.0),
    "deg/s": ("rate", math.pi / 180.0), "rad/s": ("rate", 1.0), "rpm": ("rate", math.pi / 30.0),
    "deg/s^2": ("accel", math.pi / 180.0), "rad/s^2": ("accel", 1.0),
    "m/s": ("speed", 1.0),
    "n": ("force", 1.0), "kn": ("force", 1e3),
    "n-m": ("moment", 1.0), "nm": ("moment", 1.0), "n.m": ("moment", 1.0),
    "kn-m": ("moment", 1e3), "knm": ("moment", 1e3), "kn.m": ("moment", 1e3),
    "m": ("length", 1.0), "-": ("none", 1.0), "": ("none", 1.0),
}


def _norm_unit(u: str) -> str:
    u = u.strip().strip("()[]").strip().lower()
    u = u.replace("·", "-").replace("\u00b7", "-").replace("*", "-")
    u = re.sub(r"[^\x21-\x7e]", "-", u)  # FAST v7 writes a non-ASCII dot in kN·m
    return u


@dataclass
class OpenFastOutput:
    """One OpenFAST/FAST result file: time (s) and raw channels with their units as written."""

    path: Path
    t: np.ndarray
    channels: dict[str, np.ndarray]
    units: dict[str, str]

    def has(self, name: str) -> bool:
        return name.lower() in self._lower()

    def _lower(self) -> dict[str, str]:
        return {k.lower(): k for k in self.channels}

    def si(self, name: str, dimension: str) -> np.ndarray:
        """Channel `name` converted to SI, after checking its unit is a `dimension` unit."""
        key = self._lower().get(name.lower())
        if key is None:
            raise OpenFastError(f"{self.path}: no channel {name} (channels: {', '.join(list(self.channels)[:40])})")
        unit = _norm_unit(self.units.get(key, ""))
        dim = _UNIT.get(unit)
        if dim is None or dim[0] != dimension:
            raise OpenFastError(f"{self.path}: channel {key} has unit {self.units.get(key, '')!r}, not a unit of {dimension}")
        return self.channels[key] * dim[1]


def _read_fast_output(path: Path) -> OpenFastOutput:
    """A text .out or binary .outb through weio's FASTOutputFile: channel names, units, float columns."""
    from weio.fast_output_file import FASTOutputFile

    f = weio_call(lambda: FASTOutputFile(str(path)), f"OpenFAST output {path}", OpenFastError)
    names = [str(n) for n in (f.channels or [])]
    units = [str(u) for u in (f.units or [])]
    try:
        data = np.asarray(f.data, dtype=float)
    except (TypeError, ValueError):
        raise OpenFastError(f"OpenFAST output {path}: non-numeric values in the data rows") from None
    if not names or data.ndim != 2 or data.shape[1] != len(names):
        raise OpenFastError(f"OpenFAST output {path}: {data.shape[-1] if data.ndim == 2 else 0} data columns "
                            f"for {len(names)} channels")
    if len(units) != len(names):
        raise OpenFastError(f"OpenFAST output {path}: {len(units)} units for {len(names)} channels")
    if len(set(names)) != len(names):
        raise OpenFastError(f"OpenFAST output {path}: a channel name appears twice")
    if data.shape[0] < 2:
        raise OpenFastError(f"OpenFAST output {path}: fewer than 2 data rows")
    ch = {n: data[:, i].copy() for i, n in enumerate(names)}
    return OpenFastOutput(path, ch[names[0]], ch, dict(zip(names, units)))


def read_output(path) -> OpenFastOutput:
    """Read an OpenFAST .outb or a text .out (OpenFAST or FAST v7)."""
    p = Path(path)
    if not p.is_file():
        raise OpenFastError(f"OpenFAST output {path}: no such file")
    if p.suffix.lower() not in (".outb", ".out"):
        raise OpenFastError(f"OpenFAST output {path}: expected a .outb or .out file")
    out = _read_fast_output(p)
    if not np.all(np.isfinite(out.t)) or np.any(np.diff(out.t) <= 0):
        raise OpenFastError(f"OpenFAST output {path}: time must be finite and increasing")
    return out


def _first(out: OpenFastOutput, names: tuple[str, ...]) -> str | None:
    return next((n for n in names if out.has(n)), None)


@dataclass
class OutputSeries:
    """The channels the twin compares, in SI: wind (N, 2) ENU m/s, angles rad, rates rad/s, thrust N."""

    t: np.ndarray
    wind_xy: np.ndarray
    yaw: np.ndarray
    furl: np.ndarray
    yaw_rate: np.ndarray
    furl_rate: np.ndarray
    rotor_speed: np.ndarray | None
    thrust: np.ndarray | None
    furl_moment: np.ndarray | None
    wind_z: np.ndarray | None


def output_series(out: OpenFastOutput) -> OutputSeries:
    """Wind, yaw, furl, their rates, rotor speed and thrust from an OpenFAST or FAST v7 result."""
    t = out.si(next(iter(out.channels)), "time")
    wz = None
    if out.has("Wind1VelX") and out.has("Wind1VelY"):
        wx, wy = out.si("Wind1VelX", "speed"), out.si("Wind1VelY", "speed")
        wz = out.si("Wind1VelZ", "speed") if out.has("Wind1VelZ") else None
    elif out.has("uWind") and out.has("vWind"):
        wx, wy = out.si("uWind", "speed"), out.si("vWind", "speed")
        wz = out.si("wWind", "speed") if out.has("wWind") else None
    elif out.has("TotWindV") and out.has("HorWndDir"):
        tot = out.si("TotWindV", "speed")
        hdir = out.si("HorWndDir", "angle")
        vdir = out.si("VerWndDir", "angle") if out.has("VerWndDir") else np.zeros_like(tot)
        wx, wy = tot * np.cos(vdir) * np.cos(hdir), tot * np.cos(vdir) * np.sin(hdir)
        wz = tot * np.sin(vdir)
    else:
        raise OpenFastError(f"{out.path}: no hub wind channels (Wind1VelX/Y, uWind/vWind or TotWindV/HorWndDir)")
    yname = _first(out, ("NacYawP", "NacYaw", "YawPzn"))
    fname = _first(out, ("TailFurlP", "TailFurl"))
    if yname is None or fname is None:
        raise OpenFastError(f"{out.path}: needs NacYawP (or NacYaw) and TailFurlP (or TailFurl) channels")
    yaw, furl = out.si(yname, "angle"), out.si(fname, "angle")
    yvn = _first(out, ("NacYawV", "YawRzn"))
    yaw_rate = out.si(yvn, "rate") if yvn else np.gradient(yaw, t)
    fvn = _first(out, ("TailFurlV",))
    furl_rate = out.si(fvn, "rate") if fvn else np.gradient(furl, t)
    rs = _first(out, ("RotSpeed", "LSSTipVxa"))
    thr = _first(out, ("RotThrust", "LSShftFxa"))
    fm = _first(out, ("TFrlBrM",))
    return OutputSeries(t=t, wind_xy=np.column_stack([wx, wy]), yaw=yaw, furl=furl, yaw_rate=yaw_rate,
                        furl_rate=furl_rate, rotor_speed=out.si(rs, "rate") if rs else None,
                        thrust=out.si(thr, "force") if thr else None,
                        furl_moment=out.si(fm, "moment") if fm else None, wind_z=wz)


def output_to_bag(path, bag_path, start_time_ns: int = 0) -> Path:
    """Convert an OpenFAST result into a bag of the project layout; returns the bag path.

    /wind from the hub wind (X, Y -> ENU x, y), /joint_states yaw = NacYaw, furl = TailFurl (rad,
    rad/s; efforts NaN: OpenFAST writes no generalized moments of these joints), rotor = RotSpeed
    when written, /rotor/thrust force x = RotThrust (N, along the shaft, frame `rotor`). Stamps are
    the file's own time (from start_time_ns).
    """
    from furl_twin.io.bag import write_run_bag

    s = output_series(read_output(path))
    n = s.t.size
    nan = np.full(n, np.nan)
    thrust = np.zeros((n, 3))
    thrust[:, 0] = s.thrust if s.thrust is not None else np.nan
    bag = Path(bag_path)
    if bag.exists():
        raise OpenFastError(f"bag {bag}: already exists (remove it or choose another name)")
    wind = s.wind_xy if s.wind_z is None else np.column_stack([s.wind_xy, s.wind_z])
    write_run_bag(bag, s.t, wind, s.yaw, s.furl, s.yaw_rate, s.furl_rate, nan, nan, thrust,
                  rotor_speed=s.rotor_speed, start_time_ns=start_time_ns)
    return bag
