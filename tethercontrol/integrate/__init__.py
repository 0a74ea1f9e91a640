"""The integration layer: the compiled Dormand-Prince stepper with slack/taut event location and
dense output, the one-step integration of a piece far shorter than a step, small-matrix
arithmetic, the matrix exponential and the flow over a sample.
"""

__all__ = ["bs23", "dense", "dop853", "integrator", "matexp", "sampleflow", "shortpiece",
           "smallmat", "stepper"]
