"""Sampled joint controllers (computed torque; series-elastic cascade), a quintic-spline reference
and collision detection with a reaction delay (the arm-safety study's joint 1).

From "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study" (Secs. 5.1, 5.2, 5.4, 6.1, 6.2):

* :func:`quintic_reference` / :class:`QuinticReference` -- a quintic-spline trajectory through
  via points (:class:`TrajectorySpec`; the paper's of Sec. 6.1, via points at t = 0, 0.5, 1, 1.5,
  2 s, is :data:`diagrams.cases.arm_safety.TRAJECTORY`), giving
  ``[theta_d, theta_d', theta_d'', theta_d''']``.
* :func:`cea_gains` -- eqs. (35)-(37); :func:`sea_gains` -- eqs. (48)-(53).
* :class:`CEAController` -- computed torque, eq. (30) with the friction estimate of eq. (31).
* :class:`SEAController` -- PD + acceleration feedforward position loop, eq. (38), around the PD +
  torque feedforward + acceleration feedback torque loop, eqs. (39)-(42).
* :class:`CollisionDetector` -- contact detection with a detection-and-reaction delay (DRD) and
  the reaction code (0 none, 1 TAO, 2 WTA, Sec. 5.4).

Sampling and estimation (Secs. 5.1, 6.2). Both controllers are discrete (period ``T``, 1 ms),
sample the encoder's quantized angle at their update instants and hold their motor-torque command
(zero-order hold) until the next. The joint velocity is estimated by backward differencing and a
first-order low-pass filter::

    v_raw[k] = (theta_hat[k] - theta_hat[k-1]) / T
    v_hat[k] = v_hat[k-1] + alpha (v_raw[k] - v_hat[k-1]),   alpha = 1 - exp(-2 pi f_c T)

(the exact discretisation of ``1/(tau s + 1)`` for a step input, ``tau = 1/(2 pi f_c)``); the SEA's
acceleration estimate is the same operation applied to ``v_hat``. The cutoff ``f_c`` is not given
in the paper (``velocity_cutoff_hz``, assumed 50 Hz in :mod:`diagrams.cases.arm_safety`).

Friction estimates (eq. 31): the controllers use :func:`~drake_actuators.mechanical.friction.
stick_slip_friction` with the *estimated* motor velocity and the estimated (25 % low, Sec. 6.2)
parameters; in eq. (31) ``tau_M1`` appears on both sides (the stuck case), read here as the
torque command before friction compensation ("the friction the plant would oppose to it").

Reactions (Sec. 5.4): for the CEA and the SEA, TAO sets ``tau_M1 = 0`` and WTA sets
``tau_M1 = -tau_max1`` (withdraw towards -theta), from the first sample at which the detector's
``reaction`` input is non-zero.

Collision detection: the paper gives only the delay from first contact to reaction (DRD,
Sec. 6.3.2: "the collision is detected, and the reaction begins 5 ms after the initial contact";
with a zero-stiffness covering contact is "when the head is less than 1 cm from the robot",
i.e. the covering's surface, detected by "some form of proximity sensing").
:class:`CollisionDetector` samples a contact signal (the head's ``overlap``: positive from the
first touch of the covering surface) at the controller's rate, latches the time of the first
sample with a positive value, and raises ``reaction`` from ``t_contact + DRD`` on (assumed; the
sampled first-contact time is up to one period after the true one).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, discrete_outputs, vector_inputs
from drake_actuators.mechanical.friction import stick_slip_friction
from drake_actuators.scalar import clamp, where
from drake_actuators.params import param, parameters, Params

__all__ = ["TrajectorySpec", "quintic_reference", "QuinticReference",
           "natural_frequency", "cea_gains", "sea_gains", "CEAGains", "SEAGains",
           "CEAControllerParams", "SEAControllerParams", "CEAController", "SEAController",
           "CollisionDetector", "lowpass_alpha", "QuinticReference_", "CEAController_",
           "SEAController_", "CollisionDetector_"]


# --------------------------------------------------------------------------- trajectory
@dataclass(frozen=True)
class TrajectorySpec:
    """Via points of a piecewise-quintic reference (position, velocity, acceleration at knots).

    After the last knot the reference continues at the last velocity (zero acceleration);
    before the first it holds the first position.
    """

    times: tuple
    angles: tuple
    velocities: tuple
    accelerations: tuple

    def __post_init__(self):
        n = len(self.times)
        if n < 2 or not all(len(x) == n for x in (self.angles, self.velocities, self.accelerations)):
            raise ValueError("TrajectorySpec: times, angles, velocities, accelerations must have "
                             f"the same length >= 2, got {n}")
        if not np.all(np.diff(self.times) > 0):
            raise ValueError(f"TrajectorySpec.times = {self.times!r} must be increasing")


def _segment_coeffs(h, q0, v0, a0, q1, v1, a1):
    c3 = (20 * (q1 - q0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h ** 2) / (2 * h ** 3)
    c4 = (30 * (q0 - q1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h ** 2) / (2 * h ** 4)
    c5 = (12 * (q1 - q0) - 6 * (v1 + v0) * h - (a0 - a1) * h ** 2) / (2 * h ** 5)
    return np.array([q0, v0, a0 / 2, c3, c4, c5])


_COEFF_CACHE: dict = {}


def quintic_reference(t, spec: TrajectorySpec, order: int = 3):
    """``[theta, theta', theta'', theta''' (, theta'''')]`` of the quintic spline at time ``t``.

    Each segment ``[t_i, t_i+1]`` is the unique quintic matching position, velocity and
    acceleration at both knots (so the spline is C2 with continuous jerk within segments).
    ``order`` = 3 returns 4 values, 4 also the snap. ``t`` is a float.
    """
    key = id(spec)
    if key not in _COEFF_CACHE or _COEFF_CACHE[key][0] is not spec:
        tk = spec.times
        segs = []
        for i in range(len(tk) - 1):
            c = _segment_coeffs(tk[i + 1] - tk[i], spec.angles[i], spec.velocities[i],
                                spec.accelerations[i], spec.angles[i + 1],
                                spec.velocities[i + 1], spec.accelerations[i + 1])
            ders = [c]
            for _ in range(5):          # derivative coefficients, precomputed once
                d = ders[-1]
                ders.append(np.array([k * d[k] for k in range(1, len(d))] or [0.0]))
            segs.append([[float(v) for v in d] for d in ders])
        _COEFF_CACHE[key] = (spec, segs)
    segs = _COEFF_CACHE[key][1]
    tk = spec.times
    out = np.zeros(order + 1)
    if t <= tk[0]:
        out[0] = spec.angles[0]
        return out
    if t >= tk[-1]:
        out[0] = spec.angles[-1] + spec.velocities[-1] * (t - tk[-1])
        out[1] = spec.velocities[-1]
        return out
    i = 0
    while i < len(segs) - 1 and t >= tk[i + 1]:
        i += 1
    s = t - tk[i]
    for k in range(order + 1):
        acc = 0.0
        for c in reversed(segs[i][k]):      # Horner
            acc = acc * s + c
        out[k] = acc
    return out


def _quintic_segments(spec):
    """Per segment, the coefficients of the spline and of its first five derivatives."""
    key = id(spec)
    if key not in _COEFF_CACHE or _COEFF_CACHE[key][0] is not spec:
        quintic_reference(spec.times[0], spec)
    return _COEFF_CACHE[key][1]


def _quintic_expression(t, spec, order=3):
    """:func:`quintic_reference` for a non-float ``t`` (AutoDiffXd or Expression): the same
    Horner polynomials, the segment chosen by ``where``."""
    segs = _quintic_segments(spec)
    tk = spec.times
    zero = 0.0 * t
    out = []
    for k in range(order + 1):
        before = zero + (spec.angles[0] if k == 0 else 0.0)
        after = (zero + spec.angles[-1] + spec.velocities[-1] * (t - tk[-1]) if k == 0 else
                 zero + (spec.velocities[-1] if k == 1 else 0.0))
        val = after
        for i in reversed(range(len(segs))):
            s_ = t - tk[i]
            acc = zero
            for c in reversed(segs[i][k]):
                acc = acc * s_ + c
            val = where(t < tk[i + 1], acc, val)
        out.append(where(t <= tk[0], before, val))
    return out


@component("QuinticReference_", scope=sys.modules[__name__])
def QuinticReference_(T):
    class Impl(LeafSystem_[T]):
        """Source of ``desired``: theta_d and its first three time derivatives (rad, rad/s,
        rad/s^2, rad/s^3)."""

        def _construct(self, spec: TrajectorySpec, converter=None):
            self.spec = spec
            self._float = T is float
            self.DeclareVectorOutputPort("desired", 4, self._calc,
                                         prerequisites_of_calc={self.time_ticket()})

        def _calc(self, context, out):
            t = context.get_time()
            if self._float:
                out.SetFromVector(quintic_reference(t, self.spec))
            else:
                out.SetFromVector(_quintic_expression(t, self.spec))

    return Impl


QuinticReference = QuinticReference_[None]


# --------------------------------------------------------------------------- tuning
def natural_frequency(bandwidth_hz: float, zeta: float) -> float:
    """``w_n = 2 pi f_bw / (zeta + sqrt(1 + zeta^2))`` [rad/s] (eqs. 37, 52, 62)."""
    if not bandwidth_hz > 0 or not zeta > 0:
        raise ValueError(f"natural_frequency: bandwidth_hz = {bandwidth_hz!r} and zeta = "
                         f"{zeta!r} must be > 0")
    return 2 * np.pi * bandwidth_hz / (zeta + np.sqrt(1 + zeta ** 2))


@parameters
class CEAGains(Params):
    """Gains of eq. (30)."""
    kp: float = param("1/s^2", None, "K_p1.")
    kd: float = param("1/s", None, "K_d1.")
    wn: float = param("rad/s", None, "w_nd.")


def cea_gains(bandwidth_hz: float, zeta: float) -> CEAGains:
    """Eqs. (35)-(37): K_p1 = w_nd^2, K_d1 = 2 zeta w_nd."""
    wn = natural_frequency(bandwidth_hz, zeta)
    return CEAGains(kp=wn ** 2, kd=2 * zeta * wn, wn=wn)


@parameters
class SEAGains(Params):
    """Gains of eqs. (38)-(39)."""
    k_dp: float = param("N m/rad", None, "K_dp1.")
    k_dd: float = param("N m s/rad", None, "K_dd1.")
    k_tau_p: float = param("-", None, "K_tau_p1.")
    k_tau_d: float = param("s", None, "K_tau_d1.")
    wn_out: float = param("rad/s", None, "w_n of the outer (position) loop.")
    wn_in: float = param("rad/s", None, "w_n of the inner (torque) loop.")


def sea_gains(inertia: float, motor_inertia: float, gear_ratio: float, spring_stiffness: float,
              bandwidth_hz: float, zeta_out: float, zeta_in: float,
              inner_factor: float = 5.0) -> SEAGains:
    """Eqs. (48)-(53) from the error equations (45) and (47).

    ``K_tau_p = (J R^2 w_in^2 - K_s) / (K_s R)`` (the "R_g1 2" of the printed eq. 48 is
    ``R_g1^2``: it is what (45), ``J R^2 s^2 + K_s K_tau_d R s + K_s K_tau_p R + K_s``, gives),
    ``K_tau_d = 2 J R zeta_in w_in / K_s``, ``K_dp = I w_out^2``, ``K_dd = 2 I zeta_out w_out``,
    ``w_in = 5 w_out``. K_tau_p is negative when the motor-on-spring frequency
    ``sqrt(K_s/(J R^2))`` exceeds ``w_in`` (the loop then softens the spring).
    """
    wo = natural_frequency(bandwidth_hz, zeta_out)
    wi = inner_factor * wo
    J, R, K = motor_inertia, gear_ratio, spring_stiffness
    return SEAGains(k_dp=inertia * wo ** 2, k_dd=2 * inertia * zeta_out * wo,
                    k_tau_p=(J * R ** 2 * wi ** 2 - K) / (K * R),
                    k_tau_d=2 * J * R * zeta_in * wi / K, wn_out=wo, wn_in=wi)


def lowpass_alpha(cutoff_hz: float, period: float) -> float:
    """``1 - exp(-2 pi f_c T)``: the first-order filter gain of the estimators."""
    return 1.0 - np.exp(-2 * np.pi * cutoff_hz * period)


# --------------------------------------------------------------------------- controllers
@parameters
class CEAControllerParams(Params):
    """Parameters of :class:`CEAController` (plant-side values are the *estimates*)."""

    inertia: float = param("kg m^2", "> 0", "I^_r1.")
    gear_ratio: float = param("-", "> 0", "R_g1.")
    torque_limit: float = param("N m", "> 0", "tau_max1.")
    coulomb: float = param("N m", ">= 0", "tau^_C1.")
    viscous: float = param("N m s/rad", ">= 0", "C^_v1.")
    stick_velocity: float = param("rad/s", "> 0", "The estimated-motor-velocity band in which "
                                  "eq. (31) treats the motor as stuck.")
    bandwidth_hz: float = param("Hz", "> 0", "Position-loop bandwidth.")
    zeta: float = param("-", "> 0", "Position-loop damping ratio.")
    sample_period: float = param("s", "> 0", "T.")
    velocity_cutoff_hz: float = param("Hz", "> 0", "f_c of the velocity estimate.")


class _SampledJointMixin:
    """Common part of the sampled joint controllers: inputs, the discrete state layout, the
    reaction. Scalar-generic; the float path keeps plain Python branches."""

    def _declare_common(self, T, x0, period):
        # Discrete state in two groups: [tau_M1] (exported by a C++ state output port, so the
        # continuous path evaluates no Python callback for it) and the estimator memory.
        self._float = T is float
        self._theta, self._des, self._react = vector_inputs(
            self, {"measured_angle": 1, "desired": 4, "reaction": 1})
        x0 = np.asarray(x0, float)
        self._xu = self.DeclareDiscreteState(BasicVector_[T](list(x0[:1])))
        self._xm = self.DeclareDiscreteState(BasicVector_[T](list(x0[1:])))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("motor_torque", self._xu)

    def _memory(self, context):
        """``[tau_M1, memory...]`` as one array (the layout of the class docstring)."""
        return np.concatenate([context.get_discrete_state(self._xu).CopyToVector(),
                               context.get_discrete_state(self._xm).CopyToVector()])

    def _store(self, dstate, x):
        dstate.get_mutable_vector(self._xu).SetAtIndex(0, x[0])
        dstate.get_mutable_vector(self._xm).SetFromVector(x[1:])

    def _limit(self, tau, tmax):
        if self._float:
            return min(max(tau, -tmax), tmax)
        return clamp(tau, -tmax, tmax)

    def _react_torque(self, context, tau, tmax):
        r = self._react.Eval(context)[0]
        if self._float:
            if r == 1:
                return 0.0
            if r == 2:
                return -tmax
            return tau
        return where(r == 1.0, 0.0 * tau, where(r == 2.0, 0.0 * tau - tmax, tau))


@component("CEAController_", scope=sys.modules[__name__], params=CEAControllerParams)
def CEAController_(T):
    class Impl(_SampledJointMixin, LeafSystem_[T]):
        """Computed-torque controller of the CEA, eq. (30), sampled at 1 kHz.

        ``tau_M1 = I^/R [theta_d'' + K_p e + K_d (theta_d' - v_hat)] + tau^_MF1``, ``|tau_M1| <= tau_max``.

        Ports::

            measured_angle  ->|               |-> motor_torque        [N m] tau_M1 (held)
            desired (4)     ->| CEAController |-> friction_estimate   [N m] tau^_MF1 (motor side)
            reaction        ->|               |-> velocity_estimate   [rad/s] v_hat (joint)
                                              |-> state

        Discrete state ``[tau_M1]`` + ``[theta_hat_prev, v_hat, tau^_MF1]`` (two groups);
        ``initial_angle`` seeds
        ``theta_hat_prev`` (so the first difference is zero).
        """

        def _construct(self, params: CEAControllerParams, initial_angle: float,
                       converter=None):
            self.initial_angle = initial_angle
            self.gains = cea_gains(params.bandwidth_hz, params.zeta)
            self._alpha = lowpass_alpha(params.velocity_cutoff_hz, params.sample_period)
            self._declare_common(T, [0.0, initial_angle, 0.0, 0.0], params.sample_period)
            # entries 2 and 3 of the layout: 1 and 2 of the memory group
            discrete_outputs(self, self._xm, {"velocity_estimate": 1, "friction_estimate": 2})

        def _update(self, context, dstate):
            p, g = self.params, self.gains
            x = self._memory(context)
            th = self._theta.Eval(context)[0]
            qd, vd, ad, _ = self._des.Eval(context)
            v = x[2] + self._alpha * ((th - x[1]) / p.sample_period - x[2])
            tau_nom = p.inertia / p.gear_ratio * (ad + g.kp * (qd - th) + g.kd * (vd - v))
            f_hat = stick_slip_friction(p.gear_ratio * v, tau_nom, p.coulomb, p.coulomb, p.viscous,
                                        p.stick_velocity)
            tau = self._limit(tau_nom + f_hat, p.torque_limit)
            tau = self._react_torque(context, tau, p.torque_limit)
            self._store(dstate, [tau, th, v, f_hat])

    return Impl


CEAController = CEAController_[None]


@parameters
class SEAControllerParams(Params):
    """Parameters of :class:`SEAController` (estimates)."""

    inertia: float = param("kg m^2", "> 0", "I^_r1.")
    motor_inertia: float = param("kg m^2", "> 0", "J^_1.")
    gear_ratio: float = param("-", "> 0", "R_g1.")
    spring_stiffness: float = param("N m/rad", "> 0", "K_s1.")
    torque_limit: float = param("N m", "> 0", "tau_max1.")
    coulomb: float = param("N m", ">= 0", "tau^_C1.")
    viscous: float = param("N m s/rad", ">= 0", "C^_v1.")
    stick_velocity: float = param("rad/s", "> 0", "Stuck band of the estimated motor velocity.")
    bandwidth_hz: float = param("Hz", "> 0", "Outer-loop bandwidth.")
    zeta_out: float = param("-", "> 0", "Outer-loop damping ratio.")
    zeta_in: float = param("-", "> 0", "Inner-loop damping ratio.")
    sample_period: float = param("s", "> 0", "T.")
    velocity_cutoff_hz: float = param("Hz", "> 0", "f_c of the velocity estimates.")
    inertia_compensation: float = param("-", None, "K_b1 (default 1: full compensation).",
                                        default=1.0)
    inner_factor: float = param("-", "> 0", "w_in / w_out (eq. 53's 5).", default=5.0)


@component("SEAController_", scope=sys.modules[__name__], params=SEAControllerParams)
def SEAController_(T):
    class Impl(_SampledJointMixin, LeafSystem_[T]):
        """SEA cascade, eqs. (38)-(42), sampled at 1 kHz.

        Outer loop (38): ``tau_A1d = I^ theta_d'' + K_dp e + K_dd (theta_d' - v_hat)``; its
        derivatives (41)-(42) use the estimated velocity/acceleration and the reference's jerk and
        snap (the snap by backward differencing the jerk, the ``desired`` port carrying up to the
        jerk). Inner loop (39)::

            tau_M1 = tau_A1d/R + J^ R/K_s tau_A1d'' + K_tp (tau_A1d - tau_A1)
                     + K_td (tau_A1d' - tau_A1') + K_b J^ R a_hat + tau^_F1

        with the spring torque ``tau_A1 = K_s (theta_M/R - theta_hat)`` from the (ideal, assumed)
        motor encoder and the joint encoder, and ``tau_A1'`` from eq. (40) with estimated velocities.

        Ports: ``measured_angle``, ``desired`` (4), ``reaction``, ``motor_angle`` inputs;
        ``motor_torque``, ``friction_estimate``, ``velocity_estimate``, ``desired_torque`` outputs.

        Discrete state ``[tau_M1, theta_prev, v_hat, a_hat, thetaM_prev, vM_hat, jerk_prev, f_hat,
        tau_A1d]``.
        """

        def _construct(self, params: SEAControllerParams, initial_angle: float,
                       converter=None):
            self.initial_angle = initial_angle
            self.gains = sea_gains(params.inertia, params.motor_inertia, params.gear_ratio,
                                   params.spring_stiffness, params.bandwidth_hz, params.zeta_out,
                                   params.zeta_in, params.inner_factor)
            self._alpha = lowpass_alpha(params.velocity_cutoff_hz, params.sample_period)
            x0 = [0.0, initial_angle, 0.0, 0.0, params.gear_ratio * initial_angle, 0.0, 0.0, 0.0, 0.0]
            self._declare_common(T, x0, params.sample_period)
            self._thm = self.DeclareVectorInputPort("motor_angle", 1)
            # entries 2, 7 and 8 of the layout: 1, 6 and 7 of the memory group
            discrete_outputs(self, self._xm, {"velocity_estimate": 1, "friction_estimate": 6,
                                              "desired_torque": 7})

        def _update(self, context, dstate):
            p, g, al = self.params, self.gains, self._alpha
            T, R, K, J, I = (p.sample_period, p.gear_ratio, p.spring_stiffness, p.motor_inertia,
                             p.inertia)
            x = self._memory(context)
            th = self._theta.Eval(context)[0]
            thm = self._thm.Eval(context)[0]
            qd, vd, ad, jd = self._des.Eval(context)
            v = x[2] + al * ((th - x[1]) / T - x[2])
            a = x[3] + al * ((v - x[2]) / T - x[3])
            vm = x[5] + al * ((thm - x[4]) / T - x[5])
            snap = (jd - x[6]) / T
            e, ed = qd - th, vd - v
            tau_ad = I * ad + g.k_dp * e + g.k_dd * ed
            tau_ad_d = I * jd + g.k_dp * ed + g.k_dd * (ad - a)
            tau_ad_dd = I * snap + g.k_dp * (ad - a)
            tau_a = K * (thm / R - th)
            tau_a_d = K * (vm / R - v)
            tau_nom = (tau_ad / R + J * R / K * tau_ad_dd + g.k_tau_p * (tau_ad - tau_a)
                       + g.k_tau_d * (tau_ad_d - tau_a_d) + p.inertia_compensation * J * R * a)
            f_hat = stick_slip_friction(vm, tau_nom - tau_a / R, p.coulomb, p.coulomb, p.viscous,
                                        p.stick_velocity)
            tau = self._limit(tau_nom + f_hat, p.torque_limit)
            tau = self._react_torque(context, tau, p.torque_limit)
            self._store(dstate, [tau, th, v, a, thm, vm, jd, f_hat, tau_ad])

    return Impl


SEAController = SEAController_[None]


# --------------------------------------------------------------------------- detection
@component("CollisionDetector_", scope=sys.modules[__name__])
def CollisionDetector_(T):
    class Impl(LeafSystem_[T]):
        """Contact detection with a detection-and-reaction delay (DRD), sampled.

        At every sample (period ``T``) the first sample with ``contact > threshold`` latches
        its time ``t_c``; ``reaction`` is ``code`` (1 TAO, 2 WTA; 0 disables) for
        ``t >= t_c + drd`` and 0 before. Set ``drd`` to a multiple of ``T`` for the reaction to
        start exactly ``drd`` after the detecting sample.

        Ports::

            contact  ->| CollisionDetector |-> reaction  [-]  0 / code
            (any signal > 0 in contact: the head's overlap [m] or force [N])
                                                    |-> contact_time [s] (-1 before detection)
        """

        def _construct(self, drd: float, sample_period: float, code: int = 0,
                       threshold: float = 0.0, converter=None):
            if not drd >= 0:
                raise ValueError(f"CollisionDetector: drd = {drd!r} [s] is not allowed: "
                                 "must be >= 0")
            if code not in (0, 1, 2):
                raise ValueError(f"CollisionDetector: code = {code!r} must be 0, 1 or 2")
            self.drd, self.code, self.threshold = drd, code, threshold
            self.sample_period = sample_period
            self._float = T is float
            self._f = self.DeclareVectorInputPort("contact", 1)
            self._xd = self.DeclareDiscreteState(BasicVector_[T]([-1.0]))
            self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._update)
            self.DeclareVectorOutputPort("reaction", 1, self._calc,
                                         prerequisites_of_calc={self.xd_ticket(),
                                                                self.time_ticket()})
            self.DeclareStateOutputPort("contact_time", self._xd)

        def _update(self, context, dstate):
            tc = context.get_discrete_state_vector().GetAtIndex(0)
            f = self._f.Eval(context)[0]
            if self._float:
                if tc < 0 and f > self.threshold:
                    dstate.get_mutable_vector().SetAtIndex(0, context.get_time())
                return
            t = context.get_time()
            dstate.get_mutable_vector().SetAtIndex(
                0, where(tc < 0.0, where(f > self.threshold, 0.0 * tc + t, tc), tc))

        def _calc(self, context, out):
            tc = context.get_discrete_state_vector().GetAtIndex(0)
            t = context.get_time()
            if self._float:
                on = self.code != 0 and tc >= 0 and t >= tc + self.drd - 1e-9
                out.SetAtIndex(0, float(self.code) if on else 0.0)
                return
            zero = 0.0 * tc
            if self.code == 0:
                out.SetAtIndex(0, zero)
                return
            out.SetAtIndex(0, where(tc >= 0.0, where(t >= tc + self.drd - 1e-9,
                                                     zero + float(self.code), zero), zero))

    return Impl


CollisionDetector = CollisionDetector_[None]
