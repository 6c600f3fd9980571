"""Wind sources (sim layer: pure numpy, no file I/O).

Every source is a `WindSource`: `velocity(t)` -> (vx, vy) in world ENU m/s with shape
`np.shape(t) + (2,)`, `speed_direction(t)` -> (speed m/s, meteorological direction deg),
`duration` (s or None), `describe()`, and `variant(index)` for fleets (see `base`).
Specs (`constant:10`, `turbulent:10,0.15,3`, ...) are parsed by `furl_twin.io.wind_spec`.
"""
from furl_twin.sim.wind.base import FIELD_CHANNELS, FixedDirectionSource, WindSource
from furl_twin.sim.wind.gust import (EOG_PERIOD_S, IEC_CATEGORY_IREF, IEC_CLASS_VREF,
                                     ExtremeOperatingGust, eog_shape, iec_v_gust, turbulence_scale_m)
from furl_twin.sim.wind.simple import Constant, Ramp, Sine, Tabulated, UpDown
from furl_twin.sim.wind.turbulent import Turbulent, kaimal_spectrum

__all__ = [
    "WindSource", "FixedDirectionSource", "FIELD_CHANNELS", "Constant", "Sine", "Ramp", "UpDown", "Tabulated",
    "ExtremeOperatingGust", "Turbulent", "eog_shape", "iec_v_gust", "kaimal_spectrum",
    "turbulence_scale_m", "EOG_PERIOD_S", "IEC_CLASS_VREF", "IEC_CATEGORY_IREF",
]
