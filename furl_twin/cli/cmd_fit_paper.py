"""`furl-twin fit-paper`: fit the inputs the paper leaves open to every number it publishes."""
from __future__ import annotations

import sys

from furl_twin.cli._analysis_args import add_json, add_parallel, out_dir
from furl_twin.cli.common import add_config, positive_int, print_json

NAME = "fit-paper"
ORDER = 33
HELP = "fit the paper turbine's unknown inputs (rotor thrust, vane, wake, friction, inertias) to all its results"
OUTPUTS = {"out": "dir:fit_paper.md,fit_paper.json,paper_fitted.yaml"}
DESCRIPTION = """\
Measures every result Audierne et al. (2010) publish that a steady-state or linear study can
(v_enter/v_exit at 8 and 13 kg and their slope, T_c, low-wind misalignment, the beta, gamma, L3, L4
and L5 trends, the yaw mode's damping) for the config, then fits the inputs the paper does not give
(thrust_scale, a_shift, vane_area, vane_lift_scale, wake_depth, furl_coulomb, yaw_viscous, J_gy,
J_ot; each inside bounds with its reason) by a bounded Gauss-Newton on all of them at once, and
asks of each target alone how close the inputs can bring it. Per target: met, near, conflicts
(reached alone, not with the others; names the targets it trades against) or not reproducible
(missed even alone, within the bounds). With --out: fit_paper.md, fit_paper.json and
paper_fitted.yaml (the config with the fitted inputs). --inputs all also fits the furl hinge's
viscous friction and the lower stop's stiffness.
"""
EXAMPLES = (
    "furl-twin fit-paper --evaluate-only",
    "furl-twin fit-paper --iterations 4 --out out/fit",
    "furl-twin fit-paper --inputs all --iterations 1 --json",
)


def add_arguments(p) -> None:
    add_config(p)
    p.add_argument("--iterations", type=positive_int("--iterations"), default=2, metavar="N",
                   help="Gauss-Newton iterations, one Jacobian each (default 2)")
    p.add_argument("--inputs", metavar="NAMES", default=None,
                   help="comma-separated inputs to fit (default: all but furl_viscous and k_lower; 'all': every one)")
    p.add_argument("--evaluate-only", action="store_true", help="measure the targets for the config; fit nothing")
    p.add_argument("-o", "--out", metavar="DIR", help="write fit_paper.md, fit_paper.json and paper_fitted.yaml into DIR")
    add_json(p)
    add_parallel(p)


def run(args) -> int:
    from functools import partial

    from furl_twin.analysis import paper_fit as F
    from furl_twin.analysis.parallel import make_executor, split
    from furl_twin.io.config import load_config

    config = args.config or _default_config()
    unknowns = F.choose(args.inputs)
    spec = load_config(config)
    odir = out_dir(args.out)
    say = (lambda s: None) if args.no_progress else (lambda s: print(f"furl-twin fit-paper: {s}", file=sys.stderr,
                                                                      flush=True))
    ex = make_executor(args.workers, args.scheduler, work=0 if args.workers is None else 10 ** 9)

    def evaluator(cands):
        groups = split(list(cands), [1.0] * len(cands), ex.workers)
        out = [None] * len(cands)
        tasks = [partial(F.evaluate, spec, [cands[i] for i in g]) for g in groups]

        def done(k, res):
            for i, m in zip(groups[k], res):
                out[i] = m
        say(f"evaluating {len(cands)} candidate turbine{'s' if len(cands) != 1 else ''} "
            f"({len(F.CASES)} sweeps each, {ex.name})")
        ex.run(tasks, done)
        return out

    try:
        if args.evaluate_only:
            m = evaluator([{}])[0]
            if args.json:
                print_json({"config": str(spec.source), **m.to_json(), "cost": round(m.cost(), 4)})
            else:
                print(f"furl-twin fit-paper: {spec.values['name']}, twin as {' / '.join(m.by_method)}")
                for t in F.TARGETS:
                    vals = " / ".join("—" if v.get(t.key) is None else f"{v[t.key]:.3g}" for v in m.by_method.values())
                    print(f"  {t.what}: paper {t.paper}, twin {vals} {t.unit} ({t.status(m.worst(t))})")
            return 0
        res = F.fit(spec, unknowns, iterations=args.iterations, evaluator=evaluator, progress=say)
    finally:
        ex.close()
    files = []
    if odir is not None:
        import json

        (odir / "fit_paper.md").write_text(f"# {spec.values['name']}: the paper's results, fitted\n\n" + F.markdown(res))
        (odir / "fit_paper.json").write_text(json.dumps(res.to_json(), indent=1))
        files += [odir / "fit_paper.md", odir / "fit_paper.json"]
        files.append(F.write_config(config, odir / "paper_fitted.yaml", res))
    if args.json:
        d = res.to_json()
        d["config"] = str(spec.source)
        d["files"] = [str(f) for f in files]
        print_json(d)
    else:
        print(F.markdown(res), end="")
        for f in files:
            print(f"  wrote {f}")
    return 0


def _default_config() -> str:
    from furl_twin.io.config import default_config_path

    return str(default_config_path())
