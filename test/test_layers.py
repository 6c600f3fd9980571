"""Each layer imports only the layers below it (docs/architecture.md): base → model → schema → sim →
io → wind → ros, analysis (side by side, neither imports the other) → cli; and no modules of one layer
import each other in a circle. Read from the source, function-level imports included."""
from __future__ import annotations

import ast

from paths import REPO

PKG = REPO / "furl_twin"
LAYER = {"errors": 0, "fields": 0, "numbers": 0, "signals": 0, "__version__": 0, "model": 1, "schema": 2,
         "sim": 3, "io": 4, "wind": 4.5, "ros": 5, "analysis": 5, "cli": 6, "__main__": 6}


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


def _module(path, root=PKG) -> str:
    parts = ("furl_twin",) + path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _targets(path, modules: set[str]):
    """The modules `path` imports: `from p import m` imports the module p.m where there is one, else p."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in modules:
            subs = [f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in modules]
            yield from subs
            if len(subs) < len(node.names):
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name in modules)


def _graph(root=PKG) -> dict[str, set[str]]:
    """Module -> the furl_twin modules it imports."""
    paths = sorted(root.rglob("*.py"))
    modules = {_module(p, root) for p in paths}
    return {_module(p, root): set(_targets(p, modules)) - {_module(p, root)} for p in paths}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of `graph`: one path a → … → a for every strongly connected group of
    more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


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


def test_no_import_circles():
    """Within a layer the modules form no circle, at module level or inside functions: a circle
    means neither module can be read, changed or tested without the other."""
    assert not _circles(_graph()), _circles(_graph())


def test_the_check_sees_an_upward_import(tmp_path):
    bad = tmp_path / "m.py"
    bad.write_text("def f():\n    from furl_twin.sim.twin import Twin\n    from furl_twin import schema\n")
    assert list(_imports(bad)) == ["furl_twin.sim.twin", "furl_twin.schema"]
    assert LAYER[_top("furl_twin.sim.twin")] > LAYER["model"]


def test_the_check_sees_a_circle(tmp_path):
    """A module-level import one way and a function-level one back, through a package's module and
    a `from package import module`, is a circle; the same without the way back is none."""
    (tmp_path / "io").mkdir()
    (tmp_path / "io" / "__init__.py").write_text("")
    (tmp_path / "io" / "a.py").write_text("from furl_twin.io.b import thing\n")
    (tmp_path / "io" / "b.py").write_text("thing = 1\n\ndef f():\n    from furl_twin.io import a\n")
    (tmp_path / "io" / "c.py").write_text("from furl_twin.io import a, b\n")
    assert _circles(_graph(tmp_path)) == [["furl_twin.io.a", "furl_twin.io.b"]]
    (tmp_path / "io" / "b.py").write_text("thing = 1\n")
    assert _circles(_graph(tmp_path)) == []
