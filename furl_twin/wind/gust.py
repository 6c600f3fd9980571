"""IEC 61400-1 (ed. 3 and 4, §6.3.3.2 / §6.3.2.2) extreme operating gust (EOG).

    V(t) = V_hub − 0.37 V_gust sin(3π τ/T) (1 − cos(2π τ/T)),  τ = t − t_start in [0, T], T = 10.5 s,
    V(t) = V_hub outside the gust;
    V_gust = min(1.35 (V_e1 − V_hub), 3.3 σ_1 / (1 + 0.1 D / Λ_1)),
    σ_1 = I_ref (0.75 V_hub + 5.6 m/s) (normal turbulence model), V_e1 = 0.8 · 1.4 V_ref,
    Λ_1 = 0.7 z_hub for z_hub <= 60 m, else 42 m.

The speed first dips, rises to V_hub + 0.74 V_gust at τ = T/2, dips again and recovers.
Defaults (documented choices, all overridable): turbine class I (V_ref = 50 m/s), turbulence
category A (I_ref = 0.16), rotor diameter 2.2 m and hub height 18 m (a small furling turbine of
the paper's size, R ≈ 1.1 m), gust start 5 s; `duration` = 2 t_start + T (the gust centred).
`v_gust_mps` replaces the class formula by a given V_gust (e.g. to match another code's file).
"""
from __future__ import annotations

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import FixedDirectionSource, check_number

#: IEC 61400-1 turbine classes: reference wind speed V_ref (m/s).
IEC_CLASS_VREF = {"I": 50.0, "II": 42.5, "III": 37.5}
#: IEC 61400-1 turbulence categories: reference turbulence intensity I_ref at 15 m/s (A+ is ed. 4).
IEC_CATEGORY_IREF = {"A+": 0.18, "A": 0.16, "B": 0.14, "C": 0.12}
#: EOG duration T (s).
EOG_PERIOD_S = 10.5


def turbulence_scale_m(hub_height_m: float) -> float:
    """IEC longitudinal turbulence scale parameter Λ_1 (m) at hub height."""
    return 0.7 * hub_height_m if hub_height_m <= 60.0 else 42.0


def eog_shape(x):
    """sin(3πx)(1 − cos 2πx) for x in [0, 1], 0 outside: V = V_hub − 0.37 V_gust · shape."""
    x = np.asarray(x, dtype=np.float64)
    inside = (x > 0.0) & (x < 1.0)
    return np.where(inside, np.sin(3.0 * np.pi * x) * (1.0 - np.cos(2.0 * np.pi * x)), 0.0)


def iec_v_gust(v_hub: float, turbine_class: str = "I", turbulence_category: str = "A",
               rotor_diameter_m: float = 2.2, hub_height_m: float = 18.0) -> float:
    """V_gust (m/s) of the IEC 61400-1 ed. 3/4 EOG for these class parameters."""
    v_ref = IEC_CLASS_VREF[turbine_class]
    i_ref = IEC_CATEGORY_IREF[turbulence_category]
    sigma_1 = i_ref * (0.75 * v_hub + 5.6)
    v_e1 = 0.8 * 1.4 * v_ref
    lam_1 = turbulence_scale_m(hub_height_m)
    return min(1.35 * (v_e1 - v_hub), 3.3 * sigma_1 / (1.0 + 0.1 * rotor_diameter_m / lam_1))


class ExtremeOperatingGust(FixedDirectionSource):
    """IEC 61400-1 EOG at hub speed `v_hub_mps`, starting at `t_start_s` (see module doc)."""

    def __init__(self, v_hub_mps: float, direction_deg: float = 270.0, *, t_start_s: float = 5.0,
                 turbine_class: str = "I", turbulence_category: str = "A",
                 rotor_diameter_m: float = 2.2, hub_height_m: float = 18.0,
                 v_gust_mps: float | None = None, variant_offset_s: float = 0.0):
        super().__init__(direction_deg, variant_offset_s=variant_offset_s)
        cls = str(turbine_class).upper()
        if cls not in IEC_CLASS_VREF:
            raise WindError(f"class must be one of {', '.join(IEC_CLASS_VREF)}, got {turbine_class!r}")
        cat = str(turbulence_category).upper()
        if cat not in IEC_CATEGORY_IREF:
            raise WindError(f"category must be one of {', '.join(IEC_CATEGORY_IREF)}, "
                            f"got {turbulence_category!r}")
        v_e1 = 0.8 * 1.4 * IEC_CLASS_VREF[cls]
        self.v_hub_mps = check_number("V_HUB", v_hub_mps, lo=0.0, hi=v_e1, lo_open=True, hi_open=True,
                                      unit="m/s", hint=f" (below V_e1 of class {cls})")
        self.t_start_s = check_number("start", t_start_s, lo=0.0, unit="s")
        self.rotor_diameter_m = check_number("diameter", rotor_diameter_m, lo=0.0, lo_open=True, unit="m")
        self.hub_height_m = check_number("hub", hub_height_m, lo=0.0, lo_open=True, unit="m")
        self.turbine_class, self.turbulence_category = cls, cat
        if v_gust_mps is None:
            self.v_gust_mps = iec_v_gust(self.v_hub_mps, cls, cat, self.rotor_diameter_m, self.hub_height_m)
        else:
            self.v_gust_mps = check_number("vgust", v_gust_mps, lo=0.0, unit="m/s")
        self.period_s = EOG_PERIOD_S
        self.duration = 2.0 * self.t_start_s + self.period_s

    def _speed(self, t):
        x = (t - self.t_start_s) * (1.0 / self.period_s)
        inside = (x > 0.0) & (x < 1.0)
        s = np.full(np.shape(t), self.v_hub_mps)
        xi = x[inside]
        s[inside] = np.maximum(self.v_hub_mps - 0.37 * self.v_gust_mps * np.sin(3.0 * np.pi * xi)
                               * (1.0 - np.cos(2.0 * np.pi * xi)), 0.0)
        return s

    def _describe(self):
        return (f"IEC EOG class {self.turbine_class} category {self.turbulence_category}, V_hub {self.v_hub_mps:.4g} m/s, "
                f"V_gust {self.v_gust_mps:.4g} m/s, T {self.period_s:.4g} s from t = {self.t_start_s:.4g} s, "
                f"{self._from()}")
