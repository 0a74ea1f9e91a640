"""Compiling ahead (``tethercontrol compile``) and the first-run notice."""

import importlib.util
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
from numba.core import event

import tethercontrol as tc
from tethercontrol import numba_cache
from tethercontrol.app.cli import main
from tethercontrol.runs import ahead

_SOURCE = '''
from tethercontrol.compiled import kernel


@kernel
def twice(x):
    return 2.0 * x
'''


def _module(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_an_uncompiled_entry_point_is_announced_once_then_loaded_from_the_cache(tmp_path, capsys):
    path = tmp_path / "first_run_kernel.py"
    path.write_text(_SOURCE)
    mod = _module(path)
    assert not numba_cache.is_cached(mod.twice)
    numba_cache.announce(mod.twice, "open loop")
    err = capsys.readouterr().err
    assert err == ("tethercontrol: compiling the open loop (first run after an install or an "
                   f"update: about {numba_cache.FIRST_COMPILE_S['open loop']} s, once; "
                   "`tethercontrol compile` does it ahead)\n")
    numba_cache.announce(mod.twice, "open loop")  # once per process
    assert capsys.readouterr().err == ""
    assert mod.twice(1.5) == 3.0
    # another process finds it in numba's disk cache, for this source
    code = ("import importlib.util, sys; from tethercontrol.numba_cache import is_cached; "
            f"s = importlib.util.spec_from_file_location('first_run_kernel', {str(path)!r}); "
            "m = importlib.util.module_from_spec(s); s.loader.exec_module(m); "
            "print(is_cached(m.twice))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
    path.write_text(_SOURCE.replace("2.0 * x", "3.0 * x"))  # an edit: the cache is stale
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_announcing_off_says_nothing(tmp_path, capsys):
    path = tmp_path / "silent_kernel.py"
    path.write_text(_SOURCE)
    mod = _module(path)
    with numba_cache.announcing(False):
        numba_cache.announce(mod.twice, "closed loop")
    assert capsys.readouterr().err == ""


def test_the_cache_lock_serializes_numbas_cache_writes(tmp_path):
    # numba's IndexDataCacheFile.save runs under the package's lock: while another holder has
    # the folder's lock, a compile's cache write waits for it (a thread stands in for a second
    # process: flock locks open files, so two opens in one process exclude each other too)
    import threading
    import time

    from numba.core.caching import IndexDataCacheFile

    path = tmp_path / "locked_kernel.py"
    path.write_text(_SOURCE)
    mod = _module(path)  # (importing tethercontrol.compiled installs the lock)
    assert getattr(IndexDataCacheFile.save, "_tethercontrol_locked", False)
    # numba's cache folder for this source (beside it, or under NUMBA_CACHE_DIR where that is set)
    folder = Path(mod.twice._cache._cache_file._index_path).parent
    folder.mkdir(parents=True, exist_ok=True)
    done = threading.Event()

    def compile_it():
        mod.twice(1.0)
        done.set()

    with numba_cache.cache_lock(str(folder)):
        worker = threading.Thread(target=compile_it)
        worker.start()
        for _ in range(600):  # numba adds the compiled version, then writes the cache
            if mod.twice.overloads:
                break
            time.sleep(0.05)
        assert mod.twice.overloads, "the function did not compile within 30 s"
        time.sleep(0.2)
        assert not done.is_set()  # compiled, and waiting for the lock to write the cache
        assert not list(folder.glob("*.nbi"))
    worker.join(60)
    assert done.is_set() and list(folder.glob("locked_kernel.twice-*.nbi"))


def test_the_cache_writes_the_data_before_the_index_names_it(tmp_path, monkeypatch):
    # an index written first could name a data file not yet written (a process ended between
    # the two writes, a reader between them): each time the index is written, every file it
    # names exists already
    from numba.core.caching import IndexDataCacheFile

    seen = []
    save_index = IndexDataCacheFile._save_index

    def spy(self, overloads):
        seen.append(sorted(os.path.exists(self._data_path(n)) for n in overloads.values()))
        return save_index(self, overloads)

    monkeypatch.setattr(IndexDataCacheFile, "_save_index", spy)
    path = tmp_path / "ordered_kernel.py"
    path.write_text(_SOURCE)
    mod = _module(path)
    assert mod.twice(1.5) == 3.0 and mod.twice(2) == 4  # two versions: float64 and int64
    assert seen == [[True], [True, True]]


class _Vanished:
    """A key numba cannot pickle: a dispatcher type whose dispatcher is gone."""

    def __reduce__(self):
        raise ReferenceError("underlying object has vanished")


class _IndexFile:
    """The parts of numba's IndexDataCacheFile that the save uses, in memory."""

    def __init__(self, overloads):
        self.overloads, self.data = overloads, {}

    def _load_index(self):
        return dict(self.overloads)

    def _data_name(self, number):
        return f"k.{number}.nbc"

    def _save_data(self, name, data):
        self.data[name] = data

    def _dump(self, obj):
        return pickle.dumps(obj)

    def _save_index(self, overloads):
        self._dump(overloads)
        self.overloads = overloads


def test_an_index_entry_keyed_on_a_vanished_dispatcher_is_dropped_not_fatal():
    # A kernel called from Python with a compiled function as its argument is keyed on that
    # function's dispatcher; in a later process numba reads the index back with a rebuilt copy,
    # which can be collected before the index is written again. numba then cannot pickle the
    # index, and every compile of that kernel failed ("underlying object has vanished"): the
    # entry, which can never match a call again, is left out instead
    dead = ("sig", _Vanished())
    cache = _IndexFile({dead: "k.1.nbc", ("float64",): "k.2.nbc"})
    numba_cache._save_data_first(cache, ("int64",), b"code")
    assert cache.overloads == {("float64",): "k.2.nbc", ("int64",): "k.3.nbc"}
    assert cache.data == {"k.3.nbc": b"code"}
    # with nothing to drop, the index is written as it is
    numba_cache._save_data_first(cache, ("bool",), b"more")
    assert list(cache.overloads.values()) == ["k.2.nbc", "k.3.nbc", "k.1.nbc"]


class _Compiles(event.Listener):
    def __init__(self):
        self.names = []

    def on_start(self, ev):
        self.names.append(ev.data["dispatcher"].py_func.__qualname__)

    def on_end(self, ev):
        pass


@pytest.mark.slow
def test_after_compile_no_run_path_compiles_anything(capsys):
    ahead.compile_ahead()
    assert ahead.pending() == []
    capsys.readouterr()
    assert main(["compile"]) == 0
    assert capsys.readouterr().err == "compile: every kernel is compiled and cached already\n"
    listener = _Compiles()
    event.register("numba:compile", listener)
    try:
        # other cases, laws and estimators than the compile groups run: the same compiled types
        s = tc.load_case("four-tether-100km", ["tether.density_kg_m3=7850", "tether.beads=1"])
        tc.simulate(s, 0.002)
        s = tc.case("paper-100km-two")
        tc.simulate(s, 0.002)
        for law in ("rate-damping", "lqr-tension"):
            tc.simulate(s, 0.003, controller=law)
        tc.simulate(s, 0.003, controller="lqr-reel-rate", estimator="ekf-plain")
        tc.simulate(tc.case("four-tether-100km"), 0.003, controller="rate-damping",
                    estimator="ukf")
        tc.simulate(s, 0.003, controller="onoff", estimator="ekf")
        r = tc.simulate(s, 0.003, controller="lqr-tension", estimator="ekf")  # (the encoders')
        assert r.controller["loop"] == "compiled"
        r = tc.simulate(tc.case("paper-retrieval-1km-two"), 0.003, controller="retrieval-lqr")
        assert r.controller["loop"] == "compiled"  # (the scheduled law: the linear law's loop)
        # an eccentric orbit's outputs (its true anomalies), a law bound to tethers with mass
        tc.simulate(tc.load_case("paper-100km-two", ["orbit.eccentricity=0.02"]), 0.002).columns()
        tc.simulate(tc.load_case("paper-100km-two", ["tether.density_kg_m3=7850", "tether.beads=3"]),
                    0.002, controller="lqr-tension")
    finally:
        event.unregister("numba:compile", listener)
    assert listener.names == [], f"compiled although tethercontrol compile ran: {listener.names}"


def test_compile_is_listed_in_the_cli_help_and_every_group_has_its_times(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "compile" in capsys.readouterr().out
    names = [g.name for g in ahead.GROUPS]
    assert list(numba_cache.AHEAD_S) == names and list(numba_cache.FIRST_COMPILE_S) == names
    # a path from a cold cache takes at least what compiling it after the others takes
    assert all(numba_cache.FIRST_COMPILE_S[n] >= numba_cache.AHEAD_S[n] > 0 for n in names)
