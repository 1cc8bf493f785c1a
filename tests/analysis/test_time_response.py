"""step_metrics (python-control step_info keys) on a simulated step; rmse, max_abs."""

import control
import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem

from simulation.simulator import simulate
from analysis.time_response import STEP_INFO_KEYS, max_abs, rmse, step_metrics

WN, ZETA = 20.0, 0.3


def simulated_step():
    b = DiagramBuilder()
    lin = b.AddSystem(LinearSystem(np.array([[0.0, 1.0], [-WN**2, -2 * ZETA * WN]]),
                                   np.array([[0.0], [WN**2]]), np.array([[1.0, 0.0]]),
                                   np.zeros((1, 1))))
    b.ExportInput(lin.get_input_port(), "force_reference")
    b.ExportOutput(lin.get_output_port(), "force")
    r = simulate(b.Build(), 2.0, inputs={"force_reference": 1.0}, log_period=1e-4, accuracy=1e-10)
    return r.time, r["force"]


def test_step_metrics_match_closed_form_and_step_info():
    t, y = simulated_step()
    m = step_metrics(t, y, final_value=1.0)
    assert set(m) == set(STEP_INFO_KEYS)
    os_closed = 100 * np.exp(-np.pi * ZETA / np.sqrt(1 - ZETA**2))
    assert m["Overshoot"] == pytest.approx(os_closed, rel=1e-4)
    assert m["PeakTime"] == pytest.approx(np.pi / (WN * np.sqrt(1 - ZETA**2)), abs=1e-4)
    assert m["Peak"] == pytest.approx(1 + os_closed / 100, rel=1e-6)
    assert m["SteadyStateValue"] == 1.0 and m["Undershoot"] == 0.0
    # python-control's step_info on the transfer function (its own step response, on a fine
    # grid: its default grid is too coarse for a 1e-3 comparison)
    ref = control.step_info(control.tf([WN**2], [1, 2 * ZETA * WN, WN**2]),
                            np.linspace(0, 2.0, 40001))
    for key in ("RiseTime", "SettlingTime", "Overshoot", "Peak", "PeakTime"):
        assert m[key] == pytest.approx(ref[key], rel=1e-3, abs=1e-4), key
    # delegation: identical to control.step_info on the same arrays
    direct = control.step_info(y, timepts=t, final_output=1.0)
    assert m == pytest.approx({k: float(direct[k]) for k in STEP_INFO_KEYS})


def test_thresholds_and_offset_step():
    t, y = simulated_step()
    wide = step_metrics(t, y, final_value=1.0, settling_threshold=0.05, rise_limits=(0.05, 0.95))
    narrow = step_metrics(t, y, final_value=1.0)
    assert wide["SettlingTime"] < narrow["SettlingTime"]
    assert wide["RiseTime"] > narrow["RiseTime"]
    # a step from 5 to 6 has the same shape metrics as one from 0 to 1
    off = step_metrics(t, y + 5.0, final_value=6.0, initial_value=5.0)
    for key in ("RiseTime", "SettlingTime", "Overshoot", "PeakTime"):
        assert off[key] == pytest.approx(narrow[key], rel=1e-9), key
    assert off["SteadyStateValue"] == pytest.approx(6.0)
    assert off["SettlingMax"] == pytest.approx(narrow["SettlingMax"] + 5.0)
    # default final value: the last sample
    assert step_metrics(t, y)["SteadyStateValue"] == pytest.approx(y[-1])


def test_step_metrics_input_validation():
    with pytest.raises(ValueError, match="same length"):
        step_metrics([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match="increasing"):
        step_metrics([0, 2, 1], [0, 1, 1])
    with pytest.raises(ValueError, match="NaN"):
        step_metrics([0, 1, 2], [0, np.nan, 1])
    with pytest.raises(ValueError, match="rise_limits"):
        step_metrics([0, 1, 2], [0, 1, 1], rise_limits=(0.9, 0.1))


def test_rmse_and_max_abs():
    t = np.linspace(0, 1, 1001)
    a = np.sin(2 * np.pi * t)
    assert rmse(a, a) == 0.0
    assert rmse(a, a + 0.3) == pytest.approx(0.3)
    assert rmse(a[:-1], np.zeros(1000)) == pytest.approx(1 / np.sqrt(2), rel=1e-12)
    assert max_abs([-3.0, 2.0]) == 3.0
    with pytest.raises(ValueError, match="shapes"):
        rmse([1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match="empty"):
        max_abs([])


def test_step_input_drives_simulate_and_step_metrics():
    """step_input (issue 30 #5) instead of a hand-written lambda: the ESEA's force step of
    1 N at 10 ms, then its metrics; the input is 0 before the step and 1 from it on."""
    from analysis import simulate, step_input, step_metrics
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
    from diagrams.esea import build_esea
    u = step_input(1.0, 0.01)
    assert (u(0.0), u(0.00999), u(0.01), u(1.0)) == (0.0, 0.0, 1.0, 1.0)
    r = simulate(build_esea(LEAL_JUNIOR_2016_ESEA), 0.1, inputs={"force_reference": u},
                 log=["force"])
    assert abs(r["force"][r.time < 0.01]).max() < 1e-9
    m = step_metrics(r.time - 0.01, r["force"], initial_value=0.0)
    assert m["SteadyStateValue"] == pytest.approx(1.0, rel=0.05)
    with pytest.raises(ValueError, match="step_input\\(\\): t_step"):
        step_input(1.0, float("nan"))
