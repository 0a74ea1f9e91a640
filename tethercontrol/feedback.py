"""Controllers, the loop part that turns what is measured into actuator commands.

The interface the loop calls (nondimensional; every controller below implements it):

``kind``
    ``"tension"`` or ``"reel-rate"``: the actuators its commands are for.
``period``
    Sample period in orbit angle (``Omega T``); 0 for a continuous-time law.
``reset()``
    Called once before a run (the loop may run a controller object more than once).
``command(meas) -> ndarray (N,)``
    Absolute commands for all N tethers at a sample: tensions in ``m Omega^2 L_ref`` or reel
    rates ``dl0/dtheta`` in ``L_ref``. The actuator then applies its limits.
``switches``, ``switch_state``
    Number of discrete switches so far and the current discrete state (0 for continuous laws).
``linear_form()``
    A :class:`LinearForm` if the law is linear (it then runs inside the compiled core, with no
    Python per sample), or None (the loop calls ``command`` at every sample).

What the controller sees is a :class:`Measurement`: the signal vector of
:mod:`tethercontrol.signals` (the truth, or the estimate and the sensor readings when an
estimator is in the loop).

The user's own objects use the SI form of the same interface and are wrapped by
:class:`UserController` (see :class:`UserController` and the README).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from .coordinates import spherical_state
from .errors import ConfigurationError, SimulationError

#: The matrices of a linear controller for the compiled loop (nondimensional, discrete with the
#: controller's period, or continuous if the period is 0)::
#:
#:     e = M (s - s_eq);   u = u_eq + C xc + D e;   xc <- A xc + B e
#:
#: ``split`` (bool): after the linear law, keep the total tension and move it between the
#: tethers so that none is negative (the saturation of ``rate-damping``).
LinearForm = namedtuple("LinearForm", ["A", "B", "C", "D", "M", "s_eq", "u_eq", "split"])


@dataclass
class Measurement:
    """What a controller sees at a sample: time and the signal vector, nondimensional.

    ``x`` is ``[alpha, gamma, l, alpha', gamma', l', l0_1..l0_N]`` and ``tension`` the N tensions
    (the true ones, or the sensor readings when an estimator is in the loop).
    """

    theta: float
    x: np.ndarray
    tension: np.ndarray

    @property
    def signals(self) -> np.ndarray:
        return np.concatenate([self.x, self.tension])


def measure(theta, y, lam, l0=None) -> Measurement:
    """The Cartesian state ``y`` and tensions ``lam`` as a :class:`Measurement`; ``l0``
    overrides the unstretched lengths (the reel lengths of servo-held tethers)."""
    reel = y[6:] if l0 is None else l0
    q = spherical_state(np.ascontiguousarray(y[:6], dtype=float))
    return Measurement(theta, np.concatenate([q, reel]), np.asarray(lam, float))


def split_total(u):
    """Keep ``sum(u)`` (floored at 0) and make every entry non-negative: the saturation of a
    differential tension law (a tether cannot push). For two tethers it is Eq. (18) when fully
    saturated."""
    total = max(float(np.sum(u)), 0.0)
    pos = np.maximum(u, 0.0)
    s = float(np.sum(pos))
    if s <= 0.0:
        return np.full(u.size, total / u.size)
    return pos * (total / s)


class LinearController:
    """An LTI law on the signal vector: ``e = M (s - s_eq)``, ``u = u_eq + C xc + D e``,
    ``xc <- A xc + B e`` (discrete with ``period``; continuous if ``period == 0``).

    Static gains have no controller states (``A`` is 0 x 0). This is the form of the shipped
    linear laws, of python-control LTI systems and of numpy gains; the compiled loop runs it
    without Python per sample.
    """

    switches = 0
    switch_state = 0

    def __init__(self, kind, period, A, B, C, D, M, s_eq, u_eq, split=False, name="linear",
                 system=None):
        self.kind = kind
        self.system = system  # the case it was designed for (its equilibrium and scaling), if known
        self.period = float(period)
        self.name = name
        arrays = [np.ascontiguousarray(np.asarray(v, float)) for v in (A, B, C, D, M, s_eq, u_eq)]
        self.A, self.B, self.C, self.D, self.M, self.s_eq, self.u_eq = arrays
        nc, ne, n = self.A.shape[0], self.M.shape[0], self.u_eq.size
        if (self.A.shape != (nc, nc) or self.B.shape != (nc, ne) or self.C.shape != (n, nc)
                or self.D.shape != (n, ne) or self.M.shape[1] != self.s_eq.size):
            raise ConfigurationError(
                f"inconsistent controller matrices: A {self.A.shape}, B {self.B.shape}, "
                f"C {self.C.shape}, D {self.D.shape}, M {self.M.shape}, {n} commands")
        for label, v in zip("ABCDM", arrays[:5], strict=True):
            if not np.all(np.isfinite(v)):
                raise ConfigurationError(f"controller matrix {label} has non-finite entries")
        self.split = bool(split)
        self.xc = np.zeros(nc)
        # the signals the law reads (a signal it does not read may be unavailable: NaN)
        self.reads = np.flatnonzero(np.any(self.M != 0.0, axis=0))

    def reset(self):
        self.xc = np.zeros(self.A.shape[0])

    def linear_form(self) -> LinearForm:
        return LinearForm(self.A, self.B, self.C, self.D, self.M, self.s_eq, self.u_eq, self.split)

    def _error(self, meas):
        r = self.reads
        return self.M[:, r] @ (meas.signals[r] - self.s_eq[r])

    def command(self, meas: Measurement) -> np.ndarray:
        e = self._error(meas)
        u = self.u_eq + self.C @ self.xc + self.D @ e
        if self.period > 0:
            self.xc = self.A @ self.xc + self.B @ e
        return split_total(u) if self.split else u

    def derivative(self, xc, meas: Measurement):
        """``(u, xc')`` of a continuous-time law at controller state ``xc``."""
        e = self._error(meas)
        u = self.u_eq + self.C @ xc + self.D @ e
        return (split_total(u) if self.split else u), self.A @ xc + self.B @ e


class OnOffController:
    """The paper's Eq. (18) for N tethers, with hysteresis, minimum dwell and a radial PD on the
    total tension.

    Tether j pulling with tension ``lambda_j`` removes pitch and roll energy at the rate
    ``lambda_j (c_j alpha' - a_j gamma') l / l_j`` (its generalized forces are
    ``Q_alpha = -lambda_j l c_j / l_j`` and ``Q_gamma = +lambda_j l a_j / l_j`` at the
    vertical), so the whole tension goes to the tether whose lever ``w_j = c_j alpha' - a_j gamma'``
    is largest: the one whose attachment opposes the rate, in both planes. With two tethers in
    the orbital plane (c_1 > 0 > c_2) this is Eq. (18): tether 1 while ``alpha' > 0``.

    A switch from the loaded tether k to j needs ``w_j - w_k > band * span`` (``span``: the
    largest distance between two attachment points; for the paper's pair, ``alpha'`` beyond
    ``+-band``) and ``dwell`` (theta) since the last switch. The total is
    ``lam_total + kp (l - l_eq) + kd l'``.

    Parameters
    ----------
    levers : array (N, 2)
        ``(c_j, a_j)`` of each attachment point (nondimensional lengths).
    """

    kind = "tension"
    switching = True  # its switch state is logged: 0 before the first sample, else the loaded tether

    def __init__(self, period, levers, lam_total, l_eq, kp, kd, band, dwell):
        self.period = float(period)
        self.levers = np.asarray(levers, float).reshape(-1, 2)
        self.n = self.levers.shape[0]
        diff = self.levers[:, None, :] - self.levers[None, :, :]
        self.span = float(np.max(np.hypot(diff[..., 0], diff[..., 1])))
        self.lam_total, self.l_eq = float(lam_total), float(l_eq)
        self.kp, self.kd, self.band, self.dwell = float(kp), float(kd), float(band), float(dwell)
        self.reset()

    def reset(self):
        self.switch_state = 0  # 0: not yet decided; j: tether j (1-based) carries the load
        self.switches = 0
        self.last_switch = -math.inf

    def linear_form(self):
        return None

    def total(self, meas):
        return float(self.lam_total + self.kp * (meas.x[2] - self.l_eq) + self.kd * meas.x[5])

    def command(self, meas):
        w = self.levers[:, 0] * meas.x[3] - self.levers[:, 1] * meas.x[4]
        best = int(np.argmax(w))
        if self.switch_state == 0:
            self.switch_state, self.last_switch = best + 1, meas.theta
        elif (w[best] - w[self.switch_state - 1] > self.band * self.span
              and meas.theta - self.last_switch >= self.dwell):
            self.switches += 1
            self.switch_state, self.last_switch = best + 1, meas.theta
        lam = np.zeros(self.n)
        lam[self.switch_state - 1] = self.total(meas)
        return lam


class UserController:
    """A user's own law, in SI, run per sample.

    The wrapped object provides ``inputs`` (signal labels of :mod:`tethercontrol.signals`, read as
    absolute SI values), ``outputs`` (command labels: ``tension_cmd_J_n`` or ``reel_rate_J_m_s``,
    one kind), ``sample_period_s`` (> 0) and is called as ``obj(time_s, values) -> commands``
    (absolute SI, one per output). Tethers it does not command hold their equilibrium command
    ``u_eq``. An optional ``reset()`` is called before each run.
    """

    def __init__(self, obj, kind, period, scaling, in_index, in_scale, out_index, out_scale, u_eq,
                 name):
        self.obj = obj
        self.kind = kind
        self.period = float(period)
        self.scaling = scaling
        self.in_index, self.in_scale = in_index, in_scale
        self.out_index, self.out_scale = out_index, out_scale
        self.u_eq = np.asarray(u_eq, float)
        self.name = name
        self.switches = 0
        self.switch_state = 0

    def reset(self):
        reset = getattr(self.obj, "reset", None)
        if callable(reset):
            reset()

    def linear_form(self):
        return None

    def command(self, meas):
        values = meas.signals[self.in_index] * self.in_scale
        time_s = self.scaling.time_s(meas.theta)
        out = np.asarray(self.obj(time_s, values), float).reshape(-1)
        if out.shape != self.out_index.shape or not np.all(np.isfinite(out)):
            raise SimulationError(
                f"controller {self.name!r} returned {out!r} at t = {time_s:.6g} s; expected "
                f"{self.out_index.size} finite commands")
        u = self.u_eq.copy()
        u[self.out_index] = out / self.out_scale
        return u
