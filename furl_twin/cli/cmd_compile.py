"""`furl-twin compile`: build and cache the shipped configs' rotor tables, compile and cache the
table builder's numba code and the numba kernels now, so no later start or table build has to."""
from __future__ import annotations

import time
from pathlib import Path

NAME = "compile"
ORDER = 95
HELP = ("build and cache the shipped configs' rotor tables, compile and cache the table builder's and the kernels' "
        "numba code (scripts/setup.sh "
        "runs it; after a colcon build: ros2 run furl_twin furl-twin compile)")
EPILOG = """examples:
  furl-twin compile                              # the shipped configs (config/paper.yaml, config/swrt.yaml)
  furl-twin compile --config my_turbine.yaml     # that config's tables instead"""


def add_arguments(p) -> None:
    p.add_argument("--config", action="append", metavar="YAML",
                   help="build this config's tables (repeatable; default: every shipped config)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.epilog = EPILOG


def _pickles(root: Path) -> set[Path]:
    return set(root.rglob("*.pickle")) if root.is_dir() else set()


def run(args) -> int:
    from furl_twin.cli.common import print_json
    from furl_twin.io.config import config_dir, load_config
    from furl_twin.io.progress import phase
    from furl_twin.io.tables import compile_table_builder, table_cache_dir
    from furl_twin.sim import kernels

    paths = [Path(c) for c in args.config] if args.config else sorted(config_dir().glob("*.yaml"))
    tables, specs = [], []
    for path in paths:
        before, t0 = _pickles(table_cache_dir()), time.perf_counter()
        specs.append(load_config(path))  # builds what the cache lacks, its progress on stderr
        seconds = time.perf_counter() - t0
        tables.append({"config": str(path), "built": bool(_pickles(table_cache_dir()) - before), "seconds": seconds})
        if not args.json:
            print(f"furl-twin compile: {path}'s tables {'built' if tables[-1]['built'] else 'already cached, loaded'} "
                  f"in {seconds:.1f} s", flush=True)
    t0 = time.perf_counter()
    with phase("compiling the table builder's numba code (cached for later table builds)"):
        for spec in specs:
            compile_table_builder(spec.values)
    builder = time.perf_counter() - t0
    was = kernels.cached()
    if not was and not args.json:
        print(f"furl-twin compile: {kernels.COMPILE_NOTICE} ...", flush=True)
    seconds = kernels.load(specs[0] if specs else load_config(None))
    s = {"compiled": not was, "seconds": seconds, "cached": kernels.cached(),
         "cache_dir": kernels.cache_dir(),
         "tables": tables, "table_builder_seconds": builder, "table_cache_dir": str(table_cache_dir())}
    if args.json:
        print_json(s)
    else:
        print(f"furl-twin compile: kernels {'compiled' if not was else 'already cached, loaded'} in {seconds:.1f} s "
              f"(cache: {s['cache_dir']}); tables cached in {s['table_cache_dir']}")
    return 0
