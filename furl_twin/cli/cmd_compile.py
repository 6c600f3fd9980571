"""`furl-twin compile`: compile and cache the numba kernels now, so no later start has to."""
from __future__ import annotations

NAME = "compile"
ORDER = 95
HELP = "compile and cache the numba kernels (scripts/setup.sh runs it; after a colcon build: ros2 run furl_twin furl-twin compile)"


def add_arguments(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from furl_twin.cli.common import print_json
    from furl_twin.io.config import load_config
    from furl_twin.sim import integrator, kernels

    was = kernels.cached()
    if not was and not args.json:
        print(f"furl-twin compile: {kernels.COMPILE_NOTICE} ...", flush=True)
    seconds = kernels.load(load_config(None))
    s = {"compiled": not was, "seconds": seconds, "cached": kernels.cached(),
         "cache_dir": str(integrator.advance_serial._cache.cache_path)}
    if args.json:
        print_json(s)
    else:
        print(f"furl-twin compile: kernels {'compiled' if not was else 'already cached, loaded'} in {seconds:.1f} s "
              f"(cache: {s['cache_dir']})")
    return 0
