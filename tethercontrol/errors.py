"""Exceptions raised by tethercontrol.

Both subclass built-ins (as python-control's ``control.exception`` does), so callers can catch
``ValueError`` / ``RuntimeError`` without importing this module.
"""


class ConfigurationError(ValueError):
    """A parameter, case file, override or argument is invalid.

    The message names the offending field, its value and what is allowed.
    """


class SimulationError(RuntimeError):
    """A numerical integration failed; the message gives the reason and where it happened."""
