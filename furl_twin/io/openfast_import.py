"""An OpenFAST deck imported as a furl_twin config: the YAML (`io.config.dump_values`, a comment
per value saying where it came from) and its data folder beside it.

Apart from `furl_twin.io.openfast` so that the deck reader needs no config code: the config's
table building reads ElastoDyn blades through the deck reader.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from furl_twin.io.config import dump_values
from furl_twin.io.openfast import ImportedDeck, OpenFastError, default_rotor_aero, import_deck


def write_imported(imp: ImportedDeck, yaml_path, header: str = "") -> Path:
    """Write the config YAML and its data folder (`<yaml stem>/` beside it); returns the YAML path."""
    yaml_path = Path(yaml_path)
    folder = yaml_path.parent / yaml_path.stem
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name, writer in imp.data_files.items():
            writer(folder / name)
        text = dump_values(imp.values, imp.comments, header=header)
        yaml_path.write_text(text, encoding="utf-8")
    except OSError as e:
        raise OpenFastError(f"cannot write {yaml_path} or {folder}: {e.strerror or e}") from None
    return yaml_path


def rewrite_imported(imp: ImportedDeck, yaml_path, values: dict[str, Any], comments: dict[str, str]) -> Path:
    """Add or change values (with their comments) of an imported config and write it again."""
    imp.values.update(values)
    imp.comments.update(comments)
    return write_imported(imp, yaml_path, header=imp.derived.get("header", ""))


def import_openfast(fst_path, yaml_path, command: str = "", rotor_aero: str = "cos2",
                    blade_flap: str = "auto") -> ImportedDeck:
    """Import the deck at `fst_path` and write `yaml_path` plus its data folder ('auto': the deck's
    own choice, default_rotor_aero)."""
    yaml_path = Path(yaml_path)
    if rotor_aero == "auto":
        rotor_aero = default_rotor_aero(fst_path)
    imp = import_deck(fst_path, yaml_path.stem, rotor_aero=rotor_aero, blade_flap=blade_flap)
    lines = [
        f"{imp.values['name'].upper()} imported from the OpenFAST deck {imp.source}",
        f"by: {command}" if command else "by furl-twin import-openfast",
        f"Data files (blade table, airfoils, fin polar, generator table) are in {yaml_path.stem}/.",
        "Frames and signs are OpenFAST's: NacYaw and TailFurl compare directly with yaw0/furl0 and the twin's traces.",
        "BEM switches of the deck: " + ", ".join(f"{k}={val}" for k, val in imp.derived["bem_options"].items()),
    ]
    lines += [f"Note: {n}" for n in imp.notes]
    imp.derived["header"] = "\n".join(lines)
    write_imported(imp, yaml_path, header=imp.derived["header"])
    return imp
