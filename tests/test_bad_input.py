"""A table of bad inputs across the CLI and the API, each refused cleanly.

CLI: exit status 2 (argparse's own errors included), one line on stderr that names what was
wrong, no traceback. API: a ConfigurationError (a ValueError) with a one-line message, never a
TypeError, AttributeError or OverflowError from inside the package.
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
    (S[:2] + ["--orbits", "1e400"], "--orbits"),
    (S[:2] + ["--orbits", "0"], "--orbits"),
    (S[:2] + ["--orbits", "inf"], "--orbits"),
    (S + ["--rtol", "1"], "rtol must be in"),
    (S + ["--rtol", "1e-20"], "rtol must be in"),
    (S + ["--atol", "1"], "atol must be in"),
    (S + ["--atol", "0"], "--atol"),
    (S + ["--points-per-orbit", "-5"], "points_per_orbit"),
    (S + ["--points-per-orbit", "1e3"], "--points-per-orbit"),
    (S + ["--seed", "-1"], "seed"),
    (S + ["--seed", "1e3"], "--seed"),
    (S + ["--controller", "nonexistent"], "unknown controller"),
    (S + ["--estimator", "nonexistent"], "unknown estimator"),
    (S[:2] + ["--orbits", "1e6", "--points-per-orbit", "100"], "--force"),
    # --set values: huge, tiny, non-finite, wrong type, out of range
    (S + ["--set", "orbit.altitude_m=1e400"], "orbit.altitude_m"),
    (S + ["--set", "orbit.altitude_m=-1"], "orbit.altitude_m"),
    (S + ["--set", "orbit.altitude_m=1e300"], "orbit.altitude_m"),
    (S + ["--set", "subsatellite.mass_kg=1e300"], "subsatellite.mass_kg"),
    (S + ["--set", "subsatellite.mass_kg=1e-300"], "subsatellite.mass_kg"),
    (S + ["--set", "subsatellite.mass_kg=nan"], "subsatellite.mass_kg"),
    (S + ["--set", "tether.length_m=1e300"], "length_m"),
    (S + ["--set", "tether.length_m=1e-300"], "tether.1"),
    (S + ["--set", "tether.youngs_modulus_pa=1e300"], "youngs_modulus_pa"),
    (S + ["--set", "tether.youngs_modulus_pa=1e-300"], "youngs_modulus_pa"),
    (S + ["--set", "tether.diameter_m=1e300"], "diameter_m"),
    (S + ["--set", "tether.damping_s=1e300"], "damping_s"),
    (S + ["--set", "tether.damping_s=-1"], "damping_s"),
    (S + ["--set", "tether.breaking_strain=2"], "breaking_strain"),
    (S + ["--set", "tether.breaking_strain=0"], "breaking_strain"),
    (S + ["--set", "tether.attachment_m=[1, 2]"], "attachment_m"),
    (S + ["--set", "tether.attachment_m=[1e300, 0, 0]"],
     "tether.1.attachment_m must be in [-10000, 10000] m, got 1e+300"),
    (S + ["--set", "tether.3.length_m=100"], "tether 3 does not exist"),
    (S + ["--set", "tether.0.length_m=100"], "tether 0 does not exist"),
    (S + ["--set", "reel.program=spiral"], "reel.program"),
    (S + ["--set", "initial.alpha_rad=1e300"], "initial.alpha_rad"),
    (S + ["--set", "initial.alpha_rad=nan"], "initial.alpha_rad"),
    (S + ["--set", "initial.alpha_dtheta=1e300"], "initial.alpha_dtheta"),
    (S + ["--set", "initial.length_m=-5"], "initial.length_m"),
    (S + ["--set", "orbit.rate_rad_s=1e300"], "orbit"),
    (S + ["--set", "nonsense"], "--set"),
    (S + ["--set", "=3"], "--set"),
    (S + ["--set", "orbit.altitude_m="], "orbit.altitude_m must be a number"),
    # modes, design, report
    (["modes", "paper-1km-two", "--equilibrium", "slack-9"], "--equilibrium"),
    (["modes", "paper-1km-two", "--inputs", "foo"], "--inputs"),
    (["modes", "nonexistent-case"], "unknown case"),
    (["design", "nonexistent", "--case", "paper-1km-two"], "unknown controller"),
    (["design", "lqr-tension"], "--case"),
    (["report", "paper-1km-two", "--orbits", "-1"], "--orbits"),
    (["report", "paper-1km-two", "--orbits", "1e308"], "orbits must be in (0, 1e+06]"),
    (["simulate", "paper-1km-two", "--orbits", "1e308"], "orbits must be in (0, 1e+06]"),
    # montecarlo
    (["montecarlo", "paper-1km-two", "--runs", "1"], "--runs"),
    (["montecarlo", "paper-1km-two", "--runs", "1e9"], "--runs"),
    (["montecarlo", "paper-1km-two", "--runs", "1000000000"], "more than half this machine's"),
    (["montecarlo", "paper-1km-two", "--workers", "0"], "--workers"),
    (["montecarlo", "paper-1km-two", "--workers", "1000000"], "workers must be at most"),
    (["montecarlo", "paper-1km-two", "--orbits", "inf"], "--orbits"),
    (["montecarlo", "paper-1km-two", "--seed", "-3"], "--seed"),
    (["montecarlo", "paper-1km-two", "--estimator", "lqr-tension"], "unknown estimator"),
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
    (lambda: tc.simulate("paper-1km-two"), "system must be a tethercontrol.System"),
    (lambda: tc.simulate(_system(), orbits="2"), "orbits must be a number"),
    (lambda: tc.simulate(_system(), orbits=[1]), "orbits must be a number"),
    (lambda: tc.simulate(_system(), orbits=math.inf), "orbits must be"),
    (lambda: tc.simulate(_system(), rtol=None), "rtol must be a number"),
    (lambda: tc.simulate(_system(), points_per_orbit=2.5), "points_per_orbit"),
    (lambda: tc.simulate(_system(), method=3), "method must be"),
    (lambda: tc.simulate(_system(), controller=3.14), "controller"),
    (lambda: tc.simulate(_system(), controller="nonexistent"), "unknown controller"),
    (lambda: tc.simulate(_system(), estimator=5), "estimator"),
    (lambda: tc.simulate(_system(), seed=-1), "seed"),
    (lambda: tc.simulate(_system(), seed=1.5), "seed"),
    (lambda: tc.simulate(_system(), progress="yes"), "progress"),
    (lambda: tc.simulate(_system(), estimator="ekf", estimate0=[1, 2]), "estimate0"),
    (lambda: tc.simulate(_system(), controller="lqr-tension", actuator="x"), "actuator"),
    (lambda: tc.simulate(_system(), controller=np.zeros((2, 3)), inputs="tension"), "gain"),
    (lambda: tc.simulate(_system(), controller=np.zeros((2, 8)), inputs="foo"), "inputs"),
    (lambda: tc.simulate(_system(), loop=1), "loop must be"),
    (lambda: tc.simulate(_system(), max_steps=-1), "max_steps"),
    (lambda: tc.simulate(_system(), max_steps="many"), "max_steps"),
    (lambda: tc.simulate(_system(), check_strain="no"), "check_strain"),
    (lambda: tc.case(3), "case"),
    (lambda: tc.case("nope"), "unknown case"),
    (lambda: tc.load_case("paper-1km-two", "orbit.altitude_m=3"), "overrides"),
    (lambda: tc.load_case("paper-1km-two", [3]), "--set"),
    (lambda: tc.load_case(None), "case"),
    (lambda: tc.Tether(attachment_m=None, length_m=1, ea_n=1), "attachment_m"),
    (lambda: tc.Tether(attachment_m=(0, 0, 0), length_m="1", ea_n=1), "length_m"),
    (lambda: tc.Tether(attachment_m=(0, 0, 0), length_m=1.0, ea_n=1.0, breaking_strain=5),
     "breaking_strain"),
    (lambda: tc.InitialState(alpha_rad="x"), "alpha_rad"),
    (lambda: tc.Orbit(rate_rad_s=-1), "rate_rad_s"),
    (lambda: tc.Subsatellite(mass_kg=None), "mass_kg"),
    (lambda: tc.System(orbit=_system().orbit, subsatellite=_system().subsatellite, tethers=[]),
     "tether"),
    (lambda: _system().replace(nonsense=3), "nonsense"),
    (lambda: tc.linearize(_system(), "nonexistent-eq"), "equilibrium"),
    (lambda: tc.linearize(3, "taut"), "system"),
    (lambda: tc.linearize(_system(), tc.equilibrium(_system()), inputs="foo"), "inputs"),
    (lambda: tc.modes(_system(), "x"), "equilibrium"),
    (lambda: tc.modes(_system(), inputs=3), "inputs"),
    (lambda: tc.equilibrium(_system(), "x"), "taut"),
    (lambda: tc.equilibrium("paper-1km-two"), "system"),
    (lambda: tc.equilibria(_system(), 3), "taut"),
    (lambda: tc.load_design(3), "controller"),
    (lambda: tc.load_design(None), "controller"),
    (lambda: tc.load_estimator(3.5), "estimator"),
    (lambda: tc.bind_design(tc.load_design("lqr-tension"), 3), "system"),
    (lambda: tc.bind_design("lqr-tension", _system()), "design"),
    (lambda: tc.design_lqr(_system(), Q=np.eye(3), R=np.eye(2)), "Q"),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=-np.eye(2)), "R"),
    (lambda: tc.design_lqr(_system(), Q=np.full((8, 8), np.nan), R=np.eye(2)), "Q"),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8) * 1e300, R=np.eye(2) * 1e-300), "R"),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=np.eye(2), sample_period_s=1e9),
     "sample_period_s"),
    (lambda: tc.design_lqr(_system(), Q=np.eye(8), R=np.eye(2), inputs="foo"), "inputs"),
    (lambda: tc.design_lqr(_system(), Q="eye", R=np.eye(2)), "Q"),
    (lambda: run_montecarlo("paper-1km-two", runs="5"), "runs must be an integer"),
    (lambda: run_montecarlo("paper-1km-two", runs=4, orbits=-1.0), "orbits"),
    (lambda: run_montecarlo("paper-1km-two", runs=4, workers=0), "workers"),
    (lambda: run_montecarlo("paper-1km-two", runs=4, orbits=0.01, scheduler=5), "scheduler"),
    (lambda: run_montecarlo("paper-1km-two", runs=4, estimator=None), "needs an estimator"),
]


@pytest.mark.parametrize("call, fragment", API_CASES, ids=[str(i) for i in range(len(API_CASES))])
def test_api_refuses_with_a_configuration_error(call, fragment):
    with pytest.raises(ConfigurationError) as info:
        call()
    message = str(info.value)
    assert fragment in message, message
    assert len(message.splitlines()) == 1, message


def test_the_table_is_large():
    # the table covers at least 60 bad inputs across the CLI and the API
    assert len(CLI_CASES) + len(FILE_CASES) + len(API_CASES) >= 60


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
            assert time.perf_counter() - t0 < 30  # the required bound: one line within 30 s
    finally:
        srv.close()
        closed.close()
