"""tethercontrol: control design for tethered subsatellites.

Nonlinear multi-tether model (Misra/Modi-style two-tether subsatellite), a fast compiled simulator
with slack/taut event location, and the paper's cases as presets.
"""

from .casefile import case, cases, load_case
from .errors import ConfigurationError, SimulationError
from .modal import Mode, modal_analysis, modes
from .parameters import InitialState, Orbit, Reel, Subsatellite, System, Tether
from .problem import equilibrium_length_m
from .results import SimulationResult
from .scaling import Scaling
from .simulation import simulate
from .statics import Equilibrium, equilibria, equilibrium

__version__ = "0.1.0"


# these need python-control or filterpy, whose imports cost about a second: loaded when first used
_LAZY = {
    "linearize": "linearization",
    "design_lqr": "lqr",
    "LQRDesign": "lqr",
    "bind_design": "laws",
    "load_design": "designfiles",
    "load_estimator": "designfiles",
    "designs": "designfiles",
    "estimator_designs": "designfiles",
    "design_report": "loopanalysis",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tethercontrol' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ConfigurationError",
    "LQRDesign",
    "Equilibrium",
    "Mode",
    "InitialState",
    "Orbit",
    "Reel",
    "Scaling",
    "SimulationError",
    "SimulationResult",
    "Subsatellite",
    "System",
    "Tether",
    "case",
    "bind_design",
    "cases",
    "design_lqr",
    "design_report",
    "designs",
    "equilibria",
    "equilibrium",
    "equilibrium_length_m",
    "estimator_designs",
    "linearize",
    "load_case",
    "load_design",
    "load_estimator",
    "modal_analysis",
    "modes",
    "simulate",
]
