"""Clutched Parallel Elastic Actuator (CPEA) on the hip test bench, with its cascaded control.

Paper: Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched Parallel
Elastic Actuator", Actuators (2019): model of Section 3.1 (eqs. (1)-(8), Fig. 4, Table 3),
cascaded control of Section 3.2 (Fig. 6), iterative learning control of Section 3.3 (Fig. 7,
eqs. (9)-(11)), the pendulum test bench of Section 4 (5 kg at 0.4 m, 0.8 kg m^2).

Signal flow (Fig. 6 with the design card's causality)::

    angle_reference --(+ ILC learned input, Fig. 7)--> [P position] --w_ref--> [PI speed] --i_cmd-->
        CurrentControlledDrive (PI current on R-L, 8 A clamp) --torque C_tau i--> GearedDrive
        (rotor + harmonic drive eqs. (1)-(5) + gearbox + load inertia, one rigid body)
          ^ load_torque = ClutchedParallelSpring (eq. (6)) + PendulumGravity (eq. (7)) + EndStops
          |-> angle, angular_velocity (load), motor_angular_velocity -> drive back-EMF, controllers

Cascade (:class:`~drake_actuators.control.cascade.CascadeController`, one law, two forms)::

    w_ref = r_g kp_pos (phi_cmd - phi_l)                      P position -> motor-speed reference
    e_w   = w_ref - w_m
    i_cmd = clamp(kp_w e_w + ki_w z, -I_max, I_max),  z' = e_w (frozen while saturated: anti-windup)

``sampled``: a periodic update at ``sample_period`` (10 kHz, Sec. 3.2) samples the inputs and holds
``i_cmd`` (zero-order hold; the held value is discrete state, so no direct feedthrough).
``continuous``: the same law without the clamp as a Drake ``LinearSystem`` (for linearization).

Gain design (:func:`design_cascade_gains`, "from the model"): the speed loop is designed on the
geared drive with the pendulum's inertia and *without* the spring, linearized at a design-point
efficiency f0 = f(w_m = 0, tau_out = tau_N): from current command to motor speed the plant is
``b / s`` with ``b = r_g^2 C_tau f0 / (J_load + J_g + r_g^2 J_m f0)`` [rad/s^2 per A] (the current
loop, 2 kHz, is fast enough to count as 1). The PI puts the crossover at ``w_c = 2 pi f_speed``:
``kp_w = w_c / b``, its zero a factor ``zero_ratio`` below (``ki_w = kp_w w_c / zero_ratio``); the
P position loop (a speed-loop-closed plant ``~ 1/(r_g s)``) crosses over at ``w_c /
position_ratio``: ``kp_pos = w_c / position_ratio`` [1/s]. The same gains serve the engaged and the
rigid configuration, as the paper requires for comparability (Sec. 3, abstract). The values of
``f_speed``, ``zero_ratio`` and ``position_ratio`` are not in the paper: see
:data:`diagrams.cases.penzlin_2019.ASSUMPTIONS`.

Configurations: ``engaged`` (clutch engaged, equilibrium 0.35 rad = 20 deg, K = 30 N m/rad, Table
3), ``free`` (spring present, clutch released: no spring torque), ``rigid`` (spring removed). In the
``continuous`` form the clutch, a discrete element, cannot be part of a linearizable model (Drake
cannot linearize a hybrid system): its engaged law ``K (phi_eq - phi)`` is then a stateless
``AffineSystem`` (``free``: none).

Exported ports
--------------
inputs: ``angle_reference`` [rad] (load angle, closed loop forms) or ``current_command`` [A]
(``open_loop``); with ``external_torque=True`` also ``external_torque`` [N m] on the joint.
outputs, in this order: ``angle`` [rad] and ``angular_velocity`` [rad/s] of the load,
``motor_angular_velocity`` [rad/s], ``motor_current`` [A], ``current_command`` [A],
``motor_voltage`` [V], ``electrical_power`` [W] (``v i`` drawn from the supply, includes the copper
loss ``R i^2``), ``copper_loss_power`` [W], ``motor_mechanical_power`` [W] (``C_tau i w_m``, the
electromagnetic power on the rotor), ``gear_output_torque`` [N m], ``joint_power`` [W]
(``tau_out w_l``, the gearbox output power into the joint), ``spring_torque`` [N m] (0 for
``free``/``rigid``); with ``controller="ilc"`` also ``learned_input`` [rad], ``angle_command``
[rad] (reference + learned input) and ``ilc_last_rmse`` [rad].

load="multibody": the pendulum (link, inertia, gravity) of ``params.pendulum`` is the joint
``hip_joint`` of an SDFormat model (:func:`diagrams.multibody.pendulum_sdf`) in a
MultibodyPlant; see :func:`build_cpea`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, AffineSystem, ConstantVectorSource, PassThrough

from drake_actuators.control.cascade import CascadeController, CascadeGains, continuous_cascade
from drake_actuators.control.ilc import ILCParams, IterativeLearningController
from drake_actuators.electrical.current_drive import CurrentControlledDrive, CurrentDriveParams
from drake_actuators.mechanical.clutched_spring import (ClutchedParallelSpring,
                                                        ClutchedSpringParams, EndStopParams,
                                                        EndStops)
from drake_actuators.mechanical.gear_torque import GearJointTorque, LockedGearTorque
from drake_actuators.mechanical.harmonic_drive import GearedDrive, HarmonicDriveParams, efficiency
from drake_actuators.mechanical.pendulum import PendulumGravity, PendulumParams
from diagrams.ports import CPEA_PORTS, annotate
from simulation.introspection import state_owners
from drake_actuators.params import check_positive, Params
from drake_actuators.sensors.power import ShaftPower

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import Any

# CascadeGains (the type of CPEAParams.gains) and LockedGearTorque are re-exported from
# drake_actuators.control.cascade and drake_actuators.mechanical.gear_torque
__all__ = ["CPEAParams", "CascadeGains", "LockedGearTorque", "build_cpea_locked",
           "design_cascade_gains", "build_cpea", "speed_loop_plant", "holding_current",
           "rest_point", "CONFIGS", "CONTROLLERS", "LOADS"]

CONFIGS = ("engaged", "free", "rigid")
CONTROLLERS = ("sampled", "continuous", "open_loop", "ilc")
LOADS = ("leaf", "multibody", "none")

@dataclass(frozen=True)
class CPEAParams(Params):
    """Everything :func:`build_cpea` needs (the paper's set is
    :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_CPEA`).

    Attributes
    ----------
    drive : CurrentDriveParams
    gear : HarmonicDriveParams
    spring : ClutchedSpringParams
        K_PE and the fixed equilibrium.
    pendulum : PendulumParams
    end_stops : EndStopParams or None
    gains : CascadeGains
    sample_period : float
        [s] > 0, the cascade's rate.
    ilc : ILCParams or None
        The learning controller of ``controller="ilc"`` (needed there; None otherwise).
    """

    drive: CurrentDriveParams
    gear: HarmonicDriveParams
    spring: ClutchedSpringParams
    pendulum: PendulumParams
    end_stops: EndStopParams | None
    gains: CascadeGains
    sample_period: float
    ilc: ILCParams | None = None

    def __post_init__(self):
        check_positive(self, "sample_period", "s")


    @property
    def load_inertia(self) -> float:
        """J_load [kg m^2] of the pendulum."""
        return self.pendulum.effective_inertia


def speed_loop_plant(gear: HarmonicDriveParams, drive: CurrentDriveParams, load_inertia: float,
                     f0: float | None = None) -> float:
    """b [rad/s^2 per A]: current command -> motor acceleration of the rigid geared load.

    ``b = r_g^2 C_tau f0 / (J_load + J_g + r_g^2 J_m f0)``, the forward branch of
    :class:`~drake_actuators.mechanical.harmonic_drive.GearedDrive` linearized at the efficiency
    ``f0`` (default ``f(0, tau_N)``).
    """
    if f0 is None:
        f0 = float(efficiency(gear, 0.0, gear.rated_torque))
    r = gear.ratio
    J = load_inertia + gear.gearbox_inertia
    rho = r * r * gear.rotor_inertia
    return r * r * drive.torque_constant * f0 / (J + rho * f0)


def design_cascade_gains(gear: HarmonicDriveParams, drive: CurrentDriveParams,
                         load_inertia: float, speed_crossover_hz: float, zero_ratio: float,
                         position_ratio: float, f0: float | None = None) -> CascadeGains:
    """Gains of the cascade by crossover placement on the rigid model (module docstring).

    ``kp_speed = w_c / b``, ``ki_speed = kp_speed w_c / zero_ratio``,
    ``kp_position = w_c / position_ratio``, ``w_c = 2 pi speed_crossover_hz``.
    """
    for name, v in (("speed_crossover_hz", speed_crossover_hz), ("zero_ratio", zero_ratio),
                    ("position_ratio", position_ratio)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"design_cascade_gains: {name} = {v!r} is not allowed: must be > 0")
    b = speed_loop_plant(gear, drive, load_inertia, f0)
    wc = 2.0 * np.pi * speed_crossover_hz
    kp = wc / b
    return CascadeGains(kp_position=wc / position_ratio, kp_speed=kp, ki_speed=kp * wc / zero_ratio)


def build_cpea_locked(params: CPEAParams) -> Diagram:
    """The CPEA in torque mode with its output locked (the benchmark's force-loop test).

    The motor drive's current loop (:class:`CurrentControlledDrive`) with the rotor at rest
    (``angular_velocity = 0``) and the locked gear's static map
    (:class:`~drake_actuators.mechanical.gear_torque.LockedGearTorque`).
    The clutch and the parallel spring do not take part: at a locked joint the spring's torque is
    a constant that the joint reaction carries, whatever the configuration. The CPEA has no joint
    torque sensor, so its torque mode is open loop through the gear: ``current_command =
    tau_ref / (r_g C_tau)`` leaves the gear's loss in the joint torque.

    Ports: input ``current_command`` [A]; outputs ``joint_torque`` [N m], ``motor_current`` [A],
    ``motor_voltage`` [V], ``electrical_power`` [W] (``v i``), ``copper_loss_power`` [W],
    ``stored_energy`` [J] (``L i^2 / 2``).
    """
    from drake_actuators.params import check_instance
    check_instance("build_cpea_locked", "params", params, CPEAParams)
    b = DiagramBuilder()
    drive = b.AddNamedSystem("drive", CurrentControlledDrive(params.drive))
    still = b.AddNamedSystem("locked_rotor", ConstantVectorSource(np.zeros(1)))
    b.Connect(still.get_output_port(), drive.GetInputPort("angular_velocity"))
    gear = b.AddNamedSystem("locked_gear", LockedGearTorque(params.gear))
    b.Connect(drive.GetOutputPort("torque"), gear.GetInputPort("motor_torque"))
    b.ExportInput(drive.GetInputPort("current_command"), "current_command")
    b.ExportOutput(gear.GetOutputPort("joint_torque"), "joint_torque")
    b.ExportOutput(drive.GetOutputPort("current"), "motor_current")
    b.ExportOutput(drive.GetOutputPort("voltage"), "motor_voltage")
    b.ExportOutput(drive.GetOutputPort("electrical_power"), "electrical_power")
    b.ExportOutput(drive.GetOutputPort("loss_power"), "copper_loss_power")
    b.ExportOutput(drive.GetOutputPort("stored_energy"), "stored_energy")
    d = b.Build()
    d.set_name("cpea_locked_torque_mode")
    return d


def _add_spring(b, params: CPEAParams, config: str, controller: str):
    """The parallel spring for ``config``; returns its torque output port or None."""
    if config == "rigid":
        return None, None
    K = params.spring.stiffness
    phi_eq = (params.spring.fixed_equilibrium if params.spring.fixed_equilibrium is not None
              else params.spring.initial_equilibrium)
    if controller in ("continuous", "open_loop_continuous"):
        if config == "free":
            return None, None
        s = b.AddNamedSystem("parallel_spring", AffineSystem(
            np.zeros((0, 0)), np.zeros((0, 1)), np.zeros(0), np.zeros((1, 0)),
            np.array([[-K]]), np.array([K * phi_eq])))
        return s, s.get_output_port()
    sp = params.spring
    sp = dataclasses.replace(sp, initially_engaged=(config == "engaged"))
    s = b.AddNamedSystem("parallel_spring", ClutchedParallelSpring(sp))
    cmd = b.AddNamedSystem("clutch_command", ConstantVectorSource(
        np.array([1.0 if config == "engaged" else 0.0])))
    b.Connect(cmd.get_output_port(), s.GetInputPort("clutch_command"))
    return s, s.GetOutputPort("torque")


def build_cpea(config: str = "engaged", controller: str = "sampled", load: str = "leaf", *,
               params: CPEAParams, end_stops: bool = True,
               open_loop_form: str = "sampled", external_torque: bool = False) -> Diagram:
    """Build the CPEA test bench of Figs. 4-7.

    Parameters
    ----------
    config : {"engaged", "free", "rigid"}
        Clutch engaged (K_PE, phi_eq of ``params.spring``), released, or spring removed.
    controller : {"sampled", "continuous", "open_loop", "ilc"}
        ``sampled``: the cascade at ``params.sample_period`` (time simulation); ``continuous``:
        the same gains as a continuous LinearSystem, spring as an AffineSystem (linearization);
        ``open_loop``: no position/speed loop, the exported input is ``current_command`` [A]
        (the drive's current loop stays); ``ilc``: the sampled cascade with the serial ILC of
        Fig. 7 (``params.ilc``, required there).
    load : {"leaf", "multibody", "none"}
        ``none``: the actuator alone (rotor, gear, spring; no pendulum inertia or gravity), for
        the actuator's own output impedance (with ``external_torque``). ``leaf``: the pendulum inertia is lumped into :class:`GearedDrive` and its gravity is a
        :class:`PendulumGravity`; ``multibody``: the pendulum (inertia and gravity) is the
        revolute joint ``hip_joint`` of :func:`diagrams.multibody.pendulum_sdf` of
        ``params.pendulum`` in a MultibodyPlant,
        connected with :func:`diagrams.multibody.add_joint_actuators`. A rigid gear couples the
        rotor to the joint, so the rotor and gearbox inertias go into the plant as the joint
        actuator's reflected rotor inertia and
        :class:`~drake_actuators.mechanical.gear_torque.GearJointTorque` applies eq. (5) without
        inertia terms. Identical to ``leaf`` for a lossless gear (tested to 1e-12);
        with the Table 3 map the leaf model also weighs the rotor's inertial torque by f.
    params : CPEAParams
        Keyword-only, required (the paper's set:
        :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_CPEA`).
    end_stops : bool
        Include the end stops (no effect inside their range; off saves evaluations).
    open_loop_form : {"sampled", "continuous"}
        For ``controller="open_loop"``: the spring as the clutch (discrete) or as an affine law
        (so the open-loop plant can be linearized).
    external_torque : bool
        Export an input ``external_torque`` [N m] applied to the joint (added to the load torque;
        positive in the direction of positive angle): the torque a wearer or a test rig applies,
        e.g. for the output impedance ``tau / phi``. Not available with ``load="multibody"``
        (apply it to the plant's joint there).
    """
    from drake_actuators.params import check_flag, check_instance
    check_instance("build_cpea", "params", params, CPEAParams)
    check_flag("build_cpea", "end_stops", end_stops)
    check_flag("build_cpea", "external_torque", external_torque)
    if config not in CONFIGS:
        raise ValueError(f"config = {config!r} is not allowed: must be one of {CONFIGS}")
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of "
                         f"{CONTROLLERS}")
    if load not in LOADS:
        raise ValueError(f"load = {load!r} is not allowed: must be one of {LOADS}")
    if external_torque and load == "multibody":
        raise ValueError("external_torque=True is not available with load='multibody' (apply the "
                         "torque to the MultibodyPlant's joint); use load='leaf' or 'none'")
    if open_loop_form not in ("sampled", "continuous"):
        raise ValueError(f"open_loop_form = {open_loop_form!r} is not allowed: must be "
                         "'sampled' or 'continuous'")
    if controller == "ilc" and params.ilc is None:
        raise ValueError("controller = 'ilc' needs params.ilc (an ILCParams), got None")
    b = DiagramBuilder()
    drive = b.AddNamedSystem("drive", CurrentControlledDrive(params.drive))
    plant = None
    if load in ("leaf", "none"):
        gear = b.AddNamedSystem("geared_drive", GearedDrive(
            params.gear, params.load_inertia if load == "leaf" else 0.0))
        q_port, w_port = gear.GetOutputPort("angle"), gear.GetOutputPort("angular_velocity")
    else:
        gear, plant, q_port, w_port = _add_multibody_load(b, params)
    b.Connect(drive.GetOutputPort("torque"), gear.GetInputPort("motor_torque"))
    b.Connect(gear.GetOutputPort("motor_angular_velocity"), drive.GetInputPort("angular_velocity"))

    spring_form = controller if controller != "open_loop" else (
        "open_loop_continuous" if open_loop_form == "continuous" else "sampled")
    spring, spring_torque = _add_spring(b, params, config, spring_form)
    torques = []
    if spring is not None:
        if isinstance(spring, AffineSystem):
            b.Connect(q_port, spring.get_input_port())
        else:
            b.Connect(q_port, spring.GetInputPort("angle"))
            b.Connect(w_port, spring.GetInputPort("angular_velocity"))
        torques.append(spring_torque)
    if load == "leaf":
        grav = b.AddNamedSystem("gravity", PendulumGravity(params.pendulum))
        b.Connect(q_port, grav.GetInputPort("angle"))
        torques.append(grav.GetOutputPort("torque"))
    if end_stops and params.end_stops is not None:
        stops = b.AddNamedSystem("end_stops", EndStops(params.end_stops))
        b.Connect(q_port, stops.GetInputPort("angle"))
        b.Connect(w_port, stops.GetInputPort("angular_velocity"))
        torques.append(stops.GetOutputPort("torque"))
    if external_torque:
        ext = b.AddNamedSystem("external_torque", PassThrough(1))
        b.ExportInput(ext.get_input_port(), "external_torque")
        torques.append(ext.get_output_port())
    if torques:
        add = b.AddNamedSystem("load_torque", Adder(len(torques), 1))
        for i, p in enumerate(torques):
            b.Connect(p, add.get_input_port(i))
        b.Connect(add.get_output_port(), gear.GetInputPort("load_torque"))
    else:
        zero = b.AddNamedSystem("load_torque", ConstantVectorSource(np.zeros(1)))
        b.Connect(zero.get_output_port(), gear.GetInputPort("load_torque"))

    cmd = b.AddNamedSystem("current_command", PassThrough(1))
    b.Connect(cmd.get_output_port(), drive.GetInputPort("current_command"))
    ilc = None
    if controller == "open_loop":
        b.ExportInput(cmd.get_input_port(), "current_command")
    else:
        ref = b.AddNamedSystem("angle_reference", PassThrough(1))
        b.ExportInput(ref.get_input_port(), "angle_reference")
        if controller == "ilc":
            ilc = b.AddNamedSystem("ilc", IterativeLearningController(params.ilc))
            b.Connect(ref.get_output_port(), ilc.GetInputPort("reference"))
            b.Connect(q_port, ilc.GetInputPort("measurement"))
            phi_cmd = b.AddNamedSystem("angle_command", Adder(2, 1))
            b.Connect(ref.get_output_port(), phi_cmd.get_input_port(0))
            b.Connect(ilc.GetOutputPort("learned_input"), phi_cmd.get_input_port(1))
            cmd_port = phi_cmd.get_output_port()
        else:
            cmd_port = ref.get_output_port()
        if controller == "continuous":
            ctrl = b.AddNamedSystem("cascade", continuous_cascade(params.gains, params.gear.ratio))
            from pydrake.systems.primitives import Multiplexer
            mux = b.AddNamedSystem("cascade_inputs", Multiplexer([1, 1, 1]))
            b.Connect(mux.get_output_port(), ctrl.get_input_port())
            b.Connect(cmd_port, mux.get_input_port(0))
            b.Connect(q_port, mux.get_input_port(1))
            b.Connect(gear.GetOutputPort("motor_angular_velocity"), mux.get_input_port(2))
            b.Connect(ctrl.get_output_port(), cmd.get_input_port())
        else:
            ctrl = b.AddNamedSystem("cascade", CascadeController(
                params.gains, params.gear.ratio, params.drive.current_limit, params.sample_period))
            b.Connect(cmd_port, ctrl.GetInputPort("angle_command"))
            b.Connect(q_port, ctrl.GetInputPort("angle"))
            b.Connect(gear.GetOutputPort("motor_angular_velocity"),
                      ctrl.GetInputPort("motor_angular_velocity"))
            b.Connect(ctrl.GetOutputPort("current_command"), cmd.get_input_port())

    b.ExportOutput(q_port, "angle")
    b.ExportOutput(w_port, "angular_velocity")
    b.ExportOutput(gear.GetOutputPort("motor_angular_velocity"), "motor_angular_velocity")
    b.ExportOutput(drive.GetOutputPort("current"), "motor_current")
    b.ExportOutput(cmd.get_output_port(), "current_command")
    b.ExportOutput(drive.GetOutputPort("voltage"), "motor_voltage")
    b.ExportOutput(drive.GetOutputPort("electrical_power"), "electrical_power")
    b.ExportOutput(drive.GetOutputPort("loss_power"), "copper_loss_power")
    b.ExportOutput(gear.GetOutputPort("mechanical_power_in"), "motor_mechanical_power")
    b.ExportOutput(gear.GetOutputPort("output_torque"), "gear_output_torque")
    jp = b.AddNamedSystem("joint_power", ShaftPower())
    b.Connect(gear.GetOutputPort("output_torque"), jp.GetInputPort("torque"))
    b.Connect(w_port, jp.GetInputPort("angular_velocity"))
    b.ExportOutput(jp.GetOutputPort("power"), "joint_power")
    if spring_torque is not None:
        b.ExportOutput(spring_torque, "spring_torque")
    else:
        z = b.AddNamedSystem("no_spring", ConstantVectorSource(np.zeros(1)))
        b.ExportOutput(z.get_output_port(), "spring_torque")
    if ilc is not None:
        b.ExportOutput(ilc.GetOutputPort("learned_input"), "learned_input")
        b.ExportOutput(cmd_port, "angle_command")
        b.ExportOutput(ilc.GetOutputPort("last_cycle_rmse"), "ilc_last_rmse")
    d = b.Build()
    d.set_name(f"cpea_{config}_{controller}_{load}")
    return annotate(d, "build_cpea", {"config": config, "controller": controller, "load": load,
                                      "external_torque": bool(external_torque)}, CPEA_PORTS)


def _add_multibody_load(b, params: CPEAParams):
    """The pendulum ``params.pendulum`` as the joint ``hip_joint`` of
    :func:`diagrams.multibody.pendulum_sdf`, wrapped in a sub-Diagram
    ``geared_drive`` with GearedDrive's port names (inputs ``motor_torque``, ``load_torque``;
    outputs ``angle``, ``angular_velocity``, ``motor_angular_velocity``, ``output_torque``,
    ``mechanical_power_in``), connected through :func:`diagrams.multibody.add_joint_actuators`.
    The plant's actuator gets the drive's reflected inertia (rotor inertia ``J_m + J_g/r_g^2``,
    gear ratio ``r_g``); gravity is the plant's. Returns ``(wrapper, plant, angle, velocity)``."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from diagrams.multibody import JointDrive, add_joint_actuators, pendulum_sdf
    p = params.gear
    ib = DiagramBuilder()
    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModelsFromString(
        pendulum_sdf(params.pendulum, name="pendulum", joint_name="hip_joint"), "sdf")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -params.pendulum.g])
    plant.Finalize()
    plant.set_name("plant")
    act = plant.get_joint_actuator(plant.GetJointActuatorIndices()[0])
    act.set_default_gear_ratio(p.ratio)
    act.set_default_rotor_inertia(p.rotor_inertia + p.gearbox_inertia / p.ratio ** 2)
    ib.AddSystem(plant)
    gt = ib.AddNamedSystem("gear_torque", GearJointTorque(p))
    res = add_joint_actuators(ib, plant, {"hip_joint": JointDrive(
        gt, torque_output="joint_torque", angle_input="angle",
        velocity_input="angular_velocity")})
    ib.ExportInput(gt.GetInputPort("motor_torque"), "motor_torque")
    ib.ExportInput(gt.GetInputPort("load_torque"), "load_torque")
    ib.ExportOutput(res.angle_outputs["hip_joint"], "angle")
    ib.ExportOutput(res.velocity_outputs["hip_joint"], "angular_velocity")
    for n in ("motor_angular_velocity", "output_torque", "mechanical_power_in", "efficiency"):
        ib.ExportOutput(gt.GetOutputPort(n), n)
    w = ib.Build()
    w.set_name("geared_drive")
    b.AddSystem(w)
    return w, plant, w.GetOutputPort("angle"), w.GetOutputPort("angular_velocity")


def holding_current(params: CPEAParams, config: str, phi0: float) -> float:
    """Current [A] that holds the load at rest at ``phi0`` (gravity minus spring, through the
    gear in the forward branch at the efficiency f(0, tau))."""
    tau_g = params.pendulum.gravity_gain * np.sin(phi0)
    tau_s = 0.0
    if config == "engaged":
        tau_s = params.spring.stiffness * (params.spring.fixed_equilibrium - phi0)
    need = tau_g - tau_s                      # the gear must supply this on the load
    # at rest w = 0: forward branch tau_out = T f(0, tau_out) -> T = tau_out / f
    f = float(efficiency(params.gear, 0.0, need))
    T = need / f
    return T / (params.gear.ratio * params.drive.torque_constant)


def rest_point(diagram: Diagram, params: CPEAParams, config: str,
               phi0: float) -> dict[str, dict[str, Any]]:
    """Operating point ``at`` for :func:`analysis.linearization.linearize` of the open-loop diagram:
    at rest at ``phi0`` with the holding current (an equilibrium)."""
    i0 = holding_current(params, config, phi0)
    v0 = params.drive.resistance * i0
    out = {}
    for o in state_owners(diagram, "continuous"):
        name = o.path.split("/")[-1]
        if name == "drive":
            out[o.path] = np.array([i0, v0 / params.drive.ki])
        elif name == "geared_drive":
            out[o.path] = np.array([phi0, 0.0])
    return dict(inputs={"current_command": i0}, state=out)
