"""Harmonic-drive gearbox with speed- and torque-dependent efficiency, and the rigid geared drive.

Model of Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis
of a Clutched Parallel Elastic Actuator", Actuators (2019),
Section 3.1, eqs. (1)-(5) and (7); the Table 3 parameter set is
:data:`diagrams.cases.penzlin_2019.PENZLIN_2019_HARMONIC_DRIVE`::

    tau_in  = C_tau i_m - d w_m - J_m w_m'                       (1) motor-side gear torque
    V       = |tau_out| / tau_N                                  (3) torque factor
    K(V)    = k0 + k1 V + k2 10^(-k3 V)                          (2) torque efficiency
    eta(w)  = a0 + a1 |w| + a2 w^2 + a3 |w|^3                    (4) speed efficiency
    f       = clamp(K(V) eta(w_m), EFFICIENCY_FLOOR, 1)          (4) total efficiency
    tau_out = r_g tau_in f(w_m, tau_out)                         (5) without the J_g term

Conventions and choices (the paper leaves them open):

* **Torque magnitude.** ``V`` uses ``|tau_out|``: an efficiency curve of a data sheet is a curve
  of the transmitted torque's magnitude, and a gear loses the same fraction of power in both
  rotation and torque directions. ``eta`` is evaluated at ``|w_m|`` for the same reason.
* **Clamp.** ``f`` is clamped to ``[EFFICIENCY_FLOOR, 1]``. With the Table 3 values it never acts
  on the operating map ``|w_m| <= 50 * 4.4 rad/s = 220 rad/s``, ``|tau_out| <= 2 tau_N``:
  ``eta`` decreases monotonically from 0.8776 (``w = 0``) to 0.768 (220 rad/s) (its derivative
  has no real root), ``K`` rises from ``k0 + k2 = 0.170`` (``V = 0``) to its maximum 1.0056
  (``V = 1.51``), so ``0.130 <= f <= 0.883`` (the test checks this over a grid).
* **Power-flow direction (back-driving).** Let ``T = r_g tau_in`` (the ideal output torque).
  When the motor drives (``T w >= 0``, power flows from the motor into the load) the loss reduces
  the output torque: ``tau_out = T f``. When the load drives (``T w < 0``, power flows from the
  load into the motor) the loss reduces the torque that reaches the motor:
  ``T = tau_out f``, i.e. ``tau_out = T / f``. In both cases the loss power
  ``(T - tau_out) w_l`` is ``>= 0`` (the gear always takes power out of the flow, whichever way it
  goes). ``K`` is evaluated at the load-side torque in both directions (the data-sheet curve is
  of the output-shaft torque). The branch is chosen with :func:`drake_actuators.scalar.where`.
  At ``w = 0`` (no power flows) the forward branch is used.
* **Gearbox inertia.** ``J_g`` is on the output (load) side, as the paper applies it.

Implicit solve (``solve_output_torque``). Equation (5) is implicit because ``f`` depends on
``tau_out``. In magnitudes, with ``s = |T|``, ``m = |tau_out|``, ``f(m) = eta K(m/tau_N)``:
forward ``m = s f(m)``, backward ``m = s / f(m)``. Both are contractions with the same
constant at the fixed point, ``|dg/dm| = V K'(V)/K(V) =: L(V)``; with Table 3 ``L <= 0.51``
(at ``V ~ 0.12``), so a plain fixed-point iteration converges, but only linearly (~40 iterations
for 1e-12). We use Newton on ``h(m) = m - s phi(f(m))`` instead, started from the a-priori
value ``m0 = s phi(1)`` (efficiency 1). Because ``k2 < 0``, ``K`` is concave, hence (forward)
``h`` is convex and ``m0`` lies above the root, (backward) ``h`` is concave and ``m0`` lies below
it; in both cases Newton converges monotonically and quadratically (``h' >= 1 - L > 0``).
A fixed count ``NEWTON_ITERATIONS`` is used so that AutoDiffXd carries the (implicit-function)
derivatives and Expression gets one closed expression. Expression trees are shared in memory,
so building it is cheap, but ``Evaluate`` walks every path and its cost grows ~10x per
iteration (6 iterations: ~1 s per evaluation of the drive's acceleration), which fixes
``NEWTON_ITERATIONS = 6`` (5 are needed for a residual < 1e-12 on the static map, 4 in the drive).
For Expression the clamp is left out of the iterations (it never acts on the map). Finally
``tau_out = T phi(f(m))`` (exact at the fixed point, and differentiable through ``T = 0``).

Expression form. On constant Expressions the solve is the closed Newton expression above (it
evaluates to the float law). On symbolic *variables* -- what Drake's structural analyses pass:
the direct-feedthrough and sparsity queries, ``ToSymbolic`` inspection -- ``tau_out`` and ``f``
are the opaque functions ``harmonic_drive_output_torque(B, w_m)`` and
``harmonic_drive_efficiency(B, w_m)`` (``pydrake.symbolic.uninterpreted_function``): they carry
exactly the dependency on ``B`` and ``w_m`` that the analyses need, where the unrolled tree made
Drake walk an exponentially shared DAG (``HasDirectFeedthrough`` of a ``GearJointTorque`` alone:
more than 5 minutes; each Build of the locked CPEA diagram ~3 s). Such a form cannot be
evaluated or compiled (:mod:`simulation.compiled` keeps the leaf in Python); simulation
and linearization use float and AutoDiffXd.

The geared drive (:class:`GearedDrive`) is the rigid 1-DOF body rotor + gear + load side: with
``w_m = r_g w_l`` the rotor and the load are one inertia (two rigidly coupled inertia states would
be an algebraic constraint). With ``J = J_load + J_g``, ``rho = r_g^2 J_m``, ``a = w_l'``::

    J a = tau_out + tau_L                                        (7) load side
    T   = r_g (C_tau i - d r_g w_l) - rho a  =  A - rho a        (1) times r_g
    forward  tau_out = T f:   a = (A f + tau_L) / (J + rho f),   tau_out = B f / (J + rho f)
    backward T = tau_out f:   a = (A + f tau_L) / (J f + rho),   tau_out = B / (J f + rho)

with ``B = J A - rho tau_L``. ``f`` (the efficiency multiplies the rotor-inertia term too) still
depends on ``|tau_out|``: the same Newton solve with ``phi(f) = f/(J + rho f)`` (forward) or
``1/(J f + rho)`` (backward) and ``s = |B|``. ``sign(tau_out) = sign(B)`` in both branches, so the
branch is chosen a priori by the sign of ``B w`` (``>= 0``: motor drives). With ``f = 1`` and
``d = 0`` the body is ``(J + rho) a = C_tau i r_g + tau_L`` exactly.

Energy balance (tested)::

    C_tau i w_m + tau_L w_l = d/dt [ (J + rho) w_l^2 / 2 ] + d w_m^2 + (T - tau_out) w_l

Ports of :class:`GearedDrive` (the Drake ``@system`` block)::

                  +-------------+
    motor_torque ->|             |-> angle                  [rad]    load side (state)
    load_torque  ->|             |-> angular_velocity       [rad/s]  w_l (state)
                  | GearedDrive |-> motor_angular_velocity [rad/s]  w_m = r_g w_l (state)
                  |             |-> output_torque          [N m]    tau_out on the load side
                  |             |-> efficiency             [-]      f(w_m, tau_out)
                  |             |-> mechanical_power_in    [W]      C_tau i w_m
                  |             |-> loss_power             [W]      d w_m^2 + (T - tau_out) w_l
                  |             |-> stored_energy          [J]      (J + rho) w_l^2 / 2 (state)
                  +-------------+

``motor_torque`` is the electromagnetic torque ``C_tau i_m`` [N m] on the rotor; ``load_torque``
[N m] is the external torque on the output shaft (parallel spring, gravity), positive in +angle.
State-only outputs declare so; the others have direct feedthrough from both inputs.

Idealisations: rigid gear (no flexspline compliance), no backlash, no Coulomb friction beyond the
efficiency map, ``K`` evaluated at the transmitted torque ``tau_out`` before the gear-inertia term
(eq. (5) puts ``J_g phi_l''`` inside ``tau_g,out``; the difference is ``J_g a``, < 0.01 N m for
``|a| < 500 rad/s^2``).
"""

from __future__ import annotations

import sys
import math

import numpy as np
from pydrake.symbolic import Expression
from pydrake.symbolic import abs as sym_abs
from pydrake.symbolic import exp as sym_exp
from pydrake.symbolic import uninterpreted_function
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import (component, continuous_state, keyed_output, state_outputs,
                                    vector_inputs)
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, is_symbolic, where

__all__ = ["HarmonicDriveParams", "EFFICIENCY_FLOOR",
           "NEWTON_ITERATIONS", "torque_efficiency", "speed_efficiency", "efficiency",
           "solve_output_torque", "GearedDrive", "GearedDrive_"]

#: lower clamp of the total efficiency f [-] (keeps ``tau_out = T / f`` finite)
EFFICIENCY_FLOOR = 1e-3
#: fixed Newton iteration count of the implicit solves (the map needs 5 for 1e-12, see tests; Expression Evaluate cost grows ~10x per step)
NEWTON_ITERATIONS = 6

_LN10 = math.log(10.0)


def _abs(x):
    return sym_abs(x) if isinstance(x, Expression) else np.abs(x)


def _exp(x):
    return sym_exp(x) if isinstance(x, Expression) else np.exp(x)


@parameters
class HarmonicDriveParams(Params):
    """Parameters of the harmonic-drive efficiency model and :class:`GearedDrive`.

    ``k0, k1, k2, k3``: the torque-efficiency coefficients of eq. (2) (the convergence guarantee
    of the Newton solve needs k2 <= 0, k3 >= 0, i.e. a concave K; Table 3 satisfies it);
    ``a0, a1, a2, a3``: the speed-efficiency cubic of eq. (4) in the motor speed ``|w_m|``.
    """

    ratio: float = param("-", "> 0", "r_g: reduction ratio (motor speed / output speed).")
    rated_torque: float = param("N m", "> 0", "tau_N: rated output torque at rated speed (torque "
                                "factor ``V = |tau_out|/tau_N``).")
    k0: float = param("-", None, "Torque-efficiency coefficient of eq. (2).")
    k1: float = param("-", None, "Torque-efficiency coefficient of eq. (2).")
    k2: float = param("-", None, "Torque-efficiency coefficient of eq. (2) (<= 0 for the "
                      "convergence guarantee).")
    k3: float = param("-", None, "Torque-efficiency coefficient of eq. (2) (>= 0 for the "
                      "convergence guarantee).")
    a0: float = param("-", None, "Speed-efficiency cubic of eq. (4), constant term.")
    a1: float = param("s/rad", None,
                      "Speed-efficiency cubic of eq. (4), ``|w_m|`` term.")
    a2: float = param("s^2/rad^2", None, "Speed-efficiency cubic of eq. (4), w_m^2 term.")
    a3: float = param("s^3/rad^3", None,
                      "Speed-efficiency cubic of eq. (4), ``|w_m|^3`` term.")
    gearbox_inertia: float = param("kg m^2", ">= 0", "J_g, on the output side.", default=0.0)
    rotor_inertia: float = param("kg m^2", ">= 0", "J_m, motor rotor.", default=0.0)
    motor_damping: float = param("N m s/rad", ">= 0", "d, motor viscous friction (a torque per "
                                 "motor speed).", default=0.0)


def _K_and_slope(p: HarmonicDriveParams, V):
    """K(V) of eq. (2) and dK/dV, for V >= 0."""
    e = _exp(-p.k3 * _LN10 * V)
    return p.k0 + p.k1 * V + p.k2 * e, p.k1 - p.k2 * p.k3 * _LN10 * e


def torque_efficiency(params: HarmonicDriveParams, tau_out):
    """K(V), eq. (2)-(3), with ``V = |tau_out| / tau_N`` (the torque magnitude). Scalar-generic."""
    return _K_and_slope(params, _abs(tau_out) / params.rated_torque)[0]


def speed_efficiency(params: HarmonicDriveParams, motor_speed):
    """``eta(w_m) = a0 + a1 |w| + a2 w^2 + a3 |w|^3``, the cubic of eq. (4). Scalar-generic."""
    p = params
    w = _abs(motor_speed)
    return p.a0 + w * (p.a1 + w * (p.a2 + w * p.a3))


def efficiency(params: HarmonicDriveParams, motor_speed, tau_out):
    """``f = K(|tau_out|/tau_N) eta(|w_m|)``, eq. (4), clamped to [EFFICIENCY_FLOOR, 1].

    With Table 3 the clamp never acts on ``|w_m| <= 220`` rad/s, ``|tau_out| <= 2 tau_N``
    (0.130 <= f <= 0.883 there). Scalar-generic.
    """
    return clamp(torque_efficiency(params, tau_out) * speed_efficiency(params, motor_speed),
                 EFFICIENCY_FLOOR, 1.0)


def _solve_magnitude(p: HarmonicDriveParams, s, eta, J, rho, forward: bool, n_iter: int):
    """Newton on m = s phi(f(m)); returns (m, f(m), phi(f(m))) after ``n_iter`` steps.

    Written so that each iterate appears few times in the next one (``phi`` and its slope use
    ``f`` once): Expression trees are shared in memory, but ``Evaluate`` walks every path, so
    its cost grows like (occurrences per step)^n_iter. For Expression the clamp of ``f`` is left
    out of the iteration (it never acts on the operating map; the returned ``f`` is clamped).
    """
    symbolic = is_symbolic(s) or is_symbolic(eta)

    def phi_and_slope(f):
        if forward:      # phi = f / (J + rho f) = 1 / (J / f + rho)
            phi = 1.0 / (J / f + rho)
            return phi, J * (phi / f) ** 2
        phi = 1.0 / (J * f + rho)
        return phi, -J * phi ** 2

    def f_and_slope(m, clamped):
        K, dK = _K_and_slope(p, m / p.rated_torque)
        fr = eta * K
        if not clamped:
            return fr, eta * dK / p.rated_torque
        f = clamp(fr, EFFICIENCY_FLOOR, 1.0)
        df = where(fr > EFFICIENCY_FLOOR, where(fr < 1.0, eta * dK / p.rated_torque, 0.0 * fr),
                   0.0 * fr)
        return f, df

    m = s * phi_and_slope(1.0)[0]           # a-priori value: efficiency 1
    for _ in range(n_iter):
        f, df = f_and_slope(m, not symbolic)
        phi, dphi = phi_and_slope(f)
        m = m - (m - s * phi) / (1.0 - s * dphi * df)
    f, _ = f_and_slope(m, True)
    return m, f, phi_and_slope(f)[0]


def _solve_magnitude_float(p: HarmonicDriveParams, s, eta, J, rho, forward, n_iter):
    """Float fast path of :func:`_solve_magnitude` (the same iteration with ``math``; used by
    simulation, where the generic helpers' type dispatch dominated the cost)."""
    tN, k0, k1, k2, c3 = p.rated_torque, p.k0, p.k1, p.k2, p.k3 * _LN10
    lo = EFFICIENCY_FLOOR

    def f_and_slope(m):
        e = math.exp(-c3 * (m / tN))
        fr = eta * (k0 + k1 * (m / tN) + k2 * e)
        if fr > 1.0:
            return 1.0, 0.0
        if fr < lo:
            return lo, 0.0
        return fr, eta * (k1 - k2 * c3 * e) / tN

    def phi_and_slope(f):
        if forward:
            phi = 1.0 / (J / f + rho)
            return phi, J * (phi / f) ** 2
        phi = 1.0 / (J * f + rho)
        return phi, -J * phi ** 2

    m = s * phi_and_slope(1.0)[0]
    for _ in range(n_iter):
        f, df = f_and_slope(m)
        phi, dphi = phi_and_slope(f)
        m = m - (m - s * phi) / (1.0 - s * dphi * df)
    f, _ = f_and_slope(m)
    return m, f, phi_and_slope(f)[0]


#: Names of the opaque functions that stand for the solve in the Expression form on symbolic
#: variables (see the module docstring, "Expression form").
OPAQUE_TORQUE, OPAQUE_EFFICIENCY = "harmonic_drive_output_torque", "harmonic_drive_efficiency"


def _has_variables(x) -> bool:
    return isinstance(x, Expression) and not x.GetVariables().empty()


def _solve_branches(p, B, w_motor, J, rho, n_iter):
    """tau_out and f for the signed drive B (``B w >= 0``: motor drives); both branches if symbolic."""
    if _has_variables(B) or _has_variables(w_motor):
        # the structure only: tau_out and f as opaque functions of (B, w_m) (module docstring)
        args = [x if isinstance(x, Expression) else Expression(float(x)) for x in (B, w_motor)]
        return (B * w_motor >= 0, uninterpreted_function(OPAQUE_TORQUE, args),
                uninterpreted_function(OPAQUE_EFFICIENCY, args))
    if type(B) in (float, np.float64) and type(w_motor) in (float, np.float64):
        eta = speed_efficiency(p, float(w_motor))
        forward = B * w_motor >= 0
        _, f, phi = _solve_magnitude_float(p, abs(float(B)), float(eta), J, rho, bool(forward),
                                           n_iter)
        return forward, B * phi, f
    eta = speed_efficiency(p, w_motor)
    s = _abs(B)
    forward = B * w_motor >= 0
    if is_symbolic(forward):
        _, f_f, phi_f = _solve_magnitude(p, s, eta, J, rho, True, n_iter)
        _, f_b, phi_b = _solve_magnitude(p, s, eta, J, rho, False, n_iter)
        return forward, where(forward, B * phi_f, B * phi_b), where(forward, f_f, f_b)
    _, f, phi = _solve_magnitude(p, s, eta, J, rho, bool(forward), n_iter)
    return forward, B * phi, f


def solve_output_torque(params: HarmonicDriveParams, tau_in_times_ratio, motor_speed,
                        n_iter: int = NEWTON_ITERATIONS):
    """Solve the implicit eq. (5) (without inertia terms) for tau_out.

    ``T = tau_in r_g`` [N m]; motor drives (``T w_m >= 0``): ``tau_out = T f(w_m, tau_out)``;
    load drives (``T w_m < 0``): ``T = tau_out f(w_m, tau_out)``. Newton from the a-priori value
    ``tau_out = T`` (efficiency 1) with a fixed iteration count; monotone, quadratic
    convergence (contraction constant ``L = V K'/K <= 0.51`` for Table 3; see the module
    docstring). Scalar-generic.

    Returns
    -------
    tau_out : same scalar type as the inputs [N m].
    """
    _, tau, _ = _solve_branches(params, tau_in_times_ratio, motor_speed, 1.0, 0.0, n_iter)
    return tau


@component("GearedDrive_", scope=sys.modules[__name__], params=HarmonicDriveParams)
def GearedDrive_(T):
    class Impl(LeafSystem_[T]):
        """Rotor + harmonic drive + load-side inertia as one rigid body; see the module docstring."""

        def _construct(self, params: HarmonicDriveParams, load_inertia: float = 0.0,
                       converter=None):
            try:
                ok = math.isfinite(load_inertia) and load_inertia >= 0
            except TypeError:
                ok = False
            if not ok:
                raise ValueError(f"GearedDrive: load_inertia = {load_inertia!r} [kg m^2] is not "
                                 "allowed: must be finite and >= 0")
            J = load_inertia + params.gearbox_inertia
            rho = params.ratio ** 2 * params.rotor_inertia
            if not J + rho > 0:
                raise ValueError("GearedDrive: total inertia load_inertia + gearbox_inertia + "
                                 f"ratio^2 rotor_inertia = {J + rho!r} [kg m^2] must be > 0")
            self.load_inertia = load_inertia
            self._J = J
            self._rho = rho
            self.DeclareContinuousState(2)  # [angle_out, angular_velocity_out]
            self._tau_m, self._tau_l = vector_inputs(self, ["motor_torque", "load_torque"])
            state = {self.all_state_ticket()}
            allin = {self.all_state_ticket(), self._tau_m.ticket(), self._tau_l.ticket()}
            state_outputs(self, ["angle", "angular_velocity"])
            self.DeclareVectorOutputPort("motor_angular_velocity", 1, self._calc_wm,
                                         prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("output_torque", 1, keyed_output(self.solve, "tau_out"),
                                         prerequisites_of_calc=allin)
            self.DeclareVectorOutputPort("efficiency", 1, keyed_output(self.solve, "f"),
                                         prerequisites_of_calc=allin)
            self.DeclareVectorOutputPort("mechanical_power_in", 1, self._calc_pin,
                                         prerequisites_of_calc={self.all_state_ticket(),
                                                                self._tau_m.ticket()})
            self.DeclareVectorOutputPort("loss_power", 1, self._calc_loss,
                                         prerequisites_of_calc=allin)
            self.DeclareVectorOutputPort("stored_energy", 1, self._calc_energy,
                                         prerequisites_of_calc=state)

        @property
        def total_inertia(self) -> float:
            """J_load + J_g + r_g^2 J_m [kg m^2], referred to the load side."""
            return self._J + self._rho

        def _state(self, context):
            return continuous_state(context)

        def solve(self, context):
            """Dict with a (load acceleration), tau_out, T (= r_g tau_in), f, w_l, w_m, C i."""
            p = self.params
            _, w = self._state(context)
            tau_m = self._tau_m.Eval(context)[0]
            tau_l = self._tau_l.Eval(context)[0]
            wm = p.ratio * w
            A = p.ratio * (tau_m - p.motor_damping * wm)
            J, rho = self._J, self._rho
            B = J * A - rho * tau_l
            forward, tau, f = _solve_branches(p, B, wm, J, rho, NEWTON_ITERATIONS)
            a_f = (A * f + tau_l) / (J + rho * f)
            a_b = (A + f * tau_l) / (J * f + rho)
            a = where(forward, a_f, a_b)
            return dict(a=a, tau_out=tau, T=A - rho * a, f=f, w=w, wm=wm, tau_m=tau_m)

        def DoCalcTimeDerivatives(self, context, derivatives):
            _, w = self._state(context)
            out = derivatives.get_mutable_vector()
            out.SetAtIndex(0, w)
            out.SetAtIndex(1, self.solve(context)["a"])

        def _calc_wm(self, context, out):
            out.SetAtIndex(0, self.params.ratio * self._state(context)[1])

        def _calc_pin(self, context, out):
            w = self._state(context)[1]
            out.SetAtIndex(0, self._tau_m.Eval(context)[0] * self.params.ratio * w)

        def _calc_loss(self, context, out):
            r = self.solve(context)
            out.SetAtIndex(0, self.params.motor_damping * r["wm"] * r["wm"]
                           + (r["T"] - r["tau_out"]) * r["w"])

        def _calc_energy(self, context, out):
            w = self._state(context)[1]
            out.SetAtIndex(0, 0.5 * (self._J + self._rho) * w * w)

    return Impl


GearedDrive = GearedDrive_[None]
