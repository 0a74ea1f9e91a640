"""The compiled loop of a law that runs compiled, driven from Python: progress, Ctrl-C, outputs.

:func:`run_linear_compiled` sets up the loop's records (:mod:`tethercontrol.loop.records`),
calls :func:`tethercontrol.loop.linear_kernel.run_linear_loop` in pieces of about 0.1 s of wall
time (:class:`~tethercontrol.interrupts.Pacer`), and returns the
:class:`~tethercontrol.loop.output.LoopOutput` that the Python loop returns for the same parts.
"""

from __future__ import annotations

import numpy as np

from .. import interrupts
from ..errors import SimulationError
from ..integrate.integrator import Settings
from ..interrupts import Pacer
from ..model.records import cut_tether
from ..numba_cache import announce
from ..results.breaking import strain_watch
from . import linear_kernel
from .controller import law_form, law_state
from .output import (
    LoopOutput,
    actuator_columns,
    concatenate_events,
    initial_tensions,
    length_travel,
    raise_for_status,
    servo_outputs,
)
from .reconfigure import take_breaks
from .records import KIND_REEL, KIND_TENSION, KIND_WINCH_TENSION, LoopSettings, LoopState, Outputs

__all__ = ["apply_cut", "apply_cuts", "hand_back_switching", "loop_settings",
           "run_linear_compiled"]


def loop_settings(actuator, period, n, theta_end, base=None, ratio=1) -> LoopSettings:
    """The :data:`~tethercontrol.loop.records.LoopSettings` of an actuator part
    (:mod:`tethercontrol.loop.actuators`) and a controller period."""
    tension = actuator.kind == "tension"
    kind = (KIND_TENSION if actuator.servo else KIND_WINCH_TENSION) if tension else KIND_REEL
    return LoopSettings(kind, float(period),
                        float(period if base is None else base), int(ratio),
                        float(actuator.tension_max if tension else actuator.rate_max),
                        float(actuator.tau if tension else 0.0),
                        np.zeros(n) if tension else actuator.accel_max.copy(), float(theta_end),
                        np.ones(n), actuator.floor.copy() if tension else np.zeros(n))


def run_linear_compiled(prob, t_eval, controller, actuator, rtol, atol, max_steps,
                        progress=None, n_chunks=None, cuts=(), rebind=None) -> LoopOutput:
    """The loop of a law that runs compiled (a linear controller, or the scheduled reel law:
    :func:`~tethercontrol.loop.controller.law_form`), compiled
    (:mod:`tethercontrol.loop.linear_kernel`), paused every ~0.1 s of wall time for progress and
    Ctrl-C (or at ``n_chunks`` equal pieces). ``cuts``
    (:data:`~tethercontrol.loop.reconfigure.Cut`, by time) take effect at the first controller
    sample at or after their time, with their controller from then on. A tether that breaks
    where it is cut (``on_break = "cut"``) is cut there, and at the end of that sample the law
    becomes ``rebind``'s for the tethers that remain."""
    announce(linear_kernel.run_linear_loop, "closed loop")
    n = prob.n_tethers
    law = law_form(controller, n)
    act = prob.act.copy()
    lam0 = initial_tensions(prob, act)
    actuator.setup(act, lam0)
    theta_end = float(t_eval[-1])
    loop = loop_settings(actuator, controller.period, n, theta_end)
    state = LoopState(prob.y0.copy(), np.zeros(linear_kernel.N_STATE), np.zeros(prob.n_events),
                      law_state(law), np.zeros(n), lam0.copy(), np.zeros(n), np.zeros(n),
                      np.zeros(1))
    m = t_eval.size
    out = Outputs(t_eval, np.empty((m, prob.y0.size)), np.empty((m, n)), np.empty((m, n)),
                  np.empty((m, n)), np.empty((m, n)), np.zeros(m))
    settings = Settings(rtol, atol, max_steps)
    evs = []
    pacer = Pacer(theta_end) if n_chunks is None else None
    k = 0
    peak = strain_watch(prob)  # every accepted step checked (a servo's strain: at the end)
    st = state.st
    todo, applied, breaks, cut = list(cuts), [], [], set()
    while st[linear_kernel.T] < theta_end:
        k += 1
        t_pause = (pacer.next_pause(st[linear_kernel.T]) if pacer
                   else theta_end * min(1.0, k / n_chunks))
        if todo:
            t_pause = min(t_pause, todo[0].theta)
        evs.append(linear_kernel.run_linear_loop(state, t_pause, out, loop, settings, prob.model,
                                                 act, law, peak))
        raise_for_status(st, peak, controller)
        state, loop, law, controller = apply_cuts(prob, (todo, applied, breaks, cut), peak, rebind,
                                                  state, loop, law, act, n, controller, theta_end)
        if progress is not None:
            progress(min(1.0, st[linear_kernel.T] / theta_end))
        interrupts.check(st[linear_kernel.T])
    if int(st[linear_kernel.I_EVAL]) != m:
        raise SimulationError(f"internal error: {int(st[linear_kernel.I_EVAL])} of {m} output "
                              "samples")
    Y, strain, travel, unstretched = out.Y, out.strain, state.travel, None
    if not actuator.servo and np.any(prob.model["winch"]):  # (winches: the drums' lengths)
        travel = length_travel(Y[:, 6:6 + n])
    elif actuator.kind == "tension":
        pairs = [(th, c.tether) for c, th in zip(cuts, applied, strict=False)]
        Y, strain, unstretched = servo_outputs(prob, Y, out.lam, t_eval,
                                               pairs + [(c.theta, c.tether) for c in breaks])
        travel = length_travel(unstretched)
    extra = actuator_columns(prob, actuator.kind, out.cmd, out.delivered)
    hand_back_switching(controller, state, out, extra)
    return LoopOutput(Y, out.lam, strain, concatenate_events(evs), int(st[linear_kernel.NFEV]),
                      int(st[linear_kernel.NSTEPS]), int(st[linear_kernel.K]), extra, travel,
                      unstretched=unstretched, cuts=applied, breaks=breaks)


def hand_back_switching(controller, state, out, extra) -> None:
    """A switching law's discrete state back into its object after a compiled run, and its
    logged state as the ``switch_state`` column (as the Python loop logs it)."""
    if getattr(controller, "switching", False):
        controller.set_state(state.xc)
        extra["switch_state"] = out.mode.copy()


def apply_cuts(prob, plan, peak, rebind, state, loop, law, act, n, controller, theta_end):
    """After a call of a compiled loop: the tethers that broke and were cut in it
    (:func:`~tethercontrol.loop.reconfigure.take_breaks`; at the run's end recorded with no law
    bound again) and the planned cuts due, each through :func:`apply_cut`. ``plan`` is the
    run's ``(todo, applied, breaks, cut)``: the planned cuts still to come, the angles the
    planned ones took effect at, the breaks' cuts, and the tethers cut so far (updated).
    Returns ``(state, loop, law, controller)``."""
    todo, applied, breaks, cut = plan
    t = state.st[linear_kernel.T]
    going = t < theta_end
    for c in take_breaks(peak, rebind if going else None, cut):
        if going:
            state, loop, law, controller = apply_cut(prob, c, state, loop, act, n, controller)
        breaks.append(c)
    while todo and theta_end > t >= todo[0].theta:
        c = todo.pop(0)
        cut.add(c.tether)
        state, loop, law, controller = apply_cut(prob, c, state, loop, act, n, controller)
        applied.append(float(t))
    return state, loop, law, controller


def apply_cut(prob, cut, state, loop, act, n, before):
    """The loop's records after ``cut`` (:data:`~tethercontrol.loop.reconfigure.Cut`): the
    tether's actuator row and side, its servo's delivered tension and target zero, and the law
    and controller state of the cut's controller (a switching law ``before`` it gets its state
    back: its switches count)."""
    if getattr(before, "switching", False):
        before.set_state(state.xc)
    cut_tether(act, state.side, prob.model, cut.tether)
    state.lam_del[cut.tether] = 0.0
    state.rate[cut.tether] = 0.0  # (a reel: its tether is gone; it stops)
    live = loop.live.copy()
    live[cut.tether] = 0.0
    cut.controller.reset()
    law = law_form(cut.controller, n)
    state = state._replace(xc=law_state(law))
    return state, loop._replace(live=live), law, cut.controller
