"""The run paths of a simulation: one table, one signature, one result type.

What runs in the loop (:class:`LoopParts`) decides the path, chosen in one place
(:func:`choose_path`):

====================  ==========================================================================
``open-compiled``     no controller, no estimator: the compiled integrator
                      (:func:`tethercontrol.results.open_loop.run_compiled`)
``open-scipy``        the same on ``solve_ivp`` (the reference; a user-function reel program)
``linear-compiled``   a law that runs compiled (a linear controller, or ``retrieval-lqr``'s
                      schedule: :func:`tethercontrol.loop.controller.law_form`), no estimator:
                      the whole loop compiled
                      (:func:`tethercontrol.loop.linear_runner.run_linear_compiled`)
``filter-compiled``   such a law fed by the shipped kind of EKF or UKF (spherical; on reels the
                      censored update, on tension servos the EKF's linearized one): the whole
                      loop, filter included, compiled
                      (:func:`tethercontrol.loop.ekf_runner.run_filter_compiled`)
``python``            any other controller, or an estimator: Python at every sample
                      (:func:`tethercontrol.loop.python_loop.run_sampled`)
``continuous``        a continuous-time controller, inside the right-hand side on ``solve_ivp``
                      (:func:`tethercontrol.loop.continuous.run_continuous`)
====================  ==========================================================================

Every path is called as ``path(prob, t_eval, parts, settings, progress)`` and returns a
:class:`~tethercontrol.loop.output.LoopOutput`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ConfigurationError
from ..loop.controller import law_form
from ..loop.output import LoopOutput
from ..loop.reconfigure import Cut
from ..results.open_loop import run_compiled, run_scipy

__all__ = ["PATHS", "LoopParts", "choose_path"]


@dataclass(frozen=True)
class LoopParts:
    """What runs in a loop: the controller (:class:`~tethercontrol.loop.controller.Controller`)
    and its actuator, and the estimator with its sensors and design; any of them None. ``cuts``:
    the tether cuts of the run (:data:`tethercontrol.loop.reconfigure.Cut`), by time;
    ``rebind``: the controller for the tethers that remain (a list of indices) after a tether
    breaks and is cut (``on_break = "cut"``), or None in open loop."""

    controller: Any = None
    actuator: Any = None
    estimator: Any = None
    sensors: Any = None
    estimator_design: Any = None
    cuts: tuple = ()
    rebind: Any = None


def _open_compiled(prob, t_eval, parts, settings, progress):
    cuts = [(c.theta, c.tether) for c in parts.cuts]
    Y, events, nfev, nsteps, lam, strain, breaks = run_compiled(
        prob, t_eval, settings.rtol, settings.atol, settings.max_steps, progress, cuts=cuts)
    return LoopOutput(Y, lam, strain, events, nfev, nsteps, 0, method="compiled",
                      cuts=[c.theta for c in parts.cuts],
                      breaks=[Cut(theta, j, None) for theta, j in breaks])


def _open_scipy(prob, t_eval, parts, settings, progress):
    Y, events, nfev, nsteps = run_scipy(prob, t_eval, settings.rtol, settings.atol, progress)
    return LoopOutput(Y, None, None, events, nfev, nsteps, 0, method="scipy")


def _linear_compiled(prob, t_eval, parts, settings, progress):
    from ..loop.linear_runner import run_linear_compiled

    return run_linear_compiled(prob, t_eval, parts.controller, parts.actuator, settings.rtol,
                               settings.atol, settings.max_steps, progress, cuts=parts.cuts,
                               rebind=parts.rebind)


def _filter_compiled(prob, t_eval, parts, settings, progress):
    from ..loop.ekf_runner import run_filter_compiled

    return run_filter_compiled(prob, t_eval, parts.controller, parts.actuator, settings.rtol,
                            settings.atol, settings.max_steps, parts.estimator, parts.sensors,
                            parts.estimator_design, progress, cuts=parts.cuts,
                            rebind=parts.rebind)


def _python(prob, t_eval, parts, settings, progress):
    from ..loop.python_loop import run_sampled

    return run_sampled(prob, t_eval, parts.controller, parts.actuator, settings.rtol,
                       settings.atol, settings.max_steps, progress, parts.estimator,
                       parts.sensors, parts.estimator_design, cuts=parts.cuts,
                       rebind=parts.rebind)


def _continuous(prob, t_eval, parts, settings, progress):
    from ..loop.continuous import run_continuous

    return run_continuous(prob, t_eval, parts.controller, parts.actuator, settings.rtol,
                          settings.atol, progress)


#: the run paths, by name (the module docstring)
PATHS = {"open-compiled": _open_compiled, "open-scipy": _open_scipy,
         "linear-compiled": _linear_compiled, "filter-compiled": _filter_compiled, "python": _python,
         "continuous": _continuous}


def choose_path(parts: LoopParts, method: str, loop: str, user_function: bool) -> str:
    """The path (a key of :data:`PATHS`) for ``parts``; ``method`` and ``loop`` are
    :func:`~tethercontrol.simulate`'s, ``user_function`` whether the case's reel program is a
    Python callable. Refuses a combination that cannot run, saying why."""
    ctrl, est = parts.controller, parts.estimator
    if ctrl is None and est is None:
        if user_function:
            if method == "compiled":
                raise ConfigurationError(
                    "method='compiled' cannot run a reel program='function' (a Python callable); "
                    "use method='scipy' or 'auto'")
            return "open-scipy"
        return "open-scipy" if method == "scipy" else "open-compiled"
    if method == "scipy":
        raise ConfigurationError("closed-loop runs use the compiled method; got method='scipy'")
    compiled_law = law_form(ctrl, parts.actuator.n) is not None if ctrl is not None else False
    if compiled_law and (parts.cuts or parts.rebind) and hasattr(ctrl, "schedule_form"):
        # (a gain schedule bound again to fewer tethers runs in Python: the compiled schedule
        # has no tethers to leave out)
        if loop == "compiled":
            raise ConfigurationError("loop='compiled' cannot run a gain-scheduled law through a "
                                     "tether cut: after the cut it runs in Python (leave "
                                     "loop='auto')")
        compiled_law = False
        loop = "python"
    why_python = None
    if est is not None:
        from ..loop.ekf_runner import compiled_reason

        why_python = compiled_reason(est, ctrl, parts.actuator)
    if loop == "compiled" and (not compiled_law or why_python is not None):
        raise ConfigurationError(
            "loop='compiled' needs a law that runs compiled (a linear one, or retrieval-lqr's "
            "schedule), with no estimator or one that runs compiled: "
            f"{why_python or 'the controller runs in Python'}")
    if ctrl is not None and ctrl.period == 0.0:
        if loop != "auto":
            raise ConfigurationError(f"loop={loop!r} is for a sampled controller; a "
                                     "continuous-time one runs inside the right-hand side on "
                                     "solve_ivp (leave loop='auto')")
        if est is not None:
            raise ConfigurationError("a continuous-time law cannot run on a sampled estimator; "
                                     "give the design a sample_period_s > 0")
        return "continuous"
    if loop == "python":
        return "python"
    if est is None:
        return "linear-compiled" if compiled_law else "python"
    return "filter-compiled" if why_python is None else "python"
