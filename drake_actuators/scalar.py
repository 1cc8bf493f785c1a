"""Scalar-generic helpers for systems templated on float, AutoDiffXd and symbolic Expression.

Drake systems written with :class:`pydrake.systems.scalar_conversion.TemplateSystem` run their
callbacks with ``T`` = ``float``, ``AutoDiffXd`` (for ``Linearize``) or ``Expression`` (for
``DiagramBuilder.Build``'s feedthrough analysis and for closed-form transfer functions). Python
branches (``if``, ``min``, ``max``, ``np.clip``) on state- or input-dependent values break one of
those: a comparison of two ``Expression`` objects returns a ``Formula`` that has no truth value,
and ``np.clip`` drops the derivatives of an ``AutoDiffXd``. The helpers here dispatch correctly:

* :func:`where` -- ``if_then_else`` for a ``Formula``, a plain branch otherwise;
* :func:`clamp`, :func:`maximum`, :func:`minimum` -- saturations that keep derivatives
  (the derivative is that of the selected branch, 0 on a saturated side);
* :func:`smooth_sign`, :func:`smooth_abs` -- ``tanh``/``sqrt`` regularisations of ``sign`` and
  ``abs`` with a stated width, for friction and orifice laws that must be differentiable at zero;
* :func:`sqrt_signed` -- ``sign(x) sqrt(|x|)``, regularised near zero (orifice flow).

Examples
--------
>>> from drake_actuators.scalar import clamp
>>> clamp(3.0, -1.0, 1.0)
1.0
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Formula, if_then_else
from pydrake.symbolic import cos as sym_cos
from pydrake.symbolic import sin as sym_sin
from pydrake.symbolic import sqrt as sym_sqrt

__all__ = ["sin", "cos", "where", "clamp", "maximum", "minimum", "smooth_sign", "smooth_abs",
           "sqrt_signed", "is_symbolic", "value_of"]


def is_symbolic(x) -> bool:
    """True if ``x`` is a symbolic ``Expression`` (or ``Formula``)."""
    return isinstance(x, (Expression, Formula))


def sin(x):
    """sin for float/AutoDiffXd (numpy ufunc) and symbolic Expression (pydrake.symbolic.sin)."""
    return sym_sin(x) if isinstance(x, Expression) else np.sin(x)


def cos(x):
    """cos for float/AutoDiffXd (numpy ufunc) and symbolic Expression (pydrake.symbolic.cos)."""
    return sym_cos(x) if isinstance(x, Expression) else np.cos(x)


def where(cond, a, b):
    """``a if cond else b`` for ``bool`` and symbolic ``Formula`` conditions.

    Parameters
    ----------
    cond : bool or pydrake.symbolic.Formula
        Condition. A ``Formula`` (the result of comparing Expressions) gives
        ``if_then_else(cond, a, b)``; anything else is evaluated as a Python bool.
    a, b : float, AutoDiffXd or Expression
        Values for the true and the false branch. For AutoDiffXd the derivative is the
        selected branch's.
    """
    if cond is True:                 # the float fast path (a comparison of floats)
        return a
    if cond is False:
        return b
    if isinstance(cond, Formula):
        return if_then_else(cond, _as_expr(a), _as_expr(b))
    if isinstance(cond, (np.ndarray,)):
        raise TypeError("where() takes a scalar condition; use np.vectorize for arrays")
    return a if bool(cond) else b


def _sqrt(x):
    """``sqrt`` for float/AutoDiffXd (numpy ufunc) and Expression (pydrake.symbolic.sqrt)."""
    if isinstance(x, Expression):
        return sym_sqrt(x)
    return np.sqrt(x)


def _as_expr(x):
    return x if isinstance(x, Expression) else Expression(x)


def _promote(a, b):
    """Give a float argument the other argument's AutoDiffXd type (``0 * other + value``).

    Without it a saturated AutoDiffXd result would be a bare float with no gradient, and Drake's
    linearization of such a system crashes instead of raising.
    """
    if isinstance(a, AutoDiffXd) and not isinstance(b, (AutoDiffXd, Expression)):
        b = 0.0 * a + b
    elif isinstance(b, AutoDiffXd) and not isinstance(a, (AutoDiffXd, Expression)):
        a = 0.0 * b + a
    return a, b


#: Types for which the helpers below take the plain-Python path (same results, no dispatch).
_FLOAT_TYPES = (float, int, np.float64)


def maximum(a, b):
    """Scalar-generic ``max(a, b)`` (derivative of the larger argument)."""
    if type(a) in _FLOAT_TYPES and type(b) in _FLOAT_TYPES:
        return a if a >= b else b
    a, b = _promote(a, b)
    return where(a >= b, a, b)


def minimum(a, b):
    """Scalar-generic ``min(a, b)`` (derivative of the smaller argument)."""
    if type(a) in _FLOAT_TYPES and type(b) in _FLOAT_TYPES:
        return a if a <= b else b
    a, b = _promote(a, b)
    return where(a <= b, a, b)


def clamp(x, lo, hi):
    """Scalar-generic saturation of ``x`` to ``[lo, hi]``; requires ``lo <= hi``."""
    if type(x) in _FLOAT_TYPES and type(lo) in _FLOAT_TYPES and type(hi) in _FLOAT_TYPES:
        if lo > hi:
            raise ValueError(f"clamp: lower bound {lo} is above upper bound {hi}")
        v = x if x >= lo else lo
        return v if v <= hi else hi
    if not (isinstance(lo, (Expression, AutoDiffXd)) or isinstance(hi, (Expression, AutoDiffXd))):
        if lo > hi:
            raise ValueError(f"clamp: lower bound {lo} is above upper bound {hi}")
    return minimum(maximum(x, lo), hi)


def smooth_sign(x, width):
    """``tanh(x / width)``: a differentiable sign with transition width ``width`` (> 0)."""
    if not width > 0:
        raise ValueError(f"smooth_sign: width must be > 0, got {width}")
    return np.tanh(x / width)


def smooth_abs(x, width):
    """``sqrt(x^2 + width^2) - width``: a differentiable ``|x|``, exact to O(width)."""
    if not width > 0:
        raise ValueError(f"smooth_abs: width must be > 0, got {width}")
    return _sqrt(x * x + width * width) - width


def sqrt_signed(x, width):
    """``sign(x) sqrt(|x|)`` regularised as ``x / (x^2 + width^2)^(1/4)``.

    Equal to the exact value to within a relative ``O((width/x)^2)`` for ``|x| >> width``
    and linear (finite slope ``1/sqrt(width)``) through zero, so orifice flow laws stay
    differentiable at zero pressure drop.
    """
    if not width > 0:
        raise ValueError(f"sqrt_signed: width must be > 0, got {width}")
    return x / _sqrt(_sqrt(x * x + width * width))


def value_of(x) -> float:
    """The float value of a float or AutoDiffXd (raises for a non-constant Expression)."""
    if isinstance(x, AutoDiffXd):
        return x.value()
    if isinstance(x, Expression):
        return x.Evaluate()
    return float(x)
