"""Cascade position / speed controller of a geared motor: P on the load angle, PI on the motor speed.

Control law (Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched
Parallel Elastic Actuator", Actuators (2019), DOI 10.3390/act8040067, Section 3.2, Fig. 6)::

    w_ref = r kp_pos (phi_cmd - phi)                  P position -> motor-speed reference
    e_w   = w_ref - w_m                               speed error
    i_cmd = clamp(kp_w e_w + ki_w z, -I_max, I_max)   PI speed -> current command
    z'    = e_w                                       (frozen while clamped: anti-windup)

``r`` is the gear ratio (motor speed per load speed), so ``r kp_pos (phi_cmd - phi)`` is the
motor speed that closes the angle error at the rate ``kp_pos``. Signs: positive angle error
(``phi_cmd > phi``) and a motor slower than the reference both command positive current (the
current that accelerates the motor, and through the gear the load, towards positive angle).

:class:`CascadeController` is the law sampled at ``period`` (the paper's 10 kHz): a periodic
update samples the inputs, computes the clamped ``i_cmd`` and holds it (zero-order hold). The
integral is advanced by forward Euler, ``z += period e_w``, *after* the output is computed, and
only when the output is not clamped in the direction of ``e_w`` (conditional integration)::

    u = kp_w e_w + ki_w z;   i_cmd = clamp(u, -I_max, I_max)
    z <- z                   if (u > I_max and e_w > 0) or (u < -I_max and e_w < 0)
    z <- z + period e_w      otherwise

Ports (the Drake ``@system`` block)::

                            +-------------------+
    angle_command        -> |                   |
    angle                -> | CascadeController |-> current_command [A]  i_cmd, held (state)
    motor_angular_velocity->|                   |
                            +-------------------+

inputs ``angle_command`` [rad] and ``angle`` [rad] (load side), ``motor_angular_velocity``
[rad/s]. Discrete state ``[z [rad], i_cmd [A]]``, zero initially (so ``i_cmd = 0`` until the
first update at ``t = 0``). No direct feedthrough: the output is the held state.

:func:`continuous_cascade` is the same law without the clamp (and so without anti-windup) as a
continuous Drake ``LinearSystem`` (inputs stacked ``[angle_command, angle,
motor_angular_velocity]``), for linearization.

Idealisations: the current loop behind ``i_cmd`` is not part of this system; no measurement
noise, quantization or computation delay (the sample at ``t_k`` acts at ``t_k``); the clamp is
symmetric.
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.primitives import LinearSystem

from drake_actuators.kernel import component, discrete_outputs, vector_inputs
from drake_actuators.params import check_number, param, parameters, Params
from drake_actuators.scalar import clamp, where

__all__ = ["CascadeGains", "CascadeController", "CascadeController_", "continuous_cascade"]


@parameters
class CascadeGains(Params):
    """Gains of the cascade (load angle in rad, motor speed in rad/s, current in A)."""

    kp_position: float = param("1/s", "> 0", "Load-speed reference per rad of angle error (motor "
                               "speed ref = r_g x it).")
    kp_speed: float = param("A s/rad", "> 0", "Current per rad/s of motor-speed error.")
    # the bound is checked below, with its own message ("finite and >= 0")
    ki_speed: float = param("A/rad", None, "Integral gain of the speed PI, >= 0.")

    def __post_init__(self):
        if not (np.isfinite(self.ki_speed) and self.ki_speed >= 0):
            raise ValueError(f"CascadeGains.ki_speed = {self.ki_speed!r} [A/rad] is not allowed: "
                             "must be finite and >= 0")


@component("CascadeController_", scope=sys.modules[__name__], params=CascadeGains)
def CascadeController_(T):
    class Impl(LeafSystem_[T]):
        """Sampled P-position / PI-speed cascade (see the module docstring).

        ``CascadeController(gains, ratio, current_limit, period)``: ``gains`` a
        :class:`CascadeGains`, ``ratio`` r [-] > 0 (motor speed per load speed),
        ``current_limit`` I_max [A] > 0, ``period`` [s] > 0 (the update's period, first
        update at t = 0).
        """

        def _construct(self, gains: CascadeGains, ratio: float, current_limit: float,
                       period: float, converter=None):
            check_number("CascadeController", "ratio", ratio, "-", positive=True)
            check_number("CascadeController", "current_limit", current_limit, "A", positive=True)
            check_number("CascadeController", "period", period, "s", positive=True)
            self.gains, self.ratio, self.current_limit, self.period = (gains, ratio,
                                                                       current_limit, period)
            self._r, self._q, self._w = vector_inputs(
                self, ["angle_command", "angle", "motor_angular_velocity"])
            self._xd = self.DeclareDiscreteState(BasicVector_[T]([0.0, 0.0]))
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
            discrete_outputs(self, self._xd, {"current_command": 1})

        def _update(self, context, discrete_state):
            g = self.gains
            x = context.get_discrete_state(self._xd)
            z = x.GetAtIndex(0)
            e_w = (self.ratio * g.kp_position * (self._r.Eval(context)[0] - self._q.Eval(context)[0])
                   - self._w.Eval(context)[0])
            u = g.kp_speed * e_w + g.ki_speed * z
            lim = self.current_limit
            u_sat = clamp(u, 0.0 * u - lim, 0.0 * u + lim)
            step = z + self.period * e_w
            # conditional integration: freeze while clamped in the direction of the error
            z_new = where(u > lim, where(e_w > 0, z, step), where(u < -lim, where(e_w < 0, z, step),
                                                                    step))
            out = discrete_state.get_mutable_vector(self._xd)
            out.SetAtIndex(0, z_new)
            out.SetAtIndex(1, u_sat)

    return Impl


CascadeController = CascadeController_[None]


def continuous_cascade(gains: CascadeGains, ratio: float) -> LinearSystem:
    """The cascade law without the clamp as a continuous ``LinearSystem``.

    Inputs ``[angle_command, angle, motor_angular_velocity]``, state ``z``, output ``i_cmd``:
    ``z' = r kp_pos (phi_cmd - phi) - w_m``, ``i_cmd = kp_w (r kp_pos (phi_cmd - phi) - w_m) +
    ki_w z``.
    """
    c = ratio * gains.kp_position
    B = np.array([[c, -c, -1.0]])
    D = gains.kp_speed * B
    return LinearSystem(np.zeros((1, 1)), B, np.array([[gains.ki_speed]]), D)
