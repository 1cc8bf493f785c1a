"""Step diagnostics: collapse windows, the state that dominates the error estimate, leaf costs."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from analysis import profile_steps, simulate
from simulation.diagnostics import StepProfile, collapse_windows, time_weighted_median
from simulation.stats import sliver_mask

STIFF_START, STIFF_END, TAU_STIFF = 0.4, 0.45, 1e-5


class _Lag(LeafSystem):
    """x' = (u - x) / tau(t): tau = 1 s, except TAU_STIFF inside [STIFF_START, STIFF_END)."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(1)
        self.DeclareVectorInputPort("u", 1)
        self.DeclareVectorOutputPort(
            "y", 1, lambda c, o: o.SetFromVector(c.get_continuous_state_vector().CopyToVector()))

    def DoCalcTimeDerivatives(self, context, derivatives):
        t = context.get_time()
        tau = TAU_STIFF if STIFF_START <= t < STIFF_END else 1.0
        x = context.get_continuous_state_vector()[0]
        u = self.get_input_port(0).Eval(context)[0]
        derivatives.get_mutable_vector().SetAtIndex(0, (u - x) / tau)


class _Oscillator(LeafSystem):
    """A slow, smooth second state pair driven by the lag: x'' = -x + f."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(2)
        self.DeclareVectorInputPort("f", 1)

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector().CopyToVector()
        f = self.get_input_port(0).Eval(context)[0]
        derivatives.get_mutable_vector().SetFromVector([x[1], -x[0] + f])


def _stiff_diagram():
    b = DiagramBuilder()
    osc = b.AddNamedSystem("osc", _Oscillator())
    lag = b.AddNamedSystem("lag", _Lag())
    b.ExportInput(lag.get_input_port(0), "u")
    b.Connect(lag.get_output_port(0), osc.get_input_port(0))
    b.ExportOutput(lag.get_output_port(0), "y")
    d = b.Build()
    d.set_name("stiff")
    return d


def test_profile_steps_finds_the_stiff_window_and_its_leaf():
    p = profile_steps(_stiff_diagram(), 0.6, inputs={"u": lambda t: np.sin(3 * t)},
                      accuracy=1e-6, max_step=0.01, error_samples=40, timing_samples=2,
                      timing_repeats=3)
    assert isinstance(p, StepProfile)
    # outside the window the step is at max_step: that is the time-weighted median
    assert p.median_step == pytest.approx(0.01, rel=1e-6)
    assert p.threshold == pytest.approx(1e-4, rel=1e-6)
    assert len(p.windows) == 1
    w = p.windows[0]
    # the window spans the stiff interval (to within the step that enters/leaves it)
    assert STIFF_START - 0.01 <= w.t_start <= STIFF_START + 1e-4
    assert STIFF_END - 1e-4 <= w.t_end <= STIFF_END + 0.01
    # explicit RK3 is stability-limited at h ~ tau: ~ (0.05 s / 1e-5 s) / 2.5 steps
    assert 1000 < w.steps < 5000
    assert w.steps == p.steps_in_windows
    assert p.steps_in_windows / p.stats.steps > 0.9
    # the lag's state (global index 2: the oscillator was added first) dominates the error
    assert w.dominant[0].system == "lag"
    assert w.dominant[0].state_index == 0 and w.dominant[0].global_index == 2
    assert w.dominant[0].share >= 0.9
    assert w.analysed_steps == 40
    # error control keeps the (recomputed) error norm just below the accuracy
    assert 0.05 < w.error_ratio <= 1.0
    # the stiff mode's rate is 1 / tau and holds the RK3 step at its stability limit (2.5)
    assert w.fastest_rate == pytest.approx(1 / TAU_STIFF, rel=1e-3)
    assert w.fastest_mode[0].system == "lag" and w.fastest_mode[0].share > 0.99
    assert 1.5 < w.h_lambda < 2.6
    # the recomputed RK3 step is the one Drake took
    assert p.reproduction_error < 1e-9
    names = {lt.system for lt in p.leaf_timings}
    assert {"lag", "osc", "input:u"} <= names
    lag = next(lt for lt in p.leaf_timings if lt.system == "lag")
    assert lag.has_continuous_state and lag.derivatives_us >= 0.0
    assert p.derivative_us >= 0.0
    text = str(p)
    assert "lag[0]" in text and "t_start" in text and "leaf" in text
    assert p.step_times[0] == 0.0 and p.step_times[-1] == pytest.approx(0.6)


def test_simulate_diagnose_returns_the_same_run_with_a_profile():
    kw = dict(inputs={"u": 1.0}, accuracy=1e-6, max_step=0.01)
    plain = simulate(_stiff_diagram(), 0.42, **kw)
    diag = simulate(_stiff_diagram(), 0.42, diagnose=True,
                    diagnose_options={"timing_samples": 0, "error_samples": 5}, **kw)
    assert diag.stats.steps == plain.stats.steps
    assert diag.stats.derivative_evaluations == plain.stats.derivative_evaluations
    np.testing.assert_array_equal(diag["y"], plain["y"])
    assert diag.diagnostics.leaf_timings == []
    assert diag.diagnostics.windows and diag.diagnostics.windows[0].analysed_steps == 5


def test_smooth_fixed_step_run_has_no_window():
    p = profile_steps(_stiff_diagram(), 0.3, inputs={"u": 1.0}, integrator="runge_kutta2",
                      max_step=0.01, timing_samples=0)
    assert p.accuracy is None and p.windows == [] and p.steps_in_windows == 0
    assert p.stats.steps == 30 and p.stats.derivative_evaluations == 60


def test_collapse_windows_on_known_steps():
    h = [0.01] * 10 + [1e-5] * 20 + [0.01] * 10 + [1e-5] * 2 + [0.01] * 5 \
        + [1e-5] * 4 + [0.01] + [1e-5] * 4 + [0.01] * 10
    t = np.concatenate([[0.0], np.cumsum(h)])
    ref, thr, groups = collapse_windows(t, collapse_fraction=0.01, max_gap_steps=1, min_steps=3)
    assert ref == pytest.approx(0.01) and thr == pytest.approx(1e-4)
    # 20 short steps; the 2-step run is too short; 4 + 4 bridged over one long step
    assert groups == [(10, 29), (47, 55)]
    _, _, g2 = collapse_windows(t, 0.01, max_gap_steps=0, min_steps=3)
    assert g2 == [(10, 29), (47, 50), (52, 55)]


def test_time_weighted_median_and_slivers():
    assert time_weighted_median([1e-5] * 1000 + [0.01] * 10) == 0.01
    assert time_weighted_median([1.0, 2.0, 3.0]) == 2.0
    t = np.array([0.0, 0.5, 1.0 - 2.2e-16, 1.0, 1.5])
    np.testing.assert_array_equal(sliver_mask(t), [False, False, True, False])


def test_profile_steps_rejects_bad_options():
    with pytest.raises(ValueError, match="collapse_fraction"):
        profile_steps(_stiff_diagram(), 0.1, inputs={"u": 1.0}, collapse_fraction=0.0)
    with pytest.raises(ValueError, match="min_steps"):
        profile_steps(_stiff_diagram(), 0.1, inputs={"u": 1.0}, min_steps=0)
    with pytest.raises(ValueError, match="sets diagnose"):
        profile_steps(_stiff_diagram(), 0.1, inputs={"u": 1.0}, diagnose=True)


def test_arm_run_info_has_the_step_statistics():
    from analysis.arm_collision import simulate_arm_collision
    r = simulate_arm_collision("cea", "constrained", t_final=0.05, accuracy=1e-4, compiled=False)
    info = r.info
    assert info["steps"] > 0 and info["derivative_evaluations"] >= 3 * info["steps"]
    assert 0.0 < info["smallest_step"] <= info["largest_step"] <= 1e-3 * 1.01
    assert 0.0 <= info["smallest_step_time"] < 0.05
    assert info["discrete_updates"] == 50            # the 1 kHz controller samples
    assert info["wall_time"] == r.wall_time


class _Blowup(LeafSystem):
    """x' = x^2 from x(0) = 1: finite-time blow-up at t = 1."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(1)

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector()[0]
        derivatives.get_mutable_vector().SetAtIndex(0, x * x)


def test_a_failed_run_carries_its_step_statistics_and_profile():
    from analysis import SimulationError
    b = DiagramBuilder()
    b.AddNamedSystem("blowup", _Blowup())
    d = b.Build()
    with pytest.raises(SimulationError) as info:
        simulate(d, 2.0, initial_state=[1.0], max_step=0.05, divergence_limit=1e6,
                 diagnose=True, diagnose_options={"error_samples": 10})
    err = info.value
    assert err.system == "blowup" and err.time < 1.0
    assert err.stats is not None and err.stats.steps > 10
    # the step shrinks as x grows: the smallest one is the last few before the blow-up
    assert err.stats.smallest_step_time > 0.9
    assert err.diagnostics is not None and err.diagnostics.leaf_timings == []
    assert err.diagnostics.run_dominant[0].system == "blowup"
