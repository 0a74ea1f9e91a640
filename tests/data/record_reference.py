"""Record the reference histories that ``tests/test_reference_histories.py`` compares against.

Every preset open loop, every shipped controller design on a case it is made for, the tethers
with mass, and the estimators in closed loop: short runs (a few hundred samples of the
controllers, a few dozen output points) that still pass through slack/taut events. It uses the
public API only (``tethercontrol.case``, ``load_case``, ``simulate``), so that the same script
records the histories of any version of the package; the file it writes,
``tests/data/reference_histories.npz``, was recorded before the package moved into its
subpackages and is the yardstick the move is held to. The estimator runs (``est-*``) were
recorded again once, after the censored update's moments were made exact where a variance is
small against the mean's square (they moved by about 1e-9 relative). Two ran on another path
on purpose and were recorded again: ``est-ukf-*`` when the UKF-fed loop was compiled, and
``est-ekf-lqr-tension-1km`` when the EKF of the tension servos was (the earlier recording of
that run, the Python loop's, is kept to the bit as ``est-ekf-lqr-tension-python-loop-1km``).
When the shipped ``ekf`` gained its fading (the earlier ``ekf-fading``, reworked) the
``est-ekf-fading-*`` run was dropped and ``est-ekf-plain-*`` (the EKF without fading) recorded;
the ``ekf`` runs, in which the fading does not act, kept their recordings to the bit. When the
plant took a reel ramp's short pieces in one Bogacki-Shampine step
(:mod:`tethercontrol.integrate.shortpiece`), the runs whose ramps end a short way into a sample
were recorded again (``law-lqr-reel-rate-1km``, ``law-lqr-reel-rate-four``,
``law-retrieval-lqr``, ``law-deployment-lqr`` and the three EKF-fed ``lqr-reel-rate`` runs at
1 km): against the earlier recording their states moved by at most 7e-12 and their tensions by
2e-10 of their largest values; the EKF-fed ones, whose law acts on the estimate, by 4e-10 and
3e-8. Every other run is the recording from before the move.

Run: ``.venv/bin/python tests/data/record_reference.py [--only PREFIX]`` (about a minute once
compiled); ``--only`` records the runs whose key starts with ``PREFIX`` again and keeps the
others as they are in the file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import tethercontrol as tc

#: (key, case, overrides, simulate keyword arguments)
RUNS = [
    *[(f"open-{name}", name, (), {"orbits": 0.05}) for name in (
        "paper-1km-single", "paper-1km-two", "paper-100km-single", "paper-100km-two",
        "paper-retrieval-1km-single", "paper-retrieval-1km-two", "paper-retrieval-100km-single",
        "paper-retrieval-100km-two", "three-tether-1km", "four-tether-1km", "four-tether-100km",
        "deployment-1km-two", "deployment-300m-two")],
    ("open-beads-100km", "paper-100km-two", ("tether.density_kg_m3=7850", "tether.beads=4"),
     {"orbits": 0.02}),
    ("open-damped-1km", "paper-1km-two", ("tether.damping_s=0.5",), {"orbits": 0.05}),
    *[(f"law-{law}-1km", "paper-1km-two", (), {"orbits": 0.05, "controller": law})
      for law in ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")],
    *[(f"law-{law}-100km", "paper-100km-two", (), {"orbits": 0.02, "controller": law})
      for law in ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")],
    *[(f"law-{law}-four", "four-tether-1km", (), {"orbits": 0.05, "controller": law})
      for law in ("onoff", "lqr-reel-rate")],
    ("law-retrieval-lqr", "paper-retrieval-1km-two", (), {"orbits": 0.05,
                                                          "controller": "retrieval-lqr"}),
    ("law-deployment-lqr", "deployment-1km-two", (), {"orbits": 0.05,
                                                      "controller": "retrieval-lqr"}),
    ("law-rupp", "paper-retrieval-1km-two", (), {"orbits": 0.05, "controller": "rupp"}),
    ("law-lqr-reel-rate-beads", "paper-100km-two", ("tether.density_kg_m3=7850",
                                                    "tether.beads=4"),
     {"orbits": 0.01, "controller": "lqr-reel-rate"}),
    ("est-ekf-lqr-reel-rate-1km", "paper-1km-two", (),
     {"orbits": 0.05, "controller": "lqr-reel-rate", "estimator": "ekf"}),
    ("est-ekf-plain-lqr-reel-rate-1km", "paper-1km-two", (),
     {"orbits": 0.05, "controller": "lqr-reel-rate", "estimator": "ekf-plain"}),
    ("est-ekf-python-loop-1km", "paper-1km-two", (),
     {"orbits": 0.02, "controller": "lqr-reel-rate", "estimator": "ekf", "loop": "python"}),
    ("est-ekf-lqr-tension-1km", "paper-1km-two", (),
     {"orbits": 0.02, "controller": "lqr-tension", "estimator": "ekf"}),
    ("est-ekf-lqr-tension-python-loop-1km", "paper-1km-two", (),
     {"orbits": 0.02, "controller": "lqr-tension", "estimator": "ekf", "loop": "python"}),
    ("est-ukf-lqr-reel-rate-100km", "paper-100km-two", (),
     {"orbits": 0.01, "controller": "lqr-reel-rate", "estimator": "ukf"}),
    ("est-ekf-open-100km", "paper-100km-two", (), {"orbits": 0.01, "estimator": "ekf"}),
]

POINTS = 40  # output points per run (each run's own grid: points_per_orbit = POINTS / orbits)


def record(key, case, overrides, kw):
    """The arrays of one run, keyed ``key/field``."""
    system = tc.load_case(case, list(overrides))
    kw = dict(kw)
    kw["points_per_orbit"] = int(round(POINTS / kw["orbits"]))
    r = tc.simulate(system, **kw)
    out = {"theta": r.theta, "state": r.state, "tension_n": r.tension_n, "strain": r.strain,
           "unstretched_m": r.unstretched_length_m,
           "events": np.array([[e["theta"], e["tether"], 1.0 if e["kind"] == "taut" else -1.0,
                                e.get("segment", 0)] for e in r.events]).reshape(-1, 4)}
    for name, col in r.extra.items():
        out[f"extra:{name}"] = np.asarray(col)
    if r.estimator_trace is not None:
        for name, col in r.estimator_trace.items():
            out[f"trace:{name}"] = np.asarray(col, float)
    return {f"{key}/{k}": v for k, v in out.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="record only the runs whose key starts with this")
    args = ap.parse_args(argv)
    path = Path(__file__).with_name("reference_histories.npz")
    arrays = {}
    if args.only:
        kept = np.load(path)
        arrays = {k: kept[k] for k in kept.files if not k.startswith(args.only)}
    for key, case, overrides, kw in RUNS:
        if key.startswith(args.only):
            print(key, flush=True)
            arrays.update(record(key, case, overrides, kw))
    np.savez_compressed(path, **arrays)
    print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB, {len(RUNS)} runs)")


if __name__ == "__main__":
    main()
