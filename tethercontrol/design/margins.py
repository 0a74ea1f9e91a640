"""Analysis of a linear law on its linear model: closed loop, loop transfers, margins, report.

Everything here is about a :class:`~tethercontrol.design.laws.Law` with a gain (``u = u_eq - K (x -
x_eq)``), discretized with the one zero-order-hold helper :func:`tethercontrol.design.lqr.zoh` when the
law is sampled. :func:`design_report` is the object behind ``tethercontrol design --json``; it
holds no infinite or NaN number (those are ``None``), so it is strict JSON.

Margins (:func:`loop_margins`) are python-control's, ``control.stability_margins``, on each loop
transfer itself, with one exception that we make on purpose: **a sampled loop is analysed on its
exact w-plane equivalent** (:func:`w_plane`), the continuous system whose response on the
imaginary axis is the sampled loop's on the unit circle. The reason: python-control's polynomial
method for discrete-time systems works with polynomials in z, and at a 1 s sample period all the
loop's poles and zeros lie within about 2e-3 of z = 1 (the orbital rate is 1.2e-3 rad/s), where
those polynomials lose their digits. On the shipped ``lqr-tension`` loop at 1 km (input
``tension_cmd_2``), ``control.stability_margins(loop)`` reports gain crossovers at 13.4, 13.6 and
24.8 orbital rates (``|L|`` = 1.03, 1.03, 1.00 there) and a phase margin of 161 deg, while the loop
crosses ``|L| = 1`` at 0.934 and 23.6 with a phase margin of -142 deg (python-control issue #523
describes the same failure; the grid fallback added for it does not catch this case). In the
w-plane the same polynomial method is accurate (every crossing it finds is checked in
``tests/test_loopanalysis.py`` against the sampled loop evaluated at ``exp(j omega T)``).
Frequencies are mapped back with ``omega = (2 / T) atan(nu T / 2)``; margins are unchanged (the
two responses are the same complex numbers). Neither form looks at the Nyquist frequency itself
(z = -1, where a sampled loop is real): ``stable_gain_range`` does, and for the sampled LQRs its
upper end is there (17 for ``lqr-tension``, where python-control's gain margin is infinite).

Reading the numbers (python-control's conventions, kept as they are):

- ``phase_margin_deg`` is ``angle(L(j w_gc)) + 180`` wrapped into [-180, 180), at the gain crossover
  with the smallest ``|PM|``. A positive value is the phase *lag* that would put ``L`` on -1 there;
  a negative value is a phase *lead* that would (the loop may well be stable: ``|PM|`` is then
  the distance in phase, reached by a lead). It is not, on its own, a stability verdict: that is
  the closed-loop eigenvalues'.
- ``gain_margin`` is ``1 / |L|`` at the phase crossover (``L`` real and negative) nearest to 1 in
  log scale. Above 1 the loop goes unstable if its gain rises by that factor; **below 1 it is a
  gain-reduction margin**: the loop goes unstable if its gain falls to that fraction (typical when
  the loop stabilizes an unstable open loop). ``stable_gain_range`` gives both ends from all the
  phase crossovers.
- ``stability_margin`` is ``min |1 + L|`` over the whole frequency axis (python-control's interior
  minima and the two ends, 0 and the Nyquist frequency): the distance of the Nyquist curve from -1,
  the one robust number of the three (``1 / stability_margin`` is the peak sensitivity).
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from ..errors import ConfigurationError
from ..linear.controllability import controllability, controllable_part
from ..linear.linearization import linearize
from ..linear.modal import MARGINAL_TOL, modal_analysis
from ..problem.parameters import System
from .files import Design
from .laws import Law, bind_design
from .lqr import zoh

__all__ = [
    "closed_loop_matrices",
    "loop_transfers",
    "w_plane",
    "loop_margin",
    "loop_margins",
    "frequency_grid",
    "strict",
    "design_report",
    "schedule_report",
]

#: a crossing found by python-control is accepted if ``||L| - 1|`` (gain crossover) or the phase
#: distance from 180 deg in radians (phase crossover) there is below this
CROSSING_TOL = 1e-6


def closed_loop_matrices(ctrl: Law):
    """Closed loop of a linear law on its plant.

    Returns
    -------
    Acl : ndarray
        ``Ad - Bd K`` (sampled law, one sample period) or ``A - B K`` (continuous).
    Bd, Ad : ndarray
        The zero-order-hold input and state matrices (``B``, ``A`` for a continuous law).
    continuous : ndarray
        The continuous equivalent ``logm(Acl) / T`` (nondimensional time theta), or ``A - B K``.
    """
    sys = ctrl.plant
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    K = ctrl.gain
    if ctrl.period > 0:
        Ad, Bd = zoh(A, B, ctrl.period)
        Acl = Ad - Bd @ K
        cont = np.real(scipy.linalg.logm(Acl)) / ctrl.period
        return Acl, Bd, Ad, cont
    return A - B @ K, B, A, A - B @ K


def loop_transfers(ctrl: Law) -> list:
    """Loop transfers ``L_j`` broken at each plant input, the other loops closed.

    Built on the controllable modes only: the uncontrollable roll sits on the imaginary axis (unit
    circle) and would put a pole on the frequency axis without changing any loop. ``L_j`` is
    ``K_j (zI - A_j)^-1 B_j`` (sampled, ``dt`` = the sample period in orbit angle) or its
    continuous counterpart; the loop is closed by negative feedback, ``1 + L_j``. Frequencies are
    in orbital rates (time is theta).

    Returns
    -------
    list of control.StateSpace
        One SISO loop per plant input, named after it.
    """
    A, B = np.asarray(ctrl.plant.A), np.asarray(ctrl.plant.B)
    Ac, Bc, Tc, _, _, _ = controllable_part(A, B)
    Kc = np.real(ctrl.gain @ Tc)
    dt = ctrl.period if ctrl.period > 0 else 0
    if dt:
        Ac, Bc = zoh(Ac, Bc, dt)
    loops = []
    for j, label in enumerate(ctrl.plant.input_labels):
        others = [k for k in range(Bc.shape[1]) if k != j]
        Aj = Ac - Bc[:, others] @ Kc[others]
        loops.append(control.ss(Aj, Bc[:, [j]], Kc[[j]], 0, dt, inputs=[label], outputs=[label],
                                name=f"L_{label}"))
    return loops


def w_plane(loop) -> control.StateSpace:
    """The exact w-plane (bilinear) equivalent of a sampled SISO loop.

    ``z = (1 + s T/2) / (1 - s T/2)`` maps the imaginary axis onto the unit circle, so the returned
    continuous system ``G`` has ``G(j nu) = L(exp(j omega T))`` with ``nu = (2/T) tan(omega T/2)``
    (Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, the w-plane). Its
    realization: ``A_w = (2/T) (I + A)^-1 (A - I)``, ``B_w = (I + A)^-1 B``,
    ``C_w = (4/T) C (I + A)^-1``, ``D_w = D - C (I + A)^-1 B``.

    Parameters
    ----------
    loop : control.StateSpace
        Discrete-time, ``dt = T`` > 0 (any time unit; ``nu`` is in its inverse).
    """
    T = float(loop.dt)
    A, B, C, D = (np.asarray(m, float) for m in (loop.A, loop.B, loop.C, loop.D))
    eye = np.eye(A.shape[0])
    if np.linalg.cond(eye + A) > 1e12:
        raise ConfigurationError(f"loop {loop.name!r} has a pole at z = -1 (the Nyquist frequency); "
                                 "it has no w-plane equivalent: choose another sample_period_s")
    M = np.linalg.inv(eye + A)
    return control.ss((2.0 / T) * M @ (A - eye), M @ B, (4.0 / T) * C @ M, D - C @ M @ B)


def _response(loop, omega):
    """``L`` at real frequencies ``omega`` (``exp(j omega T)`` for a sampled loop), complex array."""
    w = np.atleast_1d(np.asarray(omega, float))
    x = np.exp(1j * w * loop.dt) if loop.dt else 1j * w
    with np.errstate(all="ignore"):
        return np.array([complex(loop(xi, warn_infinite=False)) for xi in x])


def _ends(loop):
    """The two ends of the frequency axis: ``[(omega, L(omega))]`` at 0 and Nyquist (or infinity)."""
    with np.errstate(all="ignore"):
        if loop.dt:
            top = math.pi / loop.dt
            return [(0.0, complex(loop(1.0 + 0j, warn_infinite=False))),
                    (top, complex(loop(-1.0 + 0j, warn_infinite=False)))]
        return [(0.0, complex(loop(0j, warn_infinite=False))),
                (math.inf, complex(np.asarray(loop.D).ravel()[0]))]


def _margins_of(loop):
    """python-control's margins of one loop: ``(default, all)``, frequencies in the loop's own
    ``omega`` (w-plane results mapped back for a sampled loop)."""
    T = loop.dt
    target = w_plane(loop) if T else loop
    default = control.stability_margins(target)
    every = control.stability_margins(target, returnall=True)
    if not T:
        return list(default), [np.atleast_1d(np.asarray(v, float)) for v in every]

    def back(nu):
        return (2.0 / T) * np.arctan(np.asarray(nu, float) * T / 2.0)

    default = list(default)
    for k in (3, 4, 5):  # wpc, wgc, wms
        default[k] = float(back(default[k]))
    every = [np.atleast_1d(np.asarray(v, float)) for v in every]
    for k in (3, 4, 5):
        every[k] = back(every[k])
    return default, every


def _fin(v, k=1.0):
    return float(v) * k if v is not None and np.isfinite(v) else None


def loop_margin(loop, orbital_rate_rad_s: float) -> dict:
    """Margins of one loop transfer (see the module docstring for how to read them).

    Parameters
    ----------
    loop : control.StateSpace
        SISO loop transfer from :func:`loop_transfers` (time in orbit angle theta).
    orbital_rate_rad_s : float
        ``Omega`` [rad/s], to give every frequency also in rad/s.

    Returns
    -------
    dict
        ``gain_margin`` (with ``gain_margin_db`` and ``gain_margin_kind``: ``"increase"`` or
        ``"reduction"``), ``phase_margin_deg`` (with ``phase_margin_kind``: ``"lag"`` or
        ``"lead"``, and ``phase_at_gain_crossover_deg``), their crossover frequencies
        (``*_omega`` in orbital rates, ``*_rad_s``), ``stability_margin`` = ``min |1 + L|`` with its
        frequency and ``peak_sensitivity`` = 1 / it, ``stable_gain_range`` [lower, upper] (a
        factor on the loop gain; ``None`` for no upper limit; from every phase crossover, the
        Nyquist frequency included, where python-control's ``gain_margin`` does not look) and
        ``stable_gain_range_omega`` (where each end is reached), the ``all_*`` lists of every
        crossing python-control found, ``nyquist_omega`` (sampled loops) and
        ``crossings_verified``. Undefined values are ``None``.
    """
    (gm, pm, _, wpc, wgc, _), (gms, pms, sms, wpcs, wgcs, wmss) = _margins_of(loop)
    ends = _ends(loop)
    # min |1 + L| over the whole axis: python-control's interior minima, and the two ends
    cands = [(float(s), float(w)) for s, w in zip(sms, wmss, strict=True) if np.isfinite(s)]
    cands += [(abs(1.0 + v), w) for w, v in ends if np.isfinite(v)]
    sm, w_sm = min(cands) if cands else (math.inf, math.nan)
    crossings = [(float(g), float(w)) for g, w in zip(gms, wpcs, strict=True)]
    top_w, top_l = ends[1]
    if loop.dt and np.isfinite(top_l) and top_l.real < 0 and abs(top_l) > 0:
        crossings.append((1.0 / abs(top_l), top_w))  # L real and negative at z = -1
    lower = max((c for c in crossings if c[0] < 1.0), default=(0.0, None))
    upper = min((c for c in crossings if 1.0 < c[0]), default=(math.inf, None))
    resid = [abs(abs(v) - 1.0) for v in _response(loop, wgcs)]
    resid += [abs(np.angle(-v)) for v in _response(loop, wpcs) if np.isfinite(v)]
    W = orbital_rate_rad_s
    return {
        "input": loop.input_labels[0],
        "gain_margin": _fin(gm),
        "gain_margin_db": float(20.0 * np.log10(gm)) if np.isfinite(gm) and gm > 0 else None,
        "gain_margin_kind": (None if not np.isfinite(gm) else
                             "reduction" if gm < 1.0 else "increase"),
        "phase_crossover_omega": _fin(wpc),
        "phase_crossover_rad_s": _fin(wpc, W),
        "phase_margin_deg": _fin(pm),
        "phase_margin_kind": None if not np.isfinite(pm) else ("lead" if pm < 0 else "lag"),
        "phase_at_gain_crossover_deg": _fin(pm - 180.0 if pm > 0 else pm + 180.0),
        "gain_crossover_omega": _fin(wgc),
        "gain_crossover_rad_s": _fin(wgc, W),
        "stability_margin": _fin(sm),
        "stability_margin_omega": _fin(w_sm),
        "stability_margin_rad_s": _fin(w_sm, W),
        "peak_sensitivity": _fin(1.0 / sm) if sm > 0 else None,
        "stable_gain_range": [float(lower[0]), _fin(upper[0])],
        "stable_gain_range_omega": [_fin(lower[1]), _fin(upper[1])],
        "all_gain_margins": [_fin(g) for g in gms],
        "all_phase_crossovers_omega": [_fin(w) for w in wpcs],
        "all_phase_margins_deg": [_fin(p) for p in pms],
        "all_gain_crossovers_omega": [_fin(w) for w in wgcs],
        "nyquist_omega": _fin(math.pi / loop.dt) if loop.dt else None,
        "crossings_verified": bool(max(resid, default=0.0) <= CROSSING_TOL),
        "method": ("control.stability_margins on the exact w-plane equivalent of the sampled loop"
                   if loop.dt else "control.stability_margins on the loop"),
    }


def loop_margins(ctrl: Law, loops=None):
    """Margins (:func:`loop_margin`) of each loop broken at a plant input, the others closed.

    Returns
    -------
    margins : list of dict
    loops : list of control.StateSpace
        The loop transfers (:func:`loop_transfers`) they were computed on.
    """
    loops = loop_transfers(ctrl) if loops is None else loops
    return [loop_margin(L, ctrl.scaling.orbital_rate_rad_s) for L in loops], loops


def frequency_grid(loops, extra=(), per_decade: int = 40, per_peak: int = 41) -> np.ndarray:
    """Frequencies [orbital rates] for Bode plots of ``loops``, placed around their modes.

    A log-spaced base grid (``per_decade`` points a decade) from a twentieth of the slowest
    feature to the Nyquist frequency (sampled loops) or a hundred times the fastest one, plus, for
    every pole and zero with damping ratio below 0.3 (continuous equivalents, ``log(z) / T``),
    ``per_peak`` points ``omega_n (1 + zeta tan(phi))`` that are densest at the peak (spacing
    ``0.08 zeta omega_n`` there) and reach 40 half-bandwidths either side, plus ``extra``
    (crossover frequencies, so the curves pass through them).
    """
    dt = loops[0].dt
    feats = []
    for L in loops:
        for r in np.concatenate([L.poles(), L.zeros()]):
            s = np.log(complex(r)) / dt if dt else complex(r)
            if abs(s) > 1e-6:
                feats.append(s)
    extra = [float(w) for w in extra if w is not None and np.isfinite(w) and w > 0]
    mags = [abs(s) for s in feats] + extra or [1.0]
    lo = 0.05 * min(mags)
    hi = math.pi / dt if dt else 100.0 * max(mags)
    grid = [np.logspace(np.log10(lo), np.log10(hi), int(per_decade * np.log10(hi / lo)) + 2)]
    phi = np.linspace(-1.545, 1.545, per_peak)  # tan(1.545) = 38.8
    for s in feats:
        wn, zeta = abs(s), abs(s.real) / abs(s)
        if abs(s.imag) > 1e-9 * wn and zeta < 0.3:
            grid.append(wn * (1.0 + max(zeta, 1e-7) * np.tan(phi)))
    grid.append(np.asarray(extra))
    omega = np.unique(np.concatenate(grid))
    return omega[(omega >= lo) & (omega <= hi)]


def _eig_pairs(w):
    return [[float(v.real), float(v.imag)] for v in sorted(w, key=lambda z: (abs(z), z.imag))]


def _same(z, u, rel):
    return abs(z - u) < rel * max(1.0, abs(u)) or abs(np.conj(z) - u) < rel * max(1.0, abs(u))


def _closed_loop(ctrl: Law, unc, l_eq: float) -> dict:
    """The report's ``closed_loop`` block: eigenvalues, stability, modes (continuous equivalent)."""
    sc = ctrl.scaling
    Acl, _, _, cont = closed_loop_matrices(ctrl)
    wcl = np.linalg.eigvals(Acl)
    labels = list(ctrl.plant.state_labels)
    cl_sys = control.ss(cont, np.zeros((cont.shape[0], 0)), np.eye(3, cont.shape[0]),
                        np.zeros((3, 0)), states=labels)
    wc = np.log(wcl.astype(complex)) / ctrl.period if ctrl.period > 0 else wcl
    # the uncontrollable modes keep their open-loop eigenvalues; judge stability on the rest too
    keep = [k for k, z in enumerate(wc) if not any(_same(z, u, 1e-6) for u in unc)]
    sampled = ctrl.period > 0

    def stable(idx):
        # as modal.py: |Re| below MARGINAL_TOL |lambda| is an undamped mode's round-off
        # (|z| = 1 - 2e-16 for the uncontrollable roll), marginal, not stable
        return bool(idx) and all(wc[k].real < -MARGINAL_TOL * abs(wc[k]) for k in idx)

    return {
        "eigenvalues": _eig_pairs(wc),
        "discrete_eigenvalues": _eig_pairs(wcl) if sampled else None,
        "max_real_part_controllable": float(np.max(wc[keep].real)) if keep else None,
        "max_abs_discrete_eigenvalue_controllable": (float(np.max(np.abs(wcl[keep])))
                                                     if sampled and keep else None),
        # every mode asymptotically stable (False while an undamped mode is uncontrollable)
        "stable": stable(list(range(wc.size))),
        "stable_except_uncontrollable": stable(keep),
        "modes": [m.to_dict() for m in modal_analysis(cl_sys, sc.orbital_rate_rad_s, l_eq)],
    }


def strict(obj):
    """``obj`` with every infinite or NaN float replaced by ``None`` (strict JSON), numpy scalars
    and arrays as Python numbers and lists."""
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [strict(v) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    return obj


def design_report(design: Design, system: System, law: Law | None = None) -> dict:
    """The ``design --json`` object: gains, open/closed loop, uncontrollable modes, margins.

    Parameters
    ----------
    design : Design
        The controller design, from :func:`tethercontrol.load_design`.
    system : System
        The case it is bound to.
    law : Law or None, optional
        ``bind_design(design, system)`` if already bound; None (the default) binds it here.

    Returns
    -------
    dict
        Strict JSON (no infinite or NaN values: ``None``): ``controller``, ``law``, ``case``,
        ``sample_period_s`` [s], ``actuator``, ``equilibrium``, ``gain``, ``open_loop``,
        ``closed_loop``, ``uncontrollable``, ``margins`` and ``notes``. ``closed_loop`` has
        ``stable`` (every mode) and ``stable_except_uncontrollable`` (the controllable ones);
        ``margins`` one entry per plant input
        (:func:`~tethercontrol.design.margins.loop_margin`); both ``None`` for a nonlinear law
        (``onoff``, ``rupp``), whose ``gain`` holds its derived parameters. A law scheduled along
        a reel program (``retrieval-lqr``) gives
        :func:`~tethercontrol.design.margins.schedule_report`'s object instead.

    Raises
    ------
    ConfigurationError
        If ``law`` is None and :func:`~tethercontrol.bind_design` refuses the design for the
        case.
    """
    ctrl = bind_design(design, system) if law is None else law
    if ctrl.schedule is not None:
        return schedule_report(ctrl)
    sc = system.scaling
    l_eq = sc.length(ctrl.eq.length_m)
    # about the law's rest position (for a law along a program: the start's, reel held)
    plant = linearize(ctrl.eq.system, ctrl.eq,
                      inputs="tension" if design.actuator.kind == "tension" else "reel-rate")
    w, flags, _ = controllability(np.asarray(plant.A), np.asarray(plant.B))
    open_modes = modal_analysis(plant, sc.orbital_rate_rad_s, l_eq)
    unc = [wi for wi, f in zip(w, flags, strict=True) if not f]
    report = {
        "controller": design.name, "law": design.law, "case": system.name,
        "sample_period_s": design.sample_period_s, "actuator": dict(design.actuator.__dict__),
        "equilibrium": ctrl.eq.to_dict(), "gain": None,
        "open_loop": {"eigenvalues": _eig_pairs(w), "modes": [m.to_dict() for m in open_modes]},
        "closed_loop": None,
        "uncontrollable": [{"name": m.name, "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                            "omega": m.omega}
                           for m in open_modes if any(_same(m.eigenvalue, u, 1e-9) for u in unc)],
        "margins": None, "notes": [],
    }
    if not ctrl.linear:
        what = ("nonlinear switching law (Eq. 18): no linear closed loop or margins"
                if design.law == "onoff" else
                "tension law along the reel program (Rupp): its reference moves, so no fixed "
                "linear closed loop or margins; it has no pitch feedback")
        report["notes"].append(
            f"{what}; its radial PD (k_p = {ctrl.params['length_stiffness_kp']:.4g}, "
            f"k_d = {ctrl.params['length_damping_kd']:.4g}) keeps the distance L on its reference")
        report["gain"] = dict(ctrl.params)
        return strict(report)
    report["gain"] = {"matrix": ctrl.gain.tolist(), "inputs": list(plant.input_labels),
                      "states": list(plant.state_labels),
                      "law": "u = u_eq - K (x - x_eq), nondimensional"}
    report["closed_loop"] = _closed_loop(ctrl, unc, l_eq)
    report["margins"], _ = loop_margins(ctrl)
    if ctrl.design.law.startswith("mpc-"):
        from .mpc import mpc_report

        report["mpc"] = mpc_report(ctrl)
        report["notes"].append("model-predictive: the gain, closed loop and margins are the "
                               "program's where no constraint binds (its equivalent gain)")
    bad = [m["input"] for m in report["margins"] if not m["crossings_verified"]]
    if bad:
        report["notes"].append("python-control's crossover frequencies for " + ", ".join(bad)
                               + " do not check out on the loop (|L| or its phase is off there): "
                               "read the Bode plot")
    return strict(report)


def _si_gain(k, scaling, n):
    """A reel-rate gain row (case units) in SI: m/s per rad, m, rad/s and m/s."""
    L, W = scaling.length_ref_m, scaling.orbital_rate_rad_s
    per = np.array([L * W, L * W, W, L, L, 1.0] + [W] * n)  # d u_si / d x_si per state
    return np.asarray(k, float) * per


def _controller_jacobian(ctrl, x, theta):
    """``d command / d x`` of a per-sample controller at ``x`` (central differences)."""
    from ..loop.controller import Measurement

    def u(at):
        return ctrl.command(Measurement(theta, at, np.zeros(0)))

    J = np.zeros((ctrl.P.shape[0], x.size))
    for i in range(x.size):
        h = 1e-7 * max(1.0, abs(x[i]))
        dx = np.zeros(x.size)
        dx[i] = h
        if i == 2 and not ctrl.log_l[0] < math.log(x[2] - h) < math.log(x[2] + h) < ctrl.log_l[-1]:
            # at an end of the schedule: a one-sided difference, inwards
            inward = 1.0 if math.log(x[2] - h) < ctrl.log_l[0] else -1.0
            J[:, i] = inward * (u(x + inward * dx) - u(x)) / h
        else:
            J[:, i] = (u(x + dx) - u(x - dx)) / (2.0 * h)
    return J


def _running_loop(law: Law, frozen: Law, k: float) -> Law:
    """The loop that runs at one scheduled length, linearized: the retrieving model with one
    input per reel (``frozen.plant``'s ``A``, the reel-rate ``B``) and the controller's Jacobian
    there (the common LQR, the differential part and the program's ``-k l0``), as a
    :class:`~tethercontrol.design.laws.Law` with ``gain = -J`` in the frozen system's units."""
    ctrl = law.controller
    r = frozen.scaling.length_ref_m / law.scaling.length_ref_m
    lengths = np.r_[2, 5, 6:frozen.x_eq.size]
    to_case = np.ones(frozen.x_eq.size)
    to_case[lengths] = r
    x = frozen.x_eq * to_case  # the rest state in the case's units, moving along the program
    a_ref = ctrl.reference_rate(ctrl.ramp + 1.0)[1]
    x[0] = a_ref
    x[5] = -k * x[2]
    x[6:] = ctrl._at(x[2])[1] * ctrl._lengths(a_ref, x[1], x[2])
    J = _controller_jacobian(ctrl, x, ctrl.ramp + 1.0) * to_case[None, :] / r
    full = linearize(frozen.system, frozen.eq, inputs="reel-rate")
    plant = control.ss(np.asarray(frozen.plant.A), full.B, full.C, full.D,
                       states=list(full.state_labels), inputs=list(full.input_labels),
                       outputs=list(full.output_labels), name=f"{full.name}-running")
    return Law(frozen.design, frozen.system, frozen.eq, frozen.x_eq, frozen.lam_eq, frozen.period,
               plant=plant, gain=-J)


def _common_loop(run: Law):
    """The sampled loop broken at the common reel rate (every reel alike), the differential
    part closed: ``L = -j_c (zI - Ad - Bd J_d)^-1 Bd 1`` on the modes the common rate reaches,
    with ``j_c`` the rows' mean of ``J = -run.gain`` and ``J_d = J - 1 j_c``."""
    J = -run.gain
    n = J.shape[0]
    jc = J.mean(axis=0, keepdims=True)
    Ad, Bd = zoh(np.asarray(run.plant.A), np.asarray(run.plant.B), run.period)
    ones = np.ones((n, 1))
    Ac, Bc, Tc, _, _, _ = controllable_part(Ad + Bd @ (J - ones @ jc), Bd @ ones)
    return control.ss(Ac, Bc, -jc @ Tc, 0, run.period, inputs=["reel_rate_common"],
                      outputs=["reel_rate_common"], name="L_reel_rate_common")


def schedule_report(law: Law) -> dict:
    """The ``design --json`` object of a law scheduled along a reel program (``retrieval-lqr``).

    Per scheduled length: the common reel-rate gain (nondimensional in the case's units, and SI:
    ``reel_rate_m_s = -sum gain_si * (x - x_ref)``, states in rad, m, rad/s, m/s; its distance
    column does not act, since ``x_ref`` holds the measured distance), and the loop that runs
    there, linearized (:func:`_running_loop`: the LQR, the differential part and Eq. 17's
    ``-k l0`` on the retrieving model with one input per reel): its closed loop (continuous
    equivalent), ``pitch_mode`` (the oscillation that moves pitch most: the closed loop mixes
    pitch with the distance), ``roll`` (the mode that moves roll most: out of reach with in-plane
    attachments, anti-damped at rate k in retrieval, damped in deployment), ``program_rate``
    (the real eigenvalue near ``-k``: the length following Eq. 17, growing in deployment) and
    the margins (:func:`loop_margin`) of the loop broken at the common reel rate, the
    differential part closed (:func:`_common_loop`).
    """
    sc = law.scaling
    n = law.system.n_tethers
    k = law.params["rate_constant"]
    points = []
    for ell_m, gain, frozen in zip(law.schedule["length_m"], law.schedule["gain"],
                                   law.schedule["frozen"], strict=True):
        run = _running_loop(law, frozen, k)
        A, B = np.asarray(run.plant.A), np.asarray(run.plant.B)
        w, flags, _ = controllability(A, B)
        cl = _closed_loop(run, [wi for wi, f in zip(w, flags, strict=True) if not f],
                          frozen.x_eq[2])
        margin = loop_margin(_common_loop(run), sc.orbital_rate_rad_s)
        osc = [m for m in cl["modes"] if m["kind"] == "oscillatory"]
        pitch = max((m for m in osc if m["shape"]["alpha"] > m["shape"]["gamma"]),
                    key=lambda m: m["shape"]["alpha"], default=None)
        roll = max((m for m in osc if m["shape"]["gamma"] > m["shape"]["alpha"]),
                   key=lambda m: m["shape"]["gamma"], default=None)
        reals = [complex(*e) for e in cl["eigenvalues"] if e[1] == 0.0]
        program = min((z for z in reals if abs(z.real + k) < 0.5 * abs(k)),
                      key=lambda z: abs(z.real + k), default=None)
        points.append({"length_m": float(ell_m), "gain": list(gain),
                       "gain_si": list(_si_gain(gain, sc, n)), "closed_loop": cl,
                       "pitch_mode": pitch, "roll_mode": roll,
                       "program_rate": None if program is None else program.real,
                       "margins": margin})
    return strict({
        "controller": law.design.name, "law": law.design.law, "case": law.system.name,
        "sample_period_s": law.design.sample_period_s,
        "actuator": dict(law.design.actuator.__dict__), "params": dict(law.params),
        "states": list(law.schedule["frozen"][0].plant.state_labels), "schedule": points,
        "law_form": ("u_j = -k l0_j - gain(l) . (x - x_ref(l)) - g (e_j - mean e), scheduled on "
                     "the distance l (tethercontrol.loop.controllers.ScheduledReelController)"),
    })
