# The monitor's observer tuning for config/swrt.yaml (furl-twin monitor --tuning config/monitor/swrt_tuning.yaml);
# the fields not given keep ObserverTuning's defaults (docs/monitor.md).
# A free_speed rotor tells the rotor-effective wind through its dynamics (the generator table relaxes the
# speed in about 0.3 s), a weaker tie than a fixed-TSR rotor's: with the default 1 m/s the anemometer pulls
# the wind estimate to its own calibration error, and the healthy twin's yaw follows that wind, not the rotor's.
sigma_anemometer: 3.0  # [m/s]
