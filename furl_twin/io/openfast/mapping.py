"""What a deck import builds (`ImportedDeck`) and the state its steps share (`Mapping`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from furl_twin.io.openfast.deck import Deck


@dataclass
class ImportedDeck:
    """A deck mapped onto the schema: flat values, a where-it-came-from note per value, and the
    data files to write next to the config (name in the data folder -> writer)."""

    values: dict[str, Any]
    comments: dict[str, str]
    source: str
    data_files: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    derived: dict[str, Any] = field(default_factory=dict)


def rounded(x: float) -> float:
    """Round a derived value for the YAML (well below any physical tolerance)."""
    return float(f"{x:.7g}")


@dataclass
class Mapping:
    """One import in progress: the deck, the choices, what the steps have written so far
    (`values`, `comments`, `notes`, `derived`, `data_files`) and the quantities later steps build on."""

    deck: Deck
    data_dir: str
    rotor_aero: str
    blade_flap: str
    values: dict[str, Any] = field(default_factory=dict)
    comments: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    derived: dict[str, Any] = field(default_factory=dict)
    data_files: dict[str, Any] = field(default_factory=dict)
    n_blades: int = 0
    pitch_deg: float = 0.0
    tilt: float = 0.0  # rad, ShftTilt
    shaft: np.ndarray | None = None  # ElastoDyn's c1
    apex: np.ndarray | None = None
    tip: float = 0.0
    hub: float = 0.0
    precone: float = 0.0  # rad
    n_nodes: int = 0
    rho: float = 0.0
    fin_polar: Path | None = None

    def set(self, key: str, value: Any, comment: str) -> None:
        """A schema value and where it came from."""
        self.values[key] = value
        self.comments[key] = comment

    def names(self) -> tuple[str, ...]:
        """The file names the comments cite: ElastoDyn, furl, AeroDyn, tail fin, ServoDyn."""
        d = self.deck
        return d.ed.path.name, d.furl.path.name, d.ad.path.name, d.tfin.path.name, d.sd.path.name
