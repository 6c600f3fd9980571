"""The kernel's call of each model kind, generated from the registry.

Every model of a kind implements the kind's contract function (CONTRACTS: same name, same
arguments, same results); `dispatcher(choice)` chains them into one numba function whose first
argument is the kernel code of the chosen model (the parameter row's slot for that choice):
highest code first, code 0 (each kind's base model) otherwise. Numba inlines the chain
and the models' contract functions into the kernel, which compiles as if the branches were
written there; the kernel's on-disk cache is dropped whenever a model file or the registry
changes (furl_twin.model._kernel_cache).
"""
from __future__ import annotations

import inspect

from numba import njit

from furl_twin.errors import ConfigError
from furl_twin.model import registry

#: model choice -> the function every model of that kind implements
CONTRACTS: dict[str, str] = {
    "rotor_aero": "hub_loads",
    "vane_model": "vane_force",
    "wake_model": "wake_deficit",
    "generator_model": "generator_torque",
}


def dispatcher(choice: str):
    """One numba function (code, *contract arguments) calling the chosen model of `choice`.

    It and the models' contract functions are inlined into the kernel before compilation
    (inline='always'), so the kernel compiles as it would with the branches written in it."""
    name = CONTRACTS[choice]
    fns = {}
    args = None
    for c in registry.BY_CHOICE[choice].values():
        fn = getattr(registry.MODULE_OF[(c.choice, c.name)], name, None)
        if fn is None:
            raise ConfigError(f"{choice} {c.name!r}: its module has no {name}(), the contract of its kind")
        params = tuple(inspect.signature(fn.py_func).parameters)
        if args is not None and params != args:
            raise ConfigError(f"{choice} {c.name!r}: {name}{params} differs from the contract {name}{args}")
        args = params
        fns[c.code] = njit(inline="always", fastmath=True, error_model="numpy")(fn.py_func)
    a = ", ".join(args)
    codes = sorted(fns, reverse=True)  # the highest code first, code 0 (a kind's base model) the else
    lines = [f"def {name}_{choice}(code, {a}):"]
    lines += [f"    if code == {float(k)!r}:\n        return m{k}({a})" for k in codes[:-1]]
    lines.append(f"    return m{codes[-1]}({a})")
    scope = {f"m{k}": f for k, f in fns.items()}
    exec(compile("\n".join(lines) + "\n", f"<furl_twin dispatch {choice}>", "exec"), scope)
    return njit(inline="always", fastmath=True, error_model="numpy")(scope[f"{name}_{choice}"])


hub_loads = dispatcher("rotor_aero")
vane_force = dispatcher("vane_model")
wake_deficit = dispatcher("wake_model")
generator_torque = dispatcher("generator_model")
