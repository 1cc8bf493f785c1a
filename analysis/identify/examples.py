"""Example set-ups for identification: the plants the tests, the benchmark and notebook 08 fit.

No paper's numbers are stated here: each set-up is a *generic* actuator assembled from the
library's components (the paper presets it starts from are imported, and what is changed is
said), chosen so that the fitted parameters are determined by a short record.

* :data:`ESEA_EXAMPLE` -- the electric SEA of :func:`diagrams.esea.build_esea` (open loop,
  input ``voltage``) with the motor, screw and spring of the Leal Junior et al. preset, but a
  more lossy motor (viscous friction 2e-3 N m s/rad, a tenth of its back-EMF damping), a damped
  spring (20 N s/m) and the arm on a soft load interface (2 kN/m, 5 N s/m): its modes lie at
  0.003, 26 (damping ratio 0.06), 50 and 153 Hz. With the preset's values the arm resonance at
  259 Hz has a damping ratio of 0.002 and the motor friction is 1/450 of the back-EMF damping.
* :func:`build_valve_chamber` -- a proportional valve filling and exhausting one chamber of fixed
  volume (input ``voltage`` [V], output ``pressure`` [Pa]): the sonic/subsonic orifice flow is
  the nonlinear case.
* :func:`build_pneumatic_joint` -- the rack-and-pinion pneumatic actuator
  (:class:`~drake_actuators.pneumatic.actuator.PneumaticRotaryActuator`, two valves, seal
  friction) driving a rotary inertia; inputs ``voltage`` [V] (2), outputs ``angle`` [rad],
  ``angular_velocity`` [rad/s], ``pressure`` [Pa] (2), ``torque`` [N m]; with ``sensors=True``
  also ``measured_angle`` (the quantizing encoder) and ``measured_pressure`` (the pressure
  sensors' uniform noise), the records a bench would give.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
from diagrams.esea import build_esea
from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
from drake_actuators.params import Params
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams, PneumaticRotaryActuator
from drake_actuators.pneumatic.chamber import ChamberGroup, ChamberGroupParams
from diagrams.cases.arm_safety import VALVE as ARM_SAFETY_VALVE
from drake_actuators.pneumatic.valve import ProportionalValve, ProportionalValveParams
from drake_actuators.sensors.encoder import EncoderParams, QuantizingEncoder
from drake_actuators.sensors.pressure import PressureSensor, PressureSensorParams

__all__ = ["ESEA_EXAMPLE", "ESEA_PATHS", "build_esea_open_loop", "ValveChamberParams",
           "build_valve_chamber", "VALVE_CHAMBER_EXAMPLE", "VALVE_CHAMBER_PATHS",
           "PneumaticJointParams", "build_pneumatic_joint", "PNEUMATIC_JOINT_EXAMPLE",
           "PNEUMATIC_JOINT_PATHS"]

#: The generic electric SEA (see the module docstring).
ESEA_EXAMPLE = LEAL_JUNIOR_2016_ESEA.replace(
    motor__viscous_friction=2e-3, spring__damping=20.0, arm__ground_stiffness=2e3,
    arm__ground_damping=5.0)
#: Its four fitted parameters.
ESEA_PATHS = ["motor__viscous_friction", "spring__stiffness", "spring__damping", "arm__mass"]
#: The open-loop plant (input ``voltage``).
build_esea_open_loop = partial(build_esea, controller="open_loop")


@dataclass(frozen=True)
class ValveChamberParams(Params):
    """A valve and the chamber it fills (:func:`build_valve_chamber`)."""

    valve: ProportionalValveParams
    chamber: ChamberGroupParams


def _assemble(name, systems, connections, inputs, outputs):
    """A diagram from tables: ``systems`` {name: system}, ``connections`` [(system, output
    port, system, input port)], ``inputs``/``outputs`` {exported name: (system, port)}."""
    b = DiagramBuilder()
    s = {k: b.AddNamedSystem(k, v) for k, v in systems.items()}
    for src, out, dst, inp in connections:
        b.Connect(s[src].GetOutputPort(out) if isinstance(out, str) else s[src].get_output_port(),
                  s[dst].GetInputPort(inp))
    for exported, (k, port) in inputs.items():
        b.ExportInput(s[k].GetInputPort(port), exported)
    for exported, (k, port) in outputs.items():
        b.ExportOutput(s[k].GetOutputPort(port), exported)
    d = b.Build()
    d.set_name(name)
    return d


def build_valve_chamber(params: ValveChamberParams):
    """The valve filling/exhausting a chamber at rest: ``voltage`` [V] -> ``pressure`` [Pa]."""
    return _assemble(
        "valve_chamber",
        {"valve": ProportionalValve(params.valve), "chamber": ChamberGroup(params.chamber),
         "rest": ConstantVectorSource([0.0])},
        [("valve", "mass_flow", "chamber", "mass_flow"), ("chamber", "pressure", "valve",
                                                          "pressure"),
         ("rest", None, "chamber", "position"), ("rest", None, "chamber", "velocity")],
        {"voltage": ("valve", "voltage")}, {"pressure": ("chamber", "pressure")})


#: The arm-safety study's valve on a 50 cm^3 chamber (assumed volume, generic).
VALVE_CHAMBER_EXAMPLE = ValveChamberParams(
    ARM_SAFETY_VALVE, ChamberGroupParams(piston_area=1e-3, volume_at_zero=5e-5))
VALVE_CHAMBER_PATHS = ["valve__discharge_coefficient", "valve__supply_pressure"]


@dataclass(frozen=True)
class PneumaticJointParams(Params):
    """A pneumatic rotary actuator on a load inertia, with its sensors."""

    actuator: PneumaticActuatorParams
    load: RotaryInertiaParams
    encoder: EncoderParams = EncoderParams(counts_per_revolution=80_000)
    pressure_sensor: PressureSensorParams = PressureSensorParams(size=2, relative_noise=1e-3,
                                                                 sample_period=1e-3)


def build_pneumatic_joint(params: PneumaticJointParams, sensors: bool = False):
    """The pneumatic joint (module docstring); ``sensors=True`` adds ``measured_angle`` and
    ``measured_pressure``."""
    systems = {"actuator": PneumaticRotaryActuator(params.actuator),
               "load": RotaryInertia(params.load)}
    wires = [("actuator", "torque", "load", "torque"), ("load", "angle", "actuator", "angle"),
             ("load", "angular_velocity", "actuator", "angular_velocity")]
    outputs = {"angle": ("load", "angle"), "angular_velocity": ("load", "angular_velocity"),
               "pressure": ("actuator", "pressure"), "torque": ("actuator", "torque")}
    if sensors:
        systems.update(encoder=QuantizingEncoder(params.encoder),
                       pressure_sensor=PressureSensor(params.pressure_sensor))
        wires += [("load", "angle", "encoder", "angle"),
                  ("actuator", "pressure", "pressure_sensor", "pressure")]
        outputs.update(measured_angle=("encoder", "measured_angle"),
                       measured_pressure=("pressure_sensor", "pressure"))
    return _assemble("pneumatic_joint", systems, wires, {"voltage": ("actuator", "voltage")},
                     outputs)


#: Generic: the arm-safety study's valve and cylinder sizes (two 40 mm bores on a 31.5 mm
#: pinion), 20 cm^3 dead volumes, seal friction F_c = 30 N, F_s = 40 N, C_vf = 100 N s/m, on a
#: 0.05 kg m^2 load with 0.05 N m s/rad of bearing damping.
PNEUMATIC_JOINT_EXAMPLE = PneumaticJointParams(
    actuator=PneumaticActuatorParams(
        valve=ARM_SAFETY_VALVE, piston_area=0.0044, pinion_radius=0.0315,
        volume_1_at_zero=2e-5 + 0.0044 * 0.0375, volume_2_at_zero=2e-5 + 0.0044 * 0.0375,
        coulomb_friction=30.0, static_friction=40.0, viscous_friction=100.0,
        stick_velocity=1e-4, motor_torque_limit=0.0),
    load=RotaryInertiaParams(inertia=0.05, viscous_damping=0.05))
PNEUMATIC_JOINT_PATHS = ["actuator__valve__discharge_coefficient",
                         "actuator__viscous_friction", "actuator__coulomb_friction",
                         "load__inertia"]
