"""Exceptions raised by tethercontrol.

They subclass built-ins (as python-control's ``control.exception`` does), so callers can catch
``ValueError`` / ``RuntimeError`` / ``KeyboardInterrupt`` without importing this module.
"""

import math

__all__ = [
    "ConfigurationError",
    "SimulationError",
    "EstimateDiverged",
    "TetherBroke",
    "Interrupted",
]


class ConfigurationError(ValueError):
    """A parameter, case file, override or argument is invalid.

    The message names the offending field, its value and what is allowed. A subclass of
    ``ValueError``, so ``except ValueError`` catches it too; it takes the message as its only
    argument.
    """


class SimulationError(RuntimeError):
    """A numerical integration failed; the message gives the reason and where it happened.

    A subclass of ``RuntimeError`` that takes the message as its only argument.
    :class:`TetherBroke` (a tether reached its breaking strain) and the estimator's divergence
    are subclasses of it.
    """


class EstimateDiverged(SimulationError):
    """The estimator's own propagation failed (its estimate left the region where the model can
    be integrated): the filter has diverged, while the true system may be fine. ``theta`` is
    where."""

    def __init__(self, theta=None, detail=None):
        self.theta = theta
        self.detail = detail
        where = "" if theta is None else f" at theta={theta:.6g} rad"
        super().__init__(detail or f"the estimate's propagation failed{where} (the estimate has "
                         "diverged)")

    def __reduce__(self):  # crosses from a worker process by pickle
        return (EstimateDiverged, (self.theta, self.detail))


class TetherBroke(SimulationError):
    """A tether reached its breaking strain (``tether.breaking_strain``).

    The message counts the tethers from 1 and gives the orbit angle also in orbits.
    ``simulate(..., check_strain=False)`` (``--no-strain-limit`` on the command line) runs on
    instead.

    Parameters
    ----------
    tether : int
        Index of the tether that broke, counted from 0.
    theta : float
        Orbit angle [rad] at which it reached its breaking strain.
    strain : float
        Its strain there [-].
    limit : float
        Its breaking strain ``tether.breaking_strain`` [-].

    Notes
    -----
    The four arguments are kept as attributes of the same names, and the error pickles (it
    crosses from a Monte Carlo worker process to the parent).
    """

    def __init__(self, tether, theta, strain, limit):
        self.tether, self.theta, self.strain, self.limit = tether, theta, strain, limit
        super().__init__(
            f"tether {tether + 1} exceeds its breaking strain {limit:g} at theta = {theta:.6g} "
            f"rad ({theta / (2 * math.pi):.4g} orbits): strain {strain:.4g} "
            "(tether.breaking_strain; simulate(..., check_strain=False) or --no-strain-limit "
            "runs on)")

    def __reduce__(self):  # crosses from a worker process by pickle
        return (TetherBroke, (self.tether, self.theta, self.strain, self.limit))


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run at a safe point.

    A subclass of ``KeyboardInterrupt``. The message is ``"interrupted at theta = ... rad (...
    orbits)"`` when ``theta`` is given, otherwise ``"interrupted"`` followed by ``detail``.

    Parameters
    ----------
    theta : float or None, optional
        Orbit angle [rad] the run reached; None (the default) where there is no single run.
    detail : str or None, optional
        How far other work got, e.g. ``"after 3 of 50 runs"``; None (the default) for nothing
        more to say. Used in the message only when ``theta`` is None.

    Notes
    -----
    Both arguments are kept as attributes of the same names, and the exception pickles (a
    worker process's ``Interrupted`` crosses to the parent).
    """

    def __init__(self, theta=None, detail=None):
        self.theta = theta
        self.detail = detail
        if theta is not None:
            where = f" at theta = {theta:.6g} rad ({theta / (2 * math.pi):.4g} orbits)"
        else:
            where = f" {detail}" if detail else ""
        super().__init__(f"interrupted{where}")

    def __reduce__(self):  # a worker's Interrupted crosses to the parent by pickle
        return (Interrupted, (self.theta, self.detail))
