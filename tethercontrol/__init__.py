"""tethercontrol: control design for tethered subsatellites.

Nonlinear multi-tether model (Misra/Modi-style two-tether subsatellite), a fast compiled simulator
with slack/taut event location, and the paper's cases as presets.
"""

__version__ = "0.1.0"

#: the package's layers, one folder each, lowest first: a module imports only from its own
#: folder, the layers before it and the base modules at the root (tests/test_architecture.py)
_LAYERS = ("model", "problem", "integrate", "linear", "estimation", "results", "loop", "design",
           "runs", "app")

# Every name is loaded when first used, so that the command line starts (and takes a Ctrl-C)
# before numpy, scipy and numba are imported; python-control and filterpy cost another second.
_LAZY = {
    "case": "problem.casefile", "cases": "problem.casefile", "load_case": "problem.casefile",
    "ConfigurationError": "errors", "SimulationError": "errors", "Interrupted": "errors",
    "TetherBroke": "errors",
    "Mode": "linear.modal", "modal_analysis": "linear.modal", "modes": "linear.modal",
    "Atmosphere": "problem.atmosphere",
    "InitialState": "problem.parameters", "Orbit": "problem.orbits", "Reel": "problem.parameters",
    "Subsatellite": "problem.parameters", "System": "problem.parameters", "Tether": "problem.parameters",
    "equilibrium_length_m": "problem.initial",
    "SimulationResult": "results.result",
    "Scaling": "problem.scaling",
    "simulate": "runs.simulation",
    "Equilibrium": "linear.equilibria", "equilibria": "linear.equilibria", "equilibrium": "linear.equilibria",
    "linearize": "linear.linearization",
    "periodic_solution": "linear.floquet", "floquet": "linear.floquet",
    "design_lqr": "design.lqr",
    "LQRDesign": "design.lqr",
    "bind_design": "design.laws",
    "load_design": "design.files",
    "load_estimator": "design.files",
    "designs": "design.files",
    "estimator_designs": "design.files",
    "design_report": "design.margins",
    "run_montecarlo": "runs.montecarlo",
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
    "Atmosphere",
    "ConfigurationError",
    "Interrupted",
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
    "TetherBroke",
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
    "floquet",
    "linearize",
    "load_case",
    "load_design",
    "load_estimator",
    "modal_analysis",
    "modes",
    "periodic_solution",
    "run_montecarlo",
    "simulate",
]
