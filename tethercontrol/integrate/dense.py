"""Dense output: the state anywhere inside an accepted step.

DOP853's 7th-order interpolant (Hairer, Norsett & Wanner, Sec. II.6; scipy's ``Dop853DenseOutput``),
which needs three extra stages of the step, and the Bogacki-Shampine step's cubic (scipy's
``RK23`` dense output). The integrator evaluates them at the output points and bisects the slack
functions on them.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from . import bs23 as _bs
from . import dop853 as _dop
from .stepper import N_STAGES, rk_stages

__all__ = ["bs23_eval", "dop853_coefficients", "dop853_eval"]

_A = np.ascontiguousarray(_dop.A)
_C = np.ascontiguousarray(_dop.C)
_D = np.ascontiguousarray(_dop.D)  # (4, 16)
_BS_P = np.ascontiguousarray(_bs.P)
#: right-hand-side calls the extra stages of :func:`dop853_coefficients` take
EXTRA_STAGES = _dop.N_STAGES_EXTENDED - _dop.N_STAGES - 1


@kernel
def dop853_coefficients(rhs, t_old, y_old, f_old, y_new, f_new, h, K, F, ytmp, model, act):
    """The interpolant's coefficients ``F`` (7 x n) of the step from ``(t_old, y_old)`` over
    ``h`` whose stages ``K`` holds; computes the three extra stages into ``K``."""
    n = y_old.size
    rk_stages(rhs, t_old, y_old, h, K, ytmp, _A, _C, N_STAGES + 1, _dop.N_STAGES_EXTENDED,
              model, act)
    for i in range(n):
        dy = y_new[i] - y_old[i]
        F[0, i] = dy
        F[1, i] = h * f_old[i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + f_old[i])
        for q in range(4):
            acc = 0.0
            for r in range(16):
                acc += _D[q, r] * K[r, i]
            F[3 + q, i] = h * acc


@kernel
def dop853_eval(t, t_old, h, y_old, F, out):
    """The DOP853 interpolant at ``t`` into ``out``."""
    x = (t - t_old) / h
    n = y_old.size
    for i in range(n):
        acc = 0.0
        for k in range(7):
            acc += F[6 - k, i]
            if k % 2 == 0:
                acc *= x
            else:
                acc *= 1.0 - x
        out[i] = acc + y_old[i]


@kernel
def bs23_eval(x, y, h, K, out):
    """The Bogacki-Shampine step's cubic at the fraction ``x`` of its step from ``y``, into
    ``out`` (``K``: the step's four stages)."""
    for i in range(y.size):
        acc = 0.0
        xp = 1.0
        for k in range(3):
            xp *= x
            acc += xp * (K[0, i] * _BS_P[0, k] + K[1, i] * _BS_P[1, k] + K[2, i] * _BS_P[2, k]
                         + K[3, i] * _BS_P[3, k])
        out[i] = y[i] + h * acc
