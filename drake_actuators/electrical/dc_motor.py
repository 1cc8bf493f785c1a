"""Permanent-magnet DC motor: armature circuit (R, L, back-EMF) coupled to a rotor inertia.

Governing equations (Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573, Section 2.2, eqs. (1)-(2))::

    L di/dt + R i + Kb w = V                                  (1)
    J dw/dt + C w       = Kt i + tau_load                     (2)
    d(angle)/dt         = w

``J`` and ``C`` are the *total* inertia and viscous friction seen at the motor shaft (eqs. (3)-(4):
rotor, gearbox, ball screw and the reflected nut/carriage, see
:func:`drake_actuators.mechanical.transmission.reflected_inertia` and
:func:`~drake_actuators.mechanical.transmission.reflected_damping`). ``tau_load`` is any external
torque on the rotor, e.g. the reaction of an ideal transmission; it is positive in the +angle
direction (the paper's eq. (2) has no load term: its load acts through the spring force ``f`` of
eqs. (5)-(6)).

Ports (the Drake ``@system`` block)::

                  +-----------+
    voltage     ->|           |-> angle             [rad]    state
    load_torque ->|  DCMotor  |-> angular_velocity  [rad/s]  state
                  |           |-> current           [A]      state
                  |           |-> torque            [N m]    Kt i (electromagnetic), state only
                  |           |-> electrical_power  [W]      V i, feedthrough from voltage
                  |           |-> stored_energy     [J]      J w^2/2 + L i^2/2, state only
                  |           |-> loss_power        [W]      R i^2 + C w^2, state only
                  +-----------+

State: ``[angle, angular_velocity, current]`` (continuous). Inputs: ``voltage`` [V] (armature),
``load_torque`` [N m]. Power balance::

    V i + tau_load w = d/dt(stored_energy) + loss_power + (Kb - Kt) i w

The last term vanishes for a physically consistent motor (Kt = Kb in SI units). Table 1 of the
paper has Kt / Kb = 0.1470 / 0.1469 (0.07 % apart), so with those values the model converts
slightly more mechanical power than it takes from the back-EMF; ``loss_power`` does not include
this (sign-indefinite) term.

Idealisations: linear magnetics, no brush drop, no cogging, no Coulomb friction, no current or
voltage limits (those belong to the drive); a brushless motor with an ideal commutating drive is
represented by its equivalent DC (per-phase-pair) constants.
"""

from __future__ import annotations

import sys

from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import (component, continuous_state, law_outputs, scalar_output,
                                    state_outputs, vector_inputs)
from drake_actuators.params import param, parameters, Params

__all__ = ["DCMotorParams", "DCMotor", "DCMotor_"]


@parameters
class DCMotorParams(Params):
    """Parameters of :class:`DCMotor`."""

    armature_inductance: float = param("H", "> 0", "L.")
    armature_resistance: float = param("Ohm", "> 0", "R.")
    back_emf_constant: float = param("V s/rad", "> 0", "Kb.")
    torque_constant: float = param("N m/A", "> 0", "Kt.")
    rotor_inertia: float = param("kg m^2", "> 0", "J: the total inertia J_T of eq. (3) when the "
                                 "transmission and nut/carriage inertia are lumped into the rotor.")
    viscous_friction: float = param("N m s/rad", ">= 0", "C: the total rotary viscous "
                                    "coefficient C_T of eq. (4).", default=0.0)

    @property
    def electrical_time_constant(self) -> float:
        """L / R [s]."""
        return self.armature_inductance / self.armature_resistance

    @property
    def mechanical_time_constant(self) -> float:
        """J R / (Kt Kb + R C) [s] (the L -> 0 speed time constant)."""
        return (self.rotor_inertia * self.armature_resistance
                / (self.torque_constant * self.back_emf_constant
                   + self.armature_resistance * self.viscous_friction))


@component("DCMotor_", scope=sys.modules[__name__], params=DCMotorParams)
def DCMotor_(T):
    class Impl(LeafSystem_[T]):
        """DC motor, eqs. (1)-(2) of Leal Junior et al. (2016); see the module docstring."""

        def _construct(self, params: DCMotorParams, converter=None):
            self.DeclareContinuousState(3)  # [angle, angular_velocity, current]
            self._voltage, self._load = vector_inputs(self, ["voltage", "load_torque"])
            state_outputs(self, ["angle", "angular_velocity", "current"])
            law_outputs(self, self._law, ["torque"])
            self.DeclareVectorOutputPort(
                "electrical_power", 1, scalar_output(self._electrical_power),
                prerequisites_of_calc={self.all_state_ticket(), self._voltage.ticket()})
            law_outputs(self, self._law, ["stored_energy", "loss_power"])

        def _x(self, context):
            return continuous_state(context)

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self.params
            _, w, i = self._x(context)
            v = self._voltage.Eval(context)[0]
            tl = self._load.Eval(context)[0]
            out = derivatives.get_mutable_vector()
            out.SetAtIndex(0, w)
            out.SetAtIndex(1, (p.torque_constant * i + tl - p.viscous_friction * w) / p.rotor_inertia)
            out.SetAtIndex(2, (v - p.armature_resistance * i - p.back_emf_constant * w)
                           / p.armature_inductance)

        def _law(self, context):
            """The outputs that depend on the state only: torque Kt i, stored energy
            J w^2/2 + L i^2/2 and loss R i^2 + C w^2."""
            p = self.params
            _, w, i = self._x(context)
            return {"torque": p.torque_constant * i,
                    "stored_energy": 0.5 * p.rotor_inertia * w * w
                    + 0.5 * p.armature_inductance * i * i,
                    "loss_power": p.armature_resistance * i * i + p.viscous_friction * w * w}

        def _electrical_power(self, context):
            return self._voltage.Eval(context)[0] * self._x(context)[2]

        def steady_state(self, voltage, load_torque=0.0):
            """Closed-form equilibrium ``(angular_velocity [rad/s], current [A])``.

            Setting di/dt = dw/dt = 0 in eqs. (1)-(2)::

                w = (Kt V + R tau_load) / (Kt Kb + R C)
                i = (C V - Kb tau_load) / (Kt Kb + R C)

            No load (tau_load = 0): ``w0 = Kt V / (Kt Kb + R C)`` (``V / Kb`` when C = 0).
            Stall (tau_load = -Kt V / R): ``w = 0`` and ``i = V / R``.
            """
            p = self.params
            den = (p.torque_constant * p.back_emf_constant
                   + p.armature_resistance * p.viscous_friction)
            w = (p.torque_constant * voltage + p.armature_resistance * load_torque) / den
            i = (p.viscous_friction * voltage - p.back_emf_constant * load_torque) / den
            return w, i

    return Impl


DCMotor = DCMotor_[None]
