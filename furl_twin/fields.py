"""What a configurable value is: its name, section, unit, range and meaning (`Field`).

Declared by `furl_twin.schema` for the turbine's fields and by each physics component for its own
(furl_twin.model.component); the schema collects them all into the one table.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from furl_twin.errors import ConfigError

REQUIRED = object()

#: Largest wind speed any source gives or a node accepts (m/s): beyond it the model has no meaning.
MAX_WIND_MPS = 100.0


@dataclass(frozen=True)
class Field:
    """One configurable value: where it lives, its unit, its range and what it means."""

    name: str
    section: str
    unit: str
    description: str
    default: Any = REQUIRED
    lo: float | None = None
    hi: float | None = None
    kind: str = "float"  # float | int | bool | str | choice | path
    choices: tuple[str, ...] = ()
    live: bool = True  # may be changed while the twin runs
    only_for: str | None = None  # "paper" / "points": applies only to that geometry parametrization
    tables: bool = False  # feeds the tables built at start-up (BEM, polars, generator): one value per spec

    def range_text(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"[{lo}, {hi}]"

    def check(self, value: Any) -> Any:
        """Return the value coerced to this field's kind, or raise ConfigError naming the field."""
        where = f"{self.section}.{self.name}"
        if self.kind in ("float", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"{where}: expected a number in {self.unit}, got {value!r}")
            try:
                number = float(value)
            except OverflowError:
                raise ConfigError(f"{where}: value of {len(str(abs(value)))} digits is out of range {self.range_text()}") from None
            if not math.isfinite(number):
                raise ConfigError(f"{where}: value {number!r} is not finite")
            if self.kind == "int":
                if number != int(number):
                    raise ConfigError(f"{where}: expected a whole number, got {value!r}")
                value = int(number)
            else:
                value = number
            if (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
                raise ConfigError(f"{where}: value {value:g} {self.unit} is out of range {self.range_text()}")
            return value
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ConfigError(f"{where}: expected true or false, got {value!r}")
            return value
        if self.kind == "choice":
            if value not in self.choices:
                raise ConfigError(f"{where}: {value!r} is not {self.range_text()}")
            return value
        if not isinstance(value, str) or not value:
            raise ConfigError(f"{where}: expected a non-empty string, got {value!r}")
        return value


def make(name, section, unit, description, default=REQUIRED, lo=None, hi=None, **kw) -> Field:
    """A Field, with the common arguments positional."""
    return Field(name, section, unit, description, default, lo, hi, **kw)
