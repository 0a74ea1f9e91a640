"""Feedback laws for tension and reel-rate actuation, their design files and their linear design.

A design is a TOML file (the shipped ones are in ``controllers/``, found by name)::

    description = "one line"
    law = "onoff" | "rate-damping" | "lqr-tension" | "lqr-reel-rate"
    sample_period_s = 1.0            # zero-order hold; 0: continuous-time law (see closedloop)
    [actuator]
    kind = "tension" | "reel-rate"
    tension_max_n = 150.0            # tension servo: delivered tension in [0, tension_max_n]
    lag_s = 0.0                      # tension servo: first-order lag
    reel_rate_max_m_s = 1.0          # reel: |dL0/dt| limit
    reel_accel_max_m_s2 = 0.05       # reel: |d2L0/dt2| limit
    [parameters]                     # the law's own parameters (below)

Laws (all about the taut equilibrium of the case, constant tether lengths):

``onoff``
    The paper's Eq. (18): the whole tension on tether 1 while alpha' > 0, on tether 2 while
    alpha' < 0, with a hysteresis band ``hysteresis_dtheta`` on alpha' and a minimum dwell time
    ``min_dwell_s`` so that it cannot chatter. *How "T1 = Te, T2 = 0" is realised:* both tethers
    hang on tension servos; the unloaded tether's servo pays out so that it carries no load (it
    stays slack by the amount the geometry needs), and the loaded one delivers the total tension.
    A constant total ``Te`` would leave the radial motion unstable (the gravity gradient
    ``3 Omega^2`` is not opposed by a tension that does not change with length: the tension
    linearization has a real eigenvalue > 0), so the total is ``Te`` plus a radial PD on the
    distance ``L``: ``lambda = lambda_e + k_p (l - l_e) + k_d l'`` with ``k_p = 3 + w_r^2``,
    ``k_d = 2 zeta_r w_r`` (``length_frequency`` w_r in orbital rates, ``length_damping_ratio``).
``rate-damping``
    The same radial PD plus a differential tension ``lambda_1 - lambda_2 = k alpha'`` with
    ``k = 2 zeta_p omega_p l^2 / c`` for a linear pitch damping ratio ``pitch_damping_ratio``
    (the torque of a tension difference is ``(lambda_1 - lambda_2) c / l^2``), saturated so that
    the difference never exceeds the PD's total: for large swings it is Eq. (18), for small ones
    linear. ``k`` grows as ``L^2 / c``: at 100 km it saturates at any swing.
``lqr-tension``
    LQR (``control.lqr``/``control.dlqr``) on the taut linearization with tension inputs.
``lqr-reel-rate``
    LQR on the taut linearization with reel-rate inputs and the unstretched lengths as states;
    it damps the longitudinal (elastic) mode as well as pitch.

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
no out-of-plane component at the vertical). Controllability is checked per mode (PBH test); the
LQR is designed on the controllable modes (a real modal decomposition), and the uncontrollable
ones are reported instead of failing inside the Riccati solver.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import control
import numpy as np
import scipy.linalg

from . import kinematics
from .casefile import read_named_toml
from .errors import ConfigurationError
from .linearization import linearize
from .modal import modal_analysis
from .parameters import System
from .statics import Equilibrium, equilibrium

LAWS = ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")
ACTUATORS = ("tension", "reel-rate")
_ACT_KEYS = {"tension": ("kind", "tension_max_n", "lag_s"),
             "reel-rate": ("kind", "reel_rate_max_m_s", "reel_accel_max_m_s2")}
_LAW_KEYS = {
    "onoff": ("hysteresis_dtheta", "min_dwell_s", "length_frequency", "length_damping_ratio"),
    "rate-damping": ("pitch_damping_ratio", "length_frequency", "length_damping_ratio"),
    "lqr-tension": ("max_alpha_rad", "max_gamma_rad", "max_length_fraction", "max_alpha_dtheta",
                    "max_gamma_dtheta", "max_length_rate_fraction", "max_tension_fraction"),
    "lqr-reel-rate": ("max_alpha_rad", "max_gamma_rad", "max_length_fraction", "max_alpha_dtheta",
                      "max_gamma_dtheta", "max_length_rate_fraction", "max_unstretched_fraction",
                      "max_tension_fraction", "max_reel_rate_fraction"),
}
_LAW_ACTUATOR = {"onoff": "tension", "rate-damping": "tension", "lqr-tension": "tension",
                 "lqr-reel-rate": "reel-rate"}
#: a mode whose input coupling |w^H B| is below this fraction of |w| |B| is uncontrollable
PBH_TOL = 1e-9


def _number(where, key, value, minimum=None, strict=False):
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigurationError(f"{where}.{key} must be a finite number, got {value!r}")
    v = float(value)
    if minimum is not None and (v < minimum or (strict and v == minimum)):
        raise ConfigurationError(f"{where}.{key} must be {'>' if strict else '>='} {minimum:g}, "
                                 f"got {v!r}")
    return v


@dataclass(frozen=True)
class Actuator:
    """Actuator limits of a design, SI.

    ``kind="tension"``: ideal tension servo, delivered tension in ``[0, tension_max_n]`` through a
    first-order lag ``lag_s`` (0: none). ``kind="reel-rate"``: commanded ``dL0/dt`` limited to
    ``+-reel_rate_max_m_s`` and reached at no more than ``reel_accel_max_m_s2``.
    """

    kind: str
    tension_max_n: float = math.inf
    lag_s: float = 0.0
    reel_rate_max_m_s: float = math.inf
    reel_accel_max_m_s2: float = math.inf


@dataclass(frozen=True)
class Design:
    """A controller design as read from its TOML file (validated)."""

    name: str
    law: str
    sample_period_s: float
    actuator: Actuator
    params: dict = field(default_factory=dict)
    description: str = ""


def _designs_dir():
    return resources.files("tethercontrol.controllers")


def designs() -> dict[str, str]:
    """The shipped designs: ``{name: description}``."""
    out = {}
    for entry in sorted(_designs_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text())
            if "law" in data:  # estimator designs live in the same folder
                out[entry.name[:-5]] = data.get("description", "")
    return out


def load_design(name_or_path) -> Design:
    """A shipped design by name (``onoff``, ...) or a design file by path."""
    data, name = read_named_toml(name_or_path, _designs_dir(), designs(), "controller")
    return design_from_dict(data, name)


def design_from_dict(data: dict, name: str = "custom") -> Design:
    """Validate parsed design data; unknown keys, bad values and missing keys are errors."""
    top = ("description", "law", "sample_period_s", "actuator", "parameters")
    for key in data:
        if key not in top:
            raise ConfigurationError(f"unknown key {key!r} in design {name!r}; allowed: {', '.join(top)}")
    for key in ("law", "sample_period_s", "actuator", "parameters"):
        if key not in data:
            raise ConfigurationError(f"design {name!r} needs {key!r}")
    law = data["law"]
    if law not in LAWS:
        raise ConfigurationError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    period = _number("design", "sample_period_s", data["sample_period_s"], 0.0)
    act = data["actuator"]
    if not isinstance(act, dict) or "kind" not in act:
        raise ConfigurationError("[actuator] needs kind = \"tension\" or \"reel-rate\"")
    kind = act["kind"]
    if kind not in ACTUATORS:
        raise ConfigurationError(f"actuator.kind must be 'tension' or 'reel-rate', got {kind!r}")
    if kind != _LAW_ACTUATOR[law]:
        raise ConfigurationError(f"law {law!r} drives {_LAW_ACTUATOR[law]} actuators, not {kind!r}")
    for key in act:
        if key not in _ACT_KEYS[kind]:
            raise ConfigurationError(f"unknown key actuator.{key} for a {kind} actuator; allowed: "
                                     f"{', '.join(_ACT_KEYS[kind])}")
    for key in _ACT_KEYS[kind][1:]:
        if key not in act:
            raise ConfigurationError(f"actuator.{key} is required for a {kind} actuator")
    if kind == "tension":
        actuator = Actuator(kind, tension_max_n=_number("actuator", "tension_max_n",
                                                        act["tension_max_n"], 0.0, strict=True),
                            lag_s=_number("actuator", "lag_s", act["lag_s"], 0.0))
    else:
        accel = act["reel_accel_max_m_s2"]
        if isinstance(accel, float) and math.isinf(accel) and accel > 0:
            accel_v = math.inf  # no acceleration limit (needed for a continuous-time law)
        else:
            accel_v = _number("actuator", "reel_accel_max_m_s2", accel, 0.0, True)
        actuator = Actuator(kind, reel_rate_max_m_s=_number("actuator", "reel_rate_max_m_s",
                                                            act["reel_rate_max_m_s"], 0.0, True),
                            reel_accel_max_m_s2=accel_v)
    if period == 0.0:
        # a continuous-time law is evaluated inside the right-hand side: no actuator state
        if law == "onoff":
            raise ConfigurationError("law 'onoff' needs sample_period_s > 0: its hysteresis and "
                                     "dwell are a switching state between samples")
        if actuator.lag_s > 0 or math.isfinite(actuator.reel_accel_max_m_s2):
            raise ConfigurationError(
                "a continuous-time law (sample_period_s = 0) cannot model an actuator lag or an "
                "acceleration limit: set lag_s = 0 or reel_accel_max_m_s2 = inf")
    params = data["parameters"]
    if not isinstance(params, dict):
        raise ConfigurationError("[parameters] must be a table")
    for key in params:
        if key not in _LAW_KEYS[law]:
            raise ConfigurationError(f"unknown key parameters.{key} for law {law!r}; allowed: "
                                     f"{', '.join(_LAW_KEYS[law])}")
    missing = [k for k in _LAW_KEYS[law] if k not in params]
    if missing:
        raise ConfigurationError(f"law {law!r} needs parameters.{', parameters.'.join(missing)}")
    clean = {}
    for key, value in params.items():
        nonneg = key in ("hysteresis_dtheta", "min_dwell_s")
        clean[key] = _number("parameters", key, value, 0.0, strict=not nonneg)
    desc = data.get("description", "")
    return Design(name=name, law=law, sample_period_s=period, actuator=actuator, params=clean,
                  description=str(desc))


# --------------------------------------------------------------------------- controllability


def _real_modal_basis(A, idx, w, V):
    """Real basis of the span of the eigenvectors ``idx`` (each complex pair by Re and Im)."""
    cols = []
    for i in idx:
        if abs(w[i].imag) > 1e-12 * max(1.0, abs(w[i])):
            if w[i].imag > 0:
                cols += [V[:, i].real, V[:, i].imag]
        else:
            cols.append(V[:, i].real)
    return np.array(cols).T if cols else np.zeros((A.shape[0], 0))


def controllability(A, B):
    """Per-eigenvalue PBH test: ``(eigenvalues, controllable flags)``.

    Mode i is uncontrollable if its left eigenvector w_i has ``|w_i^H B| <= PBH_TOL |w_i| |B|``.
    """
    w, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    nb = np.linalg.norm(B)
    flags = []
    for i in range(w.size):
        coupling = np.linalg.norm(W[i] @ B)
        flags.append(bool(coupling > PBH_TOL * np.linalg.norm(W[i]) * max(nb, 1e-300)))
    return w, np.array(flags), V


def controllable_part(A, B):
    """``(Ac, Bc, Tc, Pc, w, flags)``: the controllable modes in real modal coordinates.

    ``x ~ Tc z`` on the controllable subspace and ``z = Pc x`` (rows of ``T^-1``), so a gain
    ``Kc`` on ``z`` is ``K = Kc Pc`` on ``x``. Pairs are kept together.
    """
    w, flags, V = controllability(A, B)
    # a complex pair is controllable if either member is (they are conjugate)
    for i in range(w.size):
        if abs(w[i].imag) > 0:
            j = int(np.argmin(np.abs(w - np.conj(w[i])) + np.eye(w.size)[i] * 1e300))
            flags[i] = flags[j] = flags[i] or flags[j]
    c_idx = [i for i in range(w.size) if flags[i]]
    u_idx = [i for i in range(w.size) if not flags[i]]
    Tc = _real_modal_basis(A, c_idx, w, V)
    Tu = _real_modal_basis(A, u_idx, w, V)
    T = np.hstack([Tc, Tu])
    Ti = np.linalg.inv(T)
    Pc = Ti[: Tc.shape[1]]
    return Pc @ A @ Tc, Pc @ B, Tc, Pc, w, flags


# --------------------------------------------------------------------------- controllers


@dataclass
class Measurement:
    """What a controller sees at a sample: spherical state and tensions, nondimensional."""

    theta: float
    x: np.ndarray  # [alpha, gamma, l, alpha', gamma', l', l0_1..l0_N]
    tension: np.ndarray  # nondimensional tensions


def measure(theta, y, lam) -> Measurement:
    """The true state (Cartesian ``y``) as the controllers' spherical coordinates."""
    a, g, ell, da, dg, dl = kinematics.angles(y[:3], y[3:6])
    return Measurement(theta, np.concatenate([[a, g, ell, da, dg, dl], y[6:]]), np.asarray(lam))


class Controller:
    """Base class: a law bound to a system and its taut equilibrium (nondimensional)."""

    def __init__(self, design: Design, system: System):
        if system.reel.program != "constant":
            raise ConfigurationError(
                f"controllers are designed about a fixed-length equilibrium; case {system.name!r} "
                f"has reel.program={system.reel.program!r} (use a constant-length case)"
            )
        self.design = design
        self.system = system
        self.scaling = system.scaling
        self.n = system.n_tethers
        self.eq: Equilibrium = equilibrium(system, "taut")
        if not self.eq.exists:
            raise ConfigurationError(f"case {system.name!r} has no taut equilibrium to control "
                                     f"about: {self.eq.reason}")
        sc = self.scaling
        a, g, ell = kinematics.angles(self.eq.state[:3])
        self.x_eq = np.concatenate([[a, g, ell, 0.0, 0.0, 0.0], self.eq.state[6:]])
        self.lam_eq = np.array([sc.force(t) for t in self.eq.tensions_n])
        self.period = design.sample_period_s * sc.orbital_rate_rad_s  # in theta
        self.switch_state = 0  # laws with a discrete state override this
        self.switches = 0

    def command(self, meas: Measurement) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # linear description for the design report: u = u_eq - K (x - x_eq), or None
    gain: np.ndarray | None = None
    plant: control.StateSpace | None = None


def _radial_pd(params):
    wr, zr = params["length_frequency"], params["length_damping_ratio"]
    return 3.0 + wr * wr, 2.0 * zr * wr


class OnOff(Controller):
    """The paper's Eq. (18) with hysteresis, minimum dwell and a radial PD on the total tension."""

    def __init__(self, design, system):
        super().__init__(design, system)
        self.kp, self.kd = _radial_pd(design.params)
        self.band = design.params["hysteresis_dtheta"]
        self.dwell = design.params["min_dwell_s"] * self.scaling.orbital_rate_rad_s
        self.last_switch = -math.inf
        c = [t.attachment_m[2] for t in system.tethers]
        if self.n != 2 or not (c[0] > 0 > c[1]):
            raise ConfigurationError("onoff (Eq. 18) needs two tethers, tether 1 forward (c > 0) and "
                                     "tether 2 aft (c < 0)")
        self.switch_state = 0  # 0: not yet decided; 1 or 2: the loaded tether

    def total(self, meas):
        dl = meas.x[2] - self.x_eq[2]
        return float(np.sum(self.lam_eq) + self.kp * dl + self.kd * meas.x[5])

    def command(self, meas):
        rate = meas.x[3]
        want = self.switch_state
        if rate > self.band:
            want = 1
        elif rate < -self.band:
            want = 2
        elif want == 0:
            want = 1 if rate >= 0 else 2
        if want != self.switch_state and (self.switch_state == 0
                                          or meas.theta - self.last_switch >= self.dwell):
            if self.switch_state != 0:
                self.switches += 1
            self.switch_state = want
            self.last_switch = meas.theta
        lam = np.zeros(2)
        lam[self.switch_state - 1] = self.total(meas)
        return lam


class LinearFeedback(Controller):
    """``u = u_eq - K (x - x_eq)`` on the spherical state (the linear laws)."""

    inputs = "tension"

    def __init__(self, design, system):
        super().__init__(design, system)
        self.plant = linearize(system, self.eq, inputs=self.inputs)
        self.u_eq = self.lam_eq if self.inputs == "tension" else np.zeros(self.n)
        self.nx = self.plant.nstates

    def command(self, meas):
        return self.u_eq - self.gain @ (meas.x[: self.nx] - self.x_eq[: self.nx])


class RateDamping(LinearFeedback):
    """Radial PD on the total tension plus a differential tension proportional to alpha'."""

    def __init__(self, design, system):
        super().__init__(design, system)
        kp, kd = _radial_pd(design.params)
        c = [t.attachment_m[2] / self.scaling.length_ref_m for t in system.tethers]
        if self.n != 2 or not (c[0] > 0 > c[1]):
            raise ConfigurationError("rate-damping needs two tethers, tether 1 forward (c > 0) and "
                                     "tether 2 aft (c < 0)")
        ell = self.x_eq[2]
        w_pitch = math.sqrt(3.0)
        k = 2.0 * design.params["pitch_damping_ratio"] * w_pitch * ell**2 / (0.5 * (c[0] - c[1]))
        K = np.zeros((2, 6))
        K[:, 2] = -kp / 2  # half the radial PD on each tether: pull harder when farther out
        K[:, 5] = -kd / 2
        K[0, 3] = -k / 2  # tether 1 pulls more while alpha' > 0
        K[1, 3] = k / 2
        self.gain = K  # the small-signal law; command() adds the saturation
        self.kp, self.kd, self.k_rate = kp, kd, k

    def command(self, meas):
        """The linear law, saturated by shifting the radial PD's total between the tethers: the
        differential part never exceeds the total, so neither tether pushes and the total stays
        what the radial loop asks (Eq. 18 is the fully saturated case)."""
        total = float(np.sum(self.lam_eq) + self.kp * (meas.x[2] - self.x_eq[2])
                      + self.kd * meas.x[5])
        total = max(total, 0.0)
        lam1 = min(max(0.5 * (total + self.k_rate * meas.x[3]), 0.0), total)
        return np.array([lam1, total - lam1])


def _bryson(values):
    return np.diag([1.0 / v**2 for v in values])


class LQR(LinearFeedback):
    """LQR on the controllable modes of the taut linearization (continuous or ZOH-discrete)."""

    def __init__(self, design, system):
        super().__init__(design, system)
        p = design.params
        ell = self.x_eq[2]  # nondimensional length: the fractions scale with it
        qs = [p["max_alpha_rad"], p["max_gamma_rad"], p["max_length_fraction"] * ell,
              p["max_alpha_dtheta"], p["max_gamma_dtheta"], p["max_length_rate_fraction"] * ell]
        if self.inputs == "reel-rate":
            qs += [p["max_unstretched_fraction"] * ell] * self.n
            rs = [p["max_reel_rate_fraction"] * ell] * self.n
        else:
            rs = [p["max_tension_fraction"] * float(np.sum(self.lam_eq))] * self.n
        Q, R = _bryson(qs), _bryson(rs)
        if self.inputs == "reel-rate":
            # weigh each tether's tension excursion (its stretch): this is what the elastic mode
            # moves, and what a slack tether loses
            Ct = np.asarray(self.plant.C)[3:3 + self.n]
            Q = Q + Ct.T @ _bryson([p["max_tension_fraction"] * lam for lam in self.lam_eq]) @ Ct
        A, B = np.asarray(self.plant.A), np.asarray(self.plant.B)
        Ac, Bc, Tc, Pc, w, flags = controllable_part(A, B)
        self.controllable = flags
        self.eigenvalues = w
        Qc = Tc.T @ Q @ Tc
        Qc = 0.5 * (Qc + Qc.T)  # symmetric to the last bit, as the Riccati solvers require
        if self.period > 0:
            sysd = control.c2d(control.ss(Ac, Bc, np.eye(Ac.shape[0]), 0), self.period, "zoh")
            Kc, _, _ = control.dlqr(np.asarray(sysd.A), np.asarray(sysd.B), Qc, R)
        else:
            Kc, _, _ = control.lqr(Ac, Bc, Qc, R)
        self.gain = np.real(np.asarray(Kc) @ Pc)


class LQRTension(LQR):
    inputs = "tension"


class LQRReelRate(LQR):
    inputs = "reel-rate"


_CLASSES = {"onoff": OnOff, "rate-damping": RateDamping, "lqr-tension": LQRTension,
            "lqr-reel-rate": LQRReelRate}


def make_controller(design: Design, system: System) -> Controller:
    """Bind ``design`` to ``system`` (computes the equilibrium, the linear model and the gains).

    A linear law whose closed loop is unstable on the controllable modes is refused.
    """
    ctrl = _CLASSES[design.law](design, system)
    if design.actuator.kind == "tension":
        need = (float(np.sum(ctrl.eq.tensions_n)) if design.law == "onoff"
                else float(np.max(ctrl.eq.tensions_n)))
        if need > design.actuator.tension_max_n:
            raise ConfigurationError(
                f"actuator.tension_max_n = {design.actuator.tension_max_n:g} N is below the "
                f"{need:.4g} N that {system.name!r} needs at rest"
                + (" on the loaded tether (Eq. 18)" if design.law == "onoff" else ""))
    if isinstance(ctrl, LinearFeedback):
        A, B = np.asarray(ctrl.plant.A), np.asarray(ctrl.plant.B)
        Ac, Bc, Tc, _, _, _ = controllable_part(A, B)
        Kc = np.real(ctrl.gain @ Tc)
        if ctrl.period > 0:
            d = control.c2d(control.ss(Ac, Bc, np.eye(Ac.shape[0]), 0), ctrl.period, "zoh")
            z = np.linalg.eigvals(np.asarray(d.A) - np.asarray(d.B) @ Kc)
            worst = float(np.max(np.abs(z)))
            bad = worst >= 1.0
            what = f"|z| = {worst:.6g} >= 1 (sampled at {design.sample_period_s:g} s)"
        else:
            ev = np.linalg.eigvals(Ac - Bc @ Kc)
            worst = float(np.max(ev.real))
            bad = worst >= 0.0
            what = f"Re(lambda) = {worst:.6g} >= 0"
        if bad:
            raise ConfigurationError(
                f"design {design.name!r} gives an unstable closed loop on {system.name!r}: "
                f"{what}; change its [parameters] or sample_period_s")
    return ctrl


# --------------------------------------------------------------------------- design analysis


def closed_loop_matrices(ctrl: LinearFeedback):
    """Closed loop ``(Acl, Bd, Ad, continuous_equivalent)`` of a linear law on its plant."""
    sys = ctrl.plant
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    K = ctrl.gain
    if ctrl.period > 0:
        d = control.c2d(control.ss(A, B, np.eye(A.shape[0]), 0), ctrl.period, "zoh")
        Ad, Bd = np.asarray(d.A), np.asarray(d.B)
        Acl = Ad - Bd @ K
        cont = np.real(scipy.linalg.logm(Acl)) / ctrl.period
        return Acl, Bd, Ad, cont
    return A - B @ K, B, A, A - B @ K


def loop_transfers(ctrl: LinearFeedback):
    """Loop transfers ``L_j`` broken at each plant input (the other loops closed), and a frequency
    grid (orbital rates) for them.

    Built on the controllable modes only: the uncontrollable roll sits on the imaginary axis (unit
    circle) and would put a pole on the frequency axis without changing any loop.
    """
    A, B = np.asarray(ctrl.plant.A), np.asarray(ctrl.plant.B)
    Ac, Bc, Tc, _, w, flags = controllable_part(A, B)
    Kc = np.real(ctrl.gain @ Tc)
    dt = ctrl.period if ctrl.period > 0 else 0
    if dt:
        d = control.c2d(control.ss(Ac, Bc, np.eye(Ac.shape[0]), 0), dt, "zoh")
        Ac, Bc = np.asarray(d.A), np.asarray(d.B)
    mags = np.abs(w[flags])
    lo = 1e-3 * max(min(mags[mags > 1e-9], default=1.0), 1e-3)
    hi = 0.999 * math.pi / dt if dt else 100.0 * max(mags.max(), 1.0)
    omega = np.logspace(np.log10(lo), np.log10(hi), 20000)
    loops = []
    for j in range(Bc.shape[1]):
        others = [k for k in range(Bc.shape[1]) if k != j]
        Aj = Ac - Bc[:, others] @ Kc[others]
        loops.append(control.ss(Aj, Bc[:, [j]], Kc[[j]], 0, dt) if dt
                     else control.ss(Aj, Bc[:, [j]], Kc[[j]], 0))
    return loops, omega


def loop_margins(ctrl: LinearFeedback):
    """Gain and phase margins of each loop broken at the plant input (others closed).

    Computed from each loop's frequency response on a dense grid (``control.frd`` and
    ``control.stability_margins``). A gain margin below 1 is a gain-*reduction* margin: the loop is
    conditionally stable and tolerates gains down to that factor.
    """
    loops, omega = loop_transfers(ctrl)
    scale = ctrl.scaling.orbital_rate_rad_s  # loop frequencies from orbital rates to rad/s
    out = []
    for j, Lj in enumerate(loops):
        frd = control.frd(Lj, omega)
        gm, pm, _, wpc, wgc, _ = control.stability_margins(frd)
        # the stability margin min |1 + L| on the grid (the distance of the Nyquist curve from -1)
        sm = float(np.min(np.abs(1.0 + np.asarray(frd.frdata).ravel())))

        def fin(v, k=1.0):
            return float(v) * k if np.isfinite(v) else None

        out.append({
            "input": ctrl.plant.input_labels[j],
            "gain_margin": fin(gm),
            "gain_margin_db": float(20 * np.log10(gm)) if np.isfinite(gm) and gm > 0 else None,
            # python-control's phase margin, and the angular distance of L at the gain crossover
            # from -180 deg; the stability margin min |1 + L| is the robust measure of both
            "phase_margin_deg": fin(pm),
            "phase_distance_deg": abs(((float(pm) + 180.0) % 360.0) - 180.0) if np.isfinite(pm) else None,
            "stability_margin": fin(sm),
            "phase_crossover_rad_s": fin(wpc, scale),
            "gain_crossover_rad_s": fin(wgc, scale),
        })
    return out, loops


def _eig_pairs(w):
    return [[float(v.real), float(v.imag)] for v in sorted(w, key=lambda z: (abs(z), z.imag))]


def design_report(design: Design, system: System) -> dict:
    """The ``design --json`` object: gains, open/closed loop, uncontrollable modes, margins."""
    ctrl = make_controller(design, system)
    sc = system.scaling
    l_eq = sc.length(ctrl.eq.length_m)
    inputs = "tension" if design.actuator.kind == "tension" else "reel-rate"
    plant = linearize(system, ctrl.eq, inputs=inputs)
    A, B = np.asarray(plant.A), np.asarray(plant.B)
    w, flags, _ = controllability(A, B)
    open_modes = modal_analysis(plant, sc.orbital_rate_rad_s, l_eq)
    report = {
        "controller": design.name,
        "law": design.law,
        "case": system.name,
        "sample_period_s": design.sample_period_s,
        "actuator": design.actuator.__dict__,
        "equilibrium": ctrl.eq.to_dict(),
        "gain": None,
        "open_loop": {"eigenvalues": _eig_pairs(w), "modes": [m.to_dict() for m in open_modes]},
        "closed_loop": None,
        "uncontrollable": [],
        "margins": None,
        "notes": [],
    }
    unc = [wi for wi, f in zip(w, flags, strict=True) if not f]
    for m in open_modes:
        lam = m.eigenvalue
        if any(abs(lam - u) < 1e-9 * max(1.0, abs(lam)) or abs(np.conj(lam) - u) < 1e-9 * max(1.0, abs(lam))
               for u in unc):
            report["uncontrollable"].append({"name": m.name, "eigenvalue": [lam.real, lam.imag],
                                             "omega": m.omega})
    if not isinstance(ctrl, LinearFeedback):
        report["notes"].append(
            "nonlinear switching law (Eq. 18): no linear closed loop or margins; its radial PD "
            f"(k_p = {ctrl.kp:.4g}, k_d = {ctrl.kd:.4g}) keeps the distance L bounded")
        report["gain"] = {"length_stiffness_kp": ctrl.kp, "length_damping_kd": ctrl.kd,
                          "hysteresis_dtheta": ctrl.band, "min_dwell_s": design.params["min_dwell_s"]}
        return report
    report["gain"] = {"matrix": ctrl.gain.tolist(), "inputs": list(plant.input_labels),
                      "states": list(plant.state_labels),
                      "law": "u = u_eq - K (x - x_eq), nondimensional (see README)"}
    Acl, _, _, cont = closed_loop_matrices(ctrl)
    wcl = np.linalg.eigvals(Acl)
    cl_sys = control.ss(cont, np.zeros((cont.shape[0], 0)), np.eye(3, cont.shape[0]),
                        np.zeros((3, 0)), states=list(plant.state_labels))
    cl_modes = modal_analysis(cl_sys, sc.orbital_rate_rad_s, l_eq)
    wc = np.log(wcl.astype(complex)) / ctrl.period if ctrl.period > 0 else wcl
    # the uncontrollable modes keep their open-loop eigenvalues; judge stability on the rest
    keep = [k for k, z in enumerate(wc) if not any(abs(z - u) < 1e-6 * max(1.0, abs(u)) for u in unc)]
    report["closed_loop"] = {
        "eigenvalues": _eig_pairs(wc),
        "discrete_eigenvalues": _eig_pairs(wcl) if ctrl.period > 0 else None,
        "max_real_part_controllable": float(np.max(wc[keep].real)) if keep else None,
        "max_abs_discrete_eigenvalue_controllable": (float(np.max(np.abs(wcl[keep])))
                                                     if ctrl.period > 0 and keep else None),
        "stable_except_uncontrollable": bool(keep) and bool(np.max(wc[keep].real) < 0),
        "modes": [m.to_dict() for m in cl_modes],
    }
    margins, _ = loop_margins(ctrl)
    report["margins"] = margins
    return report
