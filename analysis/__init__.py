"""Analysis of drake-actuators Diagrams: simulate, linearize, frequency/impedance, metrics, plots.

Every public name is loaded on first use (PEP 562 module ``__getattr__``), so ``import analysis``
-- and the command line, which imports :mod:`analysis.cli` and :mod:`analysis.reproduce.registry`
through this package -- stays light: no pydrake, python-control, scipy or matplotlib until a name
that needs them is used. ``from analysis import simulate, linearize`` works as before; so does
``from analysis import closed_form as cf`` (any submodule).

No submodule shares its name with a function exported here: ``analysis.linearize`` is the
function (its module is :mod:`analysis.linearization`), and ``analysis.sweep`` is the module of
:func:`analysis.sweep.sweep` (``from analysis.sweep import sweep``), so ``import analysis.sweep as
s`` gives the module and no custom module class is needed.

The simulator (``simulate``, ``SimulationResult``, ``SimulationError``, ``StepStats``,
``profile_steps``, ``StepProfile``) lives in the run-machinery package :mod:`simulation`, below
the diagrams; it is exported here too, so ``from analysis import simulate`` works as before.
"""

from __future__ import annotations

import importlib

#: Exported name -> submodule that defines it (a dotted name: a module of another package).
_EXPORTS = {
    **dict.fromkeys(("FrequencyData", "frequency_response", "bandwidth", "phase_at", "resonances",
                     "antiresonances", "margins", "output_impedance", "impedance_db",
                     "apparent_inertia"), "frequency"),
    **dict.fromkeys(("linearize", "find_equilibrium"), "linearization"),
    **dict.fromkeys(("dynamic_range", "energy", "energy_per_cycle", "min_resolvable_force",
                     "peak_power", "power_density", "rms"), "metrics"),
    **dict.fromkeys(("simulate", "SimulationResult", "SimulationError", "StepStats",
                     "profile_steps"), "simulation.simulator"),
    **dict.fromkeys(("StepProfile",), "simulation.diagnostics"),
    **dict.fromkeys(("grid_product", "load_results"), "sweep"),
    **dict.fromkeys(("step_input", "step_metrics", "rmse", "max_abs"), "time_response"),
    **dict.fromkeys(("bode_plot", "step_plot", "impedance_plot"), "plots"),
    **dict.fromkeys(("loop_transfer",), "loop"),
    **dict.fromkeys(("simulated_frequency_response",), "excitation"),
    **dict.fromkeys(("compare_readings", "value_needed"), "calibrate"),
}

_PLOTS = ("bode_plot", "step_plot", "impedance_plot")

__all__ = ["simulate", "SimulationResult", "SimulationError", "StepStats", "profile_steps",
           "StepProfile", "linearize", "find_equilibrium",
           "FrequencyData", "frequency_response", "bandwidth", "phase_at", "resonances",
           "antiresonances", "margins", "output_impedance", "impedance_db", "apparent_inertia",
           "step_input", "step_metrics", "rmse", "max_abs", "power_density", "min_resolvable_force",
           "dynamic_range", "energy", "peak_power", "rms", "energy_per_cycle",
           "grid_product", "load_results", "loop_transfer", "simulated_frequency_response",
           "compare_readings", "value_needed", *_PLOTS]

def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is not None:
        value = getattr(importlib.import_module(mod if "." in mod else f"{__name__}.{mod}"),
                        name)
        globals()[name] = value
        return value
    if not name.startswith("__"):
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
