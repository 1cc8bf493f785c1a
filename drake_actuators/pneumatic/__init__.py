"""Pneumatic components: proportional valve (sonic/subsonic orifice flow), chamber groups and the
rack-and-pinion pneumatic rotary actuator (PA / hybrid pneumatic-electric HPEA)."""

from drake_actuators.pneumatic.actuator import (PneumaticActuatorParams, PneumaticRotaryActuator,
                                                PneumaticRotaryActuator_)
from drake_actuators.pneumatic.chamber import ChamberGroup, ChamberGroup_, ChamberGroupParams
from drake_actuators.pneumatic.valve import (ProportionalValve,
                                             ProportionalValve_, ProportionalValveParams,
                                             critical_pressure_ratio, flow_function,
                                             ideal_gas_coefficients, valve_mass_flow)

__all__ = ["PneumaticActuatorParams", "PneumaticRotaryActuator", "PneumaticRotaryActuator_",
           "ChamberGroup", "ChamberGroup_", "ChamberGroupParams",
           "ProportionalValve", "ProportionalValve_", "ProportionalValveParams",
           "critical_pressure_ratio", "flow_function", "ideal_gas_coefficients",
           "valve_mass_flow"]
