"""The wind, in one package (as InflowWind is one module of OpenFAST): specs, sources, readers.

Every source is a `WindSource`: `velocity(t)` -> (vx, vy) in world ENU m/s with shape
`np.shape(t) + (2,)`, `speed_direction(t)` -> (speed m/s, meteorological direction deg),
`duration` (s or None), `describe()`, and `variant(index)` for fleets (see `base`).
Every source is also a field: `velocity_at(t, points)` and `linear_field(t, centre, radius)` (see
`base`); the spatial ones are `Sheared` (a shear profile on any source, `shear`), `UniformShearWind`
(an OpenFAST uniform wind file's shear columns, `uniform`), `GridField` (a TurbSim box, `grid`) and
`FullField` (a generated IEC Kaimal/Veers box, `fullfield`).
Specs (`constant:10`, `turbulent:10,0.15,3`, `log:FILE`, ...) are parsed by `spec.parse_wind_spec`;
the file kinds are read by `windlog` (dispatch, `.wnd`, bags), `fieldlog` (CSV and logger text) and
`turbsim` (`.bts`). The sources themselves are pure numpy; the readers are the package's only I/O.
"""
from furl_twin.wind.base import FIELD_CHANNELS, FixedDirectionSource, WindSource
from furl_twin.wind.gust import (EOG_PERIOD_S, IEC_CATEGORY_IREF, IEC_CLASS_VREF,
                                     ExtremeOperatingGust, eog_shape, iec_v_gust, turbulence_scale_m)
from furl_twin.wind.simple import Constant, Ramp, Sine, Tabulated, UpDown
from furl_twin.wind.turbulent import Turbulent, kaimal_spectrum
from furl_twin.wind.grid import GridField
from furl_twin.wind.fullfield import FullField
from furl_twin.wind.shear import Profile, Sheared
from furl_twin.wind.uniform import UniformShearWind

__all__ = [
    "WindSource", "FixedDirectionSource", "FIELD_CHANNELS", "Constant", "Sine", "Ramp", "UpDown", "Tabulated",
    "ExtremeOperatingGust", "Turbulent", "eog_shape", "iec_v_gust", "kaimal_spectrum",
    "turbulence_scale_m", "EOG_PERIOD_S", "IEC_CLASS_VREF", "IEC_CATEGORY_IREF",
    "GridField", "FullField", "Profile", "Sheared", "UniformShearWind",
]
