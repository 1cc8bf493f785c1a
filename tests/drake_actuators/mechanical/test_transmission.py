import numpy as np
import pytest
from pydrake.symbolic import Variable

from diagrams.cases import leal_junior_2016 as leal
from drake_actuators.mechanical.transmission import (RotaryToLinearParams,
                                                     RotaryToLinearTransmission, reflected_damping,
                                                     reflected_inertia)
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

P = RotaryToLinearParams(gear_ratio=0.2, lead=0.003, efficiency=0.9)
R = 0.2 * 0.003 / (2 * np.pi)


def _eval(sys, inputs):
    ctx = fix_inputs(sys, sys.CreateDefaultContext(), inputs)
    return {sys.get_output_port(i).get_name(): sys.get_output_port(i).Eval(ctx)[0]
            for i in range(sys.num_output_ports())}


def test_ports_and_ratio():
    s = RotaryToLinearTransmission(P)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == \
        ["angle", "angular_velocity", "force"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == \
        ["position", "velocity", "torque", "loss_power"]
    assert all(s.get_output_port(i).size() == 1 for i in range(4))
    assert P.ratio == pytest.approx(R, rel=1e-15)
    assert s.ratio == P.ratio
    assert s.CreateDefaultContext().num_total_states() == 0
    # Table 1 of the paper: n = 0.001 (the case's literal reading), p = 0.003 m; adopted n = 1
    n = leal.ESEA_ASSUMPTIONS["gear_ratio"]["alternatives"]["literal"]["value"]
    literal = leal.LEAL_JUNIOR_2016_ESEA_TRANSMISSION.replace(gear_ratio=n)
    assert literal.ratio == pytest.approx(0.001 * 0.003 / (2 * np.pi))
    assert leal.LEAL_JUNIOR_2016_ESEA_TRANSMISSION.ratio == pytest.approx(0.003 / (2 * np.pi))


def test_kinematics():
    s = RotaryToLinearTransmission(P)
    y = _eval(s, {"angle": 12.0, "angular_velocity": -300.0, "force": 50.0})
    assert y["position"] == pytest.approx(R * 12.0, rel=1e-15)
    assert y["velocity"] == pytest.approx(R * -300.0, rel=1e-15)
    # one motor revolution moves the nut by n p
    y = _eval(s, {"angle": 2 * np.pi, "angular_velocity": 0.0, "force": 0.0})
    assert y["position"] == pytest.approx(0.2 * 0.003, rel=1e-15)


@pytest.mark.parametrize("w,f", [(300.0, 50.0), (300.0, -50.0), (-300.0, 50.0), (-300.0, -50.0)])
def test_torque_branches_and_power_balance(w, f):
    s = RotaryToLinearTransmission(P)
    y = _eval(s, {"angle": 0.0, "angular_velocity": w, "force": f})
    v = R * w
    if f * v > 0:   # the load drives the motor: it receives less torque
        assert y["torque"] == pytest.approx(R * f * 0.9, rel=1e-14)
    else:           # the motor drives the load: it must supply more torque
        assert y["torque"] == pytest.approx(R * f / 0.9, rel=1e-14)
    motor_power = -y["torque"] * w      # power the motor delivers into the transmission
    load_power = -f * v                 # power the nut delivers to the load
    assert y["loss_power"] >= 0
    assert motor_power == pytest.approx(load_power + y["loss_power"], rel=1e-13)
    # loss is (1 - eta) of the power entering the transmission (from the load or from the motor)
    p_in = f * v if f * v > 0 else motor_power
    assert p_in > 0
    assert y["loss_power"] == pytest.approx((1 - 0.9) * p_in, rel=1e-12)


def test_lossless_torque_exact():
    s = RotaryToLinearTransmission(RotaryToLinearParams(gear_ratio=0.5, lead=0.01))
    r = 0.5 * 0.01 / (2 * np.pi)
    for w, f in [(10.0, 7.0), (10.0, -7.0), (0.0, 3.0)]:
        y = _eval(s, {"angle": 1.0, "angular_velocity": w, "force": f})
        assert y["torque"] == r * f
        assert y["loss_power"] == pytest.approx(0.0, abs=1e-15)


def test_symbolic_torque_is_piecewise():
    s = RotaryToLinearTransmission(P).ToSymbolic()
    ctx = s.CreateDefaultContext()
    w, f = Variable("w"), Variable("f")
    s.GetInputPort("angle").FixValue(ctx, [0.0])
    s.GetInputPort("angular_velocity").FixValue(ctx, [w])
    s.GetInputPort("force").FixValue(ctx, [f])
    tau = s.GetOutputPort("torque").Eval(ctx)[0]
    assert tau.Evaluate({w: 2.0, f: 3.0}) == pytest.approx(R * 3.0 * 0.9, rel=1e-14)
    assert tau.Evaluate({w: -2.0, f: 3.0}) == pytest.approx(R * 3.0 / 0.9, rel=1e-14)


def test_feedthrough():
    s = RotaryToLinearTransmission(P)
    check_feedthrough(s, {
        ("angle", "position"): True, ("force", "torque"): True, ("force", "position"): False,
        ("angular_velocity", "velocity"): True, ("angle", "velocity"): False,
        ("force", "velocity"): False, ("angle", "torque"): False, ("angular_velocity", "position"): False,
        ("force", "loss_power"): True, ("angle", "loss_power"): False})
    lossless = RotaryToLinearTransmission(RotaryToLinearParams(gear_ratio=0.2, lead=0.003))
    check_feedthrough(lossless, {("force", "torque"): True, ("angle", "torque"): False,
                                 ("angular_velocity", "torque"): False})
    check_feedthrough(s, {("angular_velocity", "torque"): True})


@pytest.mark.parametrize("eta", [1.0, 0.85])
def test_conversion_and_linearization(eta):
    s = RotaryToLinearTransmission(RotaryToLinearParams(gear_ratio=0.2, lead=0.003, efficiency=eta))
    inputs = {"angle": 3.0, "angular_velocity": 250.0, "force": -40.0}
    check_scalar_conversion(s, inputs)
    lin = check_linearization_fd(s, inputs, None, "force", "torque")
    assert lin.D()[0, 0] == pytest.approx(R / eta, rel=1e-12)   # motor drives (f v < 0)
    lin = check_linearization_fd(s, inputs, None, "angle", "position")
    assert lin.D()[0, 0] == pytest.approx(R, rel=1e-12)
    lin = check_linearization_fd(s, inputs, None, "angular_velocity", "loss_power")
    assert lin.D()[0, 0] == pytest.approx(-40.0 * R * (1 - 1 / eta), rel=1e-9, abs=1e-15)


def test_reflected_inertia_eq3():
    Jm, Jg, Jb, n, p, m = 8.3e-5, 9.1e-6, 2.4e-6, 0.0625, 0.003, 0.35
    r = n * p / (2 * np.pi)
    assert reflected_inertia(Jm, Jg, Jb, n, p, m) == pytest.approx(
        Jm + Jg + n ** 2 * Jb + r ** 2 * m, rel=1e-15)
    # a rigid carriage of mass m on the nut reflects as m r^2: kinetic energies agree
    w = 100.0
    assert 0.5 * (reflected_inertia(0, 0, 0, n, p, m)) * w ** 2 == pytest.approx(
        0.5 * m * (r * w) ** 2, rel=1e-14)
    assert reflected_inertia(Jm, 0.0, 0.0, 1.0, 1.0, 0.0) == Jm


def test_reflected_damping_eq4():
    Cm, Cg, Cb, C, n, p = 1e-5, 2e-5, 3e-6, 0.8, 0.0625, 0.003
    r = n * p / (2 * np.pi)
    assert reflected_damping(Cm, Cg, Cb, C, n, p) == pytest.approx(
        Cm + Cg + n ** 2 * Cb + C * r ** 2, rel=1e-15)
    # dissipated power is the same on both sides of the transmission
    w = 100.0
    assert reflected_damping(0, 0, 0, C, n, p) * w ** 2 == pytest.approx(C * (r * w) ** 2, rel=1e-14)


@pytest.mark.parametrize("field,value", [("gear_ratio", 0.0), ("gear_ratio", -0.5),
                                         ("lead", 0.0), ("lead", float("nan")),
                                         ("efficiency", 0.0), ("efficiency", 1.01),
                                         ("efficiency", -0.5)])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(gear_ratio=0.1, lead=0.003, efficiency=0.9)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        RotaryToLinearParams(**kwargs)


@pytest.mark.parametrize("index,name", [(0, "rotor_inertia"), (1, "gear_inertia"), (2, "screw_inertia"),
                                        (3, "gear_ratio"), (4, "lead"), (5, "mass")])
def test_reflected_inertia_rejects_bad_args(index, name):
    args = [1e-5, 1e-6, 1e-6, 0.1, 0.003, 0.3]
    args[index] = -1.0
    with pytest.raises(ValueError, match=name):
        reflected_inertia(*args)


@pytest.mark.parametrize("index,name", [(0, "rotor_damping"), (1, "gear_damping"), (2, "screw_damping"),
                                        (3, "carriage_damping"), (4, "gear_ratio"), (5, "lead")])
def test_reflected_damping_rejects_bad_args(index, name):
    args = [1e-5, 1e-6, 1e-6, 0.8, 0.1, 0.003]
    args[index] = float("nan") if index % 2 else -1.0
    with pytest.raises(ValueError, match=name):
        reflected_damping(*args)
