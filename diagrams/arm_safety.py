"""Robot-arm collision-safety diagram: joint 1 + actuator + controller + head (+ covering).

Follows "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study" (Fig. 1 structure; Secs. 3-6). One horizontal joint (eqs. 1, 4, 7) carries the links and
a payload; its end effector (EE) at ``x = L_1 cos(theta_1)`` runs into a human head
(constrained, eqs. 22-23, or unconstrained, eq. 27) through an optional foam covering
(eqs. 24-26). The actuator plugs in through :class:`diagrams.arm_actuator.ArmActuator`
(:class:`CEAActuator`, :class:`SEAActuator` here; ``"pa"``/``"hpea"`` from
``diagrams.arm_pneumatic``). The joint angle goes through the 80,000 counts/rev encoder
(Sec. 6.2); the quintic reference of Sec. 6.1 feeds the controllers; a collision detector
switches the reaction (none/TAO/WTA, Sec. 5.4) a delay DRD after the first contact.

Diagram (systems that have Python callbacks on the continuous path: the joint, the head and the
actuator's drive; the controllers, the encoder, the reference and the detector only run at the
1 kHz samples)::

    reference -> desired -+
    encoder(angle) -------+-> [actuator: controller (1 kHz) -> drive] -> torque -> joint
    detector(force) -> reaction -+                                                  |
    head(EE position) -> force -> Gain(-L_1) -> contact_torque ---------------------+

Exported outputs: ``angle``, ``angular_velocity``, ``end_effector_position``,
``measured_angle``, ``desired`` (4), ``contact_force`` [N], ``actuator_torque`` [N m],
``reaction``, plus the actuator's own ``outputs`` (e.g. ``motor_torque``,
``friction_torque``, ``friction_estimate``) and, for the unconstrained head,
``head_position``.

The head is placed so that, on the reference trajectory, the first contact (covering surface,
or the head itself without covering) happens at ``params.contact_time`` (the paper's case: 2.05 s,
i.e. after the demanding first 2 s, while the EE moves at the constant 0.25 m/s; assumed, the
paper says only "such that the collision happened after 2 s").

The paper's values, and those it omits (:data:`~diagrams.cases.arm_safety.ASSUMPTIONS`), are in
its case module :mod:`diagrams.cases.arm_safety` (:data:`~diagrams.cases.arm_safety.ARM_SAFETY`);
the reproduction report gives the headline MIFs' sensitivity to each. This module builds the
diagram only; the runner and its metrics (MIF, RMSE) are ``analysis.arm_collision``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Gain, Multiplexer, VectorLogSink

from diagrams.arm_actuator import REACTIONS, ArmActuatorPorts, ArmContext
from drake_actuators.control.joint_control import (CEAControllerParams, CEAController,
                                                   CollisionDetector, QuinticReference,
                                                   SEAController, SEAControllerParams,
                                                   TrajectorySpec, quintic_reference)
from drake_actuators.human.head import (ConstrainedHead, CoveringParams, HeadParams,
                                        UnconstrainedHead)
from drake_actuators.mechanical.arm_joint import (ArmJoint, ArmJointParams, CEADrive,
                                                  ContactLever, GearedMotorParams, SEADrive)
from drake_actuators.sensors.encoder import EncoderParams, QuantizingEncoder

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterable

    from pydrake.systems.framework import Diagram

    from diagrams.arm_actuator import ArmActuator

__all__ = ["ArmSafetyParams", "CEAActuator", "SEAActuator", "make_actuator",
           "build_arm_collision", "build_logged_arm_collision", "head_position_for",
           "reference_spec", "arm_context"]


@dataclass(frozen=True)
class ArmSafetyParams:
    """Every value of the collision set-up (the paper's, Sec. 6.1/6.2 and the assumed ones, are
    :data:`diagrams.cases.arm_safety.ARM_SAFETY`, their reasons
    :data:`diagrams.cases.arm_safety.ASSUMPTIONS`).

    Robot (item 1): ``length`` L_1 [m], ``link_inertia`` I_1 [kg m^2], ``payload_mass`` [kg].
    CEA/SEA (item 2): ``motor`` (R_g1, J_1, tau_C1, C_v1, tau_max1, K_s1).
    Controller (item 4): ``bandwidth_hz``, ``zeta``, ``sample_period`` [s]; ``friction_factor``
    (the controllers' friction estimates relative to the plant's); ``velocity_cutoff_hz``;
    ``controller_stick_velocity`` [rad/s]. Head (item 5) and covering (items 6-7). Encoder.
    ``contact_time`` [s]: first contact on the reference; ``initial_angle`` [rad];
    ``contact_speed`` [m/s]: the EE speed of the reference after its last via point (other values
    for speed studies such as the ISO/TS 15066 check of ``analysis.benchmark.iso_speed_check``).
    The reference (:func:`reference_spec`): quintic through the via points ``via_times`` [s],
    ``via_angles`` [rad] with the EE speeds ``via_speeds`` [m/s] at all but the last (whose speed
    is ``contact_speed``), zero accelerations there. ``pa``, ``hpea``: the
    :class:`~diagrams.arm_pneumatic.PneumaticArmParams` that :func:`make_actuator` uses for
    ``"pa"``/``"hpea"`` (None: not configured).
    """

    length: float
    link_inertia: float
    payload_mass: float
    motor: GearedMotorParams
    bandwidth_hz: float
    zeta: float
    sample_period: float
    friction_factor: float
    velocity_cutoff_hz: float
    controller_stick_velocity: float
    head: HeadParams
    covering: CoveringParams
    encoder: EncoderParams
    contact_time: float
    initial_angle: float
    contact_speed: float
    via_times: tuple
    via_angles: tuple
    via_speeds: tuple
    pa: object = None
    hpea: object = None

    def __post_init__(self):
        from drake_actuators.params import validate
        validate(self, positive=("length", "link_inertia", "bandwidth_hz", "zeta",
                                 "sample_period", "friction_factor", "velocity_cutoff_hz",
                                 "controller_stick_velocity", "contact_time", "contact_speed"),
                 nonnegative=("payload_mass",), finite=("initial_angle",))
        if not len(self.via_times) == len(self.via_angles) == len(self.via_speeds) + 1:
            raise ValueError("ArmSafetyParams: via_times and via_angles must have one entry more "
                             f"than via_speeds, got {len(self.via_times)}, "
                             f"{len(self.via_angles)}, {len(self.via_speeds)}")

    @property
    def arm_inertia(self) -> float:
        """I_1 + m_payload L_1^2 [kg m^2] (eq. 7)."""
        return self.link_inertia + self.payload_mass * self.length ** 2

    def replace(self, **kw) -> "ArmSafetyParams":
        return dataclasses.replace(self, **kw)


def reference_spec(params: ArmSafetyParams) -> TrajectorySpec:
    """The joint reference of ``params``: its via points, the EE speeds over L_1 as joint
    velocities, ``contact_speed / L_1`` at the last, zero accelerations."""
    L = params.length
    return TrajectorySpec(times=tuple(params.via_times), angles=tuple(params.via_angles),
                          velocities=tuple(v / L for v in params.via_speeds)
                          + (params.contact_speed / L,),
                          accelerations=(0.0,) * len(params.via_times))


def arm_context(params: ArmSafetyParams, seed: int = 0, prefix: str = "") -> ArmContext:
    """The :class:`~diagrams.arm_actuator.ArmContext` an actuator is built for under
    ``params``."""
    return ArmContext(link_inertia=params.arm_inertia, initial_angle=params.initial_angle,
                      sample_period=params.sample_period, bandwidth_hz=params.bandwidth_hz,
                      damping_ratio=params.zeta, seed=seed,
                      friction_estimate_factor=params.friction_factor, prefix=prefix)


# --------------------------------------------------------------------------- actuators
def _name(ctx, s):
    return f"{ctx.prefix}{s}"


class _GearedMotorActuator:
    """An actuator of a geared motor (its parameters) and a controller with a velocity filter
    and a friction model of its own stick velocity."""

    def __init__(self, motor: GearedMotorParams, velocity_cutoff_hz: float,
                 controller_stick_velocity: float):
        self.motor = motor
        self.velocity_cutoff_hz = velocity_cutoff_hz
        self.controller_stick_velocity = controller_stick_velocity


class CEAActuator(_GearedMotorActuator):
    """Conventional electric actuator: rigid motor + harmonic drive, computed-torque control.

    Physics :class:`~drake_actuators.mechanical.arm_joint.CEADrive` (eqs. 2, 3, 5; J_1 R^2
    lumped into the joint, eq. 4); controller
    :class:`~drake_actuators.control.joint_control.CEAController` (eq. 30) with the friction
    estimates ``ctx.friction_estimate_factor`` times the plant's.
    """

    name = "cea"

    def add_to(self, builder, ctx: ArmContext) -> ArmActuatorPorts:
        m, k = self.motor, ctx.friction_estimate_factor
        inertia = ctx.link_inertia + m.reflected_inertia
        ctrl = builder.AddNamedSystem(_name(ctx, "cea_controller"), CEAController(
            CEAControllerParams(inertia=inertia, gear_ratio=m.gear_ratio,
                                torque_limit=m.torque_limit, coulomb=k * m.coulomb,
                                viscous=k * m.viscous,
                                stick_velocity=self.controller_stick_velocity,
                                bandwidth_hz=ctx.bandwidth_hz, zeta=ctx.damping_ratio,
                                sample_period=ctx.sample_period,
                                velocity_cutoff_hz=self.velocity_cutoff_hz),
            initial_angle=ctx.initial_angle))
        drive = builder.AddNamedSystem(_name(ctx, "cea_drive"), CEADrive(m))
        builder.Connect(ctrl.GetOutputPort("motor_torque"), drive.GetInputPort("motor_torque"))
        return ArmActuatorPorts(
            torque=drive.GetOutputPort("torque"), angle=None,
            angular_velocity=drive.GetInputPort("angular_velocity"),
            measured_angle=ctrl.GetInputPort("measured_angle"),
            desired=ctrl.GetInputPort("desired"), reaction=ctrl.GetInputPort("reaction"),
            inertia=m.reflected_inertia, load_torque=drive.GetInputPort("load_torque"),
            outputs={"motor_torque": ctrl.GetOutputPort("motor_torque"),
                     "friction_torque": drive.GetOutputPort("friction_torque"),
                     "friction_estimate": ctrl.GetOutputPort("friction_estimate"),
                     "velocity_estimate": ctrl.GetOutputPort("velocity_estimate")})


class SEAActuator(_GearedMotorActuator):
    """Series elastic actuator: motor + transmission + torsional spring, cascade control.

    Physics :class:`~drake_actuators.mechanical.arm_joint.SEADrive` (eqs. 8, 9, 5); controller
    :class:`~drake_actuators.control.joint_control.SEAController` (eqs. 38-42, gains 48-53).
    """

    name = "sea"

    def add_to(self, builder, ctx: ArmContext) -> ArmActuatorPorts:
        m, k = self.motor, ctx.friction_estimate_factor
        ctrl = builder.AddNamedSystem(_name(ctx, "sea_controller"), SEAController(
            SEAControllerParams(inertia=ctx.link_inertia, motor_inertia=m.motor_inertia,
                                gear_ratio=m.gear_ratio, spring_stiffness=m.spring_stiffness,
                                torque_limit=m.torque_limit, coulomb=k * m.coulomb,
                                viscous=k * m.viscous,
                                stick_velocity=self.controller_stick_velocity,
                                bandwidth_hz=ctx.bandwidth_hz, zeta_out=ctx.damping_ratio,
                                zeta_in=ctx.damping_ratio, sample_period=ctx.sample_period,
                                velocity_cutoff_hz=self.velocity_cutoff_hz),
            initial_angle=ctx.initial_angle))
        drive = builder.AddNamedSystem(_name(ctx, "sea_drive"),
                                       SEADrive(m, initial_angle=ctx.initial_angle))
        builder.Connect(ctrl.GetOutputPort("motor_torque"), drive.GetInputPort("motor_torque"))
        builder.Connect(drive.GetOutputPort("motor_angle"), ctrl.GetInputPort("motor_angle"))
        return ArmActuatorPorts(
            torque=drive.GetOutputPort("torque"), angle=drive.GetInputPort("angle"),
            angular_velocity=None,
            measured_angle=ctrl.GetInputPort("measured_angle"),
            desired=ctrl.GetInputPort("desired"), reaction=ctrl.GetInputPort("reaction"),
            inertia=0.0,
            outputs={"motor_torque": ctrl.GetOutputPort("motor_torque"),
                     "friction_torque": drive.GetOutputPort("friction_torque"),
                     "friction_estimate": ctrl.GetOutputPort("friction_estimate"),
                     "velocity_estimate": ctrl.GetOutputPort("velocity_estimate"),
                     "desired_torque": ctrl.GetOutputPort("desired_torque"),
                     "motor_angle": drive.GetOutputPort("motor_angle")})


def make_actuator(actuator: ArmActuator | str, params: ArmSafetyParams) -> ArmActuator:
    """An :class:`ArmActuator` from an instance or a name ``"cea"``, ``"sea"``, ``"pa"``,
    ``"hpea"`` (the last two imported lazily from ``diagrams.arm_pneumatic``, with
    ``params.pa`` / ``params.hpea``)."""
    if not isinstance(actuator, str):
        if not hasattr(actuator, "add_to"):
            raise TypeError(f"actuator must be an ArmActuator or a name, got {actuator!r}")
        return actuator
    key = actuator.lower()
    if key == "cea":
        return CEAActuator(params.motor, params.velocity_cutoff_hz,
                           params.controller_stick_velocity)
    if key == "sea":
        return SEAActuator(params.motor, params.velocity_cutoff_hz,
                           params.controller_stick_velocity)
    if key in ("pa", "hpea"):
        from diagrams.arm_pneumatic import PneumaticArmActuator
        pneumatic = params.hpea if key == "hpea" else params.pa
        if pneumatic is None:
            raise ValueError(f"actuator = {actuator!r}: params.{key} is None (no pneumatic "
                             "actuator configured in these ArmSafetyParams)")
        return PneumaticArmActuator(hybrid=(key == "hpea"), params=pneumatic)
    raise ValueError(f"actuator = {actuator!r} is not allowed: must be 'cea', 'sea', 'pa', "
                     "'hpea' or an ArmActuator instance")


def head_position_for(params: ArmSafetyParams, covering: CoveringParams | None = None) -> float:
    """x_head [m] so that first contact on the reference happens at ``params.contact_time``."""
    q = quintic_reference(params.contact_time, reference_spec(params))[0]
    d = 0.0 if covering is None else covering.thickness
    return params.length * np.cos(q) - d


# --------------------------------------------------------------------------- builder
ARMS = ("leaf", "multibody")
CONTACT_LEVERS = ("small_angle", "exact")


def safety_arm_urdf(params: ArmSafetyParams) -> str:
    """Joint 1 of the arm as URDF text for ``params`` (the layout of
    ``diagrams/models/safety_arm.urdf``: links I_1 on the vertical axis, the payload a point mass
    at L_1, an ``end_effector`` frame there, one actuator)."""
    i1, m, L = params.link_inertia, params.payload_mass, params.length
    return f"""<?xml version="1.0"?>
<robot name="safety_arm">
  <link name="world"/>
  <link name="links"><inertial><origin xyz="0 0 0"/><mass value="1e-3"/>
    <inertia ixx="{i1 / 2!r}" iyy="{i1 / 2!r}" izz="{i1!r}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="payload"><inertial><origin xyz="0 0 0"/><mass value="{max(m, 1e-9)!r}"/>
    <inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="end_effector"/>
  <joint name="joint_1" type="continuous"><parent link="world"/><child link="links"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="payload_mount" type="fixed"><parent link="links"/><child link="payload"/>
    <origin xyz="{L!r} 0 0"/></joint>
  <joint name="end_effector_mount" type="fixed"><parent link="links"/><child link="end_effector"/>
    <origin xyz="{L!r} 0 0"/></joint>
  <transmission type="SimpleTransmission" name="joint_1_transmission">
    <actuator name="joint_1_actuator"/><joint name="joint_1"/>
    <mechanicalReduction>1</mechanicalReduction></transmission>
</robot>
"""


def _add_arm_plant(b, p, actuator_inertia):
    """A continuous MultibodyPlant of joint 1; the actuator's inertia as the joint actuator's
    rotor inertia (gear ratio 1: reflected as is)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import JointActuatorIndex
    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModelsFromString(safety_arm_urdf(p), "urdf")
    plant.get_joint_actuator(JointActuatorIndex(0)).set_default_rotor_inertia(actuator_inertia)
    plant.GetJointByName("joint_1").set_default_angle(p.initial_angle)
    plant.Finalize()
    plant.set_name("arm_plant")
    b.AddSystem(plant)
    return plant


def _check_arm_args(where, params, drd, seed):
    """The arm builders' ``params`` (an ArmSafetyParams), ``drd`` (a number >= 0 [s]) and
    ``seed`` (an integer >= 0), before any work; errors name the argument."""
    from drake_actuators.params import check_instance, check_number
    check_instance(where, "params", params, ArmSafetyParams)
    if isinstance(drd, bool) or check_number(where, "drd", drd, "s") < 0:
        raise ValueError(f"{where}: drd = {drd!r} [s] is not allowed: must be a number >= 0 "
                         "(the detection and reaction delay)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{where}: seed = {seed!r} is not allowed: must be an integer >= 0 "
                         "(the pressure sensors' noise seed)")


def _build(actuator, head, covering, reaction, drd, params, seed, log, arm="leaf",
           contact_lever="small_angle"):
    if arm not in ARMS:
        raise ValueError(f"arm = {arm!r} is not allowed: must be one of {ARMS}")
    if contact_lever not in CONTACT_LEVERS:
        raise ValueError(f"contact_lever = {contact_lever!r} is not allowed: must be one of "
                         f"{CONTACT_LEVERS}")
    if head not in ("constrained", "unconstrained", "none"):
        raise ValueError(f"head = {head!r} is not allowed: must be 'constrained', "
                         "'unconstrained' or 'none'")
    if reaction not in REACTIONS:
        raise ValueError(f"reaction = {reaction!r} is not allowed: must be one of "
                         f"{sorted(REACTIONS)}")
    if covering is not None and not isinstance(covering, CoveringParams):
        raise TypeError("covering must be CoveringParams or None")
    p = params
    act = make_actuator(actuator, p)
    b = DiagramBuilder()
    ports = act.add_to(b, arm_context(p, seed))
    from pydrake.systems.primitives import Demultiplexer
    if arm == "leaf":
        joint = b.AddNamedSystem("joint", ArmJoint(ArmJointParams(
            link_inertia=p.link_inertia, payload_mass=p.payload_mass, length=p.length,
            actuator_inertia=ports.inertia, initial_angle=p.initial_angle)))
        torque_in = joint.GetInputPort("actuator_torque")
        state_port = joint.GetOutputPort("state")
        angle_port = joint.GetOutputPort("angle")
        omega_port = joint.GetOutputPort("angular_velocity")
        ee_port = joint.GetOutputPort("end_effector_position")
        plant = None
    else:
        plant = _add_arm_plant(b, p, ports.inertia)
        torque_in = plant.get_actuation_input_port()
        state_port = plant.get_state_output_port()
        qsplit = b.AddNamedSystem("arm_state", Demultiplexer(2, 1))
        b.Connect(state_port, qsplit.get_input_port())
        angle_port, omega_port = qsplit.get_output_port(0), qsplit.get_output_port(1)
        ee_port = None
    enc = b.AddNamedSystem("encoder", QuantizingEncoder(p.encoder))
    ref = b.AddNamedSystem("reference",
                           QuinticReference(reference_spec(p)))
    b.Connect(ports.torque, torque_in)
    if ports.angle is not None:
        b.Connect(angle_port, ports.angle)
    if ports.angular_velocity is not None:
        if arm == "leaf":
            # the velocity through a C++ Demultiplexer of the joint's state port: no Python
            # callback per derivative evaluation for it
            demux = b.AddNamedSystem("joint_state", Demultiplexer(2, 1))
            b.Connect(state_port, demux.get_input_port())
            b.Connect(demux.get_output_port(1), ports.angular_velocity)
        else:
            b.Connect(omega_port, ports.angular_velocity)
    b.Connect(angle_port, enc.GetInputPort("angle"))
    b.Connect(enc.GetOutputPort("measured_angle"), ports.measured_angle)
    b.Connect(ref.GetOutputPort("desired"), ports.desired)
    outs = {"angle": angle_port, "angular_velocity": omega_port,
            "measured_angle": enc.GetOutputPort("measured_angle"),
            "desired": ref.GetOutputPort("desired"), "actuator_torque": ports.torque}
    if ee_port is not None:
        outs["end_effector_position"] = ee_port
    det = b.AddNamedSystem("detector", CollisionDetector(drd=drd, code=REACTIONS[reaction],
                                                         sample_period=p.sample_period))
    b.Connect(det.GetOutputPort("reaction"), ports.reaction)
    outs["reaction"] = det.GetOutputPort("reaction")
    if head == "none":
        from pydrake.systems.primitives import ConstantVectorSource
        zero = b.AddNamedSystem("no_contact", ConstantVectorSource([0.0]))
        if arm == "leaf":
            b.Connect(zero.get_output_port(), joint.GetInputPort("contact_torque"))
        else:
            from drake_actuators.mechanical.multibody_adapter import PointContactAdapter
            ee = plant.GetBodyByName("end_effector")
            pa = b.AddNamedSystem("end_effector_point", PointContactAdapter(
                ee.index(), [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]))
            b.Connect(plant.get_body_poses_output_port(), pa.GetInputPort("body_poses"))
            b.Connect(plant.get_body_spatial_velocities_output_port(),
                      pa.GetInputPort("body_spatial_velocities"))
            b.Connect(zero.get_output_port(), pa.GetInputPort("force"))
            b.Connect(pa.GetOutputPort("spatial_force"),
                      plant.get_applied_spatial_force_input_port())
            outs["end_effector_position"] = pa.GetOutputPort("position")
        b.Connect(zero.get_output_port(), det.GetInputPort("contact"))
        outs["contact_force"] = zero.get_output_port()
        contact_torque = zero.get_output_port()
    else:
        hp = dataclasses.replace(p.head, position=head_position_for(p, covering))
        H = ConstrainedHead if head == "constrained" else UnconstrainedHead
        h = b.AddNamedSystem("head", H(hp, covering))
        if arm == "leaf":
            b.Connect(ee_port, h.GetInputPort("position"))
            if contact_lever == "small_angle":
                g = b.AddNamedSystem("contact_lever", Gain(-p.length, 1))   # eq. (23)
                b.Connect(h.GetOutputPort("force"), g.get_input_port())
                contact_torque = g.get_output_port()
            else:
                g = b.AddNamedSystem("contact_lever", ContactLever(p.length))  # exact r x F
                b.Connect(h.GetOutputPort("force"), g.GetInputPort("force"))
                b.Connect(angle_port, g.GetInputPort("angle"))
                contact_torque = g.GetOutputPort("torque")
            b.Connect(contact_torque, joint.GetInputPort("contact_torque"))
        else:
            # the head acts on the plant's end effector through its applied spatial force
            # TODO: the point contact measures the EE's world x, which returns to the head's x on
            # the far side of the base (theta < 0); the leaf ArmJoint mirrors x there (see
            # drake_actuators.mechanical.arm_joint), this path does not yet. It matters only for
            # a withdrawing arm that swings past theta = 0 (WTA of the pneumatic actuators).
            from diagrams.multibody import add_point_contact
            pa = add_point_contact(b, plant, "end_effector", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], h,
                                   name="end_effector_point")
            outs["end_effector_position"] = pa.GetOutputPort("position")
            contact_torque = None
            if ports.load_torque is not None:
                g = b.AddNamedSystem("contact_lever", ContactLever(p.length))
                b.Connect(h.GetOutputPort("force"), g.GetInputPort("force"))
                b.Connect(angle_port, g.GetInputPort("angle"))
                contact_torque = g.GetOutputPort("torque")
        b.Connect(h.GetOutputPort("overlap"), det.GetInputPort("contact"))
        outs["contact_force"] = h.GetOutputPort("force")
        if head == "unconstrained":
            outs["head_position"] = h.GetOutputPort("head_position")
    if ports.load_torque is not None:
        # the actuator's friction may stick: it needs the other torque on the joint to hold it
        b.Connect(contact_torque, ports.load_torque)
    for k, port in ports.outputs.items():
        outs.setdefault(k, port)
    # one sink for every logged signal (a Multiplexer in front): one publish per step instead
    # of one per signal; ``loggers`` maps each signal to its rows of that sink's log
    loggers, logged = {}, []
    for k, port in outs.items():
        b.ExportOutput(port, k)
        if log is not None and k in log:
            logged.append((k, port))
    if logged:
        mux = b.AddNamedSystem("log_mux", Multiplexer([p.size() for _, p in logged]))
        sink = b.AddNamedSystem("log", VectorLogSink(mux.get_output_port().size()))
        b.Connect(mux.get_output_port(), sink.get_input_port())
        row = 0
        for i, (k, port) in enumerate(logged):
            b.Connect(port, mux.get_input_port(i))
            loggers[k] = (sink, row, port.size())
            row += port.size()
    d = b.Build()
    d.set_name(f"arm_collision_{getattr(act, 'name', 'actuator')}_{head}")
    return d, loggers


def build_arm_collision(actuator: ArmActuator | str = "cea", head: str = "constrained",
                        covering: CoveringParams | None = None, reaction: str = "none",
                        drd: float = 0.025, params: ArmSafetyParams | None = None, seed: int = 0,
                        arm: str = "leaf", contact_lever: str = "small_angle") -> Diagram:
    """The collision diagram (see the module docstring); returns a pydrake ``Diagram``.

    Parameters
    ----------
    actuator : ArmActuator or {"cea", "sea", "pa", "hpea"}
    head : {"constrained", "unconstrained", "none"}
    covering : CoveringParams or None
        The foam covering (``diagrams.cases.arm_safety.COVERING`` is the 1 cm, 15 kN/m one of
        Figs. 13-14).
    reaction : {"none", "tao", "wta"}
    drd : float
        Detection-and-reaction delay [s].
    params : ArmSafetyParams
        Required (None raises): the set-up's values, e.g. the paper's
        ``diagrams.cases.arm_safety.ARM_SAFETY``.
    seed : int
        Seed for the actuator's noise sources (pressure sensors of the PA/HPEA).
    arm : {"leaf", "multibody"}
        ``"leaf"``: joint 1 is an :class:`ArmJoint`; ``"multibody"``: a MultibodyPlant of the same
        joint (:func:`safety_arm_urdf`, the actuator's inertia as the joint actuator's rotor
        inertia) with the head acting on its ``end_effector`` through the plant's applied spatial
        force (``diagrams.multibody.add_point_contact``).
    contact_lever : {"small_angle", "exact"}
        Leaf arm only: the contact torque ``-L_1 F`` of eq. (23) or the exact ``-L_1 sin(theta) F``
        (what the multibody arm computes; 0.35 % larger lever arm error at contact otherwise).
    """
    _check_arm_args("build_arm_collision", params, drd, seed)
    return _build(actuator, head, covering, reaction, drd, params, seed, None, arm,
                  contact_lever)[0]


def build_logged_arm_collision(actuator: ArmActuator | str = "cea", head: str = "constrained",
                               covering: CoveringParams | None = None, reaction: str = "none",
                               drd: float = 0.025, params: ArmSafetyParams | None = None,
                               seed: int = 0, log: Iterable[str] = (), arm: str = "leaf",
                               contact_lever: str = "small_angle",
                               caller: str = "build_logged_arm_collision",
                               ) -> tuple[Diagram, dict]:
    """:func:`build_arm_collision` with a ``VectorLogSink`` on the exported outputs named in
    ``log`` (logging every integrator step): returns ``(diagram, loggers)``, ``loggers[name] =
    (sink, first_row, size)`` (the sink may log several outputs stacked). ``caller`` names the
    function in argument errors (the runner, ``analysis.arm_collision.simulate_arm_collision``,
    passes its own name)."""
    _check_arm_args(caller, params, drd, seed)
    return _build(actuator, head, covering, reaction, drd, params, seed, set(log), arm,
                  contact_lever)
