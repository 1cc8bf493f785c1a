"""Time-response metrics on sampled signals, keyed like python-control's ``step_info``."""

from __future__ import annotations

import control
import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["step_input", "step_metrics", "rmse", "max_abs", "STEP_INFO_KEYS"]

STEP_INFO_KEYS = ("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax", "Overshoot",
                  "Undershoot", "Peak", "PeakTime", "SteadyStateValue")


def _as_1d(name, a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 2 and 1 in a.shape:
        a = a.ravel()
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    return a


def step_input(amplitude: float, t_step: float = 0.0, initial: float = 0.0):
    """A step for :func:`simulation.simulator.simulate`'s ``inputs`` (instead of a hand-written
    ``lambda t: ... if t >= ...``): the function of time that is ``initial`` before ``t_step``
    [s] and ``amplitude`` from it on, e.g. ``inputs={"force_reference": step_input(1.0,
    0.01)}``, then ``step_metrics(r.time, r["force"], initial_value=0.0)`` for its metrics."""
    from drake_actuators.params import check_number
    for name, v in (("amplitude", amplitude), ("t_step", t_step), ("initial", initial)):
        check_number("step_input()", name, v)
    a, t0, y0 = float(amplitude), float(t_step), float(initial)

    def step(t):
        return a if t >= t0 else y0

    step.__doc__ = f"{y0:g} before t = {t0:g} s, {a:g} from it on"
    return step


def step_metrics(t: ArrayLike, y: ArrayLike, final_value: float | None = None,
                 settling_threshold: float = 0.02,
                 rise_limits: tuple[float, float] = (0.1, 0.9),
                 initial_value: float | None = None) -> dict:
    """Step-response metrics of a sampled response ``y(t)``.

    Delegates to ``control.step_info`` on the arrays, so the keys and definitions are
    python-control's: ``RiseTime`` [s] (from ``rise_limits[0]`` to ``rise_limits[1]`` of the
    final value), ``SettlingTime`` [s] (last entry into the band ``+- settling_threshold`` of
    the final value), ``SettlingMin``/``SettlingMax`` (extrema after the rise), ``Overshoot``
    and ``Undershoot`` [% of the final value], ``Peak`` (max ``|y|``), ``PeakTime`` [s] and
    ``SteadyStateValue``.

    Parameters
    ----------
    t, y : array_like, shape (N,)
        Sample times [s] (increasing) and response (units of the signal).
    final_value : float, optional
        Steady-state value; default the last sample of ``y``.
    settling_threshold : float
        Settling band as a fraction of the step (default 0.02, i.e. 2 %).
    rise_limits : (float, float)
        Rise-time limits as fractions of the step (default 10 % - 90 %).
    initial_value : float, optional
        Value before the step. python-control measures from 0; if given (and nonzero), the
        metrics are computed on ``y - initial_value`` and the levels (``SettlingMin``,
        ``SettlingMax``, ``Peak``, ``SteadyStateValue``) shifted back.

    Returns
    -------
    dict
        Keys :data:`STEP_INFO_KEYS`, float values.
    """
    t = _as_1d("t", t)
    y = _as_1d("y", y)
    if t.size != y.size:
        raise ValueError(f"t and y must have the same length, got {t.size} and {y.size}")
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing with at least 3 samples")
    lo, hi = rise_limits
    if not (0 <= lo < hi <= 1):
        raise ValueError(f"rise_limits must satisfy 0 <= lo < hi <= 1, got {rise_limits}")
    if not 0 < settling_threshold < 1:
        raise ValueError(f"settling_threshold must be in (0, 1), got {settling_threshold}")
    y0 = 0.0 if initial_value is None else float(initial_value)
    yf = y[-1] if final_value is None else float(final_value)
    info = control.step_info(y - y0, timepts=t, final_output=yf - y0,
                             SettlingTimeThreshold=settling_threshold, RiseTimeLimits=(lo, hi))
    out = {k: float(info[k]) for k in STEP_INFO_KEYS}
    if y0:
        for k in ("SettlingMin", "SettlingMax", "SteadyStateValue"):
            out[k] += y0
        out["Peak"] = float(np.max(np.abs(y)))
    return out


def rmse(a: ArrayLike, b: ArrayLike) -> float:
    """Root-mean-square difference ``sqrt(mean((a - b)^2))`` of two equally sampled signals
    ``a`` and ``b`` of the same shape (result in their units)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"rmse: shapes differ, {a.shape} vs {b.shape}")
    if a.size == 0:
        raise ValueError("rmse: empty input")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def max_abs(a: ArrayLike) -> float:
    """max ``|a|`` (NaN-propagating)."""
    a = np.asarray(a, dtype=float)
    if a.size == 0:
        raise ValueError("max_abs: empty input")
    return float(np.max(np.abs(a)))
