"""Joint readings of a paper's unstated values: which set of values reproduces which published
numbers, and which numbers pull against each other.

A paper leaves values out (a motor inertia, a filter cutoff) or states one ambiguously (on which
side of a gear a friction coefficient acts). Choosing each alone, against the claim it most
affects, can hide that no single set reproduces all of the paper's numbers. The functions here
take a model as a function ``evaluate(values) -> {target id: model value}`` and the published
numbers as :class:`Target` s, and

* :func:`compare_readings` tabulates discrete alternatives (readings) against every target;
* :func:`fit` fits continuous values jointly within physical bounds (least squares on
  log-ratios in log-parameters, through :func:`analysis.identify.identify` with the targets as
  a :class:`~analysis.identify.TargetRecord`: one fitting path) and reports, at the fit, which
  targets pull each value up and which down, with identify's standard errors;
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

from analysis.fitting import Target, residual, within

__all__ = ["Target", "ReadingResult", "FitResult", "residual", "within", "compare_readings",
           "fit", "value_needed"]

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
    ``nfev`` and scipy's ``message``, ``identification`` (the
    :class:`analysis.identify.IdentificationResult` of the fit: errors and intervals)."""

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
    identification: object = None

    def uncertainty(self) -> dict:
        """{value: (standard error, (95 % interval))} from :attr:`identification`."""
        idr = self.identification
        return {} if idr is None else {n: (idr.standard_errors[n], tuple(idr.intervals[n]))
                                       for n in idr.names}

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

    A thin front of :func:`analysis.identify.identify`: the targets are one
    :class:`~analysis.identify.TargetRecord` (published numbers), the values a plain mapping
    (``fixed`` and ``x0``), fitted in log scale within ``bounds`` by the shared least-squares
    core (:mod:`analysis.fitting`: trust-region reflective, scipy's forward differences of
    relative step ``diff_step`` in log space -- a simulated model is not smooth below its
    integration accuracy); ``fixed`` values are passed to ``evaluate`` unchanged. ``pulls``
    and ``conflicts`` come from the sensitivity at the fit: two targets conflict on a
    parameter when one needs it up and the other down (both unresolved, i.e. not within
    tolerance). ``identification`` is identify's result (standard errors and 95 % intervals
    from the Jacobian and the scatter of the log residuals, correlations, the combinations the
    targets cannot separate); with as many targets as values there is no scatter to read an
    error from (``identification.dof`` says how many are left).
    """
    from analysis.identify import TargetRecord, identify
    if not targets:
        raise ValueError("fit(): targets is empty")
    if not bounds:
        raise ValueError("fit(): bounds is empty: nothing to fit")
    _check_bounds(bounds, x0)
    names = list(bounds)
    fixed = dict(fixed or {})
    ids = {t.id for t in targets}
    w = {k: float(v) for k, v in (weights or {}).items() if k in ids}
    cache = {}

    def outputs_at(vals):
        key = tuple(float(vals[n]) for n in names)
        if key not in cache:
            cache[key] = _evaluate(evaluate, vals, targets)
        return cache[key]

    base = dict(fixed, **{n: float(x0[n]) for n in names})
    idr = identify(None, base, {n: tuple(map(float, bounds[n])) for n in names},
                   [TargetRecord("published", list(targets), outputs_at, w or None)],
                   max_nfev=max_nfev, diff_step=diff_step)
    values = dict(idr.params)
    got = outputs_at(values)
    hi = {n: float(np.log(bounds[n][1])) for n in names}
    # sensitivity of each residual to each log parameter at the fit (one-sided, inward)
    sens = {t.id: {} for t in targets}
    for n in names:
        z = idr.coordinates[n]
        h = diff_step if z + diff_step <= hi[n] else -diff_step
        g2 = outputs_at(dict(values, **{n: float(np.exp(z + h))}))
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
    return FitResult(values=values, outputs=got, residuals=resid, within=ok, sensitivity=sens,
                     pulls=pulls, at_bound=list(idr.at_bound), nfev=idr.nfev,
                     message=idr.message, conflicts=conflicts, identification=idr)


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
