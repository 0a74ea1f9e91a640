"""The runs layer: :func:`~tethercontrol.runs.simulation.simulate`, the one entry point of a
simulation, the tether cuts and the sensor faults of a run, the Monte Carlo (local processes or
Dask), and compiling every run path ahead.
"""

__all__ = ["ahead", "cuts", "montecarlo", "paths", "sensor_faults", "simulation"]
