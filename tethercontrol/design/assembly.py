"""From what a user passes as ``controller=`` to the loop parts that the runner runs.

:func:`assemble_controller` accepts

* a shipped design name, a design file path or a :class:`~tethercontrol.design.files.Design`;
* a python-control LTI system (``StateSpace``, ``TransferFunction``, a static gain
  ``control.ss([], [], [], D, dt=T)``). Its **input labels** name signals of
  :mod:`tethercontrol.problem.signals` (the state and output labels of ``linearize(..., units="si")``),
  its **output labels** the commands (``tension_cmd_J_n`` or ``reel_rate_J_m_s``). Signals and
  commands are deviations from the taut equilibrium: ``u = u_eq + y_controller``. A discrete
  system runs at its ``dt``; a continuous one runs continuously, or discretized (ZOH, python-
  control's ``sample_system``) at ``sample_period_s`` if that is given;
* a numpy gain ``K`` with ``inputs="tension" | "reel-rate"`` and ``units="si" |
  "nondimensional"``: ``u = u_eq - K (x - x_eq)`` on the states of
  ``linearize(system, equilibrium(system), inputs, units)``;
* an :class:`~tethercontrol.design.lqr.LQRDesign` (from :func:`tethercontrol.design_lqr`) or a loop part
  of :mod:`tethercontrol.loop.controllers` itself;
* any object with ``inputs``, ``outputs``, ``sample_period_s`` and ``__call__(time_s, values)``
  (absolute SI values in, absolute SI commands out), run per sample
  (:class:`~tethercontrol.loop.controllers.UserController`).

Actuator limits (``actuator=``, a dict with the keys of a design file's ``[actuator]``): a
shipped design brings its own; for the others the default is the shipped ``lqr-tension`` or
``lqr-reel-rate`` design's ``[actuator]``, for the kind the controller commands.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigurationError
from ..linear.equilibria import equilibrium
from ..linear.linearization import linearize
from ..loop.controllers import LinearController, OnOffController, UserController
from ..problem import signals
from ..problem.parameters import System
from .files import Design, actuator_from_dict, load_design, number
from .laws import actuator_part, bind_design
from .lqr import LQRDesign, equilibrium_commands, equilibrium_signals, gain_controller

__all__ = ["default_actuator", "assemble_controller", "as_statespace"]

_DEFAULT_ACTUATOR_DESIGN = {"tension": "lqr-tension", "reel-rate": "lqr-reel-rate"}


def default_actuator(kind: str) -> dict:
    """The ``[actuator]`` table of the shipped design for actuator ``kind``."""
    act = load_design(_DEFAULT_ACTUATOR_DESIGN[kind]).actuator
    keys = ("tension_max_n", "lag_s") if kind == "tension" else ("reel_rate_max_m_s",
                                                                 "reel_accel_max_m_s2")
    return {"kind": kind, **{k: getattr(act, k) for k in keys}}


def _actuator_design(kind, actuator):
    """A validated :class:`~tethercontrol.design.files.Actuator` of ``kind``: the shipped default
    with the keys of ``actuator`` (a dict) over it."""
    if actuator is not None and not isinstance(actuator, dict):
        raise ConfigurationError(f"actuator must be a dict of [actuator] keys, got "
                                 f"{type(actuator).__name__}")
    actuator = dict(actuator or {})
    if actuator.get("kind", kind) != kind:
        raise ConfigurationError(f"actuator.kind = {actuator['kind']!r}, but the controller "
                                 f"commands {kind!r}")
    return actuator_from_dict({**default_actuator(kind), **actuator, "kind": kind})


def _period(sample_period_s):
    if sample_period_s is None:
        return None
    return number("simulate", "sample_period_s", sample_period_s, 0.0, strict=True)


def assemble_controller(controller, system: System, *, inputs=None, units="si", actuator=None,
                        sample_period_s=None, remaining=False):
    """``(controller part, actuator part, info)`` for ``controller`` on ``system``
    (``(None, None, None)`` for ``None``). ``info`` describes it for the result's summary.
    ``remaining``: ``system`` holds the tethers that remain after a cut
    (:func:`~tethercontrol.design.laws.bind_design`)."""
    if controller is None:
        if actuator is not None or inputs is not None:
            raise ConfigurationError("actuator= and inputs= need a controller")
        return None, None, None
    if isinstance(controller, Design) or isinstance(controller, str) or hasattr(controller, "__fspath__"):
        if actuator is not None or inputs is not None or sample_period_s is not None \
                or units != "si":
            raise ConfigurationError("a design file brings its own actuator and sample period; "
                                     "actuator=, inputs=, units= and sample_period_s= are for "
                                     "user controllers")
        design = controller if isinstance(controller, Design) else load_design(controller)
        law = bind_design(design, system, remaining=remaining)
        info = {"name": design.name, "law": design.law, "actuator": design.actuator.kind,
                "sample_period_s": design.sample_period_s}
        return law.controller, actuator_part(design.actuator, system.n_tethers, system.scaling), info
    _check_arguments(controller, inputs, units, sample_period_s)
    part, info = _user_part(controller, system, inputs, units, sample_period_s)
    owner = getattr(part, "system", None)
    # a part bound to the massless twin of a case with mass runs on it as bound: the massless
    # model's gains and operating point (a study of what the tether's weight does to it)
    if owner is not None and owner != system and owner != system.without_mass():
        raise ConfigurationError(f"the controller was designed for case {owner.name!r}, not for "
                                 f"{system.name!r} (its gains and equilibrium are that case's)")
    period_s = system.scaling.time_s(part.period)
    act = _actuator_design(part.kind, actuator)
    if part.kind == "tension":
        # (the tensions at rest carry a tether's weight, if it has mass)
        need = float(np.max(system.scaling.force_n(
            equilibrium_commands(equilibrium(system, "taut"), "tension"))))
        if need > act.tension_max_n:
            raise ConfigurationError(
                f"actuator tension_max_n = {act.tension_max_n:g} N is below the {need:.4g} N that "
                f"{system.name!r} needs at rest; pass actuator={{'tension_max_n': ...}}")
    if part.period == 0.0 and (act.lag_s > 0 or math.isfinite(act.reel_accel_max_m_s2)):
        raise ConfigurationError(
            "a continuous-time controller cannot model an actuator lag or an acceleration limit: "
            "pass actuator={'lag_s': 0} or {'reel_accel_max_m_s2': float('inf')}, or a "
            "sample_period_s")
    info = {**info, "actuator": part.kind, "sample_period_s": period_s}
    return part, actuator_part(act, system.n_tethers, system.scaling), info


def _check_arguments(controller, inputs, units, sample_period_s):
    """Refuse the arguments that do not apply to this kind of controller (never ignore them)."""
    gain = isinstance(controller, np.ndarray)
    if inputs is not None and not gain:
        raise ConfigurationError("inputs= is for a numpy gain; this controller names its own inputs")
    if units != "si" and not gain:
        raise ConfigurationError(f"units={units!r} is for a numpy gain; other controllers speak SI "
                                 "(their labels are those of linearize(..., units='si'))")
    fixed = isinstance(controller, LQRDesign | LinearController | OnOffController | UserController)
    if sample_period_s is not None and fixed:
        raise ConfigurationError("sample_period_s= cannot change a designed controller's sample "
                                 "period; design it at the period you want")
    own = getattr(controller, "sample_period_s", None) if not fixed and not gain else None
    if sample_period_s is not None and own is not None and not isinstance(own, bool) \
            and own != sample_period_s:
        raise ConfigurationError(f"the controller object's sample_period_s = {own!r} and "
                                 f"sample_period_s={sample_period_s!r} disagree; give one")


def _user_part(controller, system, inputs, units, sample_period_s):
    """The loop part of a user's controller and its summary."""
    period_s = _period(sample_period_s)
    if isinstance(controller, LQRDesign):
        controller = controller.controller
    if isinstance(controller, LinearController | OnOffController | UserController):
        return controller, {"name": getattr(controller, "name", type(controller).__name__),
                            "law": type(controller).__name__}
    if isinstance(controller, np.ndarray):
        return _gain_part(controller, system, inputs, units, period_s), {"name": "gain", "law": "gain"}
    try:
        import control
    except ImportError:  # pragma: no cover - a dependency
        control = None
    if control is not None and isinstance(controller, control.LTI):
        return _lti_part(controller, system, period_s), {"name": controller.name or "lti",
                                                        "law": type(controller).__name__}
    if callable(controller) and all(hasattr(controller, a) for a in ("inputs", "outputs")):
        return _object_part(controller, system, period_s), {
            "name": getattr(controller, "name", type(controller).__name__), "law": "user"}
    raise ConfigurationError(
        "controller must be a design name or file, a Design, a python-control LTI system, a numpy "
        "gain, a design_lqr result, or an object with inputs, outputs, sample_period_s and "
        f"__call__(time_s, values); got {type(controller).__name__}")


def _gain_part(K, system, inputs, units, period_s):
    if inputs not in ("tension", "reel-rate"):
        raise ConfigurationError(f"a numpy gain needs inputs='tension' or 'reel-rate', got {inputs!r}")
    if units not in ("si", "nondimensional"):
        raise ConfigurationError(f"units must be 'si' or 'nondimensional', got {units!r}")
    if period_s is None:
        raise ConfigurationError("a numpy gain needs sample_period_s (> 0)")
    eq = equilibrium(system, "taut")
    plant = linearize(system, eq, inputs=inputs)
    n = system.n_tethers
    K = np.asarray(K, dtype=float)
    if K.shape != (n, plant.nstates):
        labels = signals.state_labels(plant.nstates - 6, units)
        raise ConfigurationError(f"gain K must have shape ({n}, {plant.nstates}) for {inputs} "
                                 f"inputs (states {', '.join(labels)}), got {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ConfigurationError("gain K has non-finite entries")
    sc = system.scaling
    if units == "si":
        sx = signals.signal_scales(sc, n)[: plant.nstates]
        K = K @ np.diag(sx) / signals.command_scale(sc, inputs)
    return gain_controller(K, eq, inputs, sc.theta(period_s), name="gain")


def _lti_part(sys, system, period_s):
    import control

    n = system.n_tethers
    sc = system.scaling
    ss = as_statespace(sys)
    in_idx = signals.signal_index(ss.input_labels, n)
    kind, out_idx = signals.command_index(ss.output_labels, n)
    dt = ss.dt
    if dt is True:
        raise ConfigurationError("a discrete controller needs a numeric dt (its sample period in s)")
    if dt not in (0, None) and period_s is not None and abs(dt - period_s) > 1e-12 * dt:
        raise ConfigurationError(f"the controller is discrete with dt = {dt:g} s; sample_period_s = "
                                 f"{period_s:g} s disagrees (leave it out)")
    if not dt and period_s is not None:
        ss = control.sample_system(ss, period_s, method="zoh")
        dt = period_s
    A, B, C, D = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C, ss.D))
    s_scale = signals.signal_scales(sc, n)
    u_scale = signals.command_scale(sc, kind)
    # y_si = C x + D e_si with e_si = s_scale e_nd: u_nd = y_si / u_scale
    M = np.zeros((in_idx.size, s_scale.size))
    M[np.arange(in_idx.size), in_idx] = s_scale[in_idx]
    Sel = np.zeros((n, out_idx.size))
    Sel[out_idx, np.arange(out_idx.size)] = 1.0 / u_scale
    eq = equilibrium(system, "taut")
    u_eq = equilibrium_commands(eq, kind)
    if dt:
        period = sc.theta(dt)
        Bm = B
    else:  # continuous in s: d/dtheta = d/dt / Omega
        period = 0.0
        A, Bm = sc.per_theta(A), sc.per_theta(B)
    return LinearController(kind, period, A, Bm, Sel @ C, Sel @ D, M, equilibrium_signals(eq), u_eq,
                            name=ss.name or "lti", system=system)


def as_statespace(sys):
    """``sys`` as a ``control.StateSpace`` with its labels. A MIMO transfer function is realized
    element by element (python-control's own MIMO conversion needs Slycot): each SISO entry
    ``G_ij`` gets its own states, driven by input j and summed into output i. The realization is
    not minimal, which does not matter for running it."""
    import control

    if isinstance(sys, control.StateSpace):
        return sys
    if not isinstance(sys, control.TransferFunction) or sys.issiso():
        return control.ss(sys, inputs=sys.input_labels, outputs=sys.output_labels, name=sys.name)
    p, m = sys.noutputs, sys.ninputs
    blocks = [[control.ss(control.tf(sys.num_array[i, j], sys.den_array[i, j], sys.dt))
               for j in range(m)] for i in range(p)]
    nxs = [b.nstates for row in blocks for b in row]
    A = np.zeros((sum(nxs), sum(nxs)))
    B = np.zeros((sum(nxs), m))
    C = np.zeros((p, sum(nxs)))
    D = np.zeros((p, m))
    k = 0
    for i in range(p):
        for j in range(m):
            b = blocks[i][j]
            q = b.nstates
            A[k:k + q, k:k + q] = b.A
            B[k:k + q, j] = np.asarray(b.B).ravel()
            C[i, k:k + q] = np.asarray(b.C).ravel()
            D[i, j] = float(np.asarray(b.D).ravel()[0])
            k += q
    return control.ss(A, B, C, D, sys.dt, inputs=sys.input_labels, outputs=sys.output_labels,
                      name=sys.name)


def _object_part(obj, system, period_s):
    n = system.n_tethers
    sc = system.scaling
    period_s = period_s if period_s is not None else getattr(obj, "sample_period_s", None)
    if period_s is None:
        raise ConfigurationError("a controller object needs a sample_period_s attribute (or pass "
                                 "sample_period_s=)")
    period_s = number("controller", "sample_period_s", period_s, 0.0, strict=True)
    in_idx = signals.signal_index(list(obj.inputs), n)
    kind, out_idx = signals.command_index(list(obj.outputs), n)
    eq = equilibrium(system, "taut")
    u_eq = equilibrium_commands(eq, kind)
    return UserController(obj, kind, sc.theta(period_s), sc, in_idx,
                          signals.signal_scales(sc, n)[in_idx], out_idx,
                          signals.command_scale(sc, kind), u_eq,
                          getattr(obj, "name", type(obj).__name__))
