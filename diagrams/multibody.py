"""Actuators on the joints of a MultibodyPlant (URDF / SDFormat robots).

A MultibodyPlant joint is an inertia in the design card's causality: it takes torque in and puts
angle and angular velocity out. An actuator diagram that drives a LeafSystem load through a torque
output and angle / velocity inputs therefore drives a plant joint through the same ports::

    actuator_1 --torque--> [gear r_1] --+                                  +--> [r_1 e_q1] --> angle_1
    actuator_2 --torque--> [gear r_2] --+-> Mux -> [selector] -> plant --x--+--> [r_1 e_v1] --> velocity_1
                                                    actuation or         |  ...
                                                    generalized force    +--> [r_2 e_q2], [r_2 e_v2]

* torque on the joint = ``gear_ratio`` x actuator torque/force, into the joint actuator's entry of
  ``plant.get_actuation_input_port()``; a joint without a JointActuator gets it through its
  velocity entry of ``plant.get_applied_generalized_force_input_port()`` instead;
* actuator angle/position input = ``gear_ratio`` x q, velocity input = ``gear_ratio`` x v, taken
  from ``plant.get_state_output_port()``.

``gear_ratio`` is the constant moment arm when a linear actuator [m, N] drives a revolute joint
[rad, N m] (position = r q, torque = r force: power-consistent). The helper owns the ports it uses:
every actuated DOF of the plant that is not driven gets zero actuation. Several joints of one plant
must therefore be connected in one call to :func:`add_joint_actuators`.

Scalar conversion: MultibodyPlant (continuous, ``time_step=0``), Multiplexer and MatrixGain convert
to AutoDiffXd and Expression, so the combined diagram clones (``analysis.simulate``) and linearizes
(``analysis.linearize``) whenever the actuators do. :func:`build_sea_on_multibody` builds the SEA of
``diagrams.sel`` on a plant's joint; the SEA of Calanca et al., "Introducing Series Elastic Links
for Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters, on the one-joint
model ``models/sea_link.sdf`` (Table I's J_RLFS about a vertical axis) is
:func:`diagrams.cases.calanca_sel.sea_on_multibody`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer

from drake_actuators.mechanical.multibody_adapter import PointContactAdapter

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pydrake.multibody.tree import ModelInstanceIndex, RevoluteJoint
    from pydrake.systems.framework import System

    from diagrams.sel import SELParams
    from drake_actuators.mechanical.pendulum import PendulumParams

__all__ = ["JointDrive", "JointActuation", "add_joint_actuators", "connect_actuator_to_joint",
           "load_plant", "build_sea_on_multibody", "MODELS_DIR", "SEA_LINK_SDF",
           "PointContactAdapter", "add_point_contact", "SAFETY_ARM_URDF",
           "pendulum_sdf", "add_pendulum_plant"]

MODELS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "models")
#: One revolute joint, link inertia J_RLFS = 10.6e-3 kg m^2 about a vertical axis (no gravity torque).
SEA_LINK_SDF = os.path.join(MODELS_DIR, "sea_link.sdf")
#: Joint 1 of the arm of "Actuators for Improving Robotic Arm Safety While Maintaining
#: Performance: A Comparison Study" (Sec. 6.1): links I_1 = 4.75 kg m^2 about the vertical joint
#: axis, a 3 kg payload at L_1 = 0.85 m, end-effector frame ``end_effector`` there.
SAFETY_ARM_URDF = os.path.join(MODELS_DIR, "safety_arm.urdf")


@dataclass(frozen=True)
class JointDrive:
    """How one actuator drives one joint (the value type of :func:`add_joint_actuators`).

    Attributes
    ----------
    actuator : System
        The actuator (LeafSystem or Diagram); added to the builder if it is not in it yet.
    torque_output, angle_input, velocity_input : str
        The actuator's port names: its torque [N m] (or force [N]) on the load, +q, and the
        load's angle [rad] (position [m]) and angular velocity [rad/s] (velocity [m/s]).
    gear_ratio : float
        r: actuator motion = r x joint motion, joint torque = r x actuator torque/force
        [1, or m/rad for a moment arm]; finite and non-zero.
    """

    actuator: object
    torque_output: str = "link_torque_on_load"
    angle_input: str = "link_angle"
    velocity_input: str = "link_angular_velocity"
    gear_ratio: float = 1.0


@dataclass
class JointActuation:
    """What :func:`add_joint_actuators` built, per joint name.

    Attributes
    ----------
    joints : dict[str, Joint]
    angle_outputs, velocity_outputs : dict[str, OutputPort]
        ``r q`` and ``r v`` of each joint (what the actuator sees), to export or log.
    uses_actuation_port, uses_generalized_force_port : bool
        Which plant inputs the helper connected.
    """

    joints: dict = field(default_factory=dict)
    angle_outputs: dict = field(default_factory=dict)
    velocity_outputs: dict = field(default_factory=dict)
    uses_actuation_port: bool = False
    uses_generalized_force_port: bool = False


def _port(system, name, kind, role=None):
    n = system.num_output_ports() if kind == "output" else system.num_input_ports()
    get = system.get_output_port if kind == "output" else system.get_input_port
    names = [get(i).get_name() for i in range(n)]
    if name not in names:
        from diagrams.ports import missing_port_message
        msg = missing_port_message(system, name, kind, what=f"actuator {system.get_name()!r}")
        if role:
            msg = f"JointDrive.{role} = {name!r}: {msg}"
        info = getattr(system, "build_info", None)
        recipe = getattr(info, "joint_drive", None)
        if recipe:
            msg += f" To drive a joint with it: {recipe}."
        raise ValueError(msg)
    return get(names.index(name))


def _find_joint(plant, name, model_instance):
    names = [plant.get_joint(j).name() for j in plant.GetJointIndices()]
    has = (plant.HasJointNamed(name) if model_instance is None
           else plant.HasJointNamed(name, model_instance))
    if not has:
        where = "" if model_instance is None else \
            f" in model instance {plant.GetModelInstanceName(model_instance)!r}"
        raise ValueError(f"the plant has no joint named {name!r}{where}; available joints: "
                         f"{names}")
    try:
        joint = (plant.GetJointByName(name) if model_instance is None
                 else plant.GetJointByName(name, model_instance))
    except RuntimeError as err:          # the same name in several model instances
        raise ValueError(f"joint name {name!r} is ambiguous ({err}); pass model_instance")
    if joint.num_positions() != 1 or joint.num_velocities() != 1:
        raise ValueError(f"joint {name!r} ({joint.type_name()}) has {joint.num_positions()} "
                         f"positions and {joint.num_velocities()} velocities; an actuator drives "
                         "a 1-DOF joint (revolute or prismatic)")
    return joint


def _as_drive(spec):
    if isinstance(spec, JointDrive):
        return spec
    if isinstance(spec, Mapping):
        return JointDrive(**spec)
    if isinstance(spec, (tuple, list)):
        return JointDrive(*spec)
    return JointDrive(spec)


def add_joint_actuators(builder: DiagramBuilder, plant: MultibodyPlant,
                        drives: Mapping[str, object],
                        model_instance: ModelInstanceIndex | None = None) -> JointActuation:
    """Connect actuators to named 1-DOF joints of a finalized ``plant`` (already in ``builder``).

    Parameters
    ----------
    builder : DiagramBuilder
        The builder holding ``plant`` (the actuators are added if they are not in it).
    plant : MultibodyPlant
        Finalized. Its actuation input (and, if a driven joint has no JointActuator, its applied
        generalized-force input) is connected here, zero for every DOF not driven.
    drives : dict
        ``{joint_name: JointDrive | actuator | (actuator, torque_output, angle_input,
        velocity_input, gear_ratio) | dict of JointDrive fields}``.
    model_instance : ModelInstanceIndex, optional
        Look the joint names up in this model instance only.

    Returns
    -------
    JointActuation

    Raises
    ------
    ValueError
        Unknown joint (the available joints are listed), a joint that is not 1-DOF, a joint given
        twice (two actuators on one joint: add their torques first), an unknown actuator port (the
        ports are listed), a port that is not of size 1, a bad gear ratio, a plant not finalized.
    """
    if not plant.is_finalized():
        raise ValueError("the plant must be finalized (plant.Finalize()) before actuators are "
                         "connected")
    if not drives:
        raise ValueError("drives is empty: give at least one {joint_name: actuator}")
    in_builder = {id(s) for s in builder.GetSystems()}
    if id(plant) not in in_builder:
        raise ValueError("the plant is not in this builder (builder.AddSystem(plant) first)")
    nq, nv = plant.num_positions(), plant.num_velocities()
    nu = plant.num_actuated_dofs()
    actuator_of = {plant.get_joint_actuator(a).joint().index(): plant.get_joint_actuator(a)
                   for a in plant.GetJointActuatorIndices()}
    out = JointActuation()
    items = []
    seen = set()
    for name, spec in drives.items():
        d = _as_drive(spec)
        joint = _find_joint(plant, name, model_instance)
        if joint.index() in seen:
            raise ValueError(f"joint {name!r} is given twice")
        seen.add(joint.index())
        r = d.gear_ratio
        if not (np.isscalar(r) and np.isfinite(r) and r != 0):
            raise ValueError(f"gear_ratio of joint {name!r} = {r!r} is not allowed: must be "
                             "finite and non-zero")
        sys = d.actuator
        tau = _port(sys, d.torque_output, "output", "torque_output")
        q_in = _port(sys, d.angle_input, "input", "angle_input")
        v_in = _port(sys, d.velocity_input, "input", "velocity_input")
        for p, what in ((tau, "output"), (q_in, "input"), (v_in, "input")):
            if p.size() != 1:
                raise ValueError(f"actuator {sys.get_name()!r} {what} port {p.get_name()!r} has "
                                 f"size {p.size()}; joint {name!r} is 1-DOF, so it must have "
                                 "size 1")
        if id(sys) not in in_builder:
            builder.AddSystem(sys)
            in_builder.add(id(sys))
        items.append((name, joint, d, tau, q_in, v_in))

    n = len(items)
    mux = builder.AddSystem(Multiplexer([1] * n))
    mux.set_name("joint_torques_mux")
    G_act = np.zeros((nu, n))
    G_gen = np.zeros((nv, n))
    state = plant.get_state_output_port()
    for i, (name, joint, d, tau, q_in, v_in) in enumerate(items):
        builder.Connect(tau, mux.get_input_port(i))
        act = actuator_of.get(joint.index())
        if act is not None:
            G_act[act.input_start(), i] = d.gear_ratio
        else:
            G_gen[joint.velocity_start(), i] = d.gear_ratio
        sel_q = np.zeros((1, nq + nv))
        sel_q[0, joint.position_start()] = d.gear_ratio
        sel_v = np.zeros((1, nq + nv))
        sel_v[0, nq + joint.velocity_start()] = d.gear_ratio
        gq = builder.AddSystem(MatrixGain(sel_q))
        gq.set_name(f"{name}:angle")
        gv = builder.AddSystem(MatrixGain(sel_v))
        gv.set_name(f"{name}:velocity")
        builder.Connect(state, gq.get_input_port())
        builder.Connect(state, gv.get_input_port())
        builder.Connect(gq.get_output_port(), q_in)
        builder.Connect(gv.get_output_port(), v_in)
        out.joints[name] = joint
        out.angle_outputs[name] = gq.get_output_port()
        out.velocity_outputs[name] = gv.get_output_port()
    if nu:      # the plant has actuators: feed all of them (zero where no actuator drives one)
        ga = builder.AddSystem(MatrixGain(G_act))
        ga.set_name("joint_torques_to_actuation")
        builder.Connect(mux.get_output_port(), ga.get_input_port())
        builder.Connect(ga.get_output_port(), plant.get_actuation_input_port())
        out.uses_actuation_port = True
    if np.any(G_gen):
        gg = builder.AddSystem(MatrixGain(G_gen))
        gg.set_name("joint_torques_to_generalized_force")
        builder.Connect(mux.get_output_port(), gg.get_input_port())
        builder.Connect(gg.get_output_port(), plant.get_applied_generalized_force_input_port())
        out.uses_generalized_force_port = True
    return out


def connect_actuator_to_joint(builder: DiagramBuilder, plant: MultibodyPlant, joint_name: str,
                              actuator: System, torque_output: str = "link_torque_on_load",
                              angle_input: str = "link_angle",
                              velocity_input: str = "link_angular_velocity",
                              model_instance: ModelInstanceIndex | None = None,
                              gear_ratio: float = 1.0) -> JointActuation:
    """Connect one actuator to one joint: :func:`add_joint_actuators` with a single entry (for
    several joints of one plant, call :func:`add_joint_actuators` once with all of them)."""
    return add_joint_actuators(
        builder, plant, {joint_name: JointDrive(actuator, torque_output, angle_input,
                                                velocity_input, gear_ratio)},
        model_instance=model_instance)


def load_plant(builder: DiagramBuilder, model: str, gravity: ArrayLike | None = None,
               name: str = "plant") -> tuple[MultibodyPlant, list[ModelInstanceIndex]]:
    """A continuous (``time_step=0``) MultibodyPlant from a URDF/SDFormat file, finalized and added
    to ``builder`` (no SceneGraph: dynamics only). ``gravity`` [m/s^2] replaces the default
    (0, 0, -9.81) if given. Returns ``(plant, model_instances)``."""
    plant = MultibodyPlant(time_step=0.0)
    instances = Parser(plant).AddModels(model)
    if gravity is not None:
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(gravity, dtype=float))
    plant.Finalize()
    plant.set_name(name)
    builder.AddSystem(plant)
    return plant, instances


def build_sea_on_multibody(params: SELParams, controller: str = "force",
                           form: str = "continuous", feedforward: bool = False, *, model: str,
                           joint_name: str = "link_joint") -> Diagram:
    """The SEA of ``diagrams.sel`` (``params``, ``config="sea"``) driving the joint ``joint_name``
    of the MultibodyPlant loaded from ``model`` (a URDF/SDFormat path) instead of its LeafSystem
    link (free link: no surface, no perturbation). The paper's set-up (its SEA on
    :data:`SEA_LINK_SDF`) is :func:`diagrams.cases.calanca_sel.sea_on_multibody`.

    Exported ports: the controller input (``torque_reference``, ``equilibrium_angle`` or
    ``motor_torque``); outputs ``link_torque``, ``link_torque_rate``, ``motor_torque``,
    ``motor_angle``, ``motor_angular_velocity``, ``link_angle``, ``link_angular_velocity`` (the
    joint's q and v from the plant), ``actuator_stored_energy``, ``actuator_loss_power`` (motor
    and spring). Subsystems: ``sea`` (the actuator) and ``plant``.
    """
    from drake_actuators.params import check_flag, check_instance
    from diagrams.sel import SELParams
    check_instance("build_sea_on_multibody", "params", params, SELParams)
    check_flag("build_sea_on_multibody", "feedforward", feedforward)
    for name, value in (("model", model), ("joint_name", joint_name)):
        if not isinstance(value, (str, os.PathLike)) or not str(value):
            raise TypeError(f"build_sea_on_multibody: {name} = {value!r} is not allowed: must be "
                            "a non-empty string" + (" (a URDF/SDFormat file path)"
                                                    if name == "model" else ""))
    from diagrams.sel import build_sel
    b = DiagramBuilder()
    plant, _ = load_plant(b, model)
    sea = b.AddNamedSystem("sea", build_sel(params, controller, form, feedforward,
                                            link="multibody"))
    res = connect_actuator_to_joint(b, plant, joint_name, sea)
    first = {"force": "torque_reference", "impedance": "equilibrium_angle",
             "open_loop": "motor_torque"}[controller]
    b.ExportInput(sea.GetInputPort(first), first)
    for n in ("link_torque", "link_torque_rate", "motor_torque", "motor_angle",
              "motor_angular_velocity"):
        b.ExportOutput(sea.GetOutputPort(n), n)
    b.ExportOutput(res.angle_outputs[joint_name], "link_angle")
    b.ExportOutput(res.velocity_outputs[joint_name], "link_angular_velocity")
    b.ExportOutput(sea.GetOutputPort("stored_energy"), "actuator_stored_energy")
    b.ExportOutput(sea.GetOutputPort("loss_power"), "actuator_loss_power")
    d = b.Build()
    d.set_name(f"sea_{controller}_on_multibody")
    return d


def add_point_contact(builder: DiagramBuilder, plant: MultibodyPlant, body_name: str,
                      point_B: ArrayLike, direction_W: ArrayLike, contact: System,
                      position_input: str = "position", force_output: str = "force",
                      name: str = "point_contact") -> PointContactAdapter:
    """Connect a 1-D contact model ``contact`` to a point of a plant body (see
    :class:`~drake_actuators.mechanical.multibody_adapter.PointContactAdapter`).

    ``contact`` (added to the builder if it is not in it) must have an input ``position_input``
    [m] and an output ``force_output`` [N] (the force on the robot along ``direction_W``). The
    plant's ``applied_spatial_force`` input is taken by this call: one contact per plant.
    Returns the adapter.
    """
    if not plant.is_finalized():
        raise ValueError("add_point_contact needs a finalized plant (call plant.Finalize())")
    if not plant.HasBodyNamed(body_name):
        names = [plant.get_body(BodyIndex(i)).name() for i in range(plant.num_bodies())]
        raise ValueError(f"body {body_name!r} is not in the plant; its bodies are {names}")
    body = plant.GetBodyByName(body_name)
    adapter = builder.AddNamedSystem(name, PointContactAdapter(body.index(), point_B, direction_W))
    systems = builder.GetSystems()
    if not any(s is contact for s in systems):
        builder.AddSystem(contact)
    pin = _port(contact, position_input, "input")
    fout = _port(contact, force_output, "output")
    builder.Connect(plant.get_body_poses_output_port(), adapter.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    adapter.GetInputPort("body_spatial_velocities"))
    builder.Connect(adapter.GetOutputPort("position"), pin)
    builder.Connect(fout, adapter.GetInputPort("force"))
    builder.Connect(adapter.GetOutputPort("spatial_force"), plant.get_applied_spatial_force_input_port())
    return adapter


def pendulum_sdf(params: PendulumParams, name: str = "pendulum",
                 joint_name: str = "pendulum_joint") -> str:
    """SDFormat text of a :class:`~drake_actuators.mechanical.pendulum.PendulumParams` pendulum.

    One rigid link on a revolute joint about +y; at angle 0 its centre of mass hangs at
    ``z = -length`` (gravity torque ``-m g l sin(q)``, the leaf ``Pendulum``'s law). Its rotational
    inertia about the centre of mass is ``J - m l^2`` (``J`` = ``effective_inertia``), which a rigid
    body needs to be >= 0: a ValueError names the values otherwise.
    """
    m, l, J = params.mass, params.length, params.effective_inertia
    ic = J - m * l * l
    if ic < -1e-12 * J:
        raise ValueError(
            f"pendulum inertia J = {J!r} kg m^2 about the axis is below m l^2 = {m * l * l!r} kg m^2 "
            f"(m = {m!r} kg at l = {l!r} m): no rigid body has that; a multibody pendulum needs "
            "J >= m l^2 (inertia=None is the point mass)")
    ic = max(ic, 0.0)
    return f"""<?xml version="1.0"?>
<sdf version="1.9">
  <model name="{name}">
    <link name="{name}">
      <pose>0 0 {-l!r} 0 0 0</pose>
      <inertial><mass>{m!r}</mass>
        <inertia><ixx>{ic!r}</ixx><iyy>{ic!r}</iyy><izz>{ic!r}</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    </link>
    <joint name="{joint_name}" type="revolute">
      <parent>world</parent><child>{name}</child>
      <pose relative_to="__model__">0 0 0 0 0 0</pose>
      <axis><xyz expressed_in="__model__">0 1 0</xyz><limit><effort>-1</effort></limit>
        <dynamics><damping>0</damping></dynamics></axis>
    </joint>
  </model>
</sdf>
"""


def add_pendulum_plant(builder: DiagramBuilder, params: PendulumParams,
                       name: str = "pendulum_plant",
                       initial_angle: float = 0.0) -> tuple[MultibodyPlant, RevoluteJoint]:
    """A continuous MultibodyPlant of the pendulum of :func:`pendulum_sdf` (gravity ``params.g``
    along -z), finalized and added to ``builder``. Returns ``(plant, joint)``."""
    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModelsFromString(pendulum_sdf(params), "sdf")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -float(params.g)])
    joint = plant.GetJointByName("pendulum_joint")
    joint.set_default_angle(float(initial_angle))
    plant.Finalize()
    plant.set_name(name)
    builder.AddSystem(plant)
    return plant, joint
