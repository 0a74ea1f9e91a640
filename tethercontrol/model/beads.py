"""Tethers with mass: the lumped-mass (bead) model, compiled, in the rotating orbital frame.

Tether ``j`` of unstretched length ``l_j0`` and mass ``m_t = rho A l_j0`` is ``n_j`` point
masses (beads) joined by ``n_j + 1`` unilateral Kelvin-Voigt segments: node 0 is the attachment
``p_j``, nodes ``1..n_j`` the beads, node ``n_j + 1`` the subsatellite. Every segment has the
unstretched length ``l_j0 / (n_j + 1)`` and the tether's law of
:mod:`tethercontrol.model.tension` (``lambda = delta_j max(0, eps + eta_j eps')``, slack at
negative strain). The mass is lumped as usual: each bead carries one segment's mass
``m_t / (n_j + 1)``, and the half segments at the ends go to the orbiter (where they do
nothing) and to the subsatellite, whose mass becomes ``m + sum_j m_t,j / (2 (n_j + 1))``. The
first moment of the mass about the orbiter is then the continuous tether's, ``m_t L / 2``, at
every bead count, so the static tension at the orbiter is ``3 Omega^2 L (m + m_t / 2)`` at any
count, up to the tether's stretch; the string frequencies converge as ``1 / n_j^2`` (the
validation pages).

Per unit ``m`` and in units of ``L_ref`` and ``theta``, a bead of mass ratio ``mu = sigma_j
l_j0 / (n_j + 1)`` (``sigma_j = rho A L_ref / m``) moves as the subsatellite does (Hill's
equations of :mod:`tethercontrol.model.massless`) under the forces of its two segments divided
by ``mu``; in air, with the drag of the half segments on either side of it (the subsatellite
with that of its last half segment and its own: :mod:`tethercontrol.model.drag`).

Reeling at the orbiter end. With a reel-rate (or the exponential program) all segments keep
equal unstretched lengths ``l_j0 / (n_j + 1)`` and the beads' masses follow ``l_j0``: the mass
reeled in leaves every bead at that bead's own velocity, so it takes no momentum with it (the
momentum the material carries along the tether between beads, of order ``rho A l_j0'`` times
the relative speed, is neglected; it vanishes at constant length). With a tension servo the
reel pays tether in and out of the first segment only: that segment carries the servo's tension
and the interior segments keep their material and length ``l_j0 / (n_j + 1)`` of the start.
So does a winch's tension drive (:mod:`tethercontrol.model.winch`): its drum pays out into the
first segment, whose tension it reads, and the beads keep their mass (the drive is collocated;
spread over the segments, the travel would reach the far end at once, and the drive's feedback
would then pump the tether's axial modes). A run under the drive sets the record's ``w_seg``,
the segments' unstretched length at the start, and the geometry is that from start to end,
through a cut too.

State ``y = [x, y, z, x', y', z', l_10 .. l_N0, q_1 .. q_B, q_1' .. q_B']``: the massless
model's ``6 + N`` entries first, then the ``B = sum n_j`` bead positions (3 each, tether by
tether, from the orbiter's end) and their velocities. Slack functions: one per segment,
``N + B`` in all, tether by tether from the orbiter's end; segment 0 of a servo-held tether is
+1 (it has no slack transitions).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from .drag import air_state, bead_drag, density, lumped_tether_drag, point_drag, relative_velocity
from .orbit import eccentric_acceleration, frame_terms
from .records import CUT_MODE, TENSION_MODE, n_beads
from .tension import actuator_tension, reel_rate, slack_function, tension_law
from .winch import has_winch, winch_derivative

__all__ = ["bead_derivative", "bead_masses", "bead_positions", "bead_slices", "has_beads",
           "jacobi_integral", "segment_events", "segment_strain", "segment_tension",
           "subsatellite_mass"]


def bead_slices(model):
    """Index arrays of the bead positions ``(B, 3)`` and velocities in the state vector."""
    b = n_beads(model)
    base = 6 + model.size
    pos = base + np.arange(3 * b).reshape(b, 3)
    return pos, pos + 3 * b


def bead_positions(Y, model, j: int):
    """Positions of tether ``j``'s nodes along trajectory ``Y`` (n, state): shape (n, n_j + 2, 3)
    from the attachment (left to the caller: it is not in the state, filled with NaN) through the
    beads to the subsatellite."""
    Y = np.atleast_2d(Y)
    pos, _ = bead_slices(model)
    nj = int(model[j]["beads"])
    first = int(model[j]["first"])
    out = np.full((Y.shape[0], nj + 2, 3), np.nan)
    out[:, 1:nj + 1] = Y[:, pos[first:first + nj]]
    out[:, nj + 1] = Y[:, :3]
    return out


@kernel
def has_beads(model):
    """True if any tether has beads."""
    for j in range(model.size):
        if model[j]["beads"] > 0:
            return True
    return False


@kernel
def _total_beads(model):
    """``B``: the last tether's first bead plus its beads (they are numbered in order)."""
    n = model.size
    return model[n - 1]["first"] + model[n - 1]["beads"]


@kernel
def _node(j, k, n_t, model):
    """State index of node ``k`` of tether ``j``'s position (-1: the attachment; 0: the
    subsatellite); its velocity is at index + 3 for the subsatellite, + 3 B for a bead."""
    nj = model[j]["beads"]
    if k == 0:
        return -1
    if k == nj + 1:
        return 0
    return 6 + n_t + 3 * (model[j]["first"] + k - 1)


@kernel
def _vel(i, b_all):
    return 3 if i == 0 else i + 3 * b_all


@kernel
def segment_strain(theta, y, j, k, model, act):
    """Strain, strain rate and length of segment ``k`` of tether ``j`` (beaded), with the vector
    from its lower node to its upper one: ``(eps, eps', ell, dx, dy, dz)`` where the segment runs
    from node ``k`` (orbiter side) to node ``k + 1``, and ``(dx, dy, dz)`` is node ``k + 1``
    minus node ``k``."""
    n_t = model.size
    b_all = _total_beads(model)
    ia = _node(j, k, n_t, model)
    ib = _node(j, k + 1, n_t, model)
    if ia < 0:
        p = model[j]["P"]
        ax, ay, az, avx, avy, avz = p[0], p[1], p[2], 0.0, 0.0, 0.0
    else:
        va = _vel(ia, b_all)
        ax, ay, az, avx, avy, avz = y[ia], y[ia + 1], y[ia + 2], y[va], y[va + 1], y[va + 2]
    vb = _vel(ib, b_all)
    dx = y[ib] - ax
    dy = y[ib + 1] - ay
    dz = y[ib + 2] - az
    ell = math.sqrt(dx * dx + dy * dy + dz * dz)
    nseg = model[j]["beads"] + 1.0
    if model[j]["w_seg"] == 0.0:  # (a reel: its travel spread over the segments)
        s0 = y[6 + j] / nseg
    elif k == 0:  # (a winch's tension drive pays out into the first segment alone)
        s0 = y[6 + j] - (nseg - 1.0) * model[j]["w_seg"]
    else:
        s0 = model[j]["w_seg"]
    eps = ell / s0 - 1.0
    if model[j]["eta"] > 0.0:
        ldot = (dx * (y[vb] - avx) + dy * (y[vb + 1] - avy) + dz * (y[vb + 2] - avz)) / ell
        # a servo-held tether's interior segments keep their length (damped tethers are not put
        # on winches: their drive's payout, into the first segment, is not here)
        s0dot = 0.0 if act[j, 3] != 0.0 else reel_rate(theta, j, y, model, act) / nseg
        epsdot = ldot / s0 - ell * s0dot / (s0 * s0)
    else:
        epsdot = 0.0
    return eps, epsdot, ell, dx, dy, dz


@kernel
def segment_tension(theta, y, j, k, model, act):
    """Tension of segment ``k`` of tether ``j`` (beaded), with its strain, length and vector."""
    eps, epsdot, ell, dx, dy, dz = segment_strain(theta, y, j, k, model, act)
    if k == 0 and act[j, 3] != 0.0:
        lam = actuator_tension(theta, j, act)
    else:
        lam = tension_law(eps, epsdot, model[j]["delta"], model[j]["eta"])
    return lam, eps, ell, dx, dy, dz


@kernel
def _accelerate(out, iv, ip, y, fx, fy, fz, mass, terms):
    """Hill's equations for the node at position index ``ip`` (velocity ``iv``) with the force
    ``f`` on a mass ratio ``mass``; on an eccentric orbit (``terms = (w, w', k)``, with ``w``
    not 0) the frame's terms of :mod:`tethercontrol.model.orbit`."""
    out[ip] = y[iv]
    out[ip + 1] = y[iv + 1]
    out[ip + 2] = y[iv + 2]
    if terms[0] == 0.0:  # (a circular orbit: as it always was, to the bit)
        out[iv] = -y[ip] + fx / mass
        out[iv + 1] = 2.0 * y[iv + 2] + 3.0 * y[ip + 1] + fy / mass
        out[iv + 2] = -2.0 * y[iv + 1] + fz / mass
        return
    ax, ay, az = eccentric_acceleration(terms, y[ip], y[ip + 1], y[ip + 2], y[iv], y[iv + 1],
                                        y[iv + 2])
    out[iv] = ax + fx / mass
    out[iv + 1] = ay + fy / mass
    out[iv + 2] = az + fz / mass


@kernel
def bead_derivative(theta, y, out, model, act):
    """Right-hand side of the beaded model, written into ``out``."""
    n_t = model.size
    b_all = _total_beads(model)
    fs = np.zeros(3)  # the force on the subsatellite
    m_sub = subsatellite_mass(y, model)
    terms = (0.0, 0.0, 0.0)  # (a circular orbit: Hill's equations)
    if model[0]["ecc"] != 0.0:
        terms = frame_terms(theta, model[0]["ecc"], model[0]["m0"])
    air = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if model[0]["drag"] != 0:
        air = air_state(theta, model)
        _body_drag(air, y, fs, model)
    winches = has_winch(model)
    # (at the drums: the first segments' tensions and lengths)
    drum = np.empty((n_t if winches else 0, 2))
    for j in range(n_t):
        nj = model[j]["beads"]
        # (the beads' mass follows the reel, or stays where a winch's drive pays out)
        if model[j]["w_seg"] == 0.0:
            mu = model[j]["sigma"] * y[6 + j] / (nj + 1)
        else:
            mu = model[j]["sigma"] * model[j]["w_seg"]
        c = model[j]["cd_tether"] if model[0]["drag"] != 0 else 0.0
        cut = act[j, TENSION_MODE] == CUT_MODE
        # the force on node k of the segment on its orbiter side, carried along the chain, and
        # that segment's vector and length (the tangent and share of the node's drag)
        prev_x = prev_y = prev_z = 0.0
        px = py = pz = pl = 0.0
        for k in range(nj + 1):
            lam, eps, ell, dx, dy, dz = segment_tension(theta, y, j, k, model, act)
            s = lam / ell if lam != 0.0 else 0.0
            if winches and k == 0:
                drum[j, 0] = lam
                drum[j, 1] = ell
            # segment k pulls node k + 1 towards node k and node k towards node k + 1
            if k > 0:
                ip = _node(j, k, n_t, model)
                iv = ip + 3 * b_all
                gx, gy, gz = prev_x + s * dx, prev_y + s * dy, prev_z + s * dz
                if c != 0.0:
                    # (a cut tether's first segment is gone: bead 1 ends the chain)
                    first_cut = cut and k == 1
                    bx, by, bz = bead_drag(air, c, y[ip], y[ip + 1], y[ip + 2], y[iv], y[iv + 1],
                                           y[iv + 2], dx if first_cut else px + dx,
                                           dy if first_cut else py + dy,
                                           dz if first_cut else pz + dz,
                                           0.5 * (ell if first_cut else pl + ell), model)
                    gx, gy, gz = gx + bx, gy + by, gz + bz
                _accelerate(out, iv, ip, y, gx, gy, gz, mu, terms)
            prev_x, prev_y, prev_z = -s * dx, -s * dy, -s * dz
            px, py, pz, pl = dx, dy, dz, ell
        fs[0] += prev_x
        fs[1] += prev_y
        fs[2] += prev_z
        if c != 0.0 and not (cut and nj == 0):
            if nj == 0:  # a massless tether among beaded ones: its lumped share
                bx, by, bz = lumped_tether_drag(j, y, air, model)
            else:  # the last half segment's
                bx, by, bz = bead_drag(air, c, y[0], y[1], y[2], y[3], y[4], y[5], px, py, pz,
                                       0.5 * pl, model)
            fs[0] += bx
            fs[1] += by
            fs[2] += bz
        out[6 + j] = 0.0 if act[j, 3] != 0.0 else reel_rate(theta, j, y, model, act)
    _accelerate(out, np.int64(3), np.int64(0), y, fs[0], fs[1], fs[2], m_sub, terms)
    if winches:
        winch_derivative(theta, y, drum, out, model, act)


@kernel
def _body_drag(air, y, fs, model):
    """The subsatellite's own drag, added to ``fs``."""
    V = relative_velocity(air, y[0], y[1], y[2], y[3], y[4], y[5])
    h = air[0] - model[0]["r_earth"] + y[1]
    bx, by, bz = point_drag(model[0]["cd_sub"], density(h, model), V[0], V[1], V[2])
    fs[0] += bx
    fs[1] += by
    fs[2] += bz


@kernel
def subsatellite_mass(y, model):
    """The subsatellite's mass ratio with the half segments of the beaded tethers' ends."""
    m = 1.0
    for j in range(model.size):
        if model[j]["beads"] > 0 and model[j]["w_seg"] != 0.0:  # (the drive's: held)
            m += 0.5 * model[j]["sigma"] * model[j]["w_seg"]
        elif model[j]["beads"] > 0:
            m += 0.5 * model[j]["sigma"] * y[6 + j] / (model[j]["beads"] + 1.0)
    return m


def bead_masses(y, model) -> np.ndarray:
    """Mass ratios of the subsatellite and every bead (one per position coordinate), in the state
    order of :func:`bead_slices`: shape (3 + 3 B,)."""
    parts = [np.full(3, subsatellite_mass(y, model))]
    for j in range(model.size):
        nj = int(model[j]["beads"])
        seg = model[j]["w_seg"]  # (a winch's tension drive: the beads keep their mass)
        mu = model[j]["sigma"] * y[6 + j] / (nj + 1) if seg == 0.0 else model[j]["sigma"] * seg
        parts.append(np.full(3 * nj, mu))
    return np.concatenate(parts)


@kernel
def segment_events(theta, y, g, model, act):
    """The ``N + B`` slack functions (one per segment), written into ``g``."""
    i = 0
    for j in range(model.size):
        for k in range(model[j]["beads"] + 1):
            if k == 0 and act[j, 3] != 0.0:
                g[i] = 1.0
            else:
                eps, epsdot, ell, dx, dy, dz = segment_strain(theta, y, j, k, model, act)
                g[i] = slack_function(eps, epsdot, model[j]["eta"])
            i += 1


def jacobi_integral(Y, model):
    """Jacobi-type integral per unit ``m Omega^2 L_ref^2`` with the beads: the kinetic energy in
    the rotating frame and the effective potential of the subsatellite and every bead, plus the
    strain energy of every segment (``delta l_j0 eps^2 U(eps) / (2 (n_j + 1))``, Eq. 7 per
    segment). Conserved at constant unstretched lengths with undamped tethers."""
    from .massless import jacobi_integral as massless_integral

    Y = np.atleast_2d(np.asarray(Y, float))
    P, delta = model["P"], model["delta"]
    n_t = P.shape[0]
    if not has_beads(model):
        return massless_integral(Y, P, delta)
    r, v, l0 = Y[:, :3], Y[:, 3:6], Y[:, 6:6 + n_t]
    pos, vel = bead_slices(model)
    m_sub = np.array([subsatellite_mass(yy, model) for yy in Y])
    C = m_sub * (0.5 * np.sum(v * v, axis=1) + 0.5 * (r[:, 0] ** 2 - 3 * r[:, 1] ** 2))
    for j in range(n_t):
        nj = int(model[j]["beads"])
        first = int(model[j]["first"])
        seg = model[j]["w_seg"]  # (a winch's tension drive: the payout in the first segment)
        mu = model[j]["sigma"] * l0[:, j] / (nj + 1) if seg == 0.0 else model[j]["sigma"] * seg
        q = Y[:, pos[first:first + nj]]  # (n, nj, 3)
        qd = Y[:, vel[first:first + nj]]
        C += mu * np.sum(0.5 * np.sum(qd * qd, axis=2) + 0.5 * (q[..., 0] ** 2 - 3 * q[..., 1] ** 2),
                         axis=1)
        nodes = np.concatenate([np.broadcast_to(P[j], (Y.shape[0], 1, 3)), q, r[:, None, :]], axis=1)
        ell = np.linalg.norm(np.diff(nodes, axis=1), axis=2)
        s0 = np.repeat((l0[:, j] / (nj + 1))[:, None], nj + 1, axis=1)
        if seg != 0.0:
            s0[:, :] = seg
            s0[:, 0] = l0[:, j] - nj * seg
        eps = ell / s0 - 1.0
        C += 0.5 * delta[j] * np.sum(s0 * np.where(eps > 0, eps, 0.0) ** 2, axis=1)
    return C
