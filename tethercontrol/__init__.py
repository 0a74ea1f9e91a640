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


def __getattr__(name):
    # linearize needs python-control, whose import costs about a second: load it when asked
    if name == "linearize":
        from .linearization import linearize

        return linearize
    raise AttributeError(f"module 'tethercontrol' has no attribute {name!r}")

__all__ = [
    "ConfigurationError",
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
    "cases",
    "equilibria",
    "equilibrium",
    "equilibrium_length_m",
    "linearize",
    "load_case",
    "modal_analysis",
    "modes",
    "simulate",
]
