"""Run protocols shared by the papers' reproduction report and the cross-actuator benchmark.

A protocol is a choice the papers leave open, fixed once before computing (never tuned to match a
published number). The ones here are read by both :mod:`analysis.reproduce` and
:mod:`analysis.benchmark` (and :mod:`analysis.design`), so that the same case gives the same
number in every table:

* :func:`arm_run_options` -- the integration of every arm-collision run ("Actuators for
  Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"), its case's
  :data:`diagrams.cases.arm_safety.RUN`: the figures' 3 s, error-controlled RK3 at accuracy 1e-4
  (``benchmarks/arm_collision.py``: 1e-3 is within 0.05 % on the MIF);
* :data:`PREHYDRA_DESIGN_ANGLE` -- the PREHydrA's linearization angle ("Design, Control and
  Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration Exoskeleton
  Technology", Sec. IV-B) and :func:`prehydra_design_arm`, the knee moment arm there.
"""

from __future__ import annotations

import numpy as np

from diagrams.cases import arm_safety as _arm_case
from drake_actuators.mechanical.linkage import PREHYDRA_KNEE, moment_arm

__all__ = ["arm_run_options", "PREHYDRA_DESIGN_ANGLE",
           "prehydra_design_arm"]

#: [rad] Sec. IV-B: the angle at which the PREHydrA's force loop is linearized and designed.
PREHYDRA_DESIGN_ANGLE = -16 * np.pi / 180


def arm_run_options() -> dict:
    """``simulate_arm_collision`` keyword arguments of
    :data:`diagrams.cases.arm_safety.RUN` (a copy)."""
    return dict(_arm_case.RUN)


def prehydra_design_arm() -> float:
    """r(theta) [m] of the PREHydrA knee at :data:`PREHYDRA_DESIGN_ANGLE`."""
    return float(moment_arm(PREHYDRA_KNEE, PREHYDRA_DESIGN_ANGLE))
