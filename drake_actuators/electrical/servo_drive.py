"""Velocity-controlled servo motor driving a ball screw through a timing belt (the PREHydrA input).

The input stage of "Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA,
for Gait Restoration Exoskeleton Technology" (Sec. IV, Fig. 5 block "M"; Sec. V, Table II items
1-9): a Kollmorgen S20260 drive and AKM22C servomotor (0.84 N m continuous), an 80-tooth pulley
on the motor, a 40-tooth pulley on a 5 mm-lead ball screw, the input-cylinder piston rigidly on
the nut. "The electric motor plus ball screw (M) used an internal feedback controller to control
the velocity of the motor and input cylinder piston, v_in" (Sec. IV): the force controller's
output ``u_v`` is that velocity command. The paper gives neither the drive's loop form nor its
bandwidth; the form below and its bandwidth are assumptions (:data:`diagrams.cases.prehydra.PREHYDRA_SERVO_DRIVE`).

Kinematics (everything in input-piston coordinates, ``x`` [m], +x pushes fluid into the hose)::

    r_t = n_belt * lead / (2 pi)            [m/rad]   n_belt = 80/40 = 2 screw rev per motor rev
    x   = r_t * theta_m,   v = r_t * w_m
    M   = (J_rotor + J_drivetrain) / r_t^2 + m_piston           reflected mass [kg]

Drive velocity loop (PI on the motor velocity, torque-limited, conditional-integration
anti-windup; the current loop is taken as ideal, i.e. much faster)::

    v_ref = clamp(u_v, -v_max, v_max),            v_max = w_max r_t
    e     = v_ref - v
    F_pi  = M w_c (e + (w_c / 4) z)                PI, zero at w_c / 4
    F_m   = clamp(F_pi, -F_max, F_max),           F_max = tau_peak / r_t
    dz/dt = 0 if (F_pi > F_max and e > 0) or (F_pi < -F_max and e < 0), else e
    M dv/dt = F_m + force,     dx/dt = v

On a pure inertia (``force = 0``) and unsaturated, the closed loop is
``v / v_ref = (w_c s + w_c^2/4) / (s + w_c/2)^2`` (critically damped; the loop gain
``w_c (s + w_c/4) / s^2`` crosses 1 at about ``w_c = 2 pi f_v``, ``f_v = velocity_bandwidth``). An external force step is rejected with zero steady-state error
(integral action): the velocity loop "compensates the effect of a changing stiffness" (Sec. IV-A).

Ports (the Drake ``@system`` block)::

                       +------------+
    velocity_command ->|            |-> position                [m]     x, state
    force            ->| ServoDrive |-> velocity                [m/s]   v, state
                       |            |-> motor_angle             [rad]   x / r_t, state
                       |            |-> motor_angular_velocity  [rad/s] v / r_t, state
                       |            |-> motor_torque            [N m]   F_m r_t (feedthrough
                       |            |                                   from velocity_command)
                       |            |-> motor_power             [W]     F_m v (shaft power)
                       |            |-> stored_energy           [J]     M v^2 / 2, state
                       +------------+

``force`` [N] is the external force on the piston in +x (the fluid pushes back: ``-A (p - p_atm)``
plus seal friction). State ``[x, v, z]``. Power balance (exact)::

    motor_power + force v = d/dt(stored_energy)

Idealisations: rigid belt, screw and coupling (their compliance is far stiffer than the fluid
column), lossless screw (efficiency 1), ideal current loop (torque = command within the peak
torque), continuous-time velocity loop (the drive runs it at tens of kHz).
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import (component, continuous_state, law_outputs, state_outputs,
                                    vector_inputs)
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, where

_MODULE_DOC = __doc__

__all__ = ["ServoDriveParams", "ServoDrive", "ServoDrive_"]


@parameters
class ServoDriveParams(Params):
    """Parameters of :class:`ServoDrive`."""

    rotor_inertia: float = param("kg m^2", "> 0", "J_rotor.")
    drivetrain_inertia: float = param("kg m^2", ">= 0", "J_drivetrain: pulleys, coupling and screw "
                                      "reflected to the motor shaft.")
    peak_torque: float = param("N m", "> 0", "tau_peak: torque limit of the drive.")
    max_speed: float = param("rad/s", "> 0", "w_max: motor speed limit (the velocity command is "
                             "clamped to it).")
    belt_ratio: float = param("-", "> 0", "n_belt: screw revolutions per motor revolution "
                              "(80/40 = 2).")
    lead: float = param("m/rev", "> 0", "Ball-screw lead.")
    piston_mass: float = param("kg", ">= 0", "m_piston: nut, rod and input piston.")
    velocity_bandwidth: float = param("Hz", "> 0", "f_v: crossover of the drive's velocity loop "
                                      "(``w_c = 2 pi f_v``).")
    initial_position: float = param("m", None, "x(0).", default=0.0)

    @property
    def ratio(self) -> float:
        """r_t [m/rad]: piston travel per motor radian."""
        return self.belt_ratio * self.lead / (2.0 * np.pi)

    @property
    def reflected_mass(self) -> float:
        """M [kg]: the drive train's inertia seen at the input piston."""
        return (self.rotor_inertia + self.drivetrain_inertia) / self.ratio ** 2 + self.piston_mass

    @property
    def max_force(self) -> float:
        """F_max = tau_peak / r_t [N]."""
        return self.peak_torque / self.ratio

    @property
    def max_velocity(self) -> float:
        """v_max = w_max r_t [m/s]."""
        return self.max_speed * self.ratio

    @property
    def loop_frequency(self) -> float:
        """w_c = 2 pi f_v [rad/s]."""
        return 2.0 * np.pi * self.velocity_bandwidth


@component("ServoDrive_", scope=sys.modules[__name__], params=ServoDriveParams)
def ServoDrive_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ServoDriveParams, converter=None):
            self._M = params.reflected_mass
            self._wc = params.loop_frequency
            self._r = params.ratio
            self.DeclareContinuousState(BasicVector_[T]([params.initial_position, 0.0, 0.0]))
            self._u, self._f = vector_inputs(self, ["velocity_command", "force"])
            state_outputs(self, ["position", "velocity"])
            law_outputs(self, self._motion, ["motor_angle", "motor_angular_velocity"])
            law_outputs(self, self._drive, ["motor_torque", "motor_power"], depends=None)
            law_outputs(self, self._motion, ["stored_energy"])

        def _x(self, context):
            return continuous_state(context)

        def law(self, context):
            """dict: ``error`` e, ``force_pi`` F_pi, ``force`` F_m [N], ``integrate`` dz/dt."""
            P = self.params
            _, v, z = self._x(context)
            u = self._u.Eval(context)[0]
            vmax = P.max_velocity
            e = clamp(u, -vmax + 0 * u, vmax + 0 * u) - v
            f_pi = self._M * self._wc * (e + 0.25 * self._wc * z)
            fmax = P.max_force
            f = clamp(f_pi, -fmax + 0 * f_pi, fmax + 0 * f_pi)
            zero = 0.0 * e
            dz = where(f_pi > fmax, where(e > 0, zero, e), where(f_pi < -fmax, where(e < 0, zero, e), e))
            return dict(error=e, force_pi=f_pi, force=f, integrate=dz)

        def _motion(self, context):
            """The outputs that depend on the state only: motor angle x / r_t, motor angular
            velocity v / r_t and stored energy M v^2 / 2."""
            x, v, _ = self._x(context)
            return dict(motor_angle=x / self._r, motor_angular_velocity=v / self._r,
                        stored_energy=0.5 * self._M * v ** 2)

        def _drive(self, context):
            """The outputs that read the command: motor torque F_m r_t and power F_m v."""
            f = self.law(context)["force"]
            return dict(motor_torque=f * self._r, motor_power=f * self._x(context)[1])

        def DoCalcTimeDerivatives(self, context, derivatives):
            _, v, _ = self._x(context)
            law = self.law(context)
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, v)
            d.SetAtIndex(1, (law["force"] + self._f.Eval(context)[0]) / self._M)
            d.SetAtIndex(2, law["integrate"])

    Impl.__doc__ = _MODULE_DOC
    return Impl


ServoDrive = ServoDrive_[None]
