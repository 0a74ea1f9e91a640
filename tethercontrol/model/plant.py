"""The plant of either tether model: what the integrator and the loops ask of a state.

A :class:`~tethercontrol.model.records.Model` with no beads is the massless model of
:mod:`tethercontrol.model.massless`; with beads it is the bead model of
:mod:`tethercontrol.model.beads`. These functions answer for either: the right-hand side, the
slack functions, the tension at the attachment (where the reel and the load cell are), the
largest strain. A massless model's answer is exactly the massless module's.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from .beads import bead_derivative, has_beads, segment_events, segment_strain, segment_tension
from .massless import slack_functions, state_derivative
from .tension import slack_function, tether_strain, tether_tension

__all__ = ["attachment_tension", "end_tensions", "event_function", "event_functions",
           "max_strain", "plant_derivative", "segment_tensions", "tensions_and_strains"]


@kernel
def plant_derivative(theta, y, out, model, act):
    """The plant's right-hand side: beaded where the model has beads, else the massless one."""
    if has_beads(model):
        bead_derivative(theta, y, out, model, act)
    else:
        state_derivative(theta, y, out, model, act)


@kernel
def event_functions(theta, y, g, model, act):
    """The slack functions of the plant, written into ``g``: one per tether (massless), one per
    segment (beaded)."""
    if has_beads(model):
        segment_events(theta, y, g, model, act)
    else:
        slack_functions(theta, y, g, model, act)


@kernel
def event_function(theta, y, i, model, act):
    """Slack function ``i`` alone (of :func:`event_functions`): the integrator bisects one."""
    for j in range(model.size):
        nseg = model[j]["beads"] + 1
        if i >= nseg:
            i -= nseg
            continue
        if act[j, 3] != 0.0 and i == 0:
            return 1.0
        if nseg == 1:
            eps, epsdot = tether_strain(theta, y, j, model, act)[:2]
        else:
            eps, epsdot = segment_strain(theta, y, j, i, model, act)[:2]
        return slack_function(eps, epsdot, model[j]["eta"])
    return 1.0


@kernel
def attachment_tension(theta, y, j, model, act):
    """Tension of tether ``j`` at the orbiter (where the reel and the load cell are), its strain
    there, and the first segment's length and vector (pointing away from the orbiter)."""
    if model[j]["beads"] > 0:
        return segment_tension(theta, y, j, np.int64(0), model, act)
    return tether_tension(theta, y, j, model, act)


@kernel
def max_strain(theta, y, j, model, act):
    """The largest segment strain of tether ``j`` (servo-held segment 0 left out)."""
    if model[j]["beads"] == 0:
        return tether_strain(theta, y, j, model, act)[0]
    e = -np.inf
    for k in range(model[j]["beads"] + 1):
        if k == 0 and act[j, 3] != 0.0:
            continue
        e = max(e, segment_strain(theta, y, j, k, model, act)[0])
    return e


@kernel
def tensions_and_strains(theta, Y, model, act):
    """Nondimensional tensions and strains at the orbiter (``N`` columns each) along a
    trajectory ``Y`` at ``theta`` (n,), of either model."""
    n = Y.shape[0]
    n_t = model.size
    lam = np.empty((n, n_t))
    strain = np.empty((n, n_t))
    for i in range(n):
        for j in range(n_t):
            la, eps, ell, dx, dy, dz = attachment_tension(theta[i], Y[i], j, model, act)
            lam[i, j] = la
            strain[i, j] = eps
    return lam, strain


@kernel
def end_tensions(theta, Y, model, act):
    """Tensions at the subsatellite's end (``N`` columns) along a trajectory ``Y``: the last
    segment's; the attachment's for a massless tether, whose tension is uniform."""
    n = Y.shape[0]
    n_t = model.size
    lam = np.empty((n, n_t))
    for i in range(n):
        for j in range(n_t):
            nj = model[j]["beads"]
            if nj > 0:
                lam[i, j] = segment_tension(theta[i], Y[i], j, nj, model, act)[0]
            else:
                lam[i, j] = attachment_tension(theta[i], Y[i], j, model, act)[0]
    return lam


def segment_tensions(theta, y, model, act, j):
    """Tensions of every segment of tether ``j`` at one state (from the orbiter's end)."""
    nj = int(model[j]["beads"])
    if nj == 0:
        return np.array([tether_tension(theta, y, j, model, act)[0]])
    return np.array([segment_tension(theta, y, j, k, model, act)[0] for k in range(nj + 1)])
