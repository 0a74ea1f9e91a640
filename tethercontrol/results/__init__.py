"""The results layer: the simulation result, atomic output files, plots and the open-loop
runner.
"""

__all__ = ["open_loop", "outputs", "plotting", "result"]
