"""Joint readings of a paper's unstated values: which set of values reproduces which published
numbers, and which numbers pull against each other.

A paper leaves values out (a motor inertia, a filter cutoff) or states one ambiguously (on which
side of a gear a friction coefficient acts). Choosing each alone, against the claim it most
affects, can hide that no single set reproduces all of the paper's numbers. The functions here
take a model as a function ``evaluate(values) -> {target id: model value}`` and the published
numbers as :class:`Target` s, and

* :func:`compare_readings` tabulates discrete alternatives (readings) against every target;
* :func:`fit` fits continuous values jointly within physical bounds (least squares on
  log-ratios, :func:`scipy.optimize.least_squares`, in log-parameters) and reports, at the fit,
  which targets pull each value up and which down;
* :func:`value_needed` finds the one value of one parameter that reproduces one target (or says
  that none within the bounds does, and which way the target moves).

The residual of a target is ``log(model / published)`` for ``check="approx"`` and the hinge of
it for ``"less"`` (only a model value above the bound counts) and ``"greater"``; a target is
within tolerance when ``|model / published - 1| <= tolerance`` (approx) or the bound holds.
Nothing here changes a model's documented assumptions: a fitted value becomes an assumption only
with its physical justification written where the paper's module keeps them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from analysis.fitting import solve

__all__ = ["Target", "ReadingResult", "FitResult", "residual", "within", "compare_readings",
           "fit", "value_needed"]

_CHECKS = ("approx", "less", "greater")


@dataclass(frozen=True)
class Target:
    """A published number: ``id``, ``published`` value (> 0), ``tolerance`` (relative, for
    ``check="approx"``), ``check`` in {'approx', 'less', 'greater'} (the model value must be
    close to / below / above ``published``)."""

    id: str
    published: float
    tolerance: float = 0.10
    check: str = "approx"

    def __post_init__(self):
        if self.check not in _CHECKS:
            raise ValueError(f"Target {self.id!r}: check = {self.check!r} is not allowed: must "
                             f"be one of {_CHECKS}")
        if not (isinstance(self.published, (int, float)) and math.isfinite(self.published)
                and self.published > 0):
            raise ValueError(f"Target {self.id!r}: published = {self.published!r} is not "
                             "allowed: must be a finite number > 0 (residuals are log-ratios)")
        if not (math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise ValueError(f"Target {self.id!r}: tolerance = {self.tolerance!r} is not "
                             "allowed: must be finite and >= 0")


def residual(value: float, target: Target) -> float:
    """``log(value / published)`` (approx), its positive part (less) or negative part
    (greater). A non-positive or non-finite model value raises ValueError."""
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"target {target.id!r}: model value {value!r} is not a finite number "
                         "> 0, so it has no log-ratio to the published one")
    r = math.log(value / target.published)
    if target.check == "less":
        return max(r, 0.0)
    if target.check == "greater":
        return min(r, 0.0)
    return r


def within(value: float, target: Target) -> bool:
    """Whether ``value`` reproduces ``target`` (relative tolerance, or the bound)."""
    if target.check == "less":
        return value <= target.published
    if target.check == "greater":
        return value >= target.published
    return abs(value / target.published - 1.0) <= target.tolerance


def _evaluate(evaluate, values, targets):
    got = evaluate(dict(values))
    missing = [t.id for t in targets if t.id not in got]
    if missing:
        raise KeyError(f"evaluate() returned no value for the targets {missing} (it gave "
                       f"{sorted(got)})")
    return {t.id: float(got[t.id]) for t in targets}


@dataclass
class ReadingResult:
    """One reading: its ``name``, ``values``, the model ``outputs`` per target, ``residuals``
    (log-ratios), ``within`` flags and ``note``."""

    name: str
    values: dict
    outputs: dict
    residuals: dict
    within: dict
    note: str = ""

    @property
    def n_within(self) -> int:
        return sum(self.within.values())

    @property
    def rms(self) -> float:
        """RMS of the log residuals (0: every target exactly)."""
        r = np.array(list(self.residuals.values()))
        return float(np.sqrt(np.mean(r ** 2))) if r.size else 0.0


def compare_readings(evaluate: Callable[[dict], Mapping[str, float]], targets: Sequence[Target],
                     readings: Mapping[str, Mapping], notes: Mapping[str, str] | None = None
                     ) -> list[ReadingResult]:
    """Every reading (name -> values passed to ``evaluate``) against every target."""
    if not readings:
        raise ValueError("compare_readings(): readings is empty: give at least one "
                         "name -> values mapping")
    out = []
    for name, values in readings.items():
        got = _evaluate(evaluate, values, targets)
        out.append(ReadingResult(
            name=name, values=dict(values), outputs=got,
            residuals={t.id: residual(got[t.id], t) for t in targets},
            within={t.id: within(got[t.id], t) for t in targets},
            note=(notes or {}).get(name, "")))
    return out


@dataclass
class FitResult:
    """A joint fit: ``values`` (fitted and fixed), ``outputs``, ``residuals``, ``within`` per
    target, ``sensitivity`` (target -> parameter -> d residual / d log parameter at the fit),
    ``pulls`` (parameter -> {'up': [...], 'down': [...]}: the targets whose residual the
    parameter would reduce by moving up / down), ``at_bound`` (parameters fitted onto a bound),
    ``nfev`` and scipy's ``message``."""

    values: dict
    outputs: dict
    residuals: dict
    within: dict
    sensitivity: dict
    pulls: dict
    at_bound: list
    nfev: int
    message: str = ""
    conflicts: list = field(default_factory=list)

    @property
    def all_within(self) -> bool:
        return all(self.within.values())


def _check_bounds(bounds, x0):
    for name, (lo, hi) in bounds.items():
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"fit(): bounds[{name!r}] = ({lo!r}, {hi!r}) is not allowed: must "
                             "be finite with 0 < lo < hi (parameters are fitted in log scale)")
        if name not in x0:
            raise ValueError(f"fit(): no start value x0[{name!r}]")
        if not lo <= x0[name] <= hi:
            raise ValueError(f"fit(): x0[{name!r}] = {x0[name]!r} is outside its bounds "
                             f"({lo!r}, {hi!r})")


def fit(evaluate: Callable[[dict], Mapping[str, float]], targets: Sequence[Target],
        bounds: Mapping[str, tuple], x0: Mapping[str, float], fixed: Mapping | None = None,
        weights: Mapping[str, float] | None = None, max_nfev: int = 60,
        diff_step: float = 0.02) -> FitResult:
    """Fit the parameters of ``bounds`` jointly so the model reproduces ``targets``.

    Least squares on the (weighted) log residuals over ``log(parameter)`` within ``bounds``
    (``scipy.optimize.least_squares``, trust-region reflective, forward differences of relative
    step ``diff_step`` in log space: a simulated model is not smooth below its integration
    accuracy); ``fixed`` values are passed to ``evaluate`` unchanged. ``pulls`` and
    ``conflicts`` come from the sensitivity at the fit: two targets conflict on a parameter when
    one needs it up and the other down (both unresolved, i.e. not within tolerance).
    """
    if not targets:
        raise ValueError("fit(): targets is empty")
    if not bounds:
        raise ValueError("fit(): bounds is empty: nothing to fit")
    _check_bounds(bounds, x0)
    names = list(bounds)
    fixed = dict(fixed or {})
    w = np.array([float((weights or {}).get(t.id, 1.0)) for t in targets])
    lo = np.log([bounds[n][0] for n in names])
    hi = np.log([bounds[n][1] for n in names])
    cache = {}

    def outputs_at(z):
        key = tuple(np.round(z, 12))
        if key not in cache:
            vals = dict(fixed, **{n: float(np.exp(v)) for n, v in zip(names, z)})
            cache[key] = _evaluate(evaluate, vals, targets)
        return cache[key]

    def res(z):
        got = outputs_at(z)
        return w * np.array([residual(got[t.id], t) for t in targets])

    z0 = np.clip(np.log([x0[n] for n in names]), lo, hi)
    sol = solve(res, z0, lo, hi, diff_step=diff_step, max_nfev=max_nfev, x_scale=1.0)
    z = sol.x
    got = outputs_at(z)
    # sensitivity of each residual to each log parameter at the fit (one-sided, inward)
    sens = {t.id: {} for t in targets}
    for k, n in enumerate(names):
        h = diff_step if z[k] + diff_step <= hi[k] else -diff_step
        zz = z.copy()
        zz[k] += h
        g2 = outputs_at(zz)
        for t in targets:
            sens[t.id][n] = (math.log(g2[t.id] / got[t.id])) / h
    resid = {t.id: residual(got[t.id], t) for t in targets}
    ok = {t.id: within(got[t.id], t) for t in targets}
    pulls, conflicts = {}, []
    for n in names:
        up = [t.id for t in targets if resid[t.id] != 0 and resid[t.id] * sens[t.id][n] < 0]
        down = [t.id for t in targets if resid[t.id] != 0 and resid[t.id] * sens[t.id][n] > 0]
        pulls[n] = dict(up=up, down=down)
        for a in up:
            for b in down:
                if not ok[a] and not ok[b]:
                    conflicts.append((n, a, b))
    at_bound = [n for k, n in enumerate(names)
                if min(z[k] - lo[k], hi[k] - z[k]) < 1e-6 * max(1.0, abs(z[k]))]
    values = dict(fixed, **{n: float(np.exp(v)) for n, v in zip(names, z)})
    return FitResult(values=values, outputs=got, residuals=resid, within=ok, sensitivity=sens,
                     pulls=pulls, at_bound=at_bound, nfev=sol.nfev, message=sol.message,
                     conflicts=conflicts)


def value_needed(evaluate: Callable[[dict], Mapping[str, float]], target: Target, name: str,
                 bounds: tuple, base: Mapping | None = None, rtol: float = 0.01,
                 max_evals: int = 12) -> tuple[float | None, dict[float, float]]:
    """The value of parameter ``name`` within ``bounds`` at which the model gives ``target``'s
    published number (the other values as in ``base``), by bisection in log scale on the sign of
    ``log(model / published)``; ``None`` when the model stays on one side over the bounds.

    Returns ``(value or None, {value: model output})``: the evaluations made, so a report can
    say which way the target moves when no value reproduces it.
    """
    lo, hi = bounds
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"value_needed(): bounds = {bounds!r} is not allowed: must be finite "
                         "with 0 < lo < hi")
    if not (math.isfinite(rtol) and rtol > 0):
        raise ValueError(f"value_needed(): rtol = {rtol!r} is not allowed: must be finite and > 0")
    base = dict(base or {})
    seen = {}

    def f(v):
        got = _evaluate(evaluate, dict(base, **{name: v}), [target])[target.id]
        seen[v] = got
        if not math.isfinite(got):
            raise ValueError(f"value_needed(): the model gives {got!r} for {target.id!r} at "
                             f"{name} = {v!r}")
        # a model value <= 0 (e.g. no contact at all) is below any published value > 0
        return math.log(got / target.published) if got > 0 else -math.inf

    a, b = math.log(lo), math.log(hi)
    fa, fb = f(lo), f(hi)
    if fa == 0:
        return lo, seen
    if fb == 0:
        return hi, seen
    if fa * fb > 0:
        return None, seen
    for _ in range(max_evals):
        if b - a <= math.log1p(rtol):
            break
        m = 0.5 * (a + b)
        fm = f(math.exp(m))
        if fm == 0:
            return math.exp(m), seen
        if fa * fm < 0:
            b, fb = m, fm
        else:
            a, fa = m, fm
    if not (math.isfinite(fa) and math.isfinite(fb)):
        return float(math.exp(0.5 * (a + b))), seen
    # the log-linear interpolation between the bracketing values
    return float(math.exp(a - fa * (b - a) / (fb - fa))), seen
