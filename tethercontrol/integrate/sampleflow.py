"""The filter's flow over one sample: its pieces, and the transition matrix through them.

Over a sensor sample the known inputs change where a reel's rate ramp ends (one piece per ramp
end, :func:`tethercontrol.loop.actuators.reel_ramp`), and the plant is integrated piece by piece with
each piece's actuator table. What the estimator propagates over the same sample (the EKF's mean
with its transition matrix, the UKF's sigma points) goes through the same pieces, with the same
tables, in one call of :func:`flow_pieces`, which the compiled loop
(:mod:`tethercontrol.loop.ekf_kernel`) and the Python loop
(:mod:`tethercontrol.loop.python_loop`) share.

The transition matrix (``var``):

* :data:`VAR_NONE`: none; the state alone is integrated (the UKF's sigma points).
* :data:`VAR_EQUATIONS`: the variational equations integrated with the state, through DOP853's
  stages and every located slack/taut transition.
* :data:`VAR_MAGNUS`: where no tether changes branch in the sample, the
  state alone is integrated and ``Phi`` is a product of fourth-order Magnus steps
  (:func:`tethercontrol.model.variational.magnus_commutator`) over the whole sample, from the Jacobian
  on the state's path, each evaluated with the table of the piece it falls in. The steps split
  the sample so that none spans more than :data:`MAGNUS_PHASE` of the elastic oscillation, and
  they run across the pieces' boundaries: for
  undamped tethers (the only ones the estimator takes) the Jacobian depends on the unstretched
  lengths, whose rates are continuous across a ramp's end, so it is continuous there too and
  only its second derivative jumps. So that the jump costs no order, a step with a cut inside
  integrates ``J`` by two Gauss points on each side of the cut (:func:`magnus_grid`); its
  commutator takes the step's own two. Where a tether does change branch (or the plain
  integration fails), the whole sample is run again from its start with the variational
  equations.

The state alone (the Magnus path's first pass, the UKF's sigma points) takes a piece of at most
:data:`~tethercontrol.integrate.shortpiece.SHORT_PIECE` of the sample, where a ramp ends, in one
Bogacki-Shampine step (:func:`tethercontrol.integrate.shortpiece.short_piece`, as the plant
does) when that step meets the tolerances and no tether changes branch in it, not in a
twelve-stage DOP853 step.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..model.variational import N_VAR, flow_jacobian, magnus_commutator
from .integrator import (
    STATUS_OK,
    Integration,
    Settings,
    event_lists,
    integrate_massless_into,
    integrate_variational_into,
    no_watch,
    outputs_to,
    workspace,
)
from .matexp import expm
from .shortpiece import short_piece, to_try
from .smallmat import matmul, norm1

__all__ = ["MagnusGrid", "flow_pieces", "magnus_grid", "merge_points"]

#: what :func:`flow_pieces` carries besides the state: nothing, the variational equations, or
#: Magnus steps (with the variational equations where a tether changes branch). numpy integers:
#: a plain int constant reaches a compiled callee as a literal type, and numba would compile
#: ``flow_pieces`` once per constant a loop passes besides the int64 version Python's callers use
VAR_NONE, VAR_EQUATIONS, VAR_MAGNUS = np.int64(0), np.int64(1), np.int64(2)

#: The Magnus steps over a sample (:func:`magnus_grid`): the steps' ends ``t_sub``, the points
#: ``t_pts`` where ``J`` is needed (increasing), the rows of ``t_pts`` at each step's two Gauss
#: points ``comm`` (steps x 2), and each step's quadrature of ``J``,
#: ``w[start[s]:start[s + 1]]`` times ``J`` at ``t_pts[row[...]]``.
MagnusGrid = namedtuple("MagnusGrid", ["t_sub", "t_pts", "comm", "w", "row", "start"])

_GAUSS = math.sqrt(3.0) / 6.0

#: the elastic phase (``h sqrt(|J|_1)``, the stretch's frequency times the step) a Magnus step
#: may span (the validation pages compare the steps with the variational equations)
MAGNUS_PHASE = 0.36


@kernel
def magnus_grid(t0, t1, J, cuts):
    """The Magnus steps over ``[t0, t1]`` (each spanning at most :data:`MAGNUS_PHASE` of the
    elastic oscillation, ``sqrt(|J|_1)`` its frequency from the stretch's stiffness, which
    dominates ``J``) and where ``J`` is needed for them.

    Returns a :data:`MagnusGrid`. Each step's quadrature of ``J`` is at the step's own Gauss
    points, or, where cuts fall inside it, at two Gauss points on each part between them
    (``J`` is continuous across a cut but its second derivative jumps there, which the step's
    own points would integrate only to second order)."""
    phase = (t1 - t0) * math.sqrt(norm1(J))
    # (a state the model cannot take, with an infinite Jacobian, fails in the integration itself)
    n_sub = max(1, int(math.ceil(phase / MAGNUS_PHASE))) if math.isfinite(phase) else 1
    t_sub = np.empty(n_sub + 1)
    for q in range(n_sub):
        t_sub[q] = t0 + (t1 - t0) * q / n_sub
    t_sub[n_sub] = t1
    n_max = 2 * n_sub + 2 * (n_sub + cuts.size)
    t_raw, w, row = np.empty(n_max), np.empty(n_max), np.empty(n_max, dtype=np.int64)
    comm = np.empty((n_sub, 2), dtype=np.int64)
    start = np.zeros(n_sub + 1, dtype=np.int64)
    n_pts = n_q = 0
    for q in range(n_sub):
        a, b = t_sub[q], t_sub[q + 1]
        for k in range(2):
            t_raw[n_pts] = a + (0.5 + (2 * k - 1) * _GAUSS) * (b - a)
            comm[q, k] = n_pts
            n_pts += 1
        inside = 0
        for c in range(1, cuts.size - 1):
            if a < cuts[c] < b:
                inside += 1
        if inside == 0:
            for k in range(2):
                w[n_q], row[n_q] = 0.5 * (b - a), comm[q, k]
                n_q += 1
        else:
            lo = a
            for c in range(1, cuts.size):
                hi = b if c == cuts.size - 1 else cuts[c]
                if hi <= lo or hi > b:
                    continue
                for k in range(2):
                    t_raw[n_pts] = lo + (0.5 + (2 * k - 1) * _GAUSS) * (hi - lo)
                    w[n_q], row[n_q] = 0.5 * (hi - lo), n_pts
                    n_pts += 1
                    n_q += 1
                lo = hi
        start[q + 1] = n_q
    in_order = True  # (as they are unless a cut falls inside a step)
    for i in range(1, n_pts):
        if t_raw[i] < t_raw[i - 1]:
            in_order = False
            break
    if in_order:
        return MagnusGrid(t_sub, t_raw[:n_pts], comm, w[:n_q], row[:n_q], start)
    order = np.argsort(t_raw[:n_pts], kind="mergesort")
    rank = np.empty(n_pts, dtype=np.int64)
    rank[order] = np.arange(n_pts)
    return MagnusGrid(t_sub, t_raw[:n_pts][order], rank[comm], w[:n_q], rank[row[:n_q]], start)


@kernel
def merge_points(t_eval, t_extra):
    """The increasing points ``t_eval`` with the increasing ``t_extra`` among them, and the rows
    the extra ones take (a tie puts the output point first)."""
    t_all = np.empty(t_eval.size + t_extra.size)
    where = np.empty(t_extra.size, dtype=np.int64)
    i = k = 0
    for g in range(t_extra.size):
        while i < t_eval.size and t_eval[i] <= t_extra[g]:
            t_all[k] = t_eval[i]
            i += 1
            k += 1
        t_all[k] = t_extra[g]
        where[g] = k
        k += 1
    t_all[k:] = t_eval[i:]
    return t_all, where


@kernel
def _through(y0, cuts, acts, t_eval, h_abs, side, settings, model, var, y_eval):
    """Integrate ``y0`` through the pieces ``[cuts[q], cuts[q + 1]]`` with tables ``acts[q]``;
    ``y_eval`` takes the outputs (each in the piece whose end is at or after it). Returns the
    last piece's :data:`~tethercontrol.integrate.integrator.Integration` with the calls' events,
    output count, evaluations and steps summed (and those of the failed one, where one fails).

    The state alone (``var`` False) takes a piece of at most
    :data:`~tethercontrol.integrate.shortpiece.SHORT_PIECE` of the whole
    in one Bogacki-Shampine step, where that step meets the tolerances and no tether changes
    branch in it (its outputs from the step's cubic dense output); else, and always with
    ``var``, DOP853 takes it."""
    y = y0.copy()  # (integrated in place)
    i = nfev = nsteps = 0
    status, t = STATUS_OK, cuts[0]
    events = event_lists()
    work = workspace(y.size, side.size)
    peak = no_watch()
    for q in range(cuts.size - 1):
        j = outputs_to(t_eval, i, cuts[q + 1])
        a, b = cuts[q], cuts[q + 1]
        if not var and to_try(a, b, cuts[-1] - cuts[0], model, nsteps, settings.max_steps):
            nfev += 4
            if short_piece(work, y, a, b, side, t_eval[i:j], y_eval[i:j], settings, model,
                           acts[q], peak):
                i = j
                nsteps += 1
                t = b
                continue
        left = Settings(settings.rtol, settings.atol, max(settings.max_steps - nsteps, 1))
        outputs = (t_eval[i:j], y_eval[i:j])
        if var:
            status, t, h_abs, n_eval, nf, ns = integrate_variational_into(
                work, y, a, b, b, h_abs, side, outputs, events, left, model, acts[q], peak)
        else:
            status, t, h_abs, n_eval, nf, ns = integrate_massless_into(
                work, y, a, b, b, h_abs, side, outputs, events, left, model, acts[q], peak)
        nfev += nf
        nsteps += ns
        i += n_eval
        if status != STATUS_OK:
            break
    ev_t, ev_j, ev_d = events
    return Integration(status, t, y, h_abs, y_eval, i, np.array(ev_t), np.array(ev_j),
                       np.array(ev_d), nfev, nsteps)


@kernel
def flow_pieces(y0, cuts, acts, t_eval, h_abs, side, settings, model, var):
    """Integrate the massless model from ``cuts[0]`` to ``cuts[-1]`` through the pieces
    ``[cuts[q], cuts[q + 1]]``, each with its actuator table ``acts[q]``.

    ``y0`` is the model's state, followed with :data:`VAR_EQUATIONS` and :data:`VAR_MAGNUS` by a
    transition matrix (36 entries) that the returned ``y`` carries on (see the module
    docstring); :data:`VAR_NONE` integrates the state alone. ``t_eval`` (increasing, within the
    sample) takes the state at its points, the model's state only; ``h_abs``, ``side`` and
    ``settings`` (its step budget over all pieces) are
    :func:`tethercontrol.integrate.integrator.integrate`'s. Returns an
    :data:`~tethercontrol.integrate.integrator.Integration`: where the flow stopped, the events
    of the pieces, evaluations and steps summed (with :data:`VAR_MAGNUS`'s plain attempt where
    it was run again)."""
    if var != VAR_MAGNUS:
        m = y0.size - (N_VAR if var == VAR_EQUATIONS else 0)
        out = _through(y0, cuts, acts, t_eval, h_abs, side, settings, model, var == VAR_EQUATIONS,
                       np.empty((t_eval.size, y0.size)))
        return Integration(out.status, out.t, out.y, out.h_abs,
                           np.ascontiguousarray(out.y_eval[:, :m]), out.n_eval, out.ev_theta,
                           out.ev_tether, out.ev_direction, out.nfev, out.nsteps)
    m = y0.size - N_VAR
    side0 = side.copy()
    J = np.empty((6, 6))
    flow_jacobian(cuts[0], y0[:m], J, model, acts[0])
    grid = magnus_grid(cuts[0], cuts[-1], J, cuts)
    t_all, where = merge_points(t_eval, grid.t_pts)
    first = _through(y0[:m].copy(), cuts, acts, t_all, h_abs, side, settings, model,
                     np.bool_(False), np.empty((t_all.size, m)))
    if first.status == STATUS_OK and first.ev_theta.size == 0:
        y_eval = np.empty((t_eval.size, m))
        k = g = 0
        for q in range(first.n_eval):
            if g < where.size and q == where[g]:
                g += 1
            else:
                y_eval[k] = first.y_eval[q]
                k += 1
        Phi = _magnus_product(y0[m:], cuts, acts, grid, first.y_eval[where], model)
        return Integration(first.status, first.t, np.concatenate((first.y, Phi.ravel())),
                           first.h_abs, y_eval, first.n_eval - where.size, first.ev_theta,
                           first.ev_tether, first.ev_direction, first.nfev, first.nsteps)
    # a transition (or a failure) in the sample: the variational equations through it, from the
    # same start, with what is left of the step budget
    side[:] = side0
    left = Settings(settings.rtol, settings.atol, max(settings.max_steps - first.nsteps, 1))
    again = _through(y0, cuts, acts, t_eval, h_abs, side, left, model, np.bool_(True),
                     np.empty((t_eval.size, y0.size)))
    return Integration(again.status, again.t, again.y, again.h_abs,
                       np.ascontiguousarray(again.y_eval[:, :m]), again.n_eval, again.ev_theta,
                       again.ev_tether, again.ev_direction, first.nfev + again.nfev,
                       first.nsteps + again.nsteps)


@kernel
def _magnus_product(phi0, cuts, acts, grid, y_pts, model):
    """``Phi`` (from ``phi0``, 36 entries) through the Magnus steps of ``grid``
    (:func:`magnus_grid`) from the states ``y_pts`` at its points, each Jacobian with its
    piece's table: ``exp(int J + sqrt(3) h^2 [J2, J1] / 12)`` a step."""
    t_sub, t_pts, comm, w, row, start = grid
    Js = np.empty((t_pts.size, 6, 6))
    q = np.int64(0)
    for i in range(t_pts.size):
        q = _piece_of(t_pts[i], cuts, q)
        flow_jacobian(t_pts[i], y_pts[i], Js[i], model, acts[q])
    Phi = np.ascontiguousarray(phi0).reshape(6, 6).copy()
    Om, out = np.empty((6, 6)), np.empty((6, 6))
    for s in range(t_sub.size - 1):
        h = t_sub[s + 1] - t_sub[s]
        magnus_commutator(Js[comm[s, 0]], Js[comm[s, 1]], h, Om)
        for e in range(start[s], start[s + 1]):  # (the integral of J, replacing the midpoint's)
            Om += w[e] * Js[row[e]]
        matmul(expm(Om), Phi, out)
        Phi[:] = out
    return Phi


@kernel
def _piece_of(t, cuts, q):
    """The piece (from ``q`` on) that holds ``t``: the first whose end is at or after it."""
    while q < cuts.size - 2 and t > cuts[q + 1]:
        q += 1
    return q
