# SWRT imported from the OpenFAST deck reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.fst
# by: furl-twin import-openfast reference/swrt/SWRT_YFree_VS_EDG01/SWRT_YFree_VS_EDG01.fst -o config/swrt.yaml --no-fit
# Data files (blade table, airfoils, fin polar, generator table) are in swrt/.
# Frames and signs are OpenFAST's: NacYaw and TailFurl compare directly with yaw0/furl0 and the twin's traces.
# BEM switches of the deck: TipLoss=True, HubLoss=False, TanInd=True, AIDrag=False, TIDrag=False
furl_twin_sim:
  ros__parameters:
    # --- turbine
    name: swrt  # from the .fst name SWRT_YFree_VS_EDG01.fst
    J_gy: 149.6976  # [kg·m²] NacYIner 39.81 + hub 40.25 (HubMass at apex+HubCM, HubIner·sin²tilt) + blades 69.63 (3×10.85 kg at the apex, rotor inertia about the tilted shaft); tail excluded
    hub_height: 34.61888  # [m] TowerHt + rotor apex z = 34 + 0.61888 (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    # --- geometry
    parametrization: points  # OpenFAST points and axes in the nacelle frame
    dL4: 0.0  # [m] aerodynamic centre at the apex (no precone: the rotor plane passes through it)
    rotor_x: -0.7383439  # [m] rotor apex: OverHang·cos(ShftTilt) = -0.7456·cos(-8°) (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    rotor_y: 0.106  # [m] rotor apex: Yaw2Shft (SWRT_ED_Furl.dat)
    rotor_z: 0.6188795  # [m] rotor apex: Twr2Shft + OverHang·sin(ShftTilt) = 0.515112 + -0.7456·sin(-8°) (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    shaft_tilt_deg: -8.0  # [deg] ShftTilt (SWRT_YFree_VS_EDG01_ElastoDyn.dat); < 0 lifts the upwind end
    hinge_x: 0.318  # [m] TFrlPnt_n x (SWRT_ED_Furl.dat)
    hinge_y: 0.106  # [m] TFrlPnt_n y (SWRT_ED_Furl.dat)
    hinge_z: 0.47  # [m] TFrlPnt_n z (SWRT_ED_Furl.dat)
    furl_skew_deg: -45.2802  # [deg] TFrlSkew (SWRT_ED_Furl.dat)
    furl_tilt_deg: 78.7047  # [deg] TFrlTilt (SWRT_ED_Furl.dat)
    tail_cm_x: 1.7667  # [m] combined COM of BoomMass at BoomCM_n and TFinMass at TFinCM_n, x (SWRT_ED_Furl.dat)
    tail_cm_y: 0.106  # [m] combined COM of BoomMass at BoomCM_n and TFinMass at TFinCM_n, y (SWRT_ED_Furl.dat)
    tail_cm_z: 0.2668  # [m] combined COM of BoomMass at BoomCM_n and TFinMass at TFinCM_n, z (SWRT_ED_Furl.dat)
    vane_x: 2.7674  # [m] TFinRefP_n x (loads act there) (SWRT_AeroDyn_TFin.dat)
    vane_y: 0.106  # [m] TFinRefP_n y (loads act there) (SWRT_AeroDyn_TFin.dat)
    vane_z: 0.1262  # [m] TFinRefP_n z (loads act there) (SWRT_AeroDyn_TFin.dat)
    vane_skew_deg: 8.0  # [deg] chord heading of AeroDyn's fin frame EulerConstructZYX(TFinAngles = 0, -8, 8) (SWRT_AeroDyn_TFin.dat)
    vane_tilt_deg: 8.0  # [deg] chord elevation (trailing edge up) of the same frame
    vane_bank_deg: 0.0  # [deg] rotation of the span about the chord in the same frame
    # --- tail
    MT: 86.8  # [kg] BoomMass 86.8 + TFinMass 0 (SWRT_ED_Furl.dat)
    J_ot: 78.94611  # [kg·m²] TFrlIner 264.7 − Σ m·d² of boom and fin about the tail-furl axis (d_boom = 1.4629 m) (SWRT_ED_Furl.dat)
    # --- rotor
    rotor_model: free_speed  # GenDOF = True (SWRT_YFree_VS_EDG01_ElastoDyn.dat): rotor speed is a DOF
    J_rot: 109.3076  # [kg·m²] HubIner 7.71 + 3 blades × 33.7 (ElastoDyn second mass moment) + GenIner 0.5 × GBRatio² (SWRT_YFree_VS_EDG01_ElastoDyn.dat, SWRT_Blade.dat)
    blade_file: swrt/blade.dat  # SWRT_AeroDyn_blade.dat: r = HubRad + BlSpn, chord, twist; airfoils copied
    n_blades: 3  # NumBl (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    R: 2.9  # [m] TipRad (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    R_hub: 0.303  # [m] HubRad (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    pitch_deg: 11.44  # [deg] BlPitch(1) (SWRT_YFree_VS_EDG01_ElastoDyn.dat); PCMode = 0 (SWRT_YFree_VS_EDG01_ServoDyn.dat) keeps it fixed
    rotor_aero: skewed_bem  # BEM over azimuth in skewed inflow, as AeroDyn (SWRT_YFree_VS_EDG01_AeroDyn.dat, Skew_Mod = 1)
    skew_redistribution_factor: 1.472622  # Skew_Mod = 1, SkewRedistr_Mod = 1, SkewRedistrFactor default 15π/32 (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    skew_airfoil_loads: ua_cycle  # UA_Mod = 3, FLookup = True (SWRT_YFree_VS_EDG01_AeroDyn.dat): AeroDyn loads the elements with UnsteadyAero (Minnema/Pierce), run through the revolution at DTAero
    skew_end_nodes: aerodyn  # AeroDyn's BEMT holds the induction of its tip node (and hub node with HubLoss) at a = 1 (FixedInductions)
    ua_time_step: 0.001  # [s] DT (SWRT_YFree_VS_EDG01.fst; AeroDyn's DTAero says default)
    speed_of_sound: 335.0  # [m/s] SpdSound (SWRT_YFree_VS_EDG01.fst; AeroDyn says default)
    blade_flap: spring_hinge  # FlapDOF1 = True (SWRT_YFree_VS_EDG01_ElastoDyn.dat): the first flap mode as a spring-hinged blade
    blade_flap_inertia: 33.69921  # [kg·m²] ∫m r² dr about the apex, BMassDen (SWRT_Blade.dat), BldNodes elements
    blade_flap_frequency: 2.833998  # [Hz] first flap mode at rest: ∫EI φ''² / ∫m φ², BldFl1Sh, FlpStff (SWRT_Blade.dat)
    blade_flap_centrifugal: 1.318455  # K_cf/M of the same mode shape (SWRT_Blade.dat)
    blade_lock_number: 2.683034  # 8πρ∫c r³ dr / inertia: BlChord (SWRT_AeroDyn_blade.dat), AirDens
    blade_flap_damping_ratio: 0.03  # BldFlDmp(1) (SWRT_Blade.dat) / 100
    blade_flap_aero_damping: ua  # AeroDyn re-solves every element's induction each step, so the flap rate's damping is the skewed BEM's own, not the frozen-induction Lock number's; its elements are loaded by UnsteadyAero, whose lag acts on it too
    blade_flap_axis_deg: 11.44  # [deg] BlPitch(1) (SWRT_YFree_VS_EDG01_ElastoDyn.dat) + φ²-mass-weighted StrcTwst (SWRT_Blade.dat): ElastoDyn turns its modes with them
    blade_flap_shape_damping: 1.078222  # BldFl1Sh φ, BMassDen (SWRT_Blade.dat), BlChord: (∫c r φ²/∫m φ²)/(∫c r³/∫m r²)
    blade_flap_shape_gyro: 0.9302308  # ∫m r φ·∫c r² φ/(∫m r²·∫c r φ²) of the same shape (SWRT_Blade.dat)
    blade_flap_shape_load: 0.9761264  # (∫c r² φ)²/(∫c r³·∫c r φ²) of the same shape (SWRT_Blade.dat)
    blade_flap_first_moment: 17.32322  # [kg·m] ∫m r dr about the apex, BMassDen (SWRT_Blade.dat), BldNodes elements
    blade_flap_shape_gravity: 0.8418066  # ∫m φ·∫c r² φ/(∫m r·∫c r φ²) of the same shape (SWRT_Blade.dat)
    blade_flap_shape_coning: 1.610027  # (∫c r² φ/∫m φ²)/(∫c r³/∫m r²)·∫c r² φ'/∫c r² of the same shape (SWRT_Blade.dat)
    blade_flap_coning: true  # ElastoDyn deflects the blades under their thrust and AeroDyn loads the deflected elements, so a coned blade takes the in-plane wind along it
    blade_flap_static: modes  # FlapDOF1 = FlapDOF2 = True (SWRT_YFree_VS_EDG01_ElastoDyn.dat): the steady response of both flap modes, tabulated; the hinge adds what the weight and the yaw rate make
    blade_modes_file: swrt/elastodyn_blade.dat  # SWRT_Blade.dat, copied (its BldFl1Sh, BldFl2Sh, BMassDen, FlpStff, BldFlDmp)
    blade_modes_nodes: 15  # BldNodes (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    thrust_scale: 1.0  # no calibration: BEM as computed
    bem_tip_loss: true  # TipLoss (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    bem_hub_loss: false  # HubLoss (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    bem_tangential_induction: true  # TanInd (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    bem_axial_drag: false  # AIDrag (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    bem_tangential_drag: false  # TIDrag (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    gear_ratio: 1.0  # GBRatio (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    # --- vane
    vane_area: 1.017  # [m²] TFinArea (SWRT_AeroDyn_TFin.dat)
    vane_polar: swrt/TailPlate.dat  # AFNames(1) (TFinAFID), copied (SWRT_YFree_VS_EDG01_AeroDyn.dat)
    vane_lift_scale: 1.0  # no calibration: the polar as given
    # --- wake
    wake_model: none  # TFinIndMod = 0 (SWRT_AeroDyn_TFin.dat): the fin sees the free wind, no rotor induction
    # --- stops
    furl_lower_deg: 3.0  # [deg] TFrlDSSP (SWRT_ED_Furl.dat)
    furl_upper_deg: 85.0  # [deg] TFrlUSSP (SWRT_ED_Furl.dat)
    k_lower: 17000.0  # [N·m/rad] TFrlDSSpr (SWRT_ED_Furl.dat)
    k_upper: 1000.0  # [N·m/rad] TFrlUSSpr (SWRT_ED_Furl.dat)
    c_lower: 137.0  # [N·m·s/rad] TFrlDSDmp (SWRT_ED_Furl.dat)
    c_upper: 1000.0  # [N·m·s/rad] TFrlUSDmp (SWRT_ED_Furl.dat)
    furl_lower_damper_deg: 0.0  # [deg] TFrlDSDP (SWRT_ED_Furl.dat): the down-stop damper acts below it
    furl_upper_damper_deg: 85.0  # [deg] TFrlUSDP (SWRT_ED_Furl.dat): the up-stop damper acts above it
    furl_preload: 0.0  # [N·m] none in OpenFAST's standard tail-furl model
    # --- friction
    yaw_viscous: 0.0  # [N·m·s/rad] YawDamp (SWRT_YFree_VS_EDG01_ServoDyn.dat); YawFrctMod = 0 (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    furl_viscous: 10.0  # [N·m·s/rad] TFrlDmp (SWRT_ED_Furl.dat)
    yaw_coulomb: 0.0  # [N·m] YawFrctMod = 0 (SWRT_YFree_VS_EDG01_ElastoDyn.dat): no yaw friction
    furl_coulomb: 0.0  # [N·m] none in OpenFAST's standard tail-furl model
    # --- generator
    generator_model: table  # VSContrl = 3 (SWRT_YFree_VS_EDG01_ServoDyn.dat): torque from spd_trq.dat
    generator_table: swrt/spd_trq.dat  # copied from SWRT_YFree_VS_EDG01/spd_trq.dat (rpm, N·m on the generator shaft)
    # --- environment
    rho: 1.0  # [kg/m³] AirDens (SWRT_YFree_VS_EDG01.fst; AeroDyn says default)
    g: 9.81  # [m/s²] Gravity (SWRT_YFree_VS_EDG01.fst)
    # --- initial
    yaw0_deg: 0.0  # [deg] NacYaw (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
    furl0_deg: 0.0  # [deg] TailFurl (SWRT_ED_Furl.dat)
    rpm0: 188.0  # [rpm] RotSpeed (SWRT_YFree_VS_EDG01_ElastoDyn.dat)
