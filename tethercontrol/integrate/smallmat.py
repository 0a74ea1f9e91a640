"""Products of small dense matrices, compiled (numba), for the filter's per-sample arithmetic.

At 6 x 6 numba's ``@`` (a BLAS call with its checks and a new array) costs several times the
arithmetic; these write into arrays the caller holds. The tests compare them with numpy's.
"""

from __future__ import annotations

from ..compiled import kernel

__all__ = ["matmul", "norm1", "solve"]


@kernel
def matmul(A, B, out):
    """``out = A B``; ``out`` must not be ``A`` or ``B``, which may be views (``B.T`` for
    ``A B^T``)."""
    if A.shape[0] == 6 and A.shape[1] == 6 and B.shape[1] == 6:
        _matmul6(A, B, out)
        return
    for i in range(A.shape[0]):
        for k in range(B.shape[1]):
            acc = 0.0
            for q in range(A.shape[1]):
                acc += A[i, q] * B[q, k]
            out[i, k] = acc


@kernel
def _matmul6(A, B, out):
    """:func:`matmul` of 6 x 6 matrices: with the bounds known to the compiler it unrolls the
    loops, faster than the general loops at this size."""
    for i in range(6):
        for k in range(6):
            acc = 0.0
            for q in range(6):
                acc += A[i, q] * B[q, k]
            out[i, k] = acc


@kernel
def norm1(A):
    """The 1-norm of ``A``: its largest column sum of absolute values."""
    best = 0.0
    for k in range(A.shape[1]):
        col = 0.0
        for i in range(A.shape[0]):
            col += abs(A[i, k])
        best = max(best, col)
    return best


@kernel
def solve(A, B):
    """``A^-1 B`` by Gaussian elimination with partial pivoting (LAPACK's ``getrf``/``getrs``
    algorithm; at 6 x 6 numba's ``np.linalg.solve`` spends more on its copies and checks than on
    the arithmetic). ``A`` is left alone; a singular ``A`` gives infinities or NaNs."""
    n = A.shape[0]
    M = A.copy()
    X = B.copy()
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(M[i, c]) > abs(M[p, c]):
                p = i
        if p != c:
            for k in range(n):
                M[c, k], M[p, k] = M[p, k], M[c, k]
            for k in range(X.shape[1]):
                X[c, k], X[p, k] = X[p, k], X[c, k]
        for i in range(c + 1, n):
            f = M[i, c] / M[c, c]
            for k in range(c + 1, n):
                M[i, k] -= f * M[c, k]
            for k in range(X.shape[1]):
                X[i, k] -= f * X[c, k]
    for c in range(n - 1, -1, -1):
        for k in range(X.shape[1]):
            acc = X[c, k]
            for q in range(c + 1, n):
                acc -= M[c, q] * X[q, k]
            X[c, k] = acc / M[c, c]
    return X
