import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_actuators.mechanical.contact import ContactParams, RotaryContact, contact_law
from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

H, C = 1.2e4, 2.0
P = ContactParams(stiffness=H, damping=C)
OUT = ["torque", "environment_torque", "penetration", "in_contact", "stored_energy", "loss_power"]
QW = 0.1


def _eval(params, q, w, qw=QW):
    s = RotaryContact(params)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"angle": q, "angular_velocity": w,
                                                   "surface_angle": qw})
    return {n: s.GetOutputPort(n).Eval(ctx)[0] for n in OUT}


def test_ports_in_order():
    s = RotaryContact(P)
    assert [s.get_input_port(i).get_name() for i in range(3)] == \
        ["angle", "angular_velocity", "surface_angle"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == OUT
    assert s.CreateDefaultContext().num_total_states() == 0


@pytest.mark.parametrize("q,w", [(0.101, 0.5), (0.101, -0.5), (0.1005, 3.0)])
def test_pushing_closed_form(q, w):
    y = _eval(P, q, w)
    pen = q - QW
    f = H * pen + C * w
    assert f > 0
    assert y["environment_torque"] == pytest.approx(f, rel=1e-12)
    assert y["torque"] == pytest.approx(-f, rel=1e-12)
    assert y["penetration"] == pytest.approx(pen, rel=1e-12)
    assert y["in_contact"] == 1.0
    assert y["stored_energy"] == pytest.approx(0.5 * H * pen ** 2, rel=1e-12)
    assert y["loss_power"] == pytest.approx(C * w ** 2, rel=1e-12)


def test_apart_is_zero():
    y = _eval(P, 0.09, 5.0)       # 0.01 rad short of the surface, approaching fast
    assert y == {n: 0.0 for n in OUT}


def test_no_pulling_when_withdrawing_fast():
    q, w = 0.1001, -1.0           # penetrated by 1e-4 rad, but h pen + c w = 1.2 - 2 < 0
    y = _eval(P, q, w)
    assert y["environment_torque"] == 0.0 and y["torque"] == 0.0 and y["in_contact"] == 0.0
    pen = q - QW
    assert y["penetration"] == pytest.approx(pen, rel=1e-12)
    assert y["stored_energy"] == pytest.approx(0.5 * H * pen ** 2, rel=1e-12)
    assert y["loss_power"] == pytest.approx(-H * pen * w, rel=1e-12)
    assert y["loss_power"] > 0


@pytest.mark.parametrize("q,w", [(0.101, 0.5), (0.101, -0.5), (0.1001, -1.0), (0.09, 1.0),
                                 (0.1003, -0.2)])
def test_instantaneous_power_balance(q, w):
    """f w = d/dt(h pen^2/2) + loss for a fixed surface, in every regime."""
    y = _eval(P, q, w)
    dE = H * max(q - QW, 0.0) * w
    assert y["environment_torque"] * w == pytest.approx(dE + y["loss_power"], rel=1e-12, abs=1e-15)
    assert y["loss_power"] >= 0


def test_law_function_matches_system():
    for pen, w in [(0.001, 0.5), (0.0001, -1.0), (-0.01, 1.0)]:
        law = contact_law(P, pen, w)
        y = _eval(P, QW + pen, w)
        for key, port in [("force", "environment_torque"), ("in_contact", "in_contact"),
                          ("penetration", "penetration"), ("stored_energy", "stored_energy"),
                          ("loss_power", "loss_power")]:
            assert law[key] == pytest.approx(y[port], rel=1e-12, abs=1e-15)


def _bounce(params, J, w0, t_final=0.05):
    b = DiagramBuilder()
    body = b.AddSystem(RotaryInertia(RotaryInertiaParams(inertia=J)))
    cont = b.AddSystem(RotaryContact(params))
    qw = b.AddSystem(ConstantVectorSource([QW]))
    b.Connect(body.GetOutputPort("angle"), cont.GetInputPort("angle"))
    b.Connect(body.GetOutputPort("angular_velocity"), cont.GetInputPort("angular_velocity"))
    b.Connect(qw.get_output_port(), cont.GetInputPort("surface_angle"))
    b.Connect(cont.GetOutputPort("torque"), body.GetInputPort("torque"))
    logs = {n: LogVectorOutput(cont.GetOutputPort(n), b, publish_period=2e-6)
            for n in ["in_contact", "loss_power", "environment_torque"]}
    logs["w"] = LogVectorOutput(body.GetOutputPort("angular_velocity"), b, publish_period=2e-6)
    d = b.Build()
    sim = Simulator(d)
    ctx = body.GetMyContextFromRoot(sim.get_mutable_context())
    ctx.SetContinuousState([QW - 0.002, w0])    # hits the surface at t = 0.002 / w0
    integ = sim.get_mutable_integrator()
    integ.set_target_accuracy(1e-9)
    integ.request_initial_step_size_target(1e-6)
    integ.set_maximum_step_size(2e-6)
    sim.AdvanceTo(t_final)
    out = {n: lg.FindLog(sim.get_context()) for n, lg in logs.items()}
    return body, ctx, out


def test_elastic_bounce_restitution_and_duration():
    """c = 0: a rigid inertia rebounds with -w0 after pi sqrt(J/h) of contact."""
    J, w0 = 10.6e-3, 0.5
    body, ctx, log = _bounce(ContactParams(stiffness=H), J, w0, t_final=0.01)
    assert body.GetOutputPort("angular_velocity").Eval(ctx)[0] == pytest.approx(-w0, rel=1e-5)
    t, flag = log["in_contact"].sample_times(), log["in_contact"].data()[0]
    duration = (flag > 0.5).sum() * (t[1] - t[0])
    assert duration == pytest.approx(np.pi * np.sqrt(J / H), abs=5e-6)
    fmax = log["environment_torque"].data()[0].max()
    assert fmax == pytest.approx(w0 * np.sqrt(H * J), rel=1e-3)   # J w0^2/2 = f^2/(2h)


def test_damped_bounce_energy_balance():
    J, w0 = 10.6e-3, 0.5
    body, ctx, log = _bounce(P, J, w0, t_final=0.01)
    w1 = body.GetOutputPort("angular_velocity").Eval(ctx)[0]
    t, loss = log["loss_power"].sample_times(), log["loss_power"].data()[0]
    e_loss = np.trapezoid(loss, t)
    assert w1 < 0 and abs(w1) < w0
    assert 0.5 * J * w0 ** 2 == pytest.approx(0.5 * J * w1 ** 2 + e_loss, rel=1e-3)
    assert np.all(log["environment_torque"].data()[0] >= 0)      # never pulls


def test_conversion_feedthrough_linearization():
    s = RotaryContact(P)
    inputs = {"angle": QW + 0.001, "angular_velocity": 0.3, "surface_angle": QW}
    check_scalar_conversion(s, inputs)
    check_scalar_conversion(s, {"angle": QW + 0.0001, "angular_velocity": -1.0, "surface_angle": QW})
    check_feedthrough(s, {(u, y): True for u in inputs for y in ["torque", "environment_torque"]})
    lin = check_linearization_fd(s, inputs, None, "angle", "torque")
    assert lin.D()[0, 0] == pytest.approx(-H)
    lin = check_linearization_fd(s, inputs, None, "angular_velocity", "environment_torque")
    assert lin.D()[0, 0] == pytest.approx(C)
    lin = check_linearization_fd(s, inputs, None, "surface_angle", "stored_energy")
    assert lin.D()[0, 0] == pytest.approx(-H * 0.001)
    check_linearization_fd(s, inputs, None, "angular_velocity", "loss_power")


def test_symbolic_force_is_piecewise():
    from pydrake.symbolic import Variable, Expression
    s = RotaryContact(P).ToSymbolic()
    ctx = s.CreateDefaultContext()
    q, w = Variable("q"), Variable("w")
    s.GetInputPort("angle").FixValue(ctx, [Expression(q)])
    s.GetInputPort("angular_velocity").FixValue(ctx, [Expression(w)])
    s.GetInputPort("surface_angle").FixValue(ctx, [Expression(QW)])
    f = s.GetOutputPort("environment_torque").Eval(ctx)[0]
    assert f.Evaluate({q: 0.101, w: 0.5}) == pytest.approx(H * 0.001 + C * 0.5)
    assert f.Evaluate({q: 0.099, w: 0.5}) == 0.0


def test_wrong_params_type():
    with pytest.raises(TypeError, match="ContactParams"):
        RotaryContact(RotaryInertiaParams(inertia=1.0))


@pytest.mark.parametrize("field,value", [("stiffness", 0.0), ("stiffness", -1.0),
                                         ("damping", -0.1), ("stiffness", float("nan"))])
def test_bad_parameters_name_the_field(field, value):
    kwargs = dict(stiffness=1.0, damping=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        ContactParams(**kwargs)
