"""InflowWind: which wind the deck's run saw (WindType; the uniform wind file of WindType 2)."""
from __future__ import annotations

from furl_twin.io.openfast.mapping import Mapping


def inflow(m: Mapping) -> None:
    """The deck's wind type and, for uniform wind (WindType 2), its file, as derived quantities."""
    ifw = m.deck.ifw
    if ifw is None:
        return
    m.derived["inflow_wind_type"] = int(ifw.num("WindType"))
    if m.derived["inflow_wind_type"] == 2:
        m.derived["wind_file"] = ifw.file("FileName_Uni", "uniform wind file")
