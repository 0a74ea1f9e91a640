"""The design layer: design files, LQR, the model-predictive programs, the shipped laws bound to
a case, margins and design reports, and the assembly of what a user passes as a controller into
loop parts.
"""

__all__ = ["assembly", "files", "keys", "laws", "lqr", "margins", "mpc", "report"]
