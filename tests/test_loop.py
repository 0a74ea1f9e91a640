"""The closed loop: compiled against per-sample Python, and the user's own controllers."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError, SimulationError

S1 = tc.case("paper-1km-two")


def amplitudes(r):
    o = r.theta / (2 * math.pi)
    return [float(np.max(np.abs(r.alpha_rad[(o >= k) & (o < k + 1)]))) for k in range(int(o[-1]))]


@pytest.mark.parametrize("law", ["lqr-reel-rate", "lqr-tension", "rate-damping"])
def test_compiled_loop_equals_the_python_loop(law):
    # the same sampled-data loop, once inside the compiled core and once with Python at every
    # sample: equal to the integrator tolerance (both integrate the same pieces with the same
    # steps; only the order of floating-point operations in the law differs). The step counts
    # are equal too: both take the same pieces in one Bogacki-Shampine step (a ramp's short
    # ones) and the rest in the same DOP853 steps, which the states' agreement alone could not
    # tell from a different choice (one step or the other moves a state by about 1e-11)
    a = tc.simulate(S1, 0.5, controller=law)
    b = tc.simulate(S1, 0.5, controller=law, loop="python")
    assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
    assert a.controller["samples"] == b.controller["samples"]
    assert (a.nfev, a.nsteps) == (b.nfev, b.nsteps)
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-9)
    # tensions are EA (39 kN per tether) times the strain: a state difference of 1e-12 (L_ref
    # units) is a few 1e-8 N
    np.testing.assert_allclose(a.tension_n, b.tension_n, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(a.state, b.state, rtol=0, atol=1e-9)
    for key in a.extra:
        np.testing.assert_allclose(a.extra[key], b.extra[key], rtol=1e-7, atol=1e-7)
    assert len(a.events) == len(b.events)
    np.testing.assert_allclose(a.controller["reel_travel_m"], b.controller["reel_travel_m"],
                               rtol=1e-7, atol=1e-9)


def _lqr_si():
    """An LQR on reel rates designed in SI (Bryson's rule, the shipped lqr-reel-rate's sizes at
    1 km: 0.02 rad, 0.02 orbital rates, 50 m, 0.0118 m/s, and 30 % of each static tension)."""
    W = S1.orbit.rate_rad_s
    eq = tc.equilibrium(S1)
    plant = tc.linearize(S1, eq, inputs="reel-rate", units="si")
    Ct = np.asarray(plant.C)[3:5]  # tension_1_n, tension_2_n
    Q = np.diag([1 / 0.02**2, 1 / 0.02**2, 1 / 50**2, 1 / (0.02 * W)**2, 1 / (0.02 * W)**2,
                 1 / 0.0118**2, 1 / 50**2, 1 / 50**2])
    Q = Q + Ct.T @ np.diag([1 / (0.3 * t)**2 for t in eq.tensions_n]) @ Ct
    return tc.design_lqr(S1, Q, np.diag([1 / 0.0118**2] * 2), inputs="reel-rate", units="si",
                         sample_period_s=1.0)


def test_design_lqr_result_runs_and_damps_pitch():
    d = _lqr_si()
    assert d.K.shape == (2, 8) and d.plant.input_labels == ["reel_rate_1_m_s", "reel_rate_2_m_s"]
    # roll is uncontrollable with attachments in the orbital plane: reported, left undamped
    assert d.uncontrollable.size == 2 and np.allclose(np.abs(d.uncontrollable.imag),
                                                      2 * S1.orbit.rate_rad_s, rtol=1e-6)
    r = tc.simulate(S1, 3, controller=d)
    amp = amplitudes(r)
    assert r.controller["loop"] == "compiled"
    assert amp[2] < 0.1 * amp[0]


def test_user_static_gain_statespace_damps_pitch():
    # a python-control static gain on the state labels of linearize(units="si"): the same law as
    # the design_lqr gain, given as control.ss([], [], [], D, dt=T)
    d = _lqr_si()
    gain = control.ss([], [], [], -d.K_si, dt=1.0, inputs=d.plant.state_labels,
                      outputs=d.plant.input_labels)
    r_user = tc.simulate(S1, 1, controller=gain)
    r_ref = tc.simulate(S1, 1, controller=d)
    np.testing.assert_allclose(r_user.alpha_rad, r_ref.alpha_rad, rtol=0, atol=1e-9)


def test_numpy_gain_in_si_and_nondimensional_units():
    d = _lqr_si()
    a = tc.simulate(S1, 1, controller=d.K_si, inputs="reel-rate", units="si", sample_period_s=1.0)
    b = tc.simulate(S1, 1, controller=d.K_nondimensional, inputs="reel-rate",
                    units="nondimensional", sample_period_s=1.0)
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-9)
    r = tc.simulate(S1, 3, controller=d.K_si, inputs="reel-rate", sample_period_s=1.0)
    amp = amplitudes(r)
    assert amp[2] < 0.1 * amp[0]


def _lqg():
    """A discrete LQG on tension readings (the example of the docs' "Control design" page),
    roll left out of the model."""
    P = tc.linearize(S1, tc.equilibrium(S1), inputs="reel-rate", units="si")
    keep = [0, 2, 3, 5, 6, 7]  # without gamma and its rate: uncontrollable and unobservable
    ny = [3, 4]  # tension_1_n, tension_2_n
    Pd = control.c2d(control.ss(P.A[np.ix_(keep, keep)], P.B[keep], P.C[np.ix_(ny, keep)],
                                P.D[ny]), 1.0)
    K, _, _ = control.dlqr(Pd.A, Pd.B, np.diag([1 / 0.02**2, 1 / 50**2, 1 / (0.02 * 1.18e-3)**2,
                                                1 / 0.01**2, 1 / 50**2, 1 / 50**2]),
                           np.diag([1 / 0.01**2] * 2))
    L, _, _ = control.dlqe(Pd.A, np.eye(6), Pd.C,
                           np.diag([1e-8, 1e-2, 1e-12, 1e-6, 1e-4, 1e-4]), np.diag([1e-4] * 2))
    A = Pd.A - Pd.B @ K - L @ Pd.C + L @ Pd.D @ K
    return control.ss(A, L, -K, 0, 1.0, inputs=["tension_1_n", "tension_2_n"],
                      outputs=["reel_rate_1_m_s", "reel_rate_2_m_s"], name="lqg")


@pytest.mark.slow
def test_lqg_on_tension_readings_damps_pitch():
    r = tc.simulate(S1, 4, controller=_lqg())
    amp = amplitudes(r)
    assert r.controller["loop"] == "compiled" and r.controller["name"] == "lqg"
    assert amp[3] < 0.1 * amp[0]
    assert r.tension_n.min() >= 0.0


def test_transfer_function_controller_and_continuous_discretization():
    # the SI LQR gain with a first-order roll-off (0.5 s) on every channel: a continuous MIMO
    # transfer function, discretized (ZOH) at sample_period_s
    d = _lqr_si()
    K = np.where(np.abs(d.K_si) > 1e-9 * np.abs(d.K_si).max(), d.K_si, 0.0)  # roll: round-off
    tf = control.tf([[[-K[i, j]] for j in range(K.shape[1])] for i in range(2)],
                    [[[0.5, 1.0]] * K.shape[1]] * 2, inputs=d.plant.state_labels,
                    outputs=d.plant.input_labels)
    r = tc.simulate(S1, 3, controller=tf, sample_period_s=1.0)
    assert r.controller["sample_period_s"] == 1.0 and r.controller["loop"] == "compiled"
    amp = amplitudes(r)
    assert amp[2] < 0.1 * amp[0]
    assert r.tension_n.min() >= 0.0


class PitchRateLaw:
    """A user's nonlinear law in SI: a radial PD on the total tension and the whole differential
    tension on the tether that opposes the pitch rate, with a dead band (a softened Eq. 18)."""

    inputs = ["length_m", "length_rate_m_s", "alpha_rate_rad_s"]
    outputs = ["tension_cmd_1_n", "tension_cmd_2_n"]
    sample_period_s = 1.0

    def __init__(self):
        self.calls = 0
        eq = tc.equilibrium(S1)
        self.total, self.length = sum(eq.tensions_n), eq.length_m
        W = S1.orbit.rate_rad_s
        # radial PD of frequency 3 Omega and damping 0.7: k_p = (3 + 9) m Omega^2, k_d = 4.2 m Omega
        m = S1.subsatellite.mass_kg
        self.kp, self.kd = 12.0 * m * W**2, 4.2 * m * W

    def reset(self):
        self.calls = 0

    def __call__(self, time_s, values):
        self.calls += 1
        length, length_rate, rate = values
        assert 900 < length < 1100  # absolute SI values, not deviations
        total = max(self.total + self.kp * (length - self.length) + self.kd * length_rate, 0.0)
        share = float(np.clip(0.5 + rate / 2e-4, 0.0, 1.0))  # all on tether 1 above 1e-4 rad/s
        return [total * share, total * (1 - share)]


def test_callable_controller_runs_per_sample_and_damps_pitch():
    law = PitchRateLaw()
    r = tc.simulate(S1, 3, controller=law)
    assert r.controller["loop"] == "python"
    assert law.calls == r.controller["samples"] == math.ceil(3 * 2 * math.pi
                                                             / S1.orbit.rate_rad_s)
    amp = amplitudes(r)
    assert amp[2] < 0.3 * amp[0]


def test_actuator_argument_sets_the_limits():
    d = _lqr_si()
    r = tc.simulate(S1, 0.3, controller=d, actuator={"reel_rate_max_m_s": 1e-4,
                                                     "reel_accel_max_m_s2": 1e-5})
    assert np.max(np.abs(r.extra["reel_rate_1_m_s"])) <= 1e-4 * (1 + 1e-12)
    assert np.max(np.abs(np.diff(r.extra["reel_rate_1_m_s"]) / np.diff(r.time_s))) <= 1e-5 * 1.0001


@pytest.mark.parametrize("kw, fragment", [
    (dict(controller=control.ss([], [], [], [[1.0]], dt=1.0, inputs=["pitch"],
                                outputs=["reel_rate_1_m_s"])), "unknown controller input label 'pitch'"),
    (dict(controller=control.ss([], [], [], [[1.0]], dt=1.0, inputs=["alpha_rad"],
                                outputs=["winch_1"])), "unknown controller output label 'winch_1'"),
    (dict(controller=control.ss([], [], [], [[1.0], [1.0]], dt=1.0, inputs=["alpha_rad"],
                                outputs=["reel_rate_1_m_s", "tension_cmd_2_n"])), "mix tension"),
    (dict(controller=control.ss([], [], [], [[1.0]], dt=1.0)), "unknown controller input label"),
    (dict(controller=np.zeros((2, 8))), "inputs='tension' or 'reel-rate'"),
    (dict(controller=np.zeros((2, 7)), inputs="reel-rate", sample_period_s=1.0), "shape (2, 8)"),
    (dict(controller=np.zeros((2, 8)), inputs="reel-rate"), "needs sample_period_s"),
    (dict(controller="lqr-tension", actuator={"tension_max_n": 5.0}), "brings its own"),
    (dict(controller="lqr-tension", units="nondimensional"), "brings its own"),
    (dict(controller=np.zeros((2, 6)), inputs="tension", sample_period_s=1.0,
          actuator={"reel_rate_max_m_s": 1.0}), "unknown key actuator.reel_rate_max_m_s"),
    (dict(controller=object()), "controller must be"),
    (dict(loop="fast"), "loop must be one of"),
    (dict(units="nondimensional"), "need a controller"),
    (dict(controller="lqr-tension", estimator="ukf", loop="compiled"),
     "needs a law that runs compiled"),
])
def test_bad_controllers_are_refused(kw, fragment):
    with pytest.raises(ConfigurationError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        tc.simulate(S1, 0.1, **kw)


def test_a_controller_returning_nan_stops_the_run():
    class Bad(PitchRateLaw):
        def __call__(self, time_s, values):
            return [float("nan"), 0.0]

    with pytest.raises(SimulationError, match="expected 2 finite commands"):
        tc.simulate(S1, 0.1, controller=Bad())


def _one_tether_gain():
    # the SI LQR's row for tether 1 alone: tether 2 holds its length (zero reel rate)
    d = _lqr_si()
    return control.ss([], [], [], -d.K_si[:1], dt=1.0, inputs=d.plant.state_labels,
                      outputs=["reel_rate_1_m_s"])


@pytest.mark.parametrize("make", [_lqg, _one_tether_gain], ids=["lqg-with-states", "one-tether"])
def test_compiled_loop_equals_the_python_loop_for_user_controllers(make):
    a = tc.simulate(S1, 0.3, controller=make())
    b = tc.simulate(S1, 0.3, controller=make(), loop="python")
    assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
    np.testing.assert_allclose(a.state, b.state, rtol=0, atol=1e-9)
    # the commands: gains (up to 1e3 m/s per unit state) times states equal to 1e-9
    np.testing.assert_allclose(a.extra["reel_rate_cmd_1_m_s"], b.extra["reel_rate_cmd_1_m_s"],
                               rtol=1e-7, atol=1e-9)
    # an uncommanded tether holds its equilibrium command: zero reel rate
    if make is _one_tether_gain:
        assert np.all(a.extra["reel_rate_cmd_2_m_s"] == 0.0)


def test_a_controller_object_used_twice_starts_afresh():
    d = _lqg()
    law = PitchRateLaw()
    a, b = tc.simulate(S1, 0.2, controller=d), tc.simulate(S1, 0.2, controller=d, loop="python")
    c = tc.simulate(S1, 0.2, controller=d, loop="python")
    np.testing.assert_array_equal(b.alpha_rad, c.alpha_rad)  # the LQG's state was reset
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-9)
    r1, r2 = tc.simulate(S1, 0.1, controller=law), tc.simulate(S1, 0.1, controller=law)
    np.testing.assert_array_equal(r1.alpha_rad, r2.alpha_rad)
    assert law.calls == r2.controller["samples"]  # reset() before each run


def test_arguments_that_do_not_apply_are_refused():
    d = _lqr_si()
    with pytest.raises(ConfigurationError, match="cannot change a designed controller's sample"):
        tc.simulate(S1, 0.1, controller=d, sample_period_s=7.0)
    with pytest.raises(ConfigurationError, match="inputs= is for a numpy gain"):
        tc.simulate(S1, 0.1, controller=_lqg(), inputs="tension")
    with pytest.raises(ConfigurationError, match="units='nondimensional' is for a numpy gain"):
        tc.simulate(S1, 0.1, controller=_lqg(), units="nondimensional")
    with pytest.raises(ConfigurationError, match="disagree"):
        tc.simulate(S1, 0.1, controller=PitchRateLaw(), sample_period_s=2.0)
    # a design for another case: its gains and equilibrium are that case's
    with pytest.raises(ConfigurationError, match="designed for case 'paper-1km-two'"):
        tc.simulate(tc.case("paper-100km-two"), 0.1, controller=d)


def test_user_tension_limit_below_the_rest_tension_is_refused():
    heavy = tc.load_case("paper-1km-two", ["subsatellite.mass_kg=150000"])  # 316 N at rest
    K = np.zeros((2, 6))
    with pytest.raises(ConfigurationError, match="below the 315.8 N"):
        tc.simulate(heavy, 0.1, controller=K, inputs="tension", sample_period_s=1.0)
    r = tc.simulate(heavy, 0.01, controller=K, inputs="tension", sample_period_s=1.0,
                    actuator={"tension_max_n": 400.0})
    assert r.tension_n.max() > 150.0


def test_continuous_controller_refusals():
    W = S1.orbit.rate_rad_s
    cont = control.ss([], [], [], [[1.0 / W]], inputs=["alpha_rate_rad_s"],
                      outputs=["reel_rate_1_m_s"])
    with pytest.raises(ConfigurationError, match="acceleration limit"):
        tc.simulate(S1, 0.01, controller=cont)
    with pytest.raises(ConfigurationError, match="loop='compiled' is for a sampled controller"):
        tc.simulate(S1, 0.01, controller=cont, loop="compiled",
                    actuator={"reel_accel_max_m_s2": float("inf")})
    servo = control.ss([], [], [], [[1.0]], inputs=["unstretched_1_m"],
                       outputs=["tension_cmd_1_n"])
    with pytest.raises(ConfigurationError, match="cannot read the reel lengths"):
        tc.simulate(S1, 0.01, controller=servo)


def test_continuous_lti_controller_with_states_matches_a_fine_discretization():
    # a continuous first-order lag on the SI LQR gain, run inside the right-hand side, against the
    # same system discretized at 0.2 s (1/40 of the elastic period): nearly the same run
    d = _lqr_si()
    K = np.where(np.abs(d.K_si) > 1e-9 * np.abs(d.K_si).max(), d.K_si, 0.0)
    tau = 2.0  # s
    lag = control.ss(-np.eye(2) / tau, np.eye(2) / tau, np.eye(2), 0)
    cont = control.series(control.ss([], [], [], -K), lag)  # u = lag(-K x): two states
    cont = control.ss(cont.A, cont.B, cont.C, cont.D, inputs=d.plant.state_labels,
                      outputs=d.plant.input_labels)
    fast = {"reel_accel_max_m_s2": float("inf")}
    a = tc.simulate(S1, 0.2, controller=cont, actuator=fast, points_per_orbit=400)
    b = tc.simulate(S1, 0.2, controller=cont, actuator=fast, sample_period_s=0.2,
                    points_per_orbit=400)
    assert a.controller["loop"] == "continuous" and b.controller["loop"] == "compiled"
    assert np.max(np.abs(a.alpha_rad - b.alpha_rad)) < 0.02 * np.max(np.abs(a.alpha_rad))


def _every_controller_kind():
    """One controller of every kind the package makes, with the case it is bound to."""
    from tethercontrol.design.assembly import assemble_controller

    one_km = tc.case("paper-1km-two")
    retrieval = tc.case("paper-retrieval-1km-two")
    out = {name: tc.bind_design(tc.load_design(name), one_km).controller
           for name in ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")}
    out.update({name: tc.bind_design(tc.load_design(name), retrieval).controller
                for name in ("retrieval-lqr", "rupp")})

    class Hold:
        inputs, outputs, sample_period_s = ["alpha_rad"], ["reel_rate_1_m_s"], 1.0

        def __call__(self, time_s, values):
            return [0.0]

    out["user object"] = assemble_controller(Hold(), one_km)[0]
    out["numpy gain"] = assemble_controller(np.zeros((2, 8)), one_km, inputs="reel-rate",
                                            sample_period_s=1.0)[0]
    return out


@pytest.mark.parametrize("name, ctrl", _every_controller_kind().items())
def test_every_controller_kind_implements_the_interface(name, ctrl):
    from tethercontrol.loop.controller import Controller, Measurement

    assert isinstance(ctrl, Controller), name
    assert ctrl.kind in ("tension", "reel-rate") and ctrl.period > 0
    ctrl.reset()
    n = 2
    eq = tc.equilibrium(getattr(ctrl, "system", None) or tc.case("paper-1km-two"))
    sig = np.concatenate([[0.0, 0.0, 1.0, 0.01, 0.0, 0.0], eq.state[6:6 + n]])
    u = np.asarray(ctrl.command(Measurement(0.0, sig, np.full(n, 1e-3))), float)
    assert u.shape == (n,) and np.all(np.isfinite(u))
    form = ctrl.linear_form()
    assert form is None or form.D.shape[0] == n


@pytest.mark.parametrize("kw, path", [
    ({}, "open-compiled"), ({"method": "scipy"}, "open-scipy"),
    ({"controller": "lqr-reel-rate"}, "linear-compiled"),
    ({"controller": "lqr-reel-rate", "loop": "python"}, "python"),
    ({"controller": "onoff"}, "linear-compiled"),
    ({"controller": "rupp", "case": "paper-retrieval-1km-two"}, "python"),
    ({"controller": "lqr-reel-rate", "estimator": "ekf"}, "filter-compiled"),
    ({"controller": "lqr-reel-rate", "estimator": "ukf"}, "filter-compiled"),
    ({"estimator": "ekf"}, "python"),
])
def test_the_run_path_comes_from_the_one_table(kw, path, monkeypatch):
    # every path has the same signature and returns the same type; simulate calls the one the
    # table names for what it was given
    from tethercontrol.loop.output import LoopOutput
    from tethercontrol.runs import paths

    taken = []
    for name, fn in list(paths.PATHS.items()):
        def spy(*args, _fn=fn, _name=name):
            out = _fn(*args)
            taken.append((_name, type(out)))
            return out
        monkeypatch.setitem(paths.PATHS, name, spy)
    name = kw.pop("case", "paper-1km-two")
    tc.simulate(tc.case(name), orbits=0.002, points_per_orbit=1000, **kw)
    assert taken == [(path, LoopOutput)]
