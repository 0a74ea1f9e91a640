"""The case layer: physical parameters (SI), the orbit, the air and the winches, case files and
presets, the fault schedule, the signal names, and the nondimensional problem;
:mod:`~tethercontrol.problem.scaling` is the one SI <-> nondimensional boundary.
"""

__all__ = ["atmosphere", "build", "case_keys", "casefile", "faults", "grid", "initial", "keys",
           "orbits", "parameters", "scaling", "signals", "winches"]
