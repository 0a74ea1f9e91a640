"""SimulationResult as python-control, pandas and scipy users read it."""

import csv
import json

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.integrate import integrator
from tethercontrol.problem import signals


@pytest.fixture(scope="module")
def open_loop():
    return tc.simulate(tc.case("paper-1km-two"), 0.2, points_per_orbit=200)


@pytest.fixture(scope="module")
def reel_loop():
    return tc.simulate(tc.case("paper-1km-two"), 0.2, controller="lqr-reel-rate",
                       points_per_orbit=200)


@pytest.fixture(scope="module")
def tension_loop():
    return tc.simulate(tc.case("paper-1km-two"), 0.2, controller="lqr-tension",
                       points_per_orbit=200)


def _linear_model(inputs):
    s = tc.case("paper-1km-two")
    return tc.linearize(s, tc.equilibrium(s, "taut"), inputs=inputs, units="si")


# --- columns and CSV -------------------------------------------------------------------------

def test_length_rate_column_follows_the_angle_rates(open_loop, tmp_path):
    cols = list(open_loop.columns())
    assert cols[:9] == ["theta_rad", "time_s", "true_anomaly_rad", "alpha_rad", "gamma_rad",
                        "length_m", "alpha_dtheta", "gamma_dtheta", "length_rate_m_s"]
    assert cols[9:] == ["tension_1_n", "tension_2_n", "strain_1", "strain_2",
                        "unstretched_1_m", "unstretched_2_m"]
    p = tmp_path / "h.csv"
    open_loop.to_csv(p)
    with open(p) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == cols
    k = rows[0].index("length_rate_m_s")
    np.testing.assert_array_equal([float(row[k]) for row in rows[1:]], open_loop.length_rate_m_s)


def test_length_rate_is_the_derivative_of_the_distance():
    # an independent check of the column's value and unit: central differences of length_m [m]
    # on a grid (0.05 s) fine enough for the tether's elastic oscillation
    r = tc.simulate(tc.case("paper-1km-two"), 0.005, points_per_orbit=100_000)
    fd = np.gradient(r.length_m, r.time_s)
    v = r.length_rate_m_s
    assert np.max(np.abs(v)) > 5e-4
    np.testing.assert_allclose(fd[1:-1], v[1:-1], atol=0.005 * np.max(np.abs(v)))


def test_closed_loop_columns_keep_their_order_after_the_others(reel_loop):
    cols = list(reel_loop.columns())
    assert cols.index("length_rate_m_s") == 8
    assert cols[-4:] == list(reel_loop.extra)


# --- status, success, message ----------------------------------------------------------------

def test_status_success_and_message(open_loop, reel_loop):
    for r in (open_loop, reel_loop):
        assert r.status == integrator.STATUS_OK == 0
        assert r.success is True
        assert r.message.startswith(integrator.STATUS_MESSAGES[0])
        s = r.summary()
        assert s["status"] == 0 and s["success"] is True and s["message"] == r.message
        json.dumps(s)


def test_success_follows_status(open_loop):
    import dataclasses

    partial = dataclasses.replace(open_loop, status=integrator.STATUS_MAX_STEPS)
    assert partial.success is False
    assert partial.summary()["status"] == 1 and partial.summary()["success"] is False
    with pytest.raises(AttributeError):
        open_loop.success = False


def test_make_result_keeps_its_positional_signature_and_takes_a_status(open_loop):
    from tethercontrol.problem.build import build_problem
    from tethercontrol.results.result import make_result

    s = open_loop.system
    prob = build_problem(s)
    no_events = (np.zeros(0), np.zeros(0, dtype=int), np.zeros(0))
    args = (s, prob, open_loop.theta, open_loop.state, no_events, 10, 5, 0.1, "compiled",
            1e-9, 1e-11)
    r = make_result(*args)
    assert r.status == 0 and r.success
    np.testing.assert_array_equal(r.length_rate_m_s, open_loop.length_rate_m_s)
    bad = make_result(*args, status=integrator.STATUS_STEP_TOO_SMALL)
    assert bad.status == 2 and not bad.success
    assert bad.message.startswith(integrator.STATUS_MESSAGES[integrator.STATUS_STEP_TOO_SMALL])


# --- to_timeresponse -------------------------------------------------------------------------

def test_timeresponse_of_an_open_loop_run(open_loop):
    import control

    r = open_loop
    resp = r.to_timeresponse()
    assert isinstance(resp, control.TimeResponseData)
    n = r.time_s.size
    np.testing.assert_array_equal(resp.time, r.time_s)
    assert resp.states.shape == (8, n) and resp.outputs.shape == (5, n)
    assert resp.inputs is None and resp.ninputs == 0
    assert resp.state_labels == signals.state_labels(2, "si") == [
        "alpha_rad", "gamma_rad", "length_m", "alpha_rate_rad_s", "gamma_rate_rad_s",
        "length_rate_m_s", "unstretched_1_m", "unstretched_2_m"]
    assert resp.output_labels == ["alpha_rad", "gamma_rad", "length_m", "tension_1_n",
                                  "tension_2_n"]
    # the linear model's labels, so that a user can compare the two directly
    lin = _linear_model(None)
    assert resp.state_labels[:6] == lin.state_labels
    assert resp.output_labels == lin.output_labels
    assert resp.success is True and resp.message == r.message and resp.sysname == "paper-1km-two"


def test_timeresponse_values_are_si(open_loop):
    r = open_loop
    resp = r.to_timeresponse()
    omega = r.system.orbit.rate_rad_s  # the paper's case: 1.18e-3 rad/s
    assert omega == pytest.approx(1.18e-3)
    # d/dt = Omega d/dtheta: the pitch and roll rates in rad/s
    np.testing.assert_allclose(resp.states["alpha_rate_rad_s"], r.alpha_dtheta * omega, rtol=1e-15)
    np.testing.assert_allclose(resp.states["gamma_rate_rad_s"], r.gamma_dtheta * omega, rtol=1e-15)
    # the run starts with alpha' = gamma' = 0.1 (paper's initial condition)
    assert resp.states["alpha_rate_rad_s"][0] == pytest.approx(0.1 * 1.18e-3)
    np.testing.assert_array_equal(resp.states["length_rate_m_s"], r.length_rate_m_s)
    np.testing.assert_array_equal(resp.states["length_m"], r.length_m)
    np.testing.assert_array_equal(resp.states["unstretched_2_m"], r.unstretched_length_m[:, 1])
    np.testing.assert_array_equal(resp.outputs["tension_1_n"], r.tension_n[:, 0])
    np.testing.assert_array_equal(resp.outputs["alpha_rad"], r.alpha_rad)
    # a list of labels selects rows, as python-control's NamedSignal does
    np.testing.assert_array_equal(resp.outputs[["tension_1_n", "tension_2_n"]], r.tension_n.T)
    # the rates are consistent with the angles they belong to
    fd = np.gradient(r.alpha_rad, r.time_s)
    np.testing.assert_allclose(fd[1:-1], resp.states["alpha_rate_rad_s"][1:-1],
                               atol=0.02 * np.max(np.abs(resp.states["alpha_rate_rad_s"])))


def test_timeresponse_inputs_of_a_reel_loop(reel_loop):
    r = reel_loop
    resp = r.to_timeresponse()
    n = r.time_s.size
    lin = _linear_model("reel-rate")
    assert resp.inputs.shape == (2, n)
    assert resp.input_labels == lin.input_labels == ["reel_rate_1_m_s", "reel_rate_2_m_s"]
    assert resp.state_labels == lin.state_labels
    assert resp.output_labels == lin.output_labels
    # the inputs are what the plant received: the delivered rates (the CSV's reel_rate_J_m_s),
    # which lag the commands under the acceleration limit
    for j in (1, 2):
        np.testing.assert_array_equal(resp.inputs[f"reel_rate_{j}_m_s"],
                                      r.extra[f"reel_rate_{j}_m_s"])
    assert np.max(np.abs(r.extra["reel_rate_1_m_s"] - r.extra["reel_rate_cmd_1_m_s"])) > 0
    assert np.max(np.abs(resp.inputs)) > 0.0
    assert "lqr-reel-rate" in resp.title and resp.plot_inputs


def test_timeresponse_inputs_of_a_tension_loop(tension_loop):
    r = tension_loop
    resp = r.to_timeresponse()
    lin = _linear_model("tension")
    assert resp.input_labels == lin.input_labels == ["tension_cmd_1_n", "tension_cmd_2_n"]
    assert resp.states.shape == (8, r.time_s.size)
    # the delivered tensions, the input of the linear model's ideal servo
    np.testing.assert_array_equal(resp.inputs["tension_cmd_2_n"], r.tension_n[:, 1])


def test_timeresponse_squeeze_and_plot(reel_loop):
    resp = reel_loop.to_timeresponse()
    assert resp.issiso is False
    # python-control's own keyword processing still applies
    assert resp(squeeze=False).outputs.shape == resp.outputs.shape
    t, y = resp  # the legacy tuple interface
    np.testing.assert_array_equal(y, resp.outputs)
    cplt = resp.plot()
    assert len(cplt.lines.ravel()) > 0


def test_timeresponse_to_pandas_of_python_control(reel_loop):
    pytest.importorskip("pandas")
    df = reel_loop.to_timeresponse().to_pandas()
    np.testing.assert_array_equal(df["time"], reel_loop.time_s)
    np.testing.assert_array_equal(df["length_rate_m_s"], reel_loop.length_rate_m_s)
    assert "reel_rate_1_m_s" in df.columns and "alpha_rate_rad_s" in df.columns


# --- to_pandas -------------------------------------------------------------------------------

def test_to_pandas_is_indexed_by_time(reel_loop):
    pd = pytest.importorskip("pandas")
    r = reel_loop
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "time_s"
    np.testing.assert_array_equal(df.index.to_numpy(), r.time_s)
    cols = r.columns()
    assert list(df.columns) == [k for k in cols if k != "time_s"]
    np.testing.assert_array_equal(df["length_rate_m_s"].to_numpy(), r.length_rate_m_s)
    np.testing.assert_array_equal(df["reel_rate_cmd_2_m_s"].to_numpy(), r.extra["reel_rate_cmd_2_m_s"])
    assert list(df.reset_index().columns[:2]) == ["time_s", "theta_rad"]
    # rows are selected by time in seconds
    t_mid = r.time_s[10]
    assert df.loc[t_mid, "alpha_rad"] == r.alpha_rad[10]


def test_to_pandas_without_pandas_says_how_to_install_it(open_loop, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # makes "import pandas" fail
    with pytest.raises(ImportError, match="pip install pandas"):
        open_loop.to_pandas()

