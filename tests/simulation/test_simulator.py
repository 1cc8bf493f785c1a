"""simulate(): sources, logging, initial state, error reporting; checked against closed forms."""

import json

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, Gain, Integrator, LinearSystem, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from simulation.simulator import SimulationError, SimulationResult, simulate, state_owners

WN, ZETA = 10.0, 0.2


def second_order():
    """G = wn^2 / (s^2 + 2 z wn s + wn^2), states [y, ydot]."""
    return LinearSystem(np.array([[0.0, 1.0], [-WN**2, -2 * ZETA * WN]]), np.array([[0.0], [WN**2]]),
                        np.array([[1.0, 0.0]]), np.zeros((1, 1)))


def build_plant():
    """Inputs 'force_reference' (-> 2nd order) and 'load_velocity' (-> integrator);
    outputs 'force', 'load_position' and the 2-vector 'both'."""
    b = DiagramBuilder()
    osc = b.AddSystem(second_order())
    osc.set_name("osc")
    integ = b.AddSystem(Integrator(1))
    integ.set_name("load")
    from pydrake.systems.primitives import Multiplexer
    mux = b.AddSystem(Multiplexer([1, 1]))
    b.ExportInput(osc.get_input_port(), "force_reference")
    b.ExportInput(integ.get_input_port(), "load_velocity")
    b.ExportOutput(osc.get_output_port(), "force")
    b.ExportOutput(integ.get_output_port(), "load_position")
    b.Connect(osc.get_output_port(), mux.get_input_port(0))
    b.Connect(integ.get_output_port(), mux.get_input_port(1))
    b.ExportOutput(mux.get_output_port(), "both")
    d = b.Build()
    d.set_name("plant")
    return d


def step_response(t):
    wd = WN * np.sqrt(1 - ZETA**2)
    phi = np.arccos(ZETA)
    return 1 - np.exp(-ZETA * WN * t) * np.sin(wd * t + phi) / np.sqrt(1 - ZETA**2)


def test_constant_callable_and_trajectory_inputs_match_closed_forms():
    d = build_plant()
    r = simulate(d, 1.0, inputs={"force_reference": 1.0, "load_velocity": np.cos},
                 accuracy=1e-9, max_step=1e-2)
    assert isinstance(r, SimulationResult)
    assert r.time[0] == 0.0 and r.time[-1] == pytest.approx(1.0)
    assert np.all(np.diff(r.time) > 0)
    np.testing.assert_allclose(r["force"], step_response(r.time), atol=2e-6)
    np.testing.assert_allclose(r["load_position"], np.sin(r.time), atol=2e-6)
    # a first-order-hold ramp v = 2 t integrates to t^2
    ramp = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.array([[0.0, 2.0]]))
    r2 = simulate(d, 1.0, inputs={"force_reference": 0, "load_velocity": ramp}, log_period=0.1)
    np.testing.assert_allclose(r2.time, np.linspace(0, 1, 11), atol=1e-12)
    np.testing.assert_allclose(r2["load_position"], r2.time**2, atol=1e-9)
    np.testing.assert_allclose(r2["force"], 0.0, atol=0)


def test_signals_shapes_and_to_dict():
    d = build_plant()
    r = simulate(d, 0.2, inputs={"force_reference": 1, "load_velocity": 3.0}, log_period=0.05)
    n = r.time.size
    assert set(r.signals) == {"force", "load_position", "both"}
    assert r.signals["force"].shape == (n, 1)
    assert r["force"].shape == (n,)
    assert r["both"].shape == (n, 2)
    np.testing.assert_allclose(r["both"][:, 1], 3.0 * r.time, atol=1e-9)
    np.testing.assert_allclose(r["both"][:, 0], r["force"], atol=0)
    payload = json.loads(json.dumps(r.to_dict()))
    assert payload["time"][-1] == pytest.approx(0.2)
    assert np.allclose(payload["load_position"], 3.0 * r.time)
    r_only = simulate(d, 0.2, inputs={"force_reference": 1, "load_velocity": 0}, log=["force"])
    assert list(r_only.signals) == ["force"]
    with pytest.raises(KeyError, match="force"):
        r_only["load_position"]


def test_same_diagram_simulates_repeatably():
    d = build_plant()
    kw = dict(inputs={"force_reference": 1, "load_velocity": 0}, log_period=0.01)
    a, b = simulate(d, 0.5, **kw), simulate(d, 0.5, **kw)
    np.testing.assert_array_equal(a["force"], b["force"])


def test_port_name_errors():
    d = build_plant()
    with pytest.raises(ValueError, match=r"unknown input port.*'torque'.*force_reference.*load_velocity"):
        simulate(d, 1, inputs={"torque": 1, "force_reference": 1, "load_velocity": 0})
    with pytest.raises(ValueError, match=r"\['load_velocity'\] are not connected"):
        simulate(d, 1, inputs={"force_reference": 1})
    with pytest.raises(ValueError, match=r"cannot log.*'speed'"):
        simulate(d, 1, inputs={"force_reference": 1, "load_velocity": 0}, log=["speed"])
    with pytest.raises(ValueError, match="size 1"):
        simulate(d, 1, inputs={"force_reference": [1, 2], "load_velocity": 0})
    with pytest.raises(ValueError, match="t_final"):
        simulate(d, 0.0, inputs={"force_reference": 1, "load_velocity": 0})
    with pytest.raises(ValueError, match="integrator"):
        simulate(d, 1, inputs={"force_reference": 1, "load_velocity": 0}, integrator="rk99")


def test_defaults_zero_fixes_missing_inputs_at_zero():
    d = build_plant()
    r = simulate(d, 0.3, inputs={"force_reference": 1.0}, defaults="zero", log_period=0.1)
    np.testing.assert_allclose(r["load_position"], 0.0, atol=0)
    np.testing.assert_allclose(r["force"], step_response(r.time), atol=1e-5)


def test_initial_state_vector_and_by_subsystem():
    d = build_plant()
    zero = {"force_reference": 0, "load_velocity": 0}
    r = simulate(d, 0.5, inputs=zero, initial_state={"load": [0.25]}, log_period=0.1)
    np.testing.assert_allclose(r["load_position"], 0.25, atol=0)
    # full vector [y, ydot, x_load]: free oscillation y(t) = e^{-z wn t}(cos wd t + z/sqrt(1-z^2) sin wd t)
    r = simulate(d, 0.5, inputs=zero, initial_state=[1.0, 0.0, -2.0], accuracy=1e-9, log_period=0.05)
    wd = WN * np.sqrt(1 - ZETA**2)
    y = np.exp(-ZETA * WN * r.time) * (np.cos(wd * r.time) + ZETA / np.sqrt(1 - ZETA**2) * np.sin(wd * r.time))
    np.testing.assert_allclose(r["force"], y, atol=1e-6)
    np.testing.assert_allclose(r["load_position"], -2.0, atol=0)
    np.testing.assert_allclose(r.final_state[2], -2.0)
    with pytest.raises(ValueError, match="no subsystem named 'motor'"):
        simulate(d, 0.1, inputs=zero, initial_state={"motor": [1.0]})
    with pytest.raises(ValueError, match="2 entries.*3 continuous"):
        simulate(d, 0.1, inputs=zero, initial_state=[1.0, 2.0])


def test_state_owners_maps_global_indices_to_leaves():
    owners = state_owners(build_plant())
    assert [(o.path, o.start, o.size) for o in owners] == [("osc", 0, 2), ("load", 2, 1)]


class _Blowup(LeafSystem):
    """xdot = x^2 (x(0)=1 gives x = 1/(1-t), infinite at t = 1), or NaN/exception modes."""

    def __init__(self, mode="square"):
        super().__init__()
        self.mode = mode
        self.DeclareContinuousState(1)
        self.DeclareVectorOutputPort("x", 1, self._out, prerequisites_of_calc={self.all_state_ticket()})

    def _out(self, context, out):
        out.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector()[0]
        t = context.get_time()
        if self.mode == "nan":
            v = 1.0 + np.sqrt(0.5 - x) if x <= 0.5 else np.nan   # NaN once x passes 0.5
        elif self.mode == "raise":
            if t > 0.3:
                raise RuntimeError("model evaluation failed")
            v = 1.0
        else:
            v = x * x
        derivatives.get_mutable_vector().SetAtIndex(0, v)


def _blowup_diagram(mode):
    b = DiagramBuilder()
    other = b.AddSystem(Integrator(2))
    other.set_name("bystander")
    s = b.AddSystem(_Blowup(mode))
    s.set_name(f"blowup_{mode}")
    b.ExportInput(other.get_input_port(), "u")
    b.ExportOutput(s.get_output_port(), "x")
    return b.Build()


def test_divergence_names_time_system_and_state():
    d = _blowup_diagram("square")
    with pytest.raises(SimulationError) as info:
        simulate(d, 2.0, inputs={"u": [0, 0]}, initial_state={"blowup_square": [1.0]},
                 divergence_limit=1e6)
    e = info.value
    assert isinstance(e, RuntimeError)
    assert e.system == "blowup_square" and e.state_index == 0 and e.global_index == 2
    assert e.value > 1e6
    # x = 1/(1-t) exceeds 1e6 at t = 1 - 1e-6; detected at the end of that step
    assert 1 - 1e-6 <= e.time < 1.0
    assert "blowup_square" in str(e) and "t = " in str(e)


def test_nan_derivative_is_reported_not_hung():
    d = _blowup_diagram("nan")
    with pytest.raises(SimulationError) as info:
        simulate(d, 2.0, inputs={"u": [0, 0]})
    e = info.value
    assert e.system == "blowup_nan" and e.state_index == 0
    assert 0.3 < e.time < 0.5      # x reaches 0.5 between t = 0.3 and 0.5 (xdot in [1, 1.71])
    # a fixed-step integrator steps into the NaN and the monitor reports the state. A diagram of
    # LeafSystems without scalar conversion cannot be cloned, so it is used once: build another.
    with pytest.raises(ValueError, match="cannot be cloned"):
        simulate(d, 2.0, inputs={"u": [0, 0]})
    d = _blowup_diagram("nan")
    with pytest.raises(SimulationError, match="not finite") as info:
        simulate(d, 2.0, inputs={"u": [0, 0]}, integrator="runge_kutta2", max_step=1e-3)
    assert info.value.system == "blowup_nan"


def test_integrator_failure_becomes_simulation_error_with_time():
    d = _blowup_diagram("raise")
    with pytest.raises(SimulationError, match="model evaluation failed") as info:
        simulate(d, 1.0, inputs={"u": [0, 0]}, max_step=0.01)
    assert 0.3 <= info.value.time <= 0.31


def test_discrete_diagram_zero_order_hold():
    b = DiagramBuilder()
    zoh = b.AddSystem(ZeroOrderHold(0.1, 1))
    b.ExportInput(zoh.get_input_port(), "u")
    b.ExportOutput(zoh.get_output_port(), "y")
    d = b.Build()
    r = simulate(d, 1.0, inputs={"u": lambda t: t}, log_period=0.05)
    # Drake publishes at the end of the step that reaches t_k = 0.1 k and updates the hold at
    # the start of the next one, so the sample logged at t_k still shows u(t_{k-1}).
    expected = np.maximum(np.ceil(r.time / 0.1 - 1e-9) - 1, 0) * 0.1
    np.testing.assert_allclose(r["y"], expected, atol=1e-12)


# --------------------------------------------------------------------------- step statistics

def _lag():
    """x' = u - x: one continuous state, one input."""
    b = DiagramBuilder()
    lag = b.AddSystem(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    lag.set_name("lag")
    b.ExportInput(lag.get_input_port(), "u")
    b.ExportOutput(lag.get_output_port(), "y")
    return b.Build()


@pytest.mark.parametrize("scheme, evals_per_step", [("explicit_euler", 1), ("runge_kutta2", 2)])
def test_fixed_step_run_takes_t_over_h_steps(scheme, evals_per_step):
    r = simulate(_lag(), 1.0, inputs={"u": 1.0}, integrator=scheme, max_step=0.01)
    s = r.stats
    assert s.steps == 100 and s["steps"] == 100
    assert s.derivative_evaluations == evals_per_step * 100
    assert s.step_shrinkages_error_control == 0 and s.sliver_steps == 0
    assert s.smallest_step == pytest.approx(0.01, rel=1e-9)
    assert s.largest_step == pytest.approx(0.01, rel=1e-9)
    assert s.median_step == pytest.approx(0.01, rel=1e-9)
    assert 0.0 <= s.smallest_step_time < 1.0
    assert s.wall_time == r.wall_time
    assert s.discrete_updates == 0
    assert set(s.to_dict()) >= {"steps", "derivative_evaluations", "smallest_step",
                                "smallest_step_time", "wall_time"}


def test_rk3_evaluates_three_derivatives_per_attempted_step():
    # Drake's RK3: 3 evaluations per attempt; a rejected attempt is retried smaller
    r = simulate(_lag(), 1.0, inputs={"u": lambda t: np.sin(40 * t)}, accuracy=1e-7,
                 max_step=0.05)
    s = r.stats
    assert s.steps > 20
    assert s.derivative_evaluations == 3 * (s.steps + s.step_shrinkages_error_control)
    assert s.smallest_step <= s.median_step <= s.largest_step <= 0.05 * 1.01
    assert s.smallest_adapted_step >= s.smallest_step - 1e-15


def test_discrete_updates_are_counted():
    b = DiagramBuilder()
    zoh = b.AddSystem(ZeroOrderHold(0.1, 1))
    b.ExportInput(zoh.get_input_port(), "u")
    b.ExportOutput(zoh.get_output_port(), "y")
    r = simulate(b.Build(), 1.0, inputs={"u": lambda t: t})
    assert r.stats.discrete_updates == 10          # t = 0, 0.1, ..., 0.9


def test_diagnose_arguments_are_checked():
    with pytest.raises(ValueError, match="diagnose must be"):
        simulate(_lag(), 1.0, inputs={"u": 1.0}, diagnose="yes")
    with pytest.raises(ValueError, match="diagnose=True"):
        simulate(_lag(), 1.0, inputs={"u": 1.0}, diagnose_options={"min_steps": 2})
    with pytest.raises(ValueError, match="unknown diagnose option"):
        simulate(_lag(), 1.0, inputs={"u": 1.0}, diagnose=True, diagnose_options={"bogus": 1})
    with pytest.raises(ValueError, match="collapse_fraction"):
        simulate(_lag(), 1.0, inputs={"u": 1.0}, diagnose=True,
                 diagnose_options={"collapse_fraction": 2.0})
    assert simulate(_lag(), 0.1, inputs={"u": 1.0}).diagnostics is None
