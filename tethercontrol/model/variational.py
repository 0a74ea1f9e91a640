"""Variational equations of the Cartesian model: the flow's transition matrix, compiled.

With ``y = [r, v, l0]`` and the position-velocity part ``x = [r, v]``, the transition matrix
``Phi = dx(t) / dx(t0)`` (the unstretched lengths are known inputs, not estimated) obeys
``Phi' = J(t, y) Phi`` with ``J = d[v, a]/d[r, v]`` on the slack/taut branch the state is on.
:func:`flow_jacobian` is that Jacobian (the formulas of :mod:`tethercontrol.model.jacobians`,
here for one state and compiled); :func:`state_derivative_var` is the right-hand side of the
model extended by the 36 entries of ``Phi`` (row-major after the model's own ``6 + N``), and
:func:`magnus_commutator` part of the cheaper (Magnus) step the filter takes over a sample in
which no tether changes branch (:func:`tethercontrol.integrate.sampleflow.flow_pieces`).

For undamped tethers the right-hand side is continuous across a slack/taut transition (the
tension goes to zero with the strain) while its Jacobian jumps, so the saltation matrix at the
event is the identity: the integrator, which locates every transition and restarts there,
integrates ``Phi`` exactly across it (the tests compare ``Phi`` with finite differences of the
flow across an event). With Kelvin-Voigt damping (``eta > 0``) a tether turning taut switches on
the tension ``delta eta eps'`` at once, the right-hand side jumps, and ``Phi`` would need the
saltation matrix ``I + (f+ - f-) grad(g)^T / (grad(g) . f-)`` there, which is not applied: the
estimator, its one user, refuses damped tethers.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from .drag import drag_force, drag_jacobian
from .massless import eccentric_motion, orbital_motion
from .orbit import frame_terms
from .records import TENSION_MODE
from .tension import reel_rate, tether_tension

__all__ = ["flow_jacobian", "state_derivative_var", "magnus_commutator"]

N_VAR = 36


@kernel
def flow_jacobian(theta, y, J, model, act):
    """``J = d[v, a]/d[r, v]`` (6 x 6) at state ``y`` on its branch, written into ``J``. Returns
    the tethers' force on the subsatellite ``(fx, fy, fz)``, which the Jacobian's terms are
    computed from (so that :func:`state_derivative_var` computes each tension once)."""
    for i in range(6):
        for k in range(6):
            J[i, k] = 0.0
    for i in range(3):
        J[i, 3 + i] = 1.0
    if model[0]["ecc"] == 0.0:  # Hill's equations
        J[3, 0] = -1.0
        J[4, 1] = 3.0
        J[4, 5] = 2.0
        J[5, 4] = -2.0
    else:  # the eccentric orbit's frame (tethercontrol.model.orbit)
        w, dw, k = frame_terms(theta, model[0]["ecc"], model[0]["m0"])
        J[3, 0] = -k
        J[4, 1] = w * w + 2.0 * k
        J[4, 2] = dw
        J[4, 5] = 2.0 * w
        J[5, 1] = -dw
        J[5, 2] = w * w - k
        J[5, 4] = -2.0 * w
    fx = fy = fz = 0.0
    for j in range(model.size):
        lam, eps, lj, dx, dy, dz = tether_tension(theta, y, j, model, act)
        if lam == 0.0:
            continue  # slack: no force and no slope
        e0, e1, e2 = dx / lj, dy / lj, dz / lj
        s = lam / lj  # (as massless.state_derivative does, to the bit)
        fx -= s * dx
        fy -= s * dy
        fz -= s * dz
        e = (e0, e1, e2)
        # geometric stiffness -lambda (I - e e^T) / l, for elastic and servo-held tethers alike
        for a in range(3):
            for b in range(3):
                proj = (1.0 if a == b else 0.0) - e[a] * e[b]
                J[3 + a, b] -= lam * proj / lj
        if act[j, TENSION_MODE] != 0.0:
            continue  # a servo delivers its tension whatever the strain
        l0 = y[6 + j]
        l0dot = reel_rate(theta, j, y, model, act)
        delta, eta = model[j]["delta"], model[j]["eta"]
        ev = e0 * y[3] + e1 * y[4] + e2 * y[5]
        for b in range(3):
            # d(lambda)/dr_b = delta (e_b / l0 + eta d(eps')/dr_b)
            depsdot = (y[3 + b] - e[b] * ev) / (lj * l0) - e[b] * l0dot / (l0 * l0)
            dlam_dr = delta * (e[b] / l0 + eta * depsdot)
            dlam_dv = delta * eta * e[b] / l0
            for a in range(3):
                J[3 + a, b] -= e[a] * dlam_dr
                J[3 + a, 3 + b] -= e[a] * dlam_dv
    if model[0]["drag"] != 0:  # (added last, as massless.state_derivative adds it)
        gx, gy, gz = drag_force(theta, y, model, act)
        fx += gx
        fy += gy
        fz += gz
        D = np.empty((3, 6))
        drag_jacobian(theta, y, D, model, act)
        for a in range(3):
            for b in range(6):
                J[3 + a, b] += D[a, b]
    return fx, fy, fz


@kernel
def state_derivative_var(theta, y, out, model, act):
    """The model's right-hand side and ``Phi' = J Phi`` for ``y = [model state, Phi (row-major)]``.

    ``J = [[0, I], [G, V]]`` (:func:`flow_jacobian`), so the product is taken by blocks: the
    position rows of ``Phi'`` are the velocity rows of ``Phi``, and only the acceleration rows
    need ``G`` and ``V``. The model's own right-hand side is that of
    :func:`tethercontrol.model.massless.state_derivative`, from the forces
    :func:`flow_jacobian` returns, so that each tension is computed once (the tests compare the
    two)."""
    n = model.size
    m = 6 + n
    J = np.empty((6, 6))
    fx, fy, fz = flow_jacobian(theta, y, J, model, act)
    if model[0]["ecc"] == 0.0:
        orbital_motion(y, fx, fy, fz, out)
    else:
        eccentric_motion(theta, y, fx, fy, fz, out, model)
    for j in range(n):
        out[6 + j] = 0.0 if act[j, TENSION_MODE] != 0.0 else reel_rate(theta, j, y, model, act)
    for i in range(3):
        for k in range(6):
            out[m + 6 * i + k] = y[m + 6 * (3 + i) + k]
    for i in range(3, 6):
        for k in range(6):
            acc = 0.0
            for q in range(6):
                acc += J[i, q] * y[m + 6 * q + k]
            out[m + 6 * i + k] = acc


@kernel
def magnus_commutator(J1, J2, h, out):
    """``out = sqrt(3) h^2 [J2, J1] / 12``, from ``J`` at a step's two Gauss points
    ``theta0 + (1/2 -+ sqrt(3)/6) h``: the commutator term of the fourth-order Magnus step
    ``exp(int J + sqrt(3) h^2 [J2, J1] / 12)`` over a step ``h`` on which no tether changes
    branch, whose integral of ``J`` is ``h (J1 + J2) / 2`` where ``J`` is smooth (Iserles &
    Norsett 1999; Blanes, Casas, Oteo & Ros 2009, Sec. 4.2;
    :func:`tethercontrol.integrate.sampleflow.flow_pieces` takes the steps).

    The step is exact for a constant ``J`` whatever ``h``; its error is in ``J``'s change over
    the step, which grows with the elastic phase the step spans, so the steps span at most
    :data:`~tethercontrol.integrate.sampleflow.MAGNUS_PHASE` of the elastic oscillation (the
    tests check the result against the variational equations)."""
    c = (math.sqrt(3.0) / 12.0) * h * h
    for i in range(6):
        for k in range(6):
            comm = 0.0
            for q in range(6):
                comm += J2[i, q] * J1[q, k] - J1[i, q] * J2[q, k]
            out[i, k] = c * comm
