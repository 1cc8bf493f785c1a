"""The one bounded least-squares core of :mod:`analysis.calibrate` and :mod:`analysis.identify`.

Both fit parameters ``x`` by minimising ``sum r(z)^2`` over internal coordinates ``z`` (``log x``
for a positive parameter, ``x / scale`` otherwise) within bounds, with
:func:`scipy.optimize.least_squares` (trust-region reflective). What each adds is only its
residual: :mod:`analysis.calibrate` the log-ratios of a model's numbers to published ones,
:mod:`analysis.identify` the weighted differences between a simulated or linearized diagram and
measured time and frequency records (published numbers being one more kind of record there).

:func:`solve` runs the optimiser; :func:`uncertainty` turns the Jacobian and the residual at the
solution into standard errors, 95 % intervals, the correlation matrix and the parameter
combinations the data cannot separate (small singular values of the Jacobian, or correlations
near +-1). Nothing here imports pydrake.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import scipy.optimize
import scipy.stats

__all__ = ["Transform", "solve", "uncertainty", "Uncertainty", "at_bounds", "Target", "residual",
           "within"]


@dataclass(frozen=True)
class Transform:
    """The internal coordinate of one parameter: ``"log"`` (``z = log x``, for ``lo >= 0`` and a
    start ``> 0``) or ``"linear"`` (``z = x / scale``)."""

    kind: str
    scale: float = 1.0

    @staticmethod
    def choose(x0: float, lo: float, hi: float) -> "Transform":
        if lo >= 0 and x0 > 0:
            return Transform("log")
        s = abs(x0) if x0 != 0 else (hi - lo if math.isfinite(hi - lo) else 1.0)
        return Transform("linear", float(s))

    # numpy's log/exp (not math's, which differ in the last bit on some machines): the same
    # bits as a caller that transforms whole arrays with numpy
    def to_z(self, x: float) -> float:
        if self.kind == "log":
            return float(np.log(x)) if x > 0 else -math.inf
        return x / self.scale

    def to_x(self, z: float) -> float:
        return float(np.exp(z)) if self.kind == "log" else z * self.scale

    def dx_dz(self, z: float) -> float:
        return float(np.exp(z)) if self.kind == "log" else self.scale


def solve(residual: Callable[[np.ndarray], np.ndarray], z0: Sequence[float],
          lo: Sequence[float], hi: Sequence[float], *, jac="2-point", diff_step=None,
          max_nfev: int | None = None, x_scale=1.0, ftol: float = 1e-8, xtol: float = 1e-8,
          gtol: float = 1e-8):
    """:func:`scipy.optimize.least_squares` (method ``"trf"``) of ``residual`` from ``z0``
    within ``[lo, hi]``: the single optimiser call of the package. ``jac``: ``"2-point"``
    (scipy's forward differences of relative step ``diff_step``) or a callable ``J(z)``.
    Returns scipy's ``OptimizeResult``."""
    return scipy.optimize.least_squares(residual, np.asarray(z0, dtype=float),
                                        bounds=(np.asarray(lo, float), np.asarray(hi, float)),
                                        method="trf", jac=jac, diff_step=diff_step,
                                        max_nfev=max_nfev, x_scale=x_scale, ftol=ftol,
                                        xtol=xtol, gtol=gtol)


def at_bounds(z, lo, hi, rtol: float = 1e-6) -> list[int]:
    """Indices of the coordinates within ``rtol`` (relative, at least absolute) of a bound."""
    z, lo, hi = (np.asarray(a, float) for a in (z, lo, hi))
    tol = rtol * np.maximum(1.0, np.abs(z))
    return [k for k in range(z.size) if min(z[k] - lo[k], hi[k] - z[k]) < tol[k]]


@dataclass
class Uncertainty:
    """Linearised uncertainty at a least-squares solution (coordinates ``z``).

    ``covariance`` = ``s^2 (J^T J)^+`` with ``s^2 = |r|^2 / (m - n)`` the residual variance;
    ``se_z`` its diagonal's root; ``t`` the Student quantile of the 95 % interval
    ``z +- t se_z`` (``m - n`` degrees of freedom); ``correlation``; ``singular_values`` of J
    (scaled by the largest); ``combinations``: per unidentifiable direction ``{name: coefficient}``
    (the right singular vector's entries above 0.1), ``pairs``: ``(a, b, correlation)`` with
    ``|correlation| >= corr_limit``."""

    covariance: np.ndarray
    se_z: np.ndarray
    t: float
    residual_variance: float
    dof: int
    correlation: np.ndarray
    singular_values: np.ndarray
    combinations: list = field(default_factory=list)
    pairs: list = field(default_factory=list)


def uncertainty(J: np.ndarray, r: np.ndarray, names: Sequence[str], *, rank_rtol: float = 1e-5,
                corr_limit: float = 0.995, level: float = 0.95) -> Uncertainty:
    """Standard errors, intervals, correlations and the unidentifiable combinations of a fit
    with Jacobian ``J`` (m x n, d residual / d z) and residual ``r`` (m) at the solution."""
    J = np.asarray(J, float)
    r = np.asarray(r, float)
    m, n = J.shape
    dof = max(m - n, 1)
    s2 = float(r @ r) / dof
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    smax = sv[0] if sv.size and sv[0] > 0 else 1.0
    rel = sv / smax
    keep = rel > rank_rtol
    inv = np.where(keep, 1.0 / np.where(sv > 0, sv, 1.0) ** 2, 0.0)
    cov = s2 * (Vt.T * inv) @ Vt
    # a direction the data do not determine: the parameters in it have no finite error
    for k in np.flatnonzero(~keep):
        for i in np.flatnonzero(np.abs(Vt[k]) > 0.1 * np.max(np.abs(Vt[k]))):
            cov[i, :] = cov[:, i] = np.nan
            cov[i, i] = np.inf
    with np.errstate(invalid="ignore"):
        se = np.sqrt(np.diag(cov))
        d = np.where(np.isfinite(se) & (se > 0), se, np.nan)
        corr = cov / np.outer(d, d)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    combos = []
    for k in np.flatnonzero(~keep):
        v = Vt[k] / np.max(np.abs(Vt[k]))
        combos.append({names[i]: float(v[i]) for i in range(n) if abs(v[i]) > 0.1})
    pairs = [(names[i], names[j], float(corr[i, j])) for i in range(n) for j in range(i + 1, n)
             if np.isfinite(corr[i, j]) and abs(corr[i, j]) >= corr_limit]
    t = float(scipy.stats.t.ppf(0.5 + level / 2, dof))
    return Uncertainty(covariance=cov, se_z=se, t=t, residual_variance=s2, dof=dof,
                       correlation=corr, singular_values=rel, combinations=combos, pairs=pairs)


# ----------------------------------------------------------- published numbers as targets
#: (``analysis.calibrate`` re-exports these; ``analysis.identify``'s TargetRecord uses them.)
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
