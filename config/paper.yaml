# The furling turbine of Audierne et al. (2010), "Analysis of the furling behavior of small wind
# turbines", Applied Energy 87, 2278-2292: Table 3 design values, and every value the paper does not
# give chosen here and justified. This file is also a ROS 2 parameter file:
#   ros2 run furl_twin sim --ros-args --params-file config/paper.yaml
# Calibration targets (MODEL_NOTES.md, "What the paper reports"): v_enter ~ 10.5 m/s and
# v_exit ~ 9.5 m/s at MT = 8 kg; yaw jumps to ~45 deg at v_enter then creeps to the stop at
# ~68 deg; v_enter ~ 14 m/s at the design point (MT = 13 kg). docs/validation.md has the results.
furl_twin_sim:
  ros__parameters:
    # --- turbine
    name: paper
    J_gy: 4.0          # [kg m^2] not given; 3-blade 1.1 m rotor (~2.5 kg m^2 about the yaw axis at L4 = 0.22 m) + nacelle. Does not change steady states.
    hub_height: 18.0   # [m] not given; a small turbine on an 18 m mast (the IEC gust and Kaimal turbulence scale: gust:/turbulent: hub=)
    # --- geometry (paper Table 3; signs restored as in MODEL_NOTES.md)
    parametrization: paper
    L1: -0.11          # [m] furl axis on the rotor's side of the yaw axis
    L2: 0.033          # [m]
    L3: 1.01           # [m]
    L4: 0.22           # [m]
    L5: 0.11           # [m]
    dL3: 0.43          # [m]
    dL4: 0.034         # [m]
    beta_deg: 0.0      # [deg]
    gamma_deg: 18.75   # [deg]
    # --- tail
    MT: 13.0           # [kg] design value (the paper's Fig. 4 studies 7-14 kg)
    J_ot: 1.5          # [kg m^2] not given; boom + vane about their centre of mass, parallel to the furl axis (a 0.45 m vane at 0.43 m from the COM dominates)
    # --- rotor (not given in the paper: designed here, see config/airfoils/paper_blade.dat)
    rotor_model: fixed_tsr   # the paper's policy: rotor at its operating tip-speed ratio
    blade_file: airfoils/paper_blade.dat
    n_blades: 3
    R: 1.1             # [m] C_T R^2 ~ 0.95 m^2 puts v_enter near 10.5 m/s at 8 kg (MODEL_NOTES.md)
    R_hub: 0.12        # [m]
    pitch_deg: 0.0
    tsr: 6.1           # peak-CP tip-speed ratio of the BEM tables (CP 0.435, CT 0.79)
    a_shift: 0.11      # the paper's a (0.15 in the paper with its own rotor); calibrated with the furl friction below for the onset and the hysteresis
    thrust_direction: wind   # along the wind: the paper's L4 results need it (MODEL_NOTES.md)
    thrust_scale: 1.0
    # --- vane (not given: a flat plate)
    vane_area: 1.2     # [m^2] not given; large because the vane sits in the rotor's wake: with it the low-wind misalignment is ~7 deg (0.45 m^2 gives ~30 deg)
    vane_polar: flat_plate
    vane_cl_alpha: 3.0 # [1/rad] flat plate of aspect ratio ~2 (2 pi AR / (2 + AR) ~ pi)
    vane_stall_deg: 20.0
    vane_cd_max: 1.2
    vane_cd0: 0.02
    vane_lift_scale: 1.0
    # --- wake (paper Eqs. 37-45)
    wake_model: parabolic
    wake_depth: 0.35   # K = 0.7 a ~ 0.21 at the vane. Calibrated: the full near-wake deficit at 0.77 D (~1.8 a, wake_depth 0.9) leaves the vane 20 % of the dynamic pressure and the turbine 15-17 deg off the wind at low wind, against the paper's ~3 deg (Fig. 13)
    wake_width: 1.0
    # --- stops (paper Eq. 36; angles not given)
    furl_lower_deg: 0.0      # the tail rests on it, pressed by gravity (M_T g L3 sin gamma)
    furl_upper_deg: 66.0     # ~66 deg of furl gives the paper's ~68 deg of yaw at the stop
    k_lower: 20000.0   # [N m/rad] stiff: < 0.3 deg penetration under the tail's weight
    k_upper: 20000.0
    c_lower: 300.0     # [N m s/rad] damps the contact without chatter
    c_upper: 300.0
    # --- friction (not given)
    yaw_viscous: 2.0   # [N m s/rad]
    furl_viscous: 2.0  # [N m s/rad]
    yaw_coulomb: 0.0
    furl_coulomb: 2.0  # [N m] dry friction of the furl hinge: what gives the paper's ~1-1.8 m/s hysteresis (a frictionless model gives ~0.2 m/s)
    static_ratio: 1.2
    stick_rate: 0.001
    # --- environment
    rho: 1.225
    g: 9.81
    # --- initial state
    yaw0_deg: 0.0
    furl0_deg: 0.0
    # --- integrator
    dt: 0.01
