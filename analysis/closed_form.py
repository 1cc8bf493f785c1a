"""Closed-form (symbolic) transfer functions of the ideal series elastic models.

The numeric path (``analysis.linearize`` on a diagram) gives a transfer function at one parameter
set. An actuator designer also wants the formula: how the force bandwidth moves with the spring,
which parameter the impedance zero depends on. This module writes the ideal models' linear
equations once with :mod:`pydrake.symbolic` parameters, forms ``C adj(sI - A) B / det(sI - A) + D``
symbolically and returns numerator and denominator as polynomials in ``s`` whose coefficients are
expressions of the parameters (:class:`SymbolicTransferFunction`). Evaluated at a parameter set it
is an ordinary ``control.TransferFunction``; the tests check it against the numeric linearization
of the library's diagrams (``diagrams.sel``), so the formula and the simulated model cannot drift
apart.

Models (the equations of Calanca et al., "Introducing Series Elastic Links for Affordable
Torque-Controlled Robots", IEEE Robotics and Automation Letters: (1)-(4) and the PD torque law (10),
``tau_m = P (tau_ref - tau_s) - D dtau_s/dt``, with the motor's viscous friction d_m):

:func:`ideal_sea`
    motor inertia J_m (+ drive train) with d_m, spring k with damping c, rigid link J_l, free
    (no surface); states theta, omega, q, v; inputs tau_ref, tau_p (a torque on the link);
    outputs tau_s = k (theta - q) + c (omega - v) and q.
:func:`ideal_sea_locked`
    the same SEA with the link locked (q = 0): the force-bandwidth test; one coordinate theta.
:func:`ideal_sel`
    motor as above, massless elastic link k with internal damping d_l pressed on a surface
    (stiffness h, damping c_h) -- the contact case of Experiment 1, linear while in contact; states
    theta, omega, q (the massless tip is first order); inputs tau_ref, tau_p; outputs tau_s and q.

Either can be built open loop (``controller=False``: the input is the motor torque instead of
tau_ref). The default symbols are those of :data:`SYMBOLS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from pydrake.symbolic import Expression, Polynomial, Variable, Variables

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from diagrams.sel import SELParams

__all__ = ["SYMBOLS", "PolynomialModel", "ideal_sea_locked", "SymbolicTransferFunction", "ideal_sea", "ideal_sel",
           "transfer_function", "sel_parameter_values", "S"]

#: The Laplace variable.
S = Variable("s")

#: Parameter symbols of the ideal models.
SYMBOLS = {name: Variable(name) for name in
           ("J_m", "d_m", "k", "c", "J_l", "d_l", "h", "c_h", "P", "D")}


@dataclass
class PolynomialModel:
    """A linear model in the Laplace domain: ``M(s) X = N(s) U``, ``Y = C(s) X + D(s) U``.

    Entries are polynomials in ``s`` (Expressions) with parameter coefficients; ``X`` are the
    model's coordinates (Laplace transforms of positions), ``U`` its inputs, ``Y`` its outputs.
    Written this way -- no division by inertias -- the transfer functions come out as
    polynomials in the parameters, readable and exactly comparable.
    """

    M: np.ndarray
    N: np.ndarray
    C: np.ndarray
    D: np.ndarray
    coordinates: list
    inputs: list
    outputs: list

    def index(self, kind, name):
        names = self.inputs if kind == "input" else self.outputs
        if name not in names:
            raise ValueError(f"unknown {kind} {name!r}: the model's {kind}s are {names}")
        return names.index(name)


def _expr(e):
    return e if isinstance(e, Expression) else Expression(e)


def _arr(rows):
    return np.array([[_expr(e) for e in row] for row in rows], dtype=object)


def ideal_sea_locked(controller: bool = True, symbols: dict | None = None) -> PolynomialModel:
    """The ideal SEA with its link locked (q = 0): Robinson's force-bandwidth test.

    One coordinate theta; input tau_ref (or tau_m); output tau_s::

        [J_m s^2 + d_m s + (1 + P)(k + c s) + D k s] theta = P tau_ref,   tau_s = (k + c s) theta
    """
    p = dict(SYMBOLS, **(symbols or {}))
    s, k, c = S, p["k"], p["c"]
    spring = k + c * s
    if controller:
        law, gain = (1 + p["P"]) * spring + p["D"] * k * s, p["P"]
    else:
        law, gain = spring, Expression(1)
    return PolynomialModel(_arr([[p["J_m"] * s ** 2 + p["d_m"] * s + law]]), _arr([[gain]]),
                           _arr([[spring]]), _arr([[0]]), ["theta"],
                           ["tau_ref" if controller else "tau_m"], ["tau_s"])


def ideal_sea(controller: bool = True, symbols: dict | None = None) -> PolynomialModel:
    """The ideal SEA (motor, spring, rigid free link) under PD torque control (see module doc).

    Coordinates theta, q; inputs tau_ref (or tau_m when ``controller=False``) and tau_p;
    outputs tau_s and q::

        [J_m s^2 + d_m s + (1 + P)(k + c s) + D k s] theta - [(1 + P)(k + c s) + D k s] q = P tau_ref
        -(k + c s) theta + (J_l s^2 + k + c s) q = tau_p
        tau_s = (k + c s)(theta - q)
    """
    p = dict(SYMBOLS, **(symbols or {}))
    s = S
    spring = p["k"] + p["c"] * s
    return _motor_through(p, spring, p["J_l"] * s ** 2 + spring, controller)


def ideal_sel(controller: bool = True, symbols: dict | None = None) -> PolynomialModel:
    """The ideal SEL (motor, massless elastic link) on a surface (see module doc).

    Coordinates theta, q (the massless tip, surface at q = 0); inputs tau_ref (or tau_m) and
    tau_p; outputs tau_s and q::

        [J_m s^2 + d_m s + (1 + P)(k + d_l s) + D k s] theta - [(1 + P)(k + d_l s) + D k s] q = P tau_ref
        -(k + d_l s) theta + ((d_l + c_h) s + k + h) q = tau_p
        tau_s = (k + d_l s)(theta - q)
    """
    p = dict(SYMBOLS, **(symbols or {}))
    s, k = S, p["k"]
    link = k + p["d_l"] * s
    return _motor_through(p, link, (p["d_l"] + p["c_h"]) * s + k + p["h"], controller)


def _motor_through(p, spring, load, controller):
    """The model of a motor (theta) driving the load coordinate q through ``spring`` (the
    transmitted impedance, ``tau_s = spring (theta - q)``), ``load`` the q row's own impedance
    on q; the motor's row closed by the PD torque law (``controller``) or driven by tau_m."""
    s, k = S, p["k"]
    if controller:
        law = (1 + p["P"]) * spring + p["D"] * k * s
        gain = p["P"]
    else:
        law, gain = spring, Expression(1)
    M = _arr([[p["J_m"] * s ** 2 + p["d_m"] * s + law, -law],
              [-spring, load]])
    N = _arr([[gain, 0], [0, 1]])
    C = _arr([[spring, -spring], [0, 1]])
    D = _arr([[0, 0], [0, 0]])
    return PolynomialModel(M, N, C, D, ["theta", "q"],
                           ["tau_ref" if controller else "tau_m", "tau_p"], ["tau_s", "q"])


@dataclass
class SymbolicTransferFunction:
    """num(s) / den(s) with parameter-expression coefficients (pydrake Polynomials in s)."""

    num: Polynomial
    den: Polynomial
    s: Variable = S

    def _coeffs(self, poly, values):
        env = {k: float(v) for k, v in (values or {}).items()}
        given = {k.get_id() for k in env}
        deg = poly.TotalDegree()
        out = [0.0] * (deg + 1)
        for mono, coef in poly.monomial_to_coefficient_map().items():
            missing = [str(v) for v in coef.GetVariables() if v.get_id() not in given]
            if missing:
                raise ValueError(f"no value given for the parameter(s) {sorted(missing)}")
            out[deg - mono.total_degree()] = coef.Evaluate(env)
        return out

    def coefficients(self, values: dict | None = None):
        """(numerator, denominator) coefficient lists, highest power first, at ``values``
        ({Variable: float}); the leading denominator coefficient is normalised to 1."""
        num, den = self._coeffs(self.num, values), self._coeffs(self.den, values)
        lead = den[0]
        if lead == 0:
            raise ZeroDivisionError("the denominator's leading coefficient vanishes at these values")
        return [c / lead for c in num], [c / lead for c in den]

    def evaluate(self, values: dict) -> control.TransferFunction:
        """A python-control transfer function at the parameter values ``{Variable: float}``."""
        n, d = self.coefficients(values)
        return control.tf(n, d)

    def expression(self):
        """num/den as one Expression in s and the parameters."""
        return self.num.ToExpression() / self.den.ToExpression()

    def inverse(self) -> "SymbolicTransferFunction":
        return SymbolicTransferFunction(self.den, self.num, self.s)

    def times_s(self, power: int = 1) -> "SymbolicTransferFunction":
        """Multiply by s^power (power < 0 divides): position <-> velocity transfer functions."""
        sp = Polynomial(self.s ** abs(power), Variables([self.s]))
        if power >= 0:
            return SymbolicTransferFunction(self.num * sp, self.den, self.s)
        return SymbolicTransferFunction(self.num, self.den * sp, self.s)


def _det(M):
    """Determinant by cofactor expansion (the models are 2x2 or 3x3)."""
    n = M.shape[0]
    if n == 1:
        return M[0, 0]
    total = Expression(0)
    for j in range(n):
        minor = np.delete(np.delete(M, 0, axis=0), j, axis=1)
        total = total + (-1) ** j * M[0, j] * _det(minor)
    return total


def _adj_col(M, j):
    """Column j of adj(M): adj[i, j] = (-1)^(i+j) det(M without row j and column i)."""
    n = M.shape[0]
    if n == 1:
        return [Expression(1)]
    return [(-1) ** (i + j) * _det(np.delete(np.delete(M, j, axis=0), i, axis=1))
            for i in range(n)]


def transfer_function(model: PolynomialModel, input: str, output: str,
                      s: Variable = S) -> SymbolicTransferFunction:
    """``(C adj(M) N + D det M) / det M`` from ``input`` to ``output`` (Cramer's rule)."""
    i, o = model.index("input", input), model.index("output", output)
    M = model.M
    n = M.shape[0]
    det = _det(M)
    num = Expression(0)
    for j in range(n):
        col = _adj_col(M, j)          # adj(M)[:, j]
        for r in range(n):
            num = num + model.C[o, r] * col[r] * model.N[j, i]
    num = num + model.D[o, i] * det
    indet = Variables([s])
    return SymbolicTransferFunction(Polynomial(num.Expand(), indet),
                                    Polynomial(det.Expand(), indet), s)


def sel_parameter_values(params: SELParams) -> dict:
    """``{Variable: value}`` of :data:`SYMBOLS` for a ``diagrams.sel.SELParams`` (SEA or SEL)."""
    sym = SYMBOLS
    vals = {sym["J_m"]: params.motor.inertia, sym["d_m"]: params.motor.viscous_damping,
            sym["P"]: params.gains.p, sym["D"]: params.gains.d}
    if params.config == "sea":
        vals.update({sym["k"]: params.sea_spring.stiffness, sym["c"]: params.sea_spring.damping,
                     sym["J_l"]: params.sea_link.inertia})
    else:
        contact = params.link.contact
        vals.update({sym["k"]: params.link.stiffness, sym["d_l"]: params.link.link_damping,
                     sym["h"]: contact.stiffness, sym["c_h"]: contact.damping})
    return vals
