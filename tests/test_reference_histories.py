"""Every preset, shipped law, tether model and estimator gives the history it gave before the
package moved into its subpackages.

The reference arrays (``tests/data/reference_histories.npz``) were recorded with
``tests/data/record_reference.py`` on the code before the move (the last single-folder layout);
the same script, run here, must give them again to the bit: the move and the refactors of the
compiled core that came with it (one Runge-Kutta stage loop, named records in place of
positional arguments) keep every floating-point operation and its order. The estimator runs
were recorded again after one deliberate change of arithmetic (the censored update's moments,
see the recording script); the rest are the recording from before the move. The sensor watch's
arrays (``sensor_J_flagged``, ``trace:flags``) were added when the watch came, every other
array of those runs checked to the bit against the recording before it. The runs of reel laws
whose ramps end a short way into a sample were recorded again when the plant took those pieces
in one Bogacki-Shampine step, each within 7e-12 (EKF-fed: 4e-10) of its earlier state history
(the recording script gives the figures).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
sys.path.insert(0, str(DATA))
import record_reference  # noqa: E402

REFERENCE = np.load(DATA / "reference_histories.npz")


@pytest.mark.parametrize("run", record_reference.RUNS, ids=[r[0] for r in record_reference.RUNS])
def test_history_is_the_recorded_one_to_the_bit(run):
    got = record_reference.record(*run)
    want = {k: REFERENCE[k] for k in REFERENCE.files if k.startswith(f"{run[0]}/")}
    assert sorted(got) == sorted(want)
    for key, value in want.items():
        np.testing.assert_array_equal(got[key], value, err_msg=key)
