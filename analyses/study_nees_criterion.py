"""Study: how often a consistent filter passes the Monte Carlo's NEES test.

The required test: in a Monte Carlo of ``paper-1km-two`` (``lqr-reel-rate`` on the estimate, 50 runs
of 2 orbits), the average NEES over the runs stays inside its 95 % chi-square bounds at >= 90 %
of times. If each time's average were a fresh draw, a consistent filter would be inside at 95 %
of them give or take 0.2 %. But a run's estimation error is not white in time: the NEES of a run
changes over a good part of an orbit, so the 50-run average at one time and at the next are
nearly the same draw, and the share of times inside is an average over few independent ones.

This study

1. measures that persistence: ``runs`` runs of that Monte Carlo (seed 0, the shipped
   ``ekf``; :func:`tethercontrol.runs.montecarlo.run_one`, the command's own runs), the
   autocorrelation over time of each run's NEES about the runs' average at that time (after the
   first 0.04 orbit), averaged over the runs, and the lag at which it falls to one half;
2. builds a filter consistent by construction with that persistence: each run's error, 6
   states, a Gaussian AR(1) process of unit covariance whose NEES (``|e|^2``, of correlation
   ``rho^2``) keeps half its correlation over the measured lag;
3. applies the test to its 50-run averages on ``seeds`` seeds and gives the share of seeds that
   pass.

The model is a simplification: one exponential persistence, matched at half correlation (the
measured one, for the shipped ``ekf``, falls faster over the first few tenths of an orbit and
slower after; the figure shows both); it leaves out the filter's first
0.04 orbit and its bias. And the persistence is measured on the filter itself, so
runs that stay overconfident or conservative for the whole run lengthen it: the note compares
the spread of the runs' time-mean NEES with the model's, which says how much of it is that.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import chi2

from tethercontrol.runs.montecarlo import run_one

from ._common import cli, fmt

STEM = "study_nees_criterion"
CASE, LAW, ESTIMATOR = "paper-1km-two", "lqr-reel-rate", "ekf"
START = 0.04  # orbits: the filter's first transient, left out of the persistence
PASS = 0.90  # the requirement: inside at >= 90 % of times


def measured_runs(runs: int, orbits: float, seed: int = 0):
    """The NEES traces (runs x samples) and their times [orbits] of the Monte Carlo's first
    ``runs`` runs (of a Monte Carlo of ``runs`` runs; no run may diverge)."""
    traces = [run_one(CASE, [], LAW, ESTIMATOR, orbits, seed, i, runs, truth_fed=False)
              for i in range(runs)]  # (the NEES only: no truth-fed twin of each run)
    failed = [t["index"] for t in traces if "failed" in t]
    if failed:
        raise RuntimeError(f"runs {failed} diverged: the persistence needs every run")
    theta = np.asarray(traces[0]["theta"])
    return theta / (2 * np.pi), np.array([t["nees"] for t in traces])


def autocorrelation(nees, lags):
    """The autocorrelation at ``lags`` (samples) of each run's NEES about the runs' average at
    each time, averaged over the runs (normalized by its lag-0 value)."""
    d = nees - nees.mean(axis=0)
    c = np.array([np.mean(d[:, : d.shape[1] - k] * d[:, k:]) for k in lags])
    return c / c[0]


def half_lag(lag_orbits, corr):
    """The first lag at which ``corr`` falls to one half (linear interpolation)."""
    k = int(np.argmax(corr <= 0.5))
    if corr[k] > 0.5:
        raise RuntimeError("the NEES keeps more than half its correlation over every lag measured")
    a, b = corr[k - 1], corr[k]
    return float(lag_orbits[k - 1] + (a - 0.5) / (a - b) * (lag_orbits[k] - lag_orbits[k - 1]))


def _model_nees(half_orbits, rng, runs, orbits, times, dim):
    """The consistent model filter's NEES, an array of shape ``runs`` (an int or a shape: a
    Monte Carlo of runs, or several of them at once) at each of ``times`` times evenly over
    ``orbits``: each run's error a Gaussian AR(1) process of unit covariance whose NEES keeps
    half its correlation over ``half_orbits``."""
    rho = np.sqrt(0.5) ** (orbits / times / half_orbits)  # (the NEES' correlation is rho^2)
    e = rng.standard_normal((*np.atleast_1d(runs), dim))
    for _ in range(times):
        yield np.sum(e * e, axis=-1)
        e = rho * e + np.sqrt(1.0 - rho * rho) * rng.standard_normal(e.shape)


def consistent_fractions(half_orbits, rng, seeds, runs=50, orbits=2.0, times=1080, dim=6):
    """The share of times inside the 95 % bounds of the ``runs``-run average NEES, on each of
    ``seeds`` seeds, of the consistent model filter (:func:`_model_nees`). The seeds' Monte
    Carlos are drawn side by side, each its own independent runs."""
    lo, hi = chi2.ppf([0.025, 0.975], dim * runs) / runs
    inside = np.zeros(seeds)
    for nees in _model_nees(half_orbits, rng, (seeds, runs), orbits, times, dim):
        mean = nees.mean(axis=1)
        inside += (lo <= mean) & (mean <= hi)
    return inside / times


def model_run_means(half_orbits, rng, runs=2000, orbits=2.0, times=1080, dim=6):
    """Each of ``runs`` model runs' time-mean NEES (the consistent model filter,
    :func:`_model_nees`)."""
    return sum(_model_nees(half_orbits, rng, runs, orbits, times, dim)) / times


def run(orbits: float = 2.0, runs: int = 24, seeds: int = 400):
    t, nees = measured_runs(runs, orbits)
    keep = t >= START
    dt = float(np.median(np.diff(t)))
    lags = np.arange(0, int(0.75 * (orbits - START) / dt), 5)  # (up to 3/4 of the span)
    corr = autocorrelation(nees[:, keep], lags)
    lag_orbits = lags * dt
    half = half_lag(lag_orbits, corr)
    mean = float(np.mean(nees[:, keep]))
    rng = np.random.default_rng(0)
    frac = consistent_fractions(half, rng, seeds, orbits=orbits)
    means = np.mean(nees[:, keep], axis=1)
    model = model_run_means(half, rng, orbits=orbits)
    groups = model[: model.size // runs * runs].reshape(-1, runs)  # model Monte Carlos of `runs`
    m = {"runs": runs, "orbits": orbits, "seeds": seeds, "half_correlation_orbits": half,
         "mean_nees": mean, "pass_share": float(np.mean(frac >= PASS)),
         "median_fraction": float(np.median(frac)),
         "p05_fraction": float(np.percentile(frac, 5)),
         "run_mean_std": float(np.std(means)), "model_run_mean_std": float(np.std(model)),
         "run_mean_max": float(np.max(means)),
         "model_share_above_max": float(np.mean(model >= np.max(means))),
         # how often a model Monte Carlo of as many runs spreads as much, or has a run as large
         "model_p_spread": float(np.mean(np.std(groups, axis=1) >= np.std(means))),
         "model_p_max": float(1.0 - (1.0 - np.mean(model >= np.max(means))) ** runs)}
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(lag_orbits, corr, "C0", label=f"{ESTIMATOR}, {runs} runs (seed 0)")
    ax1.plot(lag_orbits, 0.5 ** (lag_orbits / half), "k--", lw=1,
             label=f"AR(1) model: half at {half:.3f} orbit")
    ax1.axhline(0.0, color="0.6", lw=0.6)
    ax1.set_xlabel("lag [orbits]")
    ax1.set_ylabel("autocorrelation of a run's NEES [-]")
    ax1.set_title(f"{CASE}: how long a run's NEES persists")
    ax1.legend(fontsize="small")
    ax2.hist(100 * frac, bins=np.linspace(100 * frac.min(), 100.0, 30), color="C2",
             label=f"consistent filter, NEES half-correlation {half:.2f} orbit")
    ax2.axvline(100 * PASS, color="k", lw=1, label="required threshold, 90 %")
    ax2.set_xlabel("times the 50-run average NEES is inside its 95 % bounds [%]")
    ax2.set_ylabel(f"seeds (of {seeds})")
    ax2.set_title("The test on a filter consistent by construction")
    ax2.legend(fontsize="small", loc="upper left")
    ax2.set_xlim(100 * frac.min() - 1, 101)
    return m, {"pass": fig}


def _spread_reading(m) -> str:
    """What the runs' spread says, against the model's, as two tests at 5 %: how often a model
    Monte Carlo of as many runs spreads as much (``model_p_spread``), and how often its largest
    run is as large (``model_p_max``)."""
    p = (f"a model Monte Carlo of {m['runs']} runs spreads as much in "
         f"{100 * m['model_p_spread']:.3g} % of draws and has a run as large in "
         f"{100 * m['model_p_max']:.3g} %")
    if min(m["model_p_spread"], m["model_p_max"]) < 0.05:
        return (f"{p}, so a few runs stay overconfident for longer than a consistent filter's "
                "errors would, which lengthens the measured persistence and lowers the share "
                "above.")
    return (f"{p}: the filter's spread is not told apart from a consistent one's by this test, "
            "and the persistence measured is not from a few runs gone wrong.")


def note(m) -> str:
    return f"""# Study: how often a consistent filter passes the Monte Carlo's NEES test

`python -m analyses.study_nees_criterion` ({m['runs']} runs of {m['orbits']:g} orbits measured,
{m['seeds']} seeds of the model filter). Figure: `{STEM}_pass.png`. The method is in the module
docstring.

- A run's NEES keeps half its correlation over {fmt(m['half_correlation_orbits'], 3)} orbit
  (`{ESTIMATOR}` on `{CASE}`, after the first {START} orbit; these runs' mean NEES there
  {fmt(m['mean_nees'], 3)}, against 6: with this persistence, few runs say little about the
  mean).
- A filter consistent by construction with that persistence passes the required test (the 50-run
  average inside its 95 % bounds at >= 90 % of times) on {fmt(100 * m['pass_share'], 3)} % of
  seeds (median share of times inside {fmt(100 * m['median_fraction'], 4)} %, 5th percentile
  {fmt(100 * m['p05_fraction'], 4)} %).
- How much of that persistence is the filter's own: its runs' time-mean NEES spread by
  {fmt(m['run_mean_std'], 2)} (largest {fmt(m['run_mean_max'], 3)}) against the model's
  {fmt(m['model_run_mean_std'], 2)} (a run at or above that largest in
  {fmt(100 * m['model_share_above_max'], 2)} % of the model's): {_spread_reading(m)}
- So the test on one seed is a noisy one, and passing on every one of 20 seeds is not what even a
  consistent filter does with errors this persistent. The model's one exponential is matched at
  half correlation only (the figure shows the measured persistence beside it). The docs'
  "Estimation" page sets the measured seeds beside the pass share.
"""


main = cli(run, note, STEM, "How often a consistent filter passes the Monte Carlo's NEES test.",
           2.0)

if __name__ == "__main__":
    main()
