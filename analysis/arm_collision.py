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

import time as _time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder

from analysis.iso15066 import BODY_REGIONS, effective_mass_of_joint
from diagrams.arm_actuator import ArmContext
from diagrams.arm_safety import (ARM_SAFETY, ArmSafetyParams, build_logged_arm_collision,
                                 make_actuator)
from simulation.compiled import compile_diagram
from drake_actuators.params import check_number
from simulation.stats import SimulationError, StepTracker, drake_aborted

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

    Budgets, checked every :data:`CHUNK_PERIODS` controller periods (the run advances in
    chunks that end on sample instants, where every step ends anyway, so the chunking does not
    change the integration): the run stops with
    :class:`~simulation.stats.SimulationError` (naming the simulated time reached and
    the reason) when its continuous state is not finite or exceeds 1e12 in magnitude, after
    ``max_wall_time`` seconds of wall time, or after ``max_steps`` integrator steps (a 3 s run
    takes 3,000-20,000).

    ``max_step`` defaults to twice the controllers' sample period: the periodic updates
    already end every step at the next sample instant ``k T``. A maximum step of exactly
    ``T`` made a full-period step end at ``t_k + T``, one ulp short of ``(k+1) T`` half the
    time, and the Simulator then took a 2.2e-16 s step to the update (731 of the CEA run's
    4,032 steps).
    """
    for name, value, unit in (("t_final", t_final, "s"), ("accuracy", accuracy, ""),
                              ("max_wall_time", max_wall_time, "s")) + (
                                  (("max_step", max_step, "s"),) if max_step is not None else ()):
        check_number("simulate_arm_collision", name, value, unit, positive=True)
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ValueError(f"simulate_arm_collision: max_steps = {max_steps!r} is not allowed: "
                         "must be an integer >= 1")
    d, loggers = build_logged_arm_collision(actuator, head, covering, reaction, drd, params, seed,
                                            log, arm, contact_lever,
                                            caller="simulate_arm_collision")
    if not isinstance(compiled, bool):
        raise TypeError(f"compiled must be True or False, got {compiled!r}")
    if compiled:
        d = compile_diagram(d)
        loggers = {k: (d.GetSubsystemByName(s.get_name()), r, n)
                   for k, (s, r, n) in loggers.items()}
    sim = Simulator(d)
    ResetIntegratorFromFlags(sim, {"rk3": "runge_kutta3", "rk2": "runge_kutta2",
                                   "rk45": "runge_kutta5", "radau": "radau3",
                                   "implicit_euler": "implicit_euler"}.get(integrator, integrator),
                             max_step if max_step else 2 * params.sample_period)
    integ = sim.get_mutable_integrator()
    if integrator not in ("rk2",):
        integ.set_target_accuracy(accuracy)
    tracker = StepTracker()
    t0, c0 = _time.perf_counter(), _time.process_time()
    deadline = t0 + max_wall_time
    where = f"simulate_arm_collision({actuator!r}, head={head!r})"
    # No per-step Python monitor (it cost ~8 % of a compiled CEA run): the run advances in
    # chunks of CHUNK_PERIODS controller periods and checks its budgets and state between them.
    # The chunk ends fall on sample instants k T, where every step already ends for the
    # periodic update, so the step sequence and the trajectory are those of one AdvanceTo to
    # t_final (bit for bit). The step sizes come from the per-step log (one sample per step).
    T = params.sample_period
    n_chunk = CHUNK_PERIODS
    why = None
    try:
        sim.Initialize()
        k = 0
        while sim.get_context().get_time() < t_final:
            k += n_chunk
            w0 = _time.perf_counter()
            sim.AdvanceTo(min(k * T, t_final))
            now = _time.perf_counter()
            if now > deadline:
                why = f"wall-time budget max_wall_time = {max_wall_time:g} s exceeded"
            elif integ.get_num_steps_taken() > max_steps:
                why = f"step budget max_steps = {max_steps} exceeded"
            else:
                x = sim.get_context().get_continuous_state_vector().CopyToVector()
                if x.size and not np.abs(x).max() <= 1e12:        # False for NaN
                    why = "the continuous state is not finite or exceeds 1e12"
            if why:
                raise RuntimeError(why)
            # keep the wall-time check responsive when the step collapses: a chunk that took
            # more than 0.2 s of wall time halves the next one (down to one period)
            if now - w0 > 0.2 and n_chunk > 1:
                n_chunk = max(1, n_chunk // 2)
                k = int(round(sim.get_context().get_time() / T))
    except SystemExit as err:        # a Drake assertion (pydrake raises SystemExit)
        raise drake_aborted(err, where, sim.get_context().get_time()) from None
    except RuntimeError as err:
        t_fail = sim.get_context().get_time()
        why = why or str(err).splitlines()[0]
        raise SimulationError(f"{where}: stopped at t = {t_fail:.6g} s of {t_final:g} s "
                              f"({integ.get_num_steps_taken()} steps): {why}",
                              time=t_fail) from None
    wall, cpu = _time.perf_counter() - t0, _time.process_time() - c0
    ctx = sim.get_context()
    sig, tt = {}, None
    for k, (sink, row, n) in loggers.items():
        lg = sink.FindLog(ctx)
        t, data = lg.sample_times(), lg.data()[row:row + n]
        # drop repeated time stamps (publish at the initialization and at events)
        keep = np.concatenate([np.diff(t) > 0, [True]])
        tt, data = t[keep], data[:, keep]
        sig[k] = data[0] if n == 1 else data
    for t in (tt if tt is not None else ()):    # no log: the step sizes are not known
        tracker.on_step(float(t))
    return ArmRun(time=tt, signals=sig, wall_time=wall, params=params,
                  info=tracker.stats(sim, wall, cpu).to_dict())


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
    inertia = make_actuator(actuator).add_to(
        DiagramBuilder(), ArmContext(link_inertia=p.arm_inertia)).inertia
    return effective_mass_of_joint(p.arm_inertia + inertia, p.length)
