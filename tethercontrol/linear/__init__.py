"""The linear layer: equilibria, linearization into python-control ``StateSpace`` models,
controllability and named modes (massless and beaded tethers), and on an eccentric orbit the
periodic solution with its Floquet modes; the linear models with the winches.
"""

__all__ = ["beadmodes", "controllability", "equilibria", "floquet", "linearization", "modal",
           "report", "winches"]
