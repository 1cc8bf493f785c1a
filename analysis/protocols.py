"""Run protocols shared by the papers' reproduction report and the cross-actuator benchmark.

A protocol is a choice the papers leave open, fixed once before computing (never tuned to match a
published number). The ones here are read by both :mod:`analysis.reproduce` and
:mod:`analysis.benchmark` (and :mod:`analysis.design`), so that the same case gives the same
number in every table:

* :func:`arm_run_options` -- the integration of every arm-collision run ("Actuators for
  Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"), its case's
  :data:`diagrams.cases.arm_safety.RUN`: the figures' 3 s, error-controlled RK3 at accuracy 1e-4
  (``benchmarks/arm_collision.py``: 1e-3 is within 0.05 % on the MIF).

The PREHydrA's linearization angle and the knee moment arm there are the case's
(:data:`diagrams.cases.prehydra.PREHYDRA_DESIGN_ANGLE`,
:func:`diagrams.cases.prehydra.prehydra_design_arm`).
"""

from __future__ import annotations

from diagrams.cases import arm_safety as _arm_case

__all__ = ["arm_run_options"]


def arm_run_options() -> dict:
    """``simulate_arm_collision`` keyword arguments of
    :data:`diagrams.cases.arm_safety.RUN` (a copy)."""
    return dict(_arm_case.RUN)
