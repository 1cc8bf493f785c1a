"""Incremental optical encoder: angle quantization, optionally sampled and held.

Model of Sec. 6.2 of "Actuators for Improving Robotic Arm Safety While Maintaining Performance:
A Comparison Study" (a QR-12 encoder, 80,000 counts/rev)::

    theta_hat = (2 pi / N) round((N / 2 pi) theta)

with ``round`` the standard rounding (half away from zero, as Matlab's ``round``). Drake's
``RotaryEncoders`` truncates (``floor``) instead, a bias of half a count, so this is a LeafSystem.

Two forms:

* ``sample_period=None`` (default): stateless quantizer (``measured_angle`` has direct
  feedthrough from ``angle``). A discrete controller that samples it in its own periodic update
  reads the quantized angle *at its sampling instant*: that is the sample-and-hold at the
  controller's rate, without an extra delay and without a callback on the continuous path
  (nothing continuous depends on it).
* ``sample_period=T``: the quantized angle is sampled every ``T`` and held in a discrete state
  (a zero-order hold). A controller updated at the same instants then sees the previous sample
  (Drake evaluates simultaneous discrete updates on the pre-update state): one period of delay.

Scalar types: quantization is evaluated for ``float``; for ``AutoDiffXd``/``Expression`` the
output is the unquantized angle (the linearization of the quantizer as a unit gain, the usual
"quantization as additive noise" model). ``exact_symbolic=True`` gives the ``Expression`` form the
quantization too (``floor`` in an if-then-else); :meth:`compiled_form` returns that copy, which
is what :func:`simulation.compiled.compile_diagram` fuses, so a compiled diagram quantizes
in C++ while the original still linearizes.

Ports::

             +-------------------+
    angle -->| QuantizingEncoder |--> measured_angle  [rad]
             +-------------------+
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.symbolic import Expression, floor, if_then_else
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component
from drake_actuators.params import param, parameters, Params

__all__ = ["EncoderParams", "quantize_angle", "QuantizingEncoder",
           "QuantizingEncoder_"]


@parameters
class EncoderParams(Params):
    """Encoder parameters."""

    counts_per_revolution: float = param("counts/rev", "> 0", "N.")

    @property
    def resolution(self) -> float:
        """One count [rad]."""
        return 2 * np.pi / self.counts_per_revolution


# the arm-safety paper's Quantum Devices QR-12 (80,000 counts/rev, Sec. 6.2) is
# :data:`diagrams.cases.arm_safety.ENCODER`


def quantize_angle(theta, counts_per_revolution):
    """``(2 pi/N) round(N theta / 2 pi)`` with round-half-away-from-zero (float or array)."""
    q = 2 * np.pi / counts_per_revolution
    x = np.asarray(theta, float) / q
    r = np.sign(x) * np.floor(np.abs(x) + 0.5)
    out = r * q
    return float(out) if np.ndim(out) == 0 else out


@component("QuantizingEncoder_", scope=sys.modules[__name__], params=EncoderParams)
def QuantizingEncoder_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: EncoderParams, sample_period=None,
                       initial_angle: float = 0.0, exact_symbolic: bool = False,
                       converter=None):
            if sample_period is not None and not sample_period > 0:
                raise ValueError(f"QuantizingEncoder: sample_period = {sample_period!r} [s] is "
                                 "not allowed: must be > 0 or None")
            if not isinstance(exact_symbolic, bool):
                raise TypeError(f"QuantizingEncoder: exact_symbolic must be True or False, got "
                                f"{exact_symbolic!r}")
            self.sample_period, self.initial_angle = sample_period, initial_angle
            self.exact_symbolic = exact_symbolic
            self._float = T is float
            self._exact_expr = exact_symbolic and T is Expression
            self._u = self.DeclareVectorInputPort("angle", 1)
            if sample_period is None:
                self.DeclareVectorOutputPort("measured_angle", 1, self._calc_direct)
            else:
                q0 = quantize_angle(initial_angle, params.counts_per_revolution)
                self._xd = self.DeclareDiscreteState(BasicVector_[T]([q0]))
                self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._update)
                self.DeclareStateOutputPort("measured_angle", self._xd)

        def compiled_form(self):
            """A float copy whose ``Expression`` form quantizes too (for compile_diagram)."""
            return QuantizingEncoder_[float](self.params, self.sample_period, self.initial_angle,
                                             exact_symbolic=True)

        def _quantize(self, theta):
            if self._float:
                return quantize_angle(theta, self.params.counts_per_revolution)
            if self._exact_expr:         # the same operations as quantize_angle, as Expression
                q = 2 * np.pi / self.params.counts_per_revolution
                x = theta / q
                return if_then_else(x >= 0, floor(x + 0.5), -floor(-x + 0.5)) * q
            return theta

        def _calc_direct(self, context, out):
            out.SetAtIndex(0, self._quantize(self._u.Eval(context)[0]))

        def _update(self, context, discrete_state):
            discrete_state.get_mutable_vector().SetAtIndex(0, self._quantize(self._u.Eval(context)[0]))

    return Impl


QuantizingEncoder = QuantizingEncoder_[None]
