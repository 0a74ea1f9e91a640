"""One Runge-Kutta step: the one stage loop every tableau shares, and its step-size control.

:func:`rk_stages` evaluates the stages ``k_s = f(t + c_s h, y + h sum_{r<s} a_sr k_r)`` of any
explicit tableau; the right-hand side ``rhs`` is an argument, which numba compiles as a
constant (one specialization per model, each with its right-hand side inlined into the stages).
On it sit the Dormand-Prince 8(5,3) step of scipy's ``solve_ivp(method="DOP853")``, with the
same error norm, step-size controller (safety 0.9, factors 0.2..10, exponent -1/8) and
initial-step heuristic (Hairer, Norsett & Wanner, *Solving ODEs I*, Sec. II.4), and the
Bogacki-Shampine 3(2) step of scipy's ``RK23``, which the plant and the filter take over pieces
of a sample far shorter than a DOP853 step (:mod:`tethercontrol.integrate.shortpiece`).

Every ``rhs`` has the signature ``rhs(theta, y, out, model, act)``
(:mod:`tethercontrol.model.plant`).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from . import bs23 as _bs
from . import dop853 as _dop

__all__ = ["bs23_step", "combine", "dop853_step", "error_norm", "initial_step", "rk_stages",
           "step_size"]

N_STAGES = _dop.N_STAGES  # 12
_A = np.ascontiguousarray(_dop.A)  # (16, 16), rows 13..15 are the dense-output stages
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C)
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
_BS_A = np.ascontiguousarray(_bs.A)
_BS_B = np.ascontiguousarray(_bs.B)
_BS_C = np.ascontiguousarray(_bs.C)
_BS_E = np.ascontiguousarray(_bs.E)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0


@kernel
def combine(y, h, K, coeffs, s, out):
    """``out = y + h * sum_{r < s} coeffs[r] K[r]``, skipping the tableau's zeros."""
    n = y.size
    for i in range(n):
        out[i] = y[i]
    for r in range(s):
        c = h * coeffs[r]
        if c != 0.0:
            for i in range(n):
                out[i] += c * K[r, i]


@kernel
def rk_stages(rhs, t, y, h, K, ytmp, A, C, first, last, model, act):
    """Stages ``first .. last - 1`` of the tableau ``(A, C)`` from ``(t, y)`` over ``h`` into the
    rows of ``K`` (the rows before ``first`` already hold the earlier stages)."""
    for s in range(first, last):
        combine(y, h, K, A[s], s, ytmp)
        rhs(t + C[s] * h, ytmp, K[s], model, act)


@kernel
def dop853_step(rhs, t, y, f, h, K, ynew, ytmp, model, act):
    """One DOP853 step from ``(t, y)`` with slope ``f`` over ``h`` into ``ynew``; its twelve
    stages and the slope at ``ynew`` (first same as last) into ``K``."""
    for i in range(y.size):
        K[0, i] = f[i]
    rk_stages(rhs, t, y, h, K, ytmp, _A, _C, np.int64(1), np.int64(N_STAGES), model, act)
    combine(y, h, K, _B, np.int64(N_STAGES), ynew)
    rhs(t + h, ynew, K[N_STAGES], model, act)


@kernel
def error_norm(K, h, y, ynew, rtol, atol):
    """DOP853's error norm of a step (scipy's, from its 3rd- and 5th-order estimators)."""
    n = y.size
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = 0.0
        a3 = 0.0
        for r in range(N_STAGES + 1):
            a5 += K[r, i] * _E5[r]
            a3 += K[r, i] * _E3[r]
        a5 /= sc
        a3 /= sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@kernel
def step_size(h_abs, h_try, err, rejected):
    """The next step to try after a step ``h_try`` with error norm ``err``, and whether it was
    accepted (``err < 1``). After an accepted step cut short by the end of the interval, the
    next one starts from the step proposed before the cut, not from ten times the cut one (a
    piece that ends a fraction of a step in would otherwise shrink the next several steps)."""
    if err < 1.0:
        factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        h_abs *= factor
        if factor >= 1.0 and h_try > h_abs:
            h_abs = h_try
        return h_abs, True
    # a NaN error (a singular state) also lands here and shrinks the step
    if math.isfinite(err):
        return h_abs * max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT), False
    return h_abs * MIN_FACTOR, False


@kernel
def _rms(v, scale):
    s = 0.0
    for i in range(v.size):
        q = v[i] / scale[i]
        s += q * q
    return math.sqrt(s / v.size)


@kernel
def initial_step(rhs, t0, y0, f0, t_bound, rtol, atol, model, act):
    """The first step size (Hairer, Norsett & Wanner, Sec. II.4, as scipy's ``select_initial_step``
    for an 8th-order method)."""
    n = y0.size
    scale = atol + np.abs(y0) * rtol
    d0 = _rms(y0, scale)
    d1 = _rms(f0, scale)
    interval = abs(t_bound - t0)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = y0 + h0 * f0
    f1 = np.empty(n)
    rhs(t0 + h0, y1, f1, model, act)
    d2 = _rms(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval)


@kernel
def bs23_step(rhs, t, y, h, K, ynew, ytmp, rtol, atol, model, act):
    """One step of Bogacki & Shampine's 3(2) pair (scipy's ``RK23`` step) from ``(t, y)`` over
    ``h`` into ``ynew`` (``ytmp``: scratch of the state's size), its stages into the first four
    rows of ``K`` (at least 4 x n; for :func:`tethercontrol.integrate.dense.bs23_eval`).
    Returns its error norm (``RK23``'s, with ``solve_ivp``'s tolerances: the step meets them
    below 1; NaN where a stage is not finite); it calls the right-hand side 4 times."""
    n = y.size
    rhs(t, y, K[0], model, act)
    rk_stages(rhs, t, y, h, K, ytmp, _BS_A, _BS_C, np.int64(1), np.int64(_bs.N_STAGES), model,
              act)
    for i in range(n):
        ynew[i] = y[i] + h * (_BS_B[0] * K[0, i] + _BS_B[1] * K[1, i] + _BS_B[2] * K[2, i])
    rhs(t + h, ynew, K[3], model, act)
    s = 0.0
    for i in range(n):
        e = h * (_BS_E[0] * K[0, i] + _BS_E[1] * K[1, i] + _BS_E[2] * K[2, i]
                 + _BS_E[3] * K[3, i])
        q = e / (atol + rtol * max(abs(y[i]), abs(ynew[i])))
        s += q * q
    return math.sqrt(s / n)
