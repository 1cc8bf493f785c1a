"""The linear step metrics of analysis.workspaces.leal_junior_2016.loop_metrics on loops whose
answers are known in closed form, fast and slow (the window is sized from the slowest pole)."""

import math

import control
import pytest

from analysis.workspaces.leal_junior_2016 import loop_metrics


def test_slow_first_order_loop_settles_at_four_time_constants():
    tau = 10.0                                   # s: far beyond a fixed 0.5 s window
    m = loop_metrics(control.tf([1], [tau, 1]))
    assert m["linear_overshoot"] == pytest.approx(0.0, abs=1e-6)
    assert m["linear_settling"] == pytest.approx(-tau * math.log(0.02), rel=2e-3)   # 39.1 s
    assert m["linear_step_window_s"] == pytest.approx(70.0)


def test_slow_and_fast_second_order_overshoot():
    for wn in (0.5, 500.0):                      # rad/s
        z = 0.5
        m = loop_metrics(control.tf([wn ** 2], [1, 2 * z * wn, wn ** 2]))
        assert m["linear_overshoot"] == pytest.approx(
            100 * math.exp(-math.pi * z / math.sqrt(1 - z ** 2)), rel=1e-3)     # 16.3 %
