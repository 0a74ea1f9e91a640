"""The model layer: right-hand sides of the massless and beaded tethers, the orbital frame of an
eccentric orbit, air drag, winches, kinematics, coordinate transforms, Jacobians, variational
equations and the paper's spherical equations. Arrays and floats only, nondimensional, compiled
with numba where it runs per step.
"""

__all__ = ["beads", "drag", "jacobians", "kinematics", "massless", "orbit", "paper_equations",
           "plant", "records", "tension", "transforms", "variational", "winch"]
