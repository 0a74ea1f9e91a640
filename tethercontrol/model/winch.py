"""Winches: a drum on a speed-controlled motor at a tether's attachment, compiled.

On the tether's line (nondimensional: lengths in ``L_ref``, forces in ``m Omega^2 L_ref``, time
the orbit angle), with ``v`` the speed at which the drum pays the tether out (its rate times its
radius ``r``) and the drum's inertia ``J`` as a line mass ``M = J / (r^2 m)``::

    l0' = v
    M v' = T - F - c v - F_c tanh(v / v_c)
    F = sat(-(k_p e + k_i xi), F_max),   e = v_ref - v,   xi' = e   (held while F is at its
                                                                     limit and e pushes on)

``T`` is the tether's tension at the drum, ``F`` the motor's pull on the line (its torque over
``r``; positive reels in), ``c`` the viscous and ``F_c`` the dry friction with the brake (a
Coulomb law regularized over ``v_c``), and the speed loop a PI on the line speed whose reference
``v_ref`` is the reel rate the actuator table asks for (:func:`tethercontrol.model.tension.reel_rate`:
the loop's reel command, or the exponential program), held within ``+-v_max``. The integral
stops where the motor is at its limit and the error would take it further (no wind-up).

A tension drive (``act[j, WINCH_DRIVE]`` set: a tension law on the winch) closes a tension loop
around the speed loop::

    v_ref = g (s / (1 + T_ref / delta) - s0)

with ``T_ref`` the tension the actuator table asks for
(:func:`tethercontrol.model.tension.actuator_tension`: the law's command through its lag; a
law's rest tension is the drum's, with the tether's weight where it has mass), ``g`` the loop's
bandwidth, and ``s0`` and ``s`` the unstretched and present lengths of the tether's first
segment (the whole tether when it is massless; with beads, the drive pays out into that segment
alone: :mod:`tethercontrol.model.beads`). ``s / (1 + T_ref / delta)`` is the unstretched length
that would carry ``T_ref`` at the segment's present length, so the drive pays out the
difference in ``1 / g``. Taut, the difference is ``s0 (T - T_ref) / (delta + T_ref)``: the
stretch error that the tension ``T`` read at the drum gives, and with the far end held
``T' = -g (T - T_ref)``, the same bandwidth at any length. Slack, it is the slack to take up
and the stretch ``T_ref`` asks for (a deployer's drive takes its slack up from its encoder and
a slack sensor; the model reads it directly). Taken on the first segment, whose stiffness the
drum feels at the loop's bandwidth, the loop crosses over at ``g``, below the speed loop, and
to the tether's waves it is a damper. As ``g`` and the speed loop's bandwidth grow, a massless
tether's ``T`` follows ``T_ref``: the ideal tension servo is its limit.

Per winch two states, appended after the others (:data:`~tethercontrol.model.records.TETHER`'s
``w_base``: ``6 + N + 6 B``): the line speeds ``v_1..v_N`` then the integrals ``xi_1..xi_N``
(a tether without a winch keeps both at 0). A tether on a winch is elastic: its tension is its
strain's (:mod:`tethercontrol.model.tension`).

A torque drive (``w_torque``: a ``[[winch]]`` with ``drive = "torque"``) has no speed loop:
the motor's pull is the tension law's command, ``F = T_ref`` (its torque ``T_ref r``), so that
the drum's inertia and friction come between it and the tether; with no law it holds the pull
of the start, ``F = -k_i xi`` with ``xi`` held (a constant-torque deployer). As the drum's
inertia and friction vanish, ``T = F``: the ideal tension servo is its limit too.

A shared drum (``w_drum``: the tethers of one ``[[winch]]`` with ``shared_with``) reels each of
its tethers at its one speed, ``l_k0' = v``, under their tensions' sum ``T = sum_k T_k``; its
speed reference is the mean of their references, and a torque drive pulls the sum of their
commands. Its states are its first tether's; its other tethers' are held at 0.

An acceleration limit ``a_max`` (``w_amax``) holds the pull within
``T - friction -+ M a_max``, so that ``|v'| <= a_max``; the torque limit comes after it, and
the speed loop's integral waits while either holds the pull.
"""

from __future__ import annotations

import math

from ..compiled import kernel
from .records import WINCH_DRIVE
from .tension import actuator_tension, reel_rate

__all__ = ["has_winch", "motor_force", "winch_derivative"]


@kernel
def has_winch(model):
    """True if a tether of the model is on a winch (the winch states' index is set then, the
    same in every record: one field read on the right-hand side's hot path)."""
    return model[0]["w_base"] != 0


@kernel
def _tether_reference(theta, k, y, drum, model, act):
    """Tether ``k``'s speed reference: its tension drive's, or the reel rate the table asks for;
    ``drum``: its tension and first segment's length at the drum."""
    rec = model[k]
    if act[k, WINCH_DRIVE] != 0.0:  # the tension loop's speed reference
        s0 = y[6 + k]
        if rec["beads"] > 0:
            s0 -= rec["beads"] * rec["w_seg"]
        carries = drum[1] / (1.0 + actuator_tension(theta, k, act) / rec["delta"])
        return rec["w_tgain"] * (carries - s0)
    return reel_rate(theta, k, y, model, act)


@kernel
def _command(theta, j, y, drum, model, act):
    """What drum ``j``'s motor is asked for: ``(v_ref, pull)``, the speed loop's reference (the
    mean of its tethers' still on it) or, for a torque drive, the sum of their tension
    commands (``pull < 0``: none, the drum holds its torque)."""
    torque = model[j]["w_torque"] != 0
    total = 0.0
    count = 0
    driven = False
    for k in range(model.size):
        if model[k]["winch"] == 0 or model[k]["w_drum"] != j or act[k, 3] != 0.0:
            continue
        count += 1
        if torque:
            if act[k, WINCH_DRIVE] != 0.0:
                total += actuator_tension(theta, k, act)
                driven = True
        else:
            total += _tether_reference(theta, k, y, drum[k], model, act)
    if count == 0:  # (every tether cut off it: a speed loop follows its first tether's reel
        # rate, cleared by the cut, and a torque drive pulls nothing: the drum spins down)
        return reel_rate(theta, j, y, model, act), 0.0
    if torque:
        return 0.0, total if driven else -1.0
    return total / count, 0.0


@kernel
def motor_force(theta, j, y, load, drum, model, act):
    """``(F, e, side)``: the pull of drum ``j``'s motor on its line, the speed error, and the
    side on which a limit holds the pull (1 above, -1 below, 0 none); ``load``: its tethers'
    tension at the drum, ``drum``: each tether's tension and first segment's length there."""
    rec = model[j]
    base = rec["w_base"]
    n = model.size
    v_ref, pull = _command(theta, j, y, drum, model, act)
    v = y[base + j]
    if rec["w_torque"] != 0:
        e = 0.0
        f = pull if pull >= 0.0 else -rec["w_ki"] * y[base + n + j]
    else:
        v_ref = min(max(v_ref, -rec["w_vmax"]), rec["w_vmax"])
        e = v_ref - v
        f = -(rec["w_kp"] * e + rec["w_ki"] * y[base + n + j])
    side = 0
    amax = rec["w_amax"]
    if amax < math.inf:  # (the pull that keeps |v'| <= a_max)
        rest = load - _friction(v, rec)
        if f > rest + rec["w_mass"] * amax:
            f, side = rest + rec["w_mass"] * amax, 1
        elif f < rest - rec["w_mass"] * amax:
            f, side = rest - rec["w_mass"] * amax, -1
    if f > rec["w_fmax"]:
        return rec["w_fmax"], e, 1
    if f < -rec["w_fmax"]:
        return -rec["w_fmax"], e, -1
    return f, e, side


@kernel
def _friction(v, rec):
    """The drum's viscous and dry friction with the brake, on the line, against its speed."""
    return rec["w_visc"] * v + rec["w_coul"] * math.tanh(v / rec["w_cspeed"])


@kernel
def winch_derivative(theta, y, drum, out, model, act):
    """The winch states' rates into ``out`` (and ``l0' = v`` for the tethers on winches);
    ``drum[j]``: tether ``j``'s tension at its drum and its first segment's length."""
    n = model.size
    for j in range(n):
        rec = model[j]
        base = rec["w_base"]
        out[base + j] = 0.0
        out[base + n + j] = 0.0
        if rec["winch"] == 0:
            continue
        d = rec["w_drum"]
        # (a tether cut off its drum keeps its length: the drum spins on, or down)
        if act[j, 3] == 0.0:
            out[6 + j] = y[base + d]
        if d != j:  # (a shared drum's other tether: the drum's states are its first's)
            continue
        load = 0.0
        for k in range(n):
            if model[k]["winch"] != 0 and model[k]["w_drum"] == j:
                load += drum[k, 0]
        v = y[base + j]
        f, e, side = motor_force(theta, j, y, load, drum, model, act)
        out[base + j] = (load - f - _friction(v, rec)) / rec["w_mass"]
        # (no wind-up: the integral waits while a limit holds the pull and e pushes on; a
        # torque drive's holds the pull of the start)
        pushes_on = (side > 0 and e < 0.0) or (side < 0 and e > 0.0)
        out[base + n + j] = 0.0 if pushes_on or rec["w_torque"] != 0 else e
