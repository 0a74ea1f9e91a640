"""The model layer: right-hand sides of the massless and beaded tethers, kinematics, coordinate
transforms, Jacobians, variational equations and the paper's spherical equations. Arrays and
floats only, nondimensional, compiled with numba where it runs per step.
"""

__all__ = ["beads", "jacobians", "kinematics", "massless", "paper_equations", "plant", "records",
           "tension", "transforms", "variational"]
