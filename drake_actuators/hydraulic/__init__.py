"""Hydraulic components: servo valve, cylinder (chambers with bulk modulus and leakage)."""

from drake_actuators.hydraulic.cylinder import (LEAL_JUNIOR_2016_HSEA_CYLINDER, HydraulicCylinder,
                                                HydraulicCylinder_, HydraulicCylinderParams)
from drake_actuators.hydraulic.servo_valve import (LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE,
                                                   LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT,
                                                   ServoValve, ServoValve_, ServoValveParams)

__all__ = ["ServoValve", "ServoValve_", "ServoValveParams", "HydraulicCylinder",
           "HydraulicCylinder_", "HydraulicCylinderParams", "LEAL_JUNIOR_2016_HSEA_CYLINDER",
           "LEAL_JUNIOR_2016_HSEA_SUPPLY_PRESSURE", "LEAL_JUNIOR_2016_HSEA_VALVE_TIME_CONSTANT"]
