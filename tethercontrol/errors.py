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

    The message names the offending field, its value and what is allowed.
    """


class SimulationError(RuntimeError):
    """A numerical integration failed; the message gives the reason and where it happened."""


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
    """A tether reached its breaking strain (``tether.breaking_strain``): tether ``tether``
    (from 0) at orbit angle ``theta`` [rad], with ``strain`` against ``limit``."""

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
    """Ctrl-C stopped a run at a safe point; ``theta`` is the orbit angle reached (or None), and
    ``detail`` says how far other work got (``"after 3 of 50 runs"``)."""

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
