"""Validation helpers for the frozen ``FooParams`` dataclasses.

Every parameter dataclass calls these from ``__post_init__`` so that a non-physical value raises
``ValueError`` naming the field, the value and the allowed range, e.g.::

    ValueError: DCMotorParams.armature_resistance = -1.0 [Ohm] is not allowed: must be > 0

One way to vary a parameter: every parameter class derives from :class:`Params` and has
``p.replace(field=value, ...)`` (:func:`replace`): a new instance, validated by its
``__post_init__`` like any other; an unknown field name raises :class:`UnknownParameterError`
naming the allowed fields; ``outer__inner=value`` replaces a field of a nested parameter set
(``ESEA.replace(spring__stiffness=1e5)``).
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["check_positive", "check_nonnegative", "check_finite", "check_range", "validate",
           "check_number", "replace", "Params", "UnknownParameterError"]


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


class UnknownParameterError(TypeError, ValueError):
    """A field name that the parameter class does not have (a TypeError, as Python raises for an
    unknown keyword argument, and a ValueError, as for every other bad parameter here)."""


def _init_fields(params):
    return [f.name for f in dataclasses.fields(params) if f.init]


def replace(params, **changes):
    """A copy of the parameter dataclass ``params`` with ``changes`` applied, validated.

    The copy is made through the class's ``__init__``, so ``__post_init__`` checks the new
    values exactly as for a new instance (a bad value raises ``ValueError`` naming the field).
    ``outer__inner=value`` replaces ``inner`` of the nested parameter set held in ``outer``
    (any depth), e.g. ``replace(esea, spring__stiffness=1e5, motor__armature_resistance=2.0)``.

    Raises
    ------
    UnknownParameterError
        A name that is not a field (the message lists the fields), or ``outer__inner`` where
        ``outer`` does not hold a parameter dataclass.
    TypeError
        ``params`` is not a dataclass instance.
    """
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        raise TypeError(f"replace() needs a parameter dataclass instance, got "
                        f"{type(params).__name__}")
    cls = type(params).__name__
    allowed = _init_fields(params)
    direct, nested = {}, {}
    for key, value in changes.items():
        head, sep, rest = key.partition("__")
        if head not in allowed or (sep and not rest):
            raise UnknownParameterError(f"{cls} has no parameter {key!r}; its parameters are "
                                        f"{allowed}")
        if sep:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in nested.items():
        if head in direct:
            raise ValueError(f"{cls}.replace: {head!r} is given both whole and as "
                             f"{[f'{head}__{k}' for k in sub]}")
        inner = getattr(params, head)
        if not dataclasses.is_dataclass(inner) or isinstance(inner, type):
            raise UnknownParameterError(
                f"{cls}.{head} is {type(inner).__name__}, not a parameter set: "
                f"{[f'{head}__{k}' for k in sub]} cannot be replaced inside it")
        try:
            direct[head] = replace(inner, **sub)
        except UnknownParameterError as err:
            raise UnknownParameterError(f"{cls}.{head}: {err}") from None
    return dataclasses.replace(params, **direct)


class Params:
    """Base of the frozen parameter dataclasses (``FooParams``, ``FooGains``).

    ``p.replace(**changes)`` is :func:`replace`: a validated copy; unknown names raise
    :class:`UnknownParameterError` listing the fields; ``outer__inner=`` reaches into a nested
    parameter set.
    """

    __slots__ = ()

    def replace(self, **changes):
        """A validated copy with ``changes`` applied (see :func:`drake_actuators.params.replace`)."""
        return replace(self, **changes)
