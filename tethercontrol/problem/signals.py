"""The signals of the loop: what a controller may read and what it may command, by name.

A controller reads the *signal vector* (nondimensional, in this order)::

    s = [alpha, gamma, l, alpha', gamma', l', l0_1 .. l0_N, tension_1 .. tension_N]

(angles in rad, lengths in ``L_ref``, rates per radian of orbit angle, tensions in
``m Omega^2 L_ref``). Its SI names are the state and output labels of
``tethercontrol.linearize(..., units="si")``: ``alpha_rad``, ``gamma_rad``, ``length_m``,
``alpha_rate_rad_s``, ``gamma_rate_rad_s``, ``length_rate_m_s``, ``unstretched_J_m`` and
``tension_J_n`` (J from 1). The commands are named as that model's inputs: ``tension_cmd_J_n``
(tension servos) or ``reel_rate_J_m_s`` (reels). The nondimensional names are those of
``linearize(..., units="nondimensional")``.

This module is the one table of those names and of their SI scale factors.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError
from .scaling import Scaling

__all__ = [
    "state_labels",
    "output_labels",
    "command_labels",
    "signal_labels",
    "signal_scales",
    "command_scale",
    "signal_index",
    "command_index",
]

#: actuator kinds and the SI label of their command to tether J
COMMAND_LABELS = {"tension": "tension_cmd_{j}_n", "reel-rate": "reel_rate_{j}_m_s"}
COMMAND_LABELS_ND = {"tension": "tension_cmd_{j}", "reel-rate": "reel_rate_{j}"}


def state_labels(n_reels: int, units: str = "si") -> list[str]:
    """Labels of the linear model's states (``n_reels`` unstretched lengths for a reel model)."""
    if units == "si":
        return (["alpha_rad", "gamma_rad", "length_m", "alpha_rate_rad_s", "gamma_rate_rad_s",
                 "length_rate_m_s"] + [f"unstretched_{j}_m" for j in range(1, n_reels + 1)])
    return (["alpha", "gamma", "l", "alpha_dtheta", "gamma_dtheta", "l_dtheta"]
            + [f"l0_{j}" for j in range(1, n_reels + 1)])


def output_labels(n: int, units: str = "si") -> list[str]:
    """Labels of the linear model's outputs: attitude, distance and the ``n`` tensions."""
    if units == "si":
        return ["alpha_rad", "gamma_rad", "length_m"] + [f"tension_{j}_n" for j in range(1, n + 1)]
    return ["alpha", "gamma", "l"] + [f"tension_{j}" for j in range(1, n + 1)]


def command_labels(kind: str | None, n: int, units: str = "si") -> list[str]:
    """Labels of the ``n`` commands of an actuator ``kind`` (none for ``None``)."""
    if kind is None:
        return []
    table = COMMAND_LABELS if units == "si" else COMMAND_LABELS_ND
    return [table[kind].format(j=j) for j in range(1, n + 1)]


def signal_labels(n: int, units: str = "si") -> list[str]:
    """The names of the signal vector's entries, in order."""
    return state_labels(n, units) + output_labels(n, units)[3:]


def signal_scales(scaling: Scaling, n: int) -> np.ndarray:
    """SI value per nondimensional unit of each signal (``s_si = scale * s``)."""
    L, LW, F = scaling.length_m(1.0), scaling.length_rate_m_s(1.0), scaling.force_n(1.0)
    W = scaling.angle_rate_rad_s(1.0)
    return np.array([1.0, 1.0, L, W, W, LW] + [L] * n + [F] * n)


def command_scale(scaling: Scaling, kind: str) -> float:
    """SI value per nondimensional unit of a command of actuator ``kind``."""
    if kind == "tension":
        return scaling.force_n(1.0)
    return scaling.length_rate_m_s(1.0)


def signal_index(labels, n: int, units: str = "si", what: str = "controller input") -> np.ndarray:
    """Indices into the signal vector of ``labels``; unknown labels are a ConfigurationError
    that names them and lists the allowed ones. Besides the signal vector's own names, the
    linear model's output labels ``alpha_rad``, ``gamma_rad`` and ``length_m`` are allowed (the
    same signals as the states)."""
    table = {name: i for i, name in enumerate(signal_labels(n, units))}
    unknown = [str(lab) for lab in labels if lab not in table]
    if unknown:
        raise ConfigurationError(
            f"unknown {what} label{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))};"
            f" allowed: {', '.join(table)}")
    return np.array([table[lab] for lab in labels], dtype=np.int64)


def command_index(labels, n: int, units: str = "si") -> tuple[str, np.ndarray]:
    """``(kind, tether indices)`` of command ``labels`` (all of one actuator kind)."""
    kinds = {}
    for kind in COMMAND_LABELS:
        for j, lab in enumerate(command_labels(kind, n, units)):
            kinds[lab] = (kind, j)
    unknown = [str(lab) for lab in labels if lab not in kinds]
    if unknown:
        allowed = command_labels("tension", n, units) + command_labels("reel-rate", n, units)
        raise ConfigurationError(
            f"unknown controller output label{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}; allowed: {', '.join(allowed)}")
    found = {kinds[lab][0] for lab in labels}
    if len(found) != 1:
        raise ConfigurationError(
            f"controller outputs {list(labels)} mix tension and reel-rate commands; one kind only")
    idx = [kinds[lab][1] for lab in labels]
    if len(set(idx)) != len(idx):
        raise ConfigurationError(f"controller outputs {list(labels)} name a tether twice")
    return found.pop(), np.array(idx, dtype=np.int64)
