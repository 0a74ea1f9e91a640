"""Study (beyond the paper): tethers with mass, the bead model's string modes and shape.

The paper neglects the tether's mass and ends by recommending "a more sophisticated model
including the transverse vibrations". This study checks the lumped-mass model of
:mod:`tethercontrol.model.beads` against the continuous string it approximates, and draws a tether's
shape in flight:

* convergence: the lowest in-plane and out-of-plane string frequencies of one vertical steel
  tether (0.5 mm, 7850 kg/m^3; at 100 km it weighs 1.03 times the 150 kg subsatellite, at 1 km
  0.0103 times) against the bead count, and against the continuous limit derived in
  :func:`tethercontrol.linear.beadmodes.string_limit`;
* the static tension at the orbiter against ``3 Omega^2 L (m + m_t / 2)`` and the paper's
  ``(3 m + m_t) Omega^2 L``;
* the shape: both tethers of ``paper-100km-two`` with 16 beads each, released from their static
  shape at 0.1 rad of pitch and 0.05 rad of roll, their in-plane and out-of-plane deflection from
  the chord at a few instants.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from tethercontrol import simulate
from tethercontrol.linear import beadmodes
from tethercontrol.linear.modal import bead_modes
from tethercontrol.model import plant
from tethercontrol.problem.casefile import load_case

from ._common import cli, fmt

STEM = "study_bead_convergence"
DENSITY = 7850.0  # steel [kg/m^3]
BEADS = (2, 4, 8, 16, 32)
K_MODES = 3
PLANE = {"inplane": "in-plane", "outofplane": "out-of-plane"}


def single_tether(length: str, n: int):
    """One vertical steel tether (the paper's single-tether case as one full tether)."""
    s = load_case(f"paper-{length}-single", [f"tether.density_kg_m3={DENSITY}", f"tether.beads={n}"])
    return s.replace(tethers=(replace(s.tethers[0], area_factor=1.0, label="tether.1"),))


def string_frequencies(system) -> dict:
    ms = bead_modes(system)
    out = {}
    for plane in ("inplane", "outofplane"):
        w = {m.name: m.omega for m in ms}
        # (n beads have n string modes per plane: NaN beyond them)
        out[plane] = [w.get(f"string-{plane}-{k}", math.nan) for k in range(1, K_MODES + 1)]
    return out


def convergence(length: str, counts=BEADS) -> dict:
    s = single_tether(length, counts[0])
    t = s.tethers[0]
    mu = t.mass_per_length_kg_m * t.length_m / s.subsatellite.mass_kg
    limit = {"inplane": beadmodes.string_limit(mu, K_MODES, "in")[1:].tolist(),
             "outofplane": beadmodes.string_limit(mu, K_MODES, "out")[1:].tolist()}
    per_n = {n: string_frequencies(single_tether(length, n)) for n in counts}
    return {"mass_ratio": mu, "limit": limit, "beads": list(counts),
            "omega": {p: [per_n[n][p] for n in counts] for p in ("inplane", "outofplane")}}


def static_tension(length: str, n: int = 16) -> dict:
    s = single_tether(length, n)
    prob, y = beadmodes.bead_equilibrium(s)
    lam = plant.tensions_and_strains(np.zeros(1), y[None], prob.model,
                                     prob.act)[0][0, 0]
    m, om, L = s.subsatellite.mass_kg, s.orbit.rate_rad_s, s.tethers[0].length_m
    m_t = s.tethers[0].mass_per_length_kg_m * L
    return {"model_n": float(s.scaling.force_n(lam)), "ours_n": 3 * om**2 * L * (m + m_t / 2),
            "paper_n": (3 * m + m_t) * om**2 * L, "massless_n": 3 * m * om**2 * L}


def deflections(r, tether: int):
    """In-plane and out-of-plane deflection [m] of a tether's nodes from its chord
    (:meth:`~tethercontrol.results.result.SimulationResult.deflection_m`)."""
    return r.deflection_m(tether)


def shape_run(orbits: float):
    s = load_case("paper-100km-two", [f"tether.density_kg_m3={DENSITY}", "tether.beads=16",
                                      "initial.alpha_rad=0.1", "initial.gamma_rad=0.05"])
    return simulate(s, orbits=orbits, points_per_orbit=400)


def run(orbits: float = 1.0, beads=BEADS):
    m = {"convergence": {L: convergence(L, tuple(beads)) for L in ("100km", "1km")},
         "static": {L: static_tension(L) for L in ("100km", "1km")}}
    r = shape_run(orbits)
    frac, d_in, d_out = deflections(r, 1)
    m["shape"] = {"orbits": orbits, "max_inplane_m": float(np.abs(d_in).max()),
                  "max_outofplane_m": float(np.abs(d_out).max()),
                  "max_alpha_rad": float(np.abs(r.alpha_rad).max())}
    return m, {"convergence": _convergence_figure(m), "shape": _shape_figure(r, frac, d_in, d_out)}


def _convergence_figure(m) -> Figure:
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    counts = next(iter(m["convergence"].values()))["beads"]
    n = np.array(counts, float)
    for ax, (L, c) in zip(axes, m["convergence"].items(), strict=True):
        for p, style in (("inplane", "-"), ("outofplane", "--")):
            w = np.array(c["omega"][p])
            for k in range(K_MODES):
                err = np.abs(w[:, k] / c["limit"][p][k] - 1.0)
                ax.loglog(n, err, style, marker="o", color=f"C{k}", ms=4,
                          label=f"{PLANE[p]} {k + 1}")
        ax.loglog(n, 0.5 / n**2, color="0.5", lw=0.8, ls=":", label="∝ 1/n²")
        ax.set_title(f"L = {L[:-2]} km, tether mass / subsatellite mass = {c['mass_ratio']:.3g}")
        ax.set_xlabel("beads per tether n")
        ax.set_xticks(n, [str(b) for b in counts])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|ω_beads / ω_continuous − 1|")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle("String frequencies of one vertical steel tether (0.5 mm): bead model against the "
                 "continuous string")
    return fig


def _shape_figure(r, frac, d_in, d_out) -> Figure:
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    pick = np.linspace(0, r.theta.size - 1, 6).round().astype(int)
    for k, i in enumerate(pick):
        lab = f"t = {r.time_s[i]:.0f} s ({r.theta[i] / (2 * math.pi):.2f} orbits)"
        ax1.plot(frac[i], d_in[i], marker=".", color=f"C{k}", label=lab)
        ax2.plot(frac[i], d_out[i], marker=".", color=f"C{k}", label=lab)
    ax1.set_ylabel("in-plane deflection [m]")
    ax2.set_ylabel("out-of-plane deflection [m]")
    ax2.set_xlabel("distance along the chord, attachment (0) to subsatellite (1)")
    ax1.set_title("a) in the orbital plane (positive along the flight, normal to the chord)")
    ax2.set_title("b) out of it (along the orbit normal x0)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="0.5", lw=0.6)
    ax1.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle("Shape of tether 1 of paper-100km-two with mass (16 beads), released at "
                 "α = 0.1 rad, γ = 0.05 rad from its static shape")
    return fig


def _pct(m, n, k) -> str:
    """The largest relative error of string mode k + 1 with n beads, over lengths and planes."""
    counts = next(iter(m["convergence"].values()))["beads"]
    if n not in counts:
        return "n/a"
    i = counts.index(n)
    e = max(abs(c["omega"][p][i][k] / c["limit"][p][k] - 1.0)
            for c in m["convergence"].values() for p in ("inplane", "outofplane"))
    return f"{100 * e:.2g} %"


def note(m) -> str:
    rows = []
    counts = next(iter(m["convergence"].values()))["beads"]
    for L, c in m["convergence"].items():
        for p in ("inplane", "outofplane"):
            for k in range(K_MODES):
                w = [c["omega"][p][i][k] for i in range(len(counts))]
                rows.append(f"| {L} | {p} {k + 1} | " + " | ".join(fmt(v, 5) for v in w)
                            + f" | {fmt(c['limit'][p][k], 5)} |")
    st = []
    for L, d in m["static"].items():
        st.append(f"| {L} | {fmt(d['model_n'], 5)} | {fmt(d['ours_n'], 5)} | "
                  f"{fmt(d['paper_n'], 5)} | {fmt(d['massless_n'], 5)} |")
    sh = m["shape"]
    return f"""# Tethers with mass: string modes against bead count, and the tether's shape

Made by `python -m analyses.{STEM}`. Figures: `{STEM}_convergence.png`, `{STEM}_shape.png`.
Model: :mod:`tethercontrol.model.beads` (each bead one segment's mass, half a segment's at the
subsatellite). One vertical steel tether of 0.5 mm, 7850 kg/m^3, holding the paper's 150 kg.

## String frequencies [orbital rates] against beads per tether, and the continuous limit

The continuous string (:func:`tethercontrol.linear.beadmodes.string_limit`): tension
`T(s) = 3 m Ω² L (1 + μ (1 − s²)/2)` (μ = m_t / m, s from the orbiter over L),
`(T u')' + μ (ω² − c) u = 0` with `u(0) = 0` and the subsatellite's `T(1) u'(1) = (ω² − c) u(1)`,
c = 0 in the orbital plane and 1 out of it, solved by shooting. Pitch (ω² = 3) and roll (ω² = 4)
are its mode 0 at every mass; the string modes tend to `k π sqrt(3/μ)` for a light tether.

| L | mode | {' | '.join(f'n = {n}' for n in counts)} | continuous |
|---|---|{'---|' * len(counts)}---|
{chr(10).join(rows)}

The error falls as 1/n² (figure a). With 8 beads, the default, the first string mode is within
{_pct(m, 8, 0)} of the continuous string's, the second within {_pct(m, 8, 1)} and the third within
{_pct(m, 8, 2)} (the worst of the two lengths and planes); mode k needs about 8 k beads for 1 %.

## Static tension at the orbiter [N] (16 beads)

| L | bead model | 3 Ω² L (m + m_t/2) | paper's (3m + m_t) Ω² L | massless 3 m Ω² L |
|---|---|---|---|---|
{chr(10).join(st)}

The gravity gradient pulls every element of the tether with `3 Ω² y` per unit mass, so the tether
below the orbiter weighs `3 Ω² m_t L / 2` there: the tension is `3 Ω² L (m + m_t / 2)`, and the
bead model has it at any bead count, up to the tether's stretch (the stretched tether hangs
lower: the 0.2 % above the formula at 100 km). The paper's `(3 m + m_t) Ω² L` (stated with its Fig. 2, where the
mass is neglected) is lower by `m_t Ω² L / 2`; at 100 km, where the tether weighs as much as the
subsatellite, that is 11 %. The paper's 63 N is the massless value.

## Shape

`paper-100km-two` with 16 beads per tether, released from its static shape at α = 0.1 rad and
γ = 0.05 rad, over {sh['orbits']:g} orbit: the tether bows by up to
{fmt(sh['max_inplane_m'], 3)} m in the orbital plane and {fmt(sh['max_outofplane_m'], 3)} m out
of it (of 100 km), the string modes riding on the pitch and roll swings (largest |α|
{fmt(sh['max_alpha_rad'], 3)} rad).
"""


main = cli(run, note, STEM, "Tethers with mass: string modes against bead count, and shape.", 1.0)

if __name__ == "__main__":
    main()
