import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput

from diagrams.cases.penzlin_2019 import PENZLIN_2019_PENDULUM
from drake_actuators.mechanical.pendulum import Pendulum, PendulumGravity, PendulumParams
from tests.conformity import (check_feedthrough, check_linearization_fd, check_scalar_conversion,
                              fix_inputs)

P = PENZLIN_2019_PENDULUM
MGL = 5.0 * 9.81 * 0.4


def test_table3_constant():
    assert (P.mass, P.length, P.g, P.inertia) == (5.0, 0.4, 9.81, None)
    assert P.effective_inertia == pytest.approx(0.8, rel=1e-12)     # J_Load of Table 3
    assert P.gravity_gain == pytest.approx(MGL, rel=1e-12)
    assert PendulumParams(mass=5.0, length=0.4, inertia=1.1).effective_inertia == 1.1
    assert PendulumParams(mass=5.0, length=0.4) == P           # g: the generic 9.81 by default
    with pytest.raises(TypeError):
        PendulumParams()                                        # m and l have no default


@pytest.mark.parametrize("q", [0.0, 0.3, -1.2, np.pi / 2, 3.0])
def test_gravity_closed_form(q):
    g = PendulumGravity(P)
    ctx = fix_inputs(g, g.CreateDefaultContext(), {"angle": q})
    assert g.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(-MGL * np.sin(q), abs=1e-12)
    assert g.GetOutputPort("potential_energy").Eval(ctx)[0] == \
        pytest.approx(MGL * (1 - np.cos(q)), abs=1e-12)
    # torque = -dV/dphi (central difference)
    h = 1e-6
    ctx_p = fix_inputs(g, g.CreateDefaultContext(), {"angle": q + h})
    ctx_m = fix_inputs(g, g.CreateDefaultContext(), {"angle": q - h})
    dV = (g.GetOutputPort("potential_energy").Eval(ctx_p)[0]
          - g.GetOutputPort("potential_energy").Eval(ctx_m)[0]) / (2 * h)
    assert g.GetOutputPort("torque").Eval(ctx)[0] == pytest.approx(-dV, abs=1e-7)


def test_ports():
    g = PendulumGravity(P)
    assert [g.get_input_port(i).get_name() for i in range(g.num_input_ports())] == ["angle"]
    assert [g.get_output_port(i).get_name() for i in range(2)] == ["torque", "potential_energy"]
    assert g.CreateDefaultContext().num_total_states() == 0
    p = Pendulum(P)
    assert [p.get_input_port(i).get_name() for i in range(p.num_input_ports())] == ["torque"]
    assert [p.get_output_port(i).get_name() for i in range(p.num_output_ports())] == \
        ["angle", "angular_velocity", "stored_energy"]
    assert p.CreateDefaultContext().num_continuous_states() == 2


def test_pendulum_derivatives_and_energy():
    p = Pendulum(P)
    ctx = fix_inputs(p, p.CreateDefaultContext(), {"torque": 2.0})
    ctx.SetContinuousState([0.7, -1.5])
    xd = p.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(xd, [-1.5, (2.0 - MGL * np.sin(0.7)) / 0.8], rtol=1e-12)
    assert p.GetOutputPort("stored_energy").Eval(ctx)[0] == \
        pytest.approx(0.5 * 0.8 * 1.5 ** 2 + MGL * (1 - np.cos(0.7)), rel=1e-12)
    # power balance: torque w = dE/dt
    dE = 0.8 * xd[1] * -1.5 + MGL * np.sin(0.7) * -1.5
    assert dE == pytest.approx(2.0 * -1.5, rel=1e-12)


def test_small_angle_eigenvalues():
    p = Pendulum(P)
    ctx = fix_inputs(p, p.CreateDefaultContext(), {"torque": 0.0})
    lin = Linearize(p, ctx)
    ev = np.linalg.eigvals(lin.A())
    np.testing.assert_allclose(sorted(ev.imag), [-np.sqrt(MGL / 0.8), np.sqrt(MGL / 0.8)],
                               rtol=1e-12)
    np.testing.assert_allclose(ev.real, 0.0, atol=1e-12)
    # inverted (phi = pi, torque 0) is unstable: real eigenvalues +-sqrt(mgl/J)
    ctx.SetContinuousState([np.pi, 0.0])
    ev = np.linalg.eigvals(Linearize(p, ctx, equilibrium_check_tolerance=1e-9).A())
    np.testing.assert_allclose(sorted(ev.real), [-np.sqrt(MGL / 0.8), np.sqrt(MGL / 0.8)],
                               rtol=1e-9)


def test_energy_conserved_over_large_swing():
    b = DiagramBuilder()
    p = b.AddSystem(Pendulum(P))
    zero = b.AddSystem(ConstantVectorSource([0.0]))
    b.Connect(zero.get_output_port(), p.GetInputPort("torque"))
    log = LogVectorOutput(p.GetOutputPort("stored_energy"), b, publish_period=1e-2)
    logq = LogVectorOutput(p.GetOutputPort("angle"), b, publish_period=1e-2)
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    p.GetMyMutableContextFromRoot(ctx).SetContinuousState([2.0, 0.0])   # a 115 deg swing
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(5.0)
    E = log.FindLog(sim.get_context()).data()[0]
    q = logq.FindLog(sim.get_context()).data()[0]
    E0 = MGL * (1 - np.cos(2.0))
    np.testing.assert_allclose(E, E0, rtol=1e-6)
    assert np.min(q) == pytest.approx(-2.0, abs=1e-3)   # swings through to the mirror angle


def test_gravity_element_on_inertia_matches_pendulum():
    """RotaryInertia(J) + PendulumGravity == Pendulum (the split the CPEA model uses)."""
    from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
    b = DiagramBuilder()
    j = b.AddSystem(RotaryInertia(RotaryInertiaParams(inertia=0.8)))
    g = b.AddSystem(PendulumGravity(P))
    b.Connect(j.GetOutputPort("angle"), g.GetInputPort("angle"))
    b.Connect(g.GetOutputPort("torque"), j.GetInputPort("torque"))
    p = b.AddSystem(Pendulum(P))
    zero = b.AddSystem(ConstantVectorSource([0.0]))
    b.Connect(zero.get_output_port(), p.GetInputPort("torque"))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    j.GetMyMutableContextFromRoot(ctx).SetContinuousState([1.0, 0.5])
    p.GetMyMutableContextFromRoot(ctx).SetContinuousState([1.0, 0.5])
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(2.0)
    np.testing.assert_allclose(j.GetMyContextFromRoot(ctx).get_continuous_state_vector()
                               .CopyToVector(),
                               p.GetMyContextFromRoot(ctx).get_continuous_state_vector()
                               .CopyToVector(), rtol=1e-6, atol=1e-7)


def test_conformity():
    g = PendulumGravity(P)
    check_scalar_conversion(g, {"angle": 0.4})
    check_feedthrough(g, {("angle", "torque"): True, ("angle", "potential_energy"): True})
    lin = check_linearization_fd(g, {"angle": 0.4}, None, "angle", "torque")
    np.testing.assert_allclose(lin.D(), [[-MGL * np.cos(0.4)]], rtol=1e-12)
    p = Pendulum(PendulumParams(mass=2.0, length=0.5, inertia=0.7))
    check_scalar_conversion(p, {"torque": 1.5}, x=[0.4, -0.3])
    check_feedthrough(p, {("torque", y): False
                          for y in ["angle", "angular_velocity", "stored_energy"]})
    check_linearization_fd(p, {"torque": 1.5}, [0.4, -0.3], "torque", "stored_energy")
    check_linearization_fd(p, {"torque": 1.5}, [0.4, -0.3], "torque", "angle")


@pytest.mark.parametrize("kw,field", [(dict(mass=0.0), "mass"), (dict(length=-0.4), "length"),
                                      (dict(g=0.0), "g"), (dict(inertia=0.0), "inertia"),
                                      (dict(mass=float("nan")), "mass")])
def test_param_errors(kw, field):
    with pytest.raises(ValueError, match=f"PendulumParams.{field}"):
        PendulumParams(**{"mass": 5.0, "length": 0.4, **kw})


def test_type_errors():
    with pytest.raises(TypeError):
        Pendulum(object())
    with pytest.raises(TypeError):
        PendulumGravity(3.0)
