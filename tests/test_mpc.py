"""The model-predictive laws: the program against python-control's optimal control, its
unconstrained equivalent against the LQR, the soft constraints, bad input, and the loop."""

from __future__ import annotations

import dataclasses
import json
import math

import control
import control.optimal as opt
import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.app.cli import main
from tethercontrol.design.files import design_from_dict, load_design
from tethercontrol.design.laws import bind_design
from tethercontrol.loop.mpc import ConstrainedQP

KM1 = tc.case("paper-1km-two")


def _design(name, actuator=None, **params):
    d = load_design(name)
    if actuator:
        d = dataclasses.replace(d, actuator=dataclasses.replace(d.actuator, **actuator))
    return dataclasses.replace(d, params={**d.params, **params})


@pytest.mark.parametrize("name, case", [("mpc-tension", "paper-1km-two"),
                                        ("mpc-reel-rate", "paper-100km-two")])
def test_unconstrained_the_program_is_the_lqr(name, case):
    # with the LQR's Riccati solution as terminal cost, the first move of the unconstrained
    # program is -K z for any horizon (dynamic programming: the cost-to-go from step 1 on is
    # z' S z exactly); read from the program's own solutions, not from the LQR
    law = bind_design(load_design(name), tc.case(case))
    lqr = bind_design(load_design(name.replace("mpc", "lqr")), tc.case(case))
    K = law.controller.equivalent_gain()
    assert np.max(np.abs(K - lqr.gain)) <= 1e-6 * np.max(np.abs(lqr.gain))
    short = bind_design(_design(name, horizon_samples=2), tc.case(case))
    assert np.max(np.abs(short.controller.equivalent_gain() - lqr.gain)) <= 1e-6 * np.max(
        np.abs(lqr.gain))
    # without a terminal cost a short horizon is not the LQR (the check above can fail): its
    # gain, read from the program, does not even stabilize the model, and the design says so
    with pytest.raises(ConfigurationError, match="gives an unstable closed loop"):
        bind_design(_design(name, horizon_samples=2, terminal_cost="none"), tc.case(case))
    longer = bind_design(_design(name, horizon_samples=200, terminal_cost="none"), tc.case(case))
    assert np.max(np.abs(longer.gain - lqr.gain)) > 1e-4 * np.max(np.abs(lqr.gain))


def test_the_program_is_python_controls_optimal_control():
    # a reference: control.optimal.solve_ocp (scipy's SLSQP on the same discrete problem) on the
    # 1 km model's controllable part, with input bounds that bind
    law = bind_design(load_design("mpc-tension"), KM1)
    N = 8
    Ad, Bd = _model(law)
    nz, nu = Bd.shape
    Q, R, S = _weights(law)
    lo, hi = np.full(nu, -0.02), np.full(nu, 0.02)
    mine = ConstrainedQP(Ad, Bd, Q, R, S, N, lo, hi, np.full(nu, np.inf), np.zeros((0, nz)), [],
                         [], [], 1.0)
    z0 = np.array([0.05, -0.02, 0.03, 0.01])[:nz]
    u0, status, _, _ = mine.solve(z0, np.zeros(nu))
    assert status == "solved"
    sys = control.ss(Ad, Bd, np.eye(nz), 0, law.period)
    # solve_ocp sums the integral cost over all N + 1 points (u_N free, so zero) and adds the
    # terminal cost: S - Q at the last point gives z_N' S z_N
    res = opt.solve_ocp(sys, np.arange(N + 1) * law.period, z0,
                        opt.quadratic_cost(sys, Q, R), [opt.input_range_constraint(sys, lo, hi)],
                        terminal_cost=opt.quadratic_cost(sys, S - Q, None), print_summary=False,
                        minimize_options={"ftol": 1e-14, "maxiter": 2000})
    assert res.success
    ref = np.asarray(res.inputs)[:, 0]
    assert np.max(np.abs(ref)) == pytest.approx(0.02, abs=1e-9)  # (a bound binds)
    np.testing.assert_allclose(u0, ref, rtol=0, atol=1e-5 * 0.02)


def _model(law):
    from tethercontrol.design.lqr import zoh
    from tethercontrol.linear.controllability import controllable_part

    Ac, Bc, _, _, _, _ = controllable_part(np.asarray(law.plant.A), np.asarray(law.plant.B))
    return zoh(Ac, Bc, law.period)


def _weights(law):
    from tethercontrol.design.laws import _lqr_weights
    from tethercontrol.linear.controllability import controllable_part

    Q, R = _lqr_weights(law, "tension")
    _, _, Tc, _, _, _ = controllable_part(np.asarray(law.plant.A), np.asarray(law.plant.B))
    Qc = Tc.T @ Q @ Tc
    Qc = 0.5 * (Qc + Qc.T)
    Ad, Bd = _model(law)
    _, S, _ = control.dlqr(Ad, Bd, Qc, R)
    return Qc, R, np.asarray(S)


def test_a_bound_no_command_can_hold_is_softened_not_an_error():
    # one state, one input, an output that the input reaches only after a sample: from z0 the
    # first predicted output is above its bound whatever the command
    Ad, Bd = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.0], [1.0]])
    qp = ConstrainedQP(Ad, Bd, np.eye(2), np.eye(1), np.eye(2), 5, [-1.0], [1.0], [np.inf],
                       np.array([[1.0, 0.0]]), [-1.0], [1.0], [1.0], 1e4)
    u, status, slack, _ = qp.solve(np.array([2.0, 0.5]), np.zeros(1))
    assert status == "solved" and u[0] == pytest.approx(-1.0, abs=1e-6)
    assert slack == pytest.approx(1.5, rel=1e-3)  # z_1 = 2.5 > 1: the least violation
    u, _, slack, _ = qp.solve(np.array([0.1, 0.0]), np.zeros(1))
    assert slack < 1e-9


@pytest.mark.parametrize("params, fragment", [
    (dict(horizon_samples=0), r"parameters.horizon_samples must be a whole number in \[1, 10000\]"),
    (dict(horizon_samples=10001), r"in \[1, 10000\] samples, got 10001"),
    (dict(soft_weight=-1.0), r"parameters.soft_weight must be in \(0, 1e\+12\]"),
    (dict(max_alpha_rad=-0.02), r"parameters.max_alpha_rad must be in \[1e-08, pi\] rad, got -0.02"),
    (dict(terminal_cost="riccati"), "parameters.terminal_cost must be one of lqr, none, got 'riccati'"),
])
def test_bad_mpc_parameters_are_refused_naming_the_key(params, fragment):
    import tomllib
    from importlib import resources

    data = tomllib.loads((resources.files("tethercontrol.controllers")
                          / "mpc-tension.toml").read_text())
    data["parameters"].update(params)
    with pytest.raises(ConfigurationError, match=fragment):
        design_from_dict(data)


@pytest.mark.parametrize("design, fragment", [
    (_design("mpc-tension", actuator=dict(tension_max_n=0.2)),
     r"actuator.tension_max_n = 0.2 N is at or below the 0.31\d* N"),
    (_design("mpc-reel-rate", tension_max_n=0.1), r"parameters.tension_max_n = 0.1 N is at or below"),
    (_design("mpc-reel-rate", max_strain_fraction=1e-5),
     r"parameters.max_strain_fraction = 1e-05 allows .* N, at or below"),
])
def test_a_limit_below_the_rest_tension_is_refused(design, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        bind_design(design, KM1)


def test_the_step_limit_binds_from_the_last_command():
    # one integrator, one input: the unconstrained program wants a command far below the last
    # one; with a step of 0.1 from u_prev = 0.5 the first command is 0.4 exactly
    Ad, Bd = np.array([[1.0]]), np.array([[1.0]])
    qp = ConstrainedQP(Ad, Bd, np.eye(1), 1e-3 * np.eye(1), np.eye(1), 6, [-10.0], [10.0],
                       [0.1], np.zeros((0, 1)), [], [], [], 1.0)
    u, status, _, _ = qp.solve(np.array([5.0]), np.array([0.5]))
    assert status == "solved" and u[0] == pytest.approx(0.4, abs=1e-6)
    u, _, _, _ = qp.solve(np.array([5.0]), np.array([3.0]))  # (z grows for samples yet)
    assert u[0] == pytest.approx(2.9, abs=1e-6)
    free = ConstrainedQP(Ad, Bd, np.eye(1), 1e-3 * np.eye(1), np.eye(1), 6, [-10.0], [10.0],
                         [np.inf], np.zeros((0, 1)), [], [], [], 1.0)
    assert free.solve(np.array([5.0]), np.array([0.5]))[0][0] < -4.0  # (without: far below)


@pytest.mark.parametrize("name", ["mpc-tension", "mpc-reel-rate"])
def test_in_the_loop_the_commands_keep_every_limit(name):
    # a tight tension limit on the servos; a reel's step limit of 1 mm/s per sample (the
    # commands at 1 km reach tens of mm/s): both bind from the paper's start
    design = (_design(name, actuator=dict(tension_max_n=0.5)) if name == "mpc-tension" else
              _design(name, actuator=dict(reel_accel_max_m_s2=0.001)))
    ppo = 20000 if name == "mpc-reel-rate" else 400  # (several output rows per sample)
    r = tc.simulate(KM1, 0.05 if name == "mpc-reel-rate" else 0.3, controller=design,
                    points_per_orbit=ppo)
    m = r.controller["mpc"]
    assert r.controller["loop"] == "python" and m["solves"] == r.controller["samples"]
    assert m["fallbacks"] == 0 and m["softened_samples"] == 0
    cmd = np.column_stack([r.extra[k] for k in r.extra if "_cmd_" in k])
    if name == "mpc-tension":
        assert cmd.min() >= -1e-9 and cmd.max() <= 0.5 + 1e-9
        assert m["input_bound_samples"] > 0  # (0.5 N binds early in the run)
    else:
        rate = design.actuator.reel_rate_max_m_s
        step = design.actuator.reel_accel_max_m_s2 * design.sample_period_s
        assert np.abs(cmd).max() <= rate * (1 + 1e-6)
        # the command is held over a sample: its changes from row to row are its steps
        steps = np.abs(np.diff(cmd, axis=0))
        assert steps.max() <= step * (1 + 1e-6)
        assert m["rate_bound_samples"] > 0 and steps.max() >= 0.99 * step
    assert m["solve_ms_median"] > 0.0


def test_near_rest_the_loop_runs_the_lqr():
    # a start close to rest: no bound binds, so the program's command is the LQR's and the two
    # runs coincide to the solver's tolerance
    near = KM1.replace(initial=dataclasses.replace(KM1.initial, alpha_dtheta=1e-3,
                                                   gamma_dtheta=0.0))
    a = tc.simulate(near, 0.1, controller="mpc-reel-rate", points_per_orbit=500)
    b = tc.simulate(near, 0.1, controller="lqr-reel-rate", points_per_orbit=500)
    assert a.controller["mpc"]["input_bound_samples"] == 0
    assert np.max(np.abs(a.alpha_rad - b.alpha_rad)) <= 1e-6 * np.max(np.abs(b.alpha_rad))


def test_with_the_ekf_and_in_the_monte_carlo():
    r = tc.simulate(KM1, 0.05, controller="mpc-reel-rate", estimator="ekf", points_per_orbit=400)
    assert r.controller["acts_on"] == "estimate" and r.controller["mpc"]["fallbacks"] == 0
    summary, runs = tc.run_montecarlo("paper-1km-two", controller="mpc-tension", estimator="ekf",
                                      runs=2, orbits=0.03, workers=1)
    assert len(runs) == 2 and not any("failed" in run for run in runs)


def test_design_prints_the_program_where_it_binds_and_what_a_solve_costs(tmp_path, capsys):
    code = main(["design", "mpc-tension", "--case", "paper-1km-two", "--out", str(tmp_path),
                 "--json"])
    assert code == 0
    rep = json.loads(capsys.readouterr().out)
    m = rep["mpc"]
    assert m["horizon_samples"] == 10 and m["equivalent_gain_vs_lqr"] < 1e-6
    run = m["nominal_run"]["stats"]
    assert run["solves"] > 0 and run["solve_ms_median"] > 0 and run["fallbacks"] == 0
    assert math.isfinite(run["solve_ms_max"])


def test_after_a_cut_the_program_is_bound_again_to_the_tether_that_remains():
    from tethercontrol.problem.faults import Fault

    system = KM1.replace(faults=(Fault("tether-cut", 2, at_orbits=0.3),))
    r = tc.simulate(system, 0.8, controller="mpc-tension", points_per_orbit=300)
    rest = tc.equilibrium(KM1).length_m
    after = r.theta > r.faults[0]["theta"]
    assert np.all(np.abs(r.length_m[after] / rest - 1.0) <= 0.10)
    assert np.all(r.tension_n[after, 1] == 0.0)
    m = r.controller["mpc"]
    assert m["solves"] == r.controller["samples"] and m["fallbacks"] == 0


def test_design_prints_a_reel_program_with_no_upper_tension(tmp_path, capsys):
    from importlib import resources

    text = (resources.files("tethercontrol.controllers") / "mpc-reel-rate.toml").read_text()
    path = tmp_path / "free.toml"
    path.write_text("\n".join(line for line in text.splitlines()
                               if not line.startswith("max_strain_fraction")))
    code = main(["design", str(path), "--case", "paper-1km-two", "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code == 0 and "tension_n (softened): 0 to no limit, no limit" in out
