"""The records the compiled model reads: the model's parameters and the actuator table.

Nondimensional throughout (:mod:`tethercontrol.problem.scaling`): lengths in ``L_ref``,
forces in ``m Omega^2 L_ref``, time the orbit angle ``theta``.

:data:`TETHER` is the record of one tether, and a model is a structured array of them, one per
tether (numba reads a record's fields as a struct, with none of the reference counting a tuple
of arrays costs on every call of the right-hand side). The fields of tether ``j``'s record:

``P`` (3,)
    attachment point ``p_j``;
``delta``
    axial stiffness ``E_j A_j / (m Omega^2 L_ref)``;
``eta``
    Kelvin-Voigt retardation time ``Omega tau_j``;
``kreel``
    the exponential reel program's ``K`` (paper Eq. 17: ``l_j0' = -K l_j0``);
``beads`` (int)
    interior point masses of a tether with mass (0: massless, the paper's model);
``sigma``
    mass per unstretched length ``rho A L_ref / m`` (0 for a massless tether);
``first`` (int)
    index of the tether's first bead among all beads (the beads are numbered tether by tether);
``ecc``, ``m0``
    the orbit's eccentricity and its mean anomaly at ``theta = 0`` (the same in every record;
    :mod:`tethercontrol.model.orbit`; 0 and 0: a circular orbit, Hill's equations);
``cd_tether``
    the tether's drag coefficient ``Cd d L_ref^2 / (2 m)`` [m^3/kg] (0: no drag on it);
``drag`` (int), ``cd_sub``, ``radius``, ``r_earth``, ``earth_rate``, ``incl``, ``argp``
    the air, the same in every record (:mod:`tethercontrol.model.drag`; ``drag = 0``: none):
    the subsatellite's ``Cd A L_ref / (2 m)`` [m^3/kg], the orbit's semi-major axis and the
    Earth's radius [L_ref], the air's rotation rate [Omega] (0: at rest in the inertial frame),
    the inclination and argument of perigee [rad];
``atm_n`` (int), ``atm_h`` (:data:`N_KNOTS`,), ``atm_lnrho`` (:data:`N_KNOTS`,)
    the air's density profile, the same in every record: ``atm_n`` knots of altitude [L_ref]
    and ``ln rho`` [kg/m^3];
``winch`` (int), ``w_base`` (int), ``w_mass``, ``w_visc``, ``w_coul``, ``w_cspeed``, ...
    the tether's winch (:mod:`tethercontrol.model.winch`; ``winch = 0``: none): the index of
    the winch states in the state vector (the same in every record), and, on the tether's
    line, the drum's inertia as a mass, its viscous and dry friction, the dry friction's speed
    scale, and ``w_fmax``, ``w_vmax``, ``w_kp``, ``w_ki``, ``w_tgain``, ``w_seg``: the motor's
    force and speed limits, the speed loop's gains, the tension loop's bandwidth and, set for a
    run in which a tension law drives the winch (0 otherwise), a beaded tether's segments'
    unstretched length at the start: its drum then pays out into the first segment alone
    (:mod:`tethercontrol.model.beads`), nondimensional; ``w_drum`` (int), ``w_torque`` (int),
    ``w_amax``: the index of the tether whose winch states are its drum's (itself, or a shared
    drum's first tether), whether the motor's torque is commanded directly (1) rather than by
    its speed loop (0), and the acceleration limit (``inf``: none).

The actuator table ``act`` (N, :data:`N_ACT`) is what the loop sets from sample to sample, per
tether: ``[u_ref, u_slope, theta_ref, tension_mode, lambda_target, lambda_start, tau,
winch_drive]``: a reel-rate input ``u_ref + u_slope (theta - theta_ref)`` (a ramp under an
acceleration limit, then held), or, with ``tension_mode`` set, an ideal tension servo
delivering ``lambda_target`` through a first-order lag ``tau`` from ``lambda_start`` at
``theta_ref``. With ``winch_drive`` set (a tether on a winch, ``tension_mode`` 0) the winch's
tension loop is asked for that lagged tension instead of the reel rate
(:mod:`tethercontrol.model.winch`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CUT_MODE", "N_KNOTS", "TETHER", "actuator_table", "cut_tether", "event_segments", "massless",
           "model_record", "n_beads", "n_events", "without_program"]

#: the most knots of a density profile in a record
N_KNOTS = 200
#: the record of one tether in a model (see the module docstring)
TETHER = np.dtype([("P", np.float64, (3,)), ("delta", np.float64), ("eta", np.float64),
                   ("kreel", np.float64), ("beads", np.int64), ("sigma", np.float64),
                   ("first", np.int64), ("ecc", np.float64), ("m0", np.float64),
                   ("cd_tether", np.float64), ("drag", np.int64), ("cd_sub", np.float64),
                   ("radius", np.float64), ("r_earth", np.float64), ("earth_rate", np.float64),
                   ("incl", np.float64), ("argp", np.float64), ("atm_n", np.int64),
                   ("atm_h", np.float64, (N_KNOTS,)), ("atm_lnrho", np.float64, (N_KNOTS,)),
                   ("winch", np.int64), ("w_base", np.int64), ("w_mass", np.float64),
                   ("w_visc", np.float64), ("w_coul", np.float64), ("w_cspeed", np.float64),
                   ("w_fmax", np.float64), ("w_vmax", np.float64), ("w_kp", np.float64),
                   ("w_ki", np.float64), ("w_tgain", np.float64), ("w_seg", np.float64),
                   ("w_drum", np.int64), ("w_torque", np.int64), ("w_amax", np.float64)],
                  align=True)
#: a model: a structured array of :data:`TETHER` records (type alias for annotations)
Model = np.ndarray

#: columns of the actuator table
U_REF, U_SLOPE, THETA_REF, TENSION_MODE, LAM_TARGET, LAM_START, TAU, WINCH_DRIVE = range(8)
N_ACT = 8
#: ``act[j, TENSION_MODE]`` of a tether that has been cut (:func:`cut_tether`): a tension servo
#: (any value but 0 is one, to the core) that the estimators' reading models leave out
CUT_MODE = 2.0


def model_record(P, delta, eta, kreel=None, beads=None, sigma=None, orbit=(0.0, 0.0)) -> np.ndarray:
    """A model of ``N = len(P)`` tethers: no reel program, no beads and no mass unless given
    (``kreel``, ``beads``, ``sigma`` per tether; see the module docstring), on a circular orbit
    unless ``orbit = (ecc, m0)`` says otherwise."""
    P = np.asarray(P, float).reshape(-1, 3)
    model = np.zeros(P.shape[0], TETHER)
    model["P"] = P
    model["delta"] = delta
    model["eta"] = eta
    if kreel is not None:
        model["kreel"] = kreel
    if beads is not None:
        model["beads"] = beads
        model["first"] = np.concatenate([[0], np.cumsum(model["beads"])[:-1]])
    if sigma is not None:
        model["sigma"] = sigma
    model["ecc"], model["m0"] = orbit
    return model


def massless(model: np.ndarray) -> np.ndarray:
    """The same tethers without their mass (and without winches: their unstretched lengths
    move at the rates the reels are commanded): the model the estimator and the designs use."""
    out = model.copy()
    out["beads"] = out["sigma"] = out["first"] = 0
    out["winch"] = out["w_base"] = 0
    out["w_seg"] = 0.0
    return out


def without_program(model: np.ndarray) -> np.ndarray:
    """The same tethers with the exponential program taken out (a user-function program gives
    the unstretched lengths itself)."""
    out = model.copy()
    out["kreel"] = 0.0
    return out


def n_beads(model: np.ndarray) -> int:
    """Beads in all tethers, ``B``."""
    return int(np.sum(model["beads"]))


def n_events(model: np.ndarray) -> int:
    """Slack functions of the model, one per segment: ``N + B``."""
    return model.size + n_beads(model)


def event_segments(model: np.ndarray):
    """Tether (from 0) and segment (0 at the orbiter) of every slack function, in order."""
    tether = np.repeat(np.arange(model.size), model["beads"] + 1)
    segment = np.concatenate([np.arange(b + 1) for b in model["beads"]])
    return tether.astype(np.int64), segment.astype(np.int64)


def cut_tether(act: np.ndarray, side: np.ndarray, model: np.ndarray, j: int) -> None:
    """Tether ``j`` cut at the orbiter, in place: its row of the actuator table ``act`` an ideal
    tension servo delivering zero with no lag (so the core gives it no tension, no slack/taut
    event and no strain to watch; with beads, its first segment, and the beads hang on from the
    subsatellite), marked :data:`CUT_MODE` (its load cell and encoder read nothing the
    estimators use), and its first slack function's side in ``side`` (the integrator's)
    cleared, to be taken again from the state."""
    act[j, TENSION_MODE] = CUT_MODE
    act[j, LAM_TARGET] = act[j, LAM_START] = act[j, TAU] = 0.0
    act[j, U_REF] = act[j, U_SLOPE] = 0.0
    act[j, WINCH_DRIVE] = 0.0  # (its winch, if it has one, no longer drives it: it spins down)
    tether, segment = event_segments(model)
    side[(tether == j) & (segment == 0)] = 0.0


def actuator_table(n_tethers: int, reel_rate=None) -> np.ndarray:
    """An actuator table: every tether elastic, with constant reel rates ``reel_rate`` (0)."""
    act = np.zeros((n_tethers, N_ACT))
    if reel_rate is not None:
        act[:, U_REF] = reel_rate
    return act
