"""Fixed-step RK4 over a batch of turbines: the one integrator everything uses.

Wind is held constant over each output interval (zero-order hold, as a node holding its last
`/wind` message does): the hub point's (3 channels) or a linear field about it (12). Each interval
is split into `nsub` equal RK4 substeps. Outputs are the state and the loads at the end of each
interval. The integrator knows states and derivatives only: the kernel's `constrain` sets any
state that a model ties to the others after each step.

The entry points compile without numba's runtime (`_nrt=False`, inherited by the physics they
call): they allocate nothing, the caller passes the work rows, and no array argument is reference
counted (an atomic add per array per call, which was two thirds of a step's time).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from furl_twin.model.dynamics.lagrange import NAUX, NX, constrain, evaluate, evaluate_field

# output columns: state then aux
NOUT = NX + NAUX
#: one thread's work row: the four RK4 stage derivatives, the stage state, the loads
NWORK = 5 * NX + NAUX


@njit(cache=True, fastmath=True, error_model="numpy")
def _rk4(x, wx, wy, wz, p, T, h, k1, k2, k3, k4, xt, aux):
    evaluate(x, wx, wy, wz, p, T, k1, aux, False)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k1[i]
    evaluate(xt, wx, wy, wz, p, T, k2, aux, False)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k2[i]
    evaluate(xt, wx, wy, wz, p, T, k3, aux, False)
    for i in range(NX):
        xt[i] = x[i] + h * k3[i]
    evaluate(xt, wx, wy, wz, p, T, k4, aux, False)
    for i in range(NX):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    constrain(x, k1, p)


@njit(cache=True, fastmath=True, error_model="numpy")
def _rk4_field(x, wx, wy, wz, g, p, T, h, k1, k2, k3, k4, xt, aux):
    """`_rk4` in a linear field (evaluate_field)."""
    evaluate_field(x, wx, wy, wz, g, p, T, k1, aux, False)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k1[i]
    evaluate_field(xt, wx, wy, wz, g, p, T, k2, aux, False)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k2[i]
    evaluate_field(xt, wx, wy, wz, g, p, T, k3, aux, False)
    for i in range(NX):
        xt[i] = x[i] + h * k3[i]
    evaluate_field(xt, wx, wy, wz, g, p, T, k4, aux, False)
    for i in range(NX):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    constrain(x, k1, p)


@njit(cache=True, error_model="numpy")
def _gradient(wind, s, j):
    """The wind's gradient (∂(u, v, w)/∂x, /∂y, /∂z) of step s, turbine j: the last 9 of a linear
    field's 12 channels (wind.base.FIELD_CHANNELS)."""
    return (wind[s, j, 3], wind[s, j, 4], wind[s, j, 5], wind[s, j, 6], wind[s, j, 7], wind[s, j, 8],
            wind[s, j, 9], wind[s, j, 10], wind[s, j, 11])


@njit(cache=True, error_model="numpy")
def _gradient_row(wind, j):
    """`_gradient` of row j of a (n, 12) wind."""
    return (wind[j, 3], wind[j, 4], wind[j, 5], wind[j, 6], wind[j, 7], wind[j, 8], wind[j, 9], wind[j, 10],
            wind[j, 11])


@njit(cache=True, fastmath=True, error_model="numpy")
def _advance_one(x, wind, interval, nsub, p, T, out, j, work):
    k1, k2, k3, k4, xt = work[0:NX], work[NX:2 * NX], work[2 * NX:3 * NX], work[3 * NX:4 * NX], work[4 * NX:5 * NX]
    aux = work[5 * NX:NWORK]
    h = interval / nsub
    field = wind.shape[2] >= 12
    for s in range(wind.shape[0]):
        wx, wy, wz = wind[s, j, 0], wind[s, j, 1], wind[s, j, 2]
        if field:
            g = _gradient(wind, s, j)
            for _ in range(nsub):
                _rk4_field(x, wx, wy, wz, g, p, T, h, k1, k2, k3, k4, xt, aux)
            evaluate_field(x, wx, wy, wz, g, p, T, k1, aux, True)
        else:
            for _ in range(nsub):
                _rk4(x, wx, wy, wz, p, T, h, k1, k2, k3, k4, xt, aux)
            evaluate(x, wx, wy, wz, p, T, k1, aux, True)
        for i in range(NX):
            out[j, s, i] = x[i]
        for i in range(NAUX):
            out[j, s, NX + i] = aux[i]


@njit(cache=True, fastmath=True, error_model="numpy", _nrt=False)
def advance_serial(x, wind, interval, nsub, params, T, out, work):
    """Advance every turbine j of x (n, NX) through wind (steps, n, 3) or, a linear field about the
    hub point, (steps, n, 12); fill out (n, steps, NOUT). work: (≥ 1, NWORK) scratch."""
    for j in range(x.shape[0]):
        _advance_one(x[j], wind, interval, nsub, params[j], T, out, j, work[0])


@njit(cache=True, parallel=True, fastmath=True, error_model="numpy", _nrt=False)
def advance_parallel(x, wind, interval, nsub, params, T, out, work):
    """As advance_serial, turbines dealt round-robin to one thread per row of work (threads, NWORK)
    (neighbours in a sweep cost alike)."""
    nt = min(work.shape[0], x.shape[0])
    for t in prange(nt):
        for j in range(t, x.shape[0], nt):
            _advance_one(x[j], wind, interval, nsub, params[j], T, out, j, work[t])


@njit(cache=True, error_model="numpy", _nrt=False)
def derivatives(x, wind, params, T, dx, aux):
    """Fill dx (n, NX) and aux (n, NAUX) with the time derivatives and loads of states x (n, NX) in
    wind (n, 3) or (n, 12)."""
    for j in range(x.shape[0]):
        if wind.shape[1] >= 12:
            evaluate_field(x[j], wind[j, 0], wind[j, 1], wind[j, 2], _gradient_row(wind, j), params[j], T, dx[j],
                           aux[j], True)
        else:
            evaluate(x[j], wind[j, 0], wind[j, 1], wind[j, 2], params[j], T, dx[j], aux[j], True)
