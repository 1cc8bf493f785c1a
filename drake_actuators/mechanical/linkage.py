"""Moment-arm linkage of a linear actuator on a rotary joint (the PREHydrA knee): the moment arm
r(theta_p), the actuator-force to joint-torque mapping, and the pendulum of the test set-up.

"Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration
Exoskeleton Technology", Sec. II (Fig. 2, moment arms), Sec. IV-A (Fig. 7, the moment-arm equation)
and Sec. V (pendulum). The moment arm of the actuator about the knee, with the 20 deg offset between
pendulum angle and knee angle (``theta_knee = 20 deg - theta_p``)::

    r(theta_p) = sqrt(h^2 + d^2) sin(atan(d / h) + (20 pi / 180 - theta_p) / 2)

and the actuator extension is its anti-derivative ("calculating the spring deflection on the
pendulum side is a nonlinear function of the pendulum angle, since it is the anti-derivative of the
moment arm"). With ``u(theta) = atan(d/h) + (offset - theta)/2`` and ``R = sqrt(h^2 + d^2)``::

    X(theta) = 2 R [cos(u(theta)) - cos(u(theta_0))],      dX/dtheta = r(theta)

``X = 0`` at ``theta_0`` (the paper's -0.7565 rad = -43.8 deg, the retracted actuator, Sec. VI-A). The
actuator force ``F`` (positive pushing, extension) gives the pendulum torque ``tau = r F`` in
+theta_p: "positive actuator motion and force corresponds to extension of the ... knee" (Sec. II).

Configuration (assumed, :data:`diagrams.cases.prehydra.PREHYDRA_KNEE`): the paper does not print
h_knee and d_knee. For ``theta_knee`` in [0, 65 deg] (the knee's gait range, Sec. II) ``r`` rises
monotonically from ``R sin(atan(d/h)) = d`` to ``r(65 deg)``; ``d = 60 mm`` and ``h = 250 mm``
give the stated 60-185 mm range (:func:`geometry_from_range`). Its mean over the knee-angle range
is 126 mm; the paper's 110 mm is a time average over the gait cycle, weighted to the small stance
angles. Check against an independent number: the static actuator force of the hanging-off pendulum
at -43.8 deg, ``m g l sin(theta) / r(theta)`` = -59.1 N, against the measured -57.2 N (Sec. VI-A).

KneeLinkage
-----------
The massless linkage between the series elastic element and the pendulum::

    position = X(theta)      velocity = r(theta) w      torque = r(theta) force     (power-consistent)

``constant_moment_arm = r0`` replaces ``r`` by ``r0`` and ``X`` by ``r0 (theta - theta_0)``: the
paper's linearization "assume[s] a constant moment arm" (Sec. IV-A).

Ports::

                       +-------------+
    angle            ->|             |-> position     [m]    X(theta)        (angle only)
    angular_velocity ->| KneeLinkage |-> velocity     [m/s]  r w
    force            ->|             |-> torque       [N m]  r F, on the pendulum, +theta
                       |             |-> moment_arm   [m]    r(theta)        (angle only)
                       +-------------+

The pendulum is :class:`drake_actuators.mechanical.pendulum.Pendulum` with
:data:`diagrams.cases.prehydra.PREHYDRA_PENDULUM` (0.48 kg m^2 about the axis, 4 kg, 0.4 m, gravity).
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Optional

import numpy as np
import scipy.optimize
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, scalar_output, vector_inputs
from drake_actuators.mechanical.pendulum import PendulumParams
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import sin as _sin, cos as _cos

_MODULE_DOC = __doc__

__all__ = ["KneeGeometryParams", "KneeLinkage", "KneeLinkage_", "moment_arm", "actuator_extension",
           "angle_from_extension", "geometry_from_range", "gravity_torque"]


@parameters
class KneeGeometryParams(Params):
    """Parameters of the knee actuator configuration (Fig. 2 / Fig. 7)."""

    h_knee: float = param("m", "> 0", "h: configuration parameter of Fig. 2.")
    d_knee: float = param("m", "> 0", "d: configuration parameter of Fig. 2.")
    offset: float = param("rad", None, "``theta_knee = offset - theta_p`` (the paper's 20 deg).")
    reference_angle: float = param("rad", None, "theta_0: pendulum angle at zero actuator "
                                   "extension.")
    constant_moment_arm: Optional[float] = param(
        "m", "> 0", "r0: use a constant arm (linearization of Sec. IV-A); None: the "
        "geometry.", default=None)

    @property
    def radius(self) -> float:
        """R = sqrt(h^2 + d^2) [m]."""
        return float(np.sqrt(self.h_knee ** 2 + self.d_knee ** 2))

    @property
    def phase(self) -> float:
        """atan(d / h) [rad]."""
        return float(np.arctan2(self.d_knee, self.h_knee))

    def with_constant_arm(self, r0: Optional[float]) -> "KneeGeometryParams":
        return dataclasses.replace(self, constant_moment_arm=r0)


def geometry_from_range(r_min: float, r_max: float, knee_range: float) -> tuple:
    """(h, d) [m] giving ``r = r_min`` at ``theta_knee = 0`` and ``r_max`` at ``knee_range`` [rad].

    ``r(theta_knee = 0) = d`` and ``r(theta_knee) = d cos(theta_knee/2) + h sin(theta_knee/2)``.
    """
    d = r_min
    h = (r_max - d * np.cos(knee_range / 2.0)) / np.sin(knee_range / 2.0)
    return float(h), float(d)


def moment_arm(params: KneeGeometryParams, theta):
    """r(theta_p) [m] (scalar-generic; the constant arm if ``params.constant_moment_arm``)."""
    if params.constant_moment_arm is not None:
        return params.constant_moment_arm + 0.0 * theta
    return params.radius * _sin(params.phase + 0.5 * (params.offset - theta))


def actuator_extension(params: KneeGeometryParams, theta):
    """X(theta_p) [m], the anti-derivative of r with X(theta_0) = 0 (scalar-generic)."""
    if params.constant_moment_arm is not None:
        return params.constant_moment_arm * (theta - params.reference_angle)
    u0 = params.phase + 0.5 * (params.offset - params.reference_angle)
    return 2.0 * params.radius * (_cos(params.phase + 0.5 * (params.offset - theta)) - np.cos(u0))


def angle_from_extension(params: KneeGeometryParams, x: float) -> float:
    """The pendulum angle [rad] at actuator extension ``x`` [m] (float; inverse of X)."""
    if params.constant_moment_arm is not None:
        return params.reference_angle + x / params.constant_moment_arm
    hi = params.offset + 2.0 * params.phase - 1e-9        # r > 0 (X increasing) below this angle
    return float(scipy.optimize.brentq(lambda q: actuator_extension(params, q) - x,
                                       hi - 2.0 * np.pi + 2e-9, hi))


def gravity_torque(pendulum: PendulumParams, theta):
    """Gravity torque on the pendulum [N m], ``-m g l sin(theta)`` (theta = 0 hanging down)."""
    return -pendulum.gravity_gain * _sin(theta)


@component("KneeLinkage_", scope=sys.modules[__name__], params=KneeGeometryParams)
def KneeLinkage_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: KneeGeometryParams, converter=None):
            self._q, self._w, self._f = vector_inputs(self, ["angle", "angular_velocity", "force"])
            q_only = {self._q.ticket()}
            self.DeclareVectorOutputPort(
                "position", 1,
                scalar_output(lambda c: actuator_extension(self.params, self._qv(c))),
                prerequisites_of_calc=q_only)
            self.DeclareVectorOutputPort(
                "velocity", 1, scalar_output(lambda c: self._r(c) * self._w.Eval(c)[0]),
                prerequisites_of_calc={self._q.ticket(), self._w.ticket()})
            self.DeclareVectorOutputPort(
                "torque", 1, scalar_output(lambda c: self._r(c) * self._f.Eval(c)[0]),
                prerequisites_of_calc={self._q.ticket(), self._f.ticket()})
            self.DeclareVectorOutputPort("moment_arm", 1, scalar_output(self._r),
                                         prerequisites_of_calc=q_only)

        def _qv(self, context):
            return self._q.Eval(context)[0]

        def _r(self, context):
            return moment_arm(self.params, self._qv(context))

    Impl.__doc__ = _MODULE_DOC
    return Impl


KneeLinkage = KneeLinkage_[None]
