"""The package uses no library's private API and no other layer's private names, but for the
allow-list below, each with the reason it stays. Read from the source (furl_twin/**.py):

- `x._name` (not dunder) where x is not self, cls or super() and `_name` is not one of the file's
  own (defined or assigned there), unless x is a module of the same package;
- `from module import _name` across packages;
- an assignment into another library's module (`lib.TABLE[k] = …`: a process-wide patch;
  os.environ is meant for it);
- rclpy's private parameter internals, by name.
"""
from __future__ import annotations

import ast

from paths import REPO

PKG = REPO / "furl_twin"
RCLPY_PRIVATE = ("_parameter_overrides", "._descriptors", "._parameters")

ALLOWED = {
    ("sim/kernels.py", "d._cache._cache_file._load_index"):
        "numba has no public query for cached machine code; a failed lookup means 'compile'",
    ("sim/kernels.py", "d._cache._cache_file"): "the same lookup",
    ("sim/kernels.py", "d._cache"): "the same lookup",
    ("sim/kernels.py", "integrator.advance_serial._cache"):
        "numba has no public name for its cache folder (furl-twin compile reports it)",
    ("io/bag/reader.py", "storage_mcap.DECOMPRESSORS[name]"):
        "rosbags' MCAP reader inflates a chunk to any size it claims; its table is the one hook to bound it",
    ("cli/main.py", "parser._actions"):
        "argparse has no public list of a parser's options (to find those taking one value)",
    ("cli/main.py", "argparse._SubParsersAction"): "the same listing, for the subcommands",
    ("cli/main.py", "args._run"): "our own values on argparse's Namespace (its set_defaults(func=...) pattern)",
    ("cli/main.py", "args._outputs"): "the same",
    ("cli/main.py", "args._inputs"): "the same",
    ("cli/cmd_up.py", "args._rerun_tap"): "the same",
    ("cli/cmd_up.py", "args._rerun_serve"): "the same",
    ("signals.py", "os._exit"): "os's documented exit without cleanup, for a second Ctrl-C",
}


def _module_of(path) -> tuple[str, ...]:
    parts = path.relative_to(PKG).with_suffix("").parts
    return parts[:-1]  # the package the file is in


def _root(node):
    while isinstance(node, (ast.Attribute, ast.Subscript)):
        node = node.value
    return node


def private_uses(path, pkg=PKG) -> set[str]:
    """The private-API uses in one file (expressions as written)."""
    tree = ast.parse(path.read_text())
    here = path.relative_to(pkg).with_suffix("").parts[:-1]
    own = set()
    aliases: dict[str, str] = {}  # name -> what it was imported as (dotted)
    for n in ast.walk(tree):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            own.add(n.name)
        elif isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store) and isinstance(n.value, ast.Name) \
                and n.value.id in ("self", "cls"):
            own.add(n.attr)
        elif isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
            own.add(n.id)
        elif isinstance(n, ast.ImportFrom) and n.module:
            for a in n.names:
                aliases[a.asname or a.name] = f"{n.module}.{a.name}"
        elif isinstance(n, ast.Import):
            for a in n.names:
                aliases[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
    found = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom) and n.module and n.level == 0:
            there = tuple(n.module.split(".")[1:])
            for a in n.names:
                if a.name.startswith("_") and not a.name.startswith("__") and n.module.startswith("furl_twin") \
                        and there[:len(here)] != here and here[:len(there)] != there:
                    found.add(f"from {n.module} import {a.name}")
        elif isinstance(n, ast.Attribute) and n.attr.startswith("_") and not n.attr.startswith("__"):
            base = n.value
            if isinstance(base, ast.Name) and base.id in ("self", "cls"):
                continue
            if isinstance(base, ast.Call) and isinstance(base.func, ast.Name) and base.func.id == "super":
                continue
            if n.attr in own and not (isinstance(base, ast.Name) and base.id in aliases):
                continue
            if isinstance(base, ast.Name) and aliases.get(base.id, "").startswith("furl_twin."):
                there = tuple(aliases[base.id].split(".")[1:-1])
                if there == here:
                    continue  # a module of the same package
            found.add(ast.unparse(n))
        elif isinstance(n, ast.Assign):
            for t in n.targets:
                r = _root(t)
                if t is not r and isinstance(r, ast.Name) and r.id in aliases \
                        and not aliases[r.id].startswith("furl_twin") and not ast.unparse(t).startswith("os.environ["):
                    found.add(ast.unparse(t))  # an assignment into another library's module
    text = path.read_text()
    found |= {p for p in RCLPY_PRIVATE if p in text}
    return found


def test_no_private_api_but_the_allowed():
    seen = {}
    for path in sorted(PKG.rglob("*.py")):
        rel = str(path.relative_to(PKG))
        for use in private_uses(path):
            seen[(rel, use)] = ALLOWED.get((rel, use))
    assert not [k for k, why in seen.items() if why is None], [k for k, why in seen.items() if why is None]
    assert not set(ALLOWED) - set(seen), f"allowed but no longer used: {set(ALLOWED) - set(seen)}"


def test_the_check_sees_each_kind(tmp_path):
    pkg = tmp_path / "furl_twin"
    (pkg / "analysis").mkdir(parents=True)
    (pkg / "ros").mkdir()
    (pkg / "analysis" / "a.py").write_text(
        "import numba\nfrom furl_twin.model.rotor import skew_bem\nfrom furl_twin.model.rotor.bem import _check\n"
        "from rosbags.rosbag2 import storage_mcap\n\n"
        "def f(d):\n    skew_bem._element(1)\n    storage_mcap.DECOMPRESSORS['zstd'] = len\n"
        "    return d._cache._load_index()\n")
    (pkg / "ros" / "n.py").write_text(
        "class Own:\n    def __init__(self):\n        self._x = 1\n\n"
        "def g(node, o: Own):\n    node._furl_given = {}\n    o._x += 1\n    return node._parameter_overrides\n")
    assert private_uses(pkg / "analysis" / "a.py", pkg) == {
        "skew_bem._element", "from furl_twin.model.rotor.bem import _check", "storage_mcap.DECOMPRESSORS['zstd']",
        "d._cache._load_index", "d._cache"}
    assert private_uses(pkg / "ros" / "n.py", pkg) == {"node._furl_given", "node._parameter_overrides",
                                                       "_parameter_overrides"}
