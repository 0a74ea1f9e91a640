"""The shipped feedback laws: a design file (:mod:`tethercontrol.design.files`) bound to a system.

:func:`bind_design` computes the law's equilibrium, linear model and gains for a case and returns
a :class:`Law`, whose ``controller`` is the loop part (:mod:`tethercontrol.loop.controllers`) that
:func:`tethercontrol.simulate` runs: a :class:`~tethercontrol.loop.controllers.LinearController` for
the linear laws (run inside the compiled core) and an
:class:`~tethercontrol.loop.controllers.OnOffController` for Eq. (18).

Laws about the taut equilibrium of a constant-length case, for two or more tethers:

``onoff``
    The paper's Eq. (18) for N tethers: the whole tension on the tether whose attachment removes
    the most pitch and roll energy, the largest lever ``c_j alpha' - a_j gamma'`` (for the
    paper's pair: tether 1 while alpha' > 0, tether 2 while alpha' < 0), with a hysteresis band
    ``hysteresis_dtheta`` and a minimum dwell time ``min_dwell_s`` so that it cannot chatter
    (:class:`~tethercontrol.loop.controllers.OnOffController`). *How "T1 = Te, T2 = 0" is realised:*
    every tether hangs on a tension servo; the unloaded ones pay out so that they carry no
    load, and the loaded one delivers the total tension.
    A constant total ``Te`` would leave the radial motion unstable (the gravity gradient
    ``3 Omega^2`` is not opposed by a tension that does not change with length: the tension
    linearization has a real eigenvalue > 0), so the total is ``Te`` plus a radial PD on the
    distance ``L``: ``lambda = lambda_e + k_p (l - l_e) + k_d l'`` with ``k_p = 3 + w_r^2``,
    ``k_d = 2 zeta_r w_r`` (``length_frequency`` w_r in orbital rates, ``length_damping_ratio``).
``rate-damping``
    The same radial PD plus tension differences that give pitch and roll torques for linear
    damping ratios ``pitch_damping_ratio`` and ``roll_damping_ratio`` (optional, defaults to
    the pitch one): :func:`rate_damping_gain`. For the paper's pair it is
    ``lambda_1 - lambda_2 = k alpha'``, ``k = 2 zeta_p sqrt(3) l^2 / c``. Saturated so that no
    tether pushes (:func:`~tethercontrol.loop.controller.split_total`): for large swings it is Eq. (18),
    for small ones linear. ``k`` grows as ``L^2 / c``: at 100 km it saturates at any swing.
``lqr-tension``
    LQR (:func:`tethercontrol.design_lqr`: ``control.lqr``/``control.dlqr`` on the controllable
    modes) on the taut linearization with tension inputs.
``lqr-reel-rate``
    LQR on the taut linearization with reel-rate inputs and the unstretched lengths as states;
    it damps the longitudinal (elastic) mode as well as pitch.
``mpc-tension``, ``mpc-reel-rate``
    Model-predictive laws on the same models and weights, with the tensions' and the actuators'
    limits as constraints (:mod:`tethercontrol.design.mpc`), one OSQP program a sample.

And along an exponential reel program (Eq. 17; retrieval K > 0, deployment K < 0):

``retrieval-lqr``
    :func:`_retrieval_lqr`: LQRs of a common reel rate at ``schedule_points`` frozen lengths
    along the program (``schedule_length_ratio``), on the frozen-length model plus the retrieving
    state's terms (:func:`retrieval_terms`), scheduled on the distance
    (:class:`~tethercontrol.loop.controllers.ScheduledReelController`); the program's rate is capped by
    the pitch at which its Coriolis torque is held (``pitch_offset_rad``,
    ``deployment_pitch_offset_rad``), reached over ``start_ramp_s``, and a differential part
    evens the tethers' strains in about ``sharing_time_s``. Its Bryson weights are those of
    ``lqr-reel-rate``, at each frozen length.
``rupp``
    Rupp's tension law, the classic single-tether baseline: the total tension tracks the
    program's distance with the radial PD of ``onoff``, ``lambda = 3 l_c + k_p (l - l_c) +
    k_d (l' - l_c')``, shared equally, no pitch feedback
    (:class:`~tethercontrol.loop.controllers.RuppController`).

LQR weights follow Bryson's rule, ``Q = diag(1/max^2)``: ``[parameters]`` gives the largest
acceptable excursion of each state and input, scaled by the case's own sizes so that one design
serves a 1 km and a 100 km system alike: ``max_alpha_rad``, ``max_gamma_rad``,
``max_alpha_dtheta``, ``max_gamma_dtheta`` (orbital rates), ``max_length_fraction`` (dL / L),
``max_length_rate_fraction`` (dL/dtheta / L), ``max_unstretched_fraction`` (dL0 / L, reel
designs), ``max_tension_fraction`` (of the equilibrium total tension, as an input of
``lqr-tension``; of each tether's equilibrium tension, as a weight on the tension excursion of
``lqr-reel-rate``, i.e. on its stretch), and ``max_reel_rate_fraction`` (dL0/dtheta / L) for
the reel inputs. The actuator limits are in SI.

With attachment points in the orbital plane the roll mode is uncontrollable (tether forces have
no out-of-plane component at the vertical): see :mod:`tethercontrol.linear.controllability`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import control
import numpy as np

from ..errors import ConfigurationError
from ..linear.controllability import controllable_part
from ..linear.equilibria import Equilibrium, equilibrium
from ..linear.floquet import periodic_solution
from ..linear.linearization import linearize
from ..loop.actuators import Reel, TensionServo
from ..loop.controller import measure
from ..loop.controllers import OnOffController, RuppController, ScheduledReelController
from ..loop.reference import PeriodicReference
from ..problem.parameters import Reel as ReelProgram
from ..problem.parameters import System
from .files import Design
from .keys import PROGRAM_LAWS
from .lqr import RICCATI_TOL, design_lqr, equilibrium_signals, gain_controller, reduced_lqr, zoh
from .mpc import build_mpc

__all__ = [
    "Law",
    "rate_damping_gain",
    "delivered_torques",
    "retrieval_terms",
    "bind_design",
    "actuator_part",
]


@dataclass
class Law:
    """A shipped design bound to a system (all nondimensional).

    Attributes
    ----------
    design, system, eq : the design, the case and its taut equilibrium
    x_eq : ndarray
        ``[alpha, gamma, l, 0, 0, 0, l0_1..l0_N]`` at the equilibrium.
    lam_eq : ndarray
        Equilibrium tensions.
    period : float
        Sample period in orbit angle (0: continuous).
    controller : LinearController or OnOffController
        The loop part.
    plant : control.StateSpace or None
        The linear model of a linear law.
    gain : ndarray or None
        ``u = u_eq - K (x - x_eq)`` of a linear law (small-signal, before any saturation).
    params : dict
        Derived parameters (radial PD gains, torque gains, retrieval rate) for the report.
    schedule : dict or None
        A scheduled law's table (:func:`_retrieval_lqr`): ``length_m``, ``gain`` (M, 6 + N: the
        common reel rate's row, nondimensional in the case's units), ``unstretched_m``,
        ``gamma_rad``, ``frozen`` (the frozen-length laws, in their own units).
    """

    design: Design
    system: System
    eq: Equilibrium
    x_eq: np.ndarray
    lam_eq: np.ndarray
    period: float
    controller: object = None
    plant: control.StateSpace | None = None
    gain: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    schedule: dict | None = None
    #: bound to the tethers that remain after a cut (:func:`bind_design`'s ``remaining``)
    remaining: bool = False

    @property
    def scaling(self):
        return self.system.scaling

    @property
    def linear(self) -> bool:
        return self.gain is not None


def _radial_pd(params):
    wr, zr = params["length_frequency"], params["length_damping_ratio"]
    return 3.0 + wr * wr, 2.0 * zr * wr


def _levers(law: Law) -> np.ndarray:
    """``(c_j, a_j)`` of each attachment point (nondimensional): the lever arms of tether j's
    tension on pitch and roll at the vertical. Refused unless some tension can damp pitch (but
    for the tethers that remain after a cut: the law then keeps its radial part)."""
    lev = np.array([[law.scaling.length(t.attachment_m[2]), law.scaling.length(t.attachment_m[0])]
                    for t in law.system.tethers])
    if (law.system.n_tethers < 2 or np.ptp(lev[:, 0]) == 0.0) and not law.remaining:
        raise ConfigurationError(
            f"{law.design.law} needs two or more tethers with attachment points at different "
            f"along-track offsets c (attachment_m[2]); case {law.system.name!r} has "
            f"c = {[t.attachment_m[2] for t in law.system.tethers]} m")
    return lev


def _onoff(law: Law):
    kp, kd = _radial_pd(law.design.params)
    p = law.design.params
    law.params = {"length_stiffness_kp": kp, "length_damping_kd": kd,
                  "hysteresis_dtheta": p["hysteresis_dtheta"], "min_dwell_s": p["min_dwell_s"]}
    law.controller = OnOffController(law.period, _levers(law), float(np.sum(law.lam_eq)),
                                     law.x_eq[2], kp, kd, p["hysteresis_dtheta"],
                                     law.scaling.theta(p["min_dwell_s"]))


def rate_damping_gain(levers, length, kp, kd, zeta_pitch, zeta_roll) -> np.ndarray:
    """The gain ``K`` (N x 6, ``lambda = lambda_eq - K dx``) of ``rate-damping`` for N tethers.

    Three wishes at the vertical: the total is the radial PD, ``sum dlambda = kp dl + kd l'``;
    the pitch torque ``-sum dlambda_j c_j`` is ``-2 zeta_p sqrt(3) l^2 alpha'``; the roll torque
    ``+sum dlambda_j a_j`` is ``-2 zeta_r 2 l^2 gamma'`` (the generalized forces of a tension
    ``lambda_j`` are ``Q_alpha = -lambda_j l c_j / l_j`` and ``Q_gamma = +lambda_j l a_j / l_j``,
    in the equations ``l^2 alpha'' + ... = Q_alpha``; sqrt(3) and 2 are the pitch and roll
    frequencies under tension control). The total is met exactly (shared equally), and the
    torques by the least-norm tension differences (``numpy.linalg.pinv`` on the differences,
    which sum to zero): exactly where the tethers can (N >= 3 with an attachment out of the
    plane), in the least-squares sense where they cannot (two tethers with one out of the plane:
    see :func:`delivered_torques`). With every ``a_j = 0`` roll drops out, and for the paper's
    pair this is ``lambda_1 - lambda_2 = 2 zeta_p sqrt(3) l^2 / c alpha'``.
    """
    lev = np.asarray(levers, float)
    n = lev.shape[0]
    Gt = lev.T  # rows: sum dlambda_j c_j, sum dlambda_j a_j
    wish = np.zeros((3, 6))
    wish[0, 2], wish[0, 5] = kp, kd
    wish[1, 3] = 2.0 * zeta_pitch * math.sqrt(3.0) * length**2
    wish[2, 4] = -2.0 * zeta_roll * 2.0 * length**2
    Z = np.linalg.svd(np.eye(n) - 1.0 / n)[0][:, : n - 1]  # the differences: sum zero
    common = np.ones((n, 1)) @ wish[:1] / n
    return -(common + Z @ np.linalg.pinv(Gt @ Z) @ (wish[1:] - Gt @ common))


def delivered_torques(levers, K) -> np.ndarray:
    """``d(pitch torque, roll torque) / d(alpha', gamma')`` of a ``rate-damping`` gain: the
    ``(2, 2)`` block ``[[-sum dlambda c], [sum dlambda a]]`` per unit rate (wished: diagonal)."""
    lev = np.asarray(levers, float)
    dlam = -np.asarray(K)[:, [3, 4]]
    return np.vstack([-(lev[:, 0] @ dlam), lev[:, 1] @ dlam])


def _rate_damping(law: Law):
    kp, kd = _radial_pd(law.design.params)
    p = law.design.params
    lev = _levers(law)
    K = rate_damping_gain(lev, law.x_eq[2], kp, kd, p["pitch_damping_ratio"],
                          p["roll_damping_ratio"])
    law.plant = linearize(law.system, law.eq, inputs="tension")
    law.gain = K
    torque = delivered_torques(lev, K)  # what the tethers give, against the wish
    law.params = {"length_stiffness_kp": kp, "length_damping_kd": kd,
                  "pitch_torque_per_pitch_rate": float(torque[0, 0]),
                  "roll_torque_per_roll_rate": float(torque[1, 1]),
                  "pitch_torque_per_roll_rate": float(torque[0, 1]),
                  "roll_torque_per_pitch_rate": float(torque[1, 0])}
    # saturated by shifting the radial PD's total between the tethers: neither tether pushes and
    # the total stays what the radial loop asks (Eq. 18 is the fully saturated case)
    law.controller = gain_controller(K, law.eq, "tension", law.period, law.design.name, split=True)


def _bryson(values):
    return np.diag([1.0 / v**2 for v in values])


def _lqr_weights(law: Law, inputs: str):
    """Bryson's ``Q, R`` of the LQR laws (module docstring) on ``law.plant``."""
    p = law.design.params
    n = law.system.n_tethers
    ell = law.x_eq[2]  # nondimensional length: the fractions scale with it
    qs = [p["max_alpha_rad"], p["max_gamma_rad"], p["max_length_fraction"] * ell,
          p["max_alpha_dtheta"], p["max_gamma_dtheta"], p["max_length_rate_fraction"] * ell]
    if inputs == "reel-rate":
        qs += [p["max_unstretched_fraction"] * ell] * n
        rs = [p["max_reel_rate_fraction"] * ell] * n
    else:
        rs = [p["max_tension_fraction"] * float(np.sum(law.lam_eq))] * n
    Q, R = _bryson(qs), _bryson(rs)
    if inputs == "reel-rate":
        # weigh each tether's tension excursion (its stretch): this is what the elastic mode
        # moves, and what a slack tether loses
        Ct = np.asarray(law.plant.C)[3:3 + n]
        Q = Q + Ct.T @ _bryson([p["max_tension_fraction"] * lam for lam in law.lam_eq]) @ Ct
    return Q, R


def _lqr(law: Law, inputs: str):
    law.plant = linearize(law.system, law.eq, inputs=inputs)
    Q, R = _lqr_weights(law, inputs)
    d = design_lqr(law.system, Q, R, inputs=inputs, units="nondimensional",
                   sample_period_s=law.design.sample_period_s, equilibrium=law.eq)
    law.gain = d.K_nondimensional
    law.controller = gain_controller(law.gain, law.eq, inputs, law.period, law.design.name)


def retrieval_terms(ell, k, alpha_ref) -> np.ndarray:
    """What a steady retrieval adds to the frozen-length model's ``A`` (6 x 6 block).

    Linearized about ``alpha = alpha_ref``, ``gamma = 0``, ``l' = -k l`` (Eq. 11-13 of the
    paper, corrected as in :mod:`tethercontrol.model.paper_equations`): the Coriolis anti-damping ``2 k`` of
    pitch and roll (damping if ``k < 0``, deployment), ``d alpha''/dl = -2 k / l``, and the
    gravity gradient's stiffness at ``alpha_ref`` (``-3 cos 2 alpha_ref`` on pitch,
    ``-(1 + 3 cos^2 alpha_ref)`` on roll, ``-3 l sin 2 alpha_ref`` from pitch and
    ``3 cos^2 alpha_ref`` from ``l`` into ``l''``), in place of its value at the vertical. The
    tensions' own terms are left at the vertical's (they vanish for symmetric tethers).
    """
    dA = np.zeros((6, 6))
    dA[3, 3] = dA[4, 4] = 2.0 * k
    dA[3, 2] = -2.0 * k / ell
    dA[3, 0] = -3.0 * (math.cos(2.0 * alpha_ref) - 1.0)
    dA[4, 1] = -3.0 * (math.cos(alpha_ref) ** 2 - 1.0)
    dA[5, 0] = -3.0 * ell * math.sin(2.0 * alpha_ref)
    dA[5, 2] = -3.0 * math.sin(alpha_ref) ** 2
    return dA


def _lqr_along(law: Law, k: float, alpha_ref: float):
    """The LQR of a common reel rate (every tether reeled alike) on the frozen-length model plus
    :func:`retrieval_terms`: ``law.plant`` has the one input ``reel_rate_common``, ``law.gain``
    is its row."""
    plant = linearize(law.system, law.eq, inputs="reel-rate")
    n = law.system.n_tethers
    A = np.array(plant.A)
    A[:6, :6] += retrieval_terms(law.x_eq[2], k, alpha_ref)
    ones = np.ones((n, 1))
    Bc = np.asarray(plant.B) @ ones
    law.plant = control.ss(A, Bc, plant.C, np.asarray(plant.D) @ ones,
                           states=list(plant.state_labels), inputs=["reel_rate_common"],
                           outputs=list(plant.output_labels), name=f"{plant.name}-retrieving")
    Q, R = _lqr_weights(law, "reel-rate")
    law.gain, residual, _, _ = reduced_lqr(A, Bc, Q, ones.T @ R @ ones, law.period)
    if residual > RICCATI_TOL:
        raise ConfigurationError(f"the Riccati equation of {law.design.name!r} at "
                                 f"{law.scaling.length_m(law.x_eq[2]):.6g} m is solved only to "
                                 f"{residual:.3g}; change its [parameters]")


def _mpc(law: Law, inputs: str):
    """The model-predictive laws (:mod:`tethercontrol.design.mpc`), on the LQR's weights."""
    law.plant = linearize(law.system, law.eq, inputs=inputs)
    Q, R = _lqr_weights(law, inputs)
    build_mpc(law, inputs, Q, R)


_BUILDERS = {"onoff": _onoff, "rate-damping": _rate_damping,
             "lqr-tension": lambda law: _lqr(law, "tension"),
             "lqr-reel-rate": lambda law: _lqr(law, "reel-rate"),
             "mpc-tension": lambda law: _mpc(law, "tension"),
             "mpc-reel-rate": lambda law: _mpc(law, "reel-rate")}


def _law_at(design: Design, system: System, eq: Equilibrium) -> Law:
    """A :class:`Law` of ``design`` on ``system`` about its rest position ``eq`` (gains and loop
    part still to be set)."""
    s_eq = equilibrium_signals(eq)  # [x_eq (6 + N), tensions (N)]
    n = system.n_tethers
    return Law(design, system, eq, s_eq[:6 + n], s_eq[6 + n:],
               system.scaling.theta(design.sample_period_s))


def _program_rate(design: Design, system: System) -> float:
    """The rate constant K of the case's exponential program, for a law that follows it."""
    K = system.reel.rate_constant
    if system.reel.program != "exponential" or K == 0.0:
        raise ConfigurationError(
            f"law {design.law!r} follows an exponential reel program (Eq. 17, K != 0); case "
            f"{system.name!r} has reel.program={system.reel.program!r}, rate_constant={K!r} (use a "
            "case with one, e.g. paper-retrieval-1km-two, or --set reel.program=exponential "
            "--set reel.rate_constant=0.2)")
    return K


def _frozen(system: System, factor: float) -> System:
    """``system`` with every tether's length times ``factor`` and the reel held."""
    return system.replace(tethers=tuple(replace(t, length_m=t.length_m * factor)
                                        for t in system.tethers),
                          reel=ReelProgram(), name=f"{system.name}-frozen-{factor:.4g}".replace(".", "p"))


def _to_case_units(K, x_eq, r):
    """A frozen design's nondimensional gain and rest state in the case's units, when the
    frozen system's length unit is ``r`` times the case's: lengths (states 2, 5, 6.. and the reel
    rates) scale by ``r``, so the angle columns of ``K`` do too and the length columns do not."""
    K = np.array(K, float)
    ang = [0, 1, 3, 4]
    K[:, ang] *= r
    x = np.array(x_eq, float)
    x[[2, 5]] *= r
    x[6:] *= r
    return K, x


def _frozen_law(design: Design, frozen: System, k: float, alpha_ref: float) -> Law:
    """One point of the schedule: the LQR along the program at ``frozen``'s length."""
    eq = equilibrium(frozen, "taut")
    if not eq.exists:
        raise ConfigurationError(f"{frozen.name!r} has no taut rest position: {eq.reason}")
    law = _law_at(design, frozen, eq)
    _lqr_along(law, k, alpha_ref)
    _check_stable(law)
    return law


def _retrieval_lqr(design: Design, system: System) -> Law:
    """``retrieval-lqr``: LQRs on frozen-length linearizations along the program, scheduled on
    the distance (see :class:`~tethercontrol.loop.controllers.ScheduledReelController`)."""
    p = design.params
    K = _program_rate(design, system)
    # the Coriolis torque of a retrieval at rate k is held at 3 sin(a) cos(a) = 2 k
    # retrieval anti-damps pitch, deployment damps it (Coriolis 2 K alpha'): a deployment can
    # ride closer to its pitch limit
    k_cap = 0.75 * math.sin(2.0 * p["pitch_offset_rad" if K > 0 else "deployment_pitch_offset_rad"])
    k_eff = math.copysign(min(abs(K), k_cap), K)
    alpha_ref = math.copysign(0.5 * math.asin(abs(k_eff) / 0.75), K)
    ratio = p["schedule_length_ratio"]
    lo, hi = (1.0 / ratio, 1.2) if K > 0 else (1.0 / 1.2, ratio)
    rows = []
    for f in np.geomspace(lo, hi, p["schedule_points"]):
        law_f = _frozen_law(design, _frozen(system, float(f)), k_eff, alpha_ref)
        r = law_f.scaling.length_ref_m / system.scaling.length_ref_m
        Kc, xc = _to_case_units(law_f.gain, law_f.x_eq, r)
        rows.append((xc[2], Kc[0], xc, law_f, 1.0 / (1.0 + np.asarray(law_f.eq.strains))))
    rows.sort(key=lambda row: row[0])
    ell = np.array([row[0] for row in rows])
    gains = np.array([row[1] for row in rows])
    x_ref = np.array([row[2] for row in rows])
    law = _law_at(design, system, equilibrium(_frozen(system, 1.0), "taut"))  # at the start
    strain_ratio = np.array([row[4] for row in rows])
    law.controller = ScheduledReelController(law.period, np.log(ell), gains, strain_ratio,
                                             x_ref[:, 1], k_eff, alpha_ref,
                                             system.scaling.length(np.array(
                                                 [t.attachment_m for t in system.tethers])),
                                             1.0 / system.scaling.theta(p["sharing_time_s"]),
                                             system.scaling.theta(p["start_ramp_s"]), design.name)
    law.params = {"program_rate_constant": K, "rate_constant": k_eff, "alpha_ref_rad": alpha_ref,
                  "schedule_length_m": [float(ell[0] * system.scaling.length_ref_m),
                                        float(ell[-1] * system.scaling.length_ref_m)],
                  "schedule_points": int(ell.size)}
    law.schedule = {"length_m": system.scaling.length_m(ell), "gain": gains,
                    "unstretched_m": system.scaling.length_m(x_ref[:, 6:]),
                    "gamma_rad": x_ref[:, 1], "frozen": [row[3] for row in rows]}
    return law


def _rupp(design: Design, system: System) -> Law:
    """``rupp``: Rupp's tension law along the case's program (:class:`RuppController`)."""
    K = _program_rate(design, system)
    law = _law_at(design, system, equilibrium(_frozen(system, 1.0), "taut"))  # at the start
    kp, kd = _radial_pd(design.params)
    law.params = {"length_stiffness_kp": kp, "length_damping_kd": kd, "rate_constant": K}
    law.controller = RuppController(law.period, system.n_tethers, K, law.x_eq[2], kp, kd,
                                    design.name)
    return law


def bind_design(design: Design, system: System, *, remaining: bool = False) -> Law:
    """Bind ``design`` to ``system``: equilibrium, linear model, gains and the loop part.

    A linear law whose closed loop is unstable on the controllable modes is refused, and so is a
    tension limit below what the system needs at rest, and a sample period longer than a tenth
    of the case's orbital period (pitch swings at 1.7 to 3.5 orbital rates: a hold that slow
    cannot follow it). ``retrieval-lqr`` and ``rupp`` follow the case's reel program, which must
    be exponential (the paper's Eq. (17) with ``K != 0``); the other laws need a constant-length
    case. On an eccentric orbit a law is designed on the circular orbit of the same mean motion
    (``law.system`` is that case) and regulates about the local vertical, or, for
    ``lqr-reel-rate`` and ``lqr-tension`` with ``reference = "periodic"``, about the periodic
    libration (:class:`~tethercontrol.loop.reference.PeriodicReference`).

    Parameters
    ----------
    design : Design
        A controller design, from :func:`tethercontrol.load_design`.
    system : System
        The case to control.
    remaining : bool, optional
        ``system`` holds the tethers that remain after a cut (default False): ``onoff`` and
        ``rate-damping`` are then bound even where no tension difference reaches pitch (one
        tether, or equal along-track offsets), and keep their radial part.

    Returns
    -------
    Law
        The design bound to the case, all nondimensional: its equilibrium, linear model and
        gain (for a linear law), derived parameters, and ``controller``, the loop part that
        :func:`tethercontrol.simulate` runs.

    Raises
    ------
    ConfigurationError
        If ``design`` is not a :class:`~tethercontrol.design.files.Design` or ``system`` not a
        :class:`~tethercontrol.System`, the sample period is too long, the law does not fit the
        case's reel program, the case has no taut equilibrium, the tension limit is too low, or
        the linear closed loop is unstable.
    """
    if not isinstance(design, Design):
        raise ConfigurationError(f"design must be a Design (tethercontrol.load_design(name)), got "
                                 f"{type(design).__name__}")
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    eccentric = system if system.orbit.eccentricity > 0.0 else None
    if eccentric is not None:  # designed on the orbit-averaged (circular) model
        system = system.replace(orbit=system.orbit.circular())
    if design.sample_period_s > 0.1 * system.orbit.period_s:
        raise ConfigurationError(
            f"design.sample_period_s = {design.sample_period_s:g} s is longer than a tenth of "
            f"{system.name!r}'s orbital period ({0.1 * system.orbit.period_s:.4g} s): a hold that "
            "slow cannot follow pitch")
    if design.law in PROGRAM_LAWS:
        return _retrieval_lqr(design, system) if design.law == "retrieval-lqr" else _rupp(design, system)
    if system.reel.program != "constant":
        raise ConfigurationError(
            f"law {design.law!r} is designed about a fixed-length equilibrium; case "
            f"{system.name!r} has reel.program={system.reel.program!r} (use a constant-length "
            "case, or a law that follows the program: retrieval-lqr)")
    eq = equilibrium(system, "taut")
    if not eq.exists:
        raise ConfigurationError(f"case {system.name!r} has no taut equilibrium to control "
                                 f"about: {eq.reason}")
    law = _law_at(design, system, eq)
    law.remaining = bool(remaining)
    _BUILDERS[design.law](law)
    if design.params.get("reference") == "periodic" and eccentric is not None:
        _periodic_reference(law, eccentric)
    if design.actuator.kind == "tension":
        rest = system.scaling.force_n(law.lam_eq)  # (with a tether's weight, if it has mass)
        need = float(np.sum(rest)) if design.law == "onoff" else float(np.max(rest))
        if need > design.actuator.tension_max_n:
            raise ConfigurationError(
                f"actuator.tension_max_n = {design.actuator.tension_max_n:g} N is below the "
                f"{need:.4g} N that {system.name!r} needs at rest"
                + (" on the loaded tether (Eq. 18)" if design.law == "onoff" else ""))
    if law.linear:
        _check_stable(law)
    return law


def _periodic_reference(law: Law, eccentric: System):
    """The law about the periodic libration of ``eccentric``
    (:class:`~tethercontrol.loop.reference.PeriodicReference`)."""
    sol = periodic_solution(eccentric)
    if not sol.exists:
        raise ConfigurationError(f"parameters.reference = \"periodic\": case {eccentric.name!r} "
                                 f"has no periodic solution: {sol.reason}")
    s_ref = np.array([measure(t, y, lam).signals
                      for t, y, lam in zip(sol.theta, sol.states, sol.tensions, strict=True)])
    law.controller = PeriodicReference(law.controller, sol.theta, s_ref,
                                       equilibrium_signals(law.eq))
    law.params = {**law.params, "reference": "periodic",
                  "periodic_max_alpha_rad": float(np.max(np.abs(sol.alpha_rad)))}


def _check_stable(law: Law):
    A, B = np.asarray(law.plant.A), np.asarray(law.plant.B)
    Ac, Bc, Tc, _, _, _ = controllable_part(A, B)
    Kc = np.real(law.gain @ Tc)
    if law.period > 0:
        Ad, Bd = zoh(Ac, Bc, law.period)
        worst = float(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ Kc))))
        bad = worst >= 1.0
        what = f"|z| = {worst:.6g} >= 1 (sampled at {law.design.sample_period_s:g} s)"
    else:
        worst = float(np.max(np.linalg.eigvals(Ac - Bc @ Kc).real))
        bad = worst >= 0.0
        what = f"Re(lambda) = {worst:.6g} >= 0"
    if bad:
        raise ConfigurationError(
            f"design {law.design.name!r} gives an unstable closed loop on {law.system.name!r}: "
            f"{what}; change its [parameters] or sample_period_s")


def actuator_part(actuator, n, scaling):
    """The loop part (:mod:`tethercontrol.loop.actuators`) of a design's ``[actuator]`` limits."""
    if actuator.kind == "tension":
        return TensionServo(n, scaling.force(actuator.tension_max_n), scaling.theta(actuator.lag_s))
    return Reel(n, scaling.length_rate(actuator.reel_rate_max_m_s),
                scaling.length_accel(actuator.reel_accel_max_m_s2))
