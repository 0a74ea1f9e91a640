"""The compiled DOP853 core against scipy's solve_ivp and against its own plain-Python source."""

import math

import numba
import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import compiled
from tethercontrol.integrate import integrator
from tethercontrol.model import kinematics, massless, plant, records
from tethercontrol.problem.build import build_problem
from tethercontrol.results.open_loop import run_compiled, run_scipy


def test_pure_python_rhs_equals_compiled():
    prob = build_problem(tc.case("paper-retrieval-1km-two"))
    rng = np.random.default_rng(1)
    py = compiled.pure_python(massless.state_derivative)
    assert "CPUDispatcher" not in type(py).__name__
    for _ in range(50):
        y = prob.y0 + rng.normal(scale=1e-3, size=prob.y0.size)
        a, b = np.empty_like(y), np.empty_like(y)
        act = records.actuator_table(2, rng.normal(size=2))
        act[:, records.U_SLOPE] = rng.normal(size=2)
        massless.state_derivative(0.3, y, a, prob.model, act)
        py(0.3, y, b, prob.model, act)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", ["paper-1km-two", "paper-retrieval-1km-two"])
def test_compiled_matches_solve_ivp_with_events(name):
    # Same algorithm, same tolerances: the two agree to well below the accuracy target (1e-6 rad)
    # and locate the same slack/taut transitions (solve_ivp finds them with its own root finder).
    # They are not bit-identical (the stage sums are ordered differently), so an event time can
    # move by the state difference over the slope of the strain: ~1e-9 (the tolerance) over
    # d(eps)/d(theta) ~ eps * omega_elastic ~ 1e-5 * 600, i.e. ~2e-7 rad, and a few times more
    # at the grazing slack/taut bounces of the retrieval case.
    s = tc.case(name)
    orbits = 1.0
    r = tc.simulate(s, orbits=orbits)
    ref = tc.simulate(s, orbits=orbits, method="scipy")
    assert ref.method == "scipy" and r.method == "compiled"
    assert len(r.events) == len(ref.events) > 5
    for a, b in zip(r.events, ref.events, strict=True):
        assert (a["tether"], a["kind"]) == (b["tether"], b["kind"])
        assert a["theta"] == pytest.approx(b["theta"], abs=5e-6)
    assert np.max(np.abs(r.alpha_rad - ref.alpha_rad)) < 5e-7
    if name == "paper-1km-two":
        assert np.max(np.abs(r.tension_n - ref.tension_n)) < 1e-6 * np.max(r.tension_n)
    else:
        # retrieval snaps the tether taut with tension slopes of ~1e4 N/rad, so a 1e-6 rad shift
        # of a grazing event moves single samples by ~1e-2 N; the sampled mean over 2000 samples
        # then moves by ~1e-5 N of ~0.1 N
        np.testing.assert_allclose(r.tension_n.mean(axis=0), ref.tension_n.mean(axis=0), rtol=1e-4)


def test_events_are_located_on_the_transition(run_1km_two):
    # At a located event the strain of that tether is zero; check from the dense output by
    # re-simulating exactly up to each of the first events.
    s = run_1km_two.system
    for ev in run_1km_two.events[:4]:
        th = ev["theta"]
        r = tc.simulate(s, orbits=th / (2 * math.pi), points_per_orbit=50)
        assert r.strain[-1, ev["tether"] - 1] == pytest.approx(0.0, abs=1e-9)


def test_every_transition_in_the_output_is_an_event(run_1km_two):
    # Sign changes of the sampled tension are each matched by a located event in between.
    taut = run_1km_two.tension_n > 0
    for j in range(taut.shape[1]):
        changes = np.nonzero(taut[1:, j] != taut[:-1, j])[0]
        ev = [e["theta"] for e in run_1km_two.events if e["tether"] == j + 1]
        assert len(changes) <= len(ev)
        for i in changes:
            lo, hi = run_1km_two.theta[i], run_1km_two.theta[i + 1]
            assert any(lo <= t <= hi for t in ev)


def test_accuracy_against_tight_tolerance():
    # The accuracy requirement: pitch error <= 1e-6 rad at rtol 1e-9 against a tight solution.
    s = tc.case("paper-1km-two")
    r = tc.simulate(s, orbits=2.0)
    tight = tc.simulate(s, orbits=2.0, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(r.alpha_rad - tight.alpha_rad)) < 1e-6


def test_chunked_integration_equals_single_pass():
    # the run pauses (for progress and Ctrl-C) where the wall clock says; pausing must not change
    # a single step, so the results cannot depend on the machine's speed
    s = tc.case("paper-1km-two")
    prob = build_problem(s)
    t_eval = tc.simulate(s, orbits=0.5).theta
    one = run_compiled(prob, t_eval, 1e-9, 1e-11, 10**8, None, n_chunks=1)
    many = run_compiled(prob, t_eval, 1e-9, 1e-11, 10**8, None, n_chunks=37)
    calls = []
    paced = run_compiled(prob, t_eval, 1e-9, 1e-11, 10**8, calls.append)
    assert calls[-1] == 1.0 and calls == sorted(calls) and len(calls) >= 3
    for other in (many, paced):
        assert np.array_equal(one[0], other[0])
        assert all(np.array_equal(a, b) for a, b in zip(one[1], other[1], strict=True))
        assert one[3] == other[3]  # the same accepted steps
    # each resume re-evaluates the right-hand side once at the resume point
    assert many[2] - one[2] == 36


def test_plain_python_scipy_path_matches():
    s = tc.case("paper-1km-two")
    prob = build_problem(s)
    r = tc.simulate(s, orbits=0.1)
    Y, ev, nfev, _ = run_scipy(prob, r.theta, 1e-9, 1e-11, None,
                                rhs=compiled.pure_python(massless.state_derivative),
                                slack=compiled.pure_python(massless.slack_functions))
    alpha = np.unwrap(kinematics.angles(Y[:, :3])[0])
    assert np.max(np.abs(alpha - r.alpha_rad)) < 1e-8
    assert nfev > 1000


def test_the_strain_watch_sees_every_step_and_stops_at_a_breach():
    from tethercontrol.integrate import integrator

    s = tc.case("paper-1km-two")
    prob = build_problem(s)
    T = 2 * math.pi * 0.5
    t_eval = np.linspace(0.0, T, 51)

    def run(limit):
        peak = np.vstack([np.full(2, -np.inf), np.full(2, np.nan), np.full(2, limit),
                          np.full(2, integrator.ON_BREAK_STOP)])
        res = integrator.integrate(prob.y0.copy(), 0.0, T, T, 0.0, np.zeros(2), t_eval,
                                   integrator.Settings(1e-9, 1e-11, 10**7), prob.model, prob.act,
                                   peak)
        return res, peak

    res, peak = run(np.inf)  # watching only: the same run as without the watch
    plain = integrator.integrate(prob.y0.copy(), 0.0, T, T, 0.0, np.zeros(2), t_eval,
                                 integrator.Settings(1e-9, 1e-11, 10**7), prob.model, prob.act,
                                 integrator.no_watch())
    assert res.status == integrator.STATUS_OK and np.array_equal(res.y_eval, plain.y_eval)
    assert np.all(np.isnan(peak[1]))
    # its largest strain is at least the output samples' (it sees every step end)
    _, strain = plant.tensions_and_strains(t_eval, res.y_eval, prob.model, prob.act)
    assert np.all(peak[0] >= strain.max(axis=0)) and np.all(peak[0] < 1.05 * strain.max(axis=0))
    # a limit below that peak stops the call at the first step end past it, with that angle
    limit = 0.5 * (strain[0].max() + peak[0].max())
    res, peak = run(limit)
    assert res.status == integrator.STATUS_BROKEN
    j = int(np.nanargmin(peak[1]))
    assert res.t == peak[1, j] and peak[0, j] >= limit
    assert plant.tensions_and_strains(np.array([res.t]), res.y[None], prob.model,
                                      prob.act)[1][0, j] >= limit


def test_a_piece_cut_short_does_not_cut_the_next_pieces_step():
    # The closed loop integrates each sample in pieces at the reel's ramp ends, some 3e-7 rad
    # long. A step cut short by such an end is accepted far within the tolerance; the next piece
    # then starts from the step proposed before the cut (as one call would have taken it), not
    # from ten times the cut one, which took 8 steps to grow back at 100 km.
    from tethercontrol.integrate import integrator

    prob = build_problem(tc.case("paper-100km-two"))
    T = prob.scaling.theta(1.0)

    def piece(y, a, b, h):
        return integrator.integrate(y, a, b, b, h, np.zeros(2), np.array([b]),
                                    integrator.Settings(1e-9, 1e-12, 10**6), prob.model,
                                    prob.act, integrator.no_watch())

    whole = piece(prob.y0.copy(), 0.0, 4 * T, 0.0)
    h0 = whole.h_abs
    tiny = piece(whole.y, 4 * T, 4 * T + 3e-7, h0)
    assert tiny.nsteps == 1 and tiny.h_abs == h0
    rest = piece(tiny.y, 4 * T + 3e-7, 5 * T, tiny.h_abs)
    assert rest.nsteps == 1  # (h0 is 25 samples long here, in free flight)


def test_the_short_step_is_scipys_rk23():
    # stepper.bs23_step is one step of scipy's RK23 (Bogacki-Shampine 3(2)): its state,
    # error norm and cubic dense output against scipy.integrate.RK23 taking the same step, on the
    # 1 km model with a reel ramping, from a state off equilibrium (both tethers taut)
    from scipy.integrate import RK23

    from tethercontrol.integrate import dense, stepper

    prob = build_problem(tc.case("paper-1km-two"))
    act = prob.act.copy()
    act[:, records.U_SLOPE] = [0.02, -0.01]
    y0 = prob.y0.copy()
    y0[3] += 1e-3
    rtol, atol = 1e-9, 1e-12

    def fun(t, y):
        out = np.empty_like(y)
        massless.state_derivative(t, y, out, prob.model, act)
        return out

    for t0, h in ((0.1, 5e-7), (0.1, 5e-6)):  # (ramp ends at 1 km: a median 5e-7 into a sample)
        h = (t0 + h) - t0  # (the step to the bound, in floating point)
        ref = RK23(fun, t0, y0, t0 + h, rtol=rtol, atol=atol, first_step=h)
        ref.step()
        assert ref.t == t0 + h  # (one step of h, accepted)
        K, y = np.empty((4, y0.size)), np.empty(y0.size)
        err = stepper.bs23_step(massless.state_derivative, t0, y0, h, K, y, np.empty(y0.size),
                                rtol, atol, prob.model, act)
        np.testing.assert_allclose(y, ref.y, rtol=1e-15, atol=1e-15)  # (states of order 1)
        np.testing.assert_allclose(K, ref.K, rtol=1e-13, atol=1e-13 * np.abs(ref.K).max())
        scale = atol + rtol * np.maximum(np.abs(y0), np.abs(ref.y))
        e_ref = np.sqrt(np.mean((h * (ref.K.T @ RK23.E) / scale) ** 2))
        assert err == pytest.approx(e_ref, rel=1e-9) and err < 1.0
        interpolant = ref.dense_output()
        for x in (0.25, 0.7):
            out = np.empty(y0.size)
            dense.bs23_eval(x, y0, h, K, out)
            np.testing.assert_allclose(out, interpolant(t0 + x * h), rtol=1e-15, atol=1e-15)
    # a step too long for the tolerances is refused by its norm
    assert stepper.bs23_step(massless.state_derivative, 0.1, y0, 0.05, K, y, np.empty(y0.size),
                             rtol, atol, prob.model, act) > 1.0


@numba.njit
def _pieces_into(work, y, cuts, t_eval, y_eval, side, settings, model, act, peak):
    """integrate_into over the pieces ``cuts`` with one workspace and one set of event lists, as
    the compiled loops call it; each piece's returns as a row, and the events."""
    events = integrator.event_lists()
    rows = np.empty((cuts.size - 1, 6))
    h, i0 = 0.0, 0
    for q in range(cuts.size - 1):
        i1 = np.searchsorted(t_eval, cuts[q + 1], side="right")
        status, t, h, n_eval, nfev, nsteps = integrator.integrate_into(
            work, y, cuts[q], cuts[q + 1], cuts[q + 1], h, side, (t_eval[i0:i1], y_eval[i0:i1]),
            events, settings, model, act, peak)
        rows[q, 0], rows[q, 1], rows[q, 2] = status, t, h
        rows[q, 3], rows[q, 4], rows[q, 5] = n_eval, nfev, nsteps
        i0 += n_eval
    ev_t, ev_j, ev_d = events
    return rows, np.array(ev_t), np.array(ev_j), np.array(ev_d)


@pytest.mark.parametrize("sets", [(), ("tether.density_kg_m3=7850", "tether.beads=2")],
                         ids=["massless", "beads"])
def test_integrate_into_one_workspace_is_integrate_bit_for_bit(sets):
    # The compiled loops call integrate_into at every piece with one workspace, the outputs
    # written into their own arrays and the events appended to their lists; the allocating
    # integrate must give the same run, bit for bit, piece by piece (slack/taut events included:
    # the 1 km pair goes slack within the first orbit).
    from tethercontrol.problem.casefile import load_case

    prob = build_problem(load_case("paper-1km-two", list(sets)))
    settings = integrator.Settings(1e-9, 1e-11, 10**7)
    cuts = np.linspace(0.0, 2 * math.pi * (1.0 if not sets else 0.02), 41)
    t_eval = np.linspace(cuts[0], cuts[-1], 333)
    y_into, y_eval = prob.y0.copy(), np.full((t_eval.size, prob.y0.size), np.nan)
    side_into = np.zeros(prob.n_events)
    rows, *events = _pieces_into(integrator.workspace(prob.y0.size, prob.n_events), y_into, cuts,
                                 t_eval, y_eval, side_into, settings, prob.model, prob.act,
                                 integrator.no_watch())
    y, h, side, i0, ev = prob.y0.copy(), 0.0, np.zeros(prob.n_events), 0, []
    for q, (a, b) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        i1 = int(np.searchsorted(t_eval, b, side="right"))
        res = integrator.integrate(y, a, b, b, h, side, t_eval[i0:i1], settings, prob.model,
                                   prob.act, integrator.no_watch())
        assert tuple(rows[q]) == (res.status, res.t, res.h_abs, res.n_eval, res.nfev, res.nsteps)
        assert np.array_equal(y_eval[i0:i0 + res.n_eval], res.y_eval[:res.n_eval])
        ev += list(zip(res.ev_theta, res.ev_tether, res.ev_direction, strict=True))
        y, h, i0 = res.y, res.h_abs, i0 + res.n_eval
    assert np.array_equal(y_into, y) and np.array_equal(side_into, side)
    assert i0 == t_eval.size and not np.isnan(y_eval).any()
    assert list(zip(*events, strict=True)) == ev
    if not sets:
        assert len(ev) > 5  # (the events' bookkeeping was exercised)
