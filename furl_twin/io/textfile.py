"""Small text data files (configs, blade tables, polars, generator tables) read strictly.

A file must be UTF-8 text (a UTF-8 BOM is allowed) and no larger than a limit; UTF-16/32, binary
data and other encodings are refused by name. Messages name the file, never its contents.
"""
from __future__ import annotations

from pathlib import Path

from furl_twin.errors import FurlTwinError

MAX_TABLE_BYTES = 20_000_000


def read_text(path: str | Path, err: type[FurlTwinError], what: str, max_bytes: int = MAX_TABLE_BYTES,
              shown: str | Path | None = None) -> str:
    """The text of `path`, or `err` naming the file and why it is not usable text."""
    p = Path(path)
    shown = p if shown is None else shown
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise err(f"{shown}: {size} bytes, larger than the {max_bytes} bytes a {what} may have")
        with open(p, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise err(f"{shown}: cannot read {what} ({e.strerror or e})") from None
    if len(data) > max_bytes:
        raise err(f"{shown}: larger than the {max_bytes} bytes a {what} may have")
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise err(f"{shown}: {what} is UTF-16 or UTF-32 text; save it as UTF-8")
    if b"\x00" in data:
        raise err(f"{shown}: {what} is a binary file (NUL bytes), not text")
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as e:
        raise err(f"{shown}: {what} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); "
                  "save it as UTF-8") from None
