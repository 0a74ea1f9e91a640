"""The compiled integrator: DOP853 with slack/taut event location, output and strain watch.

This is scipy's ``solve_ivp(method="DOP853")`` algorithm, step for step
(:mod:`tethercontrol.integrate.stepper`), with its dense output
(:mod:`tethercontrol.integrate.dense`), rewritten so that the whole loop runs compiled around
the model's right-hand side; the tests compare it with ``solve_ivp`` on the same problem.

Events: after every accepted step, the slack functions of all tethers (or, with beads, of all
segments) are compared with their values at the start of the step. On a sign change the
earliest root is bisected on the dense output, the state there becomes the new initial state
and the integration restarts from it. The kink of the unilateral tension law is thus never
inside a step, and every transition is recorded (``theta``, slack function, direction). Sign
changes are looked for at step ends only: a tether that went slack and taut again within one
step would be missed. The step size follows the elastic oscillation (tens of steps per period),
so a slack interval shorter than a step would need a bounce much faster than the tether's own
vibration.

The entry points: :func:`integrate` for the plant (the massless or the beaded model, by the
:class:`~tethercontrol.model.records.Model`), :func:`integrate_massless` and
:func:`integrate_beads` where the caller knows which (each compiles one model only). Each
allocates its scratch, state and outputs; :func:`integrate_into` is :func:`integrate` for a loop
that calls it at every sample, in a :data:`Workspace` and into the caller's arrays (the compiled
loops call it on every piece of a sample that
:func:`tethercontrol.integrate.shortpiece.short_piece` does not take, so that a sample allocates
nothing), and :func:`integrate_variational_into` the same for the massless model with its
variational equations (the filter's transition matrix).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..model import beads, massless, variational
from ..model.beads import has_beads, segment_events
from ..model.massless import slack_functions
from ..model.plant import event_function, max_strain
from ..model.records import CUT_MODE
from .dense import EXTRA_STAGES, dop853_coefficients, dop853_eval
from .dop853 import N_STAGES_EXTENDED
from .stepper import N_STAGES, dop853_step, error_norm, initial_step, step_size

__all__ = ["Integration", "Settings", "Workspace", "breach", "cut_pending", "cut_row",
           "event_lists", "integrate", "integrate_beads", "integrate_into", "integrate_massless",
           "integrate_massless_into", "integrate_variational_into", "no_watch", "outputs_to",
           "pending_break", "stops", "watch_strain", "workspace"]

#: status codes of an :data:`Integration`
STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_NOT_FINITE = 3
STATUS_BROKEN = 4
#: a tether cut where it breaks broke: the call stopped there (see :func:`integrate`)
STATUS_CUT = 5

STATUS_MESSAGES = {
    STATUS_OK: "the integration reached the end of the interval",
    STATUS_MAX_STEPS: "the maximum number of steps was reached",
    STATUS_STEP_TOO_SMALL: "the required step size fell below round-off (the state may have become "
    "singular, e.g. the subsatellite reached an attachment point)",
    STATUS_NOT_FINITE: "the right-hand side was not finite at the initial state",
    STATUS_BROKEN: "a tether reached its breaking strain",
    STATUS_CUT: "a tether that is cut where it breaks broke",
}

#: The integrator's settings: tolerances as in ``solve_ivp`` (``atol`` on the nondimensional
#: state) and the budget of accepted steps.
Settings = namedtuple("Settings", ["rtol", "atol", "max_steps"])

#: row 3 of the strain watch, per tether: a break stops the run; the tether is cut where it
#: breaks (and the run goes on); it has been, and the caller has not yet taken the cut up; it
#: has (:func:`integrate`)
ON_BREAK_STOP, ON_BREAK_CUT, ON_BREAK_PENDING, ON_BREAK_DONE = 0.0, 1.0, 2.0, 3.0
#: a step is searched for a break where the strain at either end is within this fraction of the
#: breaking strain (within a step, a few hundredths of the elastic period, the strain moves far
#: less), on this many points before the crossing found is bisected
BREAK_MARGIN = 0.9
BREAK_SCAN = 8

#: What :func:`integrate` returns. ``t``/``y`` are where the integration stopped, ``h_abs`` the
#: next step size to try, ``y_eval[:n_eval]`` the filled outputs; events are listed by orbit
#: angle, slack function (a tether, or with beads a segment) and direction (+1 slack -> taut,
#: -1 taut -> slack).
Integration = namedtuple("Integration", ["status", "t", "y", "h_abs", "y_eval", "n_eval",
                                         "ev_theta", "ev_tether", "ev_direction", "nfev",
                                         "nsteps"])


#: The scratch arrays of one integration (:func:`workspace`): the stages ``K`` and the dense
#: output's coefficients ``F``, the derivative at the current step's start ``f``, the step's end
#: and a trial state, and the slack functions at the step's ends. A loop allocates them once and
#: hands them to :func:`integrate_into` at every sample.
Workspace = namedtuple("Workspace", ["K", "F", "f", "ynew", "ytmp", "g_old", "g_new"])


@kernel
def no_watch():
    """A strain watch (``peak`` of :func:`integrate`) that watches no tether."""
    return np.empty((4, 0))


@kernel
def integrate(y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act, peak):
    """Integrate the plant from ``t0`` towards ``t1`` with event location.

    Parameters
    ----------
    y0 : ndarray
        Initial state (:mod:`tethercontrol.model.massless`, :mod:`tethercontrol.model.beads`).
    t0, t1 : float
        Interval of orbit angle, ``t1 > t0``; steps are clipped to end exactly at ``t1``.
    t_pause : float
        Return after the first accepted step that reaches ``t_pause`` (not clipped there), so that
        calling again from the returned ``t, y, h_abs, side`` continues exactly as one call would.
    h_abs : float
        First step to try; ``<= 0`` selects it automatically.
    side : ndarray, shape (N + B,)
        In/out: +1 where a tether (or a bead model's segment) is taut, -1 where slack; 0
        entries are set from the state.
    t_eval : ndarray
        Increasing output points from ``t0`` on; those up to where the call stops are filled.
    settings : Settings
        Tolerances and the budget of accepted steps.
    model : Model
        The model's parameters (:mod:`tethercontrol.model.records`).
    act : ndarray
        The actuator table.
    peak : ndarray, shape (4, N) or (4, 0)
        In/out: the strain watch. Row 2 holds each tether's breaking strain and row 3 what a
        break does (:data:`ON_BREAK_STOP` or :data:`ON_BREAK_CUT`). At the end of every
        accepted step (and at every event) row 0 takes the largest strain so far. Where a
        tether that stops the run reaches row 2, its orbit angle goes into row 1 and the call
        returns with ``STATUS_BROKEN`` at that step's end. A tether that is cut where it breaks
        is watched within each step: where its strain at either end is within
        :data:`BREAK_MARGIN` of the limit, the step's dense output is looked at on
        :data:`BREAK_SCAN` points and the first crossing bisected, like a slack/taut
        transition, and the call returns there with ``STATUS_CUT`` (outputs filled up to it),
        row 1 holding the angle and row 3 :data:`ON_BREAK_PENDING`. The caller cuts the tether
        (:func:`cut_row`) and goes on from there; it marks the row
        :data:`ON_BREAK_DONE` once its law is bound again to the tethers that remain. Massless
        tethers held by a tension servo are skipped (their strain follows the servo); on a
        beaded one the servo's first segment is. :func:`no_watch` watches none.

    Returns
    -------
    Integration
    """
    if has_beads(model):
        return integrate_beads(y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act,
                               peak)
    return integrate_massless(y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act,
                              peak)


@kernel
def integrate_beads(y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act, peak):
    """:func:`integrate` of a model with beads."""
    return _allocating(beads.bead_derivative, True, y0, t0, t1, t_pause, h_abs, side, t_eval,
                       settings, model, act, peak)


@kernel
def integrate_massless(y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act, peak):
    """:func:`integrate` of a model without beads (the estimator's)."""
    return _allocating(massless.state_derivative, False, y0, t0, t1, t_pause, h_abs, side,
                       t_eval, settings, model, act, peak)


@kernel
def integrate_variational_into(work, y, t0, t1, t_pause, h_abs, side, outputs, events, settings,
                               model, act, peak):
    """:func:`integrate_into` of the massless model with its variational equations: ``y`` holds
    the model's state and a transition matrix (36 entries, row-major,
    :mod:`tethercontrol.model.variational`) that it carries on, integrated with the state through
    DOP853's stages and every located transition (``work`` sized for both). The filters and the
    Floquet analysis reach it through :func:`tethercontrol.integrate.sampleflow.flow_pieces`."""
    return _drive(variational.state_derivative_var, False, work, y, t0, t1, t_pause, h_abs, side,
                  outputs, events, settings, model, act, peak)


@kernel
def _slack(beaded, t, y, g, model, act):
    """The slack functions into ``g`` (the caller knows which model it integrates)."""
    if beaded:
        segment_events(t, y, g, model, act)
    else:
        slack_functions(t, y, g, model, act)


@kernel
def _copy(src, dst):
    for i in range(src.size):
        dst[i] = src[i]


@kernel
def workspace(n, n_events):
    """The scratch arrays of :func:`integrate_into` for a state of ``n`` and ``n_events`` slack
    functions."""
    return Workspace(np.empty((N_STAGES_EXTENDED, n)), np.empty((7, n)), np.empty(n),
                     np.empty(n), np.empty(n), np.empty(n_events), np.empty(n_events))


@kernel
def event_lists():
    """Empty lists of located events (orbit angle, slack function, direction), typed for numba."""
    ev_t, ev_j, ev_d = [0.0], [0], [0]
    ev_t.pop()
    ev_j.pop()
    ev_d.pop()
    return ev_t, ev_j, ev_d


@kernel
def integrate_into(work, y, t0, t1, t_pause, h_abs, side, outputs, events, settings, model,
                   act, peak):
    """:func:`integrate` for a loop that calls it at every sample: nothing allocated.

    ``work``: the scratch arrays (:func:`workspace`). ``y`` (in/out): the state at ``t0``, on
    return where the call stopped. ``outputs = (t_eval, y_eval)``: the output points and the
    states there, filled up to where the call stopped. ``events``: three lists
    (:func:`event_lists`) the located events are appended to. Returns ``(status, t, h_abs,
    n_eval, nfev, nsteps)`` as in :data:`Integration`.
    """
    if has_beads(model):
        return _drive(beads.bead_derivative, True, work, y, t0, t1, t_pause, h_abs, side,
                      outputs, events, settings, model, act, peak)
    return integrate_massless_into(work, y, t0, t1, t_pause, h_abs, side, outputs, events,
                                   settings, model, act, peak)


@kernel
def integrate_massless_into(work, y, t0, t1, t_pause, h_abs, side, outputs, events, settings,
                            model, act, peak):
    """:func:`integrate_into` of a model without beads (the estimator's: compiles one model
    only)."""
    return _drive(massless.state_derivative, False, work, y, t0, t1, t_pause, h_abs, side,
                  outputs, events, settings, model, act, peak)


@kernel
def _allocating(rhs, beaded, y0, t0, t1, t_pause, h_abs, side, t_eval, settings, model, act,
                peak):
    """:func:`_drive` with its scratch, state, outputs and events allocated, returning an
    :data:`Integration`."""
    y = y0.copy()
    y_eval = np.empty((t_eval.size, y.size))
    ev_theta, ev_tether, ev_direction = event_lists()
    status, t, h_abs, n_eval, nfev, nsteps = _drive(
        rhs, beaded, workspace(y.size, side.size), y, t0, t1, t_pause, h_abs, side,
        (t_eval, y_eval), (ev_theta, ev_tether, ev_direction), settings, model, act, peak)
    return Integration(status, t, y, h_abs, y_eval, n_eval, np.array(ev_theta, dtype=np.float64),
                       np.array(ev_tether, dtype=np.int64),
                       np.array(ev_direction, dtype=np.int64), nfev, nsteps)


@kernel
def _drive(rhs, beaded, work, y, t0, t1, t_pause, h_abs, side, outputs, events, settings, model,
           act, peak):
    """The integration loop of :func:`integrate_into` for the model whose right-hand side is
    ``rhs``."""
    if peak.shape[0] != 4:
        raise ValueError("the strain watch must have 4 rows (integrator.no_watch, "
                         "results.breaking.strain_watch)")
    K, F, f, ynew, ytmp, g_old, g_new = work
    t_eval, y_eval = outputs
    ev_theta, ev_tether, ev_direction = events

    t = t0
    rhs(t, y, f, model, act)
    nfev = 1
    if not _finite(f):
        return np.int64(STATUS_NOT_FINITE), t, h_abs, np.int64(0), np.int64(nfev), np.int64(0)
    if h_abs <= 0.0:
        h_abs = initial_step(rhs, t0, y, f, t1, settings.rtol, settings.atol, model, act)
        nfev += 1
    # the side of each transition: the caller's record wins over the sign of a round-off value
    # at a restart point
    _slack(beaded, t, y, g_old, model, act)
    for j in range(side.size):
        if side[j] != 0.0:
            g_old[j] = side[j]
    i_eval = 0
    while i_eval < t_eval.size and t_eval[i_eval] <= t0:
        _copy(y, y_eval[i_eval])
        i_eval += 1

    status = STATUS_OK
    nsteps = 0
    while t < t1 and t < t_pause:
        if nsteps >= settings.max_steps:
            status = STATUS_MAX_STEPS
            break
        status, t_new, h, h_abs, nf = _advance(rhs, t, y, f, h_abs, t1, K, ynew, ytmp,
                                               settings, model, act)
        nfev += nf
        if status != STATUS_OK:
            break
        nsteps += 1
        _slack(beaded, t_new, ynew, g_new, model, act)
        near_break = breach(t, y, t_new, ynew, peak, model, act)
        if near_break or _needs_dense(g_old, g_new, t_eval, i_eval, t_new):
            dop853_coefficients(rhs, t, y, f, ynew, K[N_STAGES], h, K, F, ytmp, model, act)
            nfev += EXTRA_STAGES
        j_event, t_event = _locate(t, y, h, t_new, F, ytmp, g_old, g_new, model, act)
        j_break = -1
        if near_break:  # a tether that is cut where it breaks: the crossing, if it comes first
            j_break, t_break = _locate_break(t, y, h, t_event, F, ytmp, peak, model, act)
        if j_break >= 0:  # (the caller cuts it and goes on from here)
            i_eval = _fill(t_eval, i_eval, t_break, t_new, t, y, ynew, h, F, y_eval)
            dop853_eval(t_break, t, h, y, F, ytmp)
            t = t_break
            _copy(ytmp, y)
            _slack(beaded, t, y, g_old, model, act)
            eps = max_strain(t, y, j_break, model, act)
            peak[0, j_break] = max(peak[0, j_break], eps)
            peak[1, j_break] = t
            peak[3, j_break] = ON_BREAK_PENDING
            status = STATUS_CUT
            break
        i_eval = _fill(t_eval, i_eval, t_new if j_event < 0 else t_event, t_new, t, y, ynew, h,
                       F, y_eval)
        if j_event >= 0:
            ev_theta.append(t_event)
            ev_tether.append(j_event)
            ev_direction.append(1 if g_new[j_event] > 0.0 else -1)
            dop853_eval(t_event, t, h, y, F, ytmp)
            t = t_event
            _copy(ytmp, y)
            rhs(t, y, f, model, act)
            nfev += 1
            _slack(beaded, t, y, g_old, model, act)
            # the bisection kept the new side; make it exact against round-off in the restart
            g_old[j_event] = 1.0 if g_new[j_event] > 0.0 else -1.0
        else:
            t = t_new
            _copy(ynew, y)
            _copy(K[N_STAGES], f)
            _copy(g_new, g_old)
        if watch_strain(t, y, peak, model, act):
            status = STATUS_BROKEN
            break

    for j in range(side.size):
        side[j] = 1.0 if g_old[j] > 0.0 else -1.0
    return status, t, h_abs, i_eval, nfev, nsteps


@kernel
def outputs_to(t_eval, i0, b):
    """The end of the output points ``t_eval`` (increasing) from ``i0`` on that lie at or before
    ``b``: the ones a piece ending at ``b`` fills."""
    i1 = i0
    while i1 < t_eval.size and t_eval[i1] <= b:
        i1 += 1
    return i1


@kernel
def _finite(v):
    for i in range(v.size):
        if not math.isfinite(v[i]):
            return False
    return True


@kernel
def _advance(rhs, t, y, f, h_abs, t1, K, ynew, ytmp, settings, model, act):
    """One accepted step from ``(t, y)``, rejected and retried with a smaller step until its
    error norm is below 1. Returns ``(status, t_new, h, next step to try, evaluations)``."""
    min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
    if h_abs < min_step:
        h_abs = min_step
    rejected = False
    nfev = 0
    while True:
        if h_abs < min_step:
            return STATUS_STEP_TOO_SMALL, t, 0.0, h_abs, nfev
        h_try = h_abs
        t_new = t + h_abs
        if t_new > t1:
            t_new = t1
        h = t_new - t
        dop853_step(rhs, t, y, f, h, K, ynew, ytmp, model, act)
        nfev += N_STAGES
        err = error_norm(K, h, y, ynew, settings.rtol, settings.atol)
        h_abs, accepted = step_size(h, h_try, err, rejected)
        if accepted:
            return STATUS_OK, t_new, h, h_abs, nfev
        rejected = True


@kernel
def _needs_dense(g_old, g_new, t_eval, i_eval, t_new):
    """Whether the step ending at ``t_new`` needs its dense output: a slack function changed
    sign in it (its root is bisected on the interpolant), or an output point falls inside it."""
    for j in range(g_old.size):
        if (g_old[j] > 0.0) != (g_new[j] > 0.0):
            return True
    return i_eval < t_eval.size and t_eval[i_eval] < t_new


@kernel
def _locate(t, y, h, t_new, F, ytmp, g_old, g_new, model, act):
    """The earliest slack/taut transition in the step ``[t, t_new]`` (dense output ``F``): where
    a slack function changed sign, bisected on the interpolant to round-off, keeping the end on
    the new side. Returns ``(slack function or -1, its angle)``."""
    j_event = -1
    t_event = t_new
    for j in range(g_old.size):
        if (g_old[j] > 0.0) == (g_new[j] > 0.0):
            continue
        a = t
        b = t_new
        new_side = g_new[j] > 0.0
        for _ in range(200):
            m = 0.5 * (a + b)
            if m <= a or m >= b:
                break
            dop853_eval(m, t, h, y, F, ytmp)
            if (event_function(m, ytmp, j, model, act) > 0.0) == new_side:
                b = m
            else:
                a = m
        if b < t_event:
            t_event = b
            j_event = j
    return j_event, t_event


@kernel
def _fill(t_eval, i_eval, t_stop, t_new, t, y, ynew, h, F, y_eval):
    """The outputs ``t_eval[i_eval:]`` up to ``t_stop`` of the step ``[t, t_new]`` (dense output
    ``F``). Returns the next output's index."""
    while i_eval < t_eval.size and t_eval[i_eval] <= t_stop:
        te = t_eval[i_eval]
        if te == t_new:
            _copy(ynew, y_eval[i_eval])
        else:
            dop853_eval(te, t, h, y, F, y_eval[i_eval])
        i_eval += 1
    return i_eval


@kernel
def watch_strain(t, y, peak, model, act):
    """Update the strain watch ``peak`` (see :func:`integrate`) at ``(t, y)``; True if a tether
    that stops the run reached its breaking strain (its first such angle is kept in row 1). A
    beaded tether's is its largest segment strain (a servo-held one's, the servo's segment left
    out)."""
    broken = False
    for j in range(peak.shape[1]):
        eps = _watched_strain(t, y, j, model, act)
        if eps > peak[0, j]:
            peak[0, j] = eps
        if eps >= peak[2, j] and peak[3, j] == ON_BREAK_STOP:
            if math.isnan(peak[1, j]):  # the first crossing
                peak[1, j] = t
            broken = True
    return broken


@kernel
def stops(t, y, peak, model, act):
    """True if :func:`watch_strain` at ``(t, y)`` would stop the run (``peak`` unchanged)."""
    for j in range(peak.shape[1]):
        if peak[3, j] == ON_BREAK_STOP and _watched_strain(t, y, j, model, act) >= peak[2, j]:
            return True
    return False


@kernel
def _watched_strain(t, y, j, model, act):
    """Tether ``j``'s strain as the watch sees it: ``-inf`` for a massless tether on a tension
    servo, whose strain follows the servo."""
    if act[j, 3] != 0.0 and model[j]["beads"] == 0:
        return -math.inf
    return max_strain(t, y, j, model, act)


@kernel
def _watched_for_cut(j, peak, model, act):
    """True if tether ``j`` is cut where it breaks and its strain is watched: not yet broken,
    and not a massless tether on a tension servo (whose strain follows the servo) or one cut."""
    return peak[3, j] == ON_BREAK_CUT and not (act[j, 3] != 0.0 and model[j]["beads"] == 0)


@kernel
def breach(t, y, t_new, ynew, peak, model, act):
    """True if a tether that is cut where it breaks may cross its breaking strain in the step
    ``[t, t_new]``: at either end its strain is within :data:`BREAK_MARGIN` of it (the step is
    then searched for the crossing)."""
    for j in range(peak.shape[1]):
        if _watched_for_cut(j, peak, model, act):
            near = BREAK_MARGIN * peak[2, j]
            if (max_strain(t_new, ynew, j, model, act) >= near
                    or max_strain(t, y, j, model, act) >= near):
                return True
    return False


@kernel
def _locate_break(t, y, h, t_end, F, ytmp, peak, model, act):
    """The earliest crossing of a breaking strain by a tether cut where it breaks, in the step
    ``[t, t_end]`` (dense output ``F``): the strain is looked at on :data:`BREAK_SCAN` points
    of the step and at its end, and the first crossing found bisected on the interpolant to
    round-off, keeping the end at or past the limit. Returns ``(tether or -1, angle)``."""
    j_break = -1
    t_break = t_end
    for j in range(peak.shape[1]):
        if not _watched_for_cut(j, peak, model, act):
            continue
        a = t
        b = -1.0
        for i in range(1, BREAK_SCAN + 1):
            m = t + (t_end - t) * i / BREAK_SCAN
            dop853_eval(m, t, h, y, F, ytmp)
            if max_strain(m, ytmp, j, model, act) >= peak[2, j]:
                b = m
                break
            a = m
        if b < 0.0:
            continue
        for _ in range(200):
            m = 0.5 * (a + b)
            if m <= a or m >= b:
                break
            dop853_eval(m, t, h, y, F, ytmp)
            if max_strain(m, ytmp, j, model, act) >= peak[2, j]:
                b = m
            else:
                a = m
        if b < t_break or j_break < 0:
            t_break = b
            j_break = j
    return j_break, t_break


@kernel
def pending_break(peak, t):
    """The tether the strain watch marked as broken (and to be cut) at angle ``t``, or -1."""
    for j in range(peak.shape[1]):
        if peak[3, j] == ON_BREAK_PENDING and peak[1, j] == t:
            return j
    return -1


@kernel
def cut_pending(peak):
    """True if a tether broke and was cut, and the caller has not yet bound its law again."""
    for j in range(peak.shape[1]):
        if peak[3, j] == ON_BREAK_PENDING:
            return True
    return False


@kernel
def cut_row(act, side, model, j):
    """Tether ``j`` cut, in place: the compiled :func:`tethercontrol.model.records.cut_tether`
    (its actuator row a cut tether's, its first slack function's side cleared)."""
    act[j, 3] = CUT_MODE
    act[j, 0] = act[j, 1] = 0.0
    act[j, 4] = act[j, 5] = act[j, 6] = act[j, 7] = 0.0
    first = 0
    for k in range(j):
        first += model[k]["beads"] + 1
    side[first] = 0.0

