"""The files of one OpenFAST model: the .fst and the ElastoDyn, AeroDyn, ServoDyn and InflowWind
files it names, each read once by weio (`furl_twin.io.weiofile.InputFile`)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from furl_twin.errors import FurlTwinError
from furl_twin.io.weiofile import InputFile, clean


class OpenFastError(FurlTwinError, ValueError):
    """An OpenFAST input or output file is missing, unreadable, or uses a feature the twin lacks."""


def input_file(path: Path, what: str) -> InputFile:
    """One OpenFAST input file, its errors OpenFastError lines naming `what`, the file and the key."""
    return InputFile(path, what, OpenFastError)


@dataclass
class Deck:
    """The files of one OpenFAST model, read."""

    fst: InputFile
    ed: InputFile
    furl: InputFile
    blade_struct: InputFile
    ad: InputFile
    tfin: InputFile
    ad_blade: InputFile
    afnames: list[Path]
    sd: InputFile
    spd_trq: Path
    ifw: InputFile | None


def read_deck(fst_path) -> Deck:
    """Read the .fst and every file the import needs (paths relative to the file naming them)."""
    fst = input_file(Path(fst_path), "OpenFAST input")
    fst.need(int(fst.num("CompElast")) == 1, "CompElast must be 1 (ElastoDyn)")
    fst.need(int(fst.num("CompAero")) == 2, "CompAero must be 2 (AeroDyn v15): the twin needs its rotor and tail fin")
    fst.need(int(fst.num("CompServo")) == 1, "CompServo must be 1 (ServoDyn): the twin needs the generator")
    ed = input_file(fst.file("EDFile", "ElastoDyn file"), "ElastoDyn file")
    ed.need(ed.flag("Furling"), "Furling is False: not a furling turbine")
    furl = input_file(ed.file("FurlFile", "furl file"), "furl file")
    blade_struct = input_file(ed.file("BldFile(1)", "blade structure file"), "ElastoDyn blade file")
    ad = input_file(fst.file("AeroFile", "AeroDyn file"), "AeroDyn file")
    ad.need(ad.flag("TFinAero"), "TFinAero is False: the tail fin has no aerodynamics")
    tfin = input_file(ad.file("TFinFile", "tail fin file"), "tail fin file")
    ad_blade = input_file(ad.file("ADBlFile(1)", "AeroDyn blade file"), "AeroDyn blade file")
    names = ad.raw("AFNames")
    names = [names] if isinstance(names, str) else list(names)
    n_af = int(ad.num("NumAFfiles"))
    ad.need(len(names) == n_af, f"AFNames lists {len(names)} files, NumAFfiles is {n_af}")
    afnames = []
    for nm in names:
        p = Path(clean(nm))
        p = p if p.is_absolute() else ad.path.parent / p
        ad.need(p.is_file(), f"airfoil file {p} not found")
        afnames.append(p)
    sd = input_file(fst.file("ServoFile", "ServoDyn file"), "ServoDyn file")
    spd = None
    for folder in (sd.path.parent, fst.path.parent):
        if (folder / "spd_trq.dat").is_file():
            spd = folder / "spd_trq.dat"
            break
    if int(sd.num("VSContrl")) == 3 and spd is None:
        raise OpenFastError(f"ServoDyn file {sd.path}: VSContrl = 3 needs spd_trq.dat next to it or next to the .fst; none found")
    ifw = None
    if int(fst.num("CompInflow")) == 1:
        ifw = input_file(fst.file("InflowFile", "InflowWind file"), "InflowWind file")
    return Deck(fst, ed, furl, blade_struct, ad, tfin, ad_blade, afnames, sd, spd, ifw)
