"""Step statistics of a Drake ``Simulator`` run: how many steps, how small, how many evaluations.

The one place that reads Drake's integrator and simulator counters, so every run (of
:func:`simulation.simulator.simulate`, in its per-step or its chunked mode) reports the same
numbers under the same names. It depends on nothing but NumPy, so any layer may use it.

Usage::

    tracker = StepTracker()
    simulator.set_monitor(lambda ctx: tracker.on_step(ctx.get_time()) or EventStatus.Succeeded())
    simulator.Initialize(); simulator.AdvanceTo(t_final)
    stats = tracker.stats(simulator, wall_time)

A Simulator monitor runs once after ``Initialize`` and once after every simulator step (one
accepted integrator step; rejected error-control trials are not steps), so the step sizes it sees
are the differences of successive monitor times. Those include steps shortened to land on a
discrete-update or publish time or on ``t_final`` (Drake's ``get_smallest_adapted_step_size_taken``
excludes those: both are reported).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["StepStats", "StepTracker", "SLIVER", "sliver_mask", "SimulationError",
           "drake_aborted"]

#: Relative size below which a step is a round-off sliver (100 machine epsilons).
SLIVER = 100 * np.finfo(float).eps


def sliver_mask(times) -> np.ndarray:
    """Boolean mask over the steps ``diff(times)``: True for a round-off sliver (shorter than
    ``SLIVER * max(1, |t|)``)."""
    t = np.asarray(times, dtype=float)
    return np.diff(t) < SLIVER * np.maximum(1.0, np.abs(t[1:]))


@dataclass(frozen=True)
class StepStats:
    """Integrator and simulator counters of one run.

    Attributes
    ----------
    steps : int
        Integrator steps taken (``get_num_steps_taken``).
    derivative_evaluations : int
        Time-derivative evaluations of the whole diagram (``get_num_derivative_evaluations``,
        error-estimate and rejected-trial evaluations included).
    smallest_step : float
        Smallest step [s] between two successive monitor calls (any cause: error control, a
        discrete-update time, ``t_final``), round-off slivers excluded (see ``sliver_steps``);
        ``nan`` if no step was taken.
    smallest_step_time : float
        Time [s] at the *start* of that step.
    largest_step : float
        Largest step [s] between two successive monitor calls.
    largest_step_time : float
        Time [s] at the start of that step.
    median_step : float
        Median step [s] over the run (slivers excluded).
    sliver_steps : int
        Steps shorter than :data:`SLIVER` ``* max(1, |t|)``: round-off remnants, e.g. Drake
        landing a few ulp short of a discrete-update time and taking a second step of ~1e-16 s
        to reach it. Each costs a step's derivative evaluations.
    smallest_adapted_step : float
        Drake's ``get_smallest_adapted_step_size_taken`` [s]: the smallest step that error control
        chose (``nan`` for a fixed-step integrator).
    step_shrinkages_error_control : int
        Steps rejected and retried smaller because the error estimate exceeded the accuracy
        (``get_num_step_shrinkages_from_error_control``).
    step_shrinkages_substep_failures : int
        ``get_num_step_shrinkages_from_substep_failures`` (implicit integrators' Newton failures).
    substep_failures : int
        ``get_num_substep_failures``.
    discrete_updates : int
        Discrete-update events handled by the Simulator (``get_num_discrete_updates``).
    unrestricted_updates : int
        Unrestricted-update events (``get_num_unrestricted_updates``).
    publishes : int
        Publish events (``get_num_publishes``; per-step logging publishes once per step).
    wall_time : float
        Wall-clock duration of the run [s], as measured by the caller.
    cpu_time : float
        CPU time of the process during the run [s] (``time.process_time``), if the caller
        measured it (``nan`` otherwise): less disturbed than ``wall_time`` on a busy machine.
    """

    steps: int
    derivative_evaluations: int
    smallest_step: float
    smallest_step_time: float
    largest_step: float
    largest_step_time: float
    median_step: float
    sliver_steps: int
    smallest_adapted_step: float
    step_shrinkages_error_control: int
    step_shrinkages_substep_failures: int
    substep_failures: int
    discrete_updates: int
    unrestricted_updates: int
    publishes: int
    wall_time: float
    cpu_time: float = math.nan

    def to_dict(self) -> dict:
        """The fields as a plain dict (JSON-serialisable numbers)."""
        return asdict(self)

    def __getitem__(self, name: str):
        """``stats["steps"]``: dict-style access to a field."""
        if name not in self.__dataclass_fields__:
            raise KeyError(f"no step statistic {name!r}; available: "
                           f"{list(self.__dataclass_fields__)}")
        return getattr(self, name)

    @property
    def evaluations_per_step(self) -> float:
        """Derivative evaluations per step (``nan`` without steps)."""
        return self.derivative_evaluations / self.steps if self.steps else math.nan

    def summary(self) -> str:
        """A few readable lines."""
        return (f"{self.steps} steps, {self.derivative_evaluations} derivative evaluations "
                f"({self.evaluations_per_step:.2f}/step), {self.step_shrinkages_error_control} "
                f"error-control shrinkages\n"
                f"step [s]: smallest {self.smallest_step:.3g} at t = "
                f"{self.smallest_step_time:.6g}, "
                f"median {self.median_step:.3g}, largest {self.largest_step:.3g}; smallest "
                f"adapted {self.smallest_adapted_step:.3g}; {self.sliver_steps} round-off "
                f"sliver steps\n"
                f"{self.discrete_updates} discrete updates, {self.unrestricted_updates} "
                f"unrestricted updates, {self.publishes} publishes, wall time "
                f"{self.wall_time:.3g} s (CPU {self.cpu_time:.3g} s)")

    def __str__(self):
        return self.summary()


class StepTracker:
    """Collects the monitor times of a run; :meth:`stats` turns them into :class:`StepStats`.

    Call :meth:`on_step` from the Simulator monitor with the context time. The first call (from
    ``Initialize``) only sets the start time; a call at the same time as the previous one (an
    event handled without a continuous step) adds no step.
    """

    def __init__(self):
        self._times: list[float] = []

    def on_step(self, t: float) -> None:
        """Record the monitor call at time ``t`` [s]."""
        times = self._times
        if not times or t > times[-1]:
            times.append(t)

    @property
    def times(self) -> np.ndarray:
        """Monitor times [s], strictly increasing (start time first)."""
        return np.asarray(self._times, dtype=float)

    @property
    def step_sizes(self) -> np.ndarray:
        """Step sizes [s], ``diff(times)``."""
        return np.diff(self.times)

    def stats(self, simulator, wall_time: float = math.nan,
              cpu_time: float = math.nan) -> StepStats:
        """The counters of ``simulator`` (a pydrake ``Simulator`` after ``AdvanceTo``) and the
        recorded step sizes, with ``wall_time`` and ``cpu_time`` [s] as measured by the
        caller."""
        integ = simulator.get_integrator()
        t = self.times
        sliver = sliver_mask(t) if t.size else np.zeros(0, bool)
        h = np.where(sliver, np.nan, np.diff(t))
        if h.size and not np.all(sliver):
            i_min, i_max = int(np.nanargmin(h)), int(np.nanargmax(h))
            smallest, smallest_t = float(h[i_min]), float(t[i_min])
            largest, largest_t = float(h[i_max]), float(t[i_max])
            median = float(np.nanmedian(h))
        else:
            smallest = smallest_t = largest = largest_t = median = math.nan
        return StepStats(
            steps=int(integ.get_num_steps_taken()),
            derivative_evaluations=int(integ.get_num_derivative_evaluations()),
            smallest_step=smallest, smallest_step_time=smallest_t,
            largest_step=largest, largest_step_time=largest_t, median_step=median,
            sliver_steps=int(np.sum(sliver)),
            smallest_adapted_step=float(integ.get_smallest_adapted_step_size_taken()),
            step_shrinkages_error_control=int(integ.get_num_step_shrinkages_from_error_control()),
            step_shrinkages_substep_failures=int(
                integ.get_num_step_shrinkages_from_substep_failures()),
            substep_failures=int(integ.get_num_substep_failures()),
            discrete_updates=int(simulator.get_num_discrete_updates()),
            unrestricted_updates=int(simulator.get_num_unrestricted_updates()),
            publishes=int(simulator.get_num_publishes()),
            wall_time=float(wall_time), cpu_time=float(cpu_time))


# --------------------------------------------------------------------------- failures
# (here, the lowest layer that runs simulations, so that diagrams' runners and analysis raise
# the same class; ``simulation.simulator.SimulationError`` is this class)

class SimulationError(RuntimeError):
    """A simulation diverged (NaN/inf/exploding state) or the integrator failed.

    Attributes
    ----------
    time : float
        Simulation time [s] at which the failure was detected.
    system : str or None
        Path name of the leaf system owning the offending state (``None`` for integrator failures).
    state_index : int or None
        Index of the offending state inside that system's state vector.
    global_index : int or None
        Index in the simulated diagram's continuous (or discrete) state vector.
    value : float or None
        The offending value.
    stats : StepStats or None
        Step statistics up to the failure (set by :func:`simulate`).
    diagnostics : StepProfile or None
        With ``simulate(..., diagnose=True)``: the profile of the steps up to the failure
        (without leaf timings).
    budget : str or None
        The budget the run exceeded (``"max_wall_time"`` or ``"max_steps"``), else ``None``.
    result : SimulationResult or None
        The run up to the stop (set by :func:`simulate`): the samples logged so far.
    """

    def __init__(self, message, time=None, system=None, state_index=None, global_index=None,
                 value=None, budget=None):
        super().__init__(message)
        self.budget = budget
        self.result = None
        self.time = time
        self.system = system
        self.state_index = state_index
        self.global_index = global_index
        self.value = value
        self.stats = None
        self.diagnostics = None


def drake_aborted(err: BaseException, where: str, time=None) -> SimulationError:
    """The project's error for a Drake assertion, which pydrake raises as ``SystemExit`` (not an
    ``Exception``: it would escape a sweep's worker and the report's row evaluation)."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else repr(err)
    at = "" if time is None else f" at t = {float(time):.6g} s"
    return SimulationError(f"{where}: Drake aborted{at}: {text}", time=time)
