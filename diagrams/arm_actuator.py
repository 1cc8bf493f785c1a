"""The plug-in interface between a joint actuator and the arm-collision diagram.

The collision diagram of "Actuators for Improving Robotic Arm Safety While Maintaining
Performance: A Comparison Study" (:mod:`diagrams.arm_safety`) is one horizontal joint (joint 1
with its links and payload, eq. 1), a head model with an optional covering (eqs. 22-27), an
encoder, the desired trajectory, a collision detector with a detection-and-reaction delay, and an
*actuator* with its own controller. Any actuator -- the paper's CEA, SEA, PA, HPEA or a user's own
-- plugs in by implementing :class:`ArmActuator`: ``add_to(builder, ctx)`` adds the actuator's
physical systems and its controller to the builder and returns an :class:`ArmActuatorPorts` that
the collision diagram wires as follows:

================================  ======================================================
port (in ArmActuatorPorts)        connected by the collision diagram to
================================  ======================================================
``torque`` (output, [1] N m)      the joint's ``actuator_torque`` input: the net torque the
                                  actuator applies to joint 1 *after its own friction*
                                  (tau_A1 - tau_F1 of eq. 1; for the CEA, eq. 3's
                                  tau_A1 - R_g1 tau_MF1)
``angle``, ``angular_velocity``   the joint's true state theta_1 [rad], dtheta_1 [rad/s]
(inputs, [1] each)                (for the actuator's physics: spring deflection, chamber
                                  volumes, friction)
``measured_angle`` (input, [1])   the encoder output (quantized, held at the controller's
                                  sample period)
``desired`` (input, [4])          [theta_d, dtheta_d, ddtheta_d, dddtheta_d] of the quintic
                                  reference (rad, rad/s, rad/s^2, rad/s^3)
``reaction`` (input, [1])         0 normal operation, 1 TAO (actuator off), 2 WTA (withdraw
                                  the arm), switched by the detector after the delay; what
                                  each means for this actuator is the actuator's business
                                  (Sec. 5.4 of the paper)
================================  ======================================================

``load_torque`` (optional input, [1] N m) is, when the actuator provides it, connected to the
torque the environment applies to joint 1 (the head's contact torque, +theta): an actuator whose
friction can stick (eq. 21's stuck case) needs the total torque on the joint to hold it there.

``angle`` and ``angular_velocity`` may be ``None`` when the actuator's physics does not need
that quantity (the CEA's friction needs only the velocity, the SEA's spring only the angle).

``inertia`` is the actuator's contribution to I_r1 about joint 1 [kg m^2] (J_1 R_g1^2 for the
CEA, eq. 4; zero for the SEA, PA and HPEA, eq. 7), which the diagram adds to the joint.
``outputs`` names further output ports to export (pressures, motor angle, ...), each exported
from the collision diagram under its key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

__all__ = ["REACTIONS", "ArmContext", "ArmActuatorPorts", "ArmActuator"]

#: Values of the ``reaction`` input (Sec. 5.4): none, turn the actuator off, withdraw the arm.
REACTIONS = {"none": 0, "tao": 1, "wta": 2}


@dataclass(frozen=True)
class ArmContext:
    """What an actuator needs to know about the arm and the controller it is built for.

    ``link_inertia`` is I_1 + m_payload L_1^2 [kg m^2] (eq. 7, without any actuator inertia);
    ``sample_period`` [s], ``bandwidth_hz`` f_bw and ``damping_ratio`` zeta of the systematic
    tuning (Sec. 6.1 item 4); ``seed`` seeds the actuator's own noise sources (pressure sensors);
    ``friction_estimate_factor`` the controllers' friction estimates relative to the plant's
    (0.75 in Sec. 6.2); ``initial_angle`` theta_1(0) [rad] at rest, so the actuator can set its
    own default initial state consistent with it (SEA motor angle R_g1 theta_1(0), chamber
    pressures in equilibrium); ``prefix`` to prepend to the names of the added systems. The
    paper's values are those of :data:`diagrams.cases.arm_safety.ARM_SAFETY`
    (:func:`diagrams.arm_safety.arm_context` makes the context of a set-up).
    """

    link_inertia: float
    initial_angle: float
    sample_period: float
    bandwidth_hz: float
    damping_ratio: float
    friction_estimate_factor: float
    seed: int = 0
    prefix: str = ""


@dataclass
class ArmActuatorPorts:
    torque: object
    angle: object
    angular_velocity: object
    measured_angle: object
    desired: object
    reaction: object
    inertia: float = 0.0
    load_torque: object = None
    outputs: dict = field(default_factory=dict)


class ArmActuator(Protocol):
    """An actuator that can drive joint 1 of the arm-collision diagram."""

    name: str

    def add_to(self, builder, ctx: ArmContext) -> ArmActuatorPorts:
        ...
