"""Run protocols shared by the papers' reproduction report and the cross-actuator benchmark.

A protocol is a choice the papers leave open, fixed once before computing (never tuned to match a
published number). The ones here are read by both :mod:`analysis.reproduce` and
:mod:`analysis.benchmark` (and :mod:`analysis.design`), so that the same case gives the same
number in every table:

* :data:`ARM_COLLISION_RUN` -- the integration of every arm-collision run ("Actuators for
  Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"): the figures'
  3 s, error-controlled RK3 at accuracy 1e-4 (``benchmarks/arm_collision.py``: 1e-3 is within
  0.05 % on the MIF);
* :data:`PREHYDRA_DESIGN_ANGLE` -- the PREHydrA's linearization angle ("Design, Control and
  Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration Exoskeleton
  Technology", Sec. IV-B) and :func:`prehydra_design_arm`, the knee moment arm there.
"""

from __future__ import annotations

import numpy as np

from drake_actuators.mechanical.linkage import PREHYDRA_KNEE, moment_arm

__all__ = ["ARM_COLLISION_RUN", "arm_run_options", "PREHYDRA_DESIGN_ANGLE",
           "prehydra_design_arm"]

#: Integration of the arm-collision runs: simulated time [s] (the figures show 0-3 s, impact
#: after 2 s), integrator and its accuracy.
ARM_COLLISION_RUN = dict(t_final=3.0, integrator="rk3", accuracy=1e-4)

#: [rad] Sec. IV-B: the angle at which the PREHydrA's force loop is linearized and designed.
PREHYDRA_DESIGN_ANGLE = -16 * np.pi / 180


def arm_run_options() -> dict:
    """``simulate_arm_collision`` keyword arguments of :data:`ARM_COLLISION_RUN` (a copy)."""
    return dict(ARM_COLLISION_RUN)


def prehydra_design_arm() -> float:
    """r(theta) [m] of the PREHydrA knee at :data:`PREHYDRA_DESIGN_ANGLE`."""
    return float(moment_arm(PREHYDRA_KNEE, PREHYDRA_DESIGN_ANGLE))
