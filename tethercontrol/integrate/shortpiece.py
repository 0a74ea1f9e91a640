"""A piece far shorter than a step, in one Bogacki-Shampine step.

Where a reel's rate ramp ends inside a sample (:func:`tethercontrol.loop.actuators.ramp_into`),
the sample is integrated piece by piece, and the pieces before a ramp's end are a small
fraction of the sample (at 1 km a rate change of a few mm/s at the reel's acceleration limit
takes a few milliseconds of a one-second sample). DOP853 would spend a twelve-stage step and a
restart on each. :func:`short_piece` takes such a piece, of at most :data:`SHORT_PIECE` of its
sample, in one step of Bogacki and Shampine's 3(2) pair
(:func:`~tethercontrol.integrate.stepper.bs23_step`, four right-hand-side calls), with the same
error norm and tolerances as scipy's ``RK23``, and only where that step meets them, no tether
changes branch in it and the strain watch has nothing to locate in it. Otherwise the piece is
left to the DOP853 integrator (:mod:`tethercontrol.integrate.integrator`), which locates
transitions and breaks.

The plant's loops (:mod:`tethercontrol.loop.linear_kernel`, the estimators' compiled loops and
:mod:`tethercontrol.loop.python_loop`) decide alike on the same pieces, so that a compiled
loop and the Python one integrate a sample the same way. The filter's flow
(:mod:`tethercontrol.integrate.sampleflow`) applies the same rule to the estimate, with no strain
watch. A model with beads keeps DOP853 on every piece (its bead modes would make the
three-stage step fail its tolerances).
"""

from __future__ import annotations

from ..compiled import kernel
from ..model import massless
from ..model.beads import has_beads
from ..model.massless import slack_functions
from .dense import bs23_eval
from .integrator import breach, stops, watch_strain
from .stepper import bs23_step

__all__ = ["SHORT_PIECE", "short_piece", "to_try"]

#: the longest piece, as a fraction of its sample, that :func:`short_piece` is tried on
SHORT_PIECE = 0.1


@kernel
def to_try(a, b, span, model, nsteps, max_steps):
    """Whether :func:`short_piece` is tried on the piece ``[a, b]`` of a sample ``span`` long: at
    most :data:`SHORT_PIECE` of the sample, a model without beads, and a step left of the
    budget (``nsteps`` taken of ``max_steps``). Every caller decides by it, so that the compiled
    and the Python loops take the same pieces alike."""
    return b - a <= SHORT_PIECE * span and not has_beads(model) and nsteps < max_steps


@kernel
def short_piece(work, y, a, b, side, t_eval, y_eval, settings, model, act, peak):
    """One Bogacki-Shampine step of the massless model from ``(a, y)`` to ``b``, in the scratch
    ``work`` (:func:`~tethercontrol.integrate.integrator.workspace`), if it meets the tolerances
    ``settings`` and no tether changes branch in it (``side``: the tethers' sides at ``a``, 0
    where unknown, as the integrator's) and the strain watch ``peak`` sees no breach in it.

    Returns True with ``y`` the state at ``b``, ``side`` set there, ``y_eval`` the states at the
    output points ``t_eval`` (inside ``(a, b]``: from the step's cubic dense output, at ``b`` the
    step's end) and ``peak`` updated at ``b``; or False with all of them untouched (DOP853 then
    takes the piece). The step calls the right-hand side four times.
    """
    K, _, _, y_new, ytmp, g0, g1 = work
    h = b - a
    err = bs23_step(massless.state_derivative, a, y, h, K, y_new, ytmp, settings.rtol,
                    settings.atol, model, act)
    if not err < 1.0:
        return False
    n_t = side.size
    slack_functions(a, y, g0, model, act)
    slack_functions(b, y_new, g1, model, act)
    for k in range(n_t):
        taut = side[k] > 0.0 if side[k] != 0.0 else g0[k] > 0.0
        if (g1[k] > 0.0) != taut:  # (a transition: DOP853 locates it)
            return False
    if breach(a, y, b, y_new, peak, model, act) or stops(b, y_new, peak, model, act):
        return False  # (a break to locate, or one that stops the run: DOP853's)
    watch_strain(b, y_new, peak, model, act)
    for k in range(n_t):
        side[k] = 1.0 if g1[k] > 0.0 else -1.0
    for i in range(t_eval.size):
        if t_eval[i] == b:  # (the step's end itself, not the cubic's round-off of it)
            y_eval[i, :] = y_new
        else:
            bs23_eval((t_eval[i] - a) / h, y, h, K, y_eval[i])
    y[:] = y_new
    return True
