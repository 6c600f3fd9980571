# Fitted by furl-twin fit-paper from config/paper.yaml: thrust_scale, a_shift, vane_area, vane_lift_scale, wake_depth, furl_coulomb, yaw_viscous, J_gy, J_ot
# cost 128.41 -> 52.14; targets met: v_exit_8kg, hyst_l4_min
# every other value is paper.yaml's, with its reason there; docs/validation.md section 1 tables every target
furl_twin_sim:
  ros__parameters:
    # --- turbine
    name: paper_fitted
    J_gy: 8.0  # [kg·m²] fitted to the paper's results (was 4); bounds 2..8: yaw inertia of a 2.2 m, 3-blade rotor at L4 ≈ 0.22 m plus nacelle
    hub_height: 18.0  # [m]
    # --- geometry
    parametrization: paper
    L1: -0.11  # [m]
    L2: 0.033  # [m]
    L3: 1.01  # [m]
    L4: 0.22  # [m]
    L5: 0.11  # [m]
    dL3: 0.43  # [m]
    dL4: 0.034  # [m]
    beta_deg: 0.0  # [deg]
    gamma_deg: 18.75  # [deg]
    # --- tail
    MT: 13.0  # [kg]
    J_ot: 3.0  # [kg·m²] fitted to the paper's results (was 1.5); bounds 0.8..3: boom and vane about their centre of mass
    # --- rotor
    rotor_model: fixed_tsr
    tsr: 6.1
    blade_file: airfoils/paper_blade.dat
    n_blades: 3
    R: 1.1  # [m]
    R_hub: 0.12  # [m]
    pitch_deg: 0.0  # [deg]
    a_shift: 0.1654  # fitted to the paper's results (was 0.11); bounds 0..0.3: the rotor's aerodynamic-centre shift in yaw: 0 (none) to 0.3 (well below a flat plate's 0.5; the paper used 0.15)
    thrust_direction: wind
    thrust_scale: 1.0585  # fitted to the paper's results (was 1); bounds 0.85..1.15: BEM thrust of an unknown rotor: ±15 % covers the spread of BEM against measured small rotors at the operating tip-speed ratio
    # --- vane
    vane_area: 0.5209  # [m²] fitted to the paper's results (was 1.2); bounds 0.45..1.5: a vane for a 2.2 m rotor: 0.45 m² (a common ~10 % of the swept area) to 1.5 m²
    vane_polar: flat_plate
    vane_cl_alpha: 3.0  # [1/rad]
    vane_stall_deg: 20.0  # [deg]
    vane_cd_max: 1.2
    vane_cd0: 0.02
    vane_lift_scale: 1.3  # fitted to the paper's results (was 1); bounds 0.7..1.3: vane lift slope against the flat plate's: a thin cambered or a low-aspect-ratio plate
    # --- wake
    wake_model: parabolic
    wake_depth: 0.0  # fitted to the paper's results (was 0.35); bounds 0..1: near-wake deficit at the vane as a multiple of 2a: none to the full far-wake value
    wake_width: 1.0
    # --- stops
    furl_lower_deg: 0.0  # [deg]
    furl_upper_deg: 66.0  # [deg]
    k_lower: 20000.0  # [N·m/rad]
    k_upper: 20000.0  # [N·m/rad]
    c_lower: 300.0  # [N·m·s/rad]
    c_upper: 300.0  # [N·m·s/rad]
    # --- friction
    yaw_viscous: 0.0  # [N·m·s/rad] fitted to the paper's results (was 2); bounds 0..10: yaw bearing's viscous friction (greased roller bearing: small)
    furl_viscous: 2.0  # [N·m·s/rad]
    yaw_coulomb: 0.0  # [N·m]
    furl_coulomb: 2.9673  # [N·m] fitted to the paper's results (was 2); bounds 0.5..4: dry friction of a bushed furl hinge carrying a 7–14 kg tail
    static_ratio: 1.2
    stick_rate: 0.001  # [rad/s]
    # --- environment
    rho: 1.225  # [kg/m³]
    g: 9.81  # [m/s²]
    # --- initial
    yaw0_deg: 0.0  # [deg]
    furl0_deg: 0.0  # [deg]
    # --- integrator
    dt: 0.01  # [s]
