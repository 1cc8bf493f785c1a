"""Pressure sensor with uniformly distributed relative noise, seeded and reproducible.

Model of Sec. 6.2 of "Actuators for Improving Robotic Arm Safety While Maintaining Performance:
A Comparison Study": "the sensed pressures were obtained by adding 0.1 % uniformly distributed
random noise to the ideal pressures"::

    P_hat_i(t) = P_i(t) (1 + n_i[k]),   n_i[k] ~ U(-a, a) i.i.d.,   t in [k T, (k+1) T)

with ``a = relative_noise`` (1e-3: 0.1 % of the reading, the reading of "0.1 % noise" taken here)
and a new noise sample every ``sample_period`` ``T`` (the controllers' 1 kHz). The pressure itself
is not sampled: a discrete controller updated at ``k T`` reads ``P(kT) (1 + n)`` without extra
delay (``pressure`` has direct feedthrough, which forms no loop because chamber pressures are
states).

Random numbers: counter-based. The noise of sample ``k``, channel ``i`` is a SplitMix64 hash of
``(seed, k, i)`` mapped to ``[0, 1)`` with 53 bits; the discrete state holds ``k`` and the current
noise, and the seed is a numeric *parameter* of the Context (:meth:`set_seed`). Chosen over
Drake's ``RandomSource`` because pydrake 1.51 does not bind ``RandomSource.set_fixed_seed``: a
``RandomSource``'s default-context seed then depends on how many were constructed before it in the
process, and reproducibility would need every caller to remember ``SetRandomContext``. Here the
whole sequence is a function of the Context alone: the same seed gives the same noise in every
process, a cloned or restored Context continues the same sequence, and a Monte-Carlo study changes
only the seed parameter. Chosen over a numpy ``Generator`` kept in the system because a Python
object outside the Context would not be copied with it.

Ports::

                +-----------------+
    pressure -->|  PressureSensor |--> pressure        [Pa] measured P_hat (n channels)
                |                 |--> relative_noise  [-]  n[k] (state only)
                +-----------------+

State (discrete): ``[k, n_1, ..., n_n]``, default ``[0, 0, ...]`` (no noise before the first
update at ``t = 0``). Scalar types: float, AutoDiffXd, Expression (the noise is a constant for the
derivative; AutoDiffXd linearization sees the unit gain ``1 + n``).
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import value_of

__all__ = ["PressureSensorParams", "uniform_hash", "PressureSensor",
           "PressureSensor_"]

_M64 = (1 << 64) - 1


def _splitmix64(x: int) -> int:
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def uniform_hash(seed: int, sample: int, channel: int) -> float:
    """A uniform number in [0, 1) that is a fixed function of (seed, sample, channel)."""
    z = _splitmix64(_splitmix64(_splitmix64(int(seed) & _M64) ^ (int(sample) & _M64))
                    ^ (int(channel) & _M64))
    return (z >> 11) * (1.0 / (1 << 53))


@parameters
class PressureSensorParams(Params):
    """Parameters of :class:`PressureSensor`."""

    size: int = param("", None, "Number of channels n, >= 1.")
    relative_noise: float = param("", ">= 0", "a: the noise is uniform in [-a, a] times the "
                                  "reading.")
    sample_period: float = param("s", "> 0", "T: a new noise sample every T (typically the "
                                 "controllers' rate).")
    seed: int = param("", None, "Default seed (a numeric parameter of the Context), >= 0.",
                      default=0)

    def __post_init__(self):
        if not (isinstance(self.size, (int, np.integer)) and self.size >= 1):
            raise ValueError(f"PressureSensorParams.size = {self.size!r} is not allowed: "
                             "must be an integer >= 1")
        if not (isinstance(self.seed, (int, np.integer)) and 0 <= self.seed < 2 ** 53):
            raise ValueError(f"PressureSensorParams.seed = {self.seed!r} is not allowed: must be "
                             "an integer in [0, 2^53)")


# the PA/HPEA's two sensors of the arm-safety paper (Sec. 6.2) are
# :data:`diagrams.cases.arm_safety.PRESSURE_SENSOR`


@component("PressureSensor_", scope=sys.modules[__name__], params=PressureSensorParams)
def PressureSensor_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.sensors.pressure`."""

        def _construct(self, params: PressureSensorParams, converter=None):
            n = params.size
            self._seed_index = self.DeclareNumericParameter(BasicVector_[T]([float(params.seed)]))
            self._xd = self.DeclareDiscreteState(n + 1)
            self._u = self.DeclareVectorInputPort("pressure", n)
            self.DeclareVectorOutputPort("pressure", n, self._calc_p,
                                         prerequisites_of_calc={self._u.ticket(),
                                                                self.xd_ticket()})
            self.DeclareVectorOutputPort("relative_noise", n, self._calc_n,
                                         prerequisites_of_calc={self.xd_ticket()})
            self.DeclarePeriodicDiscreteUpdateEvent(params.sample_period, 0.0, self._update)

        def set_seed(self, context, seed: int):
            """Set the seed parameter of ``context`` (the noise sequence restarts from it)."""
            if not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2 ** 53):
                raise ValueError(f"PressureSensor.set_seed: seed = {seed!r} is not allowed: "
                                 "must be an integer in [0, 2^53)")
            context.get_mutable_numeric_parameter(self._seed_index).SetAtIndex(0, float(seed))

        def noise(self, seed: int, sample: int) -> np.ndarray:
            """n[sample] for ``seed`` (channels 0..n-1), uniform in [-a, a]."""
            a = self.params.relative_noise
            return np.array([a * (2.0 * uniform_hash(seed, sample, i) - 1.0)
                             for i in range(self.params.size)])

        def _update(self, context, discrete_state):
            x = context.get_discrete_state_vector()
            k = int(round(value_of(x.GetAtIndex(0))))
            seed = int(round(value_of(context.get_numeric_parameter(self._seed_index)
                                      .GetAtIndex(0))))
            out = discrete_state.get_mutable_vector()
            out.SetAtIndex(0, k + 1.0)
            for i, v in enumerate(self.noise(seed, k)):
                out.SetAtIndex(i + 1, v)

        def _calc_p(self, context, out):
            x = context.get_discrete_state_vector()
            p = self._u.Eval(context)
            for i in range(self.params.size):
                out.SetAtIndex(i, p[i] * (1.0 + x.GetAtIndex(i + 1)))

        def _calc_n(self, context, out):
            x = context.get_discrete_state_vector()
            for i in range(self.params.size):
                out.SetAtIndex(i, x.GetAtIndex(i + 1))

    return Impl


PressureSensor = PressureSensor_[None]
