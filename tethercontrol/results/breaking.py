"""The tethers' breaking strain as the runs watch it: the integrator's strain watch, and the
error for a tether that reached its breaking strain."""

from __future__ import annotations

import numpy as np

from ..errors import TetherBroke
from ..integrate.integrator import ON_BREAK_CUT, ON_BREAK_STOP, no_watch

__all__ = ["broken_error", "check_strain", "strain_watch"]


def check_strain(theta, strain, limit) -> None:
    """Raise :class:`TetherBroke` at the first sample where a tether's strain reaches its breaking
    strain ``limit`` (``theta``: (M,) orbit angles, ``strain``: (M, N))."""
    over = np.asarray(strain) >= np.asarray(limit)
    if not over.any():
        return
    i = int(np.argmax(over.any(axis=1)))
    j = int(np.argmax(over[i]))
    raise TetherBroke(j, float(np.asarray(theta)[i]), float(strain[i, j]), float(limit[j]))


def strain_watch(prob):
    """The compiled integrator's strain watch for ``prob`` (``peak`` of
    :func:`tethercontrol.integrate.integrator.integrate`: largest strain, angle of the first breach,
    breaking strain; per tether), or :func:`~tethercontrol.integrate.integrator.no_watch` where
    the strain is not checked."""
    if prob.strain_limit is None:
        return no_watch()
    n = prob.n_tethers
    on_break = np.where(prob.cut_on_break, ON_BREAK_CUT, ON_BREAK_STOP)
    return np.vstack([np.full(n, -np.inf), np.full(n, np.nan), prob.strain_limit.astype(float),
                      on_break])


def broken_error(peak) -> TetherBroke:
    """The error for a strain watch that stopped the integrator: the first tether to break (of
    those whose break stops the run)."""
    stops = np.where(peak[3] == ON_BREAK_STOP, peak[1], np.nan)
    j = int(np.nanargmin(stops))
    return TetherBroke(j, float(peak[1, j]), float(peak[0, j]), float(peak[2, j]))
