"""Analysis of drake-actuators Diagrams: simulate, linearize, frequency/impedance, metrics, plots.

Computation functions are imported here; the plotting functions (matplotlib) are loaded on first
use, so ``import analysis`` stays light.
"""

from .frequency import (FrequencyData, antiresonances, apparent_inertia, bandwidth,
                        frequency_response, impedance_db, margins, output_impedance, phase_at,
                        resonances)
from .linearize import find_equilibrium, linearize
from .metrics import (dynamic_range, energy, energy_per_cycle, min_resolvable_force, peak_power,
                      power_density, rms)
from .simulate import SimulationError, SimulationResult, StepStats, simulate
from .diagnostics import StepProfile, profile_steps
from .sweep import grid_product, load_results, sweep
from .time_response import max_abs, rmse, step_metrics

_PLOTS = ("bode_plot", "step_plot", "impedance_plot")

__all__ = ["simulate", "SimulationResult", "SimulationError", "StepStats", "profile_steps",
           "StepProfile", "linearize", "find_equilibrium",
           "FrequencyData", "frequency_response", "bandwidth", "phase_at", "resonances",
           "antiresonances", "margins", "output_impedance", "impedance_db", "apparent_inertia",
           "step_metrics", "rmse", "max_abs", "power_density", "min_resolvable_force",
           "dynamic_range", "energy", "peak_power", "rms", "energy_per_cycle", "sweep",
           "grid_product", "load_results", *_PLOTS]


def __getattr__(name):
    if name in _PLOTS:
        from . import plots
        return getattr(plots, name)
    raise AttributeError(f"module 'analysis' has no attribute {name!r}")
