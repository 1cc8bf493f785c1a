"""Electrical-domain components (DC motor)."""

from drake_actuators.electrical.dc_motor import DCMotor, DCMotor_, DCMotorParams

__all__ = ["DCMotor", "DCMotor_", "DCMotorParams"]
