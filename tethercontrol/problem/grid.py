"""The output grid of a run, and the memory it would take (refused before it is allocated)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import ConfigurationError

__all__ = ["output_bytes", "output_grid", "physical_memory_bytes"]

#: largest number of output samples :func:`tethercontrol.simulate` allocates without ``force``
#: (about 3 GB in memory and 5 GB of CSV for two tethers)
MAX_SAMPLES = 10_000_000


def output_grid(orbits: float, points_per_orbit: int, n_tethers: int = 2,
                force: bool = False) -> np.ndarray:
    """The output orbit angles ``theta`` of a run: ``points_per_orbit`` per orbit, both ends in.

    Refused before anything is allocated: more than :data:`MAX_SAMPLES` samples unless
    ``force``, and, even so, more than half the machine's memory (:func:`output_bytes`)."""
    n_out = max(2, int(round(points_per_orbit * orbits)) + 1)
    need = output_bytes(n_out, n_tethers)
    if n_out > MAX_SAMPLES and not force:
        csv = _CSV_BYTES_PER_VALUE * n_out * (10 + 6 * n_tethers)
        raise ConfigurationError(
            f"orbits * points_per_orbit = {orbits:g} * {points_per_orbit} asks for {n_out:.4g} "
            f"output samples (about {need / 1e9:.3g} GB in memory, {csv / 1e9:.3g} GB of CSV); at "
            f"most {MAX_SAMPLES:.0e} without force=True (--force): lower points_per_orbit")
    total = physical_memory_bytes()
    if total is not None and need > MEMORY_SHARE * total:
        raise ConfigurationError(
            f"{n_out:.4g} output samples would take about {need / 1e9:.3g} GB, more than half this "
            f"machine's {total / 1e9:.3g} GB: lower points_per_orbit or orbits")
    return np.linspace(0.0, 2.0 * math.pi * orbits, n_out)


#: bytes a run keeps per output sample and tether count: the state, tensions, strains and the
#: result's SI copies (about 20 + 8 N float64 values), and a CSV value's typical size
_BYTES_PER_VALUE, _CSV_BYTES_PER_VALUE = 8, 22


def output_bytes(samples: int, n_tethers: int) -> float:
    """Memory [bytes] a run with ``samples`` output samples keeps (an estimate, to refuse early)."""
    return float(samples) * _BYTES_PER_VALUE * (20 + 8 * n_tethers)


#: the share of the machine's memory a run (or a Monte Carlo's traces) may take
MEMORY_SHARE = 0.5


def physical_memory_bytes() -> float | None:
    """This machine's memory [bytes], or None where the OS does not say."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None


