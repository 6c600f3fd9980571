"""The kernel's calls of each model kind, generated from the registry.

Every model of a kind implements the kind's contract functions (CONTRACTS: same names, same
arguments, same results); `dispatcher(choice, name)` chains them into one numba function whose
first argument is the kernel code of the chosen model (the parameter row's slot for that choice):
highest code first, code 0 (each kind's base model) otherwise. Numba inlines the chain and the
models' contract functions into the kernel, which compiles as if the branches were written there;
the kernel's on-disk cache is dropped whenever a model file or the registry changes
(furl_twin.model._kernel_cache).

Each generated function is an attribute of this module by its contract name
(`dispatch.hub_loads`), made on first use (PEP 562), when numba compiles the code that calls it:
a model may then call the models of another kind (the rotor aerodynamics call the rotor-speed
model's) without an import cycle through the registry.
"""
from __future__ import annotations

import inspect

from numba import njit

from furl_twin.errors import ConfigError

#: model choice -> the functions every model of that kind implements
CONTRACTS: dict[str, tuple[str, ...]] = {
    "rotor_model": ("aligned_loads", "rotor_speed", "speed_rate", "disk_tsr", "reaction_torque", "constrain"),
    "rotor_aero": ("hub_loads",),
    "blade_flap": ("blade_loads", "disk_yaw_rate"),
    "vane_model": ("vane_force",),
    "wake_model": ("wake_deficit",),
    "generator_model": ("generator_torque",),
}
#: contract function -> its kind
KIND: dict[str, str] = {name: choice for choice, names in CONTRACTS.items() for name in names}
#: contract functions each model compiles on its own and the chain calls rather than inlines: the
#: aligned rotor's loads, which the rotor aerodynamics have always called as a function (inlined,
#: LLVM contracts the fastmath sums around them otherwise and the runs move in the last digits)
CALLED: frozenset[str] = frozenset({"aligned_loads"})


def dispatcher(choice: str, name: str):
    """One numba function (code, *contract arguments) calling the chosen model of `choice`'s `name`.

    It and the models' contract functions (but those in CALLED) are inlined into the kernel before
    compilation (inline='always'), so the kernel compiles as it would with the branches written in it."""
    from furl_twin.model import registry

    fns = {}
    args = None
    for c in registry.BY_CHOICE[choice].values():
        fn = getattr(registry.MODULE_OF[(c.choice, c.name)], name, None)
        if fn is None:
            raise ConfigError(f"{choice} {c.name!r}: its module has no {name}(), a contract function of its kind")
        params = tuple(inspect.signature(fn.py_func).parameters)
        if args is not None and params != args:
            raise ConfigError(f"{choice} {c.name!r}: {name}{params} differs from the contract {name}{args}")
        args = params
        fns[c.code] = fn if name in CALLED else njit(inline="always", fastmath=True, error_model="numpy")(fn.py_func)
    a = ", ".join(args)
    codes = sorted(fns, reverse=True)  # the highest code first, code 0 (a kind's base model) the else
    lines = [f"def {name}_{choice}(code, {a}):"]
    lines += [f"    if code == {float(k)!r}:\n        return _model_{k}({a})" for k in codes[:-1]]
    lines.append(f"    return _model_{codes[-1]}({a})")
    scope = {f"_model_{k}": f for k, f in fns.items()}
    exec(compile("\n".join(lines) + "\n", f"<furl_twin dispatch {choice} {name}>", "exec"), scope)
    return njit(inline="always", fastmath=True, error_model="numpy")(scope[f"{name}_{choice}"])


def check() -> None:
    """Generate every dispatcher now: a model lacking a contract function, or one whose arguments
    differ from its kind's, is a ConfigError here rather than inside numba's compiler."""
    for name in KIND:
        __getattr__(name)


def __getattr__(name: str):
    if name not in KIND:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    fn = globals()[name] = dispatcher(KIND[name], name)
    return fn
