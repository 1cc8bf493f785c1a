"""linearize() and find_equilibrium(): analytic A, B, C, D, equilibrium errors, Taylor, FD check."""

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (Adder, Gain, Integrator, LinearSystem, Multiplexer,
                                        ZeroOrderHold)
from pydrake.systems.scalar_conversion import TemplateSystem

from analysis.linearization import find_equilibrium, linearize

A1 = np.array([[0.0, 1.0], [-40.0, -3.0]])
B1 = np.array([[0.0, 0.5], [2.0, 1.0]])
C1 = np.array([[1.0, 0.0], [0.0, 1.0]])
D1 = np.array([[0.0, 0.0], [0.0, 0.25]])
GAIN = 3.0


def linear_diagram():
    """u1, u2 -> mux -> LinearSystem(A1, B1, C1, D1) -> demux outputs; output 'scaled' = GAIN y1."""
    b = DiagramBuilder()
    mux = b.AddSystem(Multiplexer([1, 1]))
    lin = b.AddSystem(LinearSystem(A1, B1, C1, D1))
    lin.set_name("plant")
    from pydrake.systems.primitives import Demultiplexer
    demux = b.AddSystem(Demultiplexer(2, 1))
    g = b.AddSystem(Gain(GAIN, 1))
    b.ExportInput(mux.get_input_port(0), "force_reference")
    b.ExportInput(mux.get_input_port(1), "load_velocity")
    b.Connect(mux.get_output_port(), lin.get_input_port())
    b.Connect(lin.get_output_port(), demux.get_input_port())
    b.ExportOutput(demux.get_output_port(0), "force")
    b.ExportOutput(demux.get_output_port(1), "motor_angle")
    b.Connect(demux.get_output_port(0), g.get_input_port())
    b.ExportOutput(g.get_output_port(), "scaled")
    b.ExportOutput(lin.get_output_port(), "y")
    return b.Build()


def test_siso_and_mimo_match_analytic_matrices():
    d = linear_diagram()
    s = linearize(d, "load_velocity", "scaled")
    assert isinstance(s, control.StateSpace) and s.isctime()
    np.testing.assert_allclose(s.A, A1)
    np.testing.assert_allclose(s.B, B1[:, [1]])
    np.testing.assert_allclose(s.C, GAIN * C1[[0], :])
    np.testing.assert_allclose(s.D, GAIN * D1[[0], [1]].reshape(1, 1))
    assert s.input_labels == ["load_velocity"] and s.output_labels == ["scaled"]
    assert s.state_labels == ["plant[0]", "plant[1]"]
    assert s.linearization == "equilibrium"

    m = linearize(d, ["force_reference", "load_velocity"], ["motor_angle", "force", "y"])
    np.testing.assert_allclose(m.A, A1)
    np.testing.assert_allclose(m.B, B1)
    np.testing.assert_allclose(m.C, np.vstack([C1[[1]], C1[[0]], C1]))
    np.testing.assert_allclose(m.D, np.vstack([D1[[1]], D1[[0]], D1]))
    assert m.output_labels == ["motor_angle", "force", "y[0]", "y[1]"]
    # transfer function force_reference -> force: 2 / (s^2 + 3 s + 40)
    g = control.tf(m[1, 0])
    np.testing.assert_allclose(g(2j), 2 / ((2j) ** 2 + 3 * 2j + 40), rtol=1e-12)


def test_unknown_ports_are_listed():
    d = linear_diagram()
    with pytest.raises(ValueError, match=r"unknown input port.*'torque'.*force_reference"):
        linearize(d, "torque", "force")
    with pytest.raises(ValueError, match=r"unknown output port.*'speed'.*motor_angle"):
        linearize(d, "force_reference", ["force", "speed"])
    with pytest.raises(ValueError, match="equilibrium must be"):
        linearize(d, "force_reference", "force", equilibrium="maybe")


def integrator_diagram():
    b = DiagramBuilder()
    osc = b.AddSystem(LinearSystem(A1, B1[:, [0]], C1[[0]], np.zeros((1, 1))))
    osc.set_name("osc")
    i = b.AddSystem(Integrator(1))
    i.set_name("position_integrator")
    b.ExportInput(osc.get_input_port(), "force_reference")
    b.ExportInput(i.get_input_port(), "load_velocity")
    b.ExportOutput(osc.get_output_port(), "force")
    b.ExportOutput(i.get_output_port(), "load_position")
    return b.Build()


def test_non_equilibrium_is_a_clear_error_and_taylor_path_works():
    d = integrator_diagram()
    at = {"inputs": {"load_velocity": 0.7}}   # the integrator state moves: xdot[2] = 0.7
    with pytest.raises(ValueError, match=r"not an equilibrium: max \|xdot\| = 0\.7 at state "
                                         r"index 2 \(system 'position_integrator'"):
        linearize(d, "force_reference", "force", at=at)
    s = linearize(d, "force_reference", ["force", "load_position"], at=at, equilibrium="taylor")
    assert s.linearization == "taylor"
    A = np.zeros((3, 3))
    A[:2, :2] = A1
    np.testing.assert_allclose(s.A, A)
    np.testing.assert_allclose(s.B, [[0.0], [2.0], [0.0]])
    # xdot = A x + B u + f0 at x0 = 0, u0 = 0 (force_reference) with load_velocity = 0.7
    np.testing.assert_allclose(s.f0, [0.0, 0.0, 0.7])
    np.testing.assert_allclose(s.operating_point["residual"], [0.0, 0.0, 0.7])
    # a stationary point passes the check, with the other input fixed at 0 by default
    s2 = linearize(d, "force_reference", "force")
    assert s2.linearization == "equilibrium"
    # a tolerance above the residual also accepts it
    assert linearize(d, "force_reference", "force", at=at, tol=1.0).linearization == "equilibrium"


@TemplateSystem.define("Pendulum_")
def Pendulum_(T):
    class Impl(LeafSystem_[T]):
        """theta'' = -(g/l) sin(theta) - b theta' + u / (m l^2); outputs theta, and l sin(theta)."""

        def _construct(self, g_over_l=9.81, damping=0.3, inv_ml2=2.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.p = (g_over_l, damping, inv_ml2)
            self.DeclareContinuousState(2)
            self.DeclareVectorInputPort("torque", 1)
            self.DeclareVectorOutputPort("angle", 1, self._angle,
                                         prerequisites_of_calc={self.all_state_ticket()})
            self.DeclareVectorOutputPort("tip", 1, self._tip,
                                         prerequisites_of_calc={self.all_state_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other.p, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            th, w = context.get_continuous_state_vector().CopyToVector()
            u = self.get_input_port(0).Eval(context)[0]
            gl, b, k = self.p
            derivatives.get_mutable_vector().SetFromVector([w, -gl * np.sin(th) - b * w + k * u])

        def _angle(self, context, out):
            out.SetAtIndex(0, context.get_continuous_state_vector()[0])

        def _tip(self, context, out):
            out.SetAtIndex(0, 0.5 * np.sin(context.get_continuous_state_vector()[0]))

    return Impl


Pendulum = Pendulum_[None]


def pendulum_diagram():
    b = DiagramBuilder()
    p = b.AddSystem(Pendulum())
    p.set_name("pendulum")
    b.ExportInput(p.get_input_port(0), "torque")
    b.ExportOutput(p.GetOutputPort("angle"), "angle")
    b.ExportOutput(p.GetOutputPort("tip"), "tip")
    return b.Build(), p


def test_nonlinear_leaf_against_closed_form_and_finite_differences():
    d, p = pendulum_diagram()
    u0 = 2.0
    x_eq = find_equilibrium(d, {"torque": u0}, guess=[0.1, 0.0])
    th0 = np.arcsin(2.0 * u0 / 9.81)                       # g/l sin(theta) = u / (m l^2)
    np.testing.assert_allclose(x_eq, [th0, 0.0], atol=1e-10)
    s = linearize(d, "torque", ["angle", "tip"], at={"inputs": {"torque": u0}, "state": x_eq})
    np.testing.assert_allclose(s.A, [[0, 1], [-9.81 * np.cos(th0), -0.3]], rtol=1e-10)
    np.testing.assert_allclose(s.B, [[0], [2.0]])
    np.testing.assert_allclose(s.C, [[1, 0], [0.5 * np.cos(th0), 0]], rtol=1e-10)
    np.testing.assert_allclose(s.D, np.zeros((2, 1)))

    # central finite differences of the float system at a non-equilibrium point vs Taylor
    x0, u = np.array([0.9, -0.4]), 0.3
    t = linearize(d, "torque", "tip", at={"inputs": {"torque": u}, "state": x0}, equilibrium="taylor")
    ctx = p.CreateDefaultContext()

    def f(x, uu):
        ctx.SetContinuousState(x)
        p.get_input_port(0).FixValue(ctx, [uu])
        return p.EvalTimeDerivatives(ctx).CopyToVector(), p.GetOutputPort("tip").Eval(ctx).copy()

    h = 1e-6
    A_fd = np.column_stack([(f(x0 + h * e, u)[0] - f(x0 - h * e, u)[0]) / (2 * h) for e in np.eye(2)])
    C_fd = np.column_stack([(f(x0 + h * e, u)[1] - f(x0 - h * e, u)[1]) / (2 * h) for e in np.eye(2)])
    B_fd = (f(x0, u + h)[0] - f(x0, u - h)[0]) / (2 * h)
    np.testing.assert_allclose(t.A, A_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(t.C, C_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(t.B[:, 0], B_fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(t.f0, f(x0, u)[0] - t.A @ x0 - t.B[:, 0] * u, atol=1e-12)
    # y = C x + D u + y0: y0 is the affine term, the output at x0 minus its linear part
    np.testing.assert_allclose(t.y0, 0.5 * np.sin(0.9) - t.C @ x0 - t.D[:, 0] * u, atol=1e-12)


def test_find_equilibrium_raises_when_no_root():
    b = DiagramBuilder()
    i = b.AddSystem(Integrator(1))
    b.ExportInput(i.get_input_port(), "u")
    b.ExportOutput(i.get_output_port(), "y")
    d = b.Build()
    with pytest.raises(RuntimeError, match="did not converge"):
        find_equilibrium(d, {"u": 1.0})       # xdot = 1 everywhere


def test_discrete_diagram_gives_discrete_statespace():
    T = 0.01
    Ad, Bd = np.array([[0.9]]), np.array([[0.1]])
    b = DiagramBuilder()
    lin = b.AddSystem(LinearSystem(Ad, Bd, np.array([[2.0]]), np.zeros((1, 1)), T))
    lin.set_name("filter")
    b.ExportInput(lin.get_input_port(), "u")
    b.ExportOutput(lin.get_output_port(), "y")
    d = b.Build()
    s = linearize(d, "u", "y")
    assert s.dt == pytest.approx(T)
    np.testing.assert_allclose(s.A, Ad)
    np.testing.assert_allclose(s.B, Bd)
    np.testing.assert_allclose(s.C, [[2.0]])
    # x[n+1] - x[n] = 0.1 u - 0.1 x: u = 1 at x = 0 is not an equilibrium, x = 1 is
    with pytest.raises(ValueError, match=r"max \|x\[n\+1\] - x\[n\]\| = 0\.1"):
        linearize(d, "u", "y", at={"inputs": {"u": 1.0}})
    assert linearize(d, "u", "y", at={"inputs": {"u": 1.0}, "state": [1.0]}).dt == pytest.approx(T)


def test_mixed_continuous_discrete_is_refused_with_advice():
    b = DiagramBuilder()
    i = b.AddSystem(Integrator(1))
    z = b.AddSystem(ZeroOrderHold(0.001, 1))
    z.set_name("sampled_controller")
    b.ExportInput(z.get_input_port(), "force_reference")
    b.Connect(z.get_output_port(), i.get_input_port())
    b.ExportOutput(i.get_output_port(), "force")
    d = b.Build()
    with pytest.raises(ValueError, match=r"mixes 1 continuous and 1 discrete.*sampled_controller.*continuous form"):
        linearize(d, "force_reference", "force")


def test_output_independent_of_state_and_input_gives_zeros_not_a_crash():
    """Drake 1.51's Linearize reads past the empty AutoDiffXd gradient of an output that depends
    on neither the state nor the linearized input and crashed the process (seen on the locked
    ESEA's arm_position, a ConstantVectorSource); linearize() gives C = 0, D = 0 for it."""
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_SEC4
    from diagrams.esea import build_esea
    d = build_esea(LEAL_JUNIOR_2016_ESEA_SEC4)                 # load_mode "fixed"
    G = linearize(d, "force_reference", ["arm_position", "force"])
    ref = linearize(d, "force_reference", "force")
    np.testing.assert_array_equal(G.C[0], 0.0)
    assert G.D[0, 0] == 0.0
    np.testing.assert_array_equal(G.A, ref.A)                  # the other rows untouched
    np.testing.assert_array_equal(G.C[1], ref.C[0])
    T = linearize(d, "force_reference", "arm_position", equilibrium="taylor")
    assert T.C.shape == (1, 5) and not np.any(T.C) and T.y0[0] == 0.0
    # an output that depends on one input only: zero from the other, the pass-through from it
    d2 = build_esea(LEAL_JUNIOR_2016_ESEA_SEC4, load_mode="imposed")
    M = linearize(d2, ["force_reference", "load_velocity"], ["arm_velocity"])
    np.testing.assert_array_equal(M.D, [[0.0, 1.0]])
    np.testing.assert_array_equal(M.C, 0.0)
