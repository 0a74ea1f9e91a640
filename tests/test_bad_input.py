"""A table of bad inputs across the CLI and the API, each refused cleanly.

CLI: exit status 2 (argparse's own errors included), one line on stderr, no traceback, nothing
written. API: a ConfigurationError (a ValueError) with a one-line message, never a TypeError,
AttributeError or OverflowError from inside the package. Each case checks the message itself:
what was wrong, the value given and what is allowed (cut before the parts that depend on the
machine: its memory and cores).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.errors import ConfigurationError
from tethercontrol.runs.montecarlo import run_montecarlo

S = ["simulate", "paper-1km-two", "--orbits", "0.01"]
SHIPPED = Path(__file__).resolve().parents[1] / "controllers"


def _edited(tmp_path, shipped, edits):
    """A copy of a shipped design file with ``key = value`` lines replaced."""
    text = (SHIPPED / shipped).read_text(encoding="utf-8")
    for key, value in edits.items():
        text, n = re.subn(rf"^{key} = [^#\n]*", f"{key} = {value!r}", text, flags=re.M)
        assert n == 1, key
    path = tmp_path / f"edited-{shipped}"
    path.write_text(text, encoding="utf-8")
    return str(path)


def _design(tmp_path, **edits):
    return _edited(tmp_path, "lqr-reel-rate.toml", edits)


def _estimator(tmp_path, **edits):
    return _edited(tmp_path, "ekf.toml", edits)


CLI_CASES = [
    # simulate's options
    (S[:2] + ["--orbits", "1e400"], "argument --orbits: must be a number > 0, got '1e400'"),
    (S[:2] + ["--orbits", "0"], "argument --orbits: must be a number > 0, got '0'"),
    (S[:2] + ["--orbits", "inf"], "argument --orbits: must be a number > 0, got 'inf'"),
    (S + ["--rtol", "1"],
     'rtol must be in [2.22e-14, 0.001] (the range in which the results keep their accuracy), '
     'got 1.0'),
    (S + ["--rtol", "1e-20"],
     'rtol must be in [2.22e-14, 0.001] (the range in which the results keep their accuracy), '
     'got 1e-20'),
    (S + ["--atol", "1"],
     'atol must be in [1e-20, 1e-06] (nondimensional states, lengths in L_ref), got 1.0'),
    (S + ["--atol", "0"], "argument --atol: must be a number > 0, got '0'"),
    (S + ["--points-per-orbit", "-5"], 'points_per_orbit must be an integer >= 1, got -5'),
    (S + ["--points-per-orbit", "1e3"], "argument --points-per-orbit: invalid int value: '1e3'"),
    (S + ["--seed", "-1"], 'seed must be an integer >= 0, got -1'),
    (S + ["--seed", "1e3"], "argument --seed: invalid int value: '1e3'"),
    (S + ["--controller", "nonexistent"], "unknown controller 'nonexistent'"),
    (S + ["--estimator", "nonexistent"], "unknown estimator 'nonexistent'"),
    (S[:2] + ["--orbits", "1e6", "--points-per-orbit", "100"],
     'orbits * points_per_orbit = 1e+06 * 100 asks for 1e+08 output samples (about 28.8 GB in '
     'memory, 48.4 GB of CSV); at most 1e+07 without force=True (--force): lower '
     'points_per_orbit'),
    # --set values: huge, tiny, non-finite, wrong type, out of range
    (S + ["--set", "orbit.altitude_m=1e400"], 'orbit.altitude_m must be finite, got inf'),
    (S + ["--set", "orbit.altitude_m=-1"], 'orbit.altitude_m must be in (0, 1.49362e+09) m, got -1.0'),
    (S + ["--set", "orbit.altitude_m=1e300"], 'orbit.altitude_m must be in (0, 1.49362e+09) m, got 1e+300'),
    (S + ["--set", "subsatellite.mass_kg=1e300"],
     'subsatellite.mass_kg must be in [0.001, 1e+07] kg, got 1e+300'),
    (S + ["--set", "subsatellite.mass_kg=1e-300"],
     'subsatellite.mass_kg must be in [0.001, 1e+07] kg, got 1e-300'),
    (S + ["--set", "subsatellite.mass_kg=nan"], 'subsatellite.mass_kg must be finite, got nan'),
    (S + ["--set", "tether.length_m=1e300"], 'tether.1.length_m must be in (0, 1e+07] m, got 1e+300'),
    (S + ["--set", "tether.length_m=1e-300"],
     "tether.1: attachment point [0.0, 0.0, 5.0] is 5 m from the orbiter's centre of mass, not "
     'less than the tether length_m=1e-300; the tether must be longer'),
    (S + ["--set", "tether.youngs_modulus_pa=1e300"],
     'tether.1.youngs_modulus_pa must be in [1e+06, 1e+13] Pa, got 1e+300'),
    (S + ["--set", "tether.youngs_modulus_pa=1e-300"],
     'tether.1.youngs_modulus_pa must be in [1e+06, 1e+13] Pa, got 1e-300'),
    (S + ["--set", "tether.diameter_m=1e300"], 'tether.1.diameter_m must be in (0, 1] m, got 1e+300'),
    (S + ["--set", "tether.damping_s=1e300"],
     'tether 1: damping_s = 1e+300 s is longer than 1/Omega = 847.5 s; a retardation time beyond'
     " the orbit's is not a material's (and makes the equations stiff)"),
    (S + ["--set", "tether.damping_s=-1"], 'tether.1.damping_s must be in [0, inf) s, got -1.0'),
    (S + ["--set", "tether.breaking_strain=2"], 'tether.1.breaking_strain must be in (0, 1), got 2.0'),
    (S + ["--set", "tether.breaking_strain=0"], 'tether.1.breaking_strain must be in (0, 1), got 0.0'),
    (S + ["--set", "tether.attachment_m=[1, 2]"],
     'tether.1.attachment_m must be three numbers [a, b, c] in m, got [1, 2]'),
    (S + ["--set", "tether.attachment_m=[1e300, 0, 0]"],
     'tether.1.attachment_m must be in [-10000, 10000] m, got 1e+300'),
    (S + ["--set", "tether.3.length_m=100"],
     "--set 'tether.3.length_m=100': tether 3 does not exist; this case has tethers 1..2"),
    (S + ["--set", "tether.0.length_m=100"],
     "--set 'tether.0.length_m=100': tether 0 does not exist; this case has tethers 1..2"),
    (S + ["--set", "reel.program=spiral"],
     "reel.program must be one of constant, exponential, function, got 'spiral'"),
    (S + ["--set", "initial.alpha_rad=1e300"], 'initial.alpha_rad must be in [-pi, pi] rad, got 1e+300'),
    (S + ["--set", "initial.alpha_rad=nan"], 'initial.alpha_rad must be finite, got nan'),
    (S + ["--set", "initial.alpha_dtheta=1e300"],
     'initial.alpha_dtheta must be in [-100, 100] orbital rates, got 1e+300'),
    (S + ["--set", "initial.length_m=-5"], 'initial.length_m must be in (0, 2e+07] m, got -5.0'),
    (S + ["--set", "orbit.rate_rad_s=1e300"],
     'orbit.rate_rad_s must be in [3.43662e-07, 0.01) rad/s, got 1e+300'),
    (S + ["--set", "nonsense"], "--set expects section.key=value, got 'nonsense'"),
    (S + ["--set", "=3"],
     "--set '=3': unknown section ''; allowed: orbit, subsatellite, tether, reel, initial"),
    (S + ["--set", "orbit.altitude_m="], "orbit.altitude_m must be a number, got ''"),
    # modes, design, report
    (["modes", "paper-1km-two", "--equilibrium", "slack-9"],
     "--equilibrium must be one of taut, slack-1, slack-2, all for this case, got 'slack-9'"),
    (["modes", "paper-1km-two", "--inputs", "foo"],
     "argument --inputs: invalid choice: 'foo' (choose from 'none', 'tension', 'reel-rate')"),
    (["modes", "nonexistent-case"], "unknown case 'nonexistent-case'"),
    (["design", "nonexistent", "--case", "paper-1km-two"], "unknown controller 'nonexistent'"),
    (["design", "lqr-tension"], 'the following arguments are required: --case'),
    (["report", "paper-1km-two", "--orbits", "-1"], "argument --orbits: must be a number > 0, got '-1'"),
    (["report", "paper-1km-two", "--orbits", "1e308"], 'orbits must be in (0, 1e+06], got 1e+308'),
    (["simulate", "paper-1km-two", "--orbits", "1e308"], 'orbits must be in (0, 1e+06], got 1e+308'),
    # montecarlo
    (["montecarlo", "paper-1km-two", "--runs", "1"], '--runs must be >= 2, got 1'),
    (["montecarlo", "paper-1km-two", "--runs", "1e9"], "argument --runs: invalid int value: '1e9'"),
    (["montecarlo", "paper-1km-two", "--runs", "1000000000"],
     '1000000000 runs of 1 orbits would keep about 3.83e+05 GB of traces (5.32e+03 samples a '
     "run), more than half this machine's"),
    (["montecarlo", "paper-1km-two", "--workers", "0"], '--workers must be >= 1, got 0'),
    (["montecarlo", "paper-1km-two", "--workers", "1000000"],
     "workers must be at most 2 (this machine's cores)"),
    (["montecarlo", "paper-1km-two", "--orbits", "inf"],
     "argument --orbits: must be a number > 0, got 'inf'"),
    (["montecarlo", "paper-1km-two", "--seed", "-3"], '--seed must be >= 0, got -3'),
    (["montecarlo", "paper-1km-two", "--estimator", "lqr-tension"], "unknown estimator 'lqr-tension'"),
]

#: design and estimator files with absurd values: (kind, file maker's keywords, fragment)
FILE_CASES = [
    ("design", dict(max_alpha_rad=1e300), "max_alpha_rad"),
    ("design", dict(max_alpha_rad=1e-300), "max_alpha_rad"),
    ("design", dict(max_alpha_rad=-1.0), "max_alpha_rad"),
    ("design", dict(max_tension_fraction=1e300), "max_tension_fraction"),
    ("design", dict(sample_period_s=1e9), "sample_period_s"),
    ("design", dict(sample_period_s=-1.0), "sample_period_s"),
    ("design", dict(sample_period_s=1e-300), "sample_period_s"),
    ("design", dict(reel_rate_max_m_s=-1.0), "reel_rate_max_m_s"),
    ("design", dict(reel_rate_max_m_s=0.0), "reel_rate_max_m_s"),
    ("estimator", dict(rate_hz=1e9), "rate_hz"),
    ("estimator", dict(rate_hz=1e-300), "rate_hz"),
    ("estimator", dict(tension_sigma_n=1e300), "tension_sigma_n"),
    ("estimator", dict(measurement_sigma_n=0.0), "measurement_sigma_n"),
    ("estimator", dict(process_accel_psd=-1.0), "process_accel_psd"),
    ("estimator", dict(process_accel_psd=1e300), "process_accel_psd"),
    ("estimator", dict(gate_probability=2.0), "gate_probability"),
    ("estimator", dict(alpha_sigma_rad=1e300), "alpha_sigma_rad"),
]


def _run_cli(argv, capsys, tmp_path):
    if argv[0] in ("simulate", "design", "montecarlo", "report"):
        argv = argv + ["--out", str(tmp_path / "out")]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    return code, capsys.readouterr().err


def _refused_cleanly(code, err, fragment):
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert fragment in err, err


@pytest.mark.parametrize("argv, fragment", CLI_CASES, ids=[" ".join(a[2:] or a) for a, _ in CLI_CASES])
def test_cli_refuses_cleanly(argv, fragment, capsys, tmp_path):
    _refused_cleanly(*_run_cli(argv, capsys, tmp_path), fragment)
    assert not (tmp_path / "out").exists(), "a refused command made its output folder"


@pytest.mark.parametrize("kind, values, fragment", FILE_CASES,
                         ids=[f"{k}-{v}" for k, v, _ in FILE_CASES])
def test_design_files_with_absurd_values_are_refused(kind, values, fragment, capsys, tmp_path):
    if kind == "design":
        argv = S + ["--controller", _design(tmp_path, **values)]
    else:
        argv = S + ["--estimator", _estimator(tmp_path, **values)]
    _refused_cleanly(*_run_cli(argv, capsys, tmp_path), fragment)
    assert not (tmp_path / "out").exists(), "a refused command made its output folder"


def _system():
    return tc.case("paper-1km-two")


API_CASES = [
    (lambda: tc.simulate("paper-1km-two"), 'system must be a tethercontrol.System, got str'),
    (lambda: tc.simulate(_system(), orbits="2"), "orbits must be a number, got '2'"),
    (lambda: tc.simulate(_system(), orbits=[1]), 'orbits must be a number, got [1]'),
    (lambda: tc.simulate(_system(), orbits=math.inf), 'orbits must be > 0, got inf'),
    (lambda: tc.simulate(_system(), rtol=None), 'rtol must be a number, got None'),
    (lambda: tc.simulate(_system(), points_per_orbit=2.5),
     'points_per_orbit must be an integer >= 1, got 2.5'),
    (lambda: tc.simulate(_system(), method=3), "method must be 'auto', 'compiled' or 'scipy', got 3"),
    (lambda: tc.simulate(_system(), controller=3.14),
     'controller must be a design name or file, a Design, a python-control LTI system, a numpy '
     'gain, a design_lqr result, or an object with inputs, outputs, sample_period_s and '
     '__call__(time_s, values); got float'),
    (lambda: tc.simulate(_system(), controller="nonexistent"), "unknown controller 'nonexistent'"),
    (lambda: tc.simulate(_system(), estimator=5), 'unknown estimator 5'),
    (lambda: tc.simulate(_system(), seed=-1), 'seed must be an integer >= 0, got -1'),
    (lambda: tc.simulate(_system(), seed=1.5), 'seed must be an integer >= 0, got 1.5'),
    (lambda: tc.simulate(_system(), progress="yes"),
     'progress must be a callable taking the completed fraction, or None, got str'),
    (lambda: tc.simulate(_system(), estimator="ekf", estimate0=[1, 2]),
     'estimate0 must hold 6 values, got shape (2,)'),
    (lambda: tc.simulate(_system(), controller="lqr-tension", actuator="x"),
     'a design file brings its own actuator and sample period; actuator=, inputs=, units= and '
     'sample_period_s= are for user controllers'),
    (lambda: tc.simulate(_system(), controller=np.zeros((2, 3)), inputs="tension"),
     'a numpy gain needs sample_period_s (> 0)'),
    (lambda: tc.simulate(_system(), controller=np.zeros((2, 8)), inputs="foo"),
     "a numpy gain needs inputs='tension' or 'reel-rate', got 'foo'"),
    (lambda: tc.simulate(_system(), loop=1), 'loop must be one of auto, compiled, python, got 1'),
    (lambda: tc.simulate(_system(), max_steps=-1), 'max_steps must be an integer >= 1, got -1'),
    (lambda: tc.simulate(_system(), max_steps="many"), "max_steps must be an integer >= 1, got 'many'"),
    (lambda: tc.simulate(_system(), check_strain="no"),
     "check_strain and force must be True or False, got 'no' and False"),
    (lambda: tc.case(3), 'unknown case 3'),
    (lambda: tc.case("nope"), "unknown case 'nope'"),
    (lambda: tc.load_case("paper-1km-two", "orbit.altitude_m=3"),
     "overrides must be a list of 'section.key=value' strings, got str 'orbit.altitude_m=3'"),
    (lambda: tc.load_case("paper-1km-two", [3]), '--set expects section.key=value, got 3'),
    (lambda: tc.load_case(None), 'unknown case None'),
    (lambda: tc.Tether(attachment_m=None, length_m=1, ea_n=1),
     'tether.attachment_m must be three numbers [a, b, c] in m, got None'),
    (lambda: tc.Tether(attachment_m=(0, 0, 0), length_m="1", ea_n=1),
     "tether.length_m must be a number, got '1'"),
    (lambda: tc.Tether(attachment_m=(0, 0, 0), length_m=1.0, ea_n=1.0, breaking_strain=5),
     'tether.breaking_strain must be in (0, 1), got 5.0'),
    (lambda: tc.InitialState(alpha_rad="x"), "initial.alpha_rad must be a number, got 'x'"),
    (lambda: tc.Orbit(rate_rad_s=-1), 'orbit.rate_rad_s must be in [3.43662e-07, 0.01) rad/s, got -1.0'),
    (lambda: tc.Subsatellite(mass_kg=None), 'subsatellite.mass_kg must be a number, got None'),
    (lambda: tc.System(orbit=_system().orbit, subsatellite=_system().subsatellite, tethers=[]),
     'a system needs at least one [[tether]], got 0'),
    (lambda: _system().replace(nonsense=3),
     'System has no field nonsense; its fields: orbit, subsatellite, tethers, reel, initial, '
     'name'),
    (lambda: tc.linearize(_system(), "nonexistent-eq"),
     'equilibrium must come from tethercontrol.equilibrium(system, mode)'),
    (lambda: tc.linearize(3, "taut"), 'equilibrium must come from tethercontrol.equilibrium(system, mode)'),
    (lambda: tc.linearize(_system(), tc.equilibrium(_system()), inputs="foo"),
     "inputs must be None, 'tension', 'reel-rate', 'reel-speed', 'winch-torque' or "
     "'winch-tension', got 'foo'"),
    (lambda: tc.modes(_system(), "x"), "equilibrium mode must be one of taut, slack-1, slack-2, got 'x'"),
    (lambda: tc.modes(_system(), inputs=3),
     "inputs must be None, 'tension', 'reel-rate', 'reel-speed', 'winch-torque' or "
     "'winch-tension', got 3"),
    (lambda: tc.equilibrium(_system(), "x"),
     "equilibrium mode must be one of taut, slack-1, slack-2, got 'x'"),
    (lambda: tc.equilibrium("paper-1km-two"), 'system must be a tethercontrol.System, got str'),
    (lambda: tc.equilibria(_system(), 3), 'equilibrium mode must be one of taut, slack-1, slack-2, got 3'),
    (lambda: tc.load_design(3), 'unknown controller 3'),
    (lambda: tc.load_design(None), 'unknown controller None'),
    (lambda: tc.load_estimator(3.5), 'unknown estimator 3.5'),
    (lambda: tc.bind_design(tc.load_design("lqr-tension"), 3),
     'system must be a tethercontrol.System, got int'),
    (lambda: tc.bind_design("lqr-tension", _system()),
     'design must be a Design (tethercontrol.load_design(name)), got str'),
    (lambda: tc.design_lqr(_system(), Q=np.eye(3), R=np.eye(2)),
     'Q must be 8 x 8 (or 8 diagonal entries), got shape (3, 3)'),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=-np.eye(2)),
     'R must be positive definite; its smallest eigenvalue is -1'),
    (lambda: tc.design_lqr(_system(), Q=np.full((8, 8), np.nan), R=np.eye(2)), 'Q has non-finite entries'),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8) * 1e300, R=np.eye(2) * 1e-300),
     'the Riccati equation has no finite solution for these Q and R'),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=np.eye(2), sample_period_s=1e9),
     "sample_period_s = 1e+09 s is longer than a tenth of 'paper-1km-two''s orbital period "
     '(532.5 s): a hold that slow cannot follow pitch'),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=np.eye(2), inputs="foo"),
     "inputs must be 'reel-rate' or 'tension', got 'foo'"),
    (lambda: tc.design_lqr(_system(), Q="eye", R=np.eye(2)),
     'Q must be a matrix of numbers (8 x 8, or 8 diagonal entries), got str'),
    (lambda: run_montecarlo("paper-1km-two", runs="5"), "runs must be an integer >= 2, got '5'"),
    (lambda: run_montecarlo("paper-1km-two", runs=4, orbits=-1.0),
     'orbits must be a number in (0, 1e+06], got -1.0'),
    (lambda: run_montecarlo("paper-1km-two", runs=4, workers=0), 'workers must be an integer >= 1, got 0'),
    (lambda: run_montecarlo("paper-1km-two", runs=4, orbits=0.01, scheduler=5),
     "scheduler must be an address such as 'tcp://SCHEDULER-HOST:8786' or a distributed.Client, "
     'got int'),
    (lambda: run_montecarlo("paper-1km-two", runs=4, estimator=None),
     'a Monte Carlo needs an estimator (--estimator ekf)'),
]


@pytest.mark.parametrize("call, fragment", API_CASES, ids=[str(i) for i in range(len(API_CASES))])
def test_api_refuses_with_a_configuration_error(call, fragment):
    with pytest.raises(ConfigurationError) as info:
        call()
    message = str(info.value)
    assert fragment in message, message
    assert len(message.splitlines()) == 1, message


def _garbage_server():
    """A loopback server that answers every connection with bytes that are not Dask's."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            conn.sendall(b"HTTP/1.0 200 OK\r\n\r\nnot a scheduler\n" * 64)
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    return srv


def test_a_dask_scheduler_that_is_wrong_or_silent_gives_one_line(monkeypatch):
    import socket
    import time

    pytest.importorskip("distributed")  # the dask extra; without it a scheduler is refused as such

    from tethercontrol.runs import montecarlo

    monkeypatch.setattr(montecarlo, "DASK_TIMEOUT_S", 2)
    srv = _garbage_server()
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))  # bound, never listening: connections are refused
    try:
        for address, fragment in [(f"tcp://127.0.0.1:{srv.getsockname()[1]}", "does not speak Dask"),
                                  (f"tcp://127.0.0.1:{closed.getsockname()[1]}", "no Dask scheduler "
                                                                                   "answered"),
                                  ("nonsense://x", "does not speak Dask")]:
            t0 = time.perf_counter()
            with pytest.raises(ConfigurationError, match=fragment) as info:
                run_montecarlo("paper-1km-two", runs=2, orbits=0.01, scheduler=address)
            assert len(str(info.value).splitlines()) == 1
            # a hang guard, not a measure: the probe's own timeout is set to 2 s above
            assert time.perf_counter() - t0 < 60
    finally:
        srv.close()
        closed.close()
