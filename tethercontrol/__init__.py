"""tethercontrol: control design for tethered subsatellites.

Nonlinear multi-tether model (Misra/Modi-style two-tether subsatellite), a fast compiled simulator
with slack/taut event location, and the paper's cases as presets.
"""

from .casefile import case, cases, load_case
from .errors import ConfigurationError, SimulationError
from .parameters import InitialState, Orbit, Reel, Subsatellite, System, Tether
from .scaling import Scaling
from .simulation import SimulationResult, equilibrium_length_m, simulate

__version__ = "0.1.0"

__all__ = [
    "ConfigurationError",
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
    "equilibrium_length_m",
    "load_case",
    "simulate",
]
