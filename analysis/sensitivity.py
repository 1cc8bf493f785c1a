"""Parameter sensitivities of linear metrics by automatic differentiation (AutoDiffXd).

A designer asks "how much bandwidth do I gain per N m/rad of spring, and what does it cost in
impedance at 10 Hz?". With the closed-form transfer functions of :mod:`analysis.closed_form` the
coefficients are expressions of the parameters; this module evaluates them in
:class:`pydrake.autodiffutils.AutoDiffXd` (forward-mode derivatives with respect to the chosen
parameters, no step size) and differentiates the metrics through them:

* :func:`magnitude_sensitivity` -- ``|G(j 2 pi f)|`` and its gradient (an impedance at 10 Hz, a
  gain at a frequency);
* :func:`bandwidth_sensitivity` -- the ``-drop_db`` bandwidth f_b, found numerically (python-control
  / :func:`analysis.frequency.bandwidth`), and its gradient by the implicit-function theorem on
  ``F(f, p) = |G(j 2 pi f; p)|^2 - 10^(-drop_db/10) |G(0; p)|^2 = 0``:
  ``df_b/dp = -(dF/dp) / (dF/df)``, both partial derivatives by AutoDiffXd.

Everything is checked against central finite differences in the tests.
"""

from __future__ import annotations

import operator

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
import pydrake.math as dmath
from pydrake.symbolic import Expression, Variable

from analysis.closed_form import SymbolicTransferFunction

__all__ = ["evaluate_autodiff", "magnitude_sensitivity", "bandwidth_sensitivity"]


def _prod(*a):
    out = a[0]
    for x in a[1:]:
        out = out * x
    return out


def _sum(*a):
    out = a[0]
    for x in a[1:]:
        out = out + x
    return out


_OPS = {"_reduce_add": _sum, "_reduce_mul": _prod, "truediv": operator.truediv,
        "pow": lambda a, b: a ** b, "sin": dmath.sin, "cos": dmath.cos, "tan": dmath.tan,
        "exp": dmath.exp, "log": dmath.log, "sqrt": dmath.sqrt, "abs": abs,
        "tanh": dmath.tanh, "atan2": dmath.atan2}


def evaluate_autodiff(expr: Expression, env: dict) -> float | AutoDiffXd:
    """Evaluate an Expression with the values in ``env`` ({Variable: float | AutoDiffXd}).

    Walks the expression tree (``Expression.Unapply``) with Python arithmetic, so AutoDiffXd
    values carry their derivatives through. Supports + * / pow and the elementary functions of
    :data:`_OPS`; anything else raises ``NotImplementedError`` naming it.
    """
    if isinstance(expr, (float, int)):
        return float(expr)
    if isinstance(expr, Variable):
        return _lookup(expr, env)
    f, args = expr.Unapply()
    if f is Expression:
        (a,) = args
        return _lookup(a, env) if isinstance(a, Variable) else float(a)
    name = getattr(f, "__name__", repr(f))
    if name not in _OPS:
        raise NotImplementedError(f"evaluate_autodiff: the operation {name!r} in {expr} is not "
                                  f"supported (supported: {sorted(_OPS)})")
    return _OPS[name](*(evaluate_autodiff(a, env) for a in args))


def _lookup(v, env):
    for k, val in env.items():
        if k.get_id() == v.get_id():
            return val
    raise ValueError(f"no value given for the parameter {v}")


def _ad_env(values, wrt):
    n = len(wrt)
    ids = [w.get_id() for w in wrt]
    env = {}
    for k, val in values.items():
        if k.get_id() in ids:
            d = np.zeros(n)
            d[ids.index(k.get_id())] = 1.0
            env[k] = AutoDiffXd(float(val), d)
        else:
            env[k] = float(val)
    missing = [str(w) for w in wrt if w.get_id() not in {k.get_id() for k in values}]
    if missing:
        raise ValueError(f"the parameters {missing} to differentiate by have no value")
    return env


def _coeff_list(poly, env, s):
    deg = poly.TotalDegree()
    out = [0.0] * (deg + 1)
    for mono, coef in poly.monomial_to_coefficient_map().items():
        out[deg - mono.total_degree()] = evaluate_autodiff(coef, env)
    return out


def _polyval(coeffs, x):
    acc = 0.0 * x
    for c in coeffs:
        acc = acc * x + c
    return acc


def _mag2(num, den, w):
    """|N(jw)|^2 / |D(jw)|^2 with real (possibly AutoDiffXd) coefficients and real w."""
    def re_im(coeffs):
        deg = len(coeffs) - 1
        re, im = 0.0 * w, 0.0 * w
        for i, c in enumerate(coeffs):
            p = deg - i  # power of s = j w: j^p = 1, j, -1, -j
            term = c * w ** p
            if p % 4 == 0:
                re = re + term
            elif p % 4 == 1:
                im = im + term
            elif p % 4 == 2:
                re = re - term
            else:
                im = im - term
        return re, im
    nr, ni = re_im(num)
    dr, di = re_im(den)
    return (nr * nr + ni * ni) / (dr * dr + di * di)


def _grad(x, n):
    if isinstance(x, AutoDiffXd):
        d = np.asarray(x.derivatives(), dtype=float)
        return d if d.size == n else np.zeros(n)
    return np.zeros(n)


def _val(x):
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def magnitude_sensitivity(tf: SymbolicTransferFunction, values: dict, wrt: list,
                          f_hz: float) -> tuple[float, dict[str, float]]:
    """``|G(j 2 pi f_hz)|`` at ``values`` and its gradient with respect to ``wrt`` (Variables).

    Returns ``(magnitude, {str(var): d|G|/d var})``.
    """
    env = _ad_env(values, wrt)
    num, den = _coeff_list(tf.num, env, tf.s), _coeff_list(tf.den, env, tf.s)
    m2 = _mag2(num, den, 2 * np.pi * float(f_hz))
    m = m2 ** 0.5
    g = _grad(m, len(wrt))
    return _val(m), {str(v): g[i] for i, v in enumerate(wrt)}


def bandwidth_sensitivity(tf: SymbolicTransferFunction, values: dict, wrt: list,
                          drop_db: float = 3.0, f_min: float | None = None,
                          f_max: float | None = None) -> tuple[float, dict[str, float]]:
    """The ``-drop_db`` bandwidth [Hz] (re the DC gain) and its gradient with respect to ``wrt``.

    Returns ``(f_b, {str(var): d f_b / d var})``. The bandwidth itself comes from
    :func:`analysis.frequency.bandwidth` on the evaluated transfer function; the gradient from
    the implicit-function theorem with AutoDiffXd partials (see the module docstring). Raises
    ValueError if the transfer function has no finite DC gain or no crossing.
    """
    from analysis.frequency import bandwidth
    g = tf.evaluate(values)
    fb = bandwidth(g, drop_db=drop_db, f_min=f_min, f_max=f_max)
    if fb is None or not np.isfinite(fb):
        raise ValueError(f"no -{drop_db} dB crossing: bandwidth = {fb!r}")
    n = len(wrt)
    env = _ad_env(values, wrt)
    num, den = _coeff_list(tf.num, env, tf.s), _coeff_list(tf.den, env, tf.s)
    if abs(_val(den[-1])) == 0:
        raise ValueError("the transfer function has a pole at s = 0: no DC gain to refer to")
    ratio = 10 ** (-drop_db / 10.0)
    g0_2 = (num[-1] / den[-1]) ** 2
    # partial wrt parameters at fixed frequency
    w = 2 * np.pi * fb
    F_p = _mag2(num, den, w) - ratio * g0_2
    dF_dp = _grad(F_p, n)
    # partial wrt frequency (AutoDiffXd in w only, float coefficients)
    numf, denf = [_val(c) for c in num], [_val(c) for c in den]
    w_ad = AutoDiffXd(w, np.array([1.0]))
    dF_dw = _grad(_mag2(numf, denf, w_ad), 1)[0]
    if dF_dw == 0:
        raise ValueError("the magnitude is flat at the bandwidth: its sensitivity is undefined")
    dfb = -dF_dp / dF_dw / (2 * np.pi)  # d w_b / dp / (2 pi)
    return fb, {str(v): dfb[i] for i, v in enumerate(wrt)}
