"""What a closed-loop run hands back, and the pieces every loop path shares to make it.

:class:`LoopOutput` is one result type for the four run paths (the compiled linear loop, the
compiled EKF loop, the Python loop and the continuous-time loop); the helpers turn the loop's
own arrays into it: the actuators' SI columns, the servos' deployed lengths, and the error a
compiled loop's status code stands for.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import EstimateDiverged, SimulationError
from ..integrate import integrator
from ..model import beads, plant
from ..model.tension import servo_reel_lengths
from ..results.breaking import broken_error
from . import law_kernel, linear_kernel

__all__ = ["LoopOutput", "actuator_columns", "initial_tensions", "length_travel",
           "raise_for_status", "servo_outputs"]

#: ``st[STATUS]`` of the EKF loop beside the linear loop's: the filter's mean could not be
#: integrated (:mod:`tethercontrol.loop.ekf_kernel`'s code, repeated here so that this module
#: does not import the EKF kernel)
STATUS_ESTIMATE_FAILED = -2


@dataclass
class LoopOutput:
    """What a closed-loop path returns (nondimensional states and tensions; ``extra`` in SI)."""

    Y: np.ndarray
    lam: np.ndarray
    strain: np.ndarray
    events: tuple
    nfev: int
    nsteps: int | None
    samples: int
    extra: dict = field(default_factory=dict)
    travel: np.ndarray | None = None
    trace: dict | None = None
    #: (alpha, alpha', their 1-sigma, gamma, gamma', their 1-sigma) at the output points
    estimate: np.ndarray | None = None
    #: the unstretched lengths deployed (N columns), where they are not the states' (servos)
    unstretched: np.ndarray | None = None
    method: str = "compiled"
    #: the orbit angles at which the run's tether cuts took effect (in the order of the cuts)
    cuts: list = field(default_factory=list)
    #: the tethers that broke and were cut there (``on_break = "cut"``), as
    #: :data:`~tethercontrol.loop.reconfigure.Cut` records at their breaking angles, in order
    breaks: list = field(default_factory=list)


def actuator_columns(prob, kind, cmd, delivered):
    """The SI columns of the commanded and delivered actuator values."""
    sc = prob.scaling
    out = {}
    for j in range(prob.n_tethers):
        if kind == "tension":
            out[f"tension_cmd_{j + 1}_n"] = sc.force_n(cmd[:, j])
        else:
            out[f"reel_rate_cmd_{j + 1}_m_s"] = sc.length_rate_m_s(cmd[:, j])
            out[f"reel_rate_{j + 1}_m_s"] = sc.length_rate_m_s(delivered[:, j])
    return out


def initial_tensions(prob, act):
    """The tensions at the orbiter in the initial state with the actuator table ``act``."""
    lam0, _ = plant.tensions_and_strains(np.zeros(1), prob.y0[None], prob.model, act)
    return lam0[0].copy()


def length_travel(lengths):
    """The reel travel along sampled unstretched lengths (samples x N): their total variation,
    per tether (``L_ref``). Where the lengths move between the samples faster than they show
    (a winch's tension drive), it is a lower bound that finer output points bring up."""
    return np.sum(np.abs(np.diff(lengths, axis=0)), axis=0)


def servo_outputs(prob, Y, lam, t_eval=None, cuts=()):
    """Servo-held tethers: strain from the tension, and the unstretched length deployed.

    Returns ``(Y, strain, unstretched)``. A massless tether's reel length is the one that
    carries its tension, written into the output states. A beaded tether's states are left
    alone (its interior segments keep the start's length, which the output tensions need): its
    deployed length, the first segment's unstretched length plus the interior segments', comes
    back in ``unstretched`` (N columns). ``cuts``: ``(theta, tether)`` pairs of the tethers cut
    (at the output points ``t_eval``): from then on a cut tether's servo no longer turns its
    reel, whose length stays what it was at the cut."""
    Y = Y.copy()
    n = prob.n_tethers
    reel = servo_reel_lengths(Y[:, :3], prob.P, lam, prob.delta)
    unstretched = reel.copy()
    for j in range(n):
        nj = int(prob.model[j]["beads"])
        if nj == 0:
            Y[:, 6 + j] = reel[:, j]
            continue
        nodes = beads.bead_positions(Y, prob.model, j)
        first = np.linalg.norm(nodes[:, 1] - prob.P[j], axis=1)
        unstretched[:, j] = first / (1.0 + lam[:, j] / prob.delta[j]) + nj * Y[:, 6 + j] / (nj + 1)
    for theta, j in cuts:
        after = t_eval > theta
        if after.any() and not after.all():
            held = unstretched[np.argmax(after) - 1, j]
            unstretched[after, j] = held
            if int(prob.model[j]["beads"]) == 0:
                Y[after, 6 + j] = held
    return Y, lam / prob.delta, unstretched


def raise_for_status(st, peak, controller):
    """The error a compiled loop's status (``st``: :mod:`tethercontrol.loop.linear_kernel`'s
    state) stands for, if any."""
    status = int(st[linear_kernel.STATUS])
    theta = st[linear_kernel.T]
    if status == integrator.STATUS_OK:
        return
    if status == integrator.STATUS_BROKEN:
        raise broken_error(peak)
    if status == STATUS_ESTIMATE_FAILED:
        raise EstimateDiverged(theta)
    if status == law_kernel.STATUS_OFF_SCHEDULE:
        raise controller.schedule_error(float(st[linear_kernel.LAW_VALUE]))
    if status == law_kernel.STATUS_BAD_COMMAND:
        raise SimulationError(f"controller {controller.name!r} returned a non-finite command "
                              f"at theta={theta:.6g}")
    raise SimulationError(f"closed-loop integration failed at theta={theta:.6g} rad: "
                          f"{integrator.STATUS_MESSAGES[status]}")


def concatenate_events(pieces) -> tuple:
    """The events of a run's calls, ``[(theta, tether, direction), ...]``, as one triple."""
    if not pieces:
        return np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64)
    ev = tuple(np.concatenate([e[q] for e in pieces]) for q in range(3))
    return ev[0].astype(float), ev[1].astype(np.int64), ev[2].astype(np.int64)
