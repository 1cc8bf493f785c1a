"""The arm-collision runner and its metrics: MIF and RMSE, a short run with contact and a
reaction, and the budgets (a SimulationError that says why)."""

import numpy as np
import pytest

from analysis.arm_collision import (ISO_HEAD_LIMIT, max_impact_force, simulate_arm_collision,
                                    tracking_rmse)
from simulation.stats import SimulationError


def test_mif_and_rmse_helpers():
    t = np.linspace(0, 1, 101)
    f = np.maximum(100 * np.sin(2 * np.pi * 1.3 * t + 0.1), 0)
    assert max_impact_force(t, f) == pytest.approx(100, rel=1e-3)
    assert max_impact_force(t, 0 * t) == 0.0
    assert tracking_rmse(t, t, t + 0.002) == pytest.approx(0.002)


def test_cea_constrained_short_run_contact_and_tao():
    nr = simulate_arm_collision("cea", t_final=2.3)
    tao = simulate_arm_collision("cea", reaction="tao", drd=0.005, t_final=2.3)
    assert nr.mif > ISO_HEAD_LIMIT and tao.mif < nr.mif
    i = np.argmax(nr["contact_force"] > 0)
    assert 2.0 < nr.time[i] < 2.1          # contact after 2 s
    assert np.all(nr["contact_force"] >= 0)


def test_iso_head_limit_is_the_skull_forehead_value():
    from analysis.iso15066 import BODY_REGIONS
    assert ISO_HEAD_LIMIT == BODY_REGIONS["skull_forehead"].max_force == 130.0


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
