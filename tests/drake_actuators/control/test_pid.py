import control
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, InputPortIndex, OutputPortIndex
from pydrake.systems.primitives import Linearize

from drake_actuators.control.linear import from_linear_system
from drake_actuators.control.pid import (DEFAULT_DERIVATIVE_FILTER_FREQUENCY, PidGains, add_error_pid,
                                         add_pid, make_drake_pid, make_pid_diagram,
                                         pid_discrete_transfer_function, pid_transfer_function)

# the paper's Table 2 gains (electric SEA force loop), with a 200 Hz derivative filter
GAINS = PidGains(kp=2.915, ki=4.129, kd=0.007, derivative_filter_frequency=200.0)
T = 1e-3
W = np.array([0.3, 3.0, 30.0, 300.0, 1000.0, 3000.0])


def _C(gains, s):
    wd = 2 * np.pi * gains.derivative_filter_frequency
    return gains.kp + gains.ki / s + gains.kd * s / (s / wd + 1)


def _linearized_tf(diagram, inp, out, fixed):
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort(inp).FixValue(ctx, [0.0])          # operating point u = 0
    for name, v in fixed.items():
        diagram.GetInputPort(name).FixValue(ctx, [v])
    lin = Linearize(diagram, ctx, input_port_index=diagram.GetInputPort(inp).get_index(),
                    output_port_index=diagram.GetOutputPort(out).get_index())
    return from_linear_system(lin)


def _sampled_step(diagram, n_steps, period, ref=1.0, meas=0.0):
    """Control output at the middle of each sample interval for a constant reference."""
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reference").FixValue(ctx, [ref])
    diagram.GetInputPort("measurement").FixValue(ctx, [meas])
    sim = Simulator(diagram, ctx)
    out = []
    for k in range(n_steps):
        sim.AdvanceTo((k + 0.5) * period)
        out.append(diagram.GetOutputPort("control").Eval(sim.get_context())[0])
    return np.array(out)


def test_transfer_function_closed_form():
    C = pid_transfer_function(GAINS)
    for w in W:
        assert complex(C(1j * w)) == pytest.approx(_C(GAINS, 1j * w), rel=1e-12)
    ideal = pid_transfer_function(PidGains(2.0, 3.0, 0.5, None))
    assert complex(ideal(2j)) == pytest.approx(2.0 + 3.0 / 2j + 0.5 * 2j, rel=1e-14)


def test_default_filter_is_documented_value():
    g = PidGains(1.0, 0.0, 0.0)
    assert g.derivative_filter_frequency == DEFAULT_DERIVATIVE_FILTER_FREQUENCY == 1e3
    assert g.derivative_filter_pole == pytest.approx(2 * np.pi * 1e3)


def test_continuous_diagram_linearization_equals_transfer_function():
    d = make_pid_diagram(GAINS, form="continuous")
    assert [d.get_input_port(i).get_name() for i in range(2)] == ["reference", "measurement"]
    assert d.get_output_port(0).get_name() == "control"
    from_ref = _linearized_tf(d, "reference", "control", {"measurement": 0.0})
    from_meas = _linearized_tf(d, "measurement", "control", {"reference": 0.0})
    for w in W:
        want = _C(GAINS, 1j * w)
        assert complex(from_ref(1j * w)) == pytest.approx(want, rel=1e-9)
        assert complex(from_meas(1j * w)) == pytest.approx(-want, rel=1e-9)
    assert d.HasDirectFeedthrough(0, 0)   # kp + kd w_d feedthrough


def test_add_pid_returns_ports_for_the_error_signal():
    b = DiagramBuilder()
    e, u = add_pid(b, GAINS, name="force_pid")
    b.ExportInput(e, "error")
    b.ExportOutput(u, "u")
    d = b.Build()
    tf = _linearized_tf(d, "error", "u", {})
    assert complex(tf(30j)) == pytest.approx(_C(GAINS, 30j), rel=1e-9)


@pytest.mark.parametrize("method", ["split", "tustin", "zoh"])
def test_sampled_step_matches_c2d(method):
    d = make_pid_diagram(GAINS, form="sampled", period=T, method=method)
    n = 30
    u = _sampled_step(d, n, T, ref=2.0, meas=0.5)       # error step of 1.5
    Cd = (control.c2d(pid_transfer_function(GAINS), T, method) if method != "split"
          else pid_discrete_transfer_function(GAINS, T))
    ref = 1.5 * control.step_response(Cd, T=np.arange(n) * T).outputs
    np.testing.assert_allclose(u, ref, rtol=1e-10, atol=1e-12)
    assert not d.HasDirectFeedthrough(0, 0)     # the hold makes the output a state


def test_split_discretization_closed_form():
    wd = 2 * np.pi * GAINS.derivative_filter_frequency
    Cd = pid_discrete_transfer_function(GAINS, T)
    for w in [1.0, 100.0, 2000.0]:
        z = np.exp(1j * w * T)
        want = GAINS.kp + GAINS.ki * T / (z - 1) + GAINS.kd * wd * (z - 1) / ((1 + wd * T) * z - 1)
        assert complex(Cd(z)) == pytest.approx(want, rel=1e-12)
    # it tends to the continuous C(jw) well below the Nyquist frequency
    z = np.exp(1j * 5.0 * T)
    assert complex(Cd(z)) == pytest.approx(_C(GAINS, 5j), rel=2e-3)


def test_sampled_ideal_derivative_is_a_backward_difference():
    g = PidGains(1.0, 0.0, 0.01, None)
    u = _sampled_step(make_pid_diagram(g, form="sampled", period=T), 4, T)
    np.testing.assert_allclose(u, [1.0 + 0.01 / T, 1.0, 1.0, 1.0], rtol=1e-12)


@pytest.mark.parametrize("n", [1, 3])
def test_delay_shifts_by_n_periods(n):
    base = _sampled_step(make_pid_diagram(GAINS, form="sampled", period=T), 20, T)
    delayed = _sampled_step(make_pid_diagram(GAINS, form="sampled", period=T, delay_steps=n), 20, T)
    np.testing.assert_allclose(delayed[:n], 0.0, atol=0)
    np.testing.assert_allclose(delayed[n:], base[:-n], rtol=1e-12)


def test_saturation_clips_the_output():
    base = _sampled_step(make_pid_diagram(GAINS, form="sampled", period=T), 20, T, ref=1.0)
    sat = _sampled_step(make_pid_diagram(GAINS, form="sampled", period=T,
                                         output_limits=(-1.0, 3.0)), 20, T, ref=1.0)
    assert base.max() > 3.0          # the derivative kick exceeds the limit
    np.testing.assert_allclose(sat, np.clip(base, -1.0, 3.0), rtol=1e-12)
    neg = _sampled_step(make_pid_diagram(GAINS, form="sampled", period=T,
                                         output_limits=(None, 0.0)), 5, T, ref=-1.0)
    np.testing.assert_allclose(neg, np.minimum(-base[:5], 0.0), rtol=1e-12)


def test_add_error_pid_subsystem_in_a_loop():
    """P-only sampled loop on the integrator plant ydot = u: y_k = 1 - (1 - kp T)^k."""
    from pydrake.systems.primitives import Integrator
    kp = 100.0
    b = DiagramBuilder()
    pid = add_error_pid(b, PidGains(kp, 0.0, 0.0), form="sampled", period=T, name="loop")
    plant = b.AddSystem(Integrator(1))
    b.Connect(pid.GetOutputPort("control"), plant.get_input_port())
    b.Connect(plant.get_output_port(), pid.GetInputPort("measurement"))
    b.ExportInput(pid.GetInputPort("reference"), "r")
    d = b.Build()                                   # no algebraic loop
    ctx = d.CreateDefaultContext()
    d.get_input_port(0).FixValue(ctx, [1.0])
    sim = Simulator(d, ctx)
    for k in [1, 5, 10]:
        sim.AdvanceTo(k * T)
        y = plant.get_output_port().Eval(plant.GetMyContextFromRoot(sim.get_context()))[0]
        assert y == pytest.approx(1 - (1 - kp * T) ** k, rel=1e-9)


def test_drake_pid_controller_agrees_with_filtered_form_at_low_frequency():
    pid = make_drake_pid(GAINS)
    assert [pid.get_input_port(i).get_name() for i in range(2)] == ["estimated_state", "desired_state"]
    assert pid.get_output_port(0).get_name() == "control"
    ctx = pid.CreateDefaultContext()
    pid.get_input_port(0).FixValue(ctx, [0.0, 0.0])
    pid.get_input_port(1).FixValue(ctx, [0.0, 0.0])
    lin = from_linear_system(Linearize(pid, ctx, input_port_index=InputPortIndex(1),
                                       output_port_index=OutputPortIndex(0)))
    for w in [0.3, 3.0, 30.0]:
        H = np.asarray(lin(1j * w)).reshape(2)
        c_drake = H[0] + 1j * w * H[1]             # desired_state = [r, s r]
        ideal = GAINS.kp + GAINS.ki / (1j * w) + GAINS.kd * 1j * w
        assert c_drake == pytest.approx(ideal, rel=1e-12)
        # filtered form: kd s - kd s/(s/w_d + 1) = kd s (s/w_d)/(s/w_d + 1), |.| <= kd w^2/w_d
        wd = GAINS.derivative_filter_pole
        diff = abs(c_drake - _C(GAINS, 1j * w))
        assert diff == pytest.approx(GAINS.kd * w ** 2 / wd / np.sqrt(1 + (w / wd) ** 2), rel=1e-9)
        assert diff / abs(c_drake) < 2e-3


@pytest.mark.parametrize("field,value", [("kp", -1.0), ("ki", float("nan")), ("kd", float("inf")),
                                         ("derivative_filter_frequency", 0.0),
                                         ("derivative_filter_frequency", -5.0)])
def test_bad_gains_name_the_field(field, value):
    kw = dict(kp=1.0, ki=1.0, kd=0.1, derivative_filter_frequency=100.0)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        PidGains(**kw)


def test_bad_arguments():
    ideal = PidGains(1.0, 1.0, 0.1, None)
    with pytest.raises(ValueError, match="improper"):
        make_pid_diagram(ideal, form="continuous")
    with pytest.raises(ValueError, match="period"):
        make_pid_diagram(GAINS, form="sampled")
    with pytest.raises(ValueError, match="period"):
        make_pid_diagram(GAINS, form="continuous", period=T)
    with pytest.raises(ValueError, match="form"):
        make_pid_diagram(GAINS, form="digital", period=T)
    with pytest.raises(ValueError, match="delay_steps"):
        make_pid_diagram(GAINS, form="sampled", period=T, delay_steps=-1)
    with pytest.raises(ValueError, match="delay_steps"):
        make_pid_diagram(GAINS, form="continuous", delay_steps=2)
    with pytest.raises(ValueError, match="output_limits"):
        make_pid_diagram(GAINS, output_limits=(1.0, -1.0))
    with pytest.raises(ValueError, match="split"):
        pid_discrete_transfer_function(ideal, T, method="tustin")
