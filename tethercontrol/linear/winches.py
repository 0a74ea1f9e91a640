"""Linear models with the winches: the drums' states appended to the reel model.

With every tether on a winch (:mod:`tethercontrol.model.winch`) the unstretched lengths follow
the drums, ``l_j0' = v_d`` for the tethers ``j`` of drum ``d``, and each drum's line speed
moves as ``M v' = sum_j T_j - F - c v - (F_c / v_c) v`` (the dry friction's regularized slope
at rest). Linearized about the rest state (``v = 0``, the speed loop's integral holding the
tension, the motor inside its limits), with ``T_j`` the tension's slope from the tether model,
for ``D`` drums (``D = N`` with a drum per tether):

``inputs="reel-speed"``
    the speed loop closed, ``F = -(k_p (u - v) + k_i xi)``, ``xi' = u - v``: states
    ``[q (6), l0 (N), v (D), xi (D)]``, inputs the speed commands ``u_d``;
``inputs="winch-torque"``
    the motor's torque ``tau_d`` the input (``F = tau / r``): states ``[q (6), l0 (N), v (D)]``;
``inputs="winch-tension"``
    a speed drive's tension loop closed around its speed loop (:mod:`tethercontrol.model.winch`),
    its reference ``u = g (l / (1 + T_ref / delta) - l0)`` (the mean over a shared drum's
    tethers) linearized at ``T_ref`` the rest tension (``l`` the tether's length): the states of
    ``"reel-speed"``; for torque drives, ``F = sum_j T_ref,j``: the states of
    ``"winch-torque"``. Inputs the tension commands ``T_ref,j`` (the law's command to the
    drive; what an outer tension law sees as its actuator).

Labels (J the drum's first tether, from 1): the drums' rates ``drum_rate_J_rad_s``
(nondimensional: ``drum_rate_J``, the line speed in ``Omega L_ref``), the speed loop's
integral ``speed_integral_J_m`` (``speed_integral_J``); inputs ``reel_speed_cmd_J_m_s``,
``winch_torque_J_n_m`` or ``tension_cmd_J_n`` (J the tether; ``reel_speed_cmd_J``,
``winch_torque_J``, ``tension_cmd_J``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError

__all__ = ["WINCH_INPUTS", "winch_model", "winch_labels", "winch_scales"]

WINCH_INPUTS = ("reel-speed", "winch-torque", "winch-tension")


def _drums(system, prob, inputs):
    """The drums in the order of their first tether: ``(first, tethers, winch)``, tether
    indices from 0. Every tether must be on one, and a model with a speed loop needs every
    drum on one."""
    on = {t for w in system.winches for t in w.tethers}
    missing = [j + 1 for j in range(prob.n_tethers) if j + 1 not in on]
    if missing:
        raise ConfigurationError(
            f"inputs='reel-speed', 'winch-torque' or 'winch-tension' needs every tether on a "
            f"winch; tether"
            f"{'s' if len(missing) > 1 else ''} {', '.join(map(str, missing))} "
            f"{'have' if len(missing) > 1 else 'has'} none ([[winch]] tether = J)")
    drives = {w.drive for w in system.winches}
    if inputs != "winch-torque" and len(drives) > 1:
        raise ConfigurationError(f"inputs={inputs!r} needs every winch on the same drive; the "
                                 "case mixes drive = 'speed' and 'torque'")
    if inputs == "reel-speed" and drives == {"torque"}:
        raise ConfigurationError("inputs='reel-speed' commands speed loops, and the case's "
                                 "winches have drive = 'torque', which has none: use "
                                 "'winch-torque' or 'winch-tension'")
    return sorted((w.tether - 1, [t - 1 for t in w.tethers], w) for w in system.winches)


def _speed_loops(system, inputs) -> bool:
    """Whether the model has the speed loops' integrals among its states."""
    return inputs == "reel-speed" or (inputs == "winch-tension"
                                      and system.winches[0].drive == "speed")


def winch_model(system, prob, inputs, A_c, C_t, B_reel, D_t, y):
    """``(A, B, C, D)`` in the Cartesian states with the drums (the module docstring), from the
    reel model's ``A_c`` ((6 + N)^2), the tensions' slope ``C_t`` (N x (6 + N)), and the slopes
    in the reel rates ``B_reel`` ((6 + N) x N) and ``D_t`` (N x N, diagonal), which a damped
    tether's tension has through its strain rate: with a winch the reel rate is the drum's
    speed. ``y``: the rest state (its position and unstretched lengths)."""
    drums = _drums(system, prob, inputs)
    model = prob.model
    n, nd = prob.n_tethers, len(drums)
    m = 6 + n
    loops = _speed_loops(system, inputs)
    A = np.zeros((m + (2 if loops else 1) * nd,) * 2)
    A[:m, :m] = A_c
    B = np.zeros((A.shape[0], n if inputs == "winch-tension" else nd))
    C = np.zeros((3 + n, A.shape[0]))
    C[3:, :m] = C_t
    for d, (first, tethers, _) in enumerate(drums):
        rec = model[first]
        iv = m + d
        mass = rec["w_mass"]
        damp = rec["w_visc"] + rec["w_coul"] / rec["w_cspeed"]
        for j in tethers:  # (each tether's length follows the drum, whose load is their pull)
            A[6 + j, :] = 0.0
            A[6 + j, iv] = 1.0  # l0' = v
            A[3:6, iv] += B_reel[3:6, j]  # (a damped tether: its force through its strain rate)
            A[iv, :m] += C_t[j] / mass
            damp -= D_t[j, j]
            C[3 + j, iv] = D_t[j, j]
        if not loops:  # (the motor's pull the input: its torque, or the tension commands' sum)
            A[iv, iv] = -damp / mass
            for j in tethers if inputs == "winch-tension" else [d]:
                B[iv, j] = -1.0 / mass  # (per unit of the motor's pull on the line)
            continue
        ix = m + nd + d
        A[iv, iv] = -(damp + rec["w_kp"]) / mass
        A[iv, ix] = rec["w_ki"] / mass
        A[ix, iv] = -1.0
        if inputs == "reel-speed":
            B[iv, d] = rec["w_kp"] / mass
            B[ix, d] = 1.0
            continue
        for j in tethers:  # (the speed loop's reference: the mean of the tension drives')
            dref, bref = _drive_slopes(model[j], j, y, n)
            w = 1.0 / len(tethers)
            A[iv, :m] += w * rec["w_kp"] / mass * dref
            A[ix, :m] += w * dref
            B[iv, j] = w * rec["w_kp"] / mass * bref
            B[ix, j] = w * bref
    return A, B, C, np.zeros((3 + n, B.shape[1]))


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


def winch_labels(system, inputs: str, units: str):
    """The drums' state labels (J the drum's first tether) and the inputs' labels."""
    si = units == "si"
    first = sorted(w.tether for w in system.winches)
    states = [f"drum_rate_{j}_rad_s" if si else f"drum_rate_{j}" for j in first]
    if _speed_loops(system, inputs):
        states += [f"speed_integral_{j}_m" if si else f"speed_integral_{j}" for j in first]
    if inputs == "reel-speed":
        ins = [f"reel_speed_cmd_{j}_m_s" if si else f"reel_speed_cmd_{j}" for j in first]
    elif inputs == "winch-tension":
        ins = [f"tension_cmd_{j}_n" if si else f"tension_cmd_{j}"
               for j in range(1, system.n_tethers + 1)]
    else:
        ins = [f"winch_torque_{j}_n_m" if si else f"winch_torque_{j}" for j in first]
    return states, ins


def winch_scales(system, inputs):
    """SI per nondimensional unit of the drums' states and of the inputs: a line speed to the
    drum's rate, an integral of line speed to metres; a speed command to m/s, a pull on the line
    to the motor's torque, a tension command to newtons."""
    sc = system.scaling
    r = np.array([w.drum_radius_m for w in sorted(system.winches, key=lambda w: w.tether)])
    speed = sc.length_rate_m_s(1.0)
    states = [speed / r]
    if _speed_loops(system, inputs):
        states.append(np.full(r.size, sc.length_m(1.0)))
    if inputs == "reel-speed":
        ins = np.full(r.size, speed)
    elif inputs == "winch-tension":
        ins = np.full(system.n_tethers, sc.force_n(1.0))
    else:
        ins = sc.force_n(1.0) * r
    return np.concatenate(states), ins
