"""The matrix exponential, compiled (numba), for the filter's transition matrix.

``scipy.linalg.expm`` cannot be called from compiled code, so :func:`expm` is the scaling and
squaring method of Higham (2005), "The scaling and squaring method for the matrix exponential
revisited", SIAM J. Matrix Anal. Appl. 26(4), 1179-1193, Algorithm 2.3: the diagonal Pade
approximant ``(V - U)^-1 (V + U)`` of the lowest degree ``m`` in 3, 5, 7, 9, 13 whose bound
``theta_m`` the matrix's 1-norm is within, and for norms above ``theta_13`` the degree 13 on the
matrix scaled by ``2^-s``, squared ``s`` times.

Before it, a matrix is balanced (:func:`balance`): ``exp(A) = D exp(D^-1 A D) D^-1`` for any
diagonal ``D``, and with ``D`` of powers of 2 the similarity and its undoing are exact in floating
point. This is Ward's preprocessing (R. C. Ward 1977, "Numerical computation of the matrix
exponential with accuracy estimate", SIAM J. Numer. Anal. 14(4), 600-610), and it matters for the
filter: a Magnus step's ``Omega`` is ``h J`` with ``J = [[0, I], [K, C]]``, whose stiffness block
``K`` is the elastic frequency squared. Its 1-norm (about ``h w^2``: 444 for a 1 s sample at 1 km,
4.4 at 100 km) is far above its spectral size (``h w``, 0.72 and 0.07). Unbalanced it took degree
13 with seven squarings at 1 km and degree 13 at 100 km; balanced (1-norms 0.87 and 0.08) it takes
degree 7 and 5, without squaring. (scipy's newer algorithm, Al-Mohy & Higham 2009,
scales less on such matrices by other means; ``tests/test_matexp.py`` compares the two.)
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from .smallmat import matmul as _mm
from .smallmat import norm1 as _norm1
from .smallmat import solve

__all__ = ["balance", "expm"]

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


#: the sweeps of :func:`balance` at most, and the largest power of 2 it scales a row by in one
#: step (LAPACK's ``dgebal`` bounds the factors by the safe minimum and maximum instead)
_SWEEPS = 20
_MAX_FACTOR = 2.0**30


@kernel
def balance(A, B, d):
    """Parlett & Reinsch's balancing (Numer. Math. 13, 1969, 293-304; EISPACK's ``balanc``, the
    scaling part of LAPACK's ``dgebal``), in powers of 2: ``B = D^-1 A D`` with ``D = diag(d)``
    such that each off-diagonal row and column of ``B`` has about the same 1-norm. Rows or
    columns that are zero off the diagonal are left alone. ``B`` and ``d`` are written."""
    n = A.shape[0]
    B[:] = A
    d[:] = 1.0
    for _ in range(_SWEEPS):
        done = True
        for i in range(n):
            c = r = 0.0
            for k in range(n):
                if k != i:
                    c += abs(B[k, i])
                    r += abs(B[i, k])
            if c == 0.0 or r == 0.0:
                continue
            s = c + r
            f = 1.0
            while c < 0.5 * r and f < _MAX_FACTOR:  # (c, r: the column's and row's after f)
                f *= 2.0
                c *= 2.0
                r *= 0.5
            while c >= 2.0 * r and f > 1.0 / _MAX_FACTOR:
                f *= 0.5
                c *= 0.5
                r *= 2.0
            if c + r < 0.95 * s:
                done = False
                d[i] *= f
                for k in range(n):
                    B[i, k] /= f
                    B[k, i] *= f
        if done:
            break


@kernel
def _pade_low(A, row):
    """The Pade approximant of degree ``3 + 2 row`` (3, 5, 7 or 9) of ``exp(A)``."""
    n = A.shape[0]
    b = _B_LOW[row]
    A2, Ak, tmp = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))  # Ak: A^(2k)
    W, V = np.zeros((n, n)), np.zeros((n, n))  # the sums of b_(2k+1) A^(2k) and b_(2k) A^(2k)
    for i in range(n):
        W[i, i] = b[1]
        V[i, i] = b[0]
    _mm(A, A, A2)
    Ak[:] = A2
    for k in range(1, row + 2):
        if k > 1:
            _mm(Ak, A2, tmp)
            Ak[:] = tmp
        for i in range(n):
            for q in range(n):
                W[i, q] += b[2 * k + 1] * Ak[i, q]
                V[i, q] += b[2 * k] * Ak[i, q]
    _mm(A, W, tmp)  # U
    return _ratio(V, tmp)


@kernel
def _ratio(V, U):
    """The approximant ``(V - U)^-1 (V + U)``; ``V`` and ``U`` are overwritten."""
    for i in range(V.shape[0]):
        for q in range(V.shape[1]):
            v, u = V[i, q], U[i, q]
            V[i, q] = v - u
            U[i, q] = v + u
    return solve(V, U)


@kernel
def _sum3(out, c1, M1, c2, M2, c3, M3):
    """``out = c1 M1 + c2 M2 + c3 M3`` (in loops: array expressions would allocate each term)."""
    n = out.shape[0]
    for i in range(n):
        for k in range(n):
            out[i, k] = c1 * M1[i, k] + c2 * M2[i, k] + c3 * M3[i, k]


@kernel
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


@kernel
def expm(A):
    """``exp(A)`` of a square matrix (see the module docstring)."""
    n = A.shape[0]
    norm1 = _norm1(A)
    if not math.isfinite(norm1):  # (a diverged filter's matrix: its exponential is undefined)
        return np.full((n, n), np.nan)
    if norm1 <= _THETA_LOW[0]:  # (degree 3 already: nothing to gain)
        return _pade_low(A, np.int64(0))
    B, d = np.empty((n, n)), np.empty(n)
    balance(A, B, d)
    norm_b = _norm1(B)
    if norm_b >= norm1:
        return _scaled_pade(A, norm1)
    R = _scaled_pade(B, norm_b)
    for i in range(n):
        for k in range(n):
            R[i, k] *= d[i] / d[k]
    return R


@kernel
def _scaled_pade(A, norm1):
    """Higham's algorithm on ``A`` of 1-norm ``norm1`` (the module docstring)."""
    n = A.shape[0]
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
    _even_part(A2, A4, A6, np.int64(1), V, W)
    _mm(X, W, U)
    _even_part(A2, A4, A6, np.int64(0), W, V)
    R = _ratio(V, U)
    for _ in range(s):
        _mm(R, R, W)
        R[:] = W
    return R
