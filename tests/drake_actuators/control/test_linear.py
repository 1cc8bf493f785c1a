import control
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem, LogVectorOutput

from drake_actuators.control.linear import from_linear_system, to_linear_system

G = control.tf([2.0, 3.0], [1.0, 3.0, 5.0])          # (2 s + 3)/(s^2 + 3 s + 5)
MIMO = control.ss([[-1.0, 2.0], [-3.0, -4.0]], [[1.0, 0.0], [0.5, 1.0]],
                  [[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]], [[0.0, 0.1], [0.0, 0.0], [0.2, 0.0]])


def _simulate_step(lin, t_final, times):
    b = DiagramBuilder()
    sys = b.AddSystem(lin)
    src = b.AddSystem(ConstantVectorSource(np.ones(lin.get_input_port().size())))
    b.Connect(src.get_output_port(), sys.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    ctx = sys.GetMyContextFromRoot(sim.get_context())
    out = []
    for t in times:
        sim.AdvanceTo(t)
        out.append(sys.get_output_port().Eval(ctx).copy())
    return np.array(out)


def _freq(sys, w):
    return np.array([np.asarray(sys(1j * wi if not sys.isdtime() else np.exp(1j * wi * sys.dt)))
                     for wi in w])


def test_round_trip_siso_transfer_function():
    lin = to_linear_system(G)
    assert isinstance(lin, LinearSystem) and lin.time_period() == 0.0
    back = from_linear_system(lin)
    w = np.array([0.1, 1.0, 2.2, 10.0, 100.0])
    np.testing.assert_allclose(_freq(back, w), _freq(G, w), rtol=1e-12)
    tf_back = control.tf(back)
    np.testing.assert_allclose(np.squeeze(tf_back.den), [1.0, 3.0, 5.0], rtol=1e-12)
    np.testing.assert_allclose(np.squeeze(tf_back.num), [2.0, 3.0], rtol=1e-12)


def test_round_trip_mimo_state_space_is_exact():
    lin = to_linear_system(MIMO)
    assert lin.get_input_port().size() == 2 and lin.get_output_port().size() == 3
    back = from_linear_system(lin)
    for m in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(back, m), getattr(MIMO, m))


def test_static_gain_has_no_state():
    lin = to_linear_system(control.tf([2.5], [1.0]))
    assert lin.num_continuous_states() == 0
    assert lin.D()[0, 0] == 2.5


def test_continuous_step_response_matches_control():
    times = np.linspace(0.0, 4.0, 41)       # control needs an evenly spaced grid
    y = _simulate_step(to_linear_system(G), 4.0, times)[:, 0]
    ref = control.step_response(G, T=times).outputs
    np.testing.assert_allclose(y, ref, rtol=1e-6, atol=1e-8)
    assert y[-1] == pytest.approx(3.0 / 5.0, rel=2e-3)   # DC gain G(0) = 3/5


def test_mimo_step_response_matches_control():
    times = np.linspace(0.0, 2.5, 26)
    y = _simulate_step(to_linear_system(MIMO), 2.5, times)
    resp = control.forced_response(MIMO, T=times, U=np.ones((2, times.size)))
    np.testing.assert_allclose(y, resp.outputs.T, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_discretized_step_response_matches_c2d(method):
    dt = 0.05
    lin = to_linear_system(G, dt=dt, method=method)
    assert lin.time_period() == dt
    Gd = control.c2d(G, dt, method=method)
    k = np.arange(0, 40)
    ref = control.step_response(Gd, T=np.arange(0, 41) * dt).outputs
    # Drake applies the update of t = k dt at the start of [k dt, (k+1) dt), so the context holds
    # x[k+1] there and (for a constant input) the output is control's y[k+1]
    y = _simulate_step(lin, k[-1] * dt, (k + 0.5) * dt)[:, 0]
    np.testing.assert_allclose(y, ref[1:], rtol=1e-10, atol=1e-12)


def test_discrete_input_keeps_its_period():
    Gd = control.c2d(G, 0.01, "zoh")
    lin = to_linear_system(Gd)
    assert lin.time_period() == 0.01
    np.testing.assert_allclose(from_linear_system(lin).A, control.ss(Gd).A)
    assert to_linear_system(Gd, dt=0.01).time_period() == 0.01
    with pytest.raises(ValueError, match="dt = 0.01"):
        to_linear_system(Gd, dt=0.02)


def test_improper_transfer_function_names_degrees():
    with pytest.raises(ValueError, match="numerator degree 2 > denominator degree 1"):
        to_linear_system(control.tf([1.0, 2.0, 3.0], [1.0, 0.0]))


@pytest.mark.parametrize("dt", [0.0, -1.0, float("nan")])
def test_bad_period(dt):
    with pytest.raises(ValueError, match="dt"):
        to_linear_system(G, dt=dt)


def test_wrong_type():
    with pytest.raises(TypeError):
        to_linear_system(np.eye(2))
