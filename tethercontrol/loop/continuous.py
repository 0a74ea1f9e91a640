"""A continuous-time law in the loop: evaluated inside the right-hand side, on ``solve_ivp``.

A law with sample period 0 has no hold: its command is evaluated at every stage of the
integration, so the loop runs on :func:`tethercontrol.results.open_loop.run_scipy` with a
right-hand side that calls it. Controller states (of a continuous LTI controller) are
integrated with the plant.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError
from ..model import plant, records
from ..model.massless import slack_functions, state_derivative
from ..results.open_loop import run_scipy
from .controller import measure
from .output import LoopOutput, actuator_columns, length_travel, servo_outputs

__all__ = ["run_continuous"]


def run_continuous(prob, t_eval, controller, actuator, rtol, atol, progress=None) -> LoopOutput:
    """A continuous-time law (``period == 0``): the command is evaluated inside the right-hand
    side at every stage, on the ``solve_ivp`` path (the law is Python code). Actuator limits are
    applied as saturation; a lag or an acceleration limit is refused before this is called.
    Controller states (of a continuous LTI controller) are integrated with the plant."""
    n = prob.n_tethers
    if prob.n_beads:
        raise ConfigurationError("a continuous-time law (period 0) runs on the massless model "
                                 "only; give the design a sample period to run it on beaded "
                                 "tethers (tether.density_kg_m3 > 0)")
    kind = actuator.kind
    nc = controller.A.shape[0] if hasattr(controller, "derivative") else 0
    reads = getattr(controller, "reads", np.arange(6 + n))
    if np.any(reads >= 6 + n):
        raise ConfigurationError("a continuous-time controller cannot read the tensions (its "
                                 "commands set them within the same instant); sample it instead")
    if kind == "tension" and np.any(reads >= 6):
        raise ConfigurationError("a continuous-time controller on tension servos cannot read the "
                                 "reel lengths (unstretched_J_m: the servo's own state); sample it "
                                 "instead")
    nan = np.full(n, np.nan)

    def evaluate(t, yy):
        y, xc = yy[: 6 + n], yy[6 + n:]
        if nc:
            cmd, dxc = controller.derivative(xc, measure(t, y, nan))
        else:
            cmd, dxc = np.asarray(controller.command(measure(t, y, nan)), float), np.zeros(0)
        act = records.actuator_table(n)
        act[:, records.THETA_REF] = t
        if kind == "tension":
            act[:, records.TENSION_MODE] = 1.0
            act[:, records.LAM_TARGET] = actuator.limit(cmd)
        else:
            act[:, records.U_REF] = actuator.limit(cmd)
        return cmd, act, dxc

    def rhs(t, yy, out, model, _act):
        cmd, act, dxc = evaluate(t, yy)
        state_derivative(t, yy[: 6 + n], out[: 6 + n], model, act)
        out[6 + n:] = dxc

    def slack(t, yy, g, model, _act):
        slack_functions(t, yy[: 6 + n], g, model, evaluate(t, yy)[1])

    controller.reset()
    Yaug, events, nfev, _ = run_scipy(prob, t_eval, rtol, atol, progress, rhs=rhs, slack=slack,
                                      y0=np.concatenate([prob.y0, np.zeros(nc)]))
    Y = Yaug[:, : 6 + n].copy()
    lam = np.empty((t_eval.size, n))
    strain = np.empty_like(lam)
    cmds = np.empty_like(lam)
    dels = np.empty_like(lam)
    for i, t in enumerate(t_eval):
        cmd, act, _ = evaluate(t, Yaug[i])
        li, si = plant.tensions_and_strains(t_eval[i:i + 1], Y[i:i + 1], prob.model, act)
        lam[i], strain[i], cmds[i] = li[0], si[0], cmd
        dels[i] = li[0] if kind == "tension" else act[:, records.U_REF]
    if kind == "tension":  # (massless: a continuous law is refused on beaded tethers)
        Y, strain, _ = servo_outputs(prob, Y, lam)
    travel = length_travel(Y[:, 6:6 + n])
    return LoopOutput(Y, lam, strain, events, nfev, None, 0,
                      actuator_columns(prob, kind, cmds, dels), travel, method="scipy")
