"""Where an integrator's steps go: step-collapse windows, the state that limits the step there,
and the cost of each leaf system.

:func:`simulation.simulator.profile_steps` (or ``simulate(..., diagnose=True)``) runs the
simulation as usual while the Simulator monitor records the time and the continuous state after every step (and the discrete
state whenever a discrete or unrestricted update happened). After the run it reports

(a) **collapse windows**: maximal runs of steps shorter than ``collapse_fraction`` times the
    run's time-weighted median step (:func:`time_weighted_median`: the step size that covers
    half of the simulated time; a plain median over steps would sit inside a long stiff phase
    that takes most of the steps), with the number of steps in each. Up to ``max_gap_steps``
    longer steps inside a run are bridged; runs with fewer than ``min_steps`` short steps (e.g.
    single steps cut short by a discrete-update time) are dropped; round-off slivers
    (:data:`simulation.stats.SLIVER`) are merged into the step before them;
(b) **the dominant state** in each window (and, for comparison, over the whole run). Drake 1.51's
    Python bindings do not expose ``IntegratorBase::get_error_estimate()``, so the diagnostic
    recomputes it: for each analysed step it re-takes the step from the recorded state with
    Drake's RK3 tableau (Kutta's third-order method; error estimate ``|x_midpoint - x_RK3|``,
    exactly what ``RungeKutta3Integrator`` computes) through the simulated diagram's own
    ``EvalTimeDerivatives``, and weights it as ``IntegratorBase::CalcErrorNorm`` does with its
    default unit weights (the infinity norm of the absolute error; accuracy is absolute, not
    relative). The state with the largest weighted error is the one that limits the step. For
    ``runge_kutta3`` runs the re-taken step reproduces the recorded one (``reproduction_error``
    is the largest difference); for other schemes it is the RK3 estimate of the same step,
    which ranks the states the same way for a smooth problem but is not that scheme's own
    estimate. Global continuous-state indices are mapped to leaves with
    :func:`simulation.simulator.state_owners`.
    Each window also gets the eigenvalues of the finite-difference Jacobian of the continuous
    state at its middle step: ``h_lambda`` near the explicit scheme's stability limit says a
    stiff mode holds the step there (see :class:`CollapseWindow`).
(c) **cost per leaf**: on ``timing_samples`` recorded states (spread over the run, half of them
    inside the windows if there are any) each leaf system gets a standalone context with its
    inputs fixed at the values they had there; the time of invalidating that context and
    evaluating every output port and (for a leaf with continuous state) its time derivatives,
    minus the time of the invalidation alone, is the leaf's cost of one full evaluation of its
    callbacks [us] (process CPU time, fastest of 3 batches of ``timing_repeats``, median over
    the samples). It is measured outside the integrator, so it counts the leaf's own
    computation (Python callbacks and Drake's port machinery for that leaf), not how often the
    integrator calls it. The whole diagram's ``EvalTimeDerivatives`` is timed the same way; times
    ``derivative_evaluations`` it estimates the run's CPU time in derivatives, to compare with
    the run's ``cpu_time``.

Timings depend on the machine and its load; the step and error results do not.
"""

from __future__ import annotations

import math
import time as _time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram

from simulation.stats import StepStats, sliver_mask

from simulation.introspection import (StateOwner, get_all_discrete_state, owner_of,
                                           set_all_discrete_state)

__all__ = ["StepProfile", "CollapseWindow", "DominantState", "LeafTiming",
           "collapse_windows", "time_weighted_median"]

#: CPU time of this process: less disturbed than wall time by other processes on the machine.
_clock = _time.process_time
#: Timing batches per measurement; the fastest counts (as ``timeit`` does).
_BATCHES = 3

_DEFAULTS = dict(collapse_fraction=0.01, max_gap_steps=5, min_steps=3, error_samples=100,
                 timing_samples=8, timing_repeats=20, max_windows=10)


def check_options(options: dict) -> None:
    """Raise ValueError naming a bad or unknown diagnose option."""
    unknown = sorted(set(options) - set(_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown diagnose option(s) {unknown}; allowed: {sorted(_DEFAULTS)}")
    cf = options.get("collapse_fraction", _DEFAULTS["collapse_fraction"])
    if not (isinstance(cf, (int, float)) and 0 < cf < 1):
        raise ValueError(f"collapse_fraction must be in (0, 1), got {cf!r}")
    for k in ("max_gap_steps", "error_samples", "timing_samples"):
        v = options.get(k, _DEFAULTS[k])
        if not (isinstance(v, (int, np.integer)) and v >= 0):
            raise ValueError(f"{k} must be an integer >= 0, got {v!r}")
    for k in ("min_steps", "timing_repeats", "max_windows"):
        v = options.get(k, _DEFAULTS[k])
        if not (isinstance(v, (int, np.integer)) and v >= 1):
            raise ValueError(f"{k} must be an integer >= 1, got {v!r}")


# --------------------------------------------------------------------------- recording

class StepRecorder:
    """Monitor-side recorder: time and the user diagram's continuous state after every step, a
    snapshot of the discrete state (a context clone if the diagram has abstract state) whenever
    the Simulator's update counters changed. Used by :func:`simulation.simulator.simulate`."""

    def __init__(self, root, plant, simulator):
        self.root, self.plant, self.simulator = root, plant, simulator
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.snap_index: list[int] = []
        self.snaps: list = []
        self._counts = None
        self._abstract = None

    def on_step(self, root_ctx) -> None:
        t = root_ctx.get_time()
        x = self.plant.GetMyContextFromRoot(root_ctx).get_continuous_state_vector().CopyToVector()
        sim = self.simulator
        counts = (sim.get_num_discrete_updates(), sim.get_num_unrestricted_updates())
        if self._abstract is None:
            self._abstract = root_ctx.num_abstract_states() > 0
        if self.times and t <= self.times[-1]:
            self.states[-1] = x           # same instant (an event without a step)
            index = len(self.times) - 1
        else:
            self.times.append(t)
            self.states.append(x)
            index = len(self.times) - 1
        if counts != self._counts:
            self._counts = counts
            snap = root_ctx.Clone() if self._abstract else get_all_discrete_state(root_ctx)
            if self.snap_index and self.snap_index[-1] == index:
                self.snaps[-1] = snap
            else:
                self.snap_index.append(index)
                self.snaps.append(snap)

    def snapshot_for_step(self, j: int):
        """The discrete (or full-context) snapshot in force during the step ending at record j."""
        k = int(np.searchsorted(self.snap_index, j, side="right")) - 1
        return self.snaps[max(k, 0)] if self.snaps else None


class _Scratch:
    """Evaluates the simulated root diagram's derivatives at recorded states."""

    def __init__(self, recorder: StepRecorder):
        self.rec = recorder
        self.root, self.plant = recorder.root, recorder.plant
        self.base = recorder.simulator.get_context().Clone()
        self.ctx = self.base
        # positions of the user diagram's continuous states in the root's vector
        n = len(recorder.states[0]) if recorder.states else 0
        self.n = n
        pc = self.plant.GetMyMutableContextFromRoot(self.ctx)
        nroot = self.ctx.num_continuous_states()
        self.ctx.SetContinuousState(np.zeros(nroot))
        if n:
            pc.SetContinuousState(np.arange(1.0, n + 1.0))
        xr = self.ctx.get_continuous_state_vector().CopyToVector()
        self.idx = np.array([int(np.nonzero(xr == k + 1.0)[0][0]) for k in range(n)], dtype=int)
        self._guards = [s for s in self.root.GetSystems() if type(s).__name__ == "_StallGuard"]

    def reset_guards(self):
        for g in self._guards:      # repeated evaluations at one instant are deliberate here
            g._t_ref, g._count = -math.inf, 0

    def at_step_start(self, j0: int, j1: int):
        """Root context at the start (record j0) of the step ending at record j1."""
        snap = self.rec.snapshot_for_step(j1)
        if snap is not None and not isinstance(snap, np.ndarray):
            self.ctx = snap            # a full context clone (abstract state present)
        else:
            self.ctx = self.base
            if snap is not None and snap.size:
                set_all_discrete_state(self.ctx, snap)
        self.ctx.SetTime(self.rec.times[j0])
        self.plant.GetMyMutableContextFromRoot(self.ctx).SetContinuousState(self.rec.states[j0])
        return self.ctx

    def f(self, t, x):
        self.ctx.SetTime(t)
        self.plant.GetMyMutableContextFromRoot(self.ctx).SetContinuousState(x)
        return self.root.EvalTimeDerivatives(self.ctx).CopyToVector()[self.idx]

    def rk3_error(self, j0: int, j1: int):
        """(weighted error per state, RK3 end state) of the step from record j0 to record j1."""
        self.at_step_start(j0, j1)
        self.reset_guards()
        t0 = self.rec.times[j0]
        h = self.rec.times[j1] - t0
        x0 = self.rec.states[j0]
        k1 = self.f(t0, x0)
        k2 = self.f(t0 + h / 2, x0 + h / 2 * k1)
        k3 = self.f(t0 + h, x0 - h * k1 + 2 * h * k2)
        x1 = x0 + h / 6 * (k1 + 4 * k2 + k3)
        return np.abs(x0 + h * k2 - x1), x1

    def jacobian(self, j0: int, j1: int):
        """Central-difference Jacobian d xdot / d x of the user diagram's continuous state at the
        start of the step from record j0 to j1 (relative perturbation 1e-7)."""
        self.at_step_start(j0, j1)
        self.reset_guards()
        t0, x0 = self.rec.times[j0], np.array(self.rec.states[j0], dtype=float)
        n = x0.size
        J = np.zeros((n, n))
        for i in range(n):
            d = 1e-7 * max(1.0, abs(x0[i]))
            xp, xm = x0.copy(), x0.copy()
            xp[i] += d
            xm[i] -= d
            J[:, i] = (self.f(t0, xp) - self.f(t0, xm)) / (2 * d)
        return J


# --------------------------------------------------------------------------- results

@dataclass(frozen=True)
class DominantState:
    """A continuous state that had the largest weighted error estimate in some analysed steps."""

    system: str          #: leaf path (relative to the simulated diagram)
    state_index: int     #: index in that leaf's continuous state
    global_index: int    #: index in the diagram's continuous state
    share: float         #: fraction of the analysed steps in which it dominated

    def __str__(self):
        return f"{self.system}[{self.state_index}] {100 * self.share:.0f}%"


@dataclass(frozen=True)
class CollapseWindow:
    """An interval in which the step size collapsed.

    ``steps`` counts every step in ``[t_start, t_end]``, ``short_steps`` those below the
    collapse threshold; ``dominant`` ranks the states by how often they had the largest
    weighted error estimate among ``analysed_steps`` of the window's steps; ``error_ratio`` is
    the median of (estimated error norm / accuracy) over them (about 0.1-1 where error control
    sets the step; ``nan`` without an accuracy). ``fastest_rate`` [1/s] is the largest
    eigenvalue magnitude of the finite-difference Jacobian of the continuous state at the
    window's middle analysed step, ``fastest_mode`` the states with the largest components of
    its eigenvector, ``h_lambda = median_step * fastest_rate``: about 1-2.5 means the explicit
    step is held at its stability limit (RK3's region reaches 2.5 on the negative real axis,
    1.7 on the imaginary one) -- a stiff mode, not accuracy, sets the step.
    """

    t_start: float
    t_end: float
    steps: int
    short_steps: int
    smallest_step: float
    median_step: float
    analysed_steps: int = 0
    dominant: tuple = ()
    error_ratio: float = math.nan
    fastest_rate: float = math.nan
    fastest_mode: tuple = ()
    h_lambda: float = math.nan

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass(frozen=True)
class LeafTiming:
    """Cost of one full evaluation of a leaf's callbacks (all outputs + derivatives) [us]."""

    system: str
    type: str
    outputs_us: float
    derivatives_us: float
    has_continuous_state: bool

    @property
    def total_us(self) -> float:
        return self.outputs_us + (0.0 if math.isnan(self.derivatives_us) else self.derivatives_us)


@dataclass
class StepProfile:
    """Result of :func:`profile_steps`; ``str(profile)`` / :meth:`summary` is a readable report.

    Attributes
    ----------
    stats : StepStats
        The run's step statistics.
    integrator : str
    accuracy : float or None
        Target accuracy (``None`` for fixed-step integrators).
    median_step, threshold : float
        Time-weighted median step of the run (:func:`time_weighted_median`) and the collapse
        threshold ``collapse_fraction * median_step`` [s].
    windows : list of CollapseWindow
        The collapse windows, chronological (at most ``max_windows``, the ones with most steps).
    steps_in_windows : int
        Steps inside all windows found (also those beyond ``max_windows``).
    run_dominant : tuple of DominantState
        Dominant states over ``error_samples`` steps spread over the whole run.
    run_error_ratio : float
        Median estimated error norm / accuracy over those steps.
    reproduction_error : float
        Largest ``|x_RK3 re-taken - x recorded|`` over the analysed steps (~round-off for
        ``runge_kutta3``; for other schemes the two methods' difference).
    leaf_timings : list of LeafTiming
        Sorted by cost, most expensive first.
    derivative_us : float
        One ``EvalTimeDerivatives`` of the whole diagram [us] (median over the samples).
    estimated_derivative_time : float
        ``derivative_us * derivative_evaluations`` [s] (CPU time; compare ``stats.cpu_time``).
    step_times : ndarray
        Monitor times [s] (start time first); ``np.diff`` gives the step sizes.
    """

    stats: StepStats
    integrator: str
    accuracy: float | None
    median_step: float
    threshold: float
    windows: list = field(default_factory=list)
    steps_in_windows: int = 0
    run_dominant: tuple = ()
    run_error_ratio: float = math.nan
    reproduction_error: float = math.nan
    leaf_timings: list = field(default_factory=list)
    derivative_us: float = math.nan
    estimated_derivative_time: float = math.nan
    step_times: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def summary(self, leaves: int = 12) -> str:
        """The report as text: statistics, windows table, dominant states, leaf cost table."""
        s = self.stats
        acc = "fixed step" if self.accuracy is None else f"accuracy {self.accuracy:g}"
        lines = [f"integrator {self.integrator}, {acc}", s.summary(),
                 f"collapse threshold {self.threshold:.3g} s (time-weighted median step "
                 f"{self.median_step:.3g} s);"
                 f" {len(self.windows)} window(s) listed, {self.steps_in_windows} steps "
                 f"({_pct(self.steps_in_windows, s.steps)}) inside windows"]
        if self.windows:
            lines.append("(err/acc: median recomputed error norm / accuracy; << 1 means the step "
                         "was not set by error control: an event time, a witness, a slow step)")
            lines.append("(h*lam: median step x the Jacobian's largest |eigenvalue|; ~1-2.5 = an "
                         "explicit step held at its stability limit by that mode)")
            lines.append(f"{'t_start [s]':>12} {'t_end [s]':>12} {'steps':>8} {'min h [s]':>10} "
                         f"{'med h [s]':>10} {'err/acc':>8} {'h*lam':>7}  dominant state "
                         "(share of analysed) | fastest mode")
            for w in self.windows:
                dom = ", ".join(str(d) for d in w.dominant[:3]) or "-"
                fm = ", ".join(str(d) for d in w.fastest_mode[:2]) or "-"
                lines.append(f"{w.t_start:12.6f} {w.t_end:12.6f} {w.steps:8d} "
                             f"{w.smallest_step:10.3g} {w.median_step:10.3g} "
                             f"{w.error_ratio:8.2f} {w.h_lambda:7.2f}  {dom} | {fm}")
        dom = ", ".join(str(d) for d in self.run_dominant[:3]) or "-"
        lines.append(f"whole run (sampled steps): dominant {dom}; median err/acc "
                     f"{self.run_error_ratio:.2f}; RK3 re-take vs recorded "
                     f"{self.reproduction_error:.2g}")
        if self.leaf_timings:
            lines.append(f"derivative evaluation of the whole diagram: {self.derivative_us:.1f} "
                         f"us CPU x {s.derivative_evaluations} = "
                         f"{self.estimated_derivative_time:.3g} s of the run's {s.cpu_time:.3g} s "
                         "CPU")
            lines.append(f"{'leaf':<44} {'type':<26} {'outputs us':>10} {'xdot us':>8}")
            for lt in self.leaf_timings[:leaves]:
                xd = "-" if math.isnan(lt.derivatives_us) else f"{lt.derivatives_us:.1f}"
                lines.append(f"{lt.system[:44]:<44} {lt.type[:26]:<26} {lt.outputs_us:10.1f} "
                             f"{xd:>8}")
        return "\n".join(lines)

    def __str__(self):
        return self.summary()


def _pct(a, b):
    return f"{100.0 * a / b:.1f} %" if b else "-"


# --------------------------------------------------------------------------- analysis

def time_weighted_median(h) -> float:
    """The step size [s] that half of the simulated time is covered by steps at most as long:
    the median of the step sizes weighted by their duration.

    Unlike the plain median of the step count it is set by where the integrator is at ease: a
    stiff phase that takes 90 % of the steps in 10 % of the time leaves it at the step size of
    the other 90 % of the time.
    """
    h = np.sort(np.asarray(h, dtype=float))
    if h.size == 0:
        return math.nan
    c = np.cumsum(h)
    return float(h[int(np.searchsorted(c, 0.5 * c[-1]))])


def collapse_windows(times, collapse_fraction=0.01, max_gap_steps=5, min_steps=3):
    """Windows of collapsed steps from the monitor times (see the module docstring, (a)).

    The reference step is :func:`time_weighted_median` of the steps, the threshold
    ``collapse_fraction`` times it. Returns ``(reference_step, threshold, [(i_first, i_last),
    ...])`` where the steps ``i`` (from ``times[i]`` to ``times[i + 1]``) ``i_first..i_last``
    form a window.
    """
    t = np.asarray(times, dtype=float)
    h = np.diff(t)
    if h.size == 0:
        return math.nan, math.nan, []
    med = time_weighted_median(h)
    thr = collapse_fraction * med
    short = np.nonzero(h < thr)[0]
    groups = []
    if short.size:
        start = prev = int(short[0])
        count = 1
        for i in short[1:]:
            i = int(i)
            if i - prev - 1 <= max_gap_steps:
                prev, count = i, count + 1
                continue
            groups.append((start, prev, count))
            start = prev = i
            count = 1
        groups.append((start, prev, count))
    return med, thr, [(a, b) for a, b, c in groups if c >= min_steps]


def _dominant(errors, owners):
    """DominantState tuple from a list of per-state error vectors."""
    if not errors:
        return (), []
    tops = Counter(int(np.argmax(e)) for e in errors)
    out = []
    for k, c in tops.most_common():
        o = owner_of(owners, k)
        out.append(DominantState(o.path if o else "?", o.locate(k) if o else k, k,
                                 c / len(errors)))
    return tuple(out), [float(np.max(e)) for e in errors]


def _fastest_mode(scratch, j0, j1, owners):
    """(largest |eigenvalue| [1/s], DominantState tuple of its eigenvector's main states)."""
    try:
        J = scratch.jacobian(j0, j1)
        if not np.all(np.isfinite(J)):
            return math.nan, ()
        lam, vec = np.linalg.eig(J)
    except Exception:
        return math.nan, ()
    k = int(np.argmax(np.abs(lam)))
    v = np.abs(vec[:, k])
    v = v / v.sum() if v.sum() > 0 else v
    mode = []
    for i in np.argsort(v)[::-1][:3]:
        if v[i] < 0.05:
            break
        o = owner_of(owners, int(i))
        mode.append(DominantState(o.path if o else "?", o.locate(int(i)) if o else int(i),
                                  int(i), float(v[i])))
    return float(np.abs(lam[k])), tuple(mode)


def _sample(indices, n):
    indices = np.asarray(indices)
    if n <= 0 or indices.size == 0:
        return np.zeros(0, dtype=int)
    if indices.size <= n:
        return indices
    return indices[np.unique(np.linspace(0, indices.size - 1, n).round().astype(int))]


def analyse_run(recorder: StepRecorder, stats: StepStats, owners: list[StateOwner],
                accuracy: float | None, integrator: str, **options) -> StepProfile:
    """Turn a :class:`StepRecorder` of a finished run into a :class:`StepProfile`."""
    check_options(options)
    o = {**_DEFAULTS, **options}
    all_times = np.asarray(recorder.times, dtype=float)
    # drop the start record of every round-off sliver step: the step before it and the sliver
    # become one step (they differ by ~1e-16 s)
    sliver = sliver_mask(all_times) if all_times.size else np.zeros(0, bool)
    rec = np.nonzero(~np.concatenate([sliver, [False]]))[0] if all_times.size else \
        np.zeros(0, int)
    times = all_times[rec]
    med, thr, groups = collapse_windows(times, o["collapse_fraction"], o["max_gap_steps"],
                                        o["min_steps"])
    h = np.diff(times)
    in_windows = int(sum(b - a + 1 for a, b in groups))
    listed = sorted(sorted(groups, key=lambda g: g[1] - g[0], reverse=True)[:o["max_windows"]])
    profile = StepProfile(stats=stats, integrator=integrator, accuracy=accuracy,
                          median_step=med, threshold=thr, steps_in_windows=in_windows,
                          step_times=all_times)
    if h.size == 0 or recorder.states[0].size == 0:
        profile.windows = [CollapseWindow(float(times[a]), float(times[b + 1]), b - a + 1,
                                          int(np.sum(h[a:b + 1] < thr)),
                                          float(h[a:b + 1].min()),
                                          float(np.median(h[a:b + 1]))) for a, b in listed]
        return profile
    scratch = _Scratch(recorder)
    repro = 0.0

    def errors_of(steps):
        nonlocal repro
        errs = []
        for i in steps:                 # clean step i: record rec[i] -> rec[i + 1]
            j0, j1 = int(rec[int(i)]), int(rec[int(i) + 1])
            e, x1 = scratch.rk3_error(j0, j1)
            if np.all(np.isfinite(e)):
                errs.append(e)
                repro = max(repro, float(np.max(np.abs(x1 - recorder.states[j1]))))
        return errs

    windows = []
    for a, b in listed:
        hs = h[a:b + 1]
        errs = errors_of(_sample(np.arange(a, b + 1), o["error_samples"]))
        dom, norms = _dominant(errs, owners)
        ratio = (float(np.median(norms)) / accuracy) if (errs and accuracy) else math.nan
        mid = (a + b) // 2
        rate, mode = _fastest_mode(scratch, int(rec[mid]), int(rec[mid + 1]), owners)
        windows.append(CollapseWindow(float(times[a]), float(times[b + 1]), b - a + 1,
                                      int(np.sum(hs < thr)), float(hs.min()),
                                      float(np.median(hs)), len(errs), dom, ratio,
                                      rate, mode, float(np.median(hs)) * rate))
    profile.windows = windows
    errs = errors_of(_sample(np.arange(h.size), o["error_samples"]))
    profile.run_dominant, norms = _dominant(errs, owners)
    if errs and accuracy:
        profile.run_error_ratio = float(np.median(norms)) / accuracy
    profile.reproduction_error = repro
    if o["timing_samples"]:
        n = o["timing_samples"]
        inside = np.concatenate([np.arange(a, b + 1) for a, b in listed]) if listed else []
        picks = list(_sample(np.arange(h.size), n - n // 2 if len(inside) else n))
        picks += list(_sample(inside, n // 2))
        _time_leaves(profile, scratch, [(int(rec[i]), int(rec[i + 1])) for i in picks],
                     o["timing_repeats"])
    return profile


# --------------------------------------------------------------------------- timing

def _leaves(diagram, ctx, prefix=""):
    for sub in diagram.GetSystems():
        sc = diagram.GetSubsystemContext(sub, ctx)
        path = f"{prefix}{sub.get_name()}"
        if isinstance(sub, Diagram):
            yield from _leaves(sub, sc, path + "/")
        else:
            yield path, sub, sc


def _standalone(leaf, sc):
    """A context of ``leaf`` alone, its state/time/parameters from ``sc``, inputs fixed at their
    values in ``sc``; returns (context, [FixedInputPortValue])."""
    lc = leaf.CreateDefaultContext()
    lc.SetTimeStateAndParametersFrom(sc)
    fixed = []
    for i in range(leaf.num_input_ports()):
        port = leaf.get_input_port(i)
        try:
            value = port.EvalAbstract(sc)
        except Exception:
            continue                      # an unconnected (optional) input
        fixed.append(port.FixValue(lc, value))
    return lc, fixed


def _invalidate(lc, fixed, t, xc, xd):
    lc.SetTime(t)
    if xc is not None:
        lc.SetContinuousState(xc)
    for i, v in xd:
        lc.SetDiscreteState(i, v)
    for f in fixed:
        f.GetMutableData()


def _time_leaf(leaf, sc, repeats):
    lc, fixed = _standalone(leaf, sc)
    t = lc.get_time()
    nc = lc.num_continuous_states()
    xc = lc.get_continuous_state_vector().CopyToVector() if nc else None
    xd = [(i, lc.get_discrete_state(i).CopyToVector())
          for i in range(lc.num_discrete_state_groups())]
    ports = [leaf.get_output_port(i) for i in range(leaf.num_output_ports())]
    good = []
    for p in ports:
        try:
            p.EvalAbstract(lc)
            good.append(p)
        except Exception:
            pass
    if nc:
        leaf.EvalTimeDerivatives(lc)

    def loop(fn):
        best = math.inf
        for _ in range(_BATCHES):
            t0 = _clock()
            for _ in range(repeats):
                _invalidate(lc, fixed, t, xc, xd)
                fn()
            best = min(best, (_clock() - t0) / repeats)
        return best

    base = loop(lambda: None)
    outs = loop(lambda: [p.EvalAbstract(lc) for p in good]) - base
    der = (loop(lambda: leaf.EvalTimeDerivatives(lc)) - base) if nc else math.nan
    return max(outs, 0.0) * 1e6, (max(der, 0.0) * 1e6 if nc else math.nan), bool(nc)


def _time_leaves(profile: StepProfile, scratch: _Scratch, records, repeats):
    root, plant = scratch.root, scratch.plant
    per_leaf: dict = {}
    der_us = []
    prefix = plant.get_name() + "/"
    for j0, j1 in records:
        ctx = scratch.at_step_start(j0, j1)
        scratch.reset_guards()
        root.EvalTimeDerivatives(ctx)          # fill every cache on the continuous path
        for path, leaf, sc in _leaves(root, ctx):
            if type(leaf).__name__ == "_StallGuard":
                continue
            try:
                o, d, has = _time_leaf(leaf, sc, repeats)
            except Exception:
                continue
            name = path[len(prefix):] if path.startswith(prefix) else path
            per_leaf.setdefault(name, (type(leaf).__name__, has, [], []))
            per_leaf[name][2].append(o)
            per_leaf[name][3].append(d)
        xr = ctx.get_continuous_state_vector().CopyToVector()
        t = ctx.get_time()

        def loop(fn):
            best = math.inf
            for _ in range(_BATCHES):
                scratch.reset_guards()
                t0 = _clock()
                for _ in range(repeats):
                    ctx.SetTime(t)
                    ctx.SetContinuousState(xr)
                    fn()
                best = min(best, (_clock() - t0) / repeats)
            return best
        base = loop(lambda: None)
        der_us.append(max(loop(lambda: root.EvalTimeDerivatives(ctx)) - base, 0.0) * 1e6)
    timings = [LeafTiming(name, typ, float(np.median(o)),
                          float(np.median(d)) if has else math.nan, has)
               for name, (typ, has, o, d) in per_leaf.items()]
    profile.leaf_timings = sorted(timings, key=lambda lt: lt.total_us, reverse=True)
    if der_us:
        profile.derivative_us = float(np.median(der_us))
        profile.estimated_derivative_time = (profile.derivative_us * 1e-6
                                             * profile.stats.derivative_evaluations)
