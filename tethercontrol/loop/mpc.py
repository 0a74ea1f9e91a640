"""The model-predictive laws' loop part: one quadratic program a sample, solved by OSQP.

At each sample, on the controllable modes ``z`` of the law's sampled (zero-order-hold) linear
model (:mod:`tethercontrol.design.mpc` builds it), over ``N`` samples::

    min   sum_{k<N} (z_k' Q z_k + u_k' R u_k) + z_N' S z_N + w sum_k (|s_k|^2 + sum(s_k))
    s.t.  z_0 = z(now),   z_{k+1} = Ad z_k + Bd u_k,
          u_lo <= u_k <= u_hi,   |u_k - u_{k-1}| <= du   (u_{-1}: the last command)   hard,
          y_lo - s_k <= Cy z_k <= y_hi + s_k,   s_k >= 0,   k = 1..N                    soft,

with ``u`` the commands' deviation from the equilibrium's. The input bounds are the actuator's
(hard: a command within them always exists, the last one held, so the program is always
feasible); the bounds on outputs (the tensions of reeled tethers, their strain) are softened by
the slack ``s`` with the weight ``w``: where no command can keep them, the program gives the
least violation instead of failing, and the law counts the samples. The matrices are built once
(:class:`ConstrainedQP`); a sample changes only the bounds of ``z_0`` and ``u_0``, and OSQP
starts from the last solution. Should OSQP stop short of its tolerances, the law takes the
unconstrained gain's command, limited to the input bounds and step, and counts that too; a
solution OSQP marks "solved inaccurate" is used, limited likewise (a solved program's command
meets them to its tolerance already), and counted.
"""

from __future__ import annotations

import time

import numpy as np
import osqp
from scipy import sparse

from ..errors import SimulationError

__all__ = ["ConstrainedQP", "MpcController", "merged_stats"]

#: what OSQP is asked for: its tolerances on the scaled problem, and polishing of the active set
OSQP_SETTINGS = dict(eps_abs=1e-6, eps_rel=1e-6, max_iter=20000, polishing=True, verbose=False,
                     warm_starting=True)
#: OSQP's stand-in for an infinite bound
_BIG = 1e30
#: a slack above this (relative to the output's scale) counts as a softened constraint
SOFT_TOL = 1e-6


def _finite(v):
    return np.clip(np.asarray(v, float), -_BIG, _BIG)


class ConstrainedQP:
    """The program of the module docstring for the model ``(Ad, Bd)``, weights ``(Q, R, S)``,
    horizon ``N``, input bounds ``u_lo, u_hi`` and step ``du`` (inf: none), outputs ``Cy`` with
    bounds ``y_lo, y_hi`` (``y_scale``: their size, for the slack's weight ``w``)."""

    def __init__(self, Ad, Bd, Q, R, S, N, u_lo, u_hi, du, Cy, y_lo, y_hi, y_scale, w):
        self.nz, self.nu = Bd.shape
        self.ny = Cy.shape[0]
        self.N = int(N)
        nz, nu, ny, N = self.nz, self.nu, self.ny, self.N
        self.iz, self.iu = 0, nz * (N + 1)  # where the z's and the u's start
        self.i_s = self.iu + nu * N
        n_var = self.i_s + ny * N
        ys = np.tile(np.asarray(y_scale, float), N)
        self.ys = ys
        P = sparse.block_diag([sparse.kron(sparse.eye(N), Q), S, sparse.kron(sparse.eye(N), R),
                               sparse.diags(w / ys**2) if ny else sparse.csc_matrix((0, 0))],
                              format="csc")
        q = np.zeros(n_var)
        q[self.i_s:] = 0.5 * w / ys  # (OSQP minimizes x'Px / 2 + q'x: the objective halved)
        rows, lo, hi = self._constraints(Ad, Bd, u_lo, u_hi, du, Cy, y_lo, y_hi)
        A = sparse.vstack(rows, format="csc")
        self.l, self.u = _finite(np.concatenate(lo)), _finite(np.concatenate(hi))
        self.u_lo, self.u_hi, self.du = np.asarray(u_lo, float), np.asarray(u_hi, float), du
        self.solver = osqp.OSQP()
        self.solver.setup(sparse.triu(P, format="csc"), q, A, self.l, self.u, **OSQP_SETTINGS)

    def _constraints(self, Ad, Bd, u_lo, u_hi, du, Cy, y_lo, y_hi):
        nz, nu, ny, N = self.nz, self.nu, self.ny, self.N
        n_var = self.i_s + ny * N

        def block(r, parts):
            m = sparse.lil_matrix((r, n_var))
            for col, mat in parts:
                m[:, col:col + mat.shape[1]] = mat
            return m

        rows, lo, hi = [], [], []
        # z_0 = z(now): bounds set at each sample
        rows.append(block(nz, [(0, np.eye(nz))]))
        lo.append(np.zeros(nz))
        hi.append(np.zeros(nz))
        for k in range(N):  # Ad z_k + Bd u_k - z_{k+1} = 0
            rows.append(block(nz, [(k * nz, Ad), (self.iu + k * nu, Bd),
                                   ((k + 1) * nz, -np.eye(nz))]))
            lo.append(np.zeros(nz))
            hi.append(np.zeros(nz))
        rows.append(block(nu * N, [(self.iu, np.eye(nu * N))]))  # the input box
        lo.append(np.tile(u_lo, N))
        hi.append(np.tile(u_hi, N))
        self.i_rate = sum(r.shape[0] for r in rows)
        if np.isfinite(du).all():
            diff = np.eye(nu * N) - np.eye(nu * N, k=-nu)  # u_k - u_{k-1}; u_{-1} in the bounds
            rows.append(block(nu * N, [(self.iu, diff)]))
            lo.append(np.full(nu * N, -1.0) * np.tile(du, N))
            hi.append(np.tile(du, N))
        self.has_rate = np.isfinite(du).all()
        if ny:  # y_lo <= Cy z_k + s_k and Cy z_k - s_k <= y_hi, k = 1..N; s >= 0
            for k in range(1, N + 1):
                s_col = self.i_s + (k - 1) * ny
                rows.append(block(ny, [(k * nz, Cy), (s_col, np.eye(ny))]))
                lo.append(np.asarray(y_lo, float))
                hi.append(np.full(ny, np.inf))
                rows.append(block(ny, [(k * nz, Cy), (s_col, -np.eye(ny))]))
                lo.append(np.full(ny, -np.inf))
                hi.append(np.asarray(y_hi, float))
            rows.append(block(ny * N, [(self.i_s, np.eye(ny * N))]))
            lo.append(np.zeros(ny * N))
            hi.append(np.full(ny * N, np.inf))
        return rows, lo, hi

    def solve(self, z0, u_prev):
        """``(u_0, status, slack, seconds)`` from the state ``z0`` and the last command's
        deviation ``u_prev``; ``u_0`` is None where OSQP did not reach its tolerances."""
        nz, nu = self.nz, self.nu
        self.l[:nz] = self.u[:nz] = z0
        if self.has_rate:
            r = self.i_rate
            self.l[r:r + nu] = u_prev - self.du
            self.u[r:r + nu] = u_prev + self.du
        self.solver.update(l=self.l, u=self.u)
        start = time.perf_counter()
        res = self.solver.solve(raise_error=False)  # (a failed solve: the fallback)
        seconds = time.perf_counter() - start
        status = res.info.status
        if status not in ("solved", "solved inaccurate") or res.x is None:
            return None, status, 0.0, seconds
        x = res.x
        slack = float(np.max(x[self.i_s:] / self.ys)) if self.ny else 0.0  # (relative)
        return x[self.iu:self.iu + nu].copy(), status, slack, seconds


class MpcController:
    """The loop part of a model-predictive law (:class:`~tethercontrol.loop.controller.Controller`):
    the deviation ``x = s[:nx] - s_eq[:nx]`` of the signal vector, ``z = Pc x``, the program's
    first command ``u_eq + u_0``. ``K`` (on ``z``) is the unconstrained gain it falls back on.
    Per sample it runs in Python; :meth:`stats` says what the run cost and what bound."""

    switching = False
    switches = 0
    switch_state = 0

    def __init__(self, kind, period, qp, Pc, s_eq, u_eq, K, name, system=None):
        self.kind, self.period, self.name, self.system = kind, float(period), name, system
        self.qp, self.Pc, self.K = qp, np.asarray(Pc, float), np.asarray(K, float)
        self.s_eq, self.u_eq = np.asarray(s_eq, float), np.asarray(u_eq, float)
        self.nx = self.Pc.shape[1]
        self.reset()

    def reset(self):
        self.u_prev = np.zeros(self.u_eq.size)
        self._times, self._soft, self._bound, self._rate = [], 0, 0, 0
        self.max_slack, self.fallbacks, self.inaccurate = 0.0, 0, 0

    def linear_form(self):
        return None

    def command(self, meas):
        z = self.Pc @ (meas.signals[:self.nx] - self.s_eq[:self.nx])
        u, status, slack, seconds = self.qp.solve(z, self.u_prev)
        self._times.append(seconds)
        if u is None:
            self.fallbacks += 1
            u = -self.K @ z
        else:
            self.inaccurate += status != "solved"
            self._soft += slack > SOFT_TOL
            self.max_slack = max(self.max_slack, slack)
        u = np.clip(u, self.qp.u_lo, self.qp.u_hi)  # (a solved program's holds them to eps)
        if self.qp.has_rate:
            u = np.clip(u, self.u_prev - self.qp.du, self.u_prev + self.qp.du)
        tol = 1e-6 * (1.0 + np.abs(u))
        self._bound += bool(np.any((u <= self.qp.u_lo + tol) | (u >= self.qp.u_hi - tol)))
        if self.qp.has_rate:
            self._rate += bool(np.any(np.abs(u - self.u_prev) >= self.qp.du - tol))
        self.u_prev = u
        return self.u_eq + u

    def equivalent_gain(self) -> np.ndarray:
        """The program's first command as a gain on the signal deviation, ``u_0 = -K x``, read
        from its solutions at ``z = h e_i``, each ``h`` small enough that the commands stay
        within a hundredth of every input bound and step (where no constraint binds the
        program is linear in ``z``): with the LQR's terminal cost, the LQR's gain. The run's
        counters are left as they were."""
        nz, nu = self.Pc.shape[0], self.u_eq.size
        qp = self.qp
        room = np.min(np.concatenate([-qp.u_lo, qp.u_hi, qp.du if qp.has_rate else []]))
        cols = []
        for i in range(nz):
            h = 1e-4
            for _ in range(4):
                u, _, _, _ = qp.solve(h * np.eye(nz)[i], np.zeros(nu))
                if u is None:
                    raise SimulationError(f"{self.name}: OSQP did not solve the unconstrained "
                                          "program near the equilibrium")
                big = float(np.max(np.abs(u)))
                if big <= 1e-2 * room:
                    break
                h *= 1e-3 * room / big
            else:
                raise SimulationError(f"{self.name}: no state small enough keeps the program's "
                                      "command off its bounds")
            cols.append(-u / h)
        return np.column_stack(cols) @ self.Pc

    def stats(self) -> dict:
        """The run's solves: their count and time (median and largest, ms), the samples at
        which an input bound or the step limit bound the first command, at which a softened
        constraint was violated (with the largest slack, relative to its output's scale), and
        the solves that fell back on the unconstrained gain or ended inaccurate."""
        t = np.asarray(self._times) * 1e3
        return {"solves": int(t.size),
                "solve_ms_median": float(np.median(t)) if t.size else None,
                "solve_ms_max": float(np.max(t)) if t.size else None,
                "input_bound_samples": int(self._bound), "rate_bound_samples": int(self._rate),
                "softened_samples": int(self._soft), "max_slack": float(self.max_slack),
                "fallbacks": int(self.fallbacks), "inaccurate": int(self.inaccurate)}


def merged_stats(controllers) -> dict:
    """:meth:`MpcController.stats` of a run whose law was bound again after a cut (one program
    before it, one after each): counts summed, the median over every solve, the largest of the
    largest."""
    parts = [getattr(c, "inner", c) for c in controllers]  # (after a cut: the reduced law's)
    parts = [c for c in parts if hasattr(c, "stats")]
    out = parts[0].stats()
    times = np.concatenate([np.asarray(c._times) for c in parts]) * 1e3
    for c in parts[1:]:
        s = c.stats()
        for key in ("solves", "input_bound_samples", "rate_bound_samples", "softened_samples",
                    "fallbacks", "inaccurate"):
            out[key] += s[key]
        out["max_slack"] = max(out["max_slack"], s["max_slack"])
    if times.size:
        out["solve_ms_median"], out["solve_ms_max"] = float(np.median(times)), float(times.max())
    return out
