"""Actuator figures of merit: closed-form values and input validation."""

import numpy as np
import pytest

from analysis.metrics import (dynamic_range, energy, energy_per_cycle, mean_power,
                              min_resolvable_force, peak_power, power_density, rms)


def test_power_density_resolution_and_dynamic_range():
    assert power_density(1000.0, 0.2, 4.0) == pytest.approx(50.0)           # 200 W / 4 kg
    np.testing.assert_allclose(power_density([100.0, 200.0], 0.5, 2.0), [25.0, 50.0])
    assert min_resolvable_force(10000.0, 1e-5) == pytest.approx(0.1)       # 10 kN/m * 10 um
    assert dynamic_range(100.0, 0.1) == pytest.approx(1000.0)
    assert dynamic_range(100.0, 0.1, db=True) == pytest.approx(60.0)


@pytest.mark.parametrize("call, match", [
    (lambda: power_density(-1.0, 1.0, 1.0), r"force = -1.0 \[N\] must be finite and > 0"),
    (lambda: power_density(1.0, 1.0, 0.0), r"mass = 0.0 \[kg\]"),
    (lambda: power_density(1.0, np.nan, 1.0), r"speed = nan"),
    (lambda: min_resolvable_force(1.0, -1e-6), r"deflection_resolution"),
    (lambda: min_resolvable_force(np.inf, 1e-6), r"stiffness = inf"),
    (lambda: dynamic_range(1.0, 2.0), r"max_force = 1.0 N must be >= min_force"),
    (lambda: energy([0, 1], [1, 2, 3]), r"equal length"),
    (lambda: energy([0, 0], [1, 2]), r"increasing"),
    (lambda: energy_per_cycle([0, 1], [1, 1], 2.0), r"shorter than one period"),
    (lambda: energy_per_cycle([0, 1], [1, 1], 0.0), r"period = 0.0 \[s\]"),
    (lambda: peak_power([1.0, np.inf]), r"finite"),
])
def test_validation_messages(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_energy_power_rms_closed_forms():
    T = 0.5
    t = np.linspace(0, 2.0, 4001)
    p = 10 * np.sin(2 * np.pi * t / T) ** 2            # mean 5 W
    assert energy(t, p) == pytest.approx(10.0, rel=1e-6)   # 5 W * 2 s
    assert mean_power(t, p) == pytest.approx(5.0, rel=1e-6)
    assert peak_power(p) == pytest.approx(10.0, rel=1e-6)
    x = 3 * np.sin(2 * np.pi * t / T)
    assert rms(t, x) == pytest.approx(3 / np.sqrt(2), rel=1e-6)
    # non-uniform sampling: rms is time weighted
    tn = np.concatenate([np.linspace(0, 1, 11), np.linspace(1.001, 2, 1000)])
    step = np.where(tn <= 1, 0.0, 2.0)       # 0 on [0, 1], 2 on [1.001, 2], ramp in between
    assert rms(tn, step) == pytest.approx(np.sqrt((4 * 0.999 + 4 * 0.001 / 2) / 2), rel=1e-12)
    signed = np.array([1.0, -4.0, 2.0])
    assert peak_power(signed) == 4.0 and peak_power(signed, signed=True) == 2.0


def test_energy_per_cycle():
    T = 0.5
    t = np.linspace(0, 2.2, 2201)                      # 4 complete cycles, boundaries off-grid
    p = 10 * np.sin(2 * np.pi * t / T) + 4.0           # 4 W mean: 2 J per cycle
    e = energy_per_cycle(t, p, T)
    assert e.shape == (4,)
    np.testing.assert_allclose(e, 2.0, rtol=1e-5)
    # shifted start, and absolute value (no regeneration)
    e2 = energy_per_cycle(t, p, T, t_start=0.1234)
    np.testing.assert_allclose(e2, 2.0, rtol=1e-5)
    pure = 10 * np.sin(2 * np.pi * t / T)
    np.testing.assert_allclose(energy_per_cycle(t, pure, T), 0.0, atol=1e-5)
    np.testing.assert_allclose(energy_per_cycle(t, pure, T, absolute=True), 10 * 2 / np.pi * T, rtol=1e-4)
    assert energy_per_cycle(t, p, T).sum() == pytest.approx(energy(t[t <= 2.0], p[t <= 2.0]), rel=1e-6)
