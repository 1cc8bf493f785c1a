"""The arm-collision runner of the arm-safety study and its metrics: maximum impact force (MIF)
and tracking RMSE.

"Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study",
Sec. 6.3: :func:`simulate_arm_collision` builds the collision diagram of
:mod:`diagrams.arm_safety` (:func:`~diagrams.arm_safety.build_logged_arm_collision`), runs it
(error-controlled RK3 by default, the diagram compiled, within wall-time and step budgets) and
returns an :class:`ArmRun` of the logged signals; :func:`max_impact_force` (MIF, Sec. 6.3.2) and
:func:`tracking_rmse` (Sec. 6.3.1) are the two numbers the paper compares, against
:data:`ISO_HEAD_LIMIT`, the ISO/TS 15066 quasi-static limit on the skull and forehead;
:func:`arm_effective_mass` is the arm's mass at the end effector for the standard's two-body model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from analysis.iso15066 import BODY_REGIONS, effective_mass_of_joint
from diagrams.arm_safety import (ArmSafetyParams, arm_context, build_logged_arm_collision,
                                 make_actuator)
from diagrams.cases.arm_safety import ARM_SAFETY
from simulation.introspection import vector_output_names
from simulation.simulator import simulate

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterable

    from numpy.typing import ArrayLike

    from diagrams.arm_actuator import ArmActuator
    from drake_actuators.human.head import CoveringParams

__all__ = ["ArmRun", "simulate_arm_collision", "max_impact_force", "tracking_rmse",
           "ISO_HEAD_LIMIT", "CHUNK_PERIODS", "DEFAULT_LOG", "arm_effective_mass"]

#: ISO/TS 15066:2016 maximum quasi-static force on the skull and forehead (Table A.2), the limit
#: the paper applies to the head (Sec. 6.3.2) [N]: 130.
ISO_HEAD_LIMIT = BODY_REGIONS["skull_forehead"].max_force


@dataclass
class ArmRun:
    """Logged signals of one simulation (arrays over ``time``) and its wall time [s].

    ``info`` holds the run's step statistics
    (:meth:`simulation.stats.StepStats.to_dict`, the same fields as
    ``analysis.simulate``'s ``result.stats``): ``steps``, ``derivative_evaluations``,
    ``smallest_step`` and ``smallest_step_time`` [s], ``median_step``, ``largest_step``,
    ``step_shrinkages_error_control``, ``discrete_updates``, ``wall_time``, ...
    """

    time: np.ndarray
    signals: dict
    wall_time: float
    params: ArmSafetyParams = ARM_SAFETY
    info: dict = field(default_factory=dict)

    def __getitem__(self, k):
        return self.signals[k]

    @property
    def mif(self) -> float:
        return max_impact_force(self.time, self.signals["contact_force"])

    @property
    def rmse(self) -> float:
        return tracking_rmse(self.time, self.signals["desired"][0], self.signals["angle"])


#: The collision runner checks its budgets every this many controller periods (16 ms).
CHUNK_PERIODS = 16

DEFAULT_LOG = ("angle", "desired", "contact_force", "actuator_torque", "motor_torque",
               "friction_torque", "friction_estimate")


def simulate_arm_collision(actuator: ArmActuator | str = "cea", head: str = "constrained",
                           covering: CoveringParams | None = None, reaction: str = "none",
                           drd: float = 0.025, params: ArmSafetyParams = ARM_SAFETY,
                           seed: int = 0, t_final: float = 3.0, accuracy: float = 1e-3,
                           max_step: float | None = None, integrator: str = "rk3",
                           log: Iterable[str] = DEFAULT_LOG, arm: str = "leaf",
                           contact_lever: str = "small_angle",
                           compiled: bool = True, max_wall_time: float = 600.0,
                           max_steps: int = 5_000_000) -> ArmRun:
    """Build and simulate the collision diagram; logs every integrator step.

    ``compiled=True`` (the default) runs the diagram's continuous leaves (the encoder
    included, through its ``compiled_form``) fused into C++ ``SymbolicVectorSystem``s and its
    1 kHz controller and detector fused into one update -- in C++ for the CEA (a
    ``ZeroOrderHold`` sampling a ``SymbolicVectorSystem``), generated Python for the larger
    SEA/PA/HPEA controllers (:func:`simulation.compiled.compile_diagram`): the same
    equations, without a Python call per derivative evaluation. Results equal the Python leaves' up to round-off,
    which the stick-slip friction can amplify (the SEA's MIF by ~1 %; docs/DESIGN_NOTES.md).
    ``compiled=False`` runs the Python leaves as built.

    The default error-controlled RK3 (``accuracy`` relative) is what
    ``benchmarks/arm_collision.py`` compares with the paper's fixed-step velocity Verlet.
    The run's step statistics are in ``ArmRun.info`` (the step sizes from the per-step log;
    without a logged signal they are ``nan``).

    The run is :func:`simulation.simulator.simulate`'s chunked mode: no per-step Python monitor
    (it cost ~8 % of a compiled CEA run); budgets checked every :data:`CHUNK_PERIODS`
    controller periods (the run advances in chunks that end on sample instants, where every
    step ends anyway, so the chunking does not change the integration): the run stops with
    :class:`~simulation.stats.SimulationError` (naming the simulated time reached and the
    reason; ``error.result`` holds the simulator's partial result) when its state is not finite
    or exceeds 1e12 in magnitude, after ``max_wall_time`` seconds of wall time, or after
    ``max_steps`` integrator steps (a 3 s run takes 3,000-20,000). ``integrator`` is a name of
    :func:`simulation.simulator.resolve_integrator` (``"rk3"``, ``"runge_kutta3"``, ...).

    ``max_step`` defaults to twice the controllers' sample period: the periodic updates
    already end every step at the next sample instant ``k T``. A maximum step of exactly
    ``T`` made a full-period step end at ``t_k + T``, one ulp short of ``(k+1) T`` half the
    time, and the Simulator then took a 2.2e-16 s step to the update (731 of the CEA run's
    4,032 steps).
    """
    where = f"simulate_arm_collision({actuator!r}, head={head!r})"
    d, _ = build_logged_arm_collision(actuator, head, covering, reaction, drd, params, seed, (),
                                      arm, contact_lever, caller="simulate_arm_collision")
    wanted = set(log)
    names = [n for n in vector_output_names(d) if n in wanted]
    res = simulate(d, t_final, log=names, integrator=integrator, accuracy=accuracy,
                   max_step=2 * params.sample_period if max_step is None else max_step,
                   compiled=compiled, max_wall_time=max_wall_time, max_steps=max_steps,
                   chunk_period=params.sample_period, periods_per_chunk=CHUNK_PERIODS,
                   caller=where)
    sig = {k: (v[:, 0] if v.shape[1] == 1 else v.T) for k, v in res.signals.items()}
    return ArmRun(time=res.time if names else None, signals=sig, wall_time=res.wall_time,
                  params=params, info=res.stats.to_dict())


def max_impact_force(t: ArrayLike, force: ArrayLike) -> float:
    """Maximum impact force (MIF) [N]: the peak of the logged contact force, refined by a
    parabola through the largest sample and its neighbours (the log holds integrator steps)."""
    f = np.asarray(force, float)
    t = np.asarray(t, float)
    i = int(np.argmax(f))
    if f[i] <= 0:
        return 0.0
    if 0 < i < len(f) - 1:
        t0, t1, t2 = t[i - 1:i + 2]
        f0, f1, f2 = f[i - 1:i + 2]
        if f0 > 0 and f2 > 0:
            s = np.array([t0, t1, t2]) - t1   # shifted times: a well-conditioned fit
            c = np.polyfit(s, [f0, f1, f2], 2)
            if c[0] < 0:
                sm = -c[1] / (2 * c[0])
                if s[0] <= sm <= s[2]:
                    return float(max(f1, np.polyval(c, sm)))
    return float(f[i])


def tracking_rmse(t: ArrayLike, desired_angle: ArrayLike, angle: ArrayLike, t_end: float = 2.0,
                  rate: float = 1000.0) -> float:
    """RMSE [rad] of ``desired - actual`` joint angle over ``[0, t_end]`` (Sec. 6.3.1), on a
    uniform ``rate`` grid (linear interpolation of the logged samples)."""
    tg = np.arange(0.0, t_end + 0.5 / rate, 1.0 / rate)
    e = np.interp(tg, t, desired_angle) - np.interp(tg, t, angle)
    return float(np.sqrt(np.mean(e ** 2)))


def arm_effective_mass(actuator) -> float:
    """m_R = I_r1 / L_1^2 [kg] of the arm-safety joint 1 driven by ``actuator`` (a name or an
    ArmActuator): the link, payload and the actuator's own inertia (eq. 7) at the EE
    (:func:`analysis.iso15066.effective_mass_of_joint`)."""
    p = ARM_SAFETY
    inertia = make_actuator(actuator, p).add_to(DiagramBuilder(), arm_context(p)).inertia
    return effective_mass_of_joint(p.arm_inertia + inertia, p.length)
