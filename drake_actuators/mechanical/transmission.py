"""Ideal rotary-to-linear transmission (gearbox + ball screw) with a constant efficiency.

Kinematics and statics (Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573, Section 2.2, eqs. (3)-(5): the term
``n p / (2 pi)`` maps the motor angle to the nut displacement)::

    r        = n p / (2 pi)                                  [m/rad]
    position = r * angle,   velocity = r * angular_velocity
    torque   = r * force * eta     if force * velocity > 0   (load drives the motor)
             = r * force / eta     otherwise                 (motor drives the load)
    loss_power = force * velocity - torque * angular_velocity  >= 0

``n`` is the gear ratio as output revolutions per input revolution (``n < 1`` is a reduction;
the paper's Table 1 value 0.001 reads this way), ``p`` the ball-screw lead [m/rev] and ``eta`` the
efficiency in (0, 1]. ``force`` is the force acting on the nut from the load side, positive in +x;
``torque`` is the reaction torque the transmission exerts on the motor rotor, positive in +angle
(wire it to :class:`drake_actuators.electrical.dc_motor.DCMotor`'s ``load_torque``). The sign of
the power the load delivers into the nut, ``force * velocity``, picks the efficiency branch
(:func:`drake_actuators.scalar.where`); with ``eta = 1`` the torque is exactly ``r * force``.

Ports (the Drake ``@system`` block)::

                       +-----------------------------+
    angle            ->|                             |-> position    [m]    r angle
    angular_velocity ->| RotaryToLinearTransmission  |-> velocity    [m/s]  r w
    force            ->|                             |-> torque      [N m]  reaction on the motor
                       |                             |-> loss_power  [W]    >= 0
                       +-----------------------------+

No state; every output is direct feedthrough of the inputs it depends on (``position`` of
``angle``, ``velocity`` of ``angular_velocity``, ``torque`` of ``force`` (and of
``angular_velocity`` through the branch when ``eta < 1``)). In a diagram the motion inputs come
from the motor's state outputs and ``force`` from a compliance, so no algebraic loop forms.

Idealisations: massless and rigid (gear, screw and nut inertia and viscous friction are lumped into
the motor with :func:`reflected_inertia` and :func:`reflected_damping`, eqs. (3)-(4)), no backlash,
no stroke limit, constant efficiency (same value both ways).
"""

from __future__ import annotations

import sys
import math
import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import where

__all__ = ["RotaryToLinearParams", "RotaryToLinearTransmission", "RotaryToLinearTransmission_",
           "reflected_inertia", "reflected_damping"]


@parameters
class RotaryToLinearParams(Params):
    """Parameters of :class:`RotaryToLinearTransmission`."""

    gear_ratio: float = param("-", "> 0", "n: output revolutions per input (motor) revolution "
                              "(n < 1 is a reduction).")
    lead: float = param("m/rev", "> 0", "p: ball-screw lead (nut travel per screw revolution).")
    efficiency: float = param("-", "(0, 1]", "eta (default: lossless).", default=1.0)

    @property
    def ratio(self) -> float:
        """r = n p / (2 pi) [m/rad]: nut travel per motor radian."""
        return self.gear_ratio * self.lead / (2.0 * np.pi)


def _check_arg(func, name, value, unit, positive):
    try:
        ok = math.isfinite(value)
    except TypeError:
        ok = False
    bound_ok = ok and (value > 0 if positive else value >= 0)
    if not bound_ok:
        rng = "> 0" if positive else ">= 0"
        raise ValueError(f"{func}: {name} = {value!r} [{unit}] is not allowed: must be finite and {rng}")


def reflected_inertia(rotor_inertia, gear_inertia, screw_inertia, gear_ratio, lead, mass):
    """Total inertia at the motor shaft, eq. (3) of Leal Junior et al. (2016)::

        J_T = Jm + Jg + n^2 Jb + (n p / (2 pi))^2 m

    Parameters
    ----------
    rotor_inertia, gear_inertia, screw_inertia : float
        Jm, Jg, Jb [kg m^2], >= 0 (Jg referred to the motor shaft, Jb on the screw shaft).
    gear_ratio : float
        n [-], > 0 (output rev per input rev).
    lead : float
        p [m/rev], > 0.
    mass : float
        m [kg], >= 0: translating nut / action sub-assembly mass.

    Returns
    -------
    float
        J_T [kg m^2].
    """
    return _reflected("reflected_inertia", "kg m^2", (("rotor_inertia", rotor_inertia),
                      ("gear_inertia", gear_inertia), ("screw_inertia", screw_inertia)),
                      ("mass", mass, "kg"), gear_ratio, lead)


def reflected_damping(rotor_damping, gear_damping, screw_damping, carriage_damping, gear_ratio, lead):
    """Total viscous friction at the motor shaft, eq. (4) of Leal Junior et al. (2016)::

        C_T = Cm + Cg + n^2 Cb + C (n p / (2 pi))^2

    Parameters
    ----------
    rotor_damping, gear_damping, screw_damping : float
        Cm, Cg, Cb [N m s/rad], >= 0 (Cb on the screw shaft).
    carriage_damping : float
        C [N s/m], >= 0: translational viscous friction of the action sub-assembly.
    gear_ratio : float
        n [-], > 0.
    lead : float
        p [m/rev], > 0.

    Returns
    -------
    float
        C_T [N m s/rad].
    """
    return _reflected("reflected_damping", "N m s/rad", (("rotor_damping", rotor_damping),
                      ("gear_damping", gear_damping), ("screw_damping", screw_damping)),
                      ("carriage_damping", carriage_damping, "N s/m"), gear_ratio, lead)


def _reflected(where, unit, rotary, carriage, gear_ratio, lead):
    """Eqs. (3) and (4) share one law: ``X_m + X_g + n^2 X_b + X_c (n p / 2 pi)^2`` of the motor,
    gear and screw values ``rotary`` ((name, value) in ``unit``, >= 0) and the translating
    ``carriage`` (name, value, unit), with n = ``gear_ratio`` > 0 and p = ``lead`` > 0."""
    for name, value in rotary:
        _check_arg(where, name, value, unit, False)
    _check_arg(where, "gear_ratio", gear_ratio, "-", True)
    _check_arg(where, "lead", lead, "m/rev", True)
    _check_arg(where, *carriage, False)
    (_, x_m), (_, x_g), (_, x_b) = rotary
    r = gear_ratio * lead / (2.0 * np.pi)
    return x_m + x_g + gear_ratio ** 2 * x_b + r ** 2 * carriage[1]


@component("RotaryToLinearTransmission_", scope=sys.modules[__name__], params=RotaryToLinearParams)
def RotaryToLinearTransmission_(T):
    class Impl(LeafSystem_[T]):
        """Gearbox + ball screw, ideal kinematics with efficiency; see the module docstring."""

        def _construct(self, params: RotaryToLinearParams, converter=None):
            self._angle, self._w, self._force = vector_inputs(
                self, ["angle", "angular_velocity", "force"])
            self.DeclareVectorOutputPort("position", 1, self._calc_position,
                                         prerequisites_of_calc={self._angle.ticket()})
            self.DeclareVectorOutputPort("velocity", 1, self._calc_velocity,
                                         prerequisites_of_calc={self._w.ticket()})
            # the efficiency branch reads the velocity; a lossless transmission's torque does not
            torque_deps = {self._force.ticket()} if params.efficiency == 1.0 else \
                {self._w.ticket(), self._force.ticket()}
            self.DeclareVectorOutputPort("torque", 1, self._calc_torque,
                                         prerequisites_of_calc=torque_deps)
            self.DeclareVectorOutputPort("loss_power", 1, self._calc_loss,
                                         prerequisites_of_calc={self._w.ticket(), self._force.ticket()})

        @property
        def ratio(self) -> float:
            """r = n p / (2 pi) [m/rad]."""
            return self.params.ratio

        def reaction_torque(self, context):
            """Torque on the motor [N m]: r f eta (load drives) or r f / eta (motor drives)."""
            r = self.params.ratio
            eta = self.params.efficiency
            f = self._force.Eval(context)[0]
            if eta == 1.0:
                return r * f
            w = self._w.Eval(context)[0]
            load_power = f * (r * w)  # power the load delivers into the nut
            return where(load_power > 0, r * f * eta, r * f / eta)

        def _calc_position(self, context, out):
            out.SetAtIndex(0, self.params.ratio * self._angle.Eval(context)[0])

        def _calc_velocity(self, context, out):
            out.SetAtIndex(0, self.params.ratio * self._w.Eval(context)[0])

        def _calc_torque(self, context, out):
            out.SetAtIndex(0, self.reaction_torque(context))

        def _calc_loss(self, context, out):
            w = self._w.Eval(context)[0]
            f = self._force.Eval(context)[0]
            tau = self.reaction_torque(context)
            out.SetAtIndex(0, f * (self.params.ratio * w) - tau * w)

    return Impl


RotaryToLinearTransmission = RotaryToLinearTransmission_[None]
