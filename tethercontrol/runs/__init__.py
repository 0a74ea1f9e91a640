"""The runs layer: :func:`~tethercontrol.runs.simulation.simulate`, the one entry point of a
simulation, the Monte Carlo (local processes or Dask), and compiling every run path ahead.
"""

__all__ = ["ahead", "montecarlo", "paths", "simulation"]
