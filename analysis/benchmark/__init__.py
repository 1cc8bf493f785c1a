"""One benchmark for every actuator: the same metrics, computed by the same code.

Each actuator of the library enters as a :class:`Subject`: a label, where it comes from, and
callables that return its linearized models on a *stated common test*:

``force_loop()``
    the closed force (torque) loop from the reference to the force measured by the actuator's
    own sensor and closed by its own controller, with the output **locked** (Robinson's
    force-bandwidth test; for the rotary links, pressed on a stiff surface), a python-control
    system; ``None`` for a subject without such a loop (``why_not`` says why);
``current_loop()``
    a drive's closed current loop with the output locked, for a subject whose torque mode is
    open loop through its gear (no joint torque sensor: the CPEA); its own column, never the
    torque loop's;
``impedance()``
    ``Z = F / X`` (``tau / theta`` for rotary outputs): the force the environment applies to
    move the output by X, with the controller on and a **zero force reference** (the
    "transparency" test), python-control;
``loop_gain()``
    the open loop L(s) at the controller's output, for the phase margin (optional).

:func:`linear_metrics` computes, uniformly (definitions in :data:`METRIC_DEFINITIONS`):
closed-loop bandwidth and the phase lag there, phase margin, the largest resonance, ``|Z|`` at
1 Hz and 10 Hz, and the apparent inertia in zero-force mode (a fit of ``|Z| = m w^2`` over the
subject's stated band, :func:`analysis.frequency.apparent_inertia`); plus power density and dynamic
range where the subject states a mass, a peak force, a peak speed and a force resolution (else
``None``: "n/a", never a guess).

**Normalisation.** The papers' actuators differ in kind (linear force actuators of a few hundred
N; rotary joints of a few N m) and scale. Every row keeps its native units, and a linear actuator
that states a moment arm r [m/rad] (the joint it was designed for, or a stated common arm) also
gets joint-equivalent values: torque ``r F``, angle ``x / r``, so ``Z_joint = r^2 Z`` and
``m_joint = r^2 m``. Bandwidth, phase and margins are scale-free.

**Shared task** (:data:`TASK`, :func:`task_metrics`): every force-controlled subject tracks the
same smooth torque pulse with its output locked, scaled to a stated fraction of its stated peak
force, simulated on its nonlinear diagram: tracking RMSE, peak and RMS input power, energy per
cycle (with the energy balance checked where the model reports its losses and stored energy),
and the linear model's RMSE on the same reference beside it.

Subjects that have an arm-collision plug-in (``diagrams.arm_actuator.ArmActuator``) also get the
safety and tracking metrics of the arm-safety study (:func:`~analysis.benchmark.arm.arm_metrics`) and, since their 1 kHz
controllers cannot be linearized with the continuous plant, *simulated* frequency metrics
(:func:`~analysis.benchmark.arm.arm_frequency_metrics`: stepped sines, :mod:`analysis.excitation`): position tracking
and the impedance felt at the joint while the controller holds its position.

Each frequency column measures one kind of loop (:data:`COLUMN_KINDS`); a subject without a loop
of that kind gets a word in the cell instead of a number (``none``: it has no such loop;
``unstable``: it has one, unstable; a bound such as ``< 1`` where the measured points bracket no
crossing) and the reason in the notes (:attr:`Subject.why_not`).

The package, one room per part (each imports only the ones above it; this module re-exports the
public names):

* :mod:`~analysis.benchmark.registry` -- :class:`Subject`, the registry :data:`SUBJECTS`, the
  kinds of loop (:data:`COLUMN_KINDS`);
* :mod:`~analysis.benchmark.linear` -- :func:`linear_metrics`;
* :mod:`~analysis.benchmark.task` -- the shared task (:data:`TASK`, :func:`task_metrics`);
* :mod:`~analysis.benchmark.subjects` -- the library's actuators, registered explicitly by
  :func:`builtin_subjects`;
* :mod:`~analysis.benchmark.run` -- :func:`run_benchmark`, :func:`run_task` over a selection;
* :mod:`~analysis.benchmark.arm` -- the arm joints: collision, tracking and ISO metrics, their
  simulated frequency response;
* :mod:`~analysis.benchmark.tables`, :mod:`~analysis.benchmark.figures` -- the output;
* :mod:`~analysis.benchmark.section` -- the report's section (:func:`report_section`).

The run protocols the benchmark shares with the reproduction report (the arm-collision runs'
integration, the PREHydrA's design angle) are in :mod:`analysis.protocols`.
"""

from __future__ import annotations

from analysis.arm_collision import arm_effective_mass
from analysis.benchmark.arm import (ARM_CASES, ARM_EXCITATION, ARM_METRIC_DEFINITIONS,
                                    MIN_COHERENCE, arm_excitation, arm_frequency_metrics,
                                    arm_frequency_point, arm_metrics, arm_point,
                                    build_arm_joint_test, iso_point, iso_speed_check,
                                    merge_arm_frequency)
from analysis.benchmark.figures import benchmark_figures
from analysis.benchmark.linear import METRIC_DEFINITIONS, linear_metrics
from analysis.benchmark.registry import (COLUMN_KINDS, KIND_NAMES, SUBJECTS, Subject,
                                         register_subject)
from analysis.benchmark.run import run_benchmark, run_task, select_subjects
from analysis.benchmark.section import (DESIGN_GRIDS, FAST, FAST_PROTOCOL, ISO_ACTUATORS,
                                        ISO_SPEEDS, report_section)
from analysis.benchmark.subjects import COMMON_MOMENT_ARM, builtin_subjects
from analysis.benchmark.tables import (write_arm_frequency_table, write_arm_table, write_table,
                                       write_task_table)
from analysis.benchmark.task import TASK, TASK_METRIC_DEFINITIONS, task_metrics, task_profile
from analysis.protocols import arm_run_options

__all__ = ["Subject", "SUBJECTS", "register_subject", "linear_metrics", "run_benchmark",
           "arm_metrics", "arm_point", "ARM_CASES", "ARM_METRIC_DEFINITIONS", "iso_speed_check",
           "iso_point", "arm_effective_mass", "arm_run_options", "TASK",
           "TASK_METRIC_DEFINITIONS", "task_profile", "task_metrics", "run_task",
           "write_task_table", "write_arm_table", "benchmark_figures", "report_section",
           "write_table", "METRIC_DEFINITIONS", "builtin_subjects", "COLUMN_KINDS",
           "arm_frequency_point", "arm_frequency_metrics", "merge_arm_frequency",
           "write_arm_frequency_table", "KIND_NAMES", "MIN_COHERENCE", "ARM_EXCITATION",
           "arm_excitation", "build_arm_joint_test", "COMMON_MOMENT_ARM", "select_subjects",
           "DESIGN_GRIDS", "FAST", "FAST_PROTOCOL", "ISO_ACTUATORS", "ISO_SPEEDS"]
