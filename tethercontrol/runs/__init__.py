"""The runs layer: :func:`~tethercontrol.runs.simulation.simulate`, the one entry point of a
simulation, the tether cuts of a run, the Monte Carlo (local processes or Dask), and compiling
every run path ahead.
"""

__all__ = ["ahead", "cuts", "montecarlo", "paths", "simulation"]
