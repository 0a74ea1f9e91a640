"""A tether cut in the loop: what the actuator table and the controller become.

From a cut on, tether ``j`` carries no tension: its row of the actuator table becomes an ideal
tension servo delivering zero with no lag (:func:`tethercontrol.model.records.cut_tether`),
which the core already treats as a tether with no slack/taut events and no strain to watch; a
tether with mass then parts at its first segment, at the orbiter, and its beads hang on from the
subsatellite. Whatever the
loop's actuator is, nothing it writes later brings the tension back: a reel writes only its
rate columns, and a tension servo's targets are multiplied by the loop's ``live`` mask.

The law carries on with the tethers that remain: a controller designed for the case without
the cut tethers (the ``runs`` layer designs it) is embedded into the loop's ``N`` tethers
(:class:`Reduced`): it reads the remaining tethers' signals and commands nothing to the cut
ones. A linear law stays linear (its matrices embedded, and a periodic reference's rows with
them), and the on-off law switching (the cut tethers out of its choice), so both keep running
compiled; its loaded tether is reported in the loop's numbering.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..integrate.integrator import ON_BREAK_DONE, ON_BREAK_PENDING
from .controller import Measurement, Wrapped
from .controllers import LinearController
from .records import Switching
from .reference import PeriodicReference

__all__ = ["Cut", "Reduced", "embed_linear", "signal_selection", "take_breaks"]

#: A cut in a run: the orbit angle ``theta`` from which tether ``tether`` (from 0) is cut, and
#: the ``controller`` the loop runs from then on (None in open loop).
Cut = namedtuple("Cut", ["theta", "tether", "controller"])


def take_breaks(peak, rebind, cut: set) -> list:
    """The tethers the integrator cut where they broke since the last call (the strain watch
    ``peak``'s row 3, :func:`tethercontrol.integrate.integrator.integrate`), as :data:`Cut`
    records at their breaking angles, in order, with ``rebind``'s controller for the tethers
    that remain after them all (bound once; None without ``rebind``: at a run's end, or in open
    loop); marks them taken and adds them to ``cut``, the set of tethers cut so far."""
    pending = sorted((j for j in range(peak.shape[1]) if peak[3, j] == ON_BREAK_PENDING),
                     key=lambda j: peak[1, j])
    if not pending:
        return []
    for j in pending:
        peak[3, j] = ON_BREAK_DONE
        cut.add(j)
    keep = [k for k in range(peak.shape[1]) if k not in cut]
    controller = None if rebind is None else rebind(keep)
    return [Cut(float(peak[1, j]), j, controller) for j in pending]


def signal_selection(keep, n) -> np.ndarray:
    """The matrix that takes the ``N``-tether signal vector ``[q (6), l0 (N), lambda (N)]`` to
    the one of the tethers ``keep`` (indices from 0, in order)."""
    keep = list(keep)
    m = len(keep)
    sel = np.zeros((6 + 2 * m, 6 + 2 * n))
    sel[:6, :6] = np.eye(6)
    for a, j in enumerate(keep):
        sel[6 + a, 6 + j] = 1.0
        sel[6 + m + a, 6 + n + j] = 1.0
    return sel


def embed_linear(inner: LinearController, keep, n) -> LinearController:
    """A linear controller of the tethers ``keep`` as one of all ``n``: it reads their signals
    and commands zero to the others (a tension servo's target, or a reel's rate)."""
    sel = signal_selection(keep, n)
    keep = list(keep)
    C = np.zeros((n, inner.C.shape[1]))
    D = np.zeros((n, inner.D.shape[1]))
    u_eq = np.zeros(n)
    C[keep], D[keep], u_eq[keep] = inner.C, inner.D, inner.u_eq
    return LinearController(inner.kind, inner.period, inner.A, inner.B, C, D, inner.M @ sel,
                            sel.T @ inner.s_eq, u_eq, split=inner.split, name=inner.name,
                            system=inner.system)


class Reduced(Wrapped):
    """A controller of the tethers ``keep`` run on all ``n`` (see the module docstring): its
    measurement cut down to them, its commands to the others zero."""

    def __init__(self, inner, keep, n):
        super().__init__(inner)
        self.keep = list(keep)
        self.n = int(n)
        self.switching = getattr(inner, "switching", False)
        # a linear law, or one about a periodic reference: its matrices (and the reference's
        # rows) embedded, so that it keeps running compiled
        about = inner if isinstance(inner, PeriodicReference) else None
        base = inner if about is None else inner.inner
        self._linear = (embed_linear(base, self.keep, self.n)
                        if isinstance(base, LinearController) and inner.linear_form() is not None
                        else None)
        self._reference = None
        if about is not None and self._linear is not None:
            sel = signal_selection(self.keep, self.n)
            self._reference = dict(ref_theta=about.grid,
                                   ref_shift=np.ascontiguousarray(sel.T @ about.shift),
                                   ref_feed=about.kind == "tension")

    @property
    def switch_state(self) -> int:
        s = self.inner.switch_state
        return self.keep[s - 1] + 1 if s else 0

    def linear_form(self):
        if self._linear is None:
            return None
        form = self._linear.linear_form()
        return form if self._reference is None else form._replace(**self._reference)

    def __getattr__(self, name):
        # the switching law's compiled form and state, where the inner law has them
        if name in ("switching_form", "set_state") and hasattr(self.inner, name):
            return getattr(self, f"_{name}")
        raise AttributeError(name)

    def _switching_form(self) -> Switching:
        sw = self.inner.switching_form()
        levers = np.zeros((self.n, 2))
        live = np.zeros(self.n)
        levers[self.keep], live[self.keep] = sw.levers, 1.0
        return sw._replace(levers=levers, live=live)

    def _set_state(self, xc) -> None:
        xc = np.array(xc, float)
        xc[0] = self.keep.index(int(xc[0]) - 1) + 1 if xc[0] else 0.0
        self.inner.set_state(xc)

    def command(self, meas: Measurement) -> np.ndarray:
        n, keep = self.n, self.keep
        x = np.concatenate([meas.x[:6], meas.x[6:6 + n][keep]])
        u = np.asarray(self.inner.command(Measurement(meas.theta, x, meas.tension[keep])), float)
        out = np.zeros(n)
        out[keep] = u
        return out
