import numpy as np
import pytest

from diagrams.cases import arm_safety as case
from drake_actuators.human.head import (ConstrainedHead, CoveringParams, HeadParams,
                                        UnconstrainedHead, covering_contact)
from tests.conformity import check_feedthrough, check_scalar_conversion, fix_inputs

H = case.HEAD.replace(position=0.1)
C = CoveringParams(stiffness=15e3, thickness=0.01, min_thickness=0.0025)


def test_constrained_closed_form_eq22():
    s = ConstrainedHead(H)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"position": 0.099})
    assert s.GetOutputPort("force").Eval(ctx)[0] == pytest.approx(150e3 * 0.001)
    assert s.GetOutputPort("stored_energy").Eval(ctx)[0] == pytest.approx(0.5 * 150e3 * 1e-6)


def test_head_never_pulls():
    for cov in (None, C, C.replace(stiffness=0.0)):
        for x in np.linspace(0.05, 0.2, 301):
            assert covering_contact(x, 0.1, 150e3, cov)["force"] >= 0.0
        assert covering_contact(0.2, 0.1, 150e3, cov)["force"] == 0.0


def test_covering_series_stiffness_eq24_and_bottoming_eq25_26():
    ks = 150e3 * 15e3 / (150e3 + 15e3)
    f = covering_contact(0.1 + 0.01 - 0.002, 0.1, 150e3, C)["force"]
    assert f == pytest.approx(ks * 0.002)
    # bottomed out: F = K_head (delta - (d_foam - d_min))
    delta = 0.02
    f = covering_contact(0.11 - delta, 0.1, 150e3, C)["force"]
    assert f == pytest.approx(150e3 * (delta - 0.0075))


def test_covering_force_continuous_at_bottoming_out():
    # bottoming happens at delta* = (d_foam - d_min)(K_f/K_h + 1)
    d_star = 0.0075 * (15e3 / 150e3 + 1)
    eps = 1e-10
    lo = covering_contact(0.11 - (d_star - eps), 0.1, 150e3, C)["force"]
    hi = covering_contact(0.11 - (d_star + eps), 0.1, 150e3, C)["force"]
    assert abs(hi - lo) < 150e3 * 3 * eps
    # slope jumps from K_sum to K_head there
    ks = 150e3 * 15e3 / 165e3
    assert lo == pytest.approx(ks * d_star)


def test_unconstrained_eq27_and_energy():
    s = UnconstrainedHead(H, C)
    ctx = s.CreateDefaultContext()
    ctx.SetContinuousState([0.1005, -0.2])
    fix_inputs(s, ctx, {"position": 0.105})
    F = covering_contact(0.105, 0.1005, 150e3, C)["force"]
    a = (-F + 5e3 * (0.1 - 0.1005) - 130e3 * (-0.2)) / 4.4
    assert s.EvalTimeDerivatives(ctx).CopyToVector() == pytest.approx([-0.2, a])
    assert s.GetOutputPort("loss_power").Eval(ctx)[0] == pytest.approx(130e3 * 0.04)
    check_scalar_conversion(s, {"position": 0.105}, x=[0.1005, -0.2])
    check_feedthrough(s, {("position", "force"): True, ("position", "head_position"): False})


def test_bad_params():
    with pytest.raises(ValueError, match="min_thickness"):
        CoveringParams(stiffness=15e3, thickness=0.01, min_thickness=0.02)
    with pytest.raises(ValueError, match="stiffness"):
        HeadParams(stiffness=0.0, mass=4.4)
