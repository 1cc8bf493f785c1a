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

Values the paper leaves out are in :data:`ASSUMPTIONS` (each marked with its reason).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from drake_actuators.control.pneumatic_control import (ASSUMED_VELOCITY_CUTOFF_HZ,
                                                       PneumaticControllerParams,
                                                       PneumaticPositionController,
                                                       pneumatic_gains)
from drake_actuators.params import check_positive, Params
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams, PneumaticRotaryActuator
from drake_actuators.pneumatic.valve import (AIR_GAS_CONSTANT, ARM_SAFETY_VALVE,
                                             ASSUMED_AIR_TEMPERATURE)
from drake_actuators.sensors.pressure import ARM_SAFETY_PRESSURE_SENSOR, PressureSensorParams
from drake_actuators.sensors.pressure import PressureSensor
from diagrams.arm_actuator import ArmActuatorPorts, ArmContext

__all__ = ["PneumaticArmParams", "PA_PARAMS", "HPEA_PARAMS", "ASSUMPTIONS",
           "PneumaticArmActuator", "ASSUMED_DEAD_VOLUME", "ASSUMED_STROKE"]

#: Dead volume of each chamber group [m^3] (ports, cushions, tubing of both cylinders):
#: *assumed* 2e-5 m^3 (20 cm^3), about 6 % of the group's swept volume A_g * stroke.
ASSUMED_DEAD_VOLUME = 2e-5
#: Rack stroke [m]: the 75 mm stroke of the SMC CQ2A40TN-75DMZ cylinders named in Section 6.1
#: (the "-75" of the part number); theta = 0 is taken at the CG-1 end of the stroke, so the
#: stroke spans theta in [0, 0.075 / r_p] = [0, 2.38] rad, which contains the trajectory
#: (0.39 ... 1.8 rad). Beyond it the pistons rest on their end caps (the chamber volumes stay at
#: the dead volume, :class:`~drake_actuators.pneumatic.actuator.PneumaticRotaryActuator`'s "End of
#: stroke"): a withdraw reaction (WTA) drives the arm past theta = 0 about 0.6 s after the impact.
ASSUMED_STROKE = 0.075
#: Half-width of the seal-friction stick band on the rack [m/s]: *assumed* 1e-4 m/s
#: (3.2 mrad/s at the joint), small against the trajectory's 0.067 m/s rack speed at the
#: collision and large against one integration step's velocity change.
ASSUMED_STICK_VELOCITY = 1e-4


def _A(value, unit, reason):
    return dict(value=value, unit=unit, reason=reason)


#: Values the paper leaves out (value, unit, reason), in the format of
#: :data:`diagrams.arm_safety.ASSUMPTIONS`.
ASSUMPTIONS = {
    "temperature": _A(ASSUMED_AIR_TEMPERATURE, "K", "not given; 20 degC room/supply air, used "
                      "in the orifice flow (1/sqrt(T)) and the chamber law (R T)"),
    "supply_pressure_absolute": _A(ARM_SAFETY_VALVE.supply_pressure, "Pa", "Section 6.1 gives "
                                   "P_s = 6 bar; taken as the absolute pressure of eqs. 17-19 and "
                                   "67-68 (as gauge it would be 7.01e5 Pa abs, +20 % torque)"),
    "atmospheric_pressure": _A(ARM_SAFETY_VALVE.atmospheric_pressure, "Pa", "standard atmosphere"),
    "gas_constant": _A(AIR_GAS_CONSTANT, "J/(kg K)", "the paper's 'universal gas constant' R is "
                       "air's specific gas constant: its C1, C2 match R = 287 to 0.1 %"),
    "dead_volume": _A(ASSUMED_DEAD_VOLUME, "m^3", "V_01 (and V_02 - A_g stroke) not given; "
                      "ports, cushions and tubing of two 40 mm cylinders"),
    "stroke": _A(ASSUMED_STROKE, "m", "from the cylinder part number CQ2A40TN-75DMZ; theta = 0 at "
                 "the CG-1 end, so V_01 = dead volume, V_02 = dead volume + A_g stroke; beyond "
                 "the stroke each chamber keeps its dead volume (piston on its end cap; no "
                 "end-stop force on the shaft)"),
    "stick_velocity": _A(ASSUMED_STICK_VELOCITY, "m/s", "Karnopp band for the v = 0 cases of eq. "
                         "21 (a continuous integrator never lands on v = 0)"),
    "viscous_friction_on_rack": _A(355.0, "N s/m", "eq. 21 prints C_vf theta_dot; read as "
                                   "r_p C_vf (r_p theta_dot) (linear units of C_vf; otherwise the "
                                   "friction would be 10x the actuator's torque)"),
    "hpea_stuck_friction": _A(None, "", "the stuck case of eq. 21 balances tau_P1 + tau_M,HPEA "
                              "(eq. 21 names F_p, written for the PA)"),
    "velocity_cutoff": _A(ASSUMED_VELOCITY_CUTOFF_HZ, "Hz", "first-order low pass after the "
                          "backward difference of the encoder angle; not given"),
    "pressure_rate_feedforward": _A(True, "", "eq. 64's first term read as dP_jd/dt (eq. 71), "
                                    "computed analytically like the SEA's eq. 41"),
    "mu_d": _A("current", "", "mu_dj of eq. 66 = eq. 17 at the sensed chamber pressure for the "
               "direction of the desired flow (exact valve inverse, as eq. 72 assumes), floored "
               "at 1e-3 of the choked value"),
    "noise_reading": _A(ARM_SAFETY_PRESSURE_SENSOR.relative_noise, "-", "0.1 % of the reading, "
                        "uniform in [-0.1 %, +0.1 %], a new sample every controller period"),
    "valve_regularisation": _A(ARM_SAFETY_VALVE.regularisation, "-", "signed root of eq. 17 at "
                               "equal pressures (about 200 Pa); flow exactly 0 there"),
    "anti_windup": _A(False, "", "no anti-windup on the pressure integrals (the paper states "
                      "none); integrals frozen only during TAO/WTA"),
}


@dataclass(frozen=True)
class PneumaticArmParams(Params):
    """Everything the PA/HPEA plug-in needs besides the :class:`ArmContext`.

    Attributes
    ----------
    actuator : PneumaticActuatorParams
        The plant (the controller's model uses the same values, friction scaled by
        ``ArmContext.friction_estimate_factor``).
    sensor : PressureSensorParams
        The two pressure sensors (sample period and seed are taken from the ArmContext).
    velocity_cutoff_hz : float
        f_c [Hz] of the velocity estimator, > 0.
    pressure_rate_feedforward : bool
        Include dP_jd/dt in eq. (64).
    """

    actuator: PneumaticActuatorParams
    sensor: PressureSensorParams = ARM_SAFETY_PRESSURE_SENSOR
    velocity_cutoff_hz: float = ASSUMED_VELOCITY_CUTOFF_HZ
    pressure_rate_feedforward: bool = ASSUMPTIONS["pressure_rate_feedforward"]["value"]

    def __post_init__(self):
        if not isinstance(self.actuator, PneumaticActuatorParams):
            raise ValueError(f"PneumaticArmParams.actuator = {self.actuator!r} is not allowed: "
                             "must be PneumaticActuatorParams")
        check_positive(self, "velocity_cutoff_hz", "Hz")


_AG, _RP = 0.0044, 0.0315
#: The PA of Section 6.1 item 3: A_g = 0.0044 m^2 (two SMC CQ2A40TN-75DMZ cylinders),
#: r_p = 0.0315 m, F_c = 104 N, F_s = 144 N, C_vf = 355 N s/m, the LS-V05s valve
#: (:data:`drake_actuators.pneumatic.valve.ARM_SAFETY_VALVE`: A_vgain = 2e-6 m^2/V, C1 = 0.0404,
#: C2 = 0.156, Cf = 0.539, P_s = 6 bar, u_valvemax = 10 V); no motor. Volumes: assumed, see
#: :data:`ASSUMPTIONS`.
PA_PARAMS = PneumaticArmParams(actuator=PneumaticActuatorParams(
    valve=ARM_SAFETY_VALVE, piston_area=_AG, pinion_radius=_RP,
    volume_1_at_zero=ASSUMED_DEAD_VOLUME,
    volume_2_at_zero=ASSUMED_DEAD_VOLUME + _AG * ASSUMED_STROKE,
    coulomb_friction=104.0, static_friction=144.0,
    viscous_friction=ASSUMPTIONS["viscous_friction_on_rack"]["value"],   # C_vf, read on the rack
    stick_velocity=ASSUMED_STICK_VELOCITY, motor_torque_limit=0.0, stroke=ASSUMED_STROKE))

#: The HPEA: the PA plus the MTI T0852J0001 brushless direct-drive motor,
#: tau_M,HPEA,max = 11.6 N m (Section 6.1 item 3).
HPEA_PARAMS = dataclasses.replace(
    PA_PARAMS, actuator=dataclasses.replace(PA_PARAMS.actuator, motor_torque_limit=11.6))


class PneumaticArmActuator:
    """The PA (``hybrid=False``) or HPEA (``hybrid=True``) as an arm-collision actuator.

    Parameters
    ----------
    hybrid : bool
        False: PA (name ``"pa"``); True: HPEA (name ``"hpea"``, motor loop eq. 57).
    params : PneumaticArmParams or None
        None gives :data:`PA_PARAMS` or :data:`HPEA_PARAMS` by ``hybrid``.
    """

    def __init__(self, hybrid: bool = False, params: PneumaticArmParams | None = None):
        if params is None:
            params = HPEA_PARAMS if hybrid else PA_PARAMS
        if not isinstance(params, PneumaticArmParams):
            raise TypeError(f"PneumaticArmActuator: params must be PneumaticArmParams, got "
                            f"{type(params).__name__}")
        if hybrid and not params.actuator.motor_torque_limit > 0:
            raise ValueError("PneumaticArmActuator(hybrid=True): params.actuator."
                             "motor_torque_limit = 0 [N m] is not allowed: must be > 0 (use "
                             "HPEA_PARAMS)")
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
