"""The winches a case puts its tethers on: :class:`Winch`, one per ``[[winch]]`` table.

A winch is a drum on a motor, reeling one tether or several (a shared drum): their unstretched
lengths follow the drum. On a speed drive the motor's torque is what a PI loop on the drum's
speed asks for, within its limits; the reel-rate laws command the speed loop, and the tension
laws a tension loop around it, on the tension read at the drum. On a torque drive the tension
laws command the torque itself (the dynamics: :mod:`tethercontrol.model.winch`). A tether
without a winch is reeled as before, at the rate the actuator delivers.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from ..errors import ConfigurationError
from ..model import plant
from .case_keys import CASE_KEYS, key
from .keys import check_value, read_table

__all__ = ["Winch", "check_winch_tethers", "winch_fields", "winch_from_table"]


@dataclass(frozen=True)
class Winch:
    """A winch: a drum on a motor with a speed or a torque drive, reeling one tether or more.

    Parameters
    ----------
    tether : int
        The tether it reels, from 1 (with ``shared_with``, the first of the drum's tethers: it
        names the drum's columns, ``drum_rate_J_rad_s``).
    shared_with : tuple of int, optional
        The other tethers the same drum reels, from 1 (default none): one motor for several
        tethers, whose unstretched lengths all follow the one drum. Its load is their tensions'
        sum; its speed loop follows the mean of their reel commands.
    drive : {"speed", "torque"}, optional
        ``"speed"`` (default): the motor's torque is what a PI loop on the drum's speed asks for,
        and the reel-rate laws command that loop; ``"torque"``: the motor's torque is commanded
        directly, a tension law's command times the radius (the drum's inertia and friction
        come between it and the tether), and with no law it holds the torque of the start (a
        constant-torque deployer). See :mod:`tethercontrol.model.winch`.
    drum_radius_m : float, optional
        Radius of the drum [m] (the tether's speed is the radius times the drum's rate).
    inertia_kg_m2 : float, optional
        The drum's moment of inertia with the motor's and the gear's, referred to the drum
        [kg m^2].
    viscous_n_m_s : float, optional
        Viscous friction [N m s/rad].
    coulomb_n_m : float, optional
        Coulomb (dry) friction [N m], against the drum's motion.
    brake_n_m : float, optional
        A friction brake's torque [N m], against the drum's motion (0: none).
    coulomb_speed_rad_s : float, optional
        The drum rate [rad/s] over which the dry friction and the brake build up
        (``tanh(rate / coulomb_speed_rad_s)``: a regularized Coulomb law).
    torque_max_n_m : float, optional
        The motor's torque limit [N m]; at least the tether's static tension times the radius.
    speed_max_m_s : float, optional
        The tether's speed limit [m/s]: the speed loop's command is held within it (a torque
        drive has no speed loop, and no speed limit: its speed is what the tether and the
        drum make of its pull).
    accel_max_m_s2 : float, optional
        The tether's acceleration limit [m/s^2] (default ``inf``: none): the motor's pull is held
        to what keeps the drum's acceleration within it, from the tension read at the drum (an
        idealized clamp, with no lag of its own; the motor's torque limit still comes first).
    bandwidth_hz : float, optional
        The speed loop's bandwidth [Hz]: a PI loop with both closed-loop poles at
        ``2 pi bandwidth_hz`` on the drum's inertia.
    tension_bandwidth_hz : float, optional
        The tension loop's bandwidth [Hz], where a tension law drives the winch: the speed
        loop's reference pays out the tether's stretch error in ``1 / (2 pi
        tension_bandwidth_hz)`` (:mod:`tethercontrol.model.winch`). Below half of
        ``bandwidth_hz``, so that the speed loop follows it (checked where a tension law
        drives the winch: :meth:`check_tension_drive`).
    tension_min_n : float, optional
        The least tension [N] a tension law asks the winch for: the law's commands below it
        are raised to it, as the servo's are to 0 (0: none), and what that adds is taken from
        the other tethers (:func:`tethercontrol.loop.actuators.floor_allocation`). A tether with
        mass let go slack falls away from its line and snaps taut when it is pulled again; a
        floor keeps it mostly taut (the waves faster than the tension loop still reach the
        drum).

    Raises
    ------
    ConfigurationError
        If a value is out of its range (:mod:`tethercontrol.problem.case_keys`, section
        ``winch``).
    """

    tether: int
    shared_with: tuple = ()
    drive: str = "speed"
    drum_radius_m: float = 0.1
    inertia_kg_m2: float = 0.02
    viscous_n_m_s: float = 0.005
    coulomb_n_m: float = 0.01
    brake_n_m: float = 0.0
    coulomb_speed_rad_s: float = 0.01
    torque_max_n_m: float = 10.0
    speed_max_m_s: float = 5.0
    accel_max_m_s2: float = math.inf
    bandwidth_hz: float = 2.0
    tension_bandwidth_hz: float = 0.5
    tension_min_n: float = 0.0

    def __post_init__(self):
        t = self.tether
        if isinstance(t, bool) or not isinstance(t, numbers.Integral) or t < 1:
            raise ConfigurationError(f"winch.tether must be a tether's number, from 1, got {t!r}")
        for f in fields(self):
            if f.name != "tether":
                object.__setattr__(self, f.name, check_value(
                    f"winch.{t}", key("winch", f.name), getattr(self, f.name)))
        if t in self.shared_with or len(set(self.shared_with)) < len(self.shared_with):
            raise ConfigurationError(
                f"winch.{t}.shared_with = {list(self.shared_with)} must name other tethers than "
                f"winch.{t}.tether, each once")

    def to_dict(self) -> dict:
        """The ``[[winch]]`` table's keys: a list for ``shared_with``, and no limit (``inf``)
        left out, its default (strict JSON has no inf)."""
        return {f.name: list(v) if isinstance(v, tuple) else v
                for f in fields(self) for v in (getattr(self, f.name),) if v != math.inf}

    @property
    def tethers(self) -> tuple:
        """The tethers on the drum, ``tether`` first."""
        return (self.tether, *self.shared_with)

    def check_tension_drive(self, tension_max_n: float) -> None:
        """Refuse a least tension not below the law's largest, ``tension_max_n`` [N], a motor
        that could not pull that on each of the drum's tethers, and a speed drive's tension loop
        not below half of its speed loop's bandwidth."""
        if self.tension_min_n >= tension_max_n:
            raise ConfigurationError(
                f"winch.{self.tether}.tension_min_n = {self.tension_min_n:g} N must be below the "
                f"tension law's tension_max_n ({tension_max_n:g} N)")
        k = len(self.tethers)
        pull = k * tension_max_n * self.drum_radius_m
        if pull > self.torque_max_n_m:
            each = f"{k} x " if k > 1 else ""
            raise ConfigurationError(
                f"winch.{self.tether}.torque_max_n_m = {self.torque_max_n_m:g} N m is below the "
                f"tension law's tension_max_n times the drum radius ({each}{tension_max_n:g} N x "
                f"{self.drum_radius_m:g} m = {pull:.4g} N m): the motor could not pull what the "
                "law asks for")
        if self.drive == "speed" and self.tension_bandwidth_hz >= 0.5 * self.bandwidth_hz:
            raise ConfigurationError(
                f"winch.{self.tether}.tension_bandwidth_hz = {self.tension_bandwidth_hz:g} Hz "
                f"must be below half of bandwidth_hz ({self.bandwidth_hz:g} Hz) where a tension "
                "law drives the winch: its tension loop commands the speed loop")

    @property
    def omega_rad_s(self) -> float:
        """The speed loop's closed-loop pole [rad/s]."""
        return 2.0 * math.pi * self.bandwidth_hz

    def gains(self) -> tuple[float, float]:
        """The speed loop's ``(k_p, k_i)`` on the tether's speed [N/(m/s), N/m]: both poles at
        :attr:`omega_rad_s` on the drum's inertia as a line mass ``J / r^2``."""
        m = self.inertia_kg_m2 / self.drum_radius_m**2
        w = self.omega_rad_s
        return 2.0 * m * w, m * w * w


def check_winch_tethers(winches, tethers) -> None:
    """Refuse a drum's other tethers (``shared_with``) outside the case's, and a winch on a
    tether with Kelvin-Voigt damping: not built (its strain rate would take the drum's speed,
    a term in :func:`tethercontrol.model.tension.tether_strain` that the undamped tethers'
    right-hand side, on the hot path, would pay for; docs: "Winches")."""
    n = len(tethers)
    for w in winches:
        if any(t > n for t in w.shared_with):
            raise ConfigurationError(
                f"winch.{w.tether}.shared_with must name tethers in [1, {n}] (the case's "
                f"tethers), got {list(w.shared_with)}")
        for t in w.tethers:
            if t <= n and tethers[t - 1].damping_s > 0.0:
                raise ConfigurationError(
                    f"tether.{t}.damping_s > 0 with a [[winch]]: a damped tether on a winch is "
                    "not built yet (its strain rate would be the drum's); give damping_s = 0 or "
                    "no winch")


def winch_from_table(table: dict, index: int) -> Winch:
    """A :class:`Winch` from the ``index``-th (from 1) ``[[winch]]`` table of a case file."""
    return Winch(**read_table(f"winch.{index}", table, CASE_KEYS["winch"]))


def winch_fields(model, system, y0, act):
    """Write ``system``'s winches into the model's records, in place, and return the initial
    state with the winch states appended (:mod:`tethercontrol.model.winch`): each drum at rest,
    its speed loop's integral holding the tether's initial tension. Nothing where the case has
    no winch. Refuses a motor that cannot hold that tension."""
    if system.reel.program == "function" and system.winches:
        raise ConfigurationError("reel.program = 'function' gives the unstretched lengths "
                                 "themselves; with [[winch]] they follow the drums: give one "
                                 "or the other")
    if not system.winches:
        return y0
    if system.reel.program != "constant" and any(w.drive == "torque" for w in system.winches):
        raise ConfigurationError(f"reel.program = {system.reel.program!r} gives reel rates, "
                                 "which a winch with drive = 'torque' has no speed loop to "
                                 "follow: give program = 'constant' or drive = 'speed'")
    n = model.size
    sc = system.scaling
    m, w, L = sc.mass_kg, system.orbit.rate_rad_s, sc.length_ref_m
    force = m * w * w * L  # [N] per unit of nondimensional force
    model["w_base"] = y0.size
    for win in system.winches:
        r = win.drum_radius_m
        kp, ki = win.gains()
        for t in win.tethers:  # (a shared drum's values in each of its tethers' records)
            rec = model[t - 1]
            rec["winch"] = 1
            rec["w_drum"] = win.tether - 1
            rec["w_torque"] = 1 if win.drive == "torque" else 0
            rec["w_mass"] = win.inertia_kg_m2 / (r * r * m)
            rec["w_visc"] = win.viscous_n_m_s / (r * r * m * w)
            rec["w_coul"] = (win.coulomb_n_m + win.brake_n_m) / (r * force)
            rec["w_cspeed"] = win.coulomb_speed_rad_s * r / (w * L)
            rec["w_fmax"] = win.torque_max_n_m / (r * force)
            rec["w_vmax"] = win.speed_max_m_s / (w * L)
            rec["w_amax"] = win.accel_max_m_s2 / (w * w * L)
            rec["w_kp"] = kp / (m * w)
            rec["w_ki"] = ki / (m * w * w)
            rec["w_tgain"] = 2.0 * math.pi * win.tension_bandwidth_hz / w
    y = np.concatenate([y0, np.zeros(2 * n)])
    # (the tensions with the drums at rest: a damped tether's strain rate is the drum's, 0)
    lam = plant.tensions_and_strains(np.zeros(1), y[None], model, act)[0][0]
    for win in system.winches:
        j = win.tether - 1
        load = float(sum(lam[t - 1] for t in win.tethers))
        static = float(sc.force_n(load))
        if static * win.drum_radius_m > win.torque_max_n_m:
            whose = "tether's" if len(win.tethers) == 1 else "drum's tethers'"
            raise ConfigurationError(
                f"winch.{win.tether}.torque_max_n_m = {win.torque_max_n_m:g} N m is below the "
                f"{whose} static tension times the drum radius ({static:.4g} N x "
                f"{win.drum_radius_m:g} m = {static * win.drum_radius_m:.4g} N m): the motor "
                "could not hold it")
        y[y0.size + n + j] = -load / model[j]["w_ki"]  # (F = -k_i xi = T: the drum held)
    return y
