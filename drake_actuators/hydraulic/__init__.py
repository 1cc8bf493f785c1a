"""Hydraulic components: servo valve, cylinder (chambers with bulk modulus and leakage)."""

from drake_actuators.hydraulic.cylinder import (HydraulicCylinder, HydraulicCylinder_,
                                                HydraulicCylinderParams)
from drake_actuators.hydraulic.servo_valve import ServoValve, ServoValve_, ServoValveParams

__all__ = ["ServoValve", "ServoValve_", "ServoValveParams", "HydraulicCylinder",
           "HydraulicCylinder_", "HydraulicCylinderParams"]
