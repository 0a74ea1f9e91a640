"""The linear layer: equilibria, linearization into python-control ``StateSpace`` models,
controllability and named modes (massless and beaded tethers).
"""

__all__ = ["beadmodes", "controllability", "equilibria", "linearization", "modal", "report"]
