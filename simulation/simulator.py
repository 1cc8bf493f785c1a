"""Time simulation of a Diagram with named exported ports.

:func:`simulate` wraps the user's Diagram (a clone of it, so the same Diagram can be simulated many
times and linearized afterwards) in a new Diagram that feeds every exported vector input from a
source and logs the chosen exported outputs with ``VectorLogSink``::

    sources (constant / f(t) / Trajectory) -> [ user diagram ] -> VectorLogSink per logged output

A Simulator monitor watches the continuous and discrete state every few steps: a NaN/inf, or a
magnitude above ``divergence_limit``, stops the run with :class:`SimulationError` naming the time,
the leaf system that owns the state, the state index (local to that system and global) and the
value. An integrator failure (Drake's ``RuntimeError`` from ``AdvanceTo``, e.g. a step size below
the minimum) becomes a :class:`SimulationError` with the time it happened.

Every run has a wall-time and a step budget (:data:`MAX_WALL_TIME`, :data:`MAX_STEPS` by
default, which a normal run never meets): a run that exceeds one stops with a
:class:`SimulationError` naming the budget (``error.budget``) and the simulated time reached, with
the samples logged so far in ``error.result``. With ``chunk_period`` the run has no per-step
Python monitor: it advances in chunks ending on multiples of that period and checks the budgets
and the state between them (the arm-collision runner's mode; see :func:`simulate`).
:data:`INTEGRATORS` is the one map of short integrator names (``"rk3"``) to Drake's.

Unconnected inputs are an error: every exported vector input must be given in ``inputs`` (use
``inputs={..., "name": 0}`` for a zero input, a scalar is broadcast to the port size), unless
``defaults="zero"`` fixes every input that is not given at zero.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, VectorLogSink
from pydrake.trajectories import Trajectory

from simulation.diagnostics import StepProfile, StepRecorder, analyse_run, check_options
from simulation.compiled import compile_diagram, transfer_state
from drake_actuators.params import check_number
from simulation.stats import SimulationError, StepStats, StepTracker, drake_aborted

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["simulate", "SimulationResult", "SimulationError", "StepStats", "StateOwner",
           "state_owners", "find_subsystem", "set_initial_state", "vector_input_names",
           "vector_output_names", "profile_steps", "INTEGRATORS", "resolve_integrator",
           "MAX_WALL_TIME", "MAX_STEPS"]


# --------------------------------------------------------------------------- port / state helpers
# (they live in simulation.introspection, below the diagrams that use them too)
from simulation.introspection import (StateOwner, get_all_discrete_state,  # noqa: E402
                                           is_vector_port, owner_of, find_subsystem,
                                           set_initial_state, state_owners, vector_input_names,
                                           vector_output_names)


# --------------------------------------------------------------------------- sources

class _FunctionSource(LeafSystem):
    """Output y(t) = f(t) for a Python callable f (float time -> float or sequence)."""

    def __init__(self, f: Callable, size: int, name: str):
        super().__init__()
        self._f = f
        self._size = size
        self._name = name
        self.DeclareVectorOutputPort("y", size, self._calc)

    def value(self, t: float) -> np.ndarray:
        v = np.asarray(self._f(t), dtype=float).ravel()
        if v.size == 1 and self._size != 1:
            v = np.full(self._size, v[0])
        if v.size != self._size:
            raise ValueError(f"input {self._name!r}: f(t) returned {v.size} values, the port has "
                             f"size {self._size}")
        return v

    def _calc(self, context, out):
        out.SetFromVector(self.value(context.get_time()))


def _constant_vector(value, size, name):
    v = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if v.size == 1 and size != 1:
        v = np.full(size, v[0])
    if v.size != size:
        raise ValueError(f"input {name!r}: got {v.size} values, the port has size {size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"input {name!r}: constant value must be finite, got {v}")
    return v


def _make_source(value, size, name):
    if isinstance(value, Trajectory):
        if value.rows() != size or value.cols() != 1:
            raise ValueError(f"input {name!r}: trajectory is {value.rows()}x{value.cols()}, the "
                             f"port needs {size}x1")
        return TrajectorySource(value)
    if callable(value):
        src = _FunctionSource(value, size, name)
        src.value(0.0)  # fail early on a wrong shape
        return src
    return ConstantVectorSource(_constant_vector(value, size, name))


class _StallError(RuntimeError):
    pass


class _StallGuard(LeafSystem):
    """Detects an error-controlled integrator stuck at one instant.

    Drake's error-controlled integrators retry forever with ever smaller steps when a derivative
    is NaN (the error estimate is NaN). This system's dummy state makes the integrator call it
    with every derivative evaluation; ``max_evals`` evaluations within ``1e-13 (1 + |t|)`` s of
    each other raise :class:`_StallError`, which :func:`simulate` reports.
    """

    def __init__(self, max_evals: int = 2000):
        super().__init__()
        self.DeclareContinuousState(1)
        self._max = max_evals
        self._t_ref = -np.inf
        self._count = 0

    def DoCalcTimeDerivatives(self, context, derivatives):
        t = context.get_time()
        if abs(t - self._t_ref) > 1e-13 * (1.0 + abs(t)):
            self._t_ref, self._count = t, 0
        else:
            self._count += 1
            if self._count > self._max:
                raise _StallError(f"integrator stalled at t = {t:.9g} s")
        derivatives.get_mutable_vector().SetAtIndex(0, 0.0)


def _nonfinite_derivative(plant, plant_ctx, owners):
    """(owner, local index, global index, value) of a non-finite xdot at, or just ahead of, the
    current state (probing x + h xdot for small h, where the stalled integrator's trial states
    lie), or None."""
    try:
        ctx = plant.CreateDefaultContext()
        ctx.SetTimeStateAndParametersFrom(plant_ctx)
        for i in range(plant.num_input_ports()):
            port = plant.get_input_port(i)
            if is_vector_port(port):
                port.FixValue(ctx, port.Eval(plant_ctx))
        x = ctx.get_continuous_state_vector().CopyToVector()
        xd = plant.EvalTimeDerivatives(ctx).CopyToVector()
        probes = [xd]
        if np.all(np.isfinite(xd)):
            t = ctx.get_time()
            for h in (1e-15, 1e-12, 1e-9, 1e-6):
                ctx.SetTime(t + h * (1 + abs(t)))
                ctx.SetContinuousState(x + h * (1 + abs(t)) * xd)
                probes.append(plant.EvalTimeDerivatives(ctx).CopyToVector())
                if not np.all(np.isfinite(probes[-1])):
                    break
        xd = probes[-1]
    except Exception:
        return None
    bad = np.nonzero(~np.isfinite(xd))[0]
    if bad.size == 0:
        return None
    k = int(bad[0])
    o = owner_of(owners, k)
    return o, (o.locate(k) if o else None), k, float(xd[k])


# --------------------------------------------------------------------------- result

@dataclass
class SimulationResult:
    """Logged time series of a simulation.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample times [s].
    signals : dict[str, ndarray]
        Exported output name -> samples, shape (N, port size).
    final_state : ndarray
        The simulated diagram's state at ``t_final``: continuous then discrete.
    wall_time : float
        Wall-clock duration of ``AdvanceTo`` [s].
    stats : StepStats or None
        Step statistics of the run (:class:`simulation.stats.StepStats`: steps,
        derivative evaluations, smallest/median/largest step and where, error-control
        shrinkages, discrete updates, wall time); ``stats["steps"]`` or ``stats.steps``.
    diagnostics : StepProfile or None
        With ``simulate(..., diagnose=True)``: where the steps collapse, which leaf's state
        dominates the error estimate there, and the cost per leaf
        (:class:`simulation.diagnostics.StepProfile`).
    """

    time: np.ndarray
    signals: dict = field(default_factory=dict)
    final_state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wall_time: float = 0.0
    stats: StepStats | None = None
    diagnostics: object | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        """Samples of output ``name``; a size-1 port gives a 1-D array of shape (N,)."""
        try:
            v = self.signals[name]
        except KeyError:
            raise KeyError(f"no logged signal {name!r}; logged: {sorted(self.signals)}") from None
        return v[:, 0] if v.shape[1] == 1 else v

    def __contains__(self, name):
        return name in self.signals

    def keys(self):
        return self.signals.keys()

    def to_dict(self) -> dict:
        """Plain dict ``{'time': list, name: list (or list of lists)}``, JSON-serialisable."""
        out = {"time": self.time.tolist()}
        for k in self.signals:
            out[k] = self[k].tolist()
        return out


# --------------------------------------------------------------------------- simulate

def _clone_for_wrapping(diagram):
    """A copy of ``diagram`` that can go into a new builder (falls back to the original once)."""
    try:
        return diagram.Clone()
    except Exception as clone_err:  # a subsystem without scalar conversion
        return diagram if not getattr(diagram, "_analysis_used", False) else _raise_no_clone(
            diagram, clone_err)


def _raise_no_clone(diagram, err):
    raise ValueError(
        f"diagram {diagram.get_name()!r} cannot be cloned ({err}) and has already been used by "
        "simulate(); build a fresh diagram for each run, or give its LeafSystems scalar "
        "conversion (TemplateSystem) so it can be cloned") from err


#: The divergence monitor checks the discrete state after every this many discrete or
#: unrestricted updates ...
DISCRETE_CHECK_UPDATES = 32

#: ... and the continuous state after every this many steps (and at ``t_final``).
CONTINUOUS_CHECK_STEPS = 8

#: Default wall-time budget of one run [s]: far above any normal run (the longest simulation of
#: the papers' reports takes about a minute); a mistyped ``t_final = 1e9`` stops here with a
#: :class:`SimulationError` instead of freezing a notebook or a sweep worker.
MAX_WALL_TIME = 600.0

#: Default step budget of one run: far above any normal run (the papers' longest, Leal Junior's
#: HSEA Sec. 4 step response, takes ~200,000 steps; a 3 s arm collision 3,000-20,000).
MAX_STEPS = 20_000_000

#: In the chunked mode (``chunk_period``), a chunk that took more than this wall time [s]
#: halves the next one (down to one period), so the wall-time budget stays responsive when
#: the step collapses.
SLOW_CHUNK = 0.2

#: The one integrator-name map: short names -> Drake's scheme names
#: (``ResetIntegratorFromFlags``); Drake's own names are accepted as they are.
INTEGRATORS = {"rk2": "runge_kutta2", "rk3": "runge_kutta3", "rk45": "runge_kutta5",
               "radau": "radau3"}

#: Drake schemes that only take fixed steps (no accuracy, no stall guard).
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")


def resolve_integrator(name: str) -> str:
    """Drake's scheme name for ``name``: a short name of :data:`INTEGRATORS` (``"rk3"``) or one of
    ``pydrake.systems.analysis.GetIntegrationSchemes()`` (``"runge_kutta3"``); any other name is
    a ValueError listing the allowed ones."""
    from pydrake.systems.analysis import GetIntegrationSchemes
    schemes = list(GetIntegrationSchemes())
    if isinstance(name, str):
        if name in INTEGRATORS:
            return INTEGRATORS[name]
        if name in schemes:
            return name
    short = ", ".join(f"{k!r} ({v})" for k, v in INTEGRATORS.items())
    raise ValueError(f"unknown integrator {name!r}; choose one of {short} or Drake's schemes "
                     f"{schemes}")


def simulate(diagram: Diagram, t_final: float, inputs: Mapping | None = None,
             log: Sequence[str] | None = None,
             initial_state: ArrayLike | Mapping[str, ArrayLike] | None = None,
             integrator: str = "runge_kutta3", accuracy: float = 1e-6,
             max_step: float | None = None, log_period: float | None = None,
             divergence_limit: float = 1e12, realtime: bool | float = False,
             defaults: str | None = None, t_start: float = 0.0, diagnose: bool = False,
             diagnose_options: Mapping | None = None,
             compiled: bool = False, *, max_wall_time: float = MAX_WALL_TIME,
             max_steps: int = MAX_STEPS, chunk_period: float | None = None,
             periods_per_chunk: int = 16, caller: str = "simulate()") -> SimulationResult:
    """Simulate ``diagram`` from ``t_start`` to ``t_final`` and log named outputs.

    Parameters
    ----------
    diagram : pydrake Diagram
        A Diagram with named exported ports. It is cloned (``Diagram.Clone``), so it stays
        usable for further simulations and for :func:`analysis.linearize`. A diagram whose
        LeafSystems lack scalar conversion cannot be cloned and is used directly, once.
    t_final : float
        End time [s], > t_start.
    inputs : dict, optional
        Exported input port name -> value: a constant (float, broadcast to the port size, or a
        sequence of the port size), a callable ``f(t) -> value`` or a pydrake ``Trajectory``.
        Every exported vector input must be given (ValueError naming the missing ones) unless
        ``defaults="zero"``.
    log : list of str, optional
        Exported output names to log; default all vector-valued outputs.
    initial_state : array or dict, optional
        Full state vector ``[x_continuous, x_discrete]`` or ``{subsystem name or path: vector}``.
        Default: the diagram's default context state.
    integrator : str
        Drake integration scheme name (``runge_kutta3``, ``runge_kutta5``, ``radau3``,
        ``implicit_euler``, ``explicit_euler``, ...; see
        ``pydrake.systems.analysis.GetIntegrationSchemes()``) or a short name of
        :data:`INTEGRATORS` (``rk3``, ``rk2``, ``rk45``, ``radau``); see
        :func:`resolve_integrator`.
    accuracy : float
        Target accuracy of error-controlled integrators, > 0.
    max_step : float, optional
        Maximum (fixed-step integrators: the) step size [s]; default ``(t_final - t_start)/100``.
    log_period : float, optional
        If given, outputs are logged every ``log_period`` seconds; otherwise after every
        integrator step (plus the initial time).
    divergence_limit : float
        A state whose magnitude exceeds this value stops the run with :class:`SimulationError`.
    realtime : bool or float
        ``True`` paces the run at real time; a float is a target real-time rate.
    defaults : {None, 'zero'}
        ``None``: unconnected inputs are an error. ``'zero'``: inputs not given are fixed at 0.
    t_start : float
        Initial time [s] (default 0).
    diagnose : bool
        Also record the continuous state after every step and analyse the run afterwards
        (:func:`profile_steps` describes what is measured);
        the result's ``diagnostics`` holds the :class:`~simulation.diagnostics.StepProfile`.
        Costs memory (one state vector per step) and a few extra derivative evaluations per
        analysed step after the run; the integration itself is unchanged.
    diagnose_options : dict, optional
        Keyword arguments of the analysis (``collapse_fraction``, ``max_gap_steps``,
        ``min_steps``, ``error_samples``, ``timing_samples``, ``timing_repeats``); only with
        ``diagnose=True``.
    compiled : bool
        Run the diagram's compilable leaves fused into C++ ``SymbolicVectorSystem``s
        (:func:`simulation.compiled.compile_diagram`): the same equations and ports,
        no Python call per derivative evaluation. ``initial_state`` still names the original
        subsystems. The results equal the uncompiled run up to round-off (the fused
        expressions may order floating-point operations differently).
    max_wall_time : float
        Wall-time budget [s] (default :data:`MAX_WALL_TIME`, which a normal run never meets).
    max_steps : int
        Step budget: integrator steps (default :data:`MAX_STEPS`).
    chunk_period : float, optional
        The chunked mode (what the arm-collision runner uses): no per-step Python monitor and no
        stall guard (no Python call per step or per derivative evaluation); the run advances in
        chunks of ``periods_per_chunk`` periods that end on multiples of ``chunk_period`` and
        checks the budgets and the state (as the monitor does) between chunks. A chunk that
        took more than :data:`SLOW_CHUNK` s of wall time halves the next (down to one period).
        Choose a period at which every step ends anyway (a discrete update's period): the chunk
        ends then fall on step ends and the step sequence is that of one ``AdvanceTo`` (bit for
        bit). Without a per-step monitor the step sizes of ``result.stats`` come from the
        per-step log (``nan`` with ``log_period`` or nothing logged). Default ``None``: one
        ``AdvanceTo``, the monitor checks the budgets and the state after every few steps.
    periods_per_chunk : int
        Periods per chunk at the start of a chunked run (>= 1).
    caller : str
        Names the caller in argument errors and budget stops (the arm runner passes its own).

    Returns
    -------
    SimulationResult
        ``result.time`` (N,); ``result.signals[name]`` always 2-D, shape (N, size);
        ``result[name]`` the same samples with a size-1 port flattened to shape (N,) (a wider
        port stays (N, size)); ``result.stats`` (step statistics, every run),
        ``result.diagnostics``.

    Raises
    ------
    ValueError
        Unknown or missing port names, wrong sizes, bad arguments.
    SimulationError
        Divergence (NaN/inf/``|x| > divergence_limit``), integrator failure, or a budget
        exceeded (``error.budget`` is ``"max_wall_time"`` or ``"max_steps"``, the message names
        it and the simulated time reached). Every such error carries the run up to the stop:
        ``error.result`` (a :class:`SimulationResult` of the samples logged so far, or ``None``
        if it could not be collected), ``error.stats``, ``error.time``.
    """
    if not isinstance(diagram, Diagram):
        raise TypeError(f"simulate() needs a pydrake Diagram, got {type(diagram).__name__}")
    check_number(caller, "t_start", t_start, "s")
    check_number(caller, "t_final", t_final, "s")
    if t_final <= t_start:
        raise ValueError(f"t_final must be finite and > t_start={t_start}, got {t_final}")
    check_number(caller, "accuracy", accuracy, positive=True)
    if max_step is not None:
        check_number(caller, "max_step", max_step, "s", positive=True)
    check_number(caller, "max_wall_time", max_wall_time, "s", positive=True)
    for name, value in (("max_steps", max_steps), ("periods_per_chunk", periods_per_chunk)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"{caller}: {name} = {value!r} is not allowed: must be an integer "
                             ">= 1")
    chunked = chunk_period is not None
    if chunked:
        check_number(caller, "chunk_period", chunk_period, "s", positive=True)
    if defaults not in (None, "zero"):
        raise ValueError(f"defaults must be None or 'zero', got {defaults!r}")
    if log_period is not None and not (log_period > 0 and np.isfinite(log_period)):
        raise ValueError(f"log_period must be a positive finite number, got {log_period}")
    if not divergence_limit > 0:
        raise ValueError(f"divergence_limit must be > 0, got {divergence_limit}")
    if diagnose not in (True, False):
        raise ValueError(f"diagnose must be True or False, got {diagnose!r}")
    if diagnose_options is not None and not diagnose:
        raise ValueError("diagnose_options is given but diagnose=False; pass diagnose=True")
    diagnose_options = dict(diagnose_options or {})
    if diagnose:
        check_options(diagnose_options)
    scheme = resolve_integrator(integrator)
    inputs = dict(inputs or {})
    in_names = vector_input_names(diagram)
    all_in = [diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())]
    unknown = [n for n in inputs if n not in all_in]
    if unknown:
        raise ValueError(f"unknown input port(s) {unknown}; the diagram's exported inputs are "
                         f"{all_in}")
    not_vector = [n for n in inputs if n not in in_names]
    if not_vector:
        raise ValueError(f"input port(s) {not_vector} are abstract-valued; only vector inputs "
                         "can be driven by simulate()")
    missing = [n for n in in_names if n not in inputs]
    if missing and defaults != "zero":
        raise ValueError(
            f"exported input port(s) {missing} are not connected; give them in inputs= "
            f"(e.g. inputs={{..., {missing[0]!r}: 0}}) or pass defaults='zero'")
    out_names = vector_output_names(diagram)
    all_out = [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())]
    log = list(out_names if log is None else ([log] if isinstance(log, str) else log))
    bad = [n for n in log if n not in out_names]
    if bad:
        raise ValueError(f"cannot log output(s) {bad}; the diagram's exported vector outputs are "
                         f"{out_names} (all outputs: {all_out})")

    has_continuous = diagram.CreateDefaultContext().num_continuous_states() > 0
    if not isinstance(compiled, bool):
        raise TypeError(f"compiled must be True or False, got {compiled!r}")
    if compiled:
        plant = compile_diagram(diagram)
    else:
        plant = _clone_for_wrapping(diagram)
    if plant is diagram:
        diagram._analysis_used = True
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    for name in in_names:
        port = plant.GetInputPort(name)
        value = inputs.get(name, 0.0)
        src = builder.AddSystem(_make_source(value, port.size(), name))
        src.set_name(f"input:{name}")
        builder.Connect(src.get_output_port(0), port)
    sinks = {}
    for name in log:
        port = plant.GetOutputPort(name)
        sink = builder.AddSystem(VectorLogSink(port.size(), log_period or 0.0))
        sink.set_name(f"log:{name}")
        builder.Connect(port, sink.get_input_port())
        sinks[name] = sink
    fixed_step = scheme in FIXED_STEP_SCHEMES
    if not fixed_step and has_continuous and not chunked:
        guard = builder.AddSystem(_StallGuard())
        guard.set_name("analysis:stall_guard")
    root = builder.Build()

    simulator = Simulator(root)
    ctx = simulator.get_mutable_context()
    ctx.SetTime(t_start)
    if compiled:
        octx = diagram.CreateDefaultContext()
        octx.SetTime(t_start)
        set_initial_state(diagram, octx, initial_state)
        transfer_state(diagram, octx, plant, plant.GetMyMutableContextFromRoot(ctx))
    else:
        set_initial_state(plant, ctx, initial_state)

    step = max_step if max_step is not None else (t_final - t_start) / 100.0
    ResetIntegratorFromFlags(simulator, scheme, step)
    integ = simulator.get_mutable_integrator()
    if not integ.get_fixed_step_mode():
        try:
            integ.set_target_accuracy(accuracy)
        except Exception:  # fixed-step-only integrators (explicit_euler, runge_kutta2)
            pass
    if realtime:
        simulator.set_target_realtime_rate(1.0 if realtime is True else float(realtime))

    cont_owners = state_owners(plant, "continuous")
    disc_owners = state_owners(plant, "discrete")
    failure, budget = {}, {}
    tracker = StepTracker()
    recorder = None
    if diagnose:
        recorder = StepRecorder(root, plant, simulator)
    deadline = [np.inf]

    def over_budget(steps):
        """Names the budget the run has exceeded (in ``budget``), or False."""
        if _time.perf_counter() > deadline[0]:
            budget.update(name="max_wall_time", why=f"wall-time budget max_wall_time = "
                                                    f"{max_wall_time:g} s exceeded")
        elif steps > max_steps:
            budget.update(name="max_steps", why=f"step budget max_steps = {max_steps} exceeded")
        return bool(budget)

    # the discrete state changes only at discrete or unrestricted updates: it is checked when
    # their count has moved by DISCRETE_CHECK_UPDATES since the last check (a CPEA gait run
    # holds 4,218 ILC states updated at every step; copying them at every step cost a fifth of
    # the run). A diverging discrete state is so found within that many updates.
    # The continuous state is checked every CONTINUOUS_CHECK_STEPS steps (and at the end): the
    # check (copy, abs, max) was the monitor's main cost, ~9 % of a CPEA gait run; a diverging
    # state is found within that many steps (a NaN stays NaN, |x| only grows). The budgets are
    # checked there too (the step count at every step).
    n_updates = [-DISCRETE_CHECK_UPDATES]
    n_steps = [0]

    def monitor(root_ctx):
        tracker.on_step(root_ctx.get_time())
        if recorder is not None:
            recorder.on_step(root_ctx)
        n_steps[0] += 1
        if n_steps[0] > max_steps + 1 or not (n_steps[0] % CONTINUOUS_CHECK_STEPS
                                              and root_ctx.get_time() < t_final):
            if over_budget(n_steps[0] - 1):
                return EventStatus.Failed(plant, budget["why"])
            if diverged(root_ctx):
                return EventStatus.Failed(plant, f"{failure['kind']} state "
                                                 f"{failure['global_index']} {failure['why']}")
        return EventStatus.Succeeded()

    def diverged(root_ctx):
        """True (the details in ``failure``) if a state is not finite or above the limit."""
        pc = plant.GetMyContextFromRoot(root_ctx)
        for kind, owners in (("continuous", cont_owners), ("discrete", disc_owners)):
            if not owners:
                continue
            if kind == "continuous":
                x = pc.get_continuous_state_vector().CopyToVector()
            else:
                n = simulator.get_num_discrete_updates() + simulator.get_num_unrestricted_updates()
                if n - n_updates[0] < DISCRETE_CHECK_UPDATES:
                    continue
                n_updates[0] = n
                x = get_all_discrete_state(pc)
            if x.size and np.abs(x).max() <= divergence_limit:      # False for NaN
                continue
            finite = np.isfinite(x)
            ax = np.where(finite, np.abs(x), np.inf)
            if ax.size and ax.max() > divergence_limit:
                k = int(np.argmax(ax))
                owner = owner_of(owners, k)
                why = "is not finite" if not finite[k] else f"exceeds divergence_limit={divergence_limit:g}"
                failure.update(time=root_ctx.get_time(), system=owner.path if owner else "?",
                               state_index=owner.locate(k) if owner else None,
                               global_index=k, value=float(x[k]), kind=kind, why=why)
                return True
        return False

    if not chunked or diagnose:
        simulator.set_monitor(monitor)
    t0, c0 = _time.perf_counter(), _time.process_time()
    deadline[0] = t0 + max_wall_time
    try:
        simulator.Initialize()
        if chunked:
            _advance_in_chunks(simulator, t_final, chunk_period, periods_per_chunk,
                               lambda: over_budget(integ.get_num_steps_taken()) or diverged(
                                   simulator.get_context()))
        else:
            simulator.AdvanceTo(t_final)
    except RuntimeError as err:
        try:
            t_fail = simulator.get_context().get_time()
            if budget:
                raise SimulationError(
                    f"{caller}: stopped at t = {t_fail:.6g} s of {t_final:g} s "
                    f"({integ.get_num_steps_taken()} steps): {budget['why']}", time=t_fail,
                    budget=budget["name"]) from None
            if failure:
                f = failure
                raise SimulationError(
                    f"simulation diverged at t = {f['time']:.6g} s: {f['kind']} state "
                    f"{f['state_index']} of system {f['system']!r} (global index "
                    f"{f['global_index']}) = {f['value']:.6g} {f['why']}", time=f["time"],
                    system=f["system"], state_index=f["state_index"],
                    global_index=f["global_index"], value=f["value"]) from err
            if isinstance(err, _StallError) or "integrator stalled" in str(err):
                pc = plant.GetMyContextFromRoot(simulator.get_context())
                hit = _nonfinite_derivative(plant, pc, cont_owners)
                if hit:
                    o, li, k, v = hit
                    path = o.path if o else "?"
                    raise SimulationError(
                        f"simulation diverged at t = {t_fail:.6g} s: the derivative of continuous "
                        f"state {li} of system {path!r} (global index {k}) becomes {v} at (or "
                        f"just ahead of) the current state; the integrator "
                        f"{scheme!r} cannot step past it", time=t_fail, system=path,
                        state_index=li, global_index=k, value=v) from None
                raise SimulationError(
                    f"simulation failed at t = {t_fail:.6g} s: integrator {scheme!r} stalled "
                    "(step size collapsed; a NaN/inf in an intermediate derivative, a "
                    "discontinuity or an extremely stiff system)", time=t_fail) from None
            raise SimulationError(f"simulation failed at t = {t_fail:.6g} s "
                                  f"(integrator {scheme!r}): {err}", time=t_fail) from err
        except SimulationError as failed:
            _annotate_failure(failed, tracker, recorder, simulator, t0, c0, cont_owners,
                              integ, scheme, diagnose_options)
            try:
                failed.result = _collect(sinks, simulator, plant, t_start, failed.stats)
            except Exception:
                pass
            raise
    except SystemExit as err:        # a Drake assertion (pydrake raises SystemExit)
        where = f"simulate({diagram.get_name()!r})" if caller == "simulate()" else caller
        raise drake_aborted(err, where, simulator.get_context().get_time()) from None
    wall, cpu = _time.perf_counter() - t0, _time.process_time() - c0
    result = _collect(sinks, simulator, plant, t_start, None)
    if chunked and not diagnose and log_period is None and sinks:
        for t in result.time:            # the per-step log: one sample per step
            tracker.on_step(float(t))
    result.wall_time = wall
    result.stats = tracker.stats(simulator, wall, cpu)
    if recorder is not None:
        result.diagnostics = analyse_run(recorder, result.stats, cont_owners, accuracy=(
            integ.get_target_accuracy() if not integ.get_fixed_step_mode() else None),
            integrator=scheme, **diagnose_options)
    return result


def _advance_in_chunks(simulator, t_final, period, n_chunk, stop):
    """Advance ``simulator`` to ``t_final`` in chunks of ``n_chunk`` periods ending on multiples
    of ``period``; after each, ``stop()`` true raises RuntimeError (its reason is recorded by
    ``stop``). A chunk slower than :data:`SLOW_CHUNK` s halves the next one (down to one)."""
    k = math.floor(simulator.get_context().get_time() / period)
    while simulator.get_context().get_time() < t_final:
        k += n_chunk
        w0 = _time.perf_counter()
        simulator.AdvanceTo(min(k * period, t_final))
        if stop():
            raise RuntimeError("simulation stopped between chunks")
        if _time.perf_counter() - w0 > SLOW_CHUNK and n_chunk > 1:
            n_chunk = max(1, n_chunk // 2)
            k = int(round(simulator.get_context().get_time() / period))


def _collect(sinks, simulator, plant, t_start, stats):
    """The :class:`SimulationResult` of the samples logged so far and the current state."""
    ctx = simulator.get_context()
    signals = {}
    times = None
    for name, sink in sinks.items():
        lg = sink.FindLog(ctx)
        t = np.asarray(lg.sample_times(), dtype=float)
        data = np.asarray(lg.data(), dtype=float).T.reshape(t.size, -1)
        # per-step logging can record the same instant twice (initialisation and first event)
        t, data = _dedupe_keep_last(t, data)
        signals[name] = data
        times = t if times is None else times
    if times is None:
        times = np.array([t_start, ctx.get_time()])
    pc = plant.GetMyContextFromRoot(ctx)
    final = np.concatenate([pc.get_continuous_state_vector().CopyToVector(),
                            get_all_discrete_state(pc)])
    return SimulationResult(time=times, signals=signals, final_state=final,
                            wall_time=stats.wall_time if stats is not None else 0.0, stats=stats)


def _annotate_failure(failed, tracker, recorder, simulator, t0, c0, owners, integ, scheme,
                      diagnose_options):
    """Give a SimulationError the step statistics up to the failure (and, in diagnose mode, the
    profile of the steps recorded so far, without leaf timings); never masks the error."""
    try:
        failed.stats = tracker.stats(simulator, _time.perf_counter() - t0,
                                     _time.process_time() - c0)
        if recorder is not None and len(recorder.times) > 1:
            opts = {**diagnose_options, "timing_samples": 0}
            failed.diagnostics = analyse_run(recorder, failed.stats, owners, accuracy=(
                integ.get_target_accuracy() if not integ.get_fixed_step_mode() else None),
                integrator=scheme, **opts)
    except Exception:
        pass


def _dedupe_keep_last(t, data):
    if t.size < 2:
        return t, data
    keep = np.ones(t.size, bool)
    keep[:-1] = t[1:] > t[:-1]          # of repeated times keep the last sample
    return t[keep], data[keep]


# --------------------------------------------------------------------------- step profile

def profile_steps(diagram, t_final: float, *, collapse_fraction: float = 0.01,
                  max_gap_steps: int = 5, min_steps: int = 3, error_samples: int = 100,
                  timing_samples: int = 8, timing_repeats: int = 20, max_windows: int = 10,
                  **simulate_kwargs) -> StepProfile:
    """Simulate ``diagram`` and report where the integrator's steps go
    (:mod:`simulation.diagnostics` describes what is measured).

    Parameters
    ----------
    diagram : pydrake Diagram
        As for :func:`simulate` (it is cloned, not modified).
    t_final : float
        End time [s].
    collapse_fraction : float
        A step shorter than ``collapse_fraction`` times the run's time-weighted median step
        is collapsed, in (0, 1); default 1/100.
    max_gap_steps : int
        Longer steps bridged inside one window.
    min_steps : int
        Fewest collapsed steps that make a window.
    error_samples : int
        Steps per window (and over the whole run) whose error estimate is recomputed.
    timing_samples, timing_repeats : int
        Recorded states at which the leaves are timed, and repetitions per timing
        (``timing_samples=0`` skips the timing).
    max_windows : int
        Windows listed and analysed (those with the most steps).
    **simulate_kwargs
        Passed to :func:`simulate` (``inputs``, ``integrator``, ``accuracy``,
        ``max_step``, ``defaults``, ``initial_state``, ...); ``log`` defaults to ``[]`` here.

    Returns
    -------
    StepProfile
        See the module docstring for what each part measures.

    Raises
    ------
    ValueError
        A bad option (named), or any of :func:`simulate`'s.
    """
    if "diagnose" in simulate_kwargs or "diagnose_options" in simulate_kwargs:
        raise ValueError("profile_steps() sets diagnose/diagnose_options itself; give the "
                         "options as keyword arguments")
    options = dict(collapse_fraction=collapse_fraction, max_gap_steps=max_gap_steps,
                   min_steps=min_steps, error_samples=error_samples,
                   timing_samples=timing_samples, timing_repeats=timing_repeats,
                   max_windows=max_windows)
    check_options(options)
    simulate_kwargs.setdefault("log", [])
    return simulate(diagram, t_final, diagnose=True, diagnose_options=options,
                    **simulate_kwargs).diagnostics
