"""Ctrl-C at several moments of a command, and the output folder afterwards.

Each test starts the CLI in a subprocess, sends SIGINT at a chosen moment and checks: the exit
status is 130 with a one-line message (no traceback, no segmentation fault), the process stops
long before the run would have ended, and the output folder holds either the previous run's
files, byte for byte, or nothing: never a mix, never a staging folder.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import interrupts
from tethercontrol.errors import Interrupted
from tethercontrol.results.outputs import OutputFolder
from tethercontrol.runs import ahead

#: the tests of a previous run's folder, in one pytest-xdist worker (make test passes --dist
#: loadgroup), so that the folder is made once
_PREVIOUS = pytest.mark.xdist_group("previous-run")

CLI = [sys.executable, "-m", "tethercontrol.app.cli"]
#: a run that takes about a minute here: far longer than any interrupt may take to act
LONG = ["simulate", "paper-1km-two", "--orbits", "20000", "--points-per-orbit", "1"]


def _start(args):
    # in a process group of its own, which its workers join: the test can then end exactly the
    # processes it started, and see that none is left. SIGINT must reach the child as a
    # terminal's Ctrl-C would (not ignored as in a background job)
    return subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _group_alive(proc) -> bool:
    try:
        os.killpg(proc.pid, 0)
    except ProcessLookupError:
        return False
    return True


def _assert_no_process_left(proc):
    """No worker left: the process group the test started is empty (a hang guard of 10 s)."""
    for _ in range(100):
        if not _group_alive(proc):
            break
        time.sleep(0.1)
    assert not _group_alive(proc), "worker processes left behind"


def _interrupt(proc, hang_s=60.0):
    """Send Ctrl-C and wait for the exit; ``hang_s`` only guards against a hang (the run itself
    would take minutes): how fast it stops is judged by where, not by the clock."""
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=hang_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # this test's processes, and only those
        out, err = proc.communicate()
        pytest.fail(f"still running {hang_s} s after Ctrl-C; stderr: {err[-2000:]}")
    return proc.returncode, out, err


def _snapshot(folder: Path):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def previous_run(tmp_path_factory):
    """A folder holding a complete earlier run (with a controller: it has actuators.png)."""
    out = tmp_path_factory.mktemp("previous")
    subprocess.run(CLI + ["simulate", "paper-1km-two", "--orbits", "0.2", "--controller",
                          "lqr-reel-rate", "--out", str(out), "--quiet"], check=True)
    return out


@_PREVIOUS
@pytest.mark.parametrize("delay_s", [0.2, 1.0, 2.5, 5.0])
def test_ctrl_c_during_a_run_exits_130_and_leaves_the_old_folder(previous_run, tmp_path, delay_s):
    # the moments: importing numpy/scipy/numba, loading the compiled core, running (before
    # about 30 ms the command line itself is still loading: Python's own KeyboardInterrupt)
    out = tmp_path / "run"
    out.mkdir()
    for name, data in _snapshot(previous_run).items():
        (out / name).write_bytes(data)
    before = _snapshot(out)
    proc = _start(LONG + ["--out", str(out)])
    time.sleep(delay_s)
    rc, _, err = _interrupt(proc)
    assert rc == 130, err
    assert "Traceback" not in err and "Segmentation" not in err
    assert err.strip().splitlines()[-1].startswith("tethercontrol: interrupted")
    assert "no output folder was changed" in err
    assert _snapshot(out) == before


def test_ctrl_c_in_the_integration_names_the_orbit_angle(tmp_path):
    proc = _start(["simulate", "paper-1km-two", "--orbits", "3000", "--points-per-orbit", "1",
                   "--out", str(tmp_path / "x")])
    while "simulate paper-1km-two: 10%" not in (line := proc.stderr.readline()):
        assert line, "the run ended without reporting progress"
    rc, _, err = _interrupt(proc)
    assert rc == 130
    # it stopped where it was: soon after the 10 % it had reported, far from the end
    theta = float(err.split("theta = ")[1].split()[0])
    assert 0.1 * 2 * np.pi * 3000 < theta < 0.5 * 2 * np.pi * 3000
    assert not (tmp_path / "x" / "summary.json").exists()
    assert not list((tmp_path / "x").glob(".tethercontrol-partial-*"))


@_PREVIOUS
def test_ctrl_c_while_writing_keeps_the_old_files(previous_run, tmp_path):
    # 10^6 rows of history take seconds to write: interrupt as soon as the staged CSV appears
    out = tmp_path / "run"
    out.mkdir()
    for name, data in _snapshot(previous_run).items():
        (out / name).write_bytes(data)
    before = _snapshot(out)
    proc = _start(["simulate", "paper-100km-two", "--orbits", "1", "--points-per-orbit",
                   "1000000", "--out", str(out), "--quiet"])
    deadline = time.perf_counter() + 120
    while not list(out.glob(".tethercontrol-partial-*/.history.csv.tmp-*")):
        assert proc.poll() is None, proc.stderr.read()
        assert time.perf_counter() < deadline
        time.sleep(0.02)
    rc, _, err = _interrupt(proc)
    assert rc == 130, err
    assert "Traceback" not in err
    assert _snapshot(out) == before  # the old run, whole; no staging folder, no new file


@_PREVIOUS
def test_a_new_run_replaces_every_old_file(previous_run, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    for name, data in _snapshot(previous_run).items():
        (out / name).write_bytes(data)
    (out / "notes.txt").write_text("mine")  # not ours: kept
    subprocess.run(CLI + ["simulate", "paper-1km-two", "--orbits", "0.1", "--out", str(out),
                          "--quiet"], check=True)
    names = sorted(p.name for p in out.iterdir())
    # the open-loop run writes no actuators.png: the old one went with the rest
    assert names == ["history.csv", "notes.txt", "overview.png", "pitch.png", "summary.json",
                     "tension.png"]
    import json

    assert json.loads((out / "summary.json").read_text())["complete"] is True


def test_ctrl_c_in_a_monte_carlo_stops_the_workers(tmp_path):
    out = tmp_path / "mc"
    workers = str(min(2, os.cpu_count() or 1))
    proc = _start(["montecarlo", "paper-1km-two", "--controller", "lqr-reel-rate", "--runs", "8",
                   "--orbits", "2", "--workers", workers, "--out", str(out)])
    while "montecarlo: 1/8 runs done" not in (line := proc.stderr.readline()):
        assert line, "the Monte Carlo ended without reporting a run"
    rc, _, err = _interrupt(proc)
    assert rc == 130, err
    assert "interrupted after 1 of 8 runs" in err or "interrupted after 2 of 8 runs" in err
    assert "Traceback" not in err
    assert not out.exists()
    _assert_no_process_left(proc)


@pytest.fixture
def python_takes_ctrl_c():
    """Python's own SIGINT handler for the test: deferred() takes Ctrl-C over only from it, and
    leaves an ignored SIGINT ignored (pytest started in the background, or under nohup, inherits
    SIG_IGN)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("python_takes_ctrl_c")
def test_interrupted_is_a_keyboard_interrupt_raised_at_the_next_check():
    # in the API (a notebook's Ctrl-C), the same deferral: the run stops with Interrupted
    with pytest.raises(KeyboardInterrupt) as info, interrupts.deferred():
        os.kill(os.getpid(), signal.SIGINT)  # taken by the deferred handler: only a flag
        tc.simulate(tc.case("paper-1km-two"), orbits=50)
    assert isinstance(info.value, Interrupted)
    assert 0 < info.value.theta < 2 * np.pi * 50
    assert "interrupted at theta = " in str(info.value)
    # and outside it Python's own handler is back
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.usefixtures("python_takes_ctrl_c")
def test_an_interrupt_after_the_last_check_is_not_dropped():
    with pytest.raises(Interrupted), interrupts.deferred():
        os.kill(os.getpid(), signal.SIGINT)


def test_an_output_folder_that_fails_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError), OutputFolder(tmp_path / "o", ["a.txt"]) as folder:
        folder.file("a.txt").write_text("new")
        raise RuntimeError("a failure before the commit")
    assert list((tmp_path / "o").iterdir()) == []
    with pytest.raises(ValueError, match="not one of this folder's files"), \
            OutputFolder(tmp_path / "o", ["a.txt"]) as folder:
        folder.file("b.txt")


def test_interrupted_survives_pickling_from_a_worker():
    import pickle

    for exc in (Interrupted(12.5), Interrupted(detail="after 3 of 8 runs"), Interrupted()):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is Interrupted and str(back) == str(exc) and back.theta == exc.theta


@pytest.mark.usefixtures("python_takes_ctrl_c")
def test_a_run_in_another_thread_leaves_the_main_threads_ctrl_c_alone():
    # Python delivers SIGINT to the main thread: a run in a worker thread neither takes its
    # flag nor switches off the main thread's deferral
    import threading

    done = {}

    def work():
        done["r"] = tc.simulate(tc.case("paper-1km-two"), orbits=300, points_per_orbit=1)

    t = threading.Thread(target=work)
    t.start()
    try:
        time.sleep(0.3)
        with pytest.raises(Interrupted), interrupts.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            interrupts.check(1.0)
    finally:
        t.join()
    assert done["r"].success and done["r"].theta[-1] == pytest.approx(2 * np.pi * 300)


def test_ctrl_c_in_the_demo_ends_its_workers_and_writes_no_index(tmp_path):
    # make demo's runner: two long analyses, one per worker process; Ctrl-C (to the parent, as
    # _interrupt sends it) ends the workers at once and leaves no index of a partial demo
    out = tmp_path / "demo"
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.Popen([sys.executable, "-m", "analyses.run_all", "--out", str(out),
                             "--jobs", "2", "--only", "study_estimation",
                             "fig8_controlled_retrieval"], cwd=root, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stdout.readline() == "running 2 analyses on 2 processes, the longest first\n"
    time.sleep(1.0)  # (the workers start; the analyses themselves take a minute)
    rc, stdout, err = _interrupt(proc)
    assert rc == 130, err
    assert stdout == f"interrupted: 0 of 2 analyses written (each whole); {out / 'index.md'} " \
                     "not changed\n"
    assert "Traceback" not in err
    assert not (out / "index.md").exists()
    _assert_no_process_left(proc)


def test_ctrl_c_in_compile_ends_its_workers(tmp_path):
    # tethercontrol compile into an empty cache of its own (NUMBA_CACHE_DIR: the package's cache
    # is left alone), two processes on two cores: Ctrl-C, to the parent, ends the workers at
    # once, mid-compile, and exits 130 saying that what was compiled stays cached
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    proc = subprocess.Popen(CLI + ["compile", "--jobs", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stderr.readline().startswith(f"compile: {len(ahead.GROUPS)} groups of kernels in 2 ")
    assert proc.stderr.readline().startswith("compile: ")  # a worker has started compiling
    rc, _, err = _interrupt(proc)
    assert rc == 130, err
    assert "compile: interrupted; what was compiled stays cached" in err
    assert "Traceback" not in err
    _assert_no_process_left(proc)


def test_a_worker_that_dies_is_an_error_not_a_hang():
    # a worker ended by a crash or the out-of-memory killer: the wait ends with an error
    from concurrent.futures.process import BrokenProcessPool

    with pytest.raises(BrokenProcessPool):
        interrupts.in_workers(os._exit, [3, 3], 2, lambda result: None)
