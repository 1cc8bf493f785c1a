"""ServoDrive: velocity-controlled motor + belt + ball screw of the PREHydrA input stage."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.cases.prehydra import PREHYDRA_SERVO_DRIVE
from drake_actuators.electrical.servo_drive import ServoDrive
from tests.conformity import (check_feedthrough, constant_inputs, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

P = PREHYDRA_SERVO_DRIVE
INPUTS = {"velocity_command": 0.2, "force": -150.0}
X = [0.03, 0.15, 1e-4]


def test_ratio_mass_and_limits():
    assert P.ratio == pytest.approx(2 * 0.005 / (2 * np.pi))
    assert P.reflected_mass == pytest.approx((1.6e-5 + 5.6e-5) / P.ratio ** 2 + 0.3)
    assert P.max_force == pytest.approx(2.7 / P.ratio)
    # 8000 rpm through 80:40 and a 5 mm lead: 1.33 m/s, above the 0.892 m/s knee requirement
    assert P.max_velocity == pytest.approx(8000 / 60 * 2 * 0.005)


def test_derivatives_closed_form_and_power_balance():
    s = ServoDrive(P)
    ctx = s.CreateDefaultContext()
    ctx.SetContinuousState(X)
    fix_inputs(s, ctx, INPUTS)
    M, wc = P.reflected_mass, P.loop_frequency
    e = 0.2 - 0.15
    f_m = M * wc * (e + wc / 4 * 1e-4)
    assert abs(f_m) < P.max_force
    xd = s.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xd, [0.15, (f_m - 150.0) / M, e], rtol=1e-12)
    assert s.GetOutputPort("motor_torque").Eval(ctx)[0] == pytest.approx(f_m * P.ratio)
    assert s.GetOutputPort("motor_angular_velocity").Eval(ctx)[0] == pytest.approx(0.15 / P.ratio)
    # motor_power + force v = d/dt (M v^2 / 2)
    pm = s.GetOutputPort("motor_power").Eval(ctx)[0]
    assert pm + (-150.0) * 0.15 == pytest.approx(M * 0.15 * xd[1], rel=1e-12)


def test_torque_limit_and_anti_windup():
    s = ServoDrive(P)
    ctx = s.CreateDefaultContext()
    ctx.SetContinuousState([0.0, 0.0, 0.0])
    fix_inputs(s, ctx, {"velocity_command": 5.0, "force": 0.0})   # clamped to v_max
    assert s.GetOutputPort("motor_torque").Eval(ctx)[0] == pytest.approx(P.peak_torque)
    xd = s.EvalTimeDerivatives(ctx).CopyToVector()
    assert xd[2] == 0.0                                          # saturated: integral frozen
    assert xd[1] == pytest.approx(P.max_force / P.reflected_mass)


def _run(force, t_final, vref=0.1):
    b = DiagramBuilder()
    s = constant_inputs(b, b.AddSystem(ServoDrive(P)),
                        {"velocity_command": vref, "force": force})
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(t_final)
    return s.GetMyContextFromRoot(sim.get_context()).get_continuous_state_vector().CopyToVector()


def test_step_response_closed_form():
    """v/v_ref = (w_c s + w_c^2/4)/(s + w_c/2)^2 -> v = v_ref (1 - e^-at + a t e^-at), a = w_c/2."""
    a = P.loop_frequency / 2
    for t in (0.002, 0.005, 0.02):
        x = _run(0.0, t, vref=0.05)   # small step: the torque stays below its limit
        assert x[1] == pytest.approx(0.05 * (1 - np.exp(-a * t) + a * t * np.exp(-a * t)), rel=1e-5)


def test_constant_load_force_is_rejected():
    x = _run(-400.0, 0.1, vref=0.1)
    assert x[1] == pytest.approx(0.1, rel=1e-4)
    # the integral holds the load: M wc (wc/4) z = 400 N
    assert x[2] * P.reflected_mass * P.loop_frequency ** 2 / 4 == pytest.approx(400.0, rel=1e-3)


def test_conformity():
    s = ServoDrive(P)
    check_scalar_conversion(s, INPUTS, X)
    check_feedthrough(s, {("velocity_command", "position"): False,
                          ("force", "velocity"): False,
                          ("velocity_command", "motor_torque"): True,
                          ("force", "motor_torque"): False})
    check_linearization_fd(s, INPUTS, X, "velocity_command", "motor_torque")
    check_linearization_fd(s, INPUTS, X, "force", "velocity")


@pytest.mark.parametrize("field,value", [("rotor_inertia", 0.0), ("peak_torque", -1.0),
                                         ("velocity_bandwidth", 0.0), ("lead", float("nan")),
                                         ("piston_mass", -0.1)])
def test_bad_parameters_name_the_field(field, value):
    import dataclasses
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P, **{field: value})
