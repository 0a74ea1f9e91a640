"""The matrix exponential, compiled (numba), for the filter's transition matrix.

``scipy.linalg.expm`` cannot be called from compiled code, so :func:`expm` is the scaling and
squaring method of Higham (2005), "The scaling and squaring method for the matrix exponential
revisited", SIAM J. Matrix Anal. Appl. 26(4), 1179-1193, Algorithm 2.3: the diagonal Pade
approximant ``(V - U)^-1 (V + U)`` of the lowest degree ``m`` in 3, 5, 7, 9, 13 whose bound
``theta_m`` the matrix's 1-norm is within, and for norms above ``theta_13`` the degree 13 on the
matrix scaled by ``2^-s``, squared ``s`` times. (scipy's newer algorithm, Al-Mohy & Higham 2009,
scales less on badly scaled matrices; ``tests/test_matexp.py`` compares the two.) The filter's
short pieces of a sample (a reel's ramp ending 3e-7 rad in) take degree 3, a whole sample at
100 km degree 13.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .smallmat import matmul as _mm
from .smallmat import norm1 as _norm1
from .smallmat import solve

#: coefficients b_0..b_m of the degree-m Pade approximants (Higham 2005, Sec. 2), rows m = 3, 5,
#: 7, 9 (zero-padded), and of degree 13
_B_LOW = np.array([
    [120.0, 60.0, 12.0, 1.0, 0, 0, 0, 0, 0, 0],
    [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0, 0, 0, 0, 0],
    [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0, 0, 0],
    [17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0, 110880.0,
     3960.0, 90.0, 1.0]])
_B = np.array([64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
               1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
               33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0])
#: the largest 1-norms for which the degree 3, 5, 7, 9 and 13 approximants are accurate to double
#: precision (Higham 2005, Table 2.3)
_THETA_LOW = np.array([1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                       2.097847961257068e0])
THETA_13 = 5.371920351148152


@njit(cache=True, error_model="numpy")
def _pade_low(A, row):
    """The Pade approximant of degree ``3 + 2 row`` (3, 5, 7 or 9) of ``exp(A)``."""
    n = A.shape[0]
    b = _B_LOW[row]
    m = 3 + 2 * row
    A2 = np.empty((n, n))
    _mm(A, A, A2)
    Ak = np.eye(n)  # A^(2k)
    W = b[1] * Ak  # sum of b_(2k+1) A^(2k)
    V = b[0] * Ak  # sum of b_(2k) A^(2k)
    tmp = np.empty((n, n))
    for k in range(1, (m - 1) // 2 + 1):
        _mm(Ak, A2, tmp)
        Ak[:] = tmp
        W += b[2 * k + 1] * Ak
        V += b[2 * k] * Ak
    U = np.empty((n, n))
    _mm(A, W, U)
    return solve(V - U, V + U)


@njit(cache=True, error_model="numpy")
def _sum3(out, c1, M1, c2, M2, c3, M3):
    """``out = c1 M1 + c2 M2 + c3 M3`` (in loops: array expressions would allocate each term)."""
    n = out.shape[0]
    for i in range(n):
        for k in range(n):
            out[i, k] = c1 * M1[i, k] + c2 * M2[i, k] + c3 * M3[i, k]


@njit(cache=True, error_model="numpy")
def _even_part(A2, A4, A6, o, tmp, out):
    """``out = A6 (b[12+o] A6 + b[10+o] A4 + b[8+o] A2) + b[6+o] A6 + b[4+o] A4 + b[2+o] A2
    + b[o] I`` of the degree-13 coefficients: with ``o = 1`` the odd part of the approximant
    over ``X``, with ``o = 0`` its even part (``tmp``: scratch)."""
    b = _B
    _sum3(tmp, b[12 + o], A6, b[10 + o], A4, b[8 + o], A2)
    _mm(A6, tmp, out)
    _sum3(tmp, b[6 + o], A6, b[4 + o], A4, b[2 + o], A2)
    out += tmp
    for i in range(out.shape[0]):
        out[i, i] += b[o]


@njit(cache=True, error_model="numpy")
def expm(A):
    """``exp(A)`` of a square matrix (see the module docstring)."""
    n = A.shape[0]
    norm1 = _norm1(A)
    if not math.isfinite(norm1):  # (a diverged filter's matrix: its exponential is undefined)
        return np.full((n, n), np.nan)
    for row in range(_THETA_LOW.size):
        if norm1 <= _THETA_LOW[row]:
            return _pade_low(A, row)
    s = 0
    if norm1 > THETA_13:
        s = int(math.ceil(math.log2(norm1 / THETA_13)))
    X = A * (0.5**s)
    A2, A4, A6, W, U, V = (np.empty((n, n)), np.empty((n, n)), np.empty((n, n)),
                           np.empty((n, n)), np.empty((n, n)), np.empty((n, n)))
    _mm(X, X, A2)
    _mm(A2, A2, A4)
    _mm(A4, A2, A6)
    # U = X (A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I), V the even terms
    _even_part(A2, A4, A6, 1, V, W)
    _mm(X, W, U)
    _even_part(A2, A4, A6, 0, W, V)
    R = solve(V - U, V + U)
    for _ in range(s):
        _mm(R, R, W)
        R[:] = W
    return R
