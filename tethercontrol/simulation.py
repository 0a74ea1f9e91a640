"""Nonlinear simulation: :func:`simulate`, the one entry point for open and closed loop.

The public API speaks SI; the integration runs in the nondimensional Cartesian formulation of
:mod:`tethercontrol.dynamics` with the compiled integrator of :mod:`tethercontrol.integrator`
(or, with ``method="scipy"``, with :func:`scipy.integrate.solve_ivp`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from .errors import ConfigurationError
from .parameters import System
from .problem import build_problem, output_grid
from .results import SimulationResult, make_result
from .runner import run_compiled, run_scipy


def _check_positive_number(name, value, allow_zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ConfigurationError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


def simulate(
    system: System,
    orbits: float = 2.0,
    *,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    points_per_orbit: int = 2000,
    method: str = "auto",
    max_steps: int = 50_000_000,
    progress: Callable[[float], None] | None = None,
    controller=None,
    estimator=None,
    seed: int = 0,
    estimate0=None,
) -> SimulationResult:
    """Simulate the nonlinear system for ``orbits`` orbits, open loop or in closed loop.

    Parameters
    ----------
    system : System
        The case (see :func:`tethercontrol.case`).
    orbits : float
        Duration in orbits (``theta`` runs from 0 to ``2 pi orbits``), > 0.
    rtol, atol : float
        Relative and absolute tolerances, as in :func:`scipy.integrate.solve_ivp`; ``atol``
        applies to the nondimensional state (lengths in units of ``L_ref``).
    points_per_orbit : int
        Output samples per orbit (the integrator's steps are independent of it).
    method : {"auto", "compiled", "scipy"}
        ``compiled``: the numba DOP853 with event restarts. ``scipy``: ``solve_ivp(DOP853)``
        restarted at every located event (the reference). ``auto``: compiled, except for a
        user-function reel program, which needs ``scipy`` because the callable is Python code.
    max_steps : int
        Budget of accepted steps (compiled method).
    progress : callable or None
        Called with the completed fraction in [0, 1] during the run.
    controller : Design, str or None
        A feedback law (a :class:`tethercontrol.laws.Design`, a shipped design name such as
        ``"onoff"``, or a design file path): the run is then the sampled-data closed loop of
        :func:`tethercontrol.closedloop.simulate_closed_loop` (compiled method only).
    estimator : EstimatorDesign, str or None
        An EKF design (``"ekf"`` or a file): sensors and the filter run in the loop, and the
        controller, if any, acts on the estimate.
    seed : int
        Seed of the sensor noise.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError
        For invalid arguments.
    SimulationError
        If the integration fails; the message gives the reason and the orbit angle.
    """
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    orbits = _check_positive_number("orbits", orbits)
    rtol = _check_positive_number("rtol", rtol)
    atol = _check_positive_number("atol", atol)
    if rtol < 100 * np.finfo(float).eps:
        raise ConfigurationError(f"rtol must be >= {100 * np.finfo(float).eps:.3g}, got {rtol!r}")
    if isinstance(points_per_orbit, bool) or not isinstance(points_per_orbit, int | np.integer) \
            or points_per_orbit < 1:
        raise ConfigurationError(f"points_per_orbit must be an integer >= 1, got {points_per_orbit!r}")
    if method not in ("auto", "compiled", "scipy"):
        raise ConfigurationError(f"method must be 'auto', 'compiled' or 'scipy', got {method!r}")
    if controller is not None or estimator is not None:
        if method == "scipy":
            raise ConfigurationError("closed-loop runs use the compiled method; got method='scipy'")
        from .closedloop import simulate_closed_loop  # imports python-control: only when asked

        return simulate_closed_loop(system, controller, orbits, estimator=estimator, seed=seed,
                                    estimate0=estimate0,
                                    rtol=rtol, atol=atol, points_per_orbit=points_per_orbit,
                                    max_steps=max_steps, progress=progress)
    if system.reel.program == "function":
        if method == "compiled":
            raise ConfigurationError(
                "method='compiled' cannot run a reel program='function' (a Python callable); "
                "use method='scipy' or 'auto'"
            )
        method = "scipy"
    elif method == "auto":
        method = "compiled"

    t_eval = output_grid(orbits, points_per_orbit)
    prob = build_problem(system)

    start = time.perf_counter()
    if method == "compiled":
        Y, events, nfev, nsteps = run_compiled(prob, t_eval, rtol, atol, max_steps, progress)
    else:
        Y, events, nfev, nsteps = run_scipy(prob, t_eval, rtol, atol, progress)
    wall = time.perf_counter() - start
    return make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, method, rtol, atol)


