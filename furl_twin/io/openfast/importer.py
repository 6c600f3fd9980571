"""`import_deck`: an OpenFAST deck mapped onto the schema with the 'points' geometry, one step per
part of the turbine, each reading the file that holds it (`STEPS`)."""
from __future__ import annotations

import shutil
from pathlib import Path

from furl_twin.io.openfast import aerodyn, elastodyn, inflowwind, servodyn
from furl_twin.io.openfast.deck import OpenFastError, read_deck
from furl_twin.io.openfast.mapping import ImportedDeck, Mapping


def _copy(src: Path):
    return lambda dest: shutil.copyfile(src, dest)


def data_files(m: Mapping) -> None:
    """The files the config names, to be written into its data folder: the blade table, the fin's
    and the blade's airfoils, spd_trq.dat and, for the modal tables, the ElastoDyn blade."""
    d = m.deck
    files = m.data_files
    files["blade.dat"] = lambda dest: aerodyn.write_blade(d, dest)
    files[m.fin_polar.name] = _copy(m.fin_polar)
    files["spd_trq.dat"] = _copy(d.spd_trq)
    for p in aerodyn.blade_airfoils(d):
        files.setdefault(p.name, _copy(p))
    if m.values.get("blade_flap_static") == "modes":
        files["elastodyn_blade.dat"] = _copy(d.blade_struct.path)


STEPS = (
    elastodyn.check, servodyn.check, aerodyn.check,  # features the twin does not model, first
    elastodyn.turbine, elastodyn.tail, aerodyn.tail_fin, aerodyn.rotor, elastodyn.masses,
    elastodyn.stops_and_friction, servodyn.generator, aerodyn.air, aerodyn.skewed_bem,
    elastodyn.blade_flap, elastodyn.initial_state, data_files, inflowwind.inflow,
)
"""The import in order: a step reads what earlier steps found (the apex, the blade count, the air
density) from the `Mapping`."""


def import_deck(fst_path, data_dir: str, rotor_aero: str = "cos2", blade_flap: str = "auto") -> ImportedDeck:
    """Map the deck at `fst_path` onto the schema; files are referenced as `data_dir/<name>`.

    rotor_aero 'cos2' (default) maps AeroDyn's skewed-wake model onto the paper's centre shift
    a_shift; 'skewed_bem' uses the twin's skewed BEM with the deck's SkewRedistr settings."""
    if rotor_aero not in ("cos2", "skewed_bem"):
        raise OpenFastError(f"rotor_aero {rotor_aero!r} must be 'cos2' or 'skewed_bem'")
    if blade_flap not in ("auto", "rigid", "spring_hinge"):
        raise OpenFastError(f"blade_flap {blade_flap!r} must be 'auto', 'rigid' or 'spring_hinge'")
    m = Mapping(read_deck(fst_path), data_dir, rotor_aero, blade_flap)
    for step in STEPS:
        step(m)
    return ImportedDeck(values=m.values, comments=m.comments, source=str(fst_path), data_files=m.data_files,
                        notes=m.notes, derived=m.derived)


def own_output(fst_path) -> Path | None:
    """The deck's own OpenFAST result beside it (same stem, .outb), as OpenFAST's r-test keeps it."""
    p = Path(fst_path).with_suffix(".outb")
    return p if p.is_file() else None
