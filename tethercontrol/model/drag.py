"""Air drag on the subsatellite and on the tethers, nondimensional and compiled.

The orbiter keeps its orbit (its own drag is made up), so the orbital frame is the one without
air. A point at ``q`` in the frame, moving at ``q'`` in it, moves through the air at::

    V = (q'_x, R' + q'_y - w q_z, R w + q'_z + w q_y) - W_E x (R y0 + q)

(per ``Omega L_ref``): the orbiter's own velocity ``(0, R', R w)`` (``R`` its distance from
the Earth's centre, ``w`` the frame's rate, :mod:`tethercontrol.model.orbit`), the frame's
rotation ``w x0 x q`` and the point's own motion, less the air's: at rest in the inertial
frame, or turning with the Earth at ``W_E = w_E (cos i, sin i sin u, sin i cos u)`` (in units of
``Omega``, ``i`` the inclination, ``u`` the argument of latitude) where the atmosphere
co-rotates. The point's altitude is ``R - R_E + q_y``, to first order in ``q / R`` as the
gravity field is.

The density is a profile ``rho(h)`` in kg/m^3, log-linear between knots and extrapolated from
the end segments (an exponential atmosphere is two knots one scale height apart; the NRLMSIS
profile is tabulated when the case is built: :mod:`tethercontrol.problem.atmosphere`).

Forces, per unit ``m Omega^2 L_ref``:

* the subsatellite: ``-c_s rho |V| V`` with ``c_s = Cd A L_ref / (2 m)``;
* a tether, on the flow normal to it: ``-c_t rho |V_n| V_n`` per unit of its length, with
  ``c_t = Cd d L_ref^2 / (2 m)`` and ``V_n = V - (V.e) e``.

A massless tether is a straight line from its attachment to the subsatellite, and the
subsatellite takes the part of its drag that has the same moment about the attachment,
``F = int_0^1 f(s) s l ds`` (:func:`lumped_tether_drag`). For a taut string of small slope this
is exact: its end's offset from the vertical through the attachment is ``L (D + int q s/L ds) /
T`` whatever the string's curvature (``T z'' = -q``, integrated twice), so the straight tether
with the lumped force holds the subsatellite where the curved massless string does. The rest
goes into the orbiter. On a tether with mass each bead takes the drag of the half segments on
either side of it, and the subsatellite that of the last half segment
(:func:`bead_drag`), as the masses are lumped (:mod:`tethercontrol.model.beads`).

The record fields (:mod:`tethercontrol.model.records`): ``drag`` (0: no air, the model as it
was, to the bit), ``cd_sub``, ``cd_tether``, ``radius`` (``a / L_ref``), ``r_earth``,
``earth_rate``, ``incl``, ``argp``, and the profile ``atm_h`` (altitudes in ``L_ref``),
``atm_lnrho``, ``atm_n``.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from .orbit import true_anomaly
from .records import CUT_MODE, TENSION_MODE

__all__ = ["air_state", "bead_drag", "density", "drag_force", "drag_jacobian",
           "lumped_tether_drag", "point_drag", "relative_velocity"]

#: Gauss-Legendre nodes and weights on [0, 1], 5 points: a panel of the lumped tether drag's
#: quadrature (:func:`lumped_tether_drag`)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)
GL_NODES = 0.5 * (_GL_X + 1.0)
GL_WEIGHTS = 0.5 * _GL_W
#: the most e-folds of density one panel of the quadrature spans (5 points on e^(2 s) over
#: [0, 1] err by about 4e-10)
EFOLDS_PER_PANEL = 2.0
#: beyond this many e-folds from the dense end the tether's drag is left out (below e^-60)
EFOLDS_SPAN = 60.0


@kernel
def log_density(h, model):
    """``ln rho`` [kg/m^3] at altitude ``h`` [L_ref] from the record's profile."""
    rec = model[0]
    hs = rec["atm_h"]
    ln = rec["atm_lnrho"]
    n = rec["atm_n"]
    lo = 0
    if h >= hs[n - 2]:
        lo = n - 2
    elif h > hs[0]:
        hi = n - 2
        while hi - lo > 1:  # hs[lo] <= h < hs[hi]
            mid = (lo + hi) // 2
            if hs[mid] <= h:
                lo = mid
            else:
                hi = mid
    return ln[lo] + (ln[lo + 1] - ln[lo]) * (h - hs[lo]) / (hs[lo + 1] - hs[lo])


@kernel
def density(h, model):
    """The air's density [kg/m^3] at altitude ``h`` [L_ref]."""
    return math.exp(log_density(h, model))


@kernel
def air_state(theta, model):
    """``(R, R', w, Wx, Wy, Wz)`` at orbit angle ``theta``: the orbiter's distance from the
    Earth's centre [L_ref] and its rate, the frame's rate, and the air's rotation ``W_E`` in the
    frame (0 for air at rest), all per ``Omega``."""
    rec = model[0]
    e = rec["ecc"]
    a = rec["radius"]
    if e == 0.0:
        nu = theta + rec["m0"]
        R, Rdot, w = a, 0.0, 1.0
    else:
        nu = true_anomaly(theta + rec["m0"], e)
        q = 1.0 - e * e
        c = 1.0 + e * math.cos(nu)
        R = a * q / c
        Rdot = a * e * math.sin(nu) / math.sqrt(q)
        w = c * c / (q * math.sqrt(q))
    we = rec["earth_rate"]
    if we == 0.0:
        return R, Rdot, w, 0.0, 0.0, 0.0
    u = nu + rec["argp"]
    si = math.sin(rec["incl"])
    return R, Rdot, w, we * math.cos(rec["incl"]), we * si * math.sin(u), we * si * math.cos(u)


@kernel
def relative_velocity(air, qx, qy, qz, vx, vy, vz):
    """The velocity through the air of a point at ``q`` moving at ``v`` in the frame, with
    ``air`` from :func:`air_state` (the module docstring's ``V``)."""
    R, Rdot, w, ox, oy, oz = air
    Vx = vx
    Vy = Rdot + vy - w * qz
    Vz = R * w + vz + w * qy
    if ox != 0.0 or oy != 0.0 or oz != 0.0:
        sy = R + qy  # the point from the Earth's centre
        Vx -= oy * qz - oz * sy
        Vy -= oz * qx - ox * qz
        Vz -= ox * sy - oy * qx
    return Vx, Vy, Vz


@kernel
def point_drag(c, rho, Vx, Vy, Vz):
    """``-c rho |V| V``: the drag of a body (or a length of tether with ``V`` its normal flow)."""
    s = -c * rho * math.sqrt(Vx * Vx + Vy * Vy + Vz * Vz)
    return s * Vx, s * Vy, s * Vz


@kernel
def _normal_drag(c, air, h0, qx, qy, qz, vx, vy, vz, ex, ey, ez, model):
    """The drag per unit length of tether at ``q`` moving at ``v``, tangent ``e`` (unit)."""
    Vx, Vy, Vz = relative_velocity(air, qx, qy, qz, vx, vy, vz)
    Ve = Vx * ex + Vy * ey + Vz * ez
    return point_drag(c, density(h0 + qy, model), Vx - Ve * ex, Vy - Ve * ey, Vz - Ve * ez)


@kernel
def lumped_tether_drag(j, y, air, model):
    """The part of massless tether ``j``'s drag the subsatellite takes (the module docstring):
    ``int_0^1 f(s) s l ds`` by Gauss-Legendre quadrature, :data:`GL_NODES` on each of panels
    that span at most :data:`EFOLDS_PER_PANEL` e-folds of the density, end to end (it grows
    e^12 over 100 km of tether at 120 km): in an exponential atmosphere within a few 1e-10 of
    the integral; in a tabulated one, whose slope changes at its knots, within about 1e-3
    (both tested against scipy's ``quad``). Where the density changes by more than
    :data:`EFOLDS_SPAN` e-folds along the tether, the thin end, whose share is below e^-60 of
    the dense one's, is left out."""
    c = model[j]["cd_tether"]
    p = model[j]["P"]
    dx, dy, dz = y[0] - p[0], y[1] - p[1], y[2] - p[2]
    ell = math.sqrt(dx * dx + dy * dy + dz * dz)
    ex, ey, ez = dx / ell, dy / ell, dz / ell
    h0 = air[0] - model[0]["r_earth"]
    a = log_density(h0 + y[1], model) - log_density(h0 + p[1], model)
    lo, hi = 0.0, 1.0
    if a > EFOLDS_SPAN:
        lo = 1.0 - EFOLDS_SPAN / a
    elif a < -EFOLDS_SPAN:
        hi = -EFOLDS_SPAN / a
    panels = max(1, int(math.ceil(abs(a) * (hi - lo) / EFOLDS_PER_PANEL)))
    width = (hi - lo) / panels
    fx = fy = fz = 0.0
    for m in range(panels):
        for k in range(GL_NODES.size):
            s = lo + width * (m + GL_NODES[k])
            qx, qy, qz = p[0] + s * dx, p[1] + s * dy, p[2] + s * dz
            gx, gy, gz = _normal_drag(c, air, h0, qx, qy, qz, s * y[3], s * y[4], s * y[5], ex,
                                      ey, ez, model)
            wk = GL_WEIGHTS[k] * width * s * ell
            fx += wk * gx
            fy += wk * gy
            fz += wk * gz
    return fx, fy, fz


@kernel
def drag_force(theta, y, model, act):
    """The drag on the subsatellite of the massless model, with its tethers' lumped shares
    (a cut tether's drag is gone with it)."""
    air = air_state(theta, model)
    h0 = air[0] - model[0]["r_earth"]
    V = relative_velocity(air, y[0], y[1], y[2], y[3], y[4], y[5])
    fx, fy, fz = point_drag(model[0]["cd_sub"], density(h0 + y[1], model), V[0], V[1], V[2])
    for j in range(model.size):
        if model[j]["cd_tether"] == 0.0 or act[j, TENSION_MODE] == CUT_MODE:
            continue
        gx, gy, gz = lumped_tether_drag(j, y, air, model)
        fx += gx
        fy += gy
        fz += gz
    return fx, fy, fz


@kernel
def drag_jacobian(theta, y, J, model, act):
    """``d(drag)/d(r, v)`` (3 x 6) of :func:`drag_force`, by central differences with a step of
    1e-6 of the distance for positions and of the orbital speed ``R`` for velocities (the force
    is smooth; its slope is a fraction of the tethers' stiffness, so the differences' error of
    about 1e-10 of it is far below what the filter and the linear models resolve)."""
    yy = y.copy()
    ell = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
    for i in range(6):
        h = 1e-6 * (ell if i < 3 else model[0]["radius"])
        yy[i] = y[i] + h
        px, py, pz = drag_force(theta, yy, model, act)
        yy[i] = y[i] - h
        mx, my, mz = drag_force(theta, yy, model, act)
        yy[i] = y[i]
        J[0, i] = (px - mx) / (2.0 * h)
        J[1, i] = (py - my) / (2.0 * h)
        J[2, i] = (pz - mz) / (2.0 * h)


@kernel
def bead_drag(air, c, qx, qy, qz, vx, vy, vz, tx, ty, tz, share, model):
    """The drag on a node of a beaded tether: ``share`` of the tether's length [L_ref] about the
    node at ``q`` moving at ``v``, with the chord ``t`` of its neighbours as the tangent."""
    tn = math.sqrt(tx * tx + ty * ty + tz * tz)
    h0 = air[0] - model[0]["r_earth"]
    gx, gy, gz = _normal_drag(c, air, h0, qx, qy, qz, vx, vy, vz, tx / tn, ty / tn, tz / tn,
                              model)
    return share * gx, share * gy, share * gz
