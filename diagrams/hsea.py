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

Everything the paper leaves out or states ambiguously is in :data:`ASSUMPTIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder

from drake_actuators.params import Params
from drake_actuators.control.pid import PidGains
from drake_actuators.hydraulic.cylinder import (LEAL_JUNIOR_2016_HSEA_AREA,
                                                LEAL_JUNIOR_2016_HSEA_BULK_MODULUS,
                                                LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME,
                                                HydraulicCylinder, HydraulicCylinderParams)
from drake_actuators.hydraulic.servo_valve import (ATMOSPHERIC_PRESSURE,
                                                   LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE,
                                                   LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT,
                                                   ServoValve, ServoValveParams)
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.sensors.power import HydraulicPower
from diagrams.ports import SEA_JOINT_DRIVE, SEA_PORTS, annotate
from diagrams.sea_common import (CONTROLLER_FORMS, LOAD_MODES, add_force_controller,
                                 check_sea_builder_args, resolve_load_mode,
                                 add_spring_and_load, export_energy, export_load_force,
                                 export_load_inputs)

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import Any

__all__ = ["HSEAParams", "build_hsea", "add_valve_cylinder", "LEAL_JUNIOR_2016_HSEA",
           "LEAL_JUNIOR_2016_HSEA_SEC4", "LEAL_JUNIOR_2016_HSEA_GAINS",
           "LEAL_JUNIOR_2016_HSEA_TUNED_GAINS", "LEAL_JUNIOR_2016_HSEA_TUNED", "ASSUMPTIONS",
           "hsea_valve_params", "hsea_cylinder_params"]

# Table 3 (raw values, one source: the component modules).
AREA = LEAL_JUNIOR_2016_HSEA_AREA                    # m^2
BULK_MODULUS = LEAL_JUNIOR_2016_HSEA_BULK_MODULUS    # Pa
FLUID_VOLUME = LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME    # m^3, V_t of eq. (18)
TIME_CONSTANT = LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT  # s, pilot stage
INNER_LOOP_GAIN = 8.40e2  # 1/s (K_p of eq. (17))
VALVE_PRESSURE_GAIN = 4.00e6  # K_C of eq. (17), "m3 s/m"
VALVE_FLOW_GAIN = 6.24e-5     # K_v of eq. (17), "m3 s/m"

#: The values the paper leaves out or states ambiguously, and what we use (one place).
ASSUMPTIONS = {
    "valve_flow_gain_m3_per_s_per_v": dict(value=AREA * 0.5 / 10.0, reason=(
        "eq. (17)'s overall gain K_vp K_p K_C K_v: K_vp (pilot flow gain) is not in Table 3. The "
        "valve is sized so that a full +-10 V command moves the 4.91e-4 m^2 piston at the 0.5 m/s "
        "maximum speed of Sec. 3.1.1: 2.455e-5 m^3/s/V (K_vp = 1.17e-10 in the table's units). "
        "Inferred from the paper's own Sec. 3.3 claims with the Table 4 gains (analysis.calibrate "
        "on the linearized loop, report table 'valve flow gain'): the Table 4 loop is stable only "
        "for K_Q < 7.15e-11 m^3/s/V, where its bandwidth is at most 10.5 Hz; no K_Q gives the "
        "100 Hz, the 45 deg, the 1100 Hz (the 1.41 kHz piston mode does not depend on K_Q), the "
        "11 % or the 0.02 s alone, and the joint fit (K_Q = 6.7e-11) leaves log residuals "
        "bandwidth -2.31, lag -0.44, resonance +0.25, settling +1.51 (bandwidth and resonance "
        "pull K_Q up, lag and settling down). The paper's tuning method on this plant gives gains "
        "proportional to 1/K_Q: Table 4's kp is its output for K_Q = 1.02e-10, ki for 4.35e-10, "
        "kd for 6.37e-11 m^3/s/V -- no single value. Such a valve (~1e-10 m^3/s/V, 4.2e-6 x this "
        "one) would pass 1.0e-9 m^3/s at 10 V: 2.1 um/s of piston speed against the stated 0.5 "
        "m/s, and through the 2e-12 m^3/(s Pa) leakage at most 510 Pa, 0.25 N, against the "
        "stated 4.9 kN. So the rated-flow valve is kept (saturation and stroke stay physical) "
        "and the loop runs the gains of the paper's own method on this plant "
        "(LEAL_JUNIOR_2016_HSEA_TUNED_GAINS; they scale as 1/K_Q, so the closed loop does not "
        "depend on this value).")),
    "valve_command_range_v": dict(value=10.0, reason="standard +-10 V servo-valve input"),
    "supply_pressure_pa": dict(value=LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE, reason=(
        "'100 bar of working pressure' (Sec. 3.1.2), gauge, over a 1 bar tank")),
    "tank_pressure_pa": dict(value=ATMOSPHERIC_PRESSURE, reason="return line at atmospheric pressure"),
    "leakage_coefficient_m3_per_s_pa": dict(value=2e-12, table="2E-06 (m3 s/kPa)", reason=(
        "read as 2e-6 m^3/(s kPa) = 2e-9 m^3/(s Pa) the leakage at 100 bar would be 0.02 m^3/s, "
        "80x the valve's rated flow, and the actuator could not exceed (2.455e-4/2e-9) Pa x A = "
        "60 N against the stated 4.9 kN; read per MPa (2e-12 m^3/(s Pa)) the leakage at 100 bar "
        "is 8 % of rated flow.")),
    "piston_side_mass_kg": dict(value=1.5, reason=(
        "Table 3 lists one mass, M = 1.5 kg. eq. (19)'s action sub-assembly mass m is taken "
        "equal: with K_1 = 7.5e7 N/m it puts the series resonance at sqrt(K_1/m)/2pi = 1125 Hz, "
        "the paper's 1100 Hz (Sec. 3.3).")),
    "arm_mass_kg": dict(value=1.5, reason="Table 3's M (movable arm, eq. (20))."),
    "load_stiffness_n_per_m": dict(value=3.30e9, table="3.30E+09", reason=(
        "Table 3's value; Sec. 4.2.2 says Sections 2-3 used 'a load stiffness of 3E+06 N/m' "
        "(the report shows the 3.3e6 alternative).")),
    "derivative_filter_frequency_hz": dict(value=10e3, reason=(
        "eq. (8) is an ideal PID; first-order derivative filter at 10 kHz")),
    "sample_period_s": dict(value=1e-4, reason="10 kHz sampled form (the paper's model is continuous)"),
    "stroke_m": dict(value=0.9 * FLUID_VOLUME / AREA, reason=(
        "Table 3's V_t = 2.6e-5 m^3 over A = 4.91e-4 m^2 leaves 53 mm of travel at which a chamber "
        "would vanish, not the 100 mm range of Sec. 3.1.2; the model keeps V_t (it sets the "
        "hydraulic stiffness) and limits the stroke to 90 % of 53 mm.")),
}

#: Table 4 (pole placement with 60 deg phase margin, 10 % overshoot, 0.02 s settling).
LEAL_JUNIOR_2016_HSEA_GAINS = PidGains(kp=54.9946, ki=4412.1219, kd=0.0575,
                                       derivative_filter_frequency=ASSUMPTIONS[
                                           "derivative_filter_frequency_hz"]["value"])

#: The paper's own method (Sec. 2.3: pole placement at 10 % / 0.02 s with a 60 deg phase margin,
#: lowest admissible crossover, 49.8 Hz) applied to the Table 3 plant of :data:`LEAL_JUNIOR_2016_HSEA`
#: with the valve of :data:`ASSUMPTIONS` (V/N). Table 4's gains are unstable on this plant (see
#: ``ASSUMPTIONS['valve_flow_gain_m3_per_s_per_v']``); these are what the reproduction report's
#: Sec. 3 set-up computes and runs (tests check they are its output).
LEAL_JUNIOR_2016_HSEA_TUNED_GAINS = PidGains(kp=2.28879e-4, ki=7.80885e-2, kd=1.49222e-7,
                                             derivative_filter_frequency=ASSUMPTIONS[
                                                 "derivative_filter_frequency_hz"]["value"])


def hsea_valve_params(flow_gain: float | None = None) -> ServoValveParams:
    """The Table 3 servo valve with the small-signal flow gain ``flow_gain`` [m^3/s/V]."""
    a = ASSUMPTIONS
    return ServoValveParams.from_linear_gain(
        flow_gain=a["valve_flow_gain_m3_per_s_per_v"]["value"] if flow_gain is None else flow_gain,
        time_constant=TIME_CONSTANT,
        supply_pressure=a["supply_pressure_pa"]["value"],
        tank_pressure=a["tank_pressure_pa"]["value"],
        command_gain=1.0 / a["valve_command_range_v"]["value"])


def hsea_cylinder_params(leakage: float | None = None) -> HydraulicCylinderParams:
    """The Table 3 cylinder (load-pressure model of eq. (18)) centred at (P_s + P_t)/2."""
    a = ASSUMPTIONS
    p0 = 0.5 * (a["supply_pressure_pa"]["value"] + a["tank_pressure_pa"]["value"])
    return HydraulicCylinderParams.from_load_pressure_model(
        area=AREA, bulk_modulus=BULK_MODULUS, total_volume=FLUID_VOLUME,
        total_leakage_coefficient=a["leakage_coefficient_m3_per_s_pa"]["value"]
        if leakage is None else leakage,
        initial_pressure=p0)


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



#: Section 3.3 set-up: Table 3 with :data:`ASSUMPTIONS`, Table 4 gains.
LEAL_JUNIOR_2016_HSEA = HSEAParams(
    valve=hsea_valve_params(),
    cylinder=hsea_cylinder_params(),
    piston=MassParams(mass=ASSUMPTIONS["piston_side_mass_kg"]["value"]),
    spring=SpringDamperParams(stiffness=7.5e7, damping=18.4),
    arm=MassParams(mass=ASSUMPTIONS["arm_mass_kg"]["value"],
                   ground_stiffness=ASSUMPTIONS["load_stiffness_n_per_m"]["value"],
                   ground_damping=8.08),
    gains=LEAL_JUNIOR_2016_HSEA_GAINS,
)

#: Section 3.3 set-up with :data:`LEAL_JUNIOR_2016_HSEA_TUNED_GAINS` (a stable loop).
LEAL_JUNIOR_2016_HSEA_TUNED = LEAL_JUNIOR_2016_HSEA.replace(gains=LEAL_JUNIOR_2016_HSEA_TUNED_GAINS)

#: Section 4 comparison: spring 3.336e3 kN/m, load left out (output locked / imposed motion).
LEAL_JUNIOR_2016_HSEA_SEC4 = LEAL_JUNIOR_2016_HSEA.replace(
    spring=SpringDamperParams(stiffness=3.336e6, damping=18.4), arm=None, load_mode="fixed")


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
    builder.Connect(v.GetOutputPort("volume_flow_a"), c.GetInputPort("volume_flow_a"))
    builder.Connect(v.GetOutputPort("volume_flow_b"), c.GetInputPort("volume_flow_b"))
    builder.Connect(c.GetOutputPort("pressure_a"), v.GetInputPort("pressure_a"))
    builder.Connect(c.GetOutputPort("pressure_b"), v.GetInputPort("pressure_b"))
    builder.Connect(m.GetOutputPort("position"), c.GetInputPort("position"))
    builder.Connect(m.GetOutputPort("velocity"), c.GetInputPort("velocity"))
    builder.Connect(c.GetOutputPort("force"), add.get_input_port(0))
    builder.Connect(add.get_output_port(), m.GetInputPort("force"))
    return {"valve": v, "cylinder": c, "piston": m, "force_in": add.get_input_port(1)}


def build_hsea(params: HSEAParams = LEAL_JUNIOR_2016_HSEA, controller: str = "continuous",
               load_mode: str | None = None, sample_period: float | None = None,
               delay_steps: int = 0, anti_windup: str | None = None,
               tracking_time: float | None = None) -> Diagram:
    """Build the force-controlled HSEA of Fig. 20 (arguments as :func:`diagrams.esea.build_esea`).

    In the sampled form the controller output is saturated at the valve's +-10 V command range;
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

    period = sample_period if sample_period is not None else ASSUMPTIONS["sample_period_s"]["value"]
    volt = add_force_controller(b, params.gains, controller, spring.GetOutputPort("force_b"),
                                h["valve"].GetInputPort("voltage"),
                                ASSUMPTIONS["valve_command_range_v"]["value"], period, delay_steps,
                                anti_windup=anti_windup, tracking_time=tracking_time)
    export_load_inputs(b, load)

    c, v = h["cylinder"], h["valve"]
    pw = b.AddNamedSystem("hydraulic_power", HydraulicPower())
    b.Connect(c.GetOutputPort("pressure_a"), pw.GetInputPort("pressure_a"))
    b.Connect(c.GetOutputPort("pressure_b"), pw.GetInputPort("pressure_b"))
    b.Connect(v.GetOutputPort("volume_flow_a"), pw.GetInputPort("volume_flow_a"))
    b.Connect(v.GetOutputPort("volume_flow_b"), pw.GetInputPort("volume_flow_b"))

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
