"""Controllability per mode (PBH test) and the controllable part of a linear model.

With attachment points in the orbital plane the roll mode is uncontrollable (tether forces have no
out-of-plane component at the vertical). Controllability is checked per mode; designs work on the
controllable modes (a real modal decomposition), and the uncontrollable ones are reported
instead of failing inside the Riccati solver.

Why not ``control.ctrb``: in nondimensional units the controllability matrix of the reel-rate model
spans many orders of magnitude (its columns are ``A^k B`` with ``|A|`` of the order of the elastic
frequency squared), and at 1 km its numerical rank is 2 of 8 where the SI model gives 6. The PBH test looks
at one mode at a time and does not suffer from it; use :func:`controllability`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["controllability", "controllable_part", "pair_flag"]

#: a mode whose input coupling |w^H B| is below this fraction of |w| |B| is uncontrollable
PBH_TOL = 1e-9


def _real_modal_basis(A, idx, w, V):
    """Real basis of the span of the eigenvectors ``idx`` (each complex pair by Re and Im)."""
    cols = []
    for i in idx:
        if abs(w[i].imag) > 1e-12 * max(1.0, abs(w[i])):
            if w[i].imag > 0:
                cols += [V[:, i].real, V[:, i].imag]
        else:
            cols.append(V[:, i].real)
    return np.array(cols).T if cols else np.zeros((A.shape[0], 0))


def _groups(w):
    """Indices of (numerically) equal eigenvalues, grouped."""
    left = list(range(w.size))
    out = []
    while left:
        i = left.pop(0)
        same = [j for j in left if abs(w[j] - w[i]) <= 1e-9 * max(1.0, abs(w[i]))]
        for j in same:
            left.remove(j)
        out.append([i, *same])
    return out


def controllability(A, B):
    """Per-eigenvalue PBH test: ``(eigenvalues, controllable flags, eigenvectors)``.

    Mode i is uncontrollable if its left eigenvector w_i has ``|w_i^H B| <= PBH_TOL |w_i| |B|``.
    A repeated eigenvalue (two reels, or two tethers' zero modes) has no unique eigenvectors:
    its eigenspace is rotated first so that its left vectors are the singular vectors of their
    coupling ``W_g B`` (the combinations that the inputs reach, and those they do not, such as
    the difference of two reels driven by one common rate), and each is tested on its own.
    """
    w, V = np.linalg.eig(A)
    V = V.astype(complex)
    W = np.linalg.inv(V)
    nb = max(np.linalg.norm(B), 1e-300)
    flags = np.zeros(w.size, bool)
    for g in _groups(w):
        if len(g) > 1:
            U, _, _ = np.linalg.svd(W[g] @ B)
            W[g] = U.conj().T @ W[g]
            V[:, g] = V[:, g] @ U
        for i in g:
            flags[i] = bool(np.linalg.norm(W[i] @ B) > PBH_TOL * np.linalg.norm(W[i]) * nb)
    return w, flags, V


def controllable_part(A, B):
    """``(Ac, Bc, Tc, Pc, w, flags)``: the controllable modes in real modal coordinates.

    ``x ~ Tc z`` on the controllable subspace and ``z = Pc x`` (rows of ``T^-1``), so a gain
    ``Kc`` on ``z`` is ``K = Kc Pc`` on ``x``. Pairs are kept together.
    """
    w, flags, V = controllability(A, B)
    # a complex pair is controllable if either member is (they are conjugate)
    for i in range(w.size):
        if abs(w[i].imag) > 0:
            j = int(np.argmin(np.abs(w - np.conj(w[i])) + np.eye(w.size)[i] * 1e300))
            flags[i] = flags[j] = flags[i] or flags[j]
    c_idx = [i for i in range(w.size) if flags[i]]
    u_idx = [i for i in range(w.size) if not flags[i]]
    Tc = _real_modal_basis(A, c_idx, w, V)
    Tu = _real_modal_basis(A, u_idx, w, V)
    T = np.hstack([Tc, Tu])
    Ti = np.linalg.inv(T)
    Pc = Ti[: Tc.shape[1]]
    return Pc @ A @ Tc, Pc @ B, Tc, Pc, w, flags


def pair_flag(w, flags, k) -> bool:
    """PBH flag of eigenvalue ``k``; a complex pair is controllable if either member is."""
    if w[k].imag == 0.0:
        return bool(flags[k])
    j = int(np.argmin(np.abs(w - np.conj(w[k])) + np.eye(w.size)[k] * 1e300))
    return bool(flags[k] or flags[j])
