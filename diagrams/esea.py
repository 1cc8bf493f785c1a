"""Electric series elastic actuator (ESEA) under PID force control.

Paper: Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison", in *Recent Advances in Robotic Systems* (2016), DOI 10.5772/63573, Section 2
(model eqs. (1)-(6), block diagram Fig. 14, parameters Table 1, gains Table 2) and Section 4
(comparison set-up, Figs. 23-27).

Signal flow (Fig. 14, with the causality of the design card)::

    force_reference -> (+) -> PID -> voltage -> DCMotor -> angle, w -> RotaryToLinear -> x1, v1
                        ^-                            ^ load_torque <- torque <- force (on the nut)
                        |                                                          |
                        +--------- force <- SpringDamper (a: nut, b: arm) <--------+
                                              ^ position_b, velocity_b <- arm | ground | imposed

The motor's rotor inertia is the paper's total J_T of eq. (3) (rotor, gear, screw and the nut
sub-assembly reflected through ``n p / 2 pi``); C_T of eq. (4) likewise. The measured force
``force`` is the spring's compression force (spring-deflection sensing, Sec. 4.2.5).

Exported ports
--------------
inputs: ``force_reference`` [N] (closed loop) or ``voltage`` [V] (``controller="open_loop"``,
the plant G(s) the PID is tuned on); ``load_velocity`` [m/s] when ``load_mode="imposed"``;
``load_position`` [m], ``load_velocity`` [m/s] when ``load_mode="external"``.
outputs: ``force`` [N], ``voltage`` [V], ``motor_angle`` [rad], ``motor_angular_velocity``
[rad/s], ``motor_current`` [A], ``nut_position`` [m], ``nut_velocity`` [m/s], ``arm_position``
[m], ``arm_velocity`` [m/s], ``spring_deflection`` [m], ``electrical_power`` [W],
``stored_energy`` [J] (motor + spring + arm), ``loss_power`` [W] (all dissipation); with
``load_mode="external"`` also ``load_force`` [N] (last: the spring's force on the outside load,
+x, equal to ``force``), and ``arm_position``/``arm_velocity`` repeat the load inputs.

The paper's parameter sets (Tables 1-2, the Section 2 and Section 4 set-ups) and our readings of
its ambiguous values are in the case :mod:`diagrams.cases.leal_junior_2016`
(``ESEA_ASSUMPTIONS``, the one place for them); in short:

* gear ratio "n = 0.001" with "p = 0.003 m": read literally, ``n p / 2 pi = 4.8e-7 m/rad`` and the
  stated 13.4 cm/s continuous speed would need 2.8e5 rad/s of a 48 V motor whose no-load speed is
  48/0.1469 = 327 rad/s. We read ``n p = 3 mm/rev`` (n = 1: the 0.001 converts the pitch from mm
  to m), which gives a no-load nut speed of 15.6 cm/s, consistent with 13.4 cm/s under load.
* two stiffnesses: the spring "K = 3.27e4 N/m" is the series spring of Section 2; "K_H = 3.336e6
  N/m (arm and load)" is the value Section 4 gives "for both actuators" (3.336e3 kN/m).
* the PID output is the armature voltage [V per N of force error] (Fig. 14), with a derivative
  filter pole at ``gains.derivative_filter_frequency`` (the paper's eq. (8) is ideal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_actuators.params import Params
from drake_actuators.control.pid import PidGains
from drake_actuators.electrical.dc_motor import DCMotor, DCMotorParams
from drake_actuators.mechanical.mass import MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.mechanical.transmission import RotaryToLinearParams, RotaryToLinearTransmission
from diagrams.ports import SEA_JOINT_DRIVE, SEA_PORTS, annotate
from diagrams.sea_common import (CONTROLLER_FORMS, LOAD_MODES, SAMPLE_PERIOD,
                                 add_force_controller, check_sea_builder_args, resolve_load_mode,
                                 add_spring_and_load, export_energy, export_load_force,
                                 export_load_inputs)

__all__ = ["ESEAParams", "build_esea", "add_motor_ball_screw"]


@dataclass(frozen=True)
class ESEAParams(Params):
    """Everything :func:`build_esea` needs.

    Attributes
    ----------
    motor : DCMotorParams
        Armature and total reflected inertia/friction (eqs. (1)-(4)).
    transmission : RotaryToLinearParams
        Gearbox + ball screw, ``n p / 2 pi``.
    spring : SpringDamperParams
        Series elastic element K, C.
    arm : MassParams or None
        Movable arm M with the load interface K_L, C_L (eq. (6)); needed when the diagram is
        built with the load mode ``"interface"`` (checked by :func:`build_esea` on the load mode
        it builds, ``params.load_mode`` or its ``load_mode`` override, so
        ``build_esea(P.replace(arm=None), load_mode="external")`` is allowed).
    gains : PidGains
        Force PID (V per N).
    supply_voltage : float
        [V] > 0: the drive saturates the armature voltage at +-supply_voltage in the sampled form.
    load_mode : str
        Default load side: ``"interface"``, ``"fixed"``, ``"imposed"`` or ``"external"`` (see
        :mod:`diagrams.sea_common`).
    """

    motor: DCMotorParams
    transmission: RotaryToLinearParams
    spring: SpringDamperParams
    arm: MassParams | None
    gains: PidGains
    supply_voltage: float
    load_mode: str = "interface"

    def __post_init__(self):
        if self.load_mode not in LOAD_MODES:
            raise ValueError(f"ESEAParams.load_mode = {self.load_mode!r} is not allowed: "
                             f"must be one of {LOAD_MODES}")
        if not (np.isfinite(self.supply_voltage) and self.supply_voltage > 0):
            raise ValueError(f"ESEAParams.supply_voltage = {self.supply_voltage!r} [V] is not "
                             "allowed: must be > 0")





def add_motor_ball_screw(builder: DiagramBuilder, motor: DCMotorParams,
                         transmission: RotaryToLinearParams, prefix: str = ""
                         ) -> tuple[DCMotor, RotaryToLinearTransmission]:
    """Add a DC motor driving a gearbox + ball screw; returns (motor, transmission).

    The caller connects the motor's ``voltage`` input and the transmission's ``force`` input (the
    force acting on the nut); the transmission's reaction torque is wired to the motor here.
    """
    m = builder.AddNamedSystem(prefix + "motor", DCMotor(motor))
    t = builder.AddNamedSystem(prefix + "ball_screw", RotaryToLinearTransmission(transmission))
    builder.Connect(m.GetOutputPort("angle"), t.GetInputPort("angle"))
    builder.Connect(m.GetOutputPort("angular_velocity"), t.GetInputPort("angular_velocity"))
    builder.Connect(t.GetOutputPort("torque"), m.GetInputPort("load_torque"))
    return m, t


def build_esea(params: ESEAParams, controller: str = "continuous",
               load_mode: str | None = None, sample_period: float | None = None,
               delay_steps: int = 0, anti_windup: str | None = None,
               tracking_time: float | None = None) -> Diagram:
    """Build the force-controlled ESEA of Fig. 14.

    Parameters
    ----------
    params : ESEAParams
        The actuator, e.g. the paper's Section 2 set-up
        :data:`diagrams.cases.leal_junior_2016.LEAL_JUNIOR_2016_ESEA`.
    controller : {"continuous", "sampled", "open_loop"}
        ``continuous``: PID as a continuous LinearSystem (for linearization);
        ``sampled``: zero-order hold at ``sample_period``, discretized PID, optional delay, voltage
        saturated at +-supply_voltage (for time simulation); ``open_loop``: no controller, the
        exported input is the armature ``voltage`` (the plant the PID is tuned on).
    load_mode : {"interface", "fixed", "imposed", "external"}, optional
        Overrides ``params.load_mode``.
    sample_period : float, optional
        [s], default :data:`diagrams.sea_common.SAMPLE_PERIOD` (10 kHz).
    delay_steps : int
        Extra computation delay in samples (sampled form only).
    anti_windup : {None, "clamping", "back_calculation"}
        Anti-windup of the sampled PID saturated at +-supply_voltage. ``None`` (default):
        none, as in the paper; see :func:`drake_actuators.control.pid.add_pid`.
    tracking_time : float, optional
        T_t [s] of ``"back_calculation"`` (default sqrt(T_i T_d) of the gains).
    """
    check_sea_builder_args("build_esea", params, ESEAParams, controller, sample_period, delay_steps,
                           anti_windup, tracking_time)
    mode = resolve_load_mode(params, load_mode)
    if controller not in CONTROLLER_FORMS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of "
                         f"{CONTROLLER_FORMS}")
    b = DiagramBuilder()
    motor, screw = add_motor_ball_screw(b, params.motor, params.transmission)
    load = add_spring_and_load(b, params.spring, mode, params.arm)
    spring = load["spring"]
    b.Connect(screw.GetOutputPort("position"), spring.GetInputPort("position_a"))
    b.Connect(screw.GetOutputPort("velocity"), spring.GetInputPort("velocity_a"))
    b.Connect(spring.GetOutputPort("force"), screw.GetInputPort("force"))

    period = sample_period if sample_period is not None else SAMPLE_PERIOD
    volt = add_force_controller(b, params.gains, controller, spring.GetOutputPort("force_b"),
                                motor.GetInputPort("voltage"), params.supply_voltage, period,
                                delay_steps, anti_windup=anti_windup,
                                tracking_time=tracking_time)
    export_load_inputs(b, load)

    b.ExportOutput(spring.GetOutputPort("force_b"), "force")
    b.ExportOutput(volt.get_output_port(), "voltage")
    b.ExportOutput(motor.GetOutputPort("angle"), "motor_angle")
    b.ExportOutput(motor.GetOutputPort("angular_velocity"), "motor_angular_velocity")
    b.ExportOutput(motor.GetOutputPort("current"), "motor_current")
    b.ExportOutput(screw.GetOutputPort("position"), "nut_position")
    b.ExportOutput(screw.GetOutputPort("velocity"), "nut_velocity")
    b.ExportOutput(load["load_position"], "arm_position")
    b.ExportOutput(load["load_velocity"], "arm_velocity")
    b.ExportOutput(spring.GetOutputPort("deflection"), "spring_deflection")
    b.ExportOutput(motor.GetOutputPort("electrical_power"), "electrical_power")
    stores = [motor.GetOutputPort("stored_energy"), spring.GetOutputPort("stored_energy")]
    losses = [motor.GetOutputPort("loss_power"), spring.GetOutputPort("loss_power"),
              screw.GetOutputPort("loss_power")]
    export_energy(b, stores, losses, load)
    export_load_force(b, load)
    d = b.Build()
    d.set_name("esea")
    return annotate(d, "build_esea", {"controller": controller, "load_mode": mode}, SEA_PORTS,
                    SEA_JOINT_DRIVE.format(builder="build_esea", name="esea"))
