"""Runs shared by the retrieval figures (4 and 5): each preset as specified and with a matched start."""

from __future__ import annotations

from tethercontrol import case, load_case, simulate


def matched_start_overrides(name: str) -> list[str]:
    """``--set`` overrides that start a retrieval preset moving with its reel.

    The presets start with dL/dt = 0 (``initial.length_rate_m_s = 0``) while the reel already
    runs at dL0/dtheta = -K L0; the tether then takes up the difference with a jerk. Starting at
    dL/dt = -K Omega L(0) removes that jerk.
    """
    s = case(name)
    from tethercontrol.problem.initial import equilibrium_length_m

    ini = s.initial
    length = equilibrium_length_m(s, ini.alpha_rad, ini.gamma_rad)
    rate = -s.reel.rate_constant * s.orbit.rate_rad_s * length
    return [f"initial.length_rate_m_s={rate!r}"]


STARTS = ("preset", "matched")
KINDS = ("single", "two")


def run_starts(length: str, orbits: float, points_per_orbit: int, check_strain: bool = True) -> dict:
    """``{(start, kind): result}`` for the single- and two-tether retrieval presets from
    ``length`` ("1km" or "100km"), each as specified ("preset") and with a matched start.
    ``check_strain=False`` runs past the tethers' breaking strain (the paper's model has none)."""
    runs = {}
    for start in STARTS:
        for kind in KINDS:
            name = f"paper-retrieval-{length}-{kind}"
            system = load_case(name, matched_start_overrides(name)) if start == "matched" else case(name)
            runs[start, kind] = simulate(system, orbits=orbits, points_per_orbit=points_per_orbit,
                                         check_strain=check_strain)
    return runs
