import csv
import json
import shutil
import subprocess
import sys

import pytest

from tethercontrol.app.cli import main


def test_cases_lists_every_preset(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out.splitlines()
    # the paper's eight cases (docs, "Cases and file formats") and the multi-tether and deployment ones
    names = sorted(line.split()[0] for line in out)
    assert names == sorted(
        [f"paper-{r}{d}-{n}" for r in ("", "retrieval-") for d in ("1km", "100km")
         for n in ("single", "two")] + ["four-tether-1km", "four-tether-100km", "three-tether-1km",
                                         "deployment-300m-two", "deployment-1km-two",
                                         "winch-1km-two", "winch-100km-two"])


def test_simulate_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", "paper-1km-two", "--orbits", "0.2", "--out", str(out),
                 "--set", "subsatellite.mass_kg=300"])
    assert code == 0
    assert "mean tension" in capsys.readouterr().out
    with open(out / "history.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == [
        "theta_rad", "time_s", "true_anomaly_rad", "alpha_rad", "gamma_rad", "length_m",
        "alpha_dtheta",
        "gamma_dtheta", "length_rate_m_s", "tension_1_n", "tension_2_n", "strain_1", "strain_2",
        "unstretched_1_m", "unstretched_2_m",
    ]
    assert len(rows) == 1 + 401
    summary = json.loads((out / "summary.json").read_text())
    assert summary["case"] == "paper-1km-two"
    assert summary["parameters"]["subsatellite"]["mass_kg"] == 300.0
    for key in ("mean_tension_n", "max_tension_n", "max_abs_alpha_rad", "max_abs_gamma_rad",
                "event_counts", "nfev", "wall_s"):
        assert key in summary
    # the CLI's numbers are the library's
    import tethercontrol as tc

    api = tc.simulate(tc.load_case("paper-1km-two", ["subsatellite.mass_kg=300"]), orbits=0.2)
    assert summary["mean_tension_n"] == pytest.approx(api.tension_n.mean(axis=0).tolist(), rel=1e-12)
    for png in ("tension.png", "pitch.png", "overview.png"):
        assert (out / png).stat().st_size > 10_000


def test_quiet_prints_nothing(tmp_path, capsys):
    assert main(["simulate", "paper-100km-single", "--orbits", "0.05", "--quiet",
                 "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "paper-9km"], "unknown case 'paper-9km'"),
        (["simulate", "paper-1km-two", "--orbits", "-1"], "--orbits: must be a number > 0"),
        (["simulate", "paper-1km-two", "--orbits", "many"], "--orbits: expected a number"),
        (["simulate", "paper-1km-two", "--set", "tether.length_m=abc"], "must be a number"),
        (["simulate", "paper-1km-two", "--set", "subsatellite.mass=3"], "unknown key"),
        (["simulate", "paper-1km-two", "--set", "subsatellite.mass_kg=-3"],
         "subsatellite.mass_kg must be in [0.001, 1e+07] kg, got -3.0"),
        (["simulate", "missing.toml"], "does not exist"),
        (["simulate", "paper-1km-two", "--points-per-orbit", "0"], "points_per_orbit"),
        (["frobnicate"], "invalid choice"),
        (["simulate", "paper-1km-two", "--orbits", "nan"], "--orbits: must be a number > 0"),
        (["simulate", "paper-1km-two", "--orbits", "1e5"], "at most 1e+07 without force=True (--force)"),
        (["simulate", "paper-1km-two", "--orbits", "1e7"], "orbits must be in (0, 1e+06], got 10000000.0"),
        (["simulate", "paper-1km-two", "--set", "initial.length_m=1e9"],
         "initial.length_m must be in (0, 2e+07] m, got 1000000000.0"),
        (["simulate", "paper-1km-two", "--set", "initial.length_m=1500"], "stretches tether 1"),
        (["simulate", "paper-1km-two", "--set", "subsatellite.mass_kg=true"], "must be a number"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, fragment, capsys, tmp_path):
    try:
        code = main(argv + ["--out", str(tmp_path)] if argv[0] == "simulate" else argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert fragment in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_malformed_case_file_and_directory(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[orbit\nrate_rad_s = 1\n")
    assert main(["simulate", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "not valid TOML" in err and len(err.strip().splitlines()) == 1
    assert main(["simulate", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "unknown case" in capsys.readouterr().err


def test_console_script_is_installed(tmp_path):
    exe = shutil.which("tethercontrol") or str(
        __import__("pathlib").Path(sys.executable).with_name("tethercontrol"))
    proc = subprocess.run([exe, "simulate", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_the_monte_carlo_prints_shares_of_times_rounded_down():
    # seed 5 of a 50-run, 2-orbit Monte Carlo of an EKF with fading at 1 km was inside its NEES
    # bounds at 89.95 % of times; rounded to the nearest 0.1 that would print as the required
    # 90 % it misses, so shares are printed to 0.1, rounded down
    from tethercontrol.app.cli import _share

    assert _share(0.8995305164319248) == "89.9"
    assert _share(0.9) == "90.0" and _share(1.0) == "100.0" and _share(0.0) == "0.0"
    assert _share(0.9219718309859155) == "92.1"
