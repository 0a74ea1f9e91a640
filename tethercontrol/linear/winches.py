"""Linear models with the winches: the drums' states appended to the reel model.

With every tether on a winch (:mod:`tethercontrol.model.winch`) the unstretched lengths follow
the drums, ``l_j0' = v_j``, and each drum's line speed moves as
``M v' = T_j - F_j - c v - (F_c / v_c) v`` (the dry friction's regularized slope at rest).
Linearized about the rest state (``v = 0``, the speed loop's integral holding the tension,
the motor inside its limit), with ``T_j`` the tension's slope from the tether model:

``inputs="reel-speed"``
    the speed loop closed, ``F = -(k_p (u - v) + k_i xi)``, ``xi' = u - v``: states
    ``[q (6), l0 (N), v (N), xi (N)]``, inputs the speed commands ``u_j``;
``inputs="winch-torque"``
    the motor's torque ``tau_j`` the input (``F = tau / r``): states ``[q (6), l0 (N), v (N)]``;
``inputs="winch-tension"``
    the tension drive closed around the speed loop (:mod:`tethercontrol.model.winch`), its
    reference ``u = g (l / (1 + T_ref / delta) - l0)`` linearized at ``T_ref`` the rest tension
    (``l`` the tether's length): the states of ``"reel-speed"``, inputs the tension commands
    ``T_ref,j`` (the law's command to the drive; what an outer tension law sees as its
    actuator).

Labels (J from 1): the drums' rates ``drum_rate_J_rad_s`` (nondimensional: ``drum_rate_J``, the
line speed in ``Omega L_ref``), the speed loop's integral ``speed_integral_J_m``
(``speed_integral_J``); inputs ``reel_speed_cmd_J_m_s``, ``winch_torque_J_n_m`` or
``tension_cmd_J_n`` (``reel_speed_cmd_J``, ``winch_torque_J``, ``tension_cmd_J``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError

__all__ = ["WINCH_INPUTS", "winch_model", "winch_labels", "winch_scales"]

WINCH_INPUTS = ("reel-speed", "winch-torque", "winch-tension")


def _records(system, prob):
    """The winches' records, tether by tether; every tether must have one."""
    on = {w.tether for w in system.winches}
    missing = [j + 1 for j in range(prob.n_tethers) if j + 1 not in on]
    if missing:
        raise ConfigurationError(
            f"inputs='reel-speed', 'winch-torque' or 'winch-tension' needs every tether on a "
            f"winch; tether"
            f"{'s' if len(missing) > 1 else ''} {', '.join(map(str, missing))} "
            f"{'have' if len(missing) > 1 else 'has'} none ([[winch]] tether = J)")
    return prob.model


def winch_model(system, prob, inputs, A_c, C_t, B_reel, D_t, y):
    """``(A, B, C, D)`` in the Cartesian states with the drums (the module docstring), from the
    reel model's ``A_c`` ((6 + N)^2), the tensions' slope ``C_t`` (N x (6 + N)), and the slopes
    in the reel rates ``B_reel`` ((6 + N) x N) and ``D_t`` (N x N), which a damped tether's
    tension has through its strain rate: with a winch the reel rate is the drum's speed. ``y``:
    the rest state (its position and unstretched lengths)."""
    model = _records(system, prob)
    n = prob.n_tethers
    m = 6 + n
    extra = n if inputs == "winch-torque" else 2 * n
    A = np.zeros((m + extra, m + extra))
    A[:m, :m] = A_c
    B = np.zeros((m + extra, n))
    for j in range(n):
        rec = model[j]
        iv = m + j
        A[6 + j, :] = 0.0
        A[6 + j, iv] = 1.0  # l0' = v
        A[3:6, iv] = B_reel[3:6, j]  # (a damped tether: its force through its strain rate)
        mass = rec["w_mass"]
        A[iv, :m] = C_t[j] / mass
        damp = rec["w_visc"] + rec["w_coul"] / rec["w_cspeed"] - D_t[j, j]
        if inputs != "winch-torque":
            ix = m + n + j
            A[iv, iv] = -(damp + rec["w_kp"]) / mass
            A[iv, ix] = rec["w_ki"] / mass
            A[ix, iv] = -1.0
            # the speed loop's reference: the command, or the tension drive's (its slopes)
            dref, bref = _drive_slopes(rec, j, y, n) if inputs == "winch-tension" else (0.0, 1.0)
            A[iv, :m] += rec["w_kp"] / mass * dref
            A[ix, :m] += dref
            B[iv, j] = rec["w_kp"] / mass * bref
            B[ix, j] = bref
        else:
            A[iv, iv] = -damp / mass
            B[iv, j] = -1.0 / mass  # (per unit of the motor's pull on the line)
    C = np.zeros((3 + n, m + extra))
    C[3:, :m] = C_t
    C[3:, m:m + n] = D_t
    return A, B, C, np.zeros((3 + n, n))


def _drive_slopes(rec, j, y, n):
    """The tension drive's reference ``g (l / (1 + T_ref / delta) - l0)`` of a massless tether
    at rest (``T_ref`` its rest tension, ``l / (1 + T_ref / delta) = l0``): its slopes in the
    Cartesian states (6 + N,) and in ``T_ref``."""
    d = y[:3] - rec["P"]
    ell = float(np.linalg.norm(d))
    l0 = y[6 + j]
    g = rec["w_tgain"]
    dref = np.zeros(6 + n)
    dref[:3] = g * (l0 / ell) * d / ell  # (1 / (1 + T_ref / delta) = l0 / l)
    dref[6 + j] = -g
    return dref, -g * l0 * l0 / (rec["delta"] * ell)


def winch_labels(n: int, inputs: str, units: str):
    """The drums' state labels and the inputs' labels."""
    si = units == "si"
    states = [f"drum_rate_{j}_rad_s" if si else f"drum_rate_{j}" for j in range(1, n + 1)]
    if inputs != "winch-torque":
        states += [f"speed_integral_{j}_m" if si else f"speed_integral_{j}"
                   for j in range(1, n + 1)]
    if inputs == "reel-speed":
        ins = [f"reel_speed_cmd_{j}_m_s" if si else f"reel_speed_cmd_{j}" for j in range(1, n + 1)]
    elif inputs == "winch-tension":
        ins = [f"tension_cmd_{j}_n" if si else f"tension_cmd_{j}" for j in range(1, n + 1)]
    else:
        ins = [f"winch_torque_{j}_n_m" if si else f"winch_torque_{j}" for j in range(1, n + 1)]
    return states, ins


def winch_scales(system, inputs):
    """SI per nondimensional unit of the drums' states and of the inputs: a line speed to the
    drum's rate, an integral of line speed to metres; a speed command to m/s, a pull on the line
    to the motor's torque."""
    sc = system.scaling
    by = {w.tether: w for w in system.winches}
    r = np.array([by[j + 1].drum_radius_m for j in range(system.n_tethers)])
    speed = sc.length_rate_m_s(1.0)
    states = [speed / r]
    if inputs != "winch-torque":
        states.append(np.full(r.size, sc.length_m(1.0)))
    if inputs == "reel-speed":
        ins = np.full(r.size, speed)
    elif inputs == "winch-tension":
        ins = np.full(r.size, sc.force_n(1.0))
    else:
        ins = sc.force_n(1.0) * r
    return np.concatenate(states), ins
