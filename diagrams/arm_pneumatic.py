"""The pneumatic (PA) and hybrid pneumatic-electric (HPEA) actuators of the arm-collision study.

Source: "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study": plant Section 3.4 (eqs. 10-21), controllers Section 5.3 (eqs. 54-76), reactions Section
5.4, parameters Section 6.1 item 3, sensor noise and model error Section 6.2.

:class:`PneumaticArmActuator` implements :class:`diagrams.arm_actuator.ArmActuator`: ``add_to``
adds, with ``ctx.prefix + name`` prefixed names (``name`` = ``"pa"`` or ``"hpea"``)::

    reaction, desired, measured_angle --> PneumaticPositionController (1 kHz, eqs. 54-69)
         voltage [2] (and motor_torque for the HPEA) --> PneumaticRotaryActuator (eqs. 10-21)
         pressure [2] --> PressureSensor (0.1 % uniform noise, seed ctx.seed) --> controller
    angle, angular_velocity (joint 1) --> actuator --> torque = tau_A1 - tau_F1 (to joint 1)

``add_to`` returns :class:`~diagrams.arm_actuator.ArmActuatorPorts` with ``inertia = 0`` (eq. 7:
the pistons, rods, gears and the HPEA rotor are negligible) and the extra outputs ``pressure``
(true P_1, P_2), ``measured_pressure``, ``desired_pressure``, ``valve_command`` (u_1, u_2),
``actuator_torque`` (tau_A1), ``pneumatic_torque`` (tau_P1), ``friction_torque`` (tau_F1),
``estimated_friction_torque`` (eq. 55), ``desired_torque`` (tau_p1d) and, for the HPEA,
``motor_torque`` (the controller's tau_M,HPEA).

The returned ports carry one optional extra input, ``ports.load_torque`` (the actuator's
``load_torque``): the other torques acting on joint 1 in its positive direction (the contact
torque fed to the joint, ``-L_1 F``). Connected, the seal friction holds the shaft against the
head in its stuck state (eq. 21 with the full driving torque); unconnected it is 0 (eq. 21 with
``tau_A1`` only), the arm then chatters at the edge of the Karnopp stick band while pressed
against a head: the same maximum impact forces (to 0.1 N in the constrained runs) but 1.3-3x
more integrator steps.

The controller is tuned from the ``ArmContext``: ``I_hat = ctx.link_inertia`` (eq. 7),
``f_bw``, ``zeta``, sample period, friction estimates ``ctx.friction_estimate_factor`` (0.75) times
the plant's, and the velocity estimator starts at ``ctx.initial_angle``. The chamber pressures
start at ``P_1 = P_2 = (P_atm + P_s)/2``, the rest equilibrium of eqs. (67)-(68) (zero pneumatic
torque, closed valves).

The paper's PA and HPEA (:data:`diagrams.cases.arm_safety.PA_PARAMS`,
:data:`~diagrams.cases.arm_safety.HPEA_PARAMS`) and the values it leaves out
(:data:`~diagrams.cases.arm_safety.PNEUMATIC_ASSUMPTIONS`, each with its reason) are in its case
module.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from drake_actuators.control.pneumatic_control import (PneumaticControllerParams,
                                                       PneumaticPositionController,
                                                       pneumatic_gains)
from drake_actuators.params import check_positive, Params
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams, PneumaticRotaryActuator
from drake_actuators.sensors.pressure import PressureSensor, PressureSensorParams
from diagrams.arm_actuator import ArmActuatorPorts, ArmContext

__all__ = ["PneumaticArmParams", "PneumaticArmActuator"]

@dataclass(frozen=True)
class PneumaticArmParams(Params):
    """Everything the PA/HPEA plug-in needs besides the :class:`ArmContext`.

    Attributes
    ----------
    actuator : PneumaticActuatorParams
        The plant (the controller's model uses the same values, friction scaled by
        ``ArmContext.friction_estimate_factor``).
    sensor : PressureSensorParams
        The two pressure sensors (size, sample period and seed are taken from the ArmContext).
    velocity_cutoff_hz : float
        f_c [Hz] of the velocity estimator, > 0.
    pressure_rate_feedforward : bool
        Include dP_jd/dt in eq. (64).
    """

    actuator: PneumaticActuatorParams
    sensor: PressureSensorParams
    velocity_cutoff_hz: float
    pressure_rate_feedforward: bool

    def __post_init__(self):
        if not isinstance(self.actuator, PneumaticActuatorParams):
            raise ValueError(f"PneumaticArmParams.actuator = {self.actuator!r} is not allowed: "
                             "must be PneumaticActuatorParams")
        check_positive(self, "velocity_cutoff_hz", "Hz")


class PneumaticArmActuator:
    """The PA (``hybrid=False``) or HPEA (``hybrid=True``) as an arm-collision actuator.

    Parameters
    ----------
    hybrid : bool
        False: PA (name ``"pa"``); True: HPEA (name ``"hpea"``, motor loop eq. 57).
    params : PneumaticArmParams
        The plant and its sensors (the paper's: ``diagrams.cases.arm_safety.PA_PARAMS`` /
        ``HPEA_PARAMS``).
    """

    def __init__(self, hybrid: bool, params: PneumaticArmParams):
        if not isinstance(params, PneumaticArmParams):
            raise TypeError(f"PneumaticArmActuator: params must be PneumaticArmParams, got "
                            f"{type(params).__name__}")
        if hybrid and not params.actuator.motor_torque_limit > 0:
            raise ValueError("PneumaticArmActuator(hybrid=True): params.actuator."
                             "motor_torque_limit = 0 [N m] is not allowed: must be > 0 (the "
                             "paper's: diagrams.cases.arm_safety.HPEA_PARAMS)")
        self.hybrid = bool(hybrid)
        self.params = params
        self.name = "hpea" if hybrid else "pa"

    def controller_params(self, ctx: ArmContext) -> PneumaticControllerParams:
        """The controller's parameters for ``ctx`` (systematic tuning, eqs. 58-63, 74-76)."""
        gains = pneumatic_gains(ctx.link_inertia, ctx.bandwidth_hz, ctx.damping_ratio)
        return PneumaticControllerParams(
            actuator=self.params.actuator, gains=gains, inertia_estimate=ctx.link_inertia,
            hybrid=self.hybrid, friction_estimate_factor=ctx.friction_estimate_factor,
            sample_period=ctx.sample_period, velocity_cutoff_hz=self.params.velocity_cutoff_hz,
            initial_angle=ctx.initial_angle,
            pressure_rate_feedforward=self.params.pressure_rate_feedforward)

    def add_to(self, builder, ctx: ArmContext) -> ArmActuatorPorts:
        """Add the actuator, its pressure sensors and its controller; see the module docstring."""
        pre = f"{ctx.prefix}{self.name}"
        act = builder.AddSystem(PneumaticRotaryActuator(self.params.actuator))
        act.set_name(f"{pre}_actuator")
        sensor = builder.AddSystem(PressureSensor(dataclasses.replace(
            self.params.sensor, size=2, sample_period=ctx.sample_period, seed=int(ctx.seed))))
        sensor.set_name(f"{pre}_pressure_sensor")
        ctl = builder.AddSystem(PneumaticPositionController(self.controller_params(ctx)))
        ctl.set_name(f"{pre}_controller")
        builder.Connect(act.GetOutputPort("pressure"), sensor.GetInputPort("pressure"))
        builder.Connect(sensor.GetOutputPort("pressure"), ctl.GetInputPort("pressure"))
        builder.Connect(ctl.GetOutputPort("voltage"), act.GetInputPort("voltage"))
        outputs = {
            "pressure": act.GetOutputPort("pressure"),
            "measured_pressure": sensor.GetOutputPort("pressure"),
            "desired_pressure": ctl.GetOutputPort("desired_pressure"),
            "valve_command": ctl.GetOutputPort("voltage"),
            "actuator_torque": act.GetOutputPort("actuator_torque"),
            "pneumatic_torque": act.GetOutputPort("pneumatic_torque"),
            "friction_torque": act.GetOutputPort("friction_torque"),
            "estimated_friction_torque": ctl.GetOutputPort("estimated_friction_torque"),
            "desired_torque": ctl.GetOutputPort("desired_torque"),
        }
        if self.hybrid:
            builder.Connect(ctl.GetOutputPort("motor_torque"), act.GetInputPort("motor_torque"))
            outputs["motor_torque"] = ctl.GetOutputPort("motor_torque")
        ports = ArmActuatorPorts(torque=act.GetOutputPort("torque"),
                                 angle=act.GetInputPort("angle"),
                                 angular_velocity=act.GetInputPort("angular_velocity"),
                                 measured_angle=ctl.GetInputPort("measured_angle"),
                                 desired=ctl.GetInputPort("desired"),
                                 reaction=ctl.GetInputPort("reaction"),
                                 inertia=0.0, outputs=outputs)
        # optional extra input (not part of the ArmActuatorPorts fields): the other torques on
        # joint 1 (the contact torque), for the stuck case of the seal friction
        ports.load_torque = act.GetInputPort("load_torque")
        return ports
