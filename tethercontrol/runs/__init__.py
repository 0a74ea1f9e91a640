"""The runs layer: :func:`~tethercontrol.runs.simulation.simulate`, the one entry point of a
simulation, and the Monte Carlo (local processes or Dask).
"""

__all__ = ["montecarlo", "paths", "simulation"]
