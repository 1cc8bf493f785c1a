"""Run protocols shared by the papers' reproduction report and the cross-actuator benchmark.

A protocol is a choice the papers leave open, fixed once before computing (never tuned to match a
published number). The ones here are read by both :mod:`analysis.reproduce` and
:mod:`analysis.benchmark` (and :mod:`analysis.design`), so that the same case gives the same
number in every table:

* :data:`ARM_COLLISION_RUN` -- the integration of every arm-collision run ("Actuators for
  Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"): the figures'
  3 s, error-controlled RK3 at accuracy 1e-4 (``benchmarks/arm_collision.py``: 1e-3 is within
  0.05 % on the MIF).

The PREHydrA's linearization angle and the knee moment arm there are the case's
(:data:`diagrams.cases.prehydra.PREHYDRA_DESIGN_ANGLE`,
:func:`diagrams.cases.prehydra.prehydra_design_arm`).
"""

from __future__ import annotations

__all__ = ["ARM_COLLISION_RUN", "arm_run_options"]

#: Integration of the arm-collision runs: simulated time [s] (the figures show 0-3 s, impact
#: after 2 s), integrator and its accuracy.
ARM_COLLISION_RUN = dict(t_final=3.0, integrator="rk3", accuracy=1e-4)


def arm_run_options() -> dict:
    """``simulate_arm_collision`` keyword arguments of :data:`ARM_COLLISION_RUN` (a copy)."""
    return dict(ARM_COLLISION_RUN)
