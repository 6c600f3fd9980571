"""The paper's rotor aerodynamics: aligned-rotor BEM tables, thrust scaled by cos² of the yaw error.

Its thrust and torque are the chosen rotor-speed model's `aligned_loads` (dispatch), which read the
aligned tables; the force acts along the wind or the axis (thrust_direction) at the aerodynamic
centre shifted by a·R·sin(yaw error) (a_shift), plus the disk's yaw damping and torque reaction
(furl_twin.model.rotor.disk) with the moment arm² of the whole disk, (r_c·ê)² + ¼R²|ê|².
"""
from __future__ import annotations

from numba import njit

from furl_twin.fields import make
from furl_twin.model import dispatch, params as P
from furl_twin.model.component import Component
from furl_twin.model.rotor import disk

NAME = "cos2"
CODE = 0
FIELDS = (
    make("a_shift", "rotor", "-", "Paper's a: lateral shift of the rotor's aerodynamic centre, a·R·sin(yaw error) (0.5 = flat plate).", 0.15, lo=0.0, hi=0.5),
    make("thrust_direction", "rotor", "-", "Direction of the rotor force: 'wind' (reproduces the paper's L4 results) or 'axis' (the paper's Eq. 24, normal to the rotor plane).",
       "wind", kind="choice", choices=("wind", "axis")),
)
A_SHIFT, THRUST_AXIS = P.ROTOR_AERO_ARGS, P.ROTOR_AERO_ARGS + 1  # a_shift; 1 = thrust_direction 'axis'
COMPONENT = Component("rotor_aero", NAME, CODE, 'the paper: aligned-rotor BEM tables, thrust scaled by cos² of the yaw error, centre shifted by a_shift', FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def hub_loads(p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius,
              gnx, gny, gnz):
    """The rotor-aerodynamics contract (furl_twin.model.dispatch): (thrust N, torque N·m, mean
    induction, rotor speed rad/s, dΩ/dt, hub force (3) N in N, yaw moment N·m) for wind (wnx, wny, wz)
    in N at the rotor centre, the disk average (horizontal speed `speed`, direction (ux, uy)), axial
    wind v_axial, rotor speed om, yaw rate thd and generator torque gen; the rotor centre (rcx, rcy),
    its axis (ax, ay, az), the horizontal in-plane axis (latx, laty), the radius as the kernel has
    them, and the in-plane gradient (gnx, gny, gnz) 1/s of the axial wind across the disk.

    A sheared disk: each part of it takes the aligned rotor's ∂T/∂V at constant Ω (the tables'
    CTV, as the disk's yaw damping) times its own change of axial wind g·r, so the thrust moment
    about the centre is (∂T/∂V)(R²/4)(g × â) (the disk's second moment of area over its area R²/4);
    its yaw part is added."""
    thrust, torque, a_ind, om_now, omd = dispatch.aligned_loads(
        p[P.ROTOR_MODEL], speed, v_axial, ux, om, radius, p, gen, T, p[P.TSR0], p[P.DTSR], int(p[P.TSR_N]))
    if p[THRUST_AXIS] == 1.0:
        fx, fy, fz = thrust * ax, thrust * ay, thrust * az
    else:
        fx, fy, fz = thrust * ux, thrust * uy, 0.0
    shift = -p[A_SHIFT] * radius * uy  # a·R·sin(yaw error)
    acx = rcx - p[P.AC_OFF] * ax + shift * latx
    acy = rcy - p[P.AC_OFF] * ay + shift * laty
    q_rot = acx * fy - acy * fx + disk.yaw_terms(p, T, v_axial, om_now, thd, gen, torque, P.YAW_ARM2)
    if gnx != 0.0 or gny != 0.0:
        q_rot += disk.thrust_slope(p, T, v_axial, om_now) * 0.25 * radius * radius * (gnx * ay - gny * ax)
    return thrust, torque, a_ind, om_now, omd, fx, fy, fz, q_rot
