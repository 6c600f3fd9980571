"""Each layer imports only the layers below it (docs/architecture.md): base → model → schema → sim →
io → wind → ros, analysis (side by side, neither imports the other) → cli. Read from the source, function-level
imports included."""
from __future__ import annotations

import ast

from paths import REPO

PKG = REPO / "furl_twin"
LAYER = {"errors": 0, "fields": 0, "signals": 0, "__version__": 0, "model": 1, "schema": 2, "sim": 3, "io": 4, "wind": 4.5,
         "ros": 5, "analysis": 5, "cli": 6, "__main__": 6}


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.split(".")[0] == "furl_twin":
            if node.module == "furl_twin":
                yield from (f"furl_twin.{a.name}" for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.split(".")[0] == "furl_twin")


def _top(module: str) -> str:
    return module.split(".")[1]


def test_no_import_runs_upward_or_sideways():
    wrong = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).with_suffix("").parts
        if rel == ("__init__",):
            continue
        here = rel[0]
        for target in _imports(path):
            there = _top(target)
            if LAYER[there] > LAYER[here] or {here, there} == {"ros", "analysis"}:
                wrong.append(f"{'/'.join(rel)}.py imports {target}")
    assert not wrong, wrong
    assert set(LAYER) >= {p.stem if p.is_file() else p.name for p in PKG.iterdir()
                          if p.name not in ("__init__.py", "__pycache__")}  # every package has its layer


def test_the_check_sees_an_upward_import(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text("def f():\n    from furl_twin.sim.twin import Twin\n    from furl_twin import schema\n")
    assert list(_imports(bad)) == ["furl_twin.sim.twin", "furl_twin.schema"]
    assert LAYER[_top("furl_twin.sim.twin")] > LAYER["model"]
