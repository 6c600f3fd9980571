# The monitor's observer tuning for config/swrt.yaml (furl-twin monitor --tuning config/monitor/swrt_tuning.yaml);
# the fields not given keep ObserverTuning's defaults (docs/monitor.md).
# A free_speed rotor tells the rotor-effective wind through its dynamics (the generator table relaxes the
# speed in about 0.3 s), a weaker tie than a fixed-TSR rotor's: with the default 1 m/s the anemometer pulls
# the wind estimate to its own calibration error, and the healthy twin's yaw follows that wind, not the rotor's.
sigma_anemometer: 3.0  # [m/s]
# The seized-tail signature's hinge dry friction: the default 20 N·m is nothing to the SWRT's tail moments (kN·m),
# and its twin furls almost as the healthy one does; 1 kN·m holds its tail on the stop in the 12-22 m/s winds
# of the monitor's bench and tests (0.5-2 kN·m name the same causes; docs/monitor.md, "The SWRT").
seized_furl_coulomb: 1000.0  # [N·m]
