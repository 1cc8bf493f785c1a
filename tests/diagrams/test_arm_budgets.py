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


def test_check_number_names_where_and_what():
    import numpy as np

    from drake_actuators.params import check_number
    assert check_number("f()", "x", np.float64(2.5), positive=True) == 2.5
    assert check_number("f()", "x", 0, "s") == 0.0
    for bad in (True, "1", None, float("inf"), float("nan"), [1.0]):
        with pytest.raises(ValueError, match=r"f\(\): x = .* is not allowed: must be a finite"):
            check_number("f()", "x", bad)
    with pytest.raises(ValueError, match=r"must be a finite number > 0"):
        check_number("f()", "x", 0.0, positive=True)
