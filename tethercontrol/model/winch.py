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
def motor_force(theta, j, y, drum, model, act):
    """``(F, e, saturated)``: the motor's pull on tether ``j``'s line, the speed error, and
    whether the pull is at its limit; ``drum``: the tether's tension and its first segment's
    length at the drum."""
    rec = model[j]
    base = rec["w_base"]
    n = model.size
    if act[j, WINCH_DRIVE] != 0.0:  # the tension loop's speed reference
        s0 = y[6 + j]
        if rec["beads"] > 0:
            s0 -= rec["beads"] * rec["w_seg"]
        carries = drum[1] / (1.0 + actuator_tension(theta, j, act) / rec["delta"])
        v_ref = rec["w_tgain"] * (carries - s0)
    else:
        v_ref = reel_rate(theta, j, y, model, act)
    v_ref = min(max(v_ref, -rec["w_vmax"]), rec["w_vmax"])
    e = v_ref - y[base + j]
    f = -(rec["w_kp"] * e + rec["w_ki"] * y[base + n + j])
    if f > rec["w_fmax"]:
        return rec["w_fmax"], e, True
    if f < -rec["w_fmax"]:
        return -rec["w_fmax"], e, True
    return f, e, False


@kernel
def winch_derivative(theta, y, drum, out, model, act):
    """The winch states' rates into ``out`` (and ``l0' = v`` for the tethers on winches);
    ``drum[j]``: tether ``j``'s tension at its drum and its first segment's length."""
    n = model.size
    for j in range(n):
        rec = model[j]
        base = rec["w_base"]
        if rec["winch"] == 0:
            out[base + j] = 0.0
            out[base + n + j] = 0.0
            continue
        v = y[base + j]
        f, e, saturated = motor_force(theta, j, y, drum[j], model, act)
        friction = rec["w_visc"] * v + rec["w_coul"] * math.tanh(v / rec["w_cspeed"])
        if act[j, 3] == 0.0:  # (a tether cut off its drum keeps its length: the drum spins down)
            out[6 + j] = v
        out[base + j] = (drum[j, 0] - f - friction) / rec["w_mass"]
        # (no wind-up: the integral waits while the motor is at its limit and e pushes on)
        pushes_on = (f > 0.0 and e < 0.0) or (f < 0.0 and e > 0.0)
        out[base + n + j] = 0.0 if saturated and pushes_on else e
