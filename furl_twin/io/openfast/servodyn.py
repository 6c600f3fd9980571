"""ServoDyn: the generator's torque-speed table (VSContrl = 3, spd_trq.dat) and what the twin does
not control (pitch, yaw)."""
from __future__ import annotations

from furl_twin.io.openfast.mapping import Mapping


def check(m: Mapping) -> None:
    """Refuse pitch control, a torque law other than spd_trq.dat, a yaw spring, yaw control."""
    sd = m.deck.sd
    sd.need(int(sd.num("PCMode")) == 0, "PCMode must be 0 (fixed pitch): the twin has no pitch control")
    vs = int(sd.num("VSContrl"))
    sd.need(vs == 3, f"VSContrl = {vs} is not supported (only 3: the spd_trq.dat torque-speed table)")
    sd.need(sd.num("YawSpr") == 0.0, "YawSpr must be 0 (the twin's yaw has no spring)")
    sd.need(int(sd.num("YCMode")) == 0, "YCMode must be 0 (no active yaw control in the twin)")


def generator(m: Mapping) -> None:
    """The generator: torque from the deck's spd_trq.dat, copied into the data folder."""
    d, v, c = m.deck, m.values, m.comments
    sdn = d.sd.path.name
    v["generator_model"] = "table"
    c["generator_model"] = f"VSContrl = 3 ({sdn}): torque from spd_trq.dat"
    v["generator_table"] = f"{m.data_dir}/spd_trq.dat"
    c["generator_table"] = f"copied from {d.spd_trq.parent.name}/spd_trq.dat (rpm, N·m on the generator shaft)"
