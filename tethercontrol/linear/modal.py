"""Modal analysis of a linear model: named modes with frequency, damping and shape.

Every eigenvalue of ``A`` is reported: each complex pair once (as an oscillatory mode), each real
eigenvalue as a real mode (``"growth"`` if positive, ``"decay"`` if negative) and zero eigenvalues
as ``"zero"`` (a neutral direction, e.g. an unstretched length that a reel-rate input integrates).
``control.damp`` is not used: it reports an unstable real pole with damping ratio -1 and the
magnitude as "frequency", which reads like an oscillation.

A mode is named by the coordinate that dominates its shape among ``alpha``, ``gamma`` and the
relative length change ``l / l_e`` (all dimensionless, so comparable): ``pitch``, ``roll``,
``longitudinal``; a mode that moves the unstretched-length states is ``reel``. Repeated names
get a suffix (``pitch-2``). The shape is the eigenvector's (alpha, gamma, l / l_e) part as
magnitudes with the largest scaled to 1, and phases relative to it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ConfigurationError
from .controllability import controllability, pair_flag

__all__ = ["Mode", "modal_analysis", "make_mode", "numbered", "mode_table", "bead_modes", "modes"]

#: eigenvalues with |lambda| below this (in orbital rates) count as zero
ZERO_TOL = 1e-9
#: |Re(lambda)| / |lambda| below this is round-off of an undamped mode: marginally stable, zeta 0
MARGINAL_TOL = 1e-10


@dataclass(frozen=True)
class Mode:
    """One mode of a linear model.

    :func:`tethercontrol.modal_analysis` and :func:`tethercontrol.modes` build it; the fields
    below are its constructor's arguments.

    Attributes
    ----------
    name : str
        Dominant coordinate: ``pitch``, ``roll``, ``longitudinal`` or ``reel``, with a suffix if
        repeated (``pitch-2``); the bead model of tethers with mass adds ``string-inplane-k``
        and ``string-outofplane-k``, numbered from 1.
    kind : str
        ``"oscillatory"``, ``"growth"``, ``"decay"`` or ``"zero"``.
    eigenvalue : complex
        In units of the orbital rate (time = theta); for a pair, the one with Im > 0.
    omega : float
        Natural frequency ``|lambda|`` in orbital rates (0 for real modes: see ``rate``).
    frequency_hz, period_s, period_orbits : float
        ``omega Omega / 2 pi`` [Hz], ``2 pi / (omega Omega)`` [s] and ``1 / omega`` [orbits];
        for real and zero modes 0, inf and inf.
    damping_ratio : float
        ``-Re(lambda) / |lambda|`` (negative: unstable); NaN for real and zero modes.
    rate : float
        ``Re(lambda)`` in orbital rates (growth > 0, decay < 0).
    stability : str
        ``"stable"`` (Re < 0), ``"unstable"`` (Re > 0) or ``"marginal"``: ``|Re|`` below
        :data:`~tethercontrol.linear.modal.MARGINAL_TOL` (1e-10; 1e-7 for the bead model of
        tethers with mass) times ``|lambda|`` (round-off in an undamped model) or a zero mode.
    shape : dict
        ``{"alpha": ..., "gamma": ..., "l": ...}``: the magnitudes of the eigenvector's
        (alpha, gamma, dl / l_e) part, the largest scaled to 1.
    shape_phase_deg : dict
        The phase of each entry relative to the largest [deg]: the Coriolis coupling puts length
        and pitch in quadrature (+-90 deg) in the gyroscopic modes.
    controllable : bool or None, optional
        The PBH test (:func:`tethercontrol.linear.controllability.controllability`) for a model with
        inputs; ``None`` (the default) for one without. With every attachment in the orbital
        plane roll is uncontrollable; an attachment out of it (``a_j != 0``) makes roll
        controllable.
    """

    name: str
    kind: str
    eigenvalue: complex
    omega: float
    frequency_hz: float
    period_s: float
    period_orbits: float
    damping_ratio: float
    rate: float
    stability: str
    shape: dict
    shape_phase_deg: dict
    controllable: bool | None = None

    @classmethod
    def from_dict(cls, d: dict) -> Mode:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            A dict as :meth:`to_dict` writes it (``eigenvalue`` as ``[re, im]``, None for a
            non-finite period or damping ratio).

        Returns
        -------
        Mode
            The mode, with inf periods and a NaN damping ratio where ``d`` has None.
        """
        d = dict(d)
        d["eigenvalue"] = complex(*d["eigenvalue"])
        for k in ("period_s", "period_orbits", "damping_ratio"):
            if d[k] is None:
                d[k] = math.inf if k != "damping_ratio" else math.nan
        return cls(**d)

    def to_dict(self) -> dict:
        """The mode as a JSON-ready dict (strict JSON: no inf or NaN).

        Returns
        -------
        dict
            Every field by name; ``eigenvalue`` as ``[re, im]``, and ``period_s``,
            ``period_orbits`` and ``damping_ratio`` as None where they are not finite.
            :meth:`from_dict` reads it back.
        """
        d = asdict(self)
        d["eigenvalue"] = [float(self.eigenvalue.real), float(self.eigenvalue.imag)]
        for k in ("period_s", "period_orbits", "damping_ratio"):
            if not math.isfinite(d[k]):
                d[k] = None
        return d


def modal_analysis(sys, orbital_rate_rad_s: float, length_eq: float,
                   time_unit: str = "theta") -> list[Mode]:
    """The modes of the linear model ``sys`` (a :class:`control.StateSpace` from ``linearize``).

    Every eigenvalue of ``sys.A`` is reported: each complex pair once, each real eigenvalue as a
    ``growth`` or ``decay`` mode, and eigenvalues below ``1e-9`` orbital rates as ``zero``
    modes. With inputs, each mode carries the PBH controllability test.

    Parameters
    ----------
    sys : control.StateSpace
        Linear model whose first six states are ``alpha, gamma, l`` and their rates (any further
        states are the reels' unstretched lengths), as :func:`tethercontrol.linearize` returns.
    orbital_rate_rad_s : float
        ``Omega`` [rad/s], to convert to Hz and seconds.
    length_eq : float
        Equilibrium distance in the model's length unit (``L_ref`` or m), to make ``l``
        dimensionless in shapes.
    time_unit : {"theta", "s"}, optional
        The model's time: orbit angle (``"theta"``, the default, for a nondimensional model) or
        seconds (``"s"``, for ``units="si"``).

    Returns
    -------
    list of Mode
        Oscillatory modes by increasing frequency, then growing modes (fastest first), decaying
        modes (slowest first) and zero modes.

    Raises
    ------
    ConfigurationError
        If ``time_unit`` is not ``"theta"`` or ``"s"``.
    """
    if time_unit not in ("theta", "s"):
        raise ConfigurationError(f"time_unit must be 'theta' or 's', got {time_unit!r}")
    A, B = np.asarray(sys.A, float), np.asarray(sys.B, float)
    to_theta = 1.0 if time_unit == "theta" else 1.0 / orbital_rate_rad_s
    if B.shape[1]:
        w, flags, V = controllability(A, B)
    else:
        (w, V), flags = np.linalg.eig(A), None
    w = w * to_theta
    n_extra = A.shape[0] - 6
    out = []
    for k, lam in enumerate(w):
        if abs(lam.imag) > ZERO_TOL * max(1.0, abs(lam)):
            if lam.imag < 0:
                continue  # each pair once, by its member with Im > 0
            kind = "oscillatory"
        elif abs(lam) <= ZERO_TOL:
            kind = "zero"
        else:
            kind = "growth" if lam.real > 0 else "decay"
        name, shape, phase = _name_and_shape(V[:, k], length_eq, n_extra, kind == "zero")
        out.append(make_mode(name, kind, lam, shape, phase,
                             None if flags is None else pair_flag(w, flags, k),
                             orbital_rate_rad_s))
    return numbered(out)


def make_mode(name, kind, lam, shape, phase, controllable, orbital_rate_rad_s,
              marginal_tol=MARGINAL_TOL) -> Mode:
    """A :class:`Mode` from its eigenvalue (orbital rates) and shape: frequency, period, damping
    and stability; ``|Re| <= marginal_tol |lambda|`` is taken as round-off of an undamped mode."""
    mag = abs(lam)
    if kind != "zero" and abs(lam.real) <= marginal_tol * mag:
        lam = complex(0.0, lam.imag) if kind == "oscillatory" else lam
    if kind == "zero" or lam.real == 0.0:
        stability = "marginal"
    else:
        stability = "stable" if lam.real < 0 else "unstable"
    if kind == "oscillatory":
        omega = float(mag)
        freq = omega * orbital_rate_rad_s / (2 * math.pi)
        period_s, period_orbits = 1.0 / freq, 1.0 / omega
        zeta = float(-lam.real / mag) + 0.0  # no -0.0
    else:
        omega, freq, period_s, period_orbits, zeta = 0.0, 0.0, math.inf, math.inf, math.nan
    return Mode(name=name, kind=kind, eigenvalue=complex(lam), omega=omega, frequency_hz=freq,
                period_s=period_s, period_orbits=period_orbits, damping_ratio=zeta,
                rate=float(lam.real), stability=stability, shape=shape, shape_phase_deg=phase,
                controllable=controllable)


def numbered(modes_: list[Mode], always=()) -> list[Mode]:
    """Modes sorted (oscillatory by frequency, then real, then zero) with repeated names
    suffixed (``pitch-2``); names starting with one of ``always`` are numbered from 1."""
    order = {"oscillatory": 0, "growth": 1, "decay": 2, "zero": 3}
    modes_ = sorted(modes_, key=lambda m: (order[m.kind],
                                           m.omega if m.kind == "oscillatory" else -m.rate))
    counts: dict[str, int] = {}
    named = []
    for m in modes_:
        counts[m.name] = counts.get(m.name, 0) + 1
        c = counts[m.name]
        if c > 1 or m.name.startswith(tuple(always)):
            m = Mode(**{**m.__dict__, "name": f"{m.name}-{c}"})
        named.append(m)
    return named


def _name_and_shape(vec, length_eq, n_extra, zero=False):
    q = np.array([vec[0], vec[1], vec[2] / length_eq])
    extra = np.abs(vec[6:6 + n_extra]) / length_eq
    mags = np.abs(q)
    # open loop, the reel states do not oscillate (l0' = u): a zero mode that moves them is a reel
    # mode whatever the position change it causes; otherwise the relative length changes compete
    if extra.size and ((zero and extra.max() > 1e-9 * np.abs(vec).max()) or extra.max() > mags.max()):
        name = "reel"
    else:
        name = ("pitch", "roll", "longitudinal")[int(np.argmax(mags))]
    big = q[int(np.argmax(mags))] if mags.max() > 0 else 1.0
    shape = q / big  # largest entry is 1, common phase removed
    # entries at round-off of the largest are zero (they come from the 1e-16 couplings)
    keys = ("alpha", "gamma", "l")
    mag = {k: (float(abs(v)) if abs(v) > 1e-12 else 0.0) for k, v in zip(keys, shape, strict=True)}
    phase = {k: (float(np.degrees(np.angle(v))) if abs(v) > 1e-12 else 0.0)
             for k, v in zip(keys, shape, strict=True)}
    return name, mag, phase


def mode_table(mode_list: list[Mode]) -> str:
    """A fixed-width text table of modes, as ``tethercontrol modes`` prints it: every number to 5
    significant figures (the JSON output carries them in full)."""
    w = max([16] + [len(m.name) + 2 for m in mode_list])
    head = (f"{'mode':<{w}}{'kind':<12}{'omega [Ω]':>12}{'freq [Hz]':>12}{'period [s]':>12}"
            f"{'period [orb]':>13}{'damping':>12}   shape |α|, |γ|, |l/l_e| (∠ phase)")
    flagged = any(m.controllable is not None for m in mode_list)
    if flagged:
        head += "   controllable"
    lines = [head, "-" * len(head)]
    for m in mode_list:
        if m.kind == "oscillatory":
            nums = (f"{m.omega:>12.5g}{m.frequency_hz:>12.5g}{m.period_s:>12.5g}"
                    f"{m.period_orbits:>13.5g}{m.damping_ratio:>12.5g}")
        else:
            nums = f"{'rate ' + format(m.rate, '.5g'):>24}{'':>12}{'':>13}{'':>12}"
        s, ph = m.shape, m.shape_phase_deg
        cells = []
        for k in ("alpha", "gamma", "l"):
            c = f"{s[k]:.5g}"
            if s[k] and abs(ph[k]) > 0.5:
                c += f"∠{ph[k]:.0f}°"
            cells.append(c)
        row = f"{m.name:<{w}}{m.kind:<12}{nums}   ({', '.join(cells)})"
        if flagged:
            row = f"{row:<{len(head) - 15}}   " + {True: "yes", False: "no", None: ""}[m.controllable]
        lines.append(row)
    return "\n".join(lines)


def bead_modes(system, inputs=None) -> list[Mode]:
    """The named modes of a case with mass: the bead model about its taut equilibrium
    (:func:`tethercontrol.linear.beadmodes.bead_mode_records`), with the string modes
    ``string-inplane-k`` and ``string-outofplane-k`` numbered from 1."""
    from .beadmodes import MARGINAL_TOL as BEAD_MARGINAL_TOL
    from .beadmodes import bead_mode_records

    keys = ("alpha", "gamma", "l")
    out = []
    for name, kind, lam, q, flag in bead_mode_records(system, inputs):
        big = q[int(np.argmax(np.abs(q)))] if np.abs(q).max() > 0 else 1.0
        sh = q / big
        shape = {k: (float(abs(v)) if abs(v) > 1e-9 else 0.0) for k, v in zip(keys, sh, strict=True)}
        phase = {k: (float(np.degrees(np.angle(v))) if abs(v) > 1e-9 else 0.0)
                 for k, v in zip(keys, sh, strict=True)}
        out.append(make_mode(name, kind, lam, shape, phase, flag, system.orbit.rate_rad_s,
                             BEAD_MARGINAL_TOL))
    return numbered(out, always=("string",))


def modes(system, equilibrium="taut", inputs=None, *, branch_only: bool = False) -> list[Mode]:
    """The modes of ``system`` linearized about an equilibrium.

    For tethers with mass, the bead model's modes about its taut equilibrium
    (:func:`tethercontrol.linear.modal.bead_modes`); otherwise :func:`modal_analysis` of
    :func:`~tethercontrol.linearize` in nondimensional units.

    Parameters
    ----------
    system : System
        The case.
    equilibrium : str or Equilibrium, optional
        ``"taut"`` (the default), ``"slack-j"``, or an
        :class:`~tethercontrol.linear.equilibria.Equilibrium` of ``system``. Tethers with mass
        have the taut one only.
    inputs : {None, "tension", "reel-rate"}, optional
        As in :func:`~tethercontrol.linearize` (inputs change the states: tension
        actuators remove the elastic stiffness, reel-rate inputs add the unstretched lengths);
        with inputs each mode carries the controllability test. Default None.
    branch_only : bool, optional
        As in :func:`~tethercontrol.linearize` (default False); refused for tethers with mass,
        which have no slack branch.

    Returns
    -------
    list of Mode
        Oscillatory modes by increasing frequency, then real and zero modes (see
        :func:`modal_analysis`); eigenvalues in orbital rates.

    Raises
    ------
    ConfigurationError
        If a case with mass is asked for another equilibrium than the taut one or for
        ``branch_only``, or
        :func:`~tethercontrol.equilibrium` or :func:`~tethercontrol.linearize` refuse the
        arguments (an unknown mode, an equilibrium that does not exist without
        ``branch_only``, unknown inputs).
    """
    from .equilibria import Equilibrium
    from .equilibria import equilibrium as solve
    from .linearization import linearize

    if system.has_mass:
        if branch_only:
            raise ConfigurationError("branch_only is for massless tethers: a tether with mass "
                                     "hangs taut under its own weight and has no slack branch")
        if not (equilibrium == "taut" or getattr(equilibrium, "name", None) == "taut"):
            raise ConfigurationError(
                f"tethers with mass have the taut equilibrium only (a tether with mass hangs "
                f"taut under its own weight), got {getattr(equilibrium, 'name', equilibrium)!r}")
        return bead_modes(system, inputs)
    eq = equilibrium if isinstance(equilibrium, Equilibrium) else solve(system, equilibrium)
    sys = linearize(system, eq, inputs=inputs, branch_only=branch_only)
    sc = system.scaling
    return modal_analysis(sys, sc.orbital_rate_rad_s, sc.length(eq.length_m))
