"""The controller interface: what the loop asks of every controller, and what it gives it.

Every controller kind of the package (:mod:`tethercontrol.loop.controllers`: the linear laws,
the paper's on-off law, the scheduled retrieval law, Rupp's law, a user's own object, and the
model-predictive laws) implements :class:`Controller`; ``tests/test_loop.py`` checks each
against it. Everything here is nondimensional: time is the orbit angle ``theta``, lengths are in
``L_ref``, tensions in ``m Omega^2 L_ref``.

What a controller sees at a sample is a :class:`Measurement`: the signal vector of
:mod:`tethercontrol.problem.signals` (the truth, or the estimate and the sensor readings when an
estimator is in the loop).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..model.transforms import spherical_state
from .records import (
    LAW_LINEAR,
    LAW_SCHEDULED,
    LAW_SWITCHING,
    LawForm,
    LinearForm,
    Schedule,
    Switching,
)

__all__ = ["Controller", "Measurement", "law_form", "law_state", "measure", "split_total", "Wrapped"]


@dataclass
class Measurement:
    """What a controller sees at a sample: time and the signal vector, nondimensional.

    ``x`` is ``[alpha, gamma, l, alpha', gamma', l', l0_1..l0_N]`` and ``tension`` the N
    tensions (the true ones, or the sensor readings when an estimator is in the loop).
    """

    theta: float
    x: np.ndarray
    tension: np.ndarray

    @property
    def signals(self) -> np.ndarray:
        """The signal vector ``[x, tension]``."""
        return np.concatenate([self.x, self.tension])


@runtime_checkable
class Controller(Protocol):
    """The interface the loops call.

    Attributes
    ----------
    kind : {"tension", "reel-rate"}
        The actuators its commands are for.
    period : float
        Sample period in orbit angle (``Omega T``); 0 for a continuous-time law.
    switches : int
        Discrete switches so far (0 for continuous laws).
    switch_state : int
        The current discrete state (0 for continuous laws).
    """

    kind: str
    period: float
    switches: int
    switch_state: int

    def reset(self) -> None:
        """Called once before a run (the loop may run a controller object more than once)."""

    def command(self, meas: Measurement) -> np.ndarray:
        """Absolute commands for all N tethers at a sample: tensions or reel rates
        ``dl0/dtheta``; the actuator then applies its limits.

        Parameters
        ----------
        meas : Measurement
            What the controller sees at this sample.

        Returns
        -------
        ndarray, shape (N,)
        """

    def linear_form(self) -> LinearForm | None:
        """The law's :data:`~tethercontrol.loop.records.LinearForm` if it is linear (it then runs
        inside the compiled loop, with no Python per sample), or None (the loop calls
        :meth:`command` at every sample, unless the law has a ``schedule_form()``: below)."""


class Wrapped:
    """Base of a law that wraps another (``inner``): its kind, period and name, its switch
    counts, ``reset`` and no linear form of its own (a subclass that has one says so). The
    wrapper changes what the inner law sees or commands in its ``command``."""

    switching = False

    def __init__(self, inner):
        self.inner = inner
        self.kind, self.period = inner.kind, inner.period
        self.name = getattr(inner, "name", "controller")

    @property
    def switches(self) -> int:
        return self.inner.switches

    @property
    def switch_state(self) -> int:
        return self.inner.switch_state

    def reset(self) -> None:
        self.inner.reset()

    def linear_form(self):
        return None


def law_form(controller, n: int) -> LawForm | None:
    """The law of ``controller`` (for ``n`` tethers) as a compiled loop runs it, or None if it
    runs in Python at every sample: its :meth:`Controller.linear_form`, the
    :data:`~tethercontrol.loop.records.Schedule` of a law that has a ``schedule_form()`` (the
    scheduled reel law of ``retrieval-lqr``), or the
    :data:`~tethercontrol.loop.records.Switching` of one that has a ``switching_form()`` (the
    on-off law)."""
    if controller is None:
        return None
    z2 = np.zeros((0, 0))
    empty = (LinearForm(z2, np.zeros((0, 0)), np.zeros((n, 0)), np.zeros((n, 0)), z2,
                        np.zeros(0), np.zeros(n), False),
             Schedule(np.zeros(0), np.zeros((0, 6 + n)), np.zeros((0, n)), np.zeros(0),
                      np.zeros((0, 3)), 0.0, 0.0, 0.0),
             Switching(np.zeros((n, 2)), np.ones(n), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    linear = controller.linear_form()
    if linear is not None:
        return LawForm(LAW_LINEAR, linear, empty[1], empty[2])
    schedule = getattr(controller, "schedule_form", None)
    if schedule is not None:
        return LawForm(LAW_SCHEDULED, empty[0], schedule(), empty[2])
    switching = getattr(controller, "switching_form", None)
    if switching is not None:
        return LawForm(LAW_SWITCHING, empty[0], empty[1], switching())
    return None


def law_state(law: LawForm) -> np.ndarray:
    """A compiled law's controller state at the start of a run: the linear law's (zeros), none
    for the schedule, and the switching law's ``[0, -inf, 0]`` (no tether loaded yet)."""
    if law.kind == LAW_SWITCHING:
        return np.array([0.0, -np.inf, 0.0])
    return np.zeros(law.linear.A.shape[0])


def measure(theta, y, lam, l0=None) -> Measurement:
    """The Cartesian state ``y`` and tensions ``lam`` as a :class:`Measurement`; ``l0``
    overrides the unstretched lengths (the reel lengths of servo-held tethers). A beaded
    plant's state (:mod:`tethercontrol.model.beads`) is read up to its unstretched lengths: a
    law sees what it would see of a massless tether."""
    lam = np.asarray(lam, float)
    reel = y[6:6 + lam.size] if l0 is None else l0
    q = spherical_state(np.ascontiguousarray(y[:6], dtype=float))
    return Measurement(theta, np.concatenate([q, reel]), lam)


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
