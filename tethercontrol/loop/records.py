"""The records the compiled loops read and write (numba compiles named tuples as structs).

The loop's state lives in small arrays that a call updates in place, so that a run is a
sequence of calls, each returning at a pause for progress and Ctrl-C; splitting a run into calls
does not change a single step.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

__all__ = ["LAW_LINEAR", "LAW_SCHEDULED", "LAW_SWITCHING", "LawForm", "LinearForm",
           "LoopSettings", "LoopState", "Outputs", "Schedule", "SensorDraws", "Switching"]

#: The matrices of a linear controller for the compiled loop (nondimensional, discrete with the
#: controller's period, or continuous if the period is 0)::
#:
#:     e = M (s - s_eq);   u = u_eq + C xc + D e;   xc <- A xc + B e
#:
#: (about a periodic reference ``d``, below: ``e = M (s - d(theta) - s_eq)``)
#:
#: ``split`` (bool): after the linear law, keep the total tension and move it between the
#: tethers so that none is negative (the saturation of ``rate-damping``).
#:
#: A law about a periodic reference (:class:`~tethercontrol.loop.reference.PeriodicReference`)
#: has ``ref_theta`` (K,), its grid over one orbit, and ``ref_shift`` (len(s), K), the
#: reference's deviation ``d = s_ref - s_eq`` at those angles: the law then takes ``s - d(theta)``
#: (``d`` interpolated linearly in ``theta`` mod ``2 pi``), and with ``ref_feed`` adds the
#: tension part of ``d`` to its command after the split. No reference: ``ref_theta`` empty (the
#: defaults).
LinearForm = namedtuple("LinearForm", ["A", "B", "C", "D", "M", "s_eq", "u_eq", "split",
                                       "ref_theta", "ref_shift", "ref_feed"],
                        defaults=(np.zeros(0), np.zeros((0, 0)), False))

#: A gain-scheduled reel law for the compiled loop
#: (:class:`~tethercontrol.loop.controllers.ScheduledReelController`, nondimensional): the
#: table's ``log_l`` (M,), the common ``gains`` (M, 6 + N), the rest strain ratios
#: ``strain_ratio`` (M, N) and rest roll ``gamma_ref`` (M,), the attachments ``P`` (N, 3), the
#: law's rate ``k_eff``, its ``sharing_rate`` and the start-up ``ramp`` (theta).
Schedule = namedtuple("Schedule", ["log_l", "gains", "strain_ratio", "gamma_ref", "P", "k_eff",
                                   "sharing_rate", "ramp"])

#: The paper's on-off law for the compiled loop
#: (:class:`~tethercontrol.loop.controllers.OnOffController`, nondimensional): the attachments'
#: ``levers`` (N, 2: ``c_j, a_j``), ``live`` (N,: 0 for a tether that has been cut), the radial
#: PD's ``lam_total``, ``l_eq``, ``kp``, ``kd``, the switch threshold ``band_span`` (the
#: hysteresis times the attachments' span) and the minimum ``dwell`` (theta). Its discrete state
#: is the controller state ``xc = [loaded tether (from 1; 0 before the first sample), last
#: switch's theta, switches]``.
Switching = namedtuple("Switching", ["levers", "live", "lam_total", "l_eq", "kp", "kd",
                                     "band_span", "dwell"])

#: The law a compiled loop runs: its ``kind`` (:data:`LAW_LINEAR`, :data:`LAW_SCHEDULED` or
#: :data:`LAW_SWITCHING`), a :data:`LinearForm`, a :data:`Schedule` and a :data:`Switching`,
#: those the kind does not use empty (so that every law compiles to one loop:
#: :func:`tethercontrol.loop.controller.law_form`).
LawForm = namedtuple("LawForm", ["kind", "linear", "schedule", "switching"])

#: law kinds of :data:`LawForm`
LAW_LINEAR = 0
LAW_SCHEDULED = 1
LAW_SWITCHING = 2

#: The loop's settings: the actuator ``kind`` (:data:`KIND_TENSION`, :data:`KIND_REEL` or
#: :data:`KIND_WINCH_TENSION`), the
#: controller's ``period`` and the loop's ``base`` period (the sensors'; the controller samples
#: every ``ratio`` base periods), the actuator's ``limit`` (tension servo: the largest tension;
#: reel: the largest rate), the servo's lag ``tau``, the reels' acceleration limits ``a_max``
#: (N,), the run's end ``t_end``, ``live`` (N,): 1 for a tether, 0 for one that has been cut
#: (a servo's target is multiplied by it), and ``floor`` (N,): the least tension a tension
#: command asks for (0 for servos; a winch's ``tension_min_n``); all in orbit angle and
#: nondimensional units.
LoopSettings = namedtuple("LoopSettings", ["kind", "period", "base", "ratio", "limit", "tau",
                                           "a_max", "t_end", "live", "floor"])

#: The loop's state, updated in place: the plant's state ``y``, the scalars ``st`` (the entries
#: of :mod:`tethercontrol.loop.linear_kernel`), the tethers' sides ``side``, the controller's
#: state ``xc``, the reels' rates ``rate``, the servos' delivered tensions ``lam_del``, the reel
#: travel ``travel``, the last command ``cmd`` and ``mode`` (1,), the law's discrete state as
#: logged (a switching law's loaded tether; 0 for the others).
LoopState = namedtuple("LoopState", ["y", "st", "side", "xc", "rate", "lam_del", "travel",
                                     "cmd", "mode"])

#: The outputs a loop fills at the output points ``t_eval``: states ``Y``, tensions ``lam`` and
#: strains at the orbiter, the commands, the delivered actuator values and the law's logged
#: discrete state ``mode``.
Outputs = namedtuple("Outputs", ["t_eval", "Y", "lam", "strain", "cmd", "delivered", "mode"])

#: The sensors' readings, drawn beforehand: the standard-normal ``noise`` of every sample
#: (samples x N, or samples x 2N with the reel encoders of tension servos: tensions, then
#: encoders, in the order the Python loop draws them), the tension sensors' ``bias``, ``sigma``
#: and quantization step ``quant``, the encoders' ``enc_sigma`` (nondimensional), and the
#: sensors' fault table ``faults`` with each sensor's last reading ``held``
#: (:func:`tethercontrol.estimation.isolation.tension_readings`).
SensorDraws = namedtuple("SensorDraws", ["noise", "bias", "sigma", "quant", "enc_sigma",
                                         "faults", "held"])

#: actuator kinds of :data:`LoopSettings`: ideal tension servos, reels, and a tension command
#: to winches' tension loops (:class:`~tethercontrol.loop.actuators.WinchTension`: held as the
#: servos' is, the tethers elastic as on reels)
KIND_TENSION = 0
KIND_REEL = 1
KIND_WINCH_TENSION = 2
