"""Every configurable field, described once.

This table is the single source for the strict config check (`furl_twin.io.config`), the ROS
parameter descriptors (`furl_twin.ros`), live parameter changes (`Twin.set_params`) and
`docs/config.md`. Values are stored in the units given here (SI; angles whose names end in
`_deg` are degrees at the edge and converted to radians by the model builder).
"""
from __future__ import annotations

from dataclasses import replace
from typing import Any

from furl_twin.errors import ConfigError
from furl_twin.fields import REQUIRED, Field, make
from furl_twin.model import registry
from furl_twin.model.component import Component

_f = make

_TURBINE: tuple[Field, ...] = (
    # --- turbine -----------------------------------------------------------------------------
    _f("name", "turbine", "-", "Short name of the turbine.", "turbine", kind="str", live=False),
    _f("J_gy", "turbine", "kg·m²", "Inertia of the turbine (nacelle, generator, rotor) about the yaw axis.", lo=1e-3, hi=1e5),
    _f("hub_height", "turbine", "m", "Rotor centre height above the ground (OpenFAST TowerHt + the apex height): the default `hub=` of the gust: and turbulent: winds (IEC turbulence scale) in run, up and sim.",
       18.0, lo=0.5, hi=200.0, live=False),
    # --- geometry ----------------------------------------------------------------------------
    _f("parametrization", "geometry", "-", "How the geometry is given: the paper's lengths and angles, or points and axes in the nacelle frame (OpenFAST style).",
       "paper", kind="choice", choices=("paper", "points"), live=False),
    _f("L1", "geometry", "m", "Lateral distance yaw axis -> furl axis; > 0 puts the furl axis on the side opposite the rotor centre.", lo=-1.0, hi=1.0, only_for="paper"),
    _f("L2", "geometry", "m", "Longitudinal (downwind) distance yaw axis -> furl axis.", lo=-1.0, hi=3.0, only_for="paper"),
    _f("L3", "geometry", "m", "Furl axis -> tail centre of mass, in the plane normal to the furl axis.", lo=0.05, hi=10.0, only_for="paper"),
    _f("L4", "geometry", "m", "Yaw axis -> rotor centre, along the rotor axis (upwind).", lo=0.0, hi=3.0, only_for="paper"),
    _f("L5", "geometry", "m", "Yaw axis -> rotor centre, across the rotor axis (the eccentricity; > 0 = to the left looking downwind).", lo=-1.0, hi=1.0, only_for="paper"),
    _f("dL3", "geometry", "m", "Tail centre of mass -> vane aerodynamic centre, along the boom.", 0.0, lo=-5.0, hi=5.0, only_for="paper"),
    _f("dL4", "geometry", "m", "Rotor centre -> rotor aerodynamic centre, along the rotor axis (upwind).", 0.0, lo=-1.0, hi=1.0),
    _f("beta_deg", "geometry", "deg", "Furl-axis tilt about the lateral axis; > 0 leans the axis top downwind (backwards).", 0.0, lo=-30.0, hi=30.0, only_for="paper"),
    _f("gamma_deg", "geometry", "deg", "Lateral tilt of the furl axis; > 0 makes a fold of the tail towards the rotor side lift the tail.", lo=-60.0, hi=60.0, only_for="paper"),
    _f("rotor_x", "geometry", "m", "Rotor centre (apex) x in the nacelle frame (negative = upwind of the yaw axis; OpenFAST OverHang).", lo=-5.0, hi=5.0, only_for="points"),
    _f("rotor_y", "geometry", "m", "Rotor centre y (left) in the nacelle frame (OpenFAST Yaw2Shft).", lo=-2.0, hi=2.0, only_for="points"),
    _f("rotor_z", "geometry", "m", "Rotor centre height above the yaw bearing (OpenFAST Twr2Shft).", 0.0, lo=-2.0, hi=5.0, only_for="points"),
    _f("shaft_tilt_deg", "geometry", "deg", "Rotor shaft tilt (OpenFAST ShftTilt; negative = upwind end up).", 0.0, lo=-30.0, hi=30.0, only_for="points"),
    _f("hinge_x", "geometry", "m", "A point on the furl axis, x (OpenFAST TFrlPnt).", lo=-5.0, hi=10.0, only_for="points"),
    _f("hinge_y", "geometry", "m", "A point on the furl axis, y.", lo=-5.0, hi=5.0, only_for="points"),
    _f("hinge_z", "geometry", "m", "A point on the furl axis, z.", lo=-5.0, hi=5.0, only_for="points"),
    _f("furl_skew_deg", "geometry", "deg", "Furl-axis skew: heading of its horizontal projection from x_N (OpenFAST TFrlSkew).", lo=-180.0, hi=180.0, only_for="points"),
    _f("furl_tilt_deg", "geometry", "deg", "Furl-axis tilt above the horizontal plane (OpenFAST TFrlTilt).", lo=30.0, hi=90.0, only_for="points"),
    _f("tail_cm_x", "geometry", "m", "Tail centre of mass at zero furl, x (OpenFAST BoomCM, with the fin mass merged).", lo=-5.0, hi=10.0, only_for="points"),
    _f("tail_cm_y", "geometry", "m", "Tail centre of mass at zero furl, y.", lo=-5.0, hi=5.0, only_for="points"),
    _f("tail_cm_z", "geometry", "m", "Tail centre of mass at zero furl, z.", lo=-5.0, hi=5.0, only_for="points"),
    _f("vane_x", "geometry", "m", "Vane aerodynamic centre at zero furl, x (OpenFAST TFinCP or reference point).", lo=-5.0, hi=10.0, only_for="points"),
    _f("vane_y", "geometry", "m", "Vane aerodynamic centre at zero furl, y.", lo=-5.0, hi=5.0, only_for="points"),
    _f("vane_z", "geometry", "m", "Vane aerodynamic centre at zero furl, z.", lo=-5.0, hi=5.0, only_for="points"),
    _f("vane_skew_deg", "geometry", "deg", "Vane chord heading from x_N at zero furl (OpenFAST TFinSkew).", 0.0, lo=-180.0, hi=180.0, only_for="points"),
    _f("vane_tilt_deg", "geometry", "deg", "Vane chord tilt above horizontal at zero furl (OpenFAST TFinTilt).", 0.0, lo=-90.0, hi=90.0, only_for="points"),
    _f("vane_bank_deg", "geometry", "deg", "Vane bank about its chord at zero furl (OpenFAST TFinBank; 0 = vertical vane).", 0.0, lo=-90.0, hi=90.0, only_for="points"),
    # --- tail ----------------------------------------------------------------------------------
    _f("MT", "tail", "kg", "Tail (boom + vane) mass.", lo=0.1, hi=1000.0),
    _f("J_ot", "tail", "kg·m²", "Tail inertia about an axis through its centre of mass parallel to the furl axis.", lo=0.0, hi=1e4),
    # --- rotor ---------------------------------------------------------------------------------
    _f("rotor_model", "rotor", "-", "Rotor speed model", kind="choice", live=False),
    _f("blade_file", "rotor", "-", "Blade table (r, chord, twist, airfoil) relative to the config file.", kind="path", live=False, tables=True),
    _f("n_blades", "rotor", "-", "Number of blades.", 3, lo=1, hi=10, kind="int", live=False, tables=True),
    _f("R", "rotor", "m", "Rotor (tip) radius.", lo=0.1, hi=20.0, live=False, tables=True),
    _f("R_hub", "rotor", "m", "Hub radius (blade root).", lo=0.0, hi=5.0, live=False, tables=True),
    _f("pitch_deg", "rotor", "deg", "Blade pitch.", 0.0, lo=-30.0, hi=90.0, live=False, tables=True),
    _f("rotor_aero", "rotor", "-", "Rotor aerodynamics", kind="choice", live=False, tables=True),
    _f("thrust_scale", "rotor", "-", "Calibration factor on the BEM thrust (and torque).", 1.0, lo=0.1, hi=3.0),
    _f("bem_tip_loss", "rotor", "-", "BEM: Prandtl tip loss (AeroDyn TipLoss).", True, kind="bool", live=False, tables=True),
    _f("bem_hub_loss", "rotor", "-", "BEM: Prandtl hub loss (AeroDyn HubLoss).", True, kind="bool", live=False, tables=True),
    _f("bem_tangential_induction", "rotor", "-", "BEM: tangential induction (AeroDyn TanInd).", True, kind="bool", live=False, tables=True),
    _f("bem_axial_drag", "rotor", "-", "BEM: drag in the axial induction (AeroDyn AIDrag).", True, kind="bool", live=False, tables=True),
    _f("bem_tangential_drag", "rotor", "-", "BEM: drag in the tangential induction (AeroDyn TIDrag).", True, kind="bool", live=False, tables=True),
    # --- vane ----------------------------------------------------------------------------------
    _f("vane_model", "vane", "-", "Tail vane aerodynamics", kind="choice", live=False),
    _f("vane_area", "vane", "m²", "Vane planform area A_t.", lo=0.01, hi=20.0),
    _f("vane_polar", "vane", "-", "'flat_plate' (from cl_alpha, stall and cd_max) or a polar file path relative to the config.", "flat_plate", kind="str", live=False, tables=True),
    _f("vane_cl_alpha", "vane", "1/rad", "Vane lift slope below stall (flat_plate polar; 2π thin airfoil, ≈ 3 for a low aspect ratio plate).", 3.0, lo=0.1, hi=7.0, live=False, tables=True),
    _f("vane_stall_deg", "vane", "deg", "Vane stall angle (flat_plate polar).", 20.0, lo=2.0, hi=60.0, live=False, tables=True),
    _f("vane_cd_max", "vane", "-", "Vane drag coefficient at 90° (flat_plate polar).", 1.2, lo=0.1, hi=2.5, live=False, tables=True),
    _f("vane_cd0", "vane", "-", "Vane drag coefficient at zero incidence (flat_plate polar).", 0.02, lo=0.0, hi=0.5, live=False, tables=True),
    _f("vane_lift_scale", "vane", "-", "Calibration factor on the vane force.", 1.0, lo=0.1, hi=3.0),
    # --- wake ----------------------------------------------------------------------------------
    _f("wake_model", "wake", "-", "Rotor near wake at the vane", kind="choice", live=False),
    # --- stops ---------------------------------------------------------------------------------
    _f("furl_lower_deg", "stops", "deg", "Lower furl stop (spring engages below it).", 0.0, lo=-180.0, hi=180.0),
    _f("furl_upper_deg", "stops", "deg", "Upper furl stop (spring engages above it).", lo=-180.0, hi=180.0),
    _f("k_lower", "stops", "N·m/rad", "Lower stop stiffness K_l (paper Eq. 36).", 2.0e4, lo=0.0, hi=1e8),
    _f("k_upper", "stops", "N·m/rad", "Upper stop stiffness.", 2.0e4, lo=0.0, hi=1e8),
    _f("c_lower", "stops", "N·m·s/rad", "Lower stop damper (avoids chatter).", 500.0, lo=0.0, hi=1e7),
    _f("c_upper", "stops", "N·m·s/rad", "Upper stop damper.", 500.0, lo=0.0, hi=1e7),
    _f("furl_lower_damper_deg", "stops", "deg", "Angle below which the lower damper acts (OpenFAST TFrlDSDP); default: the lower stop.", None, lo=-180.0, hi=180.0),
    _f("furl_upper_damper_deg", "stops", "deg", "Angle above which the upper damper acts (OpenFAST TFrlUSDP); default: the upper stop.", None, lo=-180.0, hi=180.0),
    _f("furl_preload", "stops", "N·m", "Spring preload pressing the tail onto its lower stop (0 = none).", 0.0, lo=0.0, hi=1e4),
    # --- friction ------------------------------------------------------------------------------
    _f("yaw_viscous", "friction", "N·m·s/rad", "Viscous friction of the yaw bearing (b1).", 0.0, lo=0.0, hi=1e6),
    _f("furl_viscous", "friction", "N·m·s/rad", "Viscous friction of the furl hinge (b2; OpenFAST TFrlDmp).", 0.0, lo=0.0, hi=1e6),
    _f("yaw_coulomb", "friction", "N·m", "Dry (Coulomb) friction moment of the yaw bearing while sliding.", 0.0, lo=0.0, hi=1e5),
    _f("furl_coulomb", "friction", "N·m", "Dry (Coulomb) friction moment of the furl hinge while sliding.", 0.0, lo=0.0, hi=1e5),
    _f("static_ratio", "friction", "-", "Static (sticking) / sliding friction ratio (Karnopp stick-slip law).", 1.0, lo=1.0, hi=5.0),
    _f("stick_rate", "friction", "rad/s", "Rate below which a joint with dry friction is treated as sticking.", 1e-3, lo=1e-6, hi=0.1),
    # --- generator -----------------------------------------------------------------------------
    _f("generator_model", "generator", "-", "Generator torque on the shaft", kind="choice", live=False),
    # --- environment ---------------------------------------------------------------------------
    _f("rho", "environment", "kg/m³", "Air density.", 1.225, lo=0.5, hi=1.6),
    _f("g", "environment", "m/s²", "Gravity.", 9.81, lo=9.7, hi=9.9),
    # --- initial -------------------------------------------------------------------------------
    _f("yaw0_deg", "initial", "deg", "Initial yaw (heading of the rotor axis, CCW from east).", 0.0, lo=-360.0, hi=360.0, live=False),
    _f("furl0_deg", "initial", "deg", "Initial furl angle.", 0.0, lo=-180.0, hi=180.0, live=False),
    _f("rpm0", "initial", "rpm", "Initial rotor speed (free_speed).", 0.0, lo=0.0, hi=5000.0, live=False),
    # --- integrator ----------------------------------------------------------------------------
    _f("dt", "integrator", "s", "Largest physics step (RK4); the twin picks a smaller one if the stops or the tail pendulum need it.", 0.01, lo=1e-5, hi=0.05, live=False),
)



def _model_choice(f: Field) -> Field:
    """A model choice field with its registered models as choices, each described in its help, the
    kind's first registered model its default (registry.MODULES)."""
    models = list(registry.BY_CHOICE[f.name].values())
    listed = [f"'{c.name}' ({c.summary})" if c.summary else f"'{c.name}'" for c in models]
    text = listed[0] if len(listed) == 1 else ", ".join(listed[:-1]) + " or " + listed[-1]
    return replace(f, choices=tuple(c.name for c in models), default=models[0].name, description=f"{f.description}: {text}.")


def _with_models(fields: tuple[Field, ...]) -> tuple[Field, ...]:
    """The fields, each model choice followed by its models' own fields (recursively)."""
    out: list[Field] = []
    for f in fields:
        if f.name in registry.MODEL_FIELDS:
            out.append(_model_choice(f))
            for c in registry.BY_CHOICE[f.name].values():
                out.extend(_with_models(c.fields))
        else:
            out.append(f)
    return tuple(out)


#: the turbine's fields and, after each model choice, the chosen models' own fields
FIELDS: tuple[Field, ...] = _with_models(_TURBINE)
BY_NAME: dict[str, Field] = {f.name: f for f in FIELDS}
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(f.section for f in FIELDS))
LIVE_NAMES: tuple[str, ...] = tuple(f.name for f in FIELDS if f.live and f.kind in ("float", "int", "choice"))


#: the fields whose value names a file (resolved relative to the config) and their values that name none
PATH_FIELDS: tuple[str, ...] = ("blade_file", "vane_polar", "generator_table", "blade_modes_file")
NOT_A_FILE: tuple[str, ...] = ("flat_plate", "none")


def field(name: str) -> Field:
    """The field called `name`, or a ConfigError listing the known names."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise ConfigError(f"unknown parameter {name!r} (known: {', '.join(BY_NAME)})") from None


def applies(f: Field, parametrization: str) -> bool:
    return f.only_for is None or f.only_for == parametrization


def validate_values(values: dict[str, Any], given: Any = None) -> dict[str, Any]:
    """Check a flat {name: value} mapping against the table and fill defaults.

    Unknown names, missing required values, fields of the other geometry parametrization and the
    own fields of models that are not chosen are refused; the result has every applicable field
    (a model's own fields keep their defaults while another model is chosen). `given` names the
    values whose model must be chosen (default: all of `values`): the changed names when `values`
    merges changes over a validated mapping or over a file (whose own fields `check_models`
    checks against the file's own choices).
    """
    for name in values:
        field(name)
    par = BY_NAME["parametrization"].check(values.get("parametrization", "paper"))
    out: dict[str, Any] = {}
    for f in FIELDS:
        if not applies(f, par):
            if name_in(values, f.name):
                raise ConfigError(f"{f.section}.{f.name}: does not apply to geometry parametrization {par!r}")
            continue
        if f.name in values and values[f.name] is not None:
            out[f.name] = f.check(values[f.name])
        elif f.default is REQUIRED:
            raise ConfigError(f"{f.section}.{f.name}: missing (required, {f.unit}: {f.description})")
        else:
            out[f.name] = f.default
    check_combination(out)
    check_models({**values, **{c: out[c] for c in registry.MODEL_FIELDS}}, values.keys() if given is None else given)
    return out


def models(v: dict[str, Any]) -> tuple[Component, ...]:
    """The models that validated values `v` choose, each choice that applies (blade_flap only under a
    rotor_aero that has it): what the twin and the table builder ask for their terms and tables."""
    return tuple(registry.component(c, v[c]) for c in registry.MODEL_FIELDS if c in v and field_active(v, c))


def dofs(v: dict[str, Any]) -> frozenset[str]:
    """The state columns that the models chosen in `v` make degrees of freedom besides yaw and furl."""
    return frozenset(d for m in models(v) for d in m.dofs)


def model_active(v: dict[str, Any], choice: str, name: str) -> bool:
    """Whether model `name` of `choice` is the one chosen in `v` (a missing choice takes its
    default) and its own choice field applies: blade_flap only counts under rotor_aero 'skewed_bem'."""
    return v.get(choice, BY_NAME[choice].default) == name and field_active(v, choice)


def field_active(v: dict[str, Any], name: str) -> bool:
    """Whether field `name` matters with the models chosen in `v`."""
    owners = registry.OWNERS.get(name)
    return owners is None or any(model_active(v, c, m) for c, m in owners)


def check_models(values: dict[str, Any], given=None) -> None:
    """Refuse a model's own field set (in `given`, default all of `values`) while `values` choose
    another model: a value that would have no effect is a mistake, not a setting."""
    names = values if given is None else given
    for c in registry.MODEL_FIELDS:
        if name_in(values, c):
            BY_NAME[c].check(values[c])  # an unknown model is that choice's error, not its fields'
    for f in FIELDS:
        if f.name in names and name_in(values, f.name) and not field_active(values, f.name):
            owners = " or ".join(f"{c} {m!r}" for c, m in registry.OWNERS[f.name])
            now = ", ".join(f"{c} is {values.get(c, BY_NAME[c].default)!r}"
                            for c in dict.fromkeys(c for c, _ in registry.OWNERS[f.name]))
            raise ConfigError(f"{f.section}.{f.name}: applies only with {owners} ({now}); remove it or choose that model")


def name_in(values: dict[str, Any], name: str) -> bool:
    return name in values and values[name] is not None


def check_combination(v: dict[str, Any]) -> None:
    """Refuse combinations of individually valid values that break the model (the chosen models' own
    checks included)."""
    if v["furl_upper_deg"] <= v["furl_lower_deg"]:
        raise ConfigError(
            f"stops.furl_upper_deg: {v['furl_upper_deg']:g} deg must be above stops.furl_lower_deg {v['furl_lower_deg']:g} deg")
    if v["R_hub"] >= v["R"]:
        raise ConfigError(f"rotor.R_hub: {v['R_hub']:g} m must be below rotor.R {v['R']:g} m")
    if v.get("parametrization") == "paper" and v["L3"] + v["dL3"] <= 0.05:
        raise ConfigError(f"geometry.dL3: L3 + dL3 = {v['L3'] + v['dL3']:g} m puts the vane on the furl axis (must be > 0.05 m)")
    for model in models(v):
        if model.check is not None:
            model.check(v)
