"""Rotational compliance and inertia: torsional spring-damper and rotary inertia.

Both are the rotational instances of the shared domain-generic models (Modelica's
``PartialCompliant`` idea, ``drake_actuators/mechanical/_two_ended.py``); their translational twins
are :class:`~drake_actuators.mechanical.spring_damper.SpringDamper` and
:class:`~drake_actuators.mechanical.mass.Mass`.

TorsionalSpringDamper
---------------------
Governing law (the series compliance of Calanca et al., "Introducing Series Elastic Links for
Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters, eq. (2)
``tau_s = k (theta - q)``, with a viscous term added)::

    tau = k (th_b - th_a - phi0) + c (w_b - w_a)        acts on flange a, -tau on flange b

``tau`` is positive when flange b is ahead of a by more than the free offset ``phi0``.
**Mapping to eq. (2)** (Fig. 1): with flange a = the motor (``theta``) and flange b = the link
(``q``), the spring torque of the paper is ``tau_s = k (theta - q) = -tau = torque_b``, the torque the
spring applies to the link (and ``torque = -tau_s`` is its reaction on the motor, eq. (1)
``J_m theta'' = tau_m - tau_s``).

Ports::

                         +-----------------------+
    angle_a            ->|                       |-> torque         [N m]   tau, on a
    angular_velocity_a ->| TorsionalSpringDamper |-> torque_b       [N m]   -tau, on b (= tau_s)
    angle_b            ->|                       |-> deflection     [rad]   th_b - th_a - phi0
    angular_velocity_b ->|                       |-> stored_energy  [J]     k (th_b - th_a - phi0)^2/2
                         |                       |-> loss_power     [W]     c (w_b - w_a)^2
                         +-----------------------+

All outputs have direct feedthrough (no state). Idealisations: massless, linear, no deflection
limit. The method ``tension(context)`` returns ``tau``.

RotaryInertia
-------------
Governing equation (eq. (1)/(15) of the same paper, ``J_m theta'' + d_m theta' = tau_m - tau_s``,
and eq. (4) for the SEA link, with an optional ground spring)::

    J w' = torque - d w - kg (th - th0),     th' = w

Ports::

              +---------------+
    torque  ->|               |-> angle             [rad]    th, state
              | RotaryInertia |-> angular_velocity  [rad/s]  w, state
              |               |-> stored_energy     [J]      J w^2/2 + kg (th - th0)^2/2
              |               |-> loss_power        [W]      d w^2
              +---------------+

State ``[angle, angular_velocity]``; no output has direct feedthrough. Power balance:
``torque w = d/dt(stored_energy) + loss_power``.

Idealisations: rigid body, linear viscous friction to ground, linear ground spring, no gravity
(add it as a torque).
"""

from __future__ import annotations

import sys
from drake_actuators.mechanical._two_ended import ROTATIONAL, define_inertia, define_spring_damper
from drake_actuators.params import param, parameters, Params

__all__ = ["TorsionalSpringDamperParams", "TorsionalSpringDamper", "TorsionalSpringDamper_",
           "RotaryInertiaParams", "RotaryInertia", "RotaryInertia_"]


@parameters
class TorsionalSpringDamperParams(Params):
    """Parameters of :class:`TorsionalSpringDamper`."""

    stiffness: float = param("N m/rad", "> 0", "k.")
    damping: float = param("N m s/rad", ">= 0", "c.", default=0.0)
    free_offset: float = param("rad", None, "phi0: the value of ``th_b - th_a`` at which the "
                               "spring is unloaded.", default=0.0)


@parameters
class RotaryInertiaParams(Params):
    """Parameters of :class:`RotaryInertia`."""

    inertia: float = param("kg m^2", "> 0", "J.")
    viscous_damping: float = param("N m s/rad", ">= 0", "d: viscous friction to ground (d_m of "
                                   "eq. (15)).", default=0.0)
    ground_stiffness: float = param("N m/rad", ">= 0", "kg.", default=0.0)
    ground_angle: float = param("rad", None, "th0: angle at which the ground spring is unloaded.",
                                default=0.0)


_THIS = sys.modules[__name__]

#: ``TorsionalSpringDamper_[T]`` (see the module docstring).
TorsionalSpringDamper_ = define_spring_damper(
    "TorsionalSpringDamper_", TorsionalSpringDamperParams, ROTATIONAL, scope=_THIS)
TorsionalSpringDamper = TorsionalSpringDamper_[None]

#: ``RotaryInertia_[T]`` (see the module docstring).
RotaryInertia_ = define_inertia(
    "RotaryInertia_", RotaryInertiaParams, ROTATIONAL, scope=_THIS, inertia_field="inertia",
    damping_field="viscous_damping", stiffness_field="ground_stiffness",
    offset_field="ground_angle", ground_output=None)
RotaryInertia = RotaryInertia_[None]
