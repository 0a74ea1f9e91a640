"""The controllers: every kind of law the loop runs, each implementing
:class:`~tethercontrol.loop.controller.Controller`.

* :class:`LinearController`: an LTI law on the signal vector (the shipped linear laws,
  python-control systems, numpy gains), run inside the compiled loop;
* :class:`OnOffController`: the paper's Eq. (18) for N tethers, with hysteresis and dwell;
* :class:`ScheduledReelController` and :class:`RuppController`: laws along a length program;
* :class:`UserController`: a user's own object, in SI, run per sample.

What each sees is a :class:`~tethercontrol.loop.controller.Measurement`; nondimensional, as
the interface.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigurationError, SimulationError
from .controller import Measurement, split_total
from .records import LinearForm, Schedule, Switching

__all__ = [
    "LinearController",
    "OnOffController",
    "ScheduledReelController",
    "RuppController",
    "UserController",
]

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

    def switching_form(self) -> Switching:
        """The law as the compiled loop runs it (:func:`tethercontrol.loop.law_kernel.onoff_law`;
        its discrete state comes back through :meth:`set_state`)."""
        return Switching(np.ascontiguousarray(self.levers), np.ones(self.n), self.lam_total,
                         self.l_eq, self.kp, self.kd, self.band * self.span, self.dwell)

    def set_state(self, xc) -> None:
        """The discrete state after a compiled run, ``[loaded tether, last switch, switches]``
        (:func:`tethercontrol.loop.controller.law_state`'s form)."""
        self.switch_state, self.last_switch, self.switches = int(xc[0]), float(xc[1]), int(xc[2])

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


class _PerSampleLaw:
    """Base of the per-sample laws without a discrete state: ``reset`` clears the counters, and
    there is no linear form (the loop calls ``command`` at every sample)."""

    switching = False

    def reset(self):
        self.switch_state = 0
        self.switches = 0

    def linear_form(self):
        return None


class ScheduledReelController(_PerSampleLaw):
    """A reel-rate law along a length program: a common reel rate with gains scheduled on the
    distance, and a differential part that keeps every tether taut with its share (per sample).

    At a sample with distance ``l`` the common gain ``k(l)`` (a row on the signal vector), the
    rest strain of each tether (``s_j = l0_j / l_j``) and the rest roll ``gamma_ref(l)`` of the
    frozen-length rest position are interpolated (linearly in ``log l``) from a table, and::

        u_j = -k_eff l0_j - k(l) . (x - x_ref) - g (e_j - mean(e)),
        x_ref = (alpha_ref, gamma_ref(l), l, 0, 0, -k_eff l, s_j l_j(alpha_ref, gamma_ref, l)),
        e_j = l0_j - s_j l_j(alpha, gamma, l).

    ``-k_eff l0_j`` is Eq. (17) at the rate ``k_eff`` (the case's ``K``, or less where pitch needs
    it), and ``alpha_ref`` is the pitch at which the Coriolis torque of that rate is held,
    ``3 sin(alpha) cos(alpha) = 2 k_eff``. Both start from 0 and reach their values along
    ``(1 - cos(pi theta / ramp)) / 2`` over ``0 <= theta <= ramp``: a short tether is stretched
    by a fraction of a millimetre, and a reel that starts paying out faster than the gravity
    gradient can accelerate the subsatellite (``3 Omega^2 L``) leaves it slack. The gains are
    designed at the full ``k_eff``; during the ramp they are used as they are. The reference
    follows the distance reached, not the clock, so a law that has slowed down does not try to
    catch up later (the distance itself is not fed back: ``x_ref`` holds the measured ``l``).
    The common rate moves pitch through the Coriolis force; ``e_j`` is how far tether j's
    unstretched length is from the one that gives it its rest strain where the subsatellite is
    now (tethers to forward
    attachments are shorter when it pitches forward), and the differential part removes its
    spread at the rate ``g``, so no tether goes slack and none takes the whole load.

    Parameters
    ----------
    period : float
        Sample period (theta).
    log_l : array (M,)
        ``log`` of the table's distances, increasing.
    gains : array (M, 6 + N)
        The common gain at each distance.
    strain_ratio : array (M, N)
        ``l0_j / l_j = 1 / (1 + strain_j)`` of the rest position at the table's distances
        (interpolated as this, not as ``l0``, which is nearly ``l`` and curved in ``log l``).
    gamma_ref : array (M,)
    k_eff, alpha_ref : float
    P : array (N, 3)
        Attachment points (nondimensional).
    sharing_rate : float
        ``g`` (per theta).
    ramp : float
        Start-up time (theta) of the rate and the pitch reference.
    """

    kind = "reel-rate"
    follows_program = True

    def __init__(self, period, log_l, gains, strain_ratio, gamma_ref, k_eff, alpha_ref, P,
                 sharing_rate, ramp, name="scheduled"):
        self.period = float(period)
        self.log_l = np.asarray(log_l, float)
        self.gains = np.asarray(gains, float)
        self.gamma_ref = np.asarray(gamma_ref, float)
        self.P = np.asarray(P, float)
        self.k_eff, self.alpha_ref = float(k_eff), float(alpha_ref)
        self.sharing_rate = float(sharing_rate)
        self.ramp = float(ramp)
        self.name = name
        self.strain_ratio = np.asarray(strain_ratio, float)
        self.reset()

    def _lengths(self, alpha, gamma, ell):
        """Tether lengths ``|r - P_j|`` at pitch ``alpha``, roll ``gamma``, distance ``ell``."""
        r = ell * np.array([math.sin(gamma), -math.cos(alpha) * math.cos(gamma),
                            -math.sin(alpha) * math.cos(gamma)])
        return np.linalg.norm(r[None, :] - self.P, axis=1)

    def schedule_form(self) -> Schedule:
        """The law as the compiled loop runs it
        (:func:`tethercontrol.loop.law_kernel.scheduled_law`)."""
        return Schedule(np.ascontiguousarray(self.log_l), np.ascontiguousarray(self.gains),
                        np.ascontiguousarray(self.strain_ratio),
                        np.ascontiguousarray(self.gamma_ref), np.ascontiguousarray(self.P),
                        self.k_eff, self.sharing_rate, self.ramp)

    def schedule_error(self, ell) -> SimulationError:
        """The error of a distance ``ell`` outside the gain schedule."""
        lo, hi = self.log_l[0], self.log_l[-1]
        # shorter in a deployment, longer in a retrieval
        against = (math.log(ell) < lo) == (self.k_eff < 0)
        return SimulationError(
            f"controller {self.name!r}: the distance left its gain schedule "
            f"(l = {ell:.6g}, schedule {math.exp(lo):.6g} to {math.exp(hi):.6g} in units of the "
            "case's length); "
            + ("it moved against the program: the law has lost the subsatellite (a tether "
               "too short for the law to hold)" if against else
               "widen parameters.schedule_length_ratio"))

    def _at(self, ell):
        """The table at distance ``ell``: ``(k, s, gamma_ref)``."""
        x = math.log(ell)
        lo, hi = self.log_l[0], self.log_l[-1]
        if not lo - 1e-12 <= x <= hi + 1e-12:
            raise self.schedule_error(ell)
        k = int(min(max(np.searchsorted(self.log_l, x) - 1, 0), self.log_l.size - 2))
        w = (x - self.log_l[k]) / (self.log_l[k + 1] - self.log_l[k])
        mix = lambda a: (1.0 - w) * a[k] + w * a[k + 1]  # noqa: E731
        return mix(self.gains), mix(self.strain_ratio), float(mix(self.gamma_ref))

    def reference_rate(self, theta):
        """``(k, alpha_ref)`` at ``theta``, through the start-up ramp."""
        f = 1.0 if theta >= self.ramp else 0.5 * (1.0 - math.cos(math.pi * theta / self.ramp))
        k = f * self.k_eff
        return k, math.copysign(0.5 * math.asin(min(1.0, abs(k) / 0.75)), self.k_eff)

    def command(self, meas):
        x = meas.x
        alpha, gamma, ell = float(x[0]), float(x[1]), float(x[2])
        k_now, a_ref = self.reference_rate(meas.theta)
        k, s, g_ref = self._at(ell)
        l0 = x[6:]
        ref = np.concatenate([[a_ref, g_ref, ell, 0.0, 0.0, -k_now * ell],
                              s * self._lengths(a_ref, g_ref, ell)])
        e = l0 - s * self._lengths(alpha, gamma, ell)
        return -k_now * l0 - float(k @ (x - ref)) - self.sharing_rate * (e - np.mean(e))


class RuppController(_PerSampleLaw):
    """Rupp's tension law along a length program (the classic single-tether baseline).

    The total tension tracks a commanded distance ``l_c(theta) = l_c0 exp(-K theta)`` (Eq. 17)::

        lambda = 3 l_c + k_p (l - l_c) + k_d (l' - l_c'),   l_c' = -K l_c,

    shared equally by the N tethers' servos: ``3 l_c`` is the static tension (gravity gradient),
    and the PD (``k_p = 3 + w_r^2``, ``k_d = 2 zeta_r w_r``) holds the distance on the program. It
    has no pitch feedback, and a tension, which acts along the tether, cannot oppose the Coriolis
    torque of the retrieval: it is the baseline against which ``retrieval-lqr`` is measured.
    """

    kind = "tension"
    follows_program = True

    def __init__(self, period, n, rate_constant, l_c0, kp, kd, name="rupp"):
        self.period = float(period)
        self.n = int(n)
        self.K, self.l_c0 = float(rate_constant), float(l_c0)
        self.kp, self.kd = float(kp), float(kd)
        self.name = name
        self.reset()

    def command(self, meas):
        l_c = self.l_c0 * math.exp(-self.K * meas.theta)
        total = 3.0 * l_c + self.kp * (meas.x[2] - l_c) + self.kd * (meas.x[5] + self.K * l_c)
        return np.full(self.n, total / self.n)


class UserController:
    """A user's own law, in SI, run per sample.

    The wrapped object provides ``inputs`` (signal labels of :mod:`tethercontrol.problem.signals`, read as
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
