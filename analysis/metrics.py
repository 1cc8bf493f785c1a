"""Actuator figures of merit: power density, force resolution, dynamic range, energy and power.

All quantities in SI units; arguments are validated (finite, positive where physics demands it)
and a bad value raises ValueError naming the argument, its value and the allowed range.
"""

from __future__ import annotations

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

_trapz = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz

__all__ = ["power_density", "min_resolvable_force", "dynamic_range", "energy", "peak_power",
           "rms", "energy_per_cycle", "mean_power"]


def _positive(name, value, unit, allow_zero=False):
    v = np.asarray(value, dtype=float)
    ok = np.all(np.isfinite(v)) and (np.all(v >= 0) if allow_zero else np.all(v > 0))
    if not ok:
        rng = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {value} [{unit}] must be finite and {rng}")
    return v


def _series(t, x, xname):
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.ndim != 1 or t.size != x.size:
        raise ValueError(f"t and {xname} must be 1-D of equal length, got shapes {t.shape}, {x.shape}")
    if t.size < 2:
        raise ValueError("need at least 2 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError(f"t and {xname} must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, x


def power_density(force: ArrayLike, speed: ArrayLike, mass: ArrayLike) -> float | np.ndarray:
    """Mechanical power density ``P/m = F v / m`` [W/kg].

    ``force`` [N] (e.g. the continuous or peak force), ``speed`` [m/s] (the speed at which that
    force is delivered; use torque [N m] and angular velocity [rad/s] for a rotary actuator),
    ``mass`` [kg] of the actuator.
    """
    f = _positive("force", force, "N")
    v = _positive("speed", speed, "m/s")
    m = _positive("mass", mass, "kg")
    out = f * v / m
    return float(out) if out.ndim == 0 else out


def min_resolvable_force(stiffness: ArrayLike,
                         deflection_resolution: ArrayLike) -> float | np.ndarray:
    """Smallest force a deflection sensor can resolve, ``k * dx_min`` [N].

    ``stiffness`` [N/m] of the series elastic element, ``deflection_resolution`` [m] of the
    sensor (e.g. the encoder's step length).
    """
    k = _positive("stiffness", stiffness, "N/m")
    d = _positive("deflection_resolution", deflection_resolution, "m")
    out = k * d
    return float(out) if out.ndim == 0 else out


def dynamic_range(max_force: ArrayLike, min_force: ArrayLike,
                  db: bool = False) -> float | np.ndarray:
    """Force dynamic range ``max_force / min_force`` (dimensionless), or ``20 log10`` of it [dB]
    if ``db``. ``max_force`` [N] (e.g. peak force), ``min_force`` [N] (e.g. the
    :func:`min_resolvable_force`), both > 0 with ``max_force >= min_force``."""
    fmax = _positive("max_force", max_force, "N")
    fmin = _positive("min_force", min_force, "N")
    if np.any(fmax < fmin):
        raise ValueError(f"max_force = {max_force} N must be >= min_force = {min_force} N")
    r = fmax / fmin
    r = 20 * np.log10(r) if db else r
    return float(r) if np.ndim(r) == 0 else r


def energy(t: ArrayLike, power: ArrayLike) -> float:
    """Energy ``integral p dt`` [J] of a power signal [W] sampled at times ``t`` [s] (trapezoid)."""
    t, p = _series(t, power, "power")
    return float(_trapz(p, t))


def mean_power(t: ArrayLike, power: ArrayLike) -> float:
    """Time-averaged power [W] over the record (trapezoid, non-uniform sampling allowed)."""
    t, p = _series(t, power, "power")
    return float(_trapz(p, t) / (t[-1] - t[0]))


def peak_power(power: ArrayLike, signed: bool = False) -> float:
    """Peak power [W]: ``max |p|`` (``signed=True``: the largest positive value, ``max p``)."""
    p = np.asarray(power, dtype=float)
    if p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError("power must be non-empty and finite")
    return float(np.max(p) if signed else np.max(np.abs(p)))


def rms(t: ArrayLike, x: ArrayLike) -> float:
    """Time-weighted RMS ``sqrt(integral x^2 dt / T)`` (units of ``x``), trapezoid rule."""
    t, x = _series(t, x, "x")
    return float(np.sqrt(_trapz(x * x, t) / (t[-1] - t[0])))


def energy_per_cycle(t: ArrayLike, power: ArrayLike, period: float,
                     t_start: float | None = None, absolute: bool = False) -> np.ndarray:
    """Energy [J] in each complete cycle of length ``period`` [s].

    Cycles start at ``t_start`` (default ``t[0]``); only cycles that end within the record are
    returned. The power is linearly interpolated at the cycle boundaries and integrated with the
    trapezoid rule. ``absolute=True`` integrates ``|p|`` (energy moved regardless of direction,
    e.g. without regeneration).
    """
    t, p = _series(t, power, "power")
    T = float(_positive("period", period, "s"))
    t0 = t[0] if t_start is None else float(t_start)
    if not t[0] <= t0 < t[-1]:
        raise ValueError(f"t_start = {t_start} s must lie within [{t[0]}, {t[-1]})")
    n = int(np.floor((t[-1] - t0) / T * (1 + 1e-12)))
    if n < 1:
        raise ValueError(f"the record ({t[-1] - t0:.6g} s from t_start) is shorter than one "
                         f"period ({T} s)")
    q = np.abs(p) if absolute else p
    out = np.empty(n)
    for i in range(n):
        a, b = t0 + i * T, min(t0 + (i + 1) * T, t[-1])
        inner = (t > a) & (t < b)
        tt = np.concatenate([[a], t[inner], [b]])
        qq = np.concatenate([[np.interp(a, t, q)], q[inner], [np.interp(b, t, q)]])
        out[i] = _trapz(qq, tt)
    return out
