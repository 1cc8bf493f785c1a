"""Hydraulic series elastic actuator (HSEA) under PID force control.

Paper: Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison" (2016), DOI 10.5772/63573, Section 3 (servo valve eq. (17), cylinder eq. (18), series
element and load eqs. (19)-(20), block diagram Fig. 20, parameters Table 3, gains Table 4) and
Section 4 (comparison set-up).

The paper's model is linear (load-pressure form). Ours is the physical model whose linearization
at the centred operating point (spool at null, both chambers at (P_s + P_t)/2, zero force) is that
form: a 4-way critically-centred servo valve with a first-order pilot stage and a spool saturation,
orifice flows from the supply and to the tank, two chambers with bulk modulus and internal leakage
(absolute pressures kept above the vapour floor), the piston force A (p_a - p_b)::

    force_reference -> (+) -> PID -> voltage -> ServoValve -> Q_a, Q_b -> HydraulicCylinder -> p_a, p_b
                        ^-                          ^ p_a, p_b <----------------+    | force A(p_a - p_b)
                        |                                                      x1, v1 |
                        |                               piston mass m <- (+) <-------+
                        +-- force <- SpringDamper (a: piston, b: arm) -> force (on a)-+
                                          ^ arm M on K_L, C_L | ground | imposed motion

Exported ports
--------------
inputs: ``force_reference`` [N] (or ``voltage`` [V] with ``controller="open_loop"``);
``load_velocity`` [m/s] when ``load_mode="imposed"``;
``load_position`` [m], ``load_velocity`` [m/s] when ``load_mode="external"``.
outputs: ``force`` [N], ``voltage`` [V], ``spool_position`` [-], ``pressure_a``, ``pressure_b`` [Pa],
``volume_flow_a`` [m^3/s], ``piston_position`` [m], ``piston_velocity`` [m/s], ``arm_position``,
``arm_velocity``, ``spring_deflection``, ``hydraulic_power`` [W] (the valve's load power
p_a Q_a + p_b Q_b delivered into the chambers), ``stored_energy`` [J], ``loss_power`` [W]; with
``load_mode="external"`` also ``load_force`` [N] (last: the spring's force on the load, +x).

The paper's parameter sets (Tables 3-4, the Section 3 and Section 4 set-ups) and everything it
leaves out or states ambiguously (``HSEA_ASSUMPTIONS``) are in the case
:mod:`diagrams.cases.leal_junior_2016`.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder

from drake_actuators.params import Params
from drake_actuators.control.pid import PidGains
from drake_actuators.hydraulic.cylinder import HydraulicCylinder, HydraulicCylinderParams
from drake_actuators.hydraulic.servo_valve import ServoValve, ServoValveParams
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.sensors.power import HydraulicPower
from diagrams.ports import SEA_JOINT_DRIVE, SEA_PORTS, annotate, connect
from diagrams.sea_common import (CONTROLLER_FORMS, LOAD_MODES, SAMPLE_PERIOD,
                                 add_force_controller, check_sea_builder_args, resolve_load_mode,
                                 add_spring_and_load, export_energy, export_load_force,
                                 export_load_inputs)

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import Any

__all__ = ["HSEAParams", "build_hsea", "add_valve_cylinder", "VALVE_COMMAND_RANGE"]

#: The command range [V] of the valve input: the sampled controller saturates its output at
#: +-VALVE_COMMAND_RANGE (the standard +-10 V servo-valve input; generic).
VALVE_COMMAND_RANGE = 10.0


@dataclass(frozen=True)
class HSEAParams(Params):
    """Everything :func:`build_hsea` needs.

    Attributes
    ----------
    valve : ServoValveParams
    cylinder : HydraulicCylinderParams
    piston : MassParams
        Piston + rod + action sub-assembly (eq. (19)'s m).
    spring : SpringDamperParams
        The series element (K_1, C_1 of Table 3 in Sec. 3).
    arm : MassParams or None
        Movable arm M on the load interface K_L, C_L (eq. (20)); needed when the diagram is built
        with the load mode ``"interface"`` (checked by :func:`build_hsea` after its
        ``load_mode`` override is applied).
    gains : PidGains
        Force PID (V per N).
    load_mode : str
        ``"interface"``, ``"fixed"``, ``"imposed"`` or ``"external"``.
    """

    valve: ServoValveParams
    cylinder: HydraulicCylinderParams
    piston: MassParams
    spring: SpringDamperParams
    arm: MassParams | None
    gains: PidGains
    load_mode: str = "interface"

    def __post_init__(self):
        if self.load_mode not in LOAD_MODES:
            raise ValueError(f"HSEAParams.load_mode = {self.load_mode!r} is not allowed: "
                             f"must be one of {LOAD_MODES}")





def add_valve_cylinder(builder: DiagramBuilder, valve: ServoValveParams,
                       cylinder: HydraulicCylinderParams, piston: MassParams, prefix: str = ""
                       ) -> dict[str, Any]:
    """Add servo valve -> cylinder -> piston mass; returns dict of the systems and ``force_in``.

    ``force_in`` is the Adder input (index 1) the caller connects to the external force on the
    piston (the spring's ``force``); the cylinder's force is already wired to index 0.
    """
    v = builder.AddNamedSystem(prefix + "servo_valve", ServoValve(valve))
    c = builder.AddNamedSystem(prefix + "cylinder", HydraulicCylinder(cylinder))
    m = builder.AddNamedSystem(prefix + "piston", Mass(piston))
    add = builder.AddNamedSystem(prefix + "piston_forces", Adder(2, 1))
    connect(builder, v, c, ["volume_flow_a", "volume_flow_b"])
    connect(builder, c, v, ["pressure_a", "pressure_b"])
    connect(builder, m, c, ["position", "velocity"])
    builder.Connect(c.GetOutputPort("force"), add.get_input_port(0))
    builder.Connect(add.get_output_port(), m.GetInputPort("force"))
    return {"valve": v, "cylinder": c, "piston": m, "force_in": add.get_input_port(1)}


def build_hsea(params: HSEAParams, controller: str = "continuous",
               load_mode: str | None = None, sample_period: float | None = None,
               delay_steps: int = 0, anti_windup: str | None = None,
               tracking_time: float | None = None) -> Diagram:
    """Build the force-controlled HSEA of Fig. 20 (arguments as :func:`diagrams.esea.build_esea`).

    ``params`` is the actuator, e.g. the paper's Section 3 set-up
    :data:`diagrams.cases.leal_junior_2016.LEAL_JUNIOR_2016_HSEA`. In the sampled form the
    controller output is saturated at the valve's +-:data:`VALVE_COMMAND_RANGE` V command range;
    ``anti_windup`` / ``tracking_time`` add anti-windup to it (default none, as in the paper).
    """
    check_sea_builder_args("build_hsea", params, HSEAParams, controller, sample_period, delay_steps,
                           anti_windup, tracking_time)
    mode = resolve_load_mode(params, load_mode)
    if controller not in CONTROLLER_FORMS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of "
                         f"{CONTROLLER_FORMS}")
    b = DiagramBuilder()
    h = add_valve_cylinder(b, params.valve, params.cylinder, params.piston)
    load = add_spring_and_load(b, params.spring, mode, params.arm)
    spring = load["spring"]
    piston = h["piston"]
    b.Connect(piston.GetOutputPort("position"), spring.GetInputPort("position_a"))
    b.Connect(piston.GetOutputPort("velocity"), spring.GetInputPort("velocity_a"))
    b.Connect(spring.GetOutputPort("force"), h["force_in"])

    period = sample_period if sample_period is not None else SAMPLE_PERIOD
    volt = add_force_controller(b, params.gains, controller, spring.GetOutputPort("force_b"),
                                h["valve"].GetInputPort("voltage"),
                                VALVE_COMMAND_RANGE, period, delay_steps,
                                anti_windup=anti_windup, tracking_time=tracking_time)
    export_load_inputs(b, load)

    c, v = h["cylinder"], h["valve"]
    pw = b.AddNamedSystem("hydraulic_power", HydraulicPower())
    connect(b, c, pw, ["pressure_a", "pressure_b"])
    connect(b, v, pw, ["volume_flow_a", "volume_flow_b"])

    b.ExportOutput(spring.GetOutputPort("force_b"), "force")
    b.ExportOutput(volt.get_output_port(), "voltage")
    b.ExportOutput(v.GetOutputPort("spool_position"), "spool_position")
    b.ExportOutput(c.GetOutputPort("pressure_a"), "pressure_a")
    b.ExportOutput(c.GetOutputPort("pressure_b"), "pressure_b")
    b.ExportOutput(v.GetOutputPort("volume_flow_a"), "volume_flow_a")
    b.ExportOutput(piston.GetOutputPort("position"), "piston_position")
    b.ExportOutput(piston.GetOutputPort("velocity"), "piston_velocity")
    b.ExportOutput(load["load_position"], "arm_position")
    b.ExportOutput(load["load_velocity"], "arm_velocity")
    b.ExportOutput(spring.GetOutputPort("deflection"), "spring_deflection")
    b.ExportOutput(pw.get_output_port(), "hydraulic_power")
    stores = [c.GetOutputPort("stored_energy"), piston.GetOutputPort("stored_energy"),
              spring.GetOutputPort("stored_energy")]
    losses = [c.GetOutputPort("loss_power"), piston.GetOutputPort("loss_power"),
              spring.GetOutputPort("loss_power")]
    export_energy(b, stores, losses, load)
    export_load_force(b, load)
    d = b.Build()
    d.set_name("hsea")
    return annotate(d, "build_hsea", {"controller": controller, "load_mode": mode}, SEA_PORTS,
                    SEA_JOINT_DRIVE.format(builder="build_hsea", name="hsea"))
