"""Helpers shared by the analysis scripts: signal measures, notes and figure output."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.ndimage import uniform_filter1d

from tethercontrol.results.outputs import save_figure, write_text


def orbits(theta):
    return np.asarray(theta) / (2.0 * math.pi)


def smooth(theta, x, window_theta):
    """Moving average of ``x`` over ``window_theta`` radians of orbit angle (uniform samples)."""
    dtheta = float(theta[1] - theta[0])
    size = max(1, int(round(window_theta / dtheta)))
    return uniform_filter1d(np.asarray(x, float), size=size, axis=0, mode="nearest")


def high_frequency_rms(theta, x, window_theta, mask=None):
    """RMS of ``x`` minus its moving average (the elastic part of a tension signal)."""
    hf = np.asarray(x, float) - smooth(theta, x, window_theta)
    if mask is not None:
        hf = hf[mask]
    return float(np.sqrt(np.mean(hf**2))) if hf.size else 0.0


def upward_crossings(theta, x):
    """Orbit angles of the upward zero crossings of ``x`` (linear interpolation)."""
    x = np.asarray(x, float)
    i = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    return theta[i] - x[i] * (theta[i + 1] - theta[i]) / (x[i + 1] - x[i])


def mean_frequency(theta, x):
    """Mean angular frequency of an oscillation [orbital rates] from its upward zero crossings.

    Returns NaN if fewer than two crossings are seen.
    """
    t = upward_crossings(theta, x - np.mean(x))
    if t.size < 2:
        return float("nan")
    return float(2.0 * math.pi * (t.size - 1) / (t[-1] - t[0]))


def peaks(theta, x):
    """Orbit angles and values of the local maxima of ``x``."""
    x = np.asarray(x, float)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    return theta[i], x[i]


def taut_intervals(result, tether):
    """``(start, end)`` sample-index pairs of the intervals where tether ``tether`` (from 1) is taut."""
    taut = result.tension_n[:, tether - 1] > 0.0
    edges = np.diff(taut.astype(int))
    starts = list(np.nonzero(edges == 1)[0] + 1)
    ends = list(np.nonzero(edges == -1)[0] + 1)
    if taut[0]:
        starts.insert(0, 0)
    if taut[-1]:
        ends.append(taut.size)
    return list(zip(starts, ends, strict=True))


def plot_both_tethers(ax, result, title):
    """Tether 1 solid and tether 2 dashed (they overlap when the load is shared), on ``ax``."""
    from tethercontrol.results.plotting import plot_tension

    plot_tension(result, ax, tether=1, color="C0")
    ax.plot(orbits(result.theta), result.tension_n[:, 1], lw=0.6, color="C1", ls="--",
            label="tether 2 (dashed)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax.set_title(title)


def fmt(v, digits=3):
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}"


def write_outputs(out: Path, stem: str, figures: dict, note: str) -> list[Path]:
    """Save ``figures`` as ``out/stem_<name>.png`` and the note as ``out/stem.md``, each file
    written whole or not at all (a Ctrl-C leaves no half-written file). The note shows its
    figures after its first paragraph, so that it reads as a page (the docs' Validation pages
    are these notes)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        p = out / f"{stem}_{name}.png"
        save_figure(p, fig, dpi=110)
        paths.append(p)
    p = out / f"{stem}.md"
    write_text(p, with_figures(note, [q.name for q in paths]))
    paths.append(p)
    return paths


def with_figures(note: str, names: list[str]) -> str:
    """``note`` with a Markdown image of each file in ``names`` after its first paragraph."""
    if not names:
        return note
    lines = note.splitlines()
    title = lines[0].lstrip("# ").strip()
    # the first blank line after the first paragraph (the title is line 0, a blank line 1)
    end = next((i for i in range(2, len(lines)) if not lines[i].strip()), len(lines))
    images = [f"![{title}]({name})" for name in names]
    return "\n".join(lines[:end] + [""] + images + lines[end:]) + "\n"


def cli(run, note, stem, description, default_orbits=None):
    """A ``main()`` for an analysis module: parse ``--out`` (and ``--orbits``), run, write."""

    def main(argv=None):
        ap = argparse.ArgumentParser(description=description)
        ap.add_argument("--out", default="out", help="output folder (default out/)")
        if default_orbits is not None:
            ap.add_argument("--orbits", type=float, default=default_orbits,
                            help=f"duration in orbits (default {default_orbits})")
        args = ap.parse_args(argv)
        metrics, figures = run(orbits=args.orbits) if default_orbits is not None else run()
        paths = write_outputs(Path(args.out), stem, figures, note(metrics))
        for p in paths:
            print(f"wrote {p}")
        return metrics

    return main
