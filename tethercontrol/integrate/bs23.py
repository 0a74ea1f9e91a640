"""The Bogacki-Shampine 3(2) tableau, as scipy's ``RK23`` has it.

P. Bogacki and L. F. Shampine, "A 3(2) pair of Runge-Kutta formulas", Appl. Math. Lett. 2(4),
1989, 321-325: the stages' nodes ``C`` and coupling ``A``, the third-order solution's weights
``B``, the error estimate's ``E`` (with the stage at the new point, first same as last) and the
cubic dense output's coefficients ``P`` (scipy's ``scipy/integrate/_ivp/rk.py``, ``RK23``).
"""

import numpy as np

__all__ = ["A", "B", "C", "E", "N_STAGES", "P"]

N_STAGES = 3
C = np.array([0.0, 0.5, 0.75])
A = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.75, 0.0]])
B = np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0])
E = np.array([5.0 / 72.0, -1.0 / 12.0, -1.0 / 9.0, 1.0 / 8.0])
P = np.array([[1.0, -4.0 / 3.0, 5.0 / 9.0], [0.0, 1.0, -2.0 / 3.0],
              [0.0, 4.0 / 3.0, -8.0 / 9.0], [0.0, -1.0, 1.0]])
