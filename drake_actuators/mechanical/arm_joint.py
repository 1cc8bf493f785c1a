"""Joint 1 of a horizontal robot arm with its links and payload: one rigid rotary inertia.

From "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study", eqs. (1), (4), (7)::

    I_r1 theta_1'' = actuator_torque + contact_torque          (eq. 1)
    I_r1 = I_1 + m_payload L_1^2 + actuator_inertia              (eq. 7; eq. 4 with J_1 R_g1^2)

``actuator_torque`` is the actuator's net torque on the joint *after* its own friction
(``tau_A1 - tau_F1`` of eq. 1; ``R_g1 (tau_M1 - tau_MF1)`` for the CEA, eq. 3);
``contact_torque`` is the torque the environment applies along +theta (``-tau_CT1`` of eq. 1;
for the head of eq. 23 it is ``-L_1 F_contact``). The arm moves in a horizontal plane (no gravity).
The end effector (EE) is at ``x = L_1 cos(theta_1)`` (Sec. 4.1, ``x_robot``) on the head's side
of the base (``theta_1 >= 0``; the head sits at ``theta_1 ~ 1.49 rad``). The contact of eq. (23)
is along x only, and ``L_1 cos`` returns to the head's x at ``-theta_1``, on the far side of the
base, where the EE cannot reach the head: a withdrawing arm without joint limits swings there (the
PA under WTA reaches -1.5 rad 0.9 s after the impact, measured) and the 1-D contact would register
a second "impact" (137 kN in that run). So for ``theta_1 < 0`` the output is mirrored,
``x = L_1 (2 - cos(theta_1)) >= L_1`` (continuous with its slope at 0), which never meets the head.

Ports::

                      +----------+
    actuator_torque ->|          |-> angle                    [rad]    theta_1, state
    contact_torque  ->| ArmJoint |-> angular_velocity         [rad/s]  theta_1', state
                      |          |-> end_effector_position    [m]      L_1 cos(theta_1) (theta >= 0)
                      |          |-> end_effector_velocity    [m/s]    its time derivative
                      |          |-> stored_energy            [J]      I_r1 theta_1'^2 / 2
                      |          |-> state (2)                [rad, rad/s]  (C++ state port)
                      +----------+

State ``[theta_1, theta_1']`` (default ``[initial_angle, 0]``); no output has direct feedthrough.
Power balance: ``(actuator_torque + contact_torque) theta_1' = d/dt stored_energy``.
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import (component, law_outputs, scalar_output, state_outputs,
                                    vector_inputs)
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import cos, sin, where

__all__ = ["ArmJointParams", "ArmJoint", "ArmJoint_"]


@parameters
class ArmJointParams(Params):
    """Parameters of :class:`ArmJoint`."""

    link_inertia: float = param("kg m^2", "> 0", "I_1: all links (and other joints) about joint 1.")
    payload_mass: float = param("kg", ">= 0", "m_payload, at the EE.")
    length: float = param("m", "> 0", "L_1: joint 1 to EE.")
    actuator_inertia: float = param("kg m^2", ">= 0", "The actuator's share of I_r1 (J_1 R_g1^2 "
                                    "for the CEA, eq. 4; default 0: none).", default=0.0)
    initial_angle: float = param("rad", None, "theta_1(0) (default 0; the paper's start of the "
                                 "trajectory of Sec. 6.1 is in :mod:`diagrams.cases.arm_safety`).",
                                 default=0.0)

    @property
    def arm_inertia(self) -> float:
        """I_1 + m_payload L_1^2 [kg m^2] (eq. 7)."""
        return self.link_inertia + self.payload_mass * self.length ** 2

    @property
    def total_inertia(self) -> float:
        """I_r1 [kg m^2] (eq. 4 / 7)."""
        return self.arm_inertia + self.actuator_inertia


# the paper's joint 1 (UR5 with a 3 kg payload, Sec. 6.1 item 1) is
# :data:`diagrams.cases.arm_safety.JOINT1`


@component("ArmJoint_", scope=sys.modules[__name__], params=ArmJointParams)
def ArmJoint_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ArmJointParams, converter=None):
            self._inv_inertia = 1.0 / params.total_inertia
            self._ta, self._tc = vector_inputs(self, ["actuator_torque", "contact_torque"])
            xc = self.DeclareContinuousState(BasicVector_[T]([params.initial_angle, 0.0]), 1, 1, 0)
            state_outputs(self, ["angle", "angular_velocity"])
            # one callback each (not one law): end_effector_position is read every step
            for name, calc in [("end_effector_position", self._calc_x),
                               ("end_effector_velocity", self._calc_v),
                               ("stored_energy", self._calc_e)]:
                self.DeclareVectorOutputPort(name, 1, calc,
                                             prerequisites_of_calc={self.all_state_ticket()})
            # [angle, angular_velocity] without a Python callback (C++ state port), for
            # diagrams that split it with a Demultiplexer on their continuous path
            self.DeclareStateOutputPort("state", xc)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector()
            tau = self._ta.Eval(context)[0] + self._tc.Eval(context)[0]
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, x.GetAtIndex(1))
            d.SetAtIndex(1, tau * self._inv_inertia)

        def _calc_x(self, context, out):
            q = context.get_continuous_state_vector().GetAtIndex(0)
            c = cos(q)
            out.SetAtIndex(0, self.params.length * where(q >= 0.0, c, 2.0 - c))

        def _calc_v(self, context, out):
            x = context.get_continuous_state_vector()
            q, w = x.GetAtIndex(0), x.GetAtIndex(1)
            s = sin(q)
            out.SetAtIndex(0, self.params.length * where(q >= 0.0, -s, s) * w)

        def _calc_e(self, context, out):
            w = context.get_continuous_state_vector().GetAtIndex(1)
            out.SetAtIndex(0, 0.5 * self.params.total_inertia * w * w)

    return Impl


ArmJoint = ArmJoint_[None]


@component("ContactLever_", scope=sys.modules[__name__])
def ContactLever_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, length: float, converter=None):
            if not (float(length) > 0 and np.isfinite(length)):
                raise ValueError(f"ContactLever: length = {length!r} [m] is not allowed: must "
                                 "be > 0")
            self.length = float(length)
            self._f, self._q = vector_inputs(self, ["force", "angle"])
            self.DeclareVectorOutputPort("torque", 1, self._calc)

        def _calc(self, context, out):
            out.SetAtIndex(0, -self.length * sin(self._q.Eval(context)[0])
                           * self._f.Eval(context)[0])

    return Impl


ContactLever = ContactLever_[None]
ContactLever.__doc__ = """The exact torque about joint 1 of a contact force along +x at the end effector.

A force F along +x at the EE, at (L cos theta, L sin theta), gives the torque
``-L sin(theta) F`` about the vertical joint axis (r x F); eq. (23) of "Actuators for Improving
Robotic Arm Safety While Maintaining Performance: A Comparison Study" approximates it by ``-L F``
(``sin(theta) ~ 1`` near the head, 0.35 % off at the contact angle of Sec. 6.1). This is the
torque a MultibodyPlant arm computes from the same force.

Ports: inputs ``force`` [N], ``angle`` [rad]; output ``torque`` [N m] (direct feedthrough).
"""

__all__ += ["ContactLever", "ContactLever_"]


# --------------------------------------------------------------------------- drivetrains
from drake_actuators.mechanical.friction import stick_slip_friction  # noqa: E402

__all__ += ["GearedMotorParams", "CEADrive", "CEADrive_", "SEADrive",
            "SEADrive_"]


@parameters(kw_only=True)
class GearedMotorParams(Params):
    """Motor + transmission of joint 1 (CEA and SEA, Sec. 6.1 item 2); keyword arguments only."""

    # unit "" (none in the messages, as before): the units are in the docs
    gear_ratio: float = param("", "> 0", "R_g1 [-].")
    motor_inertia: float = param("", "> 0", "J_1 [kg m^2] (the arm-safety paper omits it; see "
                                 "``diagrams.cases.arm_safety.ASSUMPTIONS``).")
    torque_limit: float = param("", "> 0", "tau_max1 [N m] (applied by the controller).")
    spring_stiffness: float | None = param("", "> 0", "K_s1 [N m/rad] (SEA only, eq. 8; default "
                                           "None: a rigid drive, the CEA's).", default=None)
    # the friction of eq. (5), on the motor shaft
    coulomb: float = param("", ">= 0", "tau_C1 [N m], motor side (also the static level, eq. 5).")
    viscous: float = param("", ">= 0", "C_v1 [N m s/rad], motor side.")
    stick_velocity: float = param("", "> 0", "[rad/s] motor-velocity stick band of the Karnopp "
                                  "implementation of eq. (5).")

    @property
    def reflected_inertia(self) -> float:
        """J_1 R_g1^2 [kg m^2] (eq. 4)."""
        return self.motor_inertia * self.gear_ratio ** 2


# the paper's motor values (Sec. 6.1 item 2, J_1 assumed) are
# :data:`diagrams.cases.arm_safety.JOINT1_MOTOR`


@component("CEADrive_", scope=sys.modules[__name__], params=GearedMotorParams)
def CEADrive_(T):
    class Impl(LeafSystem_[T]):
        """Rigid motor + harmonic drive of the CEA (eqs. 2, 3, 5); its inertia J_1 R^2 is lumped
        into the joint (eq. 4, :class:`ArmJoint` ``actuator_inertia``).

        ``torque = R (tau_M1 - tau_MF1)``, ``tau_MF1 = stick_slip_friction(R w, tau_M1 +
        tau_L/R, tau_C1, tau_C1, C_v1, band)``: eq. (5) with the driving torque on the motor
        shaft. As printed, eq. (5) names ``tau_M1``, which is the whole driving torque in free
        motion; a joint pressed against a head also carries the contact torque ``tau_L``
        (reflected ``tau_L/R``). The optional ``load_torque`` input (the other torques on joint
        1 in its positive direction; unconnected 0, the literal eq. 5) lets the stuck case hold
        the joint against them, as :class:`SEADrive` (spring torque) and the pneumatic
        actuator's seal friction (eq. 21) do. Without it a motor pressed against a head with
        ``|tau_M1| > tau_C1`` can never stick (the held torque is clamped at ``tau_C1`` against
        the motor alone): the joint chatters through the stick band with the friction flipping
        sign, the sliding mode of the Filippov solution done by many short integrator steps.

        Ports::

            motor_torque     ->|          |-> torque           [N m]  on joint 1
            angular_velocity ->| CEADrive |-> friction_torque  [N m]  tau_MF1 (motor side)
            load_torque      ->|          |-> loss_power       [W]    tau_MF1 R w (>= 0)
             (optional, 0)

        No state; all outputs have direct feedthrough.
        """

        def _construct(self, params: GearedMotorParams, converter=None):
            self._tm, self._w, self._tl = vector_inputs(
                self, ["motor_torque", "angular_velocity", "load_torque"])
            law_outputs(self, self._law, ["torque", "friction_torque", "loss_power"], depends=None)

        def _friction(self, context, tm):
            p = self.params
            drive = tm
            if self._tl.HasValue(context):
                drive = tm + self._tl.Eval(context)[0] / p.gear_ratio
            return stick_slip_friction(p.gear_ratio * self._w.Eval(context)[0], drive,
                                       p.coulomb, p.coulomb, p.viscous, p.stick_velocity)

        def friction(self, context):
            return self._friction(context, self._tm.Eval(context)[0])

        def _law(self, context):
            """Every output reads the friction once (as each did before the law)."""
            p = self.params
            tm = self._tm.Eval(context)[0]
            f = self._friction(context, tm)
            return dict(torque=p.gear_ratio * (tm - f), friction_torque=f,
                        loss_power=f * p.gear_ratio * self._w.Eval(context)[0])

    return Impl


CEADrive = CEADrive_[None]


@component("SEADrive_", scope=sys.modules[__name__], params=GearedMotorParams)
def SEADrive_(T):
    class Impl(LeafSystem_[T]):
        """Motor + transmission + torsional spring of the SEA (eqs. 8, 9, 5).

        ``tau_A1 = K_s (theta_M/R - theta_1)`` (eq. 8) and
        ``J_1 theta_M'' = tau_M1 - tau_MF1 - tau_A1/R`` (eq. 9); the friction of eq. (5) holds the
        motor against its *net* non-friction torque ``tau_M1 - tau_A1/R`` (assumed: the printed
        eq. 5 names tau_M1, which for an elastically loaded motor would let a stuck motor be
        accelerated by the spring).

        Ports::

            motor_torque ->|          |-> torque           [N m]  tau_A1 on joint 1
            angle        ->| SEADrive |-> motor_angle      [rad]  theta_M, state
                           |          |-> motor_velocity   [rad/s] state
                           |          |-> friction_torque  [N m]  tau_MF1
                           |          |-> stored_energy    [J]    J w_M^2/2 + K_s defl^2/2
                           +----------+

        State ``[theta_M, w_M]``, default ``[R theta_1(0), 0]``; ``torque`` has direct
        feedthrough from ``angle`` only.
        """

        def _construct(self, params: GearedMotorParams, initial_angle: float,
                       converter=None):
            if params.spring_stiffness is None:
                raise ValueError("SEADrive: params.spring_stiffness = None [N m/rad] is not "
                                 "allowed: the SEA needs its spring K_s1 > 0")
            self.initial_angle = initial_angle
            self._tm, self._q = vector_inputs(self, ["motor_torque", "angle"])
            self.DeclareContinuousState(
                BasicVector_[T]([params.gear_ratio * initial_angle, 0.0]), 1, 1, 0)
            # the spring law is cheap; the friction (its own port) is not
            law_outputs(self, self._spring_law, ["torque"], depends=None)
            state_outputs(self, ["motor_angle", "motor_velocity"])
            self.DeclareVectorOutputPort("friction_torque", 1, scalar_output(self.friction))
            law_outputs(self, self._spring_law, ["stored_energy"], depends=None)

        def _spring(self, context):
            p = self.params
            qm = context.get_continuous_state_vector().GetAtIndex(0)
            return p.spring_stiffness * (qm / p.gear_ratio - self._q.Eval(context)[0])

        def friction(self, context, tau_a=None):
            p = self.params
            tau_a = self._spring(context) if tau_a is None else tau_a
            wm = context.get_continuous_state_vector().GetAtIndex(1)
            return stick_slip_friction(wm, self._tm.Eval(context)[0] - tau_a / p.gear_ratio,
                                       p.coulomb, p.coulomb, p.viscous, p.stick_velocity)

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self.params
            x = context.get_continuous_state_vector()
            tau_a = self._spring(context)
            f = self.friction(context, tau_a)
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, x.GetAtIndex(1))
            d.SetAtIndex(1, (self._tm.Eval(context)[0] - f - tau_a / p.gear_ratio)
                         / p.motor_inertia)

        def _spring_law(self, context):
            p = self.params
            wm = context.get_continuous_state_vector().GetAtIndex(1)
            ta = self._spring(context)
            return dict(torque=ta, stored_energy=0.5 * p.motor_inertia * wm * wm
                        + 0.5 * ta * ta / p.spring_stiffness)

    return Impl


SEADrive = SEADrive_[None]
