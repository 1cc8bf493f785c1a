"""Sensor models: encoder quantization (:mod:`.encoder`); pressure-sensor noise (:mod:`.pressure`)."""

from drake_actuators.sensors.encoder import (EncoderParams, QuantizingEncoder, QuantizingEncoder_,
                                             quantize_angle)

__all__ = ["EncoderParams", "QuantizingEncoder", "QuantizingEncoder_", "quantize_angle"]
