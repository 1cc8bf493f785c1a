"""Validation helpers for the frozen ``FooParams`` dataclasses.

Every parameter dataclass calls these from ``__post_init__`` so that a non-physical value raises
``ValueError`` naming the field, the value and the allowed range, e.g.::

    ValueError: DCMotorParams.armature_resistance = -1.0 [Ohm] is not allowed: must be > 0
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["check_positive", "check_nonnegative", "check_finite", "check_range", "validate",
           "check_number"]


def _fmt(obj, field, value, unit):
    u = f" [{unit}]" if unit else ""
    return f"{type(obj).__name__}.{field} = {value!r}{u} is not allowed"


def check_finite(obj, field, unit=""):
    value = getattr(obj, field)
    try:
        ok = math.isfinite(value)
    except TypeError:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be a finite real number") from None
    if not ok:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be finite")
    return value


def check_positive(obj, field, unit=""):
    value = check_finite(obj, field, unit)
    if not value > 0:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be > 0")
    return value


def check_nonnegative(obj, field, unit=""):
    value = check_finite(obj, field, unit)
    if not value >= 0:
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be >= 0")
    return value


def check_range(obj, field, lo=-math.inf, hi=math.inf, unit="", lo_open=False, hi_open=False):
    value = check_finite(obj, field, unit)
    lo_ok = value > lo if lo_open else value >= lo
    hi_ok = value < hi if hi_open else value <= hi
    if not (lo_ok and hi_ok):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{_fmt(obj, field, value, unit)}: must be in {lb}{lo}, {hi}{rb}")
    return value


def validate(obj, positive=(), nonnegative=(), finite=(), units=None):
    """Check groups of fields of a dataclass instance; ``units`` maps field -> unit string."""
    units = units or {}
    for f in positive:
        check_positive(obj, f, units.get(f, ""))
    for f in nonnegative:
        check_nonnegative(obj, f, units.get(f, ""))
    for f in finite:
        check_finite(obj, f, units.get(f, ""))


def check_number(where: str, name: str, value, unit: str = "", positive: bool = False):
    """A function argument that must be a real number (not a bool or a string), finite and,
    with ``positive``, > 0; returns it as float or raises ValueError naming ``where`` and
    ``name``, e.g. ``simulate(): t_start = -inf [s] is not allowed: must be a finite number``."""
    u = f" [{unit}]" if unit else ""
    need = "a finite number > 0" if positive else "a finite number"
    ok = not isinstance(value, bool)
    if ok:
        try:
            x = float(value) if not isinstance(value, (str, bytes)) else math.nan
        except (TypeError, ValueError):
            x = math.nan
        ok = math.isfinite(x) and (x > 0 or not positive)
    if not ok:
        raise ValueError(f"{where}: {name} = {value!r}{u} is not allowed: must be {need}")
    return x


def replace(params, **changes):
    """``dataclasses.replace`` that re-runs validation (it does: frozen dataclasses re-init)."""
    return dataclasses.replace(params, **changes)
