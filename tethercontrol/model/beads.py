"""Tethers with mass: the lumped-mass (bead) model, compiled, in the rotating orbital frame.

Tether ``j`` of unstretched length ``l_j0`` and mass ``m_t = rho A l_j0`` is ``n_j`` point
masses (beads) joined by ``n_j + 1`` unilateral Kelvin-Voigt segments: node 0 is the attachment
``p_j``, nodes ``1..n_j`` the beads, node ``n_j + 1`` the subsatellite. Every segment has the
unstretched length ``l_j0 / (n_j + 1)`` and the tether's law of :mod:`tethercontrol.model.dynamics`
(``lambda = delta_j max(0, eps + eta_j eps')``, slack at negative strain). The mass is lumped as
usual: each bead carries one segment's mass ``m_t / (n_j + 1)``, and the half segments at the
ends go to the orbiter (where they do nothing) and to the subsatellite, whose mass becomes
``m + sum_j m_t,j / (2 (n_j + 1))``. The first moment of the mass about the orbiter is then the
continuous tether's, ``m_t L / 2``, at every bead count, so the static tension at the orbiter is
``3 Omega^2 L (m + m_t / 2)`` at any count, up to the tether's stretch (0.2 % at 100 km); the
string frequencies converge as ``1 / n_j^2``
(``analyses/study_bead_convergence.py``).

Per unit ``m`` and in units of ``L_ref`` and ``theta``, a bead of mass ratio ``mu = sigma_j
l_j0 / (n_j + 1)`` (``sigma_j = rho A L_ref / m``) moves as the subsatellite does (Hill's equations of
:mod:`tethercontrol.model.dynamics`) under the forces of its two segments divided by ``mu``.

Reeling at the orbiter end. With a reel-rate (or the exponential program) all segments keep
equal unstretched lengths ``l_j0 / (n_j + 1)`` and the beads' masses follow ``l_j0``: the mass
reeled in leaves every bead at that bead's own velocity, so it takes no momentum with it (the
momentum the material carries along the tether between beads, of order ``rho A l_j0'`` times
the relative speed, is neglected; it vanishes at constant length). With a tension servo the
reel pays tether in and out of the first segment only: that segment carries the servo's tension
and the interior segments keep their material and length ``l_j0 / (n_j + 1)`` of the start.

State ``y = [x, y, z, x', y', z', l_10 .. l_N0, q_1 .. q_B, q_1' .. q_B']``: the massless
model's ``6 + N`` entries first, then the ``B = sum n_j`` bead positions (3 each, tether by
tether, from the orbiter's end) and their velocities. With no beads this module hands every
call to :mod:`tethercontrol.model.dynamics`, so a massless tether is that model exactly.

The tether table ``tt`` (shape (N, 4), built by :func:`tether_table`) holds per tether ``[K,
n_j, sigma_j, first bead]``; its column 0 is the exponential reel constant that
:mod:`tethercontrol.model.dynamics` reads.

Event functions: one per segment, ``N + B`` in all, tether by tether from the orbiter's end;
segment 0 of a servo-held tether is +1 (it has no slack transitions).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import dynamics

__all__ = [
    "tether_table",
    "n_beads",
    "n_events",
    "event_segments",
    "bead_slices",
    "bead_positions",
    "has_beads",
    "segment_strain",
    "segment_tension",
    "bead_derivative",
    "subsatellite_mass",
    "bead_masses",
    "plant_derivative",
    "event_functions",
    "event_function",
    "attachment_tension",
    "max_strain",
    "tensions_and_strains",
    "end_tensions",
    "segment_tensions",
    "jacobi_integral",
]

#: columns of the tether table
T_KREEL, T_BEADS, T_SIGMA, T_FIRST = range(4)
N_TT = 4


def tether_table(kreel, beads=None, sigma=None) -> np.ndarray:
    """The tether table of :mod:`tethercontrol.model.beads`: reel constants ``kreel`` (N,), bead counts
    (default none) and ``sigma = rho A L_ref / m`` per tether."""
    kreel = np.asarray(kreel, float)
    n = kreel.size
    tt = np.zeros((n, N_TT))
    tt[:, T_KREEL] = kreel
    if beads is not None:
        b = np.asarray(beads, int)
        tt[:, T_BEADS] = b
        tt[:, T_FIRST] = np.concatenate([[0], np.cumsum(b)[:-1]])
    if sigma is not None:
        tt[:, T_SIGMA] = sigma
    return tt


def n_beads(tt) -> int:
    """Beads in all tethers, ``B``."""
    return int(np.sum(tt[:, T_BEADS]))


def n_events(tt) -> int:
    """Event functions (segments) of the model: ``N + B``."""
    return tt.shape[0] + n_beads(tt)


def event_segments(tt):
    """Tether (from 0) and segment (0 at the orbiter) of every event function."""
    tj, sk = [], []
    for j in range(tt.shape[0]):
        for k in range(int(tt[j, T_BEADS]) + 1):
            tj.append(j)
            sk.append(k)
    return np.array(tj, dtype=np.int64), np.array(sk, dtype=np.int64)


def bead_slices(n_tethers: int, tt):
    """Index arrays of the bead positions ``(B, 3)`` and velocities in the state vector."""
    b = n_beads(tt)
    base = 6 + n_tethers
    pos = base + np.arange(3 * b).reshape(b, 3)
    return pos, pos + 3 * b


def bead_positions(Y, n_tethers: int, tt, j: int):
    """Positions of tether ``j``'s nodes along trajectory ``Y`` (n, state): shape (n, n_j + 2, 3)
    from the attachment (left to the caller: it is not in the state, filled with NaN) through the
    beads to the subsatellite."""
    Y = np.atleast_2d(Y)
    pos, _ = bead_slices(n_tethers, tt)
    nj = int(tt[j, T_BEADS])
    first = int(tt[j, T_FIRST])
    out = np.full((Y.shape[0], nj + 2, 3), np.nan)
    out[:, 1:nj + 1] = Y[:, pos[first:first + nj]]
    out[:, nj + 1] = Y[:, :3]
    return out


@njit(cache=True, error_model="numpy")
def has_beads(tt):
    """True if any tether has beads."""
    for j in range(tt.shape[0]):
        if tt[j, 1] > 0.0:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _total_beads(tt):
    """``B``: the last tether's first bead plus its beads (the table numbers them in order)."""
    n = tt.shape[0]
    return int(tt[n - 1, 3] + tt[n - 1, 1])


@njit(cache=True, error_model="numpy")
def _node(j, k, n_t, tt):
    """State index of node ``k`` of tether ``j``'s position (-1: the attachment; 0: the
    subsatellite); its velocity is at index + 3 for the subsatellite, + 3 B for a bead."""
    nj = int(tt[j, 1])
    if k == 0:
        return -1
    if k == nj + 1:
        return 0
    return 6 + n_t + 3 * (int(tt[j, 3]) + k - 1)


@njit(cache=True, error_model="numpy")
def _vel(i, b_all):
    return 3 if i == 0 else i + 3 * b_all


@njit(cache=True, error_model="numpy")
def segment_strain(theta, y, j, k, P, eta, tt, act):
    """Strain, strain rate and length of segment ``k`` of tether ``j`` (beaded), with the vector
    from its lower node to its upper one: ``(eps, eps', ell, dx, dy, dz)`` where the segment runs
    from node ``k`` (orbiter side) to node ``k + 1``, and ``(dx, dy, dz)`` is node ``k + 1``
    minus node ``k``."""
    n_t = P.shape[0]
    b_all = _total_beads(tt)
    ia = _node(j, k, n_t, tt)
    ib = _node(j, k + 1, n_t, tt)
    if ia < 0:
        ax, ay, az, avx, avy, avz = P[j, 0], P[j, 1], P[j, 2], 0.0, 0.0, 0.0
    else:
        va = _vel(ia, b_all)
        ax, ay, az, avx, avy, avz = y[ia], y[ia + 1], y[ia + 2], y[va], y[va + 1], y[va + 2]
    vb = _vel(ib, b_all)
    dx = y[ib] - ax
    dy = y[ib + 1] - ay
    dz = y[ib + 2] - az
    ell = math.sqrt(dx * dx + dy * dy + dz * dz)
    nseg = tt[j, 1] + 1.0
    s0 = y[6 + j] / nseg
    eps = ell / s0 - 1.0
    if eta[j] > 0.0:
        ldot = (dx * (y[vb] - avx) + dy * (y[vb + 1] - avy) + dz * (y[vb + 2] - avz)) / ell
        # a servo-held tether's interior segments keep their length
        s0dot = 0.0 if act[j, 3] != 0.0 else dynamics.reel_rate(theta, j, y, tt, act) / nseg
        epsdot = ldot / s0 - ell * s0dot / (s0 * s0)
    else:
        epsdot = 0.0
    return eps, epsdot, ell, dx, dy, dz


@njit(cache=True, error_model="numpy")
def segment_tension(theta, y, j, k, P, delta, eta, tt, act):
    """Tension of segment ``k`` of tether ``j`` (beaded), with its strain, length and vector."""
    eps, epsdot, ell, dx, dy, dz = segment_strain(theta, y, j, k, P, eta, tt, act)
    if k == 0 and act[j, 3] != 0.0:
        lam = dynamics.actuator_tension(theta, j, act)
    else:
        lam = dynamics.tension_law(eps, epsdot, delta[j], eta[j])
    return lam, eps, ell, dx, dy, dz


@njit(cache=True, error_model="numpy")
def _accelerate(out, iv, ip, y, fx, fy, fz, mass):
    """Hill's equations for the node at position index ``ip`` (velocity ``iv``) with the force
    ``f`` on a mass ratio ``mass``."""
    out[ip] = y[iv]
    out[ip + 1] = y[iv + 1]
    out[ip + 2] = y[iv + 2]
    out[iv] = -y[ip] + fx / mass
    out[iv + 1] = 2.0 * y[iv + 2] + 3.0 * y[ip + 1] + fy / mass
    out[iv + 2] = -2.0 * y[iv + 1] + fz / mass


@njit(cache=True, error_model="numpy")
def bead_derivative(theta, y, out, P, delta, eta, tt, act):
    """Right-hand side of the beaded model, written into ``out``."""
    n_t = P.shape[0]
    b_all = _total_beads(tt)
    fs = np.zeros(3)  # the force on the subsatellite
    m_sub = subsatellite_mass(y, tt)
    for j in range(n_t):
        nj = int(tt[j, 1])
        mu = tt[j, 2] * y[6 + j] / (nj + 1)
        # the force on node k of the segment on its orbiter side, carried along the chain
        prev_x = prev_y = prev_z = 0.0
        for k in range(nj + 1):
            lam, eps, ell, dx, dy, dz = segment_tension(theta, y, j, k, P, delta, eta, tt, act)
            s = lam / ell if lam != 0.0 else 0.0
            # segment k pulls node k + 1 towards node k and node k towards node k + 1
            if k > 0:
                ip = _node(j, k, n_t, tt)
                _accelerate(out, ip + 3 * b_all, ip, y, prev_x + s * dx, prev_y + s * dy,
                            prev_z + s * dz, mu)
            prev_x, prev_y, prev_z = -s * dx, -s * dy, -s * dz
        fs[0] += prev_x
        fs[1] += prev_y
        fs[2] += prev_z
        out[6 + j] = 0.0 if act[j, 3] != 0.0 else dynamics.reel_rate(theta, j, y, tt, act)
    _accelerate(out, 3, 0, y, fs[0], fs[1], fs[2], m_sub)


@njit(cache=True, error_model="numpy")
def subsatellite_mass(y, tt):
    """The subsatellite's mass ratio with the half segments of the beaded tethers' ends."""
    m = 1.0
    for j in range(tt.shape[0]):
        if tt[j, 1] > 0.0:
            m += 0.5 * tt[j, 2] * y[6 + j] / (tt[j, 1] + 1.0)
    return m


def bead_masses(y, tt) -> np.ndarray:
    """Mass ratios of the subsatellite and every bead (one per position coordinate), in the state
    order of :func:`bead_slices`: shape (3 + 3 B,)."""
    parts = [np.full(3, subsatellite_mass(y, tt))]
    for j in range(tt.shape[0]):
        nj = int(tt[j, T_BEADS])
        parts.append(np.full(3 * nj, tt[j, T_SIGMA] * y[6 + j] / (nj + 1)))
    return np.concatenate(parts)


@njit(cache=True, error_model="numpy")
def plant_derivative(theta, y, out, P, delta, eta, tt, act):
    """The plant's right-hand side: beaded where the table says so, else the massless model."""
    if has_beads(tt):
        bead_derivative(theta, y, out, P, delta, eta, tt, act)
    else:
        dynamics.state_derivative(theta, y, out, P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def event_functions(theta, y, g, P, eta, tt, act):
    """The ``N + B`` slack functions (one per segment), written into ``g``."""
    if not has_beads(tt):
        dynamics.slack_functions(theta, y, g, P, eta, tt, act)
        return
    i = 0
    for j in range(P.shape[0]):
        for k in range(int(tt[j, 1]) + 1):
            if k == 0 and act[j, 3] != 0.0:
                g[i] = 1.0
            else:
                eps, epsdot, ell, dx, dy, dz = segment_strain(theta, y, j, k, P, eta, tt, act)
                g[i] = dynamics.slack_function(eps, epsdot, eta[j])
            i += 1


@njit(cache=True, error_model="numpy")
def event_function(theta, y, i, P, eta, tt, act):
    """Slack function ``i`` alone (of :func:`event_functions`): the integrator bisects one."""
    for j in range(P.shape[0]):
        nseg = int(tt[j, 1]) + 1
        if i >= nseg:
            i -= nseg
            continue
        if act[j, 3] != 0.0 and i == 0:
            return 1.0
        if nseg == 1:
            eps, epsdot = dynamics.tether_strain(theta, y, j, P, eta, tt, act)[:2]
        else:
            eps, epsdot = segment_strain(theta, y, j, i, P, eta, tt, act)[:2]
        return dynamics.slack_function(eps, epsdot, eta[j])
    return 1.0


@njit(cache=True, error_model="numpy")
def attachment_tension(theta, y, j, P, delta, eta, tt, act):
    """Tension of tether ``j`` at the orbiter (where the reel and the load cell are), its strain
    there, and the first segment's length and vector (pointing away from the orbiter)."""
    if tt[j, 1] > 0.0:
        return segment_tension(theta, y, j, 0, P, delta, eta, tt, act)
    return dynamics.tether_tension(theta, y, j, P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def max_strain(theta, y, j, P, eta, tt, act):
    """The largest segment strain of tether ``j`` (servo-held segment 0 left out)."""
    if tt[j, 1] == 0.0:
        return dynamics.tether_strain(theta, y, j, P, eta, tt, act)[0]
    e = -np.inf
    for k in range(int(tt[j, 1]) + 1):
        if k == 0 and act[j, 3] != 0.0:
            continue
        e = max(e, segment_strain(theta, y, j, k, P, eta, tt, act)[0])
    return e


@njit(cache=True, error_model="numpy")
def tensions_and_strains(theta, Y, P, delta, eta, tt, act):
    """Nondimensional tensions and strains at the orbiter (``N`` columns each) along a
    trajectory ``Y`` at ``theta`` (n,), of either model."""
    n = Y.shape[0]
    n_t = P.shape[0]
    lam = np.empty((n, n_t))
    strain = np.empty((n, n_t))
    for i in range(n):
        for j in range(n_t):
            la, eps, ell, dx, dy, dz = attachment_tension(theta[i], Y[i], j, P, delta, eta, tt, act)
            lam[i, j] = la
            strain[i, j] = eps
    return lam, strain


@njit(cache=True, error_model="numpy")
def end_tensions(theta, Y, P, delta, eta, tt, act):
    """Tensions at the subsatellite's end (``N`` columns) along a trajectory ``Y``: the last
    segment's; the attachment's for a massless tether, whose tension is uniform."""
    n = Y.shape[0]
    n_t = P.shape[0]
    lam = np.empty((n, n_t))
    for i in range(n):
        for j in range(n_t):
            nj = int(tt[j, 1])
            if nj > 0:
                lam[i, j] = segment_tension(theta[i], Y[i], j, nj, P, delta, eta, tt, act)[0]
            else:
                lam[i, j] = attachment_tension(theta[i], Y[i], j, P, delta, eta, tt, act)[0]
    return lam


def segment_tensions(theta, y, P, delta, eta, tt, act, j):
    """Tensions of every segment of tether ``j`` at one state (from the orbiter's end)."""
    nj = int(tt[j, T_BEADS])
    if nj == 0:
        return np.array([dynamics.tether_tension(theta, y, j, P, delta, eta, tt, act)[0]])
    return np.array([segment_tension(theta, y, j, k, P, delta, eta, tt, act)[0]
                     for k in range(nj + 1)])


def jacobi_integral(Y, P, delta, tt):
    """Jacobi-type integral per unit ``m Omega^2 L_ref^2`` with the beads: the kinetic energy in
    the rotating frame and the effective potential of the subsatellite and every bead, plus the
    strain energy of every segment (``delta l_j0 eps^2 U(eps) / (2 (n_j + 1))``, Eq. 7 per
    segment). Conserved at constant unstretched lengths with undamped tethers."""
    Y = np.atleast_2d(np.asarray(Y, float))
    n_t = P.shape[0]
    if not has_beads(tt):
        return dynamics.jacobi_integral(Y, P, delta)
    r, v, l0 = Y[:, :3], Y[:, 3:6], Y[:, 6:6 + n_t]
    pos, vel = bead_slices(n_t, tt)
    m_sub = np.array([subsatellite_mass(yy, tt) for yy in Y])
    C = m_sub * (0.5 * np.sum(v * v, axis=1) + 0.5 * (r[:, 0] ** 2 - 3 * r[:, 1] ** 2))
    for j in range(n_t):
        nj = int(tt[j, T_BEADS])
        first = int(tt[j, T_FIRST])
        mu = tt[j, T_SIGMA] * l0[:, j] / (nj + 1)
        q = Y[:, pos[first:first + nj]]  # (n, nj, 3)
        qd = Y[:, vel[first:first + nj]]
        C += mu * np.sum(0.5 * np.sum(qd * qd, axis=2) + 0.5 * (q[..., 0] ** 2 - 3 * q[..., 1] ** 2),
                         axis=1)
        nodes = np.concatenate([np.broadcast_to(P[j], (Y.shape[0], 1, 3)), q, r[:, None, :]], axis=1)
        ell = np.linalg.norm(np.diff(nodes, axis=1), axis=2)
        s0 = (l0[:, j] / (nj + 1))[:, None]
        eps = ell / s0 - 1.0
        C += 0.5 * delta[j] * np.sum(s0 * np.where(eps > 0, eps, 0.0) ** 2, axis=1)
    return C
