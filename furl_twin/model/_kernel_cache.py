"""Keep numba's on-disk cache honest.

numba's `cache=True` checks only the source file of each jitted function, not the functions it
calls: after an edit to one kernel file, the integrator's cached machine code would keep running
the old physics. This drops every cached kernel when any kernel source changes (a hash stamp).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

_PKG = Path(__file__).resolve().parents[1]
_DIRS = (_PKG / "model", _PKG / "sim")


def _sources() -> list[Path]:
    return sorted(p for d in _DIRS for p in d.rglob("*.py"))


def refresh() -> None:
    """Remove stale numba cache files when the kernel sources differ from the stamped ones."""
    h = hashlib.sha256()
    for p in _sources():
        h.update(p.relative_to(_PKG).as_posix().encode())
        h.update(p.read_bytes())
    digest = h.hexdigest()
    stamp = _PKG / "model" / "__pycache__" / "kernel-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for d in _DIRS:
            for f in list(d.rglob("__pycache__/*.nbi")) + list(d.rglob("__pycache__/*.nbc")):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass  # read-only install: numba then caches elsewhere or compiles
