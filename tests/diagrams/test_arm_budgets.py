"""The arm-collision runner stops within its budgets with a SimulationError that says why."""

import pytest

from diagrams.arm_safety import simulate_arm_collision
from drake_actuators.simstats import SimulationError


def test_step_budget_stops_the_run_and_names_the_time():
    with pytest.raises(SimulationError, match=r"stopped at t = 0\.1\d* s of 3 s .*step budget "
                                              r"max_steps = 100 exceeded") as e:
        simulate_arm_collision("cea", max_steps=100)
    assert 0.05 < e.value.time < 0.2          # ~1 step per 1 ms sample: 128 steps


def test_wall_time_budget_stops_the_run():
    with pytest.raises(SimulationError, match="wall-time budget max_wall_time = 1e-06 s"):
        simulate_arm_collision("cea", max_wall_time=1e-6)


@pytest.mark.parametrize("kw", [dict(max_steps=0), dict(max_steps=2.5), dict(max_wall_time=0.0),
                                dict(max_wall_time=float("nan")), dict(t_final=-1.0),
                                dict(accuracy=True)])
def test_bad_budgets_and_times_are_value_errors(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        simulate_arm_collision("cea", **kw)
