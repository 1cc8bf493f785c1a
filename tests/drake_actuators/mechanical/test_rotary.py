import sys

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput

from drake_actuators.mechanical._two_ended import TRANSLATIONAL, define_inertia
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.rotary import (RotaryInertia, RotaryInertiaParams,
                                               TorsionalSpringDamper, TorsionalSpringDamperParams)
from drake_actuators.mechanical.spring_damper import SpringDamper, SpringDamperParams
from tests.conformity import (check_feedthrough, check_linearization_fd,
                              check_scalar_conversion, fix_inputs)

# ---------------------------------------------------------------- TorsionalSpringDamper
KS = TorsionalSpringDamperParams(stiffness=102.0, damping=0.3, free_offset=0.01)
S_IN = {"angle_a": 0.2, "angular_velocity_a": 1.5, "angle_b": 0.05, "angular_velocity_b": -0.4}
S_OUT = ["torque", "torque_b", "deflection", "stored_energy", "loss_power"]


def test_spring_ports_in_order():
    s = TorsionalSpringDamper(KS)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == list(S_IN)
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == S_OUT
    assert all(s.get_output_port(i).size() == 1 for i in range(5))
    assert s.CreateDefaultContext().num_total_states() == 0


def test_spring_closed_form_and_eq2_mapping():
    s = TorsionalSpringDamper(KS)
    ctx = fix_inputs(s, s.CreateDefaultContext(), S_IN)
    y = {n: s.GetOutputPort(n).Eval(ctx)[0] for n in S_OUT}
    defl = 0.05 - 0.2 - 0.01
    tau = 102.0 * defl + 0.3 * (-0.4 - 1.5)
    assert y["torque"] == pytest.approx(tau, rel=1e-14)
    assert y["torque_b"] == pytest.approx(-tau, rel=1e-14)
    assert y["deflection"] == pytest.approx(defl, rel=1e-14)
    assert y["stored_energy"] == pytest.approx(0.5 * 102.0 * defl ** 2, rel=1e-14)
    assert y["loss_power"] == pytest.approx(0.3 * 1.9 ** 2, rel=1e-14)
    # eq. (2) of Calanca et al.: a = motor (theta), b = link (q): tau_s = k (theta - q) = torque_b
    ideal = TorsionalSpringDamper(TorsionalSpringDamperParams(stiffness=78.0))
    ctx = fix_inputs(ideal, ideal.CreateDefaultContext(),
                     {"angle_a": 0.3, "angular_velocity_a": 0.0, "angle_b": 0.1,
                      "angular_velocity_b": 0.0})
    assert ideal.GetOutputPort("torque_b").Eval(ctx)[0] == pytest.approx(78.0 * (0.3 - 0.1), rel=1e-14)
    # power balance: torque w_a + torque_b w_b = d/dt(stored) + loss
    p_in = y["torque"] * 1.5 + y["torque_b"] * (-0.4)
    dE = 102.0 * defl * (-0.4 - 1.5)
    # power delivered *into* the element by the flanges is minus the power its torques do on them
    assert -p_in == pytest.approx(dE + y["loss_power"], rel=1e-12)


def test_shared_implementation_with_translational_spring():
    """Same numbers, same code: only port names and units differ."""
    rot = TorsionalSpringDamper(KS)
    tr = SpringDamper(SpringDamperParams(stiffness=KS.stiffness, damping=KS.damping,
                                         free_offset=KS.free_offset))
    ctx_r = fix_inputs(rot, rot.CreateDefaultContext(), S_IN)
    ctx_t = fix_inputs(tr, tr.CreateDefaultContext(),
                       {"position_a": 0.2, "velocity_a": 1.5, "position_b": 0.05, "velocity_b": -0.4})
    for r, t in zip(S_OUT, ["force", "force_b", "deflection", "stored_energy", "loss_power"]):
        assert rot.GetOutputPort(r).Eval(ctx_r)[0] == tr.GetOutputPort(t).Eval(ctx_t)[0]
    assert rot.tension(ctx_r) == tr.tension(ctx_t)


def test_spring_conversion_feedthrough_linearization():
    s = TorsionalSpringDamper(KS)
    ad, sym = check_scalar_conversion(s, S_IN)
    assert ad.params == KS and sym.params == KS
    check_feedthrough(s, {(u, y): True for u in S_IN for y in ["torque", "torque_b"]})
    check_feedthrough(s, {("angle_a", "deflection"): True, ("angular_velocity_a", "deflection"): False,
                          ("angle_b", "loss_power"): False})
    lin = check_linearization_fd(s, S_IN, None, "angle_b", "torque_b")
    assert lin.D()[0, 0] == pytest.approx(-KS.stiffness)
    lin = check_linearization_fd(s, S_IN, None, "angular_velocity_a", "torque")
    assert lin.D()[0, 0] == pytest.approx(-KS.damping)
    check_linearization_fd(s, S_IN, None, "angle_a", "stored_energy")


def test_spring_wrong_params_type():
    with pytest.raises(TypeError, match="TorsionalSpringDamperParams"):
        TorsionalSpringDamper(SpringDamperParams(stiffness=1.0))


@pytest.mark.parametrize("field,value", [("stiffness", 0.0), ("stiffness", -1.0), ("damping", -0.1),
                                         ("free_offset", float("nan")), ("stiffness", float("inf"))])
def test_spring_bad_parameters_name_the_field(field, value):
    kwargs = dict(stiffness=1.0, damping=0.0, free_offset=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        TorsionalSpringDamperParams(**kwargs)


# ---------------------------------------------------------------------- RotaryInertia
JP = RotaryInertiaParams(inertia=20.86e-3, viscous_damping=0.05, ground_stiffness=40.0,
                         ground_angle=0.1)
J_OUT = ["angle", "angular_velocity", "stored_energy", "loss_power"]
X = [0.3, -2.0]


def test_inertia_ports_in_order():
    s = RotaryInertia(JP)
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == ["torque"]
    assert [s.get_output_port(i).get_name() for i in range(s.num_output_ports())] == J_OUT
    assert s.CreateDefaultContext().num_continuous_states() == 2


def test_inertia_closed_form_and_power_balance():
    s = RotaryInertia(JP)
    tau = 1.7
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"torque": tau})
    ctx.SetContinuousState(X)
    th, w = X
    y = {n: s.GetOutputPort(n).Eval(ctx)[0] for n in J_OUT}
    assert y["angle"] == th and y["angular_velocity"] == w
    assert y["stored_energy"] == pytest.approx(0.5 * JP.inertia * w ** 2 + 0.5 * 40.0 * 0.2 ** 2,
                                               rel=1e-14)
    assert y["loss_power"] == pytest.approx(0.05 * w ** 2, rel=1e-14)
    xd = s.EvalTimeDerivatives(ctx).CopyToVector()
    wd = (tau - 0.05 * w - 40.0 * (th - 0.1)) / JP.inertia
    np.testing.assert_allclose(xd, [w, wd], rtol=1e-14)
    dE = JP.inertia * w * wd + 40.0 * (th - 0.1) * w
    assert tau * w == pytest.approx(dE + y["loss_power"], rel=1e-12)


def test_inertia_linearization_eigenvalues():
    s = RotaryInertia(JP)
    ctx = fix_inputs(s, s.CreateDefaultContext(), {"torque": 0.0})
    ctx.SetContinuousState([JP.ground_angle, 0.0])
    lin = Linearize(s, ctx)
    J, d, kg = JP.inertia, JP.viscous_damping, JP.ground_stiffness
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(lin.A())),
                               np.sort_complex(np.roots([J, d, kg])), rtol=1e-12)
    np.testing.assert_allclose(lin.B(), [[0.0], [1.0 / J]], rtol=1e-14)


def test_inertia_constant_torque_closed_form_simulation():
    """Free inertia with viscous damping: w(t) = tau/d + (w0 - tau/d) exp(-d t/J)."""
    p = RotaryInertiaParams(inertia=20.86e-3, viscous_damping=0.05)
    b = DiagramBuilder()
    m = b.AddSystem(RotaryInertia(p))
    src = b.AddSystem(ConstantVectorSource([0.2]))
    b.Connect(src.get_output_port(), m.GetInputPort("torque"))
    log = LogVectorOutput(m.GetOutputPort("loss_power"), b, publish_period=1e-3)
    d = b.Build()
    sim = Simulator(d)
    ctx = m.GetMyContextFromRoot(sim.get_mutable_context())
    ctx.SetContinuousState([0.0, 1.0])
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.AdvanceTo(0.5)
    tc, winf = p.inertia / p.viscous_damping, 0.2 / p.viscous_damping
    w = winf + (1.0 - winf) * np.exp(-0.5 / tc)
    th = winf * 0.5 + (1.0 - winf) * tc * (1 - np.exp(-0.5 / tc))
    assert m.GetOutputPort("angular_velocity").Eval(ctx)[0] == pytest.approx(w, rel=1e-8)
    assert m.GetOutputPort("angle").Eval(ctx)[0] == pytest.approx(th, rel=1e-8)
    # energy: int(tau w) = dE + int(loss)
    lg = log.FindLog(sim.get_context())
    t, loss = lg.sample_times(), lg.data()[0]
    e_loss = np.trapezoid(loss, t)
    w_in = 0.2 * th
    dE = 0.5 * p.inertia * (w ** 2 - 1.0)
    assert w_in == pytest.approx(dE + e_loss, rel=1e-4)


def test_inertia_feedthrough_conversion_linearization():
    s = RotaryInertia(JP)
    check_feedthrough(s, {("torque", n): False for n in J_OUT})
    ad, sym = check_scalar_conversion(s, {"torque": 0.7}, X)
    assert ad.params == JP and sym.params == JP
    for out in J_OUT:
        check_linearization_fd(s, {"torque": 0.7}, X, "torque", out)


def test_inertia_factory_reproduces_mass():
    """The shared inertia implementation, instantiated with Mass's names, matches Mass exactly."""
    MassViaFactory_ = define_inertia("MassViaFactory_", MassParams, TRANSLATIONAL,
                                     scope=sys.modules[__name__], inertia_field="mass",
                                     damping_field="ground_damping",
                                     stiffness_field="ground_stiffness",
                                     offset_field="ground_position", ground_output="ground_force")
    mp = MassParams(mass=1.261, ground_stiffness=3.0e4, ground_damping=8.08, ground_position=0.002)
    a, b = Mass(mp), MassViaFactory_[None](mp)
    names = [a.get_output_port(i).get_name() for i in range(a.num_output_ports())]
    assert names == [b.get_output_port(i).get_name() for i in range(b.num_output_ports())]
    ca = fix_inputs(a, a.CreateDefaultContext(), {"force": 25.0})
    cb = fix_inputs(b, b.CreateDefaultContext(), {"force": 25.0})
    ca.SetContinuousState([0.01, -0.3]); cb.SetContinuousState([0.01, -0.3])
    for n in names:
        assert a.GetOutputPort(n).Eval(ca)[0] == b.GetOutputPort(n).Eval(cb)[0]
    np.testing.assert_array_equal(a.EvalTimeDerivatives(ca).CopyToVector(),
                                  b.EvalTimeDerivatives(cb).CopyToVector())


def test_inertia_wrong_params_type():
    with pytest.raises(TypeError, match="RotaryInertiaParams"):
        RotaryInertia(MassParams(mass=1.0))


@pytest.mark.parametrize("field,value", [("inertia", 0.0), ("inertia", -1e-3),
                                         ("viscous_damping", -0.1), ("ground_stiffness", -1.0),
                                         ("ground_angle", float("nan")), ("inertia", float("inf"))])
def test_inertia_bad_parameters_name_the_field(field, value):
    kwargs = dict(inertia=1.0, viscous_damping=0.0, ground_stiffness=0.0, ground_angle=0.0)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        RotaryInertiaParams(**kwargs)
