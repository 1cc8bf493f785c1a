import numpy as np
import pytest

from diagrams.cases import arm_safety as case
from drake_actuators.mechanical.arm_joint import (ArmJoint, ArmJointParams, CEADrive,
                                                  GearedMotorParams, SEADrive)
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)


def test_inertia_eq4_eq7_and_dynamics_eq1():
    m = case.JOINT1_MOTOR.replace(motor_inertia=1e-4)
    p = case.JOINT1.replace(actuator_inertia=m.reflected_inertia)
    assert p.arm_inertia == pytest.approx(4.75 + 3 * 0.85 ** 2)
    assert p.total_inertia == pytest.approx(4.75 + 3 * 0.85 ** 2 + 1e-4 * 100 ** 2)
    j = ArmJoint(p)
    c = j.CreateDefaultContext()
    assert c.get_continuous_state_vector().CopyToVector() == pytest.approx([1.257, 0.0])
    c.SetContinuousState([1.4, 0.3])
    fix_inputs(j, c, {"actuator_torque": 50.0, "contact_torque": -20.0})
    assert j.EvalTimeDerivatives(c).CopyToVector() == pytest.approx([0.3, 30 / p.total_inertia])
    assert j.GetOutputPort("end_effector_position").Eval(c)[0] == pytest.approx(0.85 * np.cos(1.4))
    assert j.GetOutputPort("end_effector_velocity").Eval(c)[0] == pytest.approx(
        -0.85 * np.sin(1.4) * 0.3)
    check_scalar_conversion(j, {"actuator_torque": 50.0, "contact_torque": -20.0}, x=[1.4, 0.3])
    check_feedthrough(j, {("actuator_torque", "angle"): False,
                          ("contact_torque", "end_effector_position"): False})


def test_cea_drive_eq3_eq5():
    m = case.JOINT1_MOTOR
    d = CEADrive(m)
    c = d.CreateDefaultContext()
    fix_inputs(d, c, {"motor_torque": 1.0, "angular_velocity": 2.0})
    f = 0.165 + 0.004 * 200
    assert d.GetOutputPort("torque").Eval(c)[0] == pytest.approx(100 * (1.0 - f))
    assert d.GetOutputPort("loss_power").Eval(c)[0] == pytest.approx(f * 200) and f * 200 > 0
    fix_inputs(d, c, {"motor_torque": 0.1, "angular_velocity": 0.0})   # stuck: eq. (5) case 3
    assert d.GetOutputPort("torque").Eval(c)[0] == 0.0
    fix_inputs(d, c, {"motor_torque": 1.0, "angular_velocity": 0.0})   # breaks away
    assert d.GetOutputPort("torque").Eval(c)[0] == pytest.approx(100 * (1 - 0.165))
    check_scalar_conversion(d, {"motor_torque": 1.0, "angular_velocity": 2.0})


def test_cea_drive_holds_against_the_load_torque():
    """With ``load_torque`` connected the stuck case of eq. (5) balances the motor torque plus
    the reflected load: a joint pressed against a head with 1.5 N m on the motor stays held
    (joint torque = -load) when the net driving torque is below tau_C1, and slips with the
    Coulomb torque against the net torque's direction otherwise."""
    m = case.JOINT1_MOTOR
    d = CEADrive(m)
    c = d.CreateDefaultContext()
    fix_inputs(d, c, {"motor_torque": 1.5, "angular_velocity": 0.0, "load_torque": -140.0})
    assert d.GetOutputPort("friction_torque").Eval(c)[0] == pytest.approx(1.5 - 1.4)
    assert d.GetOutputPort("torque").Eval(c)[0] == pytest.approx(140.0)     # = -load: held
    fix_inputs(d, c, {"motor_torque": 1.5, "angular_velocity": 0.0, "load_torque": -100.0})
    assert d.GetOutputPort("friction_torque").Eval(c)[0] == pytest.approx(0.165)
    # unconnected: the literal eq. (5), the motor torque alone is the driving torque
    c2 = d.CreateDefaultContext()
    fix_inputs(d, c2, {"motor_torque": 1.5, "angular_velocity": 0.0})
    assert d.GetOutputPort("friction_torque").Eval(c2)[0] == pytest.approx(0.165)
    check_scalar_conversion(d, {"motor_torque": 1.5, "angular_velocity": 0.0,
                                "load_torque": -140.0})


def test_sea_drive_eq8_eq9_and_linearization():
    m = case.JOINT1_MOTOR
    s = SEADrive(m, initial_angle=0.5)
    c = s.CreateDefaultContext()
    assert c.get_continuous_state_vector().CopyToVector() == pytest.approx([50.0, 0.0])
    c.SetContinuousState([50.2, 10.0])
    fix_inputs(s, c, {"motor_torque": 1.2, "angle": 0.5})
    ta = 20e3 * (50.2 / 100 - 0.5)
    assert s.GetOutputPort("torque").Eval(c)[0] == pytest.approx(ta)
    acc = (1.2 - (0.165 + 0.004 * 10) - ta / 100) / m.motor_inertia
    assert s.EvalTimeDerivatives(c).CopyToVector() == pytest.approx([10.0, acc])
    check_scalar_conversion(s, {"motor_torque": 1.2, "angle": 0.5}, x=[50.2, 10.0])
    check_feedthrough(s, {("angle", "torque"): True, ("motor_torque", "torque"): False})
    lin = check_linearization_fd(s, {"motor_torque": 1.2, "angle": 0.5}, [50.2, 10.0],
                                 "angle", "torque")
    assert lin.D()[0, 0] == pytest.approx(-20e3)


def test_contact_lever_is_r_cross_f():
    from drake_actuators.mechanical.arm_joint import ContactLever
    from tests.conformity import check_scalar_conversion
    lev = ContactLever(0.85)
    ctx = lev.CreateDefaultContext()
    lev.GetInputPort("force").FixValue(ctx, [100.0])
    lev.GetInputPort("angle").FixValue(ctx, [1.4])
    # r = L (cos, sin), F = (100, 0): tau_z = r_x F_y - r_y F_x = -L sin(1.4) 100
    assert lev.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(-0.85 * np.sin(1.4) * 100.0)
    check_scalar_conversion(lev, {"force": [100.0], "angle": [1.4]})
    with pytest.raises(ValueError, match="length"):
        ContactLever(-1.0)


def test_end_effector_is_mirrored_on_the_far_side_of_the_base():
    # the x-only contact must not meet the head at -theta_head (see the module docstring)
    j = ArmJoint(case.JOINT1)
    c = j.CreateDefaultContext()
    L, w = 0.85, 0.7

    def x_at(q):
        c.SetContinuousState([q, w])
        return (j.GetOutputPort("end_effector_position").Eval(c)[0],
                j.GetOutputPort("end_effector_velocity").Eval(c)[0])

    for q in (-1.49, -0.3, -3.0):
        assert x_at(q)[0] >= L
        assert x_at(q)[0] == pytest.approx(L * (2.0 - np.cos(q)))
    assert x_at(1e-9)[0] == pytest.approx(x_at(-1e-9)[0], abs=1e-12)     # continuous at 0
    for q in (-0.8, 0.8):                          # the velocity is the derivative of x
        h = 1e-6
        fd = (x_at(q + h)[0] - x_at(q - h)[0]) / (2 * h) * w
        assert x_at(q)[1] == pytest.approx(fd, rel=1e-6)
    check_scalar_conversion(j, {"actuator_torque": 0.0, "contact_torque": 0.0}, x=[-0.5, 0.3])
