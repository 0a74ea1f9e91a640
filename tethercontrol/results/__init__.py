"""The results layer: the simulation result, the breaking-strain watch, atomic output files,
plots and the open-loop runner.
"""

__all__ = ["breaking", "open_loop", "outputs", "plotting", "result"]
