"""design_lqr against python-control's lqr/dlqr on the same model."""

from __future__ import annotations

import control
import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError


def _out_of_plane():
    # tether 1 moved 3 m out of the orbital plane: roll is then controllable and every mode of
    # the tension model can be moved, so python-control's solvers apply to the whole model
    return tc.load_case("paper-1km-two", ["tether.1.attachment_m=[3.0, 0.0, 5.0]"])


def _weights(n):
    return np.diag(np.linspace(1.0, 2.0, n)), np.eye(2) * 0.5


@pytest.mark.parametrize("units", ["si", "nondimensional"])
@pytest.mark.parametrize("period", [0.0, 2.0])
def test_equals_python_control_where_every_mode_is_controllable(units, period):
    s = _out_of_plane()
    plant = tc.linearize(s, tc.equilibrium(s), inputs="tension", units=units)
    Q, R = _weights(plant.nstates)
    if units == "si":  # weights of a sensible size in SI: Bryson-like, per state
        sx = np.array([1.0, 1.0, 1e3, 1e-3, 1e-3, 1.0])
        Q, R = np.diag(1.0 / sx**2), np.eye(2)
    d = tc.design_lqr(s, Q, R, inputs="tension", units=units, sample_period_s=period)
    assert d.uncontrollable.size == 0
    if period:
        dt = period if units == "si" else s.scaling.theta(period)
        pd = control.c2d(plant, dt, "zoh")
        K, _, E = control.dlqr(pd.A, pd.B, Q, R)
    else:
        K, _, E = control.lqr(plant.A, plant.B, Q, R)
    np.testing.assert_allclose(d.K, K, rtol=1e-6, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(np.sort_complex(d.eigenvalues), np.sort_complex(E), rtol=1e-6,
                               atol=1e-9)


def test_in_plane_roll_is_reported_not_solved_into_a_bad_gain():
    s = tc.case("paper-1km-two")
    plant = tc.linearize(s, tc.equilibrium(s), inputs="reel-rate")
    Q, R = _weights(plant.nstates)
    d = tc.design_lqr(s, Q, R, inputs="reel-rate", units="nondimensional", sample_period_s=1.0)
    # roll: the pair at 2 orbital rates, left where it is
    np.testing.assert_allclose(np.sort(np.abs(d.uncontrollable.imag)), [2.0, 2.0], rtol=1e-6)
    assert d.riccati_residual < 1e-9
    # the closed loop keeps the roll pair on the unit circle and moves everything else inside
    mags = np.sort(np.abs(d.eigenvalues))
    assert mags[-1] == pytest.approx(1.0, abs=1e-9) and mags[-3] < 1.0
    # python-control's dlqr on the whole model returns a gain without complaint (what the docs'
    # "Control design" page says), but its Riccati equation is not solved at the scale of Q, and
    # its cost matrix is huge: the undamped uncontrollable pair has no stabilizing solution. If a
    # later python-control refuses instead, this fails, and that page must say so.
    pd = control.c2d(plant, s.scaling.theta(1.0), "zoh")
    K, S, _ = control.dlqr(pd.A, pd.B, Q, R)
    A, B = np.asarray(pd.A), np.asarray(pd.B)
    G = R + B.T @ S @ B
    res = A.T @ S @ A - S - A.T @ S @ B @ np.linalg.solve(G, B.T @ S @ A) + Q
    assert np.linalg.norm(res) > 0.1 * np.linalg.norm(Q)
    assert np.linalg.norm(S) > 1e6 * np.linalg.norm(Q)


def test_the_shipped_lqrs_use_it():
    s = tc.case("paper-100km-two")
    law = tc.bind_design(tc.load_design("lqr-tension"), s)
    plant = law.plant
    # Bryson's rule from the design file (see tethercontrol.design.laws)
    p = law.design.params
    ell = law.x_eq[2]
    Q = np.diag(1.0 / np.array([p["max_alpha_rad"], p["max_gamma_rad"],
                                p["max_length_fraction"] * ell, p["max_alpha_dtheta"],
                                p["max_gamma_dtheta"], p["max_length_rate_fraction"] * ell]) ** 2)
    R = np.eye(2) / (p["max_tension_fraction"] * law.lam_eq.sum()) ** 2
    d = tc.design_lqr(s, Q, R, inputs="tension", units="nondimensional", sample_period_s=1.0)
    np.testing.assert_allclose(law.gain, d.K, rtol=1e-12, atol=1e-12 * np.abs(d.K).max())
    assert plant.nstates == 6


@pytest.mark.parametrize("kw, fragment", [
    (dict(Q=np.eye(3)), "Q must be 8 x 8"),
    (dict(R=-np.eye(2)), "R must be positive definite"),
    (dict(Q=-np.eye(8)), "Q must be positive semidefinite"),
    (dict(inputs="winch"), "inputs must be"),
    (dict(units="imperial"), "units must be"),
    (dict(sample_period_s=-1.0), "sample_period_s must be"),
    (dict(Q=np.full((8, 8), np.nan)), "non-finite"),
])
def test_bad_arguments(kw, fragment):
    args = dict(Q=np.eye(8), R=np.eye(2), inputs="reel-rate", units="nondimensional",
                sample_period_s=1.0)
    args.update(kw)
    with pytest.raises(ConfigurationError, match=fragment):
        tc.design_lqr(tc.case("paper-1km-two"), **args)
