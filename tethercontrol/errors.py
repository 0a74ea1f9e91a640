"""Exceptions raised by tethercontrol.

They subclass built-ins (as python-control's ``control.exception`` does), so callers can catch
``ValueError`` / ``RuntimeError`` / ``KeyboardInterrupt`` without importing this module.
"""

import math


class ConfigurationError(ValueError):
    """A parameter, case file, override or argument is invalid.

    The message names the offending field, its value and what is allowed.
    """


class SimulationError(RuntimeError):
    """A numerical integration failed; the message gives the reason and where it happened."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run at a safe point; ``theta`` is the orbit angle reached (or None)."""

    def __init__(self, theta=None):
        self.theta = theta
        where = ("" if theta is None
                 else f" at theta = {theta:.6g} rad ({theta / (2 * math.pi):.4g} orbits)")
        super().__init__(f"interrupted{where}")
