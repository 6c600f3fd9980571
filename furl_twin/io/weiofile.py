"""weio, the OpenFAST file library, behind the project's error path: the one place that calls it.

Every OpenFAST file the twin reads with weio goes through :func:`weio_call`: whatever weio raises
on a malformed file becomes one line of the caller's error type naming the file and the reason,
and what weio prints on stdout is dropped: it warns about duplicate labels, which every
multi-table AeroDyn airfoil file has (``Re``, ``NumAlf`` per table), and stdout is the CLI's
output (``--json``).
"""
from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import Any, Callable

import numpy as np

from furl_twin.errors import FurlTwinError
from furl_twin.io.textfile import read_text
from furl_twin.numbers import finite_number


def weio_call(read: Callable[[], Any], where: str, err: type[FurlTwinError]) -> Any:
    """Run a weio reader; any exception it raises becomes ``err("<where>: cannot read it (<reason>)")``."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return read()
    except Exception as e:  # weio raises many kinds on malformed files  # noqa: BLE001
        text = " ".join(str(e).split())
        if text.startswith("FAST Out File") and ": " in text:  # "FAST Out File PATH: ('reason',)"
            text = text.split(": ", 1)[1].strip("(),'\"")
        raise err(f"{where}: cannot read it ({(text or type(e).__name__)[:160]})") from None


def read_fast_input(path: Path, err: type[FurlTwinError], what: str) -> Any:
    """An OpenFAST input file (AeroDyn, ElastoDyn, blade, airfoil ...) as weio's FASTInputFile.

    The text is first checked as every text table is (size limit, UTF-8, no binary data), so
    those refusals name the file the same way for weio-read files.
    """
    read_text(path, err, what)
    return weio_call(lambda: fast_input_file(path), f"{path}", err)


def fast_input_file(path: Path) -> Any:
    """weio's FASTInputFile of `path`, unchecked: call it through :func:`weio_call`."""
    from weio.fast_input_file import FASTInputFile

    return FASTInputFile(str(path))


def entry(f: Any, key: str) -> Any:
    """The value of ``key`` in a weio input file, or KeyError (weio raises other kinds too)."""
    try:
        return f[key]
    except Exception:  # noqa: BLE001 - weio's lookups raise KeyError, IndexError or its own errors
        raise KeyError(key) from None


def clean(v: Any) -> Any:
    """A weio value with its surrounding blanks and quotes removed (strings only)."""
    return v.strip().strip('"').strip("'") if isinstance(v, str) else v


class InputFile:
    """An OpenFAST input file read by weio (its own format detection), with checked access:
    `num`, `flag`, `text`, `vec`, `file` raise `err` naming `what`, the file and the key."""

    def __init__(self, path: Path, what: str, err: type[FurlTwinError]):
        import weio

        self.path = path
        self.what = what
        self.err = err
        if not path.is_file():
            raise err(f"{what} {path}: no such file")
        self.f = weio_call(lambda: weio.read(str(path)), f"{what} {path}", err)

    def fail(self, text: str) -> FurlTwinError:
        """The error `text` about this file."""
        return self.err(f"{self.what} {self.path}: {text}")

    def need(self, cond: bool, text: str) -> None:
        """Raise `fail(text)` unless `cond`."""
        if not cond:
            raise self.fail(text)

    def raw(self, key: str) -> Any:
        """The value of `key` as weio gives it."""
        try:
            return entry(self.f, key)
        except KeyError:
            raise self.fail(f"missing {key}") from None

    def has(self, key: str) -> bool:
        try:
            entry(self.f, key)
            return True
        except KeyError:
            return False

    def num(self, key: str) -> float:
        return finite_number(f"{self.what} {self.path}: {key}", clean(self.raw(key)), self.err)

    def num_or_default(self, key: str, default: float) -> tuple[float, bool]:
        """(value, True) or (default, False) when the file says "default"."""
        v = clean(self.raw(key))
        if isinstance(v, str) and v.lower() == "default":
            return default, False
        return self.num(key), True

    def flag(self, key: str) -> bool:
        v = clean(self.raw(key))
        if isinstance(v, bool):
            return v
        if isinstance(v, str) and v.lower() in ("true", "t", "false", "f"):
            return v.lower() in ("true", "t")
        raise self.fail(f"{key} must be True or False, got {v!r}")

    def text(self, key: str) -> str:
        return str(clean(self.raw(key)))

    def vec(self, key: str, n: int = 3) -> np.ndarray:
        v = self.raw(key)
        try:
            a = np.asarray(v, dtype=float).ravel()
        except (TypeError, ValueError):
            raise self.fail(f"{key} must be {n} numbers, got {v!r}") from None
        if a.size != n or not np.all(np.isfinite(a)):
            raise self.fail(f"{key} must be {n} finite numbers, got {v!r}")
        return a

    def file(self, key: str, what: str) -> Path:
        """A file named by `key`, relative to this file's folder (OpenFAST's rule)."""
        name = self.text(key)
        if not name or name.lower() == "unused":
            raise self.fail(f"{key} names no file")
        p = Path(name)
        p = p if p.is_absolute() else self.path.parent / p
        if not p.is_file():
            raise self.fail(f"{key} {name!r}: {what} {p} not found")
        return p
