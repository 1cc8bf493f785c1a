"""Electrical-domain components (DC motor)."""

from drake_actuators.electrical.dc_motor import (LEAL_JUNIOR_2016_ESEA_MOTOR, DCMotor, DCMotor_,
                                                 DCMotorParams)

__all__ = ["DCMotor", "DCMotor_", "DCMotorParams", "LEAL_JUNIOR_2016_ESEA_MOTOR"]
