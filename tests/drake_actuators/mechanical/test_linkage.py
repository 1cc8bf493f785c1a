"""Knee geometry (moment arm of Sec. IV-A), KneeLinkage and the set-up's pendulum."""

import dataclasses

import numpy as np
import pytest

from diagrams.cases.prehydra import (KNEE_OFFSET, PREHYDRA_INITIAL_ANGLE, PREHYDRA_KNEE,
                                     PREHYDRA_PENDULUM)
from drake_actuators.mechanical.linkage import (KneeLinkage, actuator_extension,
                                                angle_from_extension, geometry_from_range,
                                                gravity_torque, moment_arm)
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

K = PREHYDRA_KNEE


def test_moment_arm_equation_and_range():
    h, d = 0.25, 0.06
    th = -0.3
    want = np.sqrt(h * h + d * d) * np.sin(np.arctan(d / h) + (20 * np.pi / 180 - th) / 2)
    assert moment_arm(K, th) == pytest.approx(want, rel=1e-14)
    knee = np.linspace(0, 65, 66) * np.pi / 180
    r = moment_arm(K, KNEE_OFFSET - knee)
    assert r.min() == pytest.approx(0.060, abs=1e-9)
    assert r.max() == pytest.approx(0.185, abs=5e-4)
    assert np.all(np.diff(r) > 0)
    assert geometry_from_range(0.06, 0.185, 65 * np.pi / 180) == pytest.approx((0.25013, 0.06), abs=1e-5)


def test_extension_is_the_antiderivative_of_the_arm():
    assert actuator_extension(K, PREHYDRA_INITIAL_ANGLE) == 0.0
    for th in (-0.6, -0.28, 0.0, 0.17):
        h = 1e-6
        dx = (actuator_extension(K, th + h) - actuator_extension(K, th - h)) / (2 * h)
        assert dx == pytest.approx(moment_arm(K, th), rel=1e-8)
        assert angle_from_extension(K, actuator_extension(K, th)) == pytest.approx(th, abs=1e-10)
    # the 70 deg swing of Sec. VI-B needs 125 mm of the 152 mm cylinder stroke
    assert 0.11 < actuator_extension(K, 0.175) < 0.1524


def test_weight_of_the_pendulum_on_the_actuator():
    """Sec. VI-A: -57.2 N measured at -43.8 deg; the assumed geometry gives -59.1 N (3 %)."""
    # the actuator force balancing gravity: r F = -tau_g
    f = -gravity_torque(PREHYDRA_PENDULUM, PREHYDRA_INITIAL_ANGLE) / moment_arm(K, PREHYDRA_INITIAL_ANGLE)
    assert f == pytest.approx(-57.2, rel=0.05)


def test_linkage_is_power_consistent_and_constant_arm_mode():
    s = KneeLinkage(K)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"angle": -0.2, "angular_velocity": 1.5,
                                                   "force": 120.0})
    r = moment_arm(K, -0.2)
    assert s.GetOutputPort("moment_arm").Eval(ctx)[0] == pytest.approx(r)
    tau = s.GetOutputPort("torque").Eval(ctx)[0]
    v = s.GetOutputPort("velocity").Eval(ctx)[0]
    assert tau * 1.5 == pytest.approx(120.0 * v, rel=1e-14)
    c = KneeLinkage(K.with_constant_arm(0.11))
    ctx = fix_inputs(c, c.CreateDefaultContext(), {"angle": -0.2, "angular_velocity": 1.5,
                                                   "force": 120.0})
    assert c.GetOutputPort("position").Eval(ctx)[0] == pytest.approx(0.11 * (-0.2 - PREHYDRA_INITIAL_ANGLE))
    assert c.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(0.11 * 120.0)


def test_pendulum_parameters():
    p = PREHYDRA_PENDULUM
    assert (p.mass, p.length, p.effective_inertia) == (4.0, 0.4, 0.48)
    # gravity eigenfrequency sqrt(m g l / J): the 0.9 Hz anti-resonance of the force plant
    assert np.sqrt(p.gravity_gain / p.effective_inertia) / (2 * np.pi) == pytest.approx(0.910, abs=1e-3)


def test_conformity():
    s = KneeLinkage(K)
    inputs = {"angle": -0.3, "angular_velocity": 0.7, "force": -40.0}
    check_scalar_conversion(s, inputs)
    check_feedthrough(s, {("force", "position"): False, ("angle", "position"): True,
                          ("force", "torque"): True, ("angular_velocity", "torque"): False})
    check_linearization_fd(s, inputs, None, "angle", "torque")
    check_linearization_fd(s, inputs, None, "angle", "position")


@pytest.mark.parametrize("field,value", [("h_knee", 0.0), ("d_knee", -0.1),
                                         ("constant_moment_arm", 0.0), ("offset", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(K, **{field: value})
