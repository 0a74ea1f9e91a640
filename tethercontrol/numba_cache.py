"""numba's disk cache: what is in it, a first run that has to fill it, and writing it safely.

The package's compiled functions (:data:`tethercontrol.compiled.kernel`) are cached on disk
beside their sources. This module

- tells whether an entry point is cached (:func:`is_cached`), and says on stderr when a run is
  about to compile one (:func:`announce`), with the time it expects;
- makes numba's cache safe to fill from several processes at once (:func:`install_lock`):
  numba writes a function's cache index without a lock, and two processes adding different
  versions of one function at the same time can leave the index naming one version's machine
  code for the other, which crashes or computes the wrong thing when loaded (numba issue 4807,
  "Cache causes segmentation faults when generated in parallel"). The lock serializes the
  write of an index and its data file per cache folder, and the data file is written before
  the index names it, so that parallel compiles (``tethercontrol compile``, pytest-xdist, a
  Monte Carlo's workers), a reader between the writes or a process ended between them can
  only cost a compile again.

Both reach into numba's cache objects (``Dispatcher._cache._cache_file``, an
``IndexDataCacheFile``), for which numba has no public API; where those are missing the
answer is "cached" and no lock is installed, which is numba's own behaviour.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys

__all__ = ["FIRST_COMPILE_S", "AHEAD_S", "is_cached", "announce", "announcing", "install_lock",
           "cache_lock"]

#: rough time [s] numba takes to compile each run path from a cold cache, on one core of a
#: 2020s laptop or CI machine (compiling is single-threaded): what :func:`announce` quotes
FIRST_COMPILE_S = {"open loop": 20, "closed loop": 75, "sampled loop in Python": 110,
                   "closed loop with the EKF": 125, "closed loop with the UKF": 115,
                   "bead model (tethers with mass)": 20}

#: the same, each path as ``tethercontrol compile`` (:mod:`tethercontrol.runs.ahead`) takes it on
#: two cores, after the paths before it in its process: what that command quotes
AHEAD_S = {"open loop": 20, "closed loop": 35, "sampled loop in Python": 70,
           "closed loop with the EKF": 25, "closed loop with the UKF": 30,
           "bead model (tethers with mass)": 1}

_ANNOUNCED: set = set()
_SILENT = [False]


@contextlib.contextmanager
def announcing(enabled: bool):
    """Within the block, :func:`announce` says nothing unless ``enabled`` (the compile command
    prints its own progress)."""
    before = _SILENT[0]
    _SILENT[0] = not enabled
    try:
        yield
    finally:
        _SILENT[0] = before


def is_cached(dispatcher) -> bool:
    """Whether ``dispatcher`` has a compiled version in this process or in numba's disk cache,
    for its current source.

    Reads numba's cache index (``Dispatcher._cache._cache_file._load_index``, not public API:
    numba has none for this). Where that is missing, the answer is True: the worst case is a
    first-run notice not shown, never a run refused.
    """
    if dispatcher.overloads:
        return True
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    load_index = getattr(cache_file, "_load_index", None)
    if load_index is None:
        return True
    return bool(load_index())


def announce(dispatcher, group: str) -> None:
    """Say on stderr, once per process, that ``dispatcher``, an entry point of ``group`` (a key
    of :data:`FIRST_COMPILE_S`), is about to be compiled, and about how long that takes."""
    if _SILENT[0] or dispatcher in _ANNOUNCED or is_cached(dispatcher):
        return
    _ANNOUNCED.add(dispatcher)
    print(f"tethercontrol: compiling the {group} (first run after an install or an update: "
          f"about {FIRST_COMPILE_S[group]} s, once; `tethercontrol compile` does it ahead)",
          file=sys.stderr, flush=True)


@contextlib.contextmanager
def cache_lock(folder: str):
    """An exclusive lock on numba's cache in ``folder`` between processes (``flock`` on a lock
    file there; POSIX only: elsewhere, and where the file cannot be made, no lock)."""
    try:
        import fcntl
    except ImportError:  # Windows: numba's behaviour
        yield
        return
    try:
        fd = os.open(os.path.join(folder, "tethercontrol-cache.lock"), os.O_RDWR | os.O_CREAT,
                     0o644)
    except OSError:  # a read-only cache folder: numba's own save reports it
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # (closing releases the lock)


_PARTS = ("_index_path", "_load_index", "_save_index", "_save_data", "_data_name", "_dump")


def _save_data_first(self, key, data):
    """numba's ``IndexDataCacheFile.save`` with the data file written before the index names it:
    numba writes the index first, so that a process ended between the two writes, or a reader
    between them, could find the index naming a data file not yet written, or an older one of
    the same number left from a previous version of the source."""
    overloads = self._load_index()
    name = overloads.get(key)
    new = name is None
    if new:
        existing = set(overloads.values())
        number = 1
        while self._data_name(number) in existing:
            number += 1
        name = self._data_name(number)
    self._save_data(name, data)
    if new:
        overloads[key] = name
        try:
            self._save_index(overloads)
        except ReferenceError:
            self._save_index(_writable(self, overloads))


def _writable(self, overloads):
    """The index's entries that can be written back. A kernel called from Python with a compiled
    function as an argument (a test passing the right-hand side) is keyed on that function's
    dispatcher, which exists only in the process that compiled it: reading the index in another
    process rebuilds it, and once that copy is collected the entry's key holds a dead reference.
    Such an entry can never match a call again, and numba cannot pickle it; it is left out (its
    data file stays, unnamed)."""
    kept = {}
    for key, name in overloads.items():
        try:
            self._dump({key: name})
        except ReferenceError:
            continue
        kept[key] = name
    return kept


def install_lock() -> bool:
    """Make numba's ``IndexDataCacheFile.save`` (read the index, name the data file, write
    both) hold :func:`cache_lock` of its folder and write the data file first; True if
    installed (once per process). Where numba's class lacks the parts it uses, nothing is
    changed."""
    try:
        from numba.core.caching import IndexDataCacheFile
    except ImportError:
        return False
    save = getattr(IndexDataCacheFile, "save", None)
    if save is None or not all(hasattr(IndexDataCacheFile, p) or p == "_index_path"
                               for p in _PARTS):
        return False
    if getattr(save, "_tethercontrol_locked", False):
        return True

    @functools.wraps(save)
    def locked_save(self, key, data):
        folder = os.path.dirname(getattr(self, "_index_path", ""))
        if not folder:
            return save(self, key, data)
        with cache_lock(folder):
            return _save_data_first(self, key, data)

    locked_save._tethercontrol_locked = True
    IndexDataCacheFile.save = locked_save
    return True
