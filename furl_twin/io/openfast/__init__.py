"""OpenFAST decks in, OpenFAST results out: the SWRT (or any deck of its kind) mapped onto the
schema, and OpenFAST/FAST v7 time series as arrays and project bags. One module per file kind:

- `deck`: the .fst and the files it names, read once (`read_deck`);
- `elastodyn`: ElastoDyn, its furl file and blade structure (geometry, tail, masses, stops,
  friction, the blade's flap modes);
- `aerodyn`: AeroDyn with its blade, airfoils and tail fin;
- `servodyn`: the generator table; `inflowwind`: the deck's wind;
- `importer`: `import_deck`, those modules' steps in order; `output`: results (`read_output`,
  `output_series`, `output_to_bag`).

Writing an import as a config file is `furl_twin.io.openfast_import`. OpenFAST's nacelle frame is
the twin's N and its NacYaw and TailFurl keep their zero and sign (TailFurl is right-handed about
the tail-furl axis, positive towards the up-stop), so traces compare directly. How each value is
derived is written next to it in the YAML; the physics behind the less obvious ones:

* rotor apex = (0, Yaw2Shft, Twr2Shft) + OverHang·c1 with the shaft axis
  c1 = (cos ShftTilt, 0, sin ShftTilt) (ElastoDyn's rVP);
* furl axis (cos TFrlTilt cos TFrlSkew, cos TFrlTilt sin TFrlSkew, sin TFrlTilt) (ElastoDyn's tfa);
* tail mass BoomMass + TFinMass at their combined centre of mass; ElastoDyn gives the tail boom
  only a point mass and an inertia about the tail-furl axis, so
  J_ot = TFrlIner − BoomMass·d_B² − TFinMass·d_F² (d: distance from the axis; ElastoDyn's AtfaIner);
* J_gy (everything that yaws except the tail) = NacYIner (ElastoDyn: about the yaw axis) + hub
  point mass at apex + HubCM·c1 + HubIner·sin²ShftTilt + blades (mass at the apex, rotor inertia
  about the tilted shaft: ½ΣI_b transverse, ΣI_b polar); generator inertia about the yaw axis
  and rotor-furl parts are not included (GenIner·sin²tilt is 1e-2 kg·m²; RFrlMass must be 0);
* blade mass and second moment as ElastoDyn integrates them: BldNodes equal elements, density
  interpolated at element centres, times AdjBlMs;
* J_rot = HubIner + Σ blade second moments·cos²PreCone + GenIner·GBRatio² (ElastoDyn RotIner +
  generator);
* the tail fin's frame and angles: `aerodyn`.
"""
from furl_twin.io.openfast.aerodyn import AERODYN_SKEW_A, default_rotor_aero, tail_fin_frame, vane_angles_from_frame
from furl_twin.io.openfast.deck import Deck, OpenFastError, read_deck
from furl_twin.io.openfast.elastodyn import (BladeFlap, BladeMass, blade_flap_mode, blade_mass, blade_modes,
                                             furl_axis, read_blade_modes, shaft_axis)
from furl_twin.io.openfast.importer import import_deck, own_output
from furl_twin.io.openfast.mapping import ImportedDeck
from furl_twin.io.openfast.output import OpenFastOutput, OutputSeries, output_series, output_to_bag, read_output

__all__ = [
    "AERODYN_SKEW_A", "BladeFlap", "BladeMass", "Deck", "ImportedDeck", "OpenFastError", "OpenFastOutput",
    "OutputSeries", "blade_flap_mode", "blade_mass", "blade_modes", "default_rotor_aero", "furl_axis",
    "import_deck", "own_output", "output_series", "output_to_bag", "read_blade_modes", "read_deck",
    "read_output", "shaft_axis", "tail_fin_frame", "vane_angles_from_frame",
]
