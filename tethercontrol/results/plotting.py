"""Time-history plots of a :class:`~tethercontrol.runs.simulation.SimulationResult`.

Figures are built with :class:`matplotlib.figure.Figure` (no pyplot state, no GUI backend needed);
save them with ``fig.savefig(path)``. The horizontal axis is the orbit angle in orbits
(``theta / 2 pi``), as the paper's figures plot against the orbit angle.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ..errors import ConfigurationError

__all__ = ["steady_tension_n", "plot_tension", "plot_pitch", "plot_result"]


def _decade(std, least):
    """A symlog axis's linear range for an error band: the decade at or below the band's median
    (at least ``least``), so that the ticks at its ends fall on the decades and do not crowd the
    zero tick's label."""
    x = max(least, float(np.median(std)))
    return 10.0 ** math.floor(math.log10(x))


def _orbits(result):
    return result.theta / (2.0 * math.pi)


def steady_tension_n(result) -> float:
    """The paper's steady-state total tension ``3 m Omega^2 L`` [N] at the run's mean length."""
    s = result.system
    return 3.0 * s.subsatellite.mass_kg * s.orbit.rate_rad_s**2 * float(np.mean(result.length_m))


def plot_tension(result, ax, tether: int | None = None, label: str | None = None, **kw):
    """Tension [N] against orbits on ``ax`` (the paper's Figs. 2, 3 and 5).

    ``tether=None`` plots the total tension with the paper's steady value ``3 m Omega^2 L``
    (dotted); ``tether=j`` (from 1) plots tether ``j`` with its share ``3 m Omega^2 L / N``.
    """
    x = _orbits(result)
    n = result.n_tethers
    s = result.system
    # the paper's steady-state tension at the current length (a curve during retrieval)
    t_ss = 3.0 * s.subsatellite.mass_kg * s.orbit.rate_rad_s**2 * result.length_m
    if tether is None:
        y = result.tension_n.sum(axis=1)
        ref, ref_label = t_ss, "3 m Ω² L"
        label = label or ("total" if n > 1 else "tension")
    else:
        if not 1 <= tether <= n:
            raise ConfigurationError(f"tether must be in 1..{n}, got {tether!r}")
        y = result.tension_n[:, tether - 1]
        ref, ref_label = t_ss / n, f"3 m Ω² L / {n}"
        label = label or f"tether {tether}"
    kw.setdefault("lw", 0.6)
    ax.plot(x, y, label=label, **kw)
    if np.ptp(result.length_m) < 1e-3 * np.mean(result.length_m):
        ref_label += f" = {np.mean(ref):.3g} N"
    ax.plot(x, ref, ls=":", color="0.2", lw=1.2, label=ref_label)
    ax.set_xlabel("orbit angle θ / 2π [orbits]")
    ax.set_ylabel("tension [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    return ax


def _tension_panels(result, axes):
    """Total tension, then one panel per tether, on the given axes."""
    plot_tension(result, axes[0], color="k")
    for j in range(1, len(axes)):
        plot_tension(result, axes[j], tether=j, color=f"C{j - 1}")
    for ax in axes[:-1]:
        ax.set_xlabel("")


def plot_pitch(result, ax, label: str | None = None, **kw):
    """Pitch angle [deg] against orbits on ``ax`` (the paper's Fig. 4)."""
    ax.plot(_orbits(result), np.degrees(result.alpha_rad), label=label or result.system.name, **kw)
    ax.set_xlabel("orbit angle θ / 2π [orbits]")
    ax.set_ylabel("pitch α [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_result(result, kind: str = "overview") -> Figure:
    """A figure of ``result``.

    Parameters
    ----------
    result : SimulationResult
    kind : {"overview", "tension", "pitch", "actuators", "estimate", "shape"}
        ``overview``: tensions, pitch and roll, and distance ``L``, stacked. ``tension``: the
        tensions alone. ``pitch``: pitch alone. ``actuators``: commanded against delivered
        actuator values of a closed-loop run. ``estimate``: the estimator against the truth.
        ``shape``: each tether's in-plane and out-of-plane deflection from its chord at six
        instants (tethers with mass).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in _FIGURES:
        raise ConfigurationError(f"kind must be one of {', '.join(_FIGURES)}, got {kind!r}")
    fig = _FIGURES[kind](result)
    if kind != "shape":
        fig.suptitle(f"{result.system.name}: {result.theta[-1] / (2 * math.pi):.3g} orbits")
    return fig


def _tension_rows(result) -> int:
    n = result.n_tethers
    return 1 + (n if n > 1 else 0)


def _tension_figure(result) -> Figure:
    rows = _tension_rows(result)
    fig = Figure(figsize=(9, 2.4 * rows + 0.6), layout="constrained")
    _tension_panels(result, np.atleast_1d(fig.subplots(rows, 1, sharex=True)))
    return fig


def _pitch_figure(result) -> Figure:
    fig = Figure(figsize=(9, 4), layout="constrained")
    plot_pitch(result, fig.add_subplot())
    return fig


def _legend_right(ax):
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")


def _overview_figure(result) -> Figure:
    rows = _tension_rows(result)
    fig = Figure(figsize=(9, 2.3 * (rows + 2) + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows + 2, 1, sharex=True))
    _tension_panels(result, axes[:rows])
    ax2, ax3 = axes[rows:]
    x = _orbits(result)
    ax2.plot(x, np.degrees(result.alpha_rad), lw=0.8, label="pitch α")
    ax2.plot(x, np.degrees(result.gamma_rad), lw=0.8, label="roll γ")
    ax2.set_ylabel("angle [deg]")
    _legend_right(ax2)
    ax3.plot(x, result.length_m, lw=0.8, color="C2", label="distance L")
    ax3.ticklabel_format(axis="y", useOffset=False)
    ax3.set_ylabel("L [m]")
    ax3.set_xlabel("orbit angle θ / 2π [orbits]")
    _legend_right(ax3)
    for ax in axes[:-1]:
        ax.set_xlabel("")
    return fig


def _error_band(ax, x, err, std, scale, colour, label, least):
    """An estimation error against its 1-sigma band, on a symlog axis."""
    ax.plot(x, scale(err), color=colour, lw=0.6, label="estimate - truth")
    ax.fill_between(x, -scale(std), scale(std), color="0.8", label="±1σ")
    ax.set_ylabel(label)
    ax.set_yscale("symlog", linthresh=_decade(scale(std), least))


def _estimate_figure(result) -> Figure:
    if "alpha_est_rad" not in result.extra:
        raise ConfigurationError("kind='estimate' needs a run with an estimator")
    e = result.extra
    roll = "gamma_est_rad" in e  # roll estimated (an attachment out of the plane)
    fig = Figure(figsize=(9, 10.5 if roll else 8), layout="constrained")
    axes = fig.subplots(4 if roll else 3, 1, sharex=True)
    x = _orbits(result)
    axes[0].plot(x, np.degrees(result.alpha_rad), color="k", lw=0.9, label="truth")
    name = (result.estimator or {}).get("name", "filter")
    axes[0].plot(x, np.degrees(e["alpha_est_rad"]), color="C3", lw=0.7, ls="--",
                 label=f"estimate ({name})")
    axes[0].set_ylabel("pitch α [deg]")
    _error_band(axes[1], x, e["alpha_est_rad"] - result.alpha_rad, e["alpha_std_rad"],
                np.degrees, "C3", "pitch error [deg]", 1e-4)
    _error_band(axes[2], x, e["alpha_dtheta_est"] - result.alpha_dtheta, e["alpha_dtheta_std"],
                np.asarray, "C0", "pitch-rate error [orbital rates]", 1e-6)
    if roll:
        _error_band(axes[3], x, e["gamma_est_rad"] - result.gamma_rad, e["gamma_std_rad"],
                    np.degrees, "C2", "roll error [deg]", 1e-4)
    axes[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    for ax in axes:
        _legend_right(ax)
    return fig


def _actuators_figure(result) -> Figure:
    if result.controller is None:
        raise ConfigurationError("kind='actuators' needs a closed-loop result (no actuator "
                                 "columns)")
    n = result.n_tethers
    fig = Figure(figsize=(9, 2.6 * n + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
    x = _orbits(result)
    for j, ax in enumerate(axes, start=1):
        if f"tension_cmd_{j}_n" in result.extra:
            cmd, got, what = (result.extra[f"tension_cmd_{j}_n"], result.tension_n[:, j - 1],
                              f"tension {j} [N]")
        else:
            cmd, got, what = (result.extra[f"reel_rate_cmd_{j}_m_s"],
                              result.extra[f"reel_rate_{j}_m_s"], f"reel rate {j} [m/s]")
        ax.plot(x, cmd, lw=0.6, color="0.6", label="commanded (before limits)")
        ax.plot(x, got, lw=0.8, color=f"C{j - 1}", label="delivered")
        ax.set_ylabel(what)
        _legend_right(ax)
    axes[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    return fig


def _shape_figure(result) -> Figure:
    """In-plane and out-of-plane deflection of every tether at six instants."""
    if not result.system.has_mass:
        raise ConfigurationError("kind='shape' needs tethers with mass (tether.density_kg_m3 > 0): "
                                 "a massless tether is straight")
    n = result.n_tethers
    fig = Figure(figsize=(4.2 * n + 2.5, 6.5), layout="constrained")
    axes = np.atleast_2d(fig.subplots(2, n, sharex=True, squeeze=False))
    pick = np.linspace(0, result.theta.size - 1, 6).round().astype(int)
    for j in range(n):
        frac, d_in, d_out = result.deflection_m(j + 1)
        for k, i in enumerate(pick):
            lab = f"t = {result.time_s[i]:.0f} s ({result.theta[i] / (2 * np.pi):.2f} orbits)"
            axes[0, j].plot(frac[i], d_in[i], marker=".", color=f"C{k}", lw=0.9, label=lab)
            axes[1, j].plot(frac[i], d_out[i], marker=".", color=f"C{k}", lw=0.9, label=lab)
        axes[0, j].set_title(f"tether {j + 1}")
        axes[1, j].set_xlabel("along the chord: attachment 0, subsatellite 1")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
            ax.axhline(0.0, color="0.5", lw=0.6)
    axes[0, 0].set_ylabel("in-plane deflection [m]")
    axes[1, 0].set_ylabel("out-of-plane deflection [m]")
    axes[0, -1].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle(f"{result.system.name}: tether shape (deflection from the chord)")
    return fig


#: the figure of each ``kind`` of :func:`plot_result`
_FIGURES = {"overview": _overview_figure, "tension": _tension_figure, "pitch": _pitch_figure,
            "actuators": _actuators_figure, "estimate": _estimate_figure, "shape": _shape_figure}
