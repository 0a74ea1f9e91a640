"""The modes of a case as one object: what ``tethercontrol modes --json`` prints and the HTML
report's mode tables are built from.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigurationError
from ..problem.parameters import System
from .equilibria import equilibria
from .floquet import floquet, periodic_solution
from .modal import modes

__all__ = ["floquet_report", "modes_report"]


def floquet_report(system: System) -> dict:
    """On an eccentric orbit: the periodic solution (``periodic``: ``exists``, ``reason``, the
    largest pitch and roll [rad] on it, its distance range [m] and smallest tension [N]) and
    its Floquet modes (``floquet``: ``{"name", "multiplier": [re, im], "exponent": [re, im],
    "stable"}``, exponents in orbital-rate units); ``floquet`` is empty where there is no
    periodic solution."""
    sol = periodic_solution(system)
    periodic = {"exists": sol.exists, "reason": sol.reason, "iterations": sol.iterations,
                "residual": sol.residual if math.isfinite(sol.residual) else None}
    if sol.theta.size:
        periodic.update(max_abs_alpha_rad=float(np.max(np.abs(sol.alpha_rad))),
                        max_abs_gamma_rad=float(np.max(np.abs(sol.gamma_rad))),
                        length_m=[float(sol.length_m.min()), float(sol.length_m.max())],
                        min_tension_n=float(sol.tensions_n.min()))
    modes_ = [m.to_dict() for m in floquet(system, sol)] if sol.exists else []
    return {"eccentricity": system.orbit.eccentricity, "periodic": periodic, "floquet": modes_}


def modes_report(system: System, which: str = "all", inputs=None, branch_only: bool = False) -> dict:
    """The ``modes --json`` object: case, and per equilibrium its existence, tensions and modes.

    Parameters
    ----------
    system : System
    which : str
        ``"all"``, ``"taut"`` or ``"slack-j"``.
    inputs : {None, "tension", "reel-rate"}
    branch_only : bool
        Also give, for an equilibrium that does not exist, the modes of its branch alone about
        the branch's own rest position (``branch_only_modes``, with that position's
        ``branch_length_m`` and ``branch_alpha_rad``); ``None`` otherwise.

    Each existing equilibrium also lists its ``uncontrollable`` modes (PBH) with ``"tension"``
    and with ``"reel-rate"`` inputs: roll, while every attachment is in the orbital plane.

    Returns
    -------
    dict
        Strict JSON: infinite or undefined values are ``None``.
    """
    out = {"case": system.name, "inputs": inputs, "equilibria": []}
    if system.orbit.eccentricity > 0.0:
        return {**out, **floquet_report(system)}
    if system.has_mass:
        out["equilibria"].append(_bead_equilibrium_entry(system, which, inputs))
        return out
    for eq in equilibria(system, which):
        extra = {"branch_only_modes": None, "branch_length_m": None, "branch_alpha_rad": None}
        if branch_only and not eq.exists:
            extra = {"branch_only_modes": [m.to_dict() for m in modes(system, eq, inputs=inputs,
                                                                      branch_only=True)],
                     "branch_length_m": eq.length_m, "branch_alpha_rad": eq.alpha_rad}
        out["equilibria"].append({
            "name": eq.name,
            "exists": eq.exists,
            "reason": eq.reason,
            "tensions_n": list(eq.tensions_n) if eq.exists else None,
            "length_m": eq.length_m if eq.exists else None,
            "alpha_rad": eq.alpha_rad if eq.exists else None,
            "gamma_rad": eq.gamma_rad if eq.exists else None,
            "residual": eq.residual if eq.exists else None,
            "modes": [m.to_dict() for m in modes(system, eq, inputs=inputs)] if eq.exists else [],
            "uncontrollable": ({k: [m.name for m in modes(system, eq, inputs=k) if not m.controllable]
                                for k in ("tension", "reel-rate")} if eq.exists else None),
            **extra,
        })
    return out


def _bead_equilibrium_entry(system: System, which: str, inputs) -> dict:
    """The ``modes --json`` entry of the beaded model's one equilibrium, every segment taut: its
    modes include the string modes ``string-inplane-k`` and ``string-outofplane-k``."""
    from ..linear.beadmodes import bead_equilibrium
    from ..linear.modal import bead_modes
    from ..model import kinematics, plant

    if which not in ("all", "taut"):
        raise ConfigurationError(f"tethers with mass have the taut equilibrium only, got {which!r}")
    prob, y = bead_equilibrium(system)
    sc = system.scaling
    lam = plant.tensions_and_strains(np.zeros(1), y[None], prob.model, prob.act)[0][0]
    lam_end = plant.end_tensions(np.zeros(1), y[None], prob.model, prob.act)[0]
    alpha, gamma, ell = kinematics.angles(y[None, :3])[:3]
    return {
        "name": "taut", "exists": True, "reason": "",
        "tensions_n": sc.force_n(lam).tolist(), "tensions_end_n": sc.force_n(lam_end).tolist(),
        "length_m": float(sc.length_m(ell[0])), "alpha_rad": float(alpha[0]),
        "gamma_rad": float(gamma[0]), "residual": None,
        "modes": [m.to_dict() for m in bead_modes(system, inputs)],
        # not computed: the in-plane and out-of-plane string modes come in pairs a few 1e-4
        # apart, which the numerical PBH test of a central-difference model cannot separate
        "uncontrollable": None,
        "branch_only_modes": None, "branch_length_m": None, "branch_alpha_rad": None,
    }
