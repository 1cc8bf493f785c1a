"""The simulator's budgets (wall time, steps), its chunked mode and the one integrator-name map.

Every run here is stopped by a small budget or ends by itself: no test depends on how fast the
machine is beyond "the call returns".
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Gain, Integrator, LinearSystem, ZeroOrderHold

from simulation.simulator import (INTEGRATORS, SimulationError, SimulationResult,
                                  resolve_integrator, simulate)

T = 1e-3   # the sampled loop's period [s]


def _loop(name, forward, feedback):
    """A one-state loop ``forward`` (exported output "x") -> ``feedback`` -> back; the
    subsystems are named as in the dicts."""
    b = DiagramBuilder()
    chain = [b.AddNamedSystem(k, s) for k, s in (*forward.items(), *feedback.items())]
    for a, c in zip(chain, chain[1:] + chain[:1]):
        b.Connect(a.get_output_port(), c.get_input_port())
    b.ExportOutput(chain[0].get_output_port(), "x")
    d = b.Build()
    d.set_name(name)
    return d


def sampled_loop():
    """x' = -x + u, u = the 1 kHz sample of -5 x: every step ends on k T."""
    return _loop("sampled_loop", {"plant": LinearSystem(np.array([[-1.0]]), np.array([[1.0]]),
                                                       np.array([[1.0]]), np.zeros((1, 1)))},
                 {"gain": Gain(-5.0, 1), "zoh": ZeroOrderHold(T, 1)})


def diverging_loop(rate=50.0):
    """x' = rate x: a positive-feedback loop, |x| grows by e every 1/rate s."""
    return _loop("diverging_loop", {"integrator": Integrator(1)},
                 {"feedback": Gain(rate, 1)})


X0 = {"plant": [1.0]}


@pytest.mark.parametrize("chunk_period", [None, T])
def test_a_mistyped_t_final_stops_on_the_wall_time_budget_with_the_partial_result(chunk_period):
    with pytest.raises(SimulationError, match=r"stopped at t = .* s of 1e\+09 s .*wall-time "
                                              r"budget max_wall_time = 0\.3 s exceeded") as e:
        simulate(sampled_loop(), 1e9, initial_state=X0, max_step=2 * T, max_wall_time=0.3,
                 chunk_period=chunk_period)
    err = e.value
    assert err.budget == "max_wall_time"
    assert 0 < err.time < 1e9
    assert isinstance(err.result, SimulationResult)
    assert err.result.time[0] == 0.0 and err.result.time[-1] == pytest.approx(err.time)
    assert err.result["x"].size == err.result.time.size > 1
    assert err.stats is not None and err.stats.steps > 0


def test_the_step_budget_names_itself_and_keeps_the_steps_taken():
    with pytest.raises(SimulationError, match=r"step budget max_steps = 100 exceeded") as e:
        simulate(sampled_loop(), 10.0, initial_state=X0, max_step=2 * T, max_steps=100)
    err = e.value
    assert err.budget == "max_steps"
    # every step ends on a sample instant (1 ms): ~100 steps reach ~0.1 s
    assert err.time == pytest.approx(0.1, abs=2e-3)
    assert err.result.time[-1] == err.time and err.result.time.size > 90


def test_the_chunked_mode_checks_between_chunks_and_keeps_the_step_sequence():
    d = sampled_loop()
    one = simulate(d, 0.5, initial_state=X0, max_step=2 * T)
    for n in (1, 16):
        chunked = simulate(d, 0.5, initial_state=X0, max_step=2 * T, chunk_period=T,
                           periods_per_chunk=n)
        np.testing.assert_array_equal(chunked.time, one.time)
        np.testing.assert_array_equal(chunked["x"], one["x"])
        assert chunked.stats.steps == one.stats.steps
        assert chunked.stats.smallest_step == one.stats.smallest_step
    with pytest.raises(SimulationError, match=r"stopped at t = 0\.016 s .*max_steps = 10 ") as e:
        simulate(d, 0.5, initial_state=X0, max_step=2 * T, chunk_period=T, max_steps=10)
    assert e.value.budget == "max_steps"       # found at the end of the first 16-period chunk


def test_a_diverging_loop_is_a_simulation_error_with_the_partial_result():
    # fixed steps: |x| passes 1e12 within ~60 steps and the divergence check stops the run
    with pytest.raises(SimulationError, match="diverged") as e:
        simulate(diverging_loop(), 100.0, initial_state={"integrator": [1.0]},
                 integrator="runge_kutta2", max_step=0.01)
    err = e.value
    assert err.budget is None and err.system == "integrator"
    assert err.time < 1.0
    assert err.result is not None and err.result.time[-1] <= err.time


@pytest.mark.parametrize("chunk_period", [None, 0.01])
def test_a_diverging_loop_under_error_control_ends_on_a_small_step_budget(chunk_period):
    """Under error control the growing state's absolute error target collapses the step
    (1.8 million steps to reach |x| = 1e12 at accuracy 1e-6): a small budget ends it."""
    with pytest.raises(SimulationError, match="step budget max_steps = 2000") as e:
        simulate(diverging_loop(), 100.0, initial_state={"integrator": [1.0]}, max_step=0.01,
                 max_steps=2000, chunk_period=chunk_period)
    assert e.value.budget == "max_steps" and e.value.time < 1.0
    assert e.value.result["x"][-1] > 1.0


def test_a_stiff_esea_with_gains_x100_ends_on_its_budgets():
    """The ESEA's PID gains x100 make the loop's poles so fast that the step collapses (a few us):
    2 s of it would take minutes. The budgets stop it with the run so far."""
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA as P
    from diagrams.esea import build_esea
    g = P.gains
    d = build_esea(dataclasses.replace(P, gains=dataclasses.replace(
        g, kp=100 * g.kp, ki=100 * g.ki, kd=100 * g.kd)))
    with pytest.raises(SimulationError, match="step budget max_steps = 300") as e:
        simulate(d, 2.0, inputs={"force_reference": 1.0}, max_steps=300)
    assert e.value.time < 0.01 and e.value.result.time.size == 302
    with pytest.raises(SimulationError, match="wall-time budget max_wall_time = 0.2 s") as e:
        simulate(d, 2.0, inputs={"force_reference": 1.0}, max_wall_time=0.2)
    assert e.value.budget == "max_wall_time" and e.value.time < 2.0


@pytest.mark.parametrize("kw", [dict(max_steps=0), dict(max_steps=2.5), dict(max_steps=True),
                                dict(max_wall_time=0.0), dict(max_wall_time=float("nan")),
                                dict(chunk_period=-1e-3), dict(periods_per_chunk=0),
                                dict(accuracy=0.0), dict(max_step=0.0)])
def test_bad_budgets_are_value_errors_naming_the_option(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        simulate(sampled_loop(), 1.0, **kw)


def test_the_integrator_map_resolves_short_and_drake_names_and_lists_the_allowed():
    assert resolve_integrator("rk3") == "runge_kutta3"
    assert resolve_integrator("radau") == "radau3"
    assert resolve_integrator("runge_kutta5") == "runge_kutta5"
    assert set(INTEGRATORS) == {"rk2", "rk3", "rk45", "radau"}
    for bad in ("rk4", "", None, 3):
        with pytest.raises(ValueError, match=r"unknown integrator .*'rk3' \(runge_kutta3\).*"
                                             r"'runge_kutta3'"):
            resolve_integrator(bad)
    with pytest.raises(ValueError, match="unknown integrator 'nope'"):
        simulate(sampled_loop(), 0.1, integrator="nope")
    d = sampled_loop()
    a = simulate(d, 0.1, initial_state=X0, integrator="rk45")
    b = simulate(d, 0.1, initial_state=X0, integrator="runge_kutta5")
    np.testing.assert_array_equal(a["x"], b["x"])
