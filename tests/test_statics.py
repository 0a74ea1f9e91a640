import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.linear.equilibria import equilibria, equilibrium, mode_names


def test_taut_equilibrium_paper_cases():
    # Paper, Results: 3 m Omega^2 L shared by the tethers; symmetric offsets share it equally
    for name in ("paper-1km-two", "paper-100km-two"):
        s = tc.case(name)
        eq = equilibrium(s, "taut")
        assert eq.exists and eq.reason is None and eq.taut == (True, True)
        assert eq.alpha_rad == 0.0 and eq.gamma_rad == 0.0
        t1, t2 = eq.tensions_n
        assert t1 == pytest.approx(t2, rel=1e-12)
        # vertical balance: sum T_j L / L_j = 3 m Omega^2 L (tethers lean by c / L)
        L = eq.length_m
        lj = math.hypot(L, 5.0)
        assert (t1 + t2) * L / lj == pytest.approx(
            3 * 150 * 1.18e-3**2 * L, rel=64 * np.finfo(float).eps / min(eq.strains))
        assert eq.residual < 1e-10


def test_one_slack_does_not_exist_for_equal_lengths():
    # hanging from tether 1 alone (5 m forward), tether 2 (10 m aft, same length) is longer by
    # ~ s^2 / 2L = 50 mm plus tether 1's 16 mm of stretch: it would be taut, not slack
    eq = equilibrium(tc.case("paper-1km-two"), "slack-1")
    assert not eq.exists
    assert "tether 2 would be stretched by 66 mm" in eq.reason
    assert eq.taut == (True, False)


def test_one_slack_exists_with_a_longer_tether():
    s = tc.load_case("paper-1km-two", ["tether.2.length_m=1000.2"])
    eq = {e.name: e for e in equilibria(s)}
    assert eq["slack-1"].exists
    # straight below attachment point 1: alpha = -atan(c / L)
    assert eq["slack-1"].alpha_rad == pytest.approx(-math.asin(5.0 / eq["slack-1"].length_m), rel=1e-9)
    assert eq["slack-1"].tensions_n[1] == 0.0
    assert not eq["taut"].exists and "tether 2 would be compressed" in eq["taut"].reason
    assert not eq["slack-2"].exists


def test_bad_mode_names():
    s = tc.case("paper-1km-two")
    assert mode_names(s) == ["taut", "slack-1", "slack-2"]
    for bad in ("slack-3", "slack-0", "loose", "slack-"):
        with pytest.raises(ConfigurationError, match="equilibrium mode must be one of"):
            equilibrium(s, bad)
