"""weio, the OpenFAST file library, behind the project's error path.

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

from furl_twin.errors import FurlTwinError
from furl_twin.io.textfile import read_text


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
    from weio.fast_input_file import FASTInputFile

    read_text(path, err, what)
    return weio_call(lambda: FASTInputFile(str(path)), f"{path}", err)


def entry(f: Any, key: str) -> Any:
    """The value of ``key`` in a weio input file, or KeyError (weio raises other kinds too)."""
    try:
        return f[key]
    except Exception:  # noqa: BLE001 - weio's lookups raise KeyError, IndexError or its own errors
        raise KeyError(key) from None
