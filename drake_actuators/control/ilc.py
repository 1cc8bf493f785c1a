"""Iterative learning control (ILC) in the serial architecture, iterations = cycles of a periodic task.

Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator", Actuators (2019),
Section 3.3, Fig. 7 and eqs. (9)-(11)::

    u_{j+1}(k) = Q(q) [ (1 - gamma) u_j(k) + L(q) e_j(k) ]            (9) with (11)'s forgetting
    L(q) = l0 + l1 q,   q u(k) = u(k + 1)                             (10)

``k = 0..N-1`` is the sample within a cycle (``N = samples_per_cycle`` samples of
``sample_period``: one gait cycle), ``j`` the cycle (iteration). ``e_j(k) = r(k) - y(k)`` is the
tracking error and ``u_j`` the learned input added to the reference of the feedback loop (serial
architecture: the cascade receives ``r + u_j``). ``Q`` is optional: a symmetric (zero-phase)
FIR ``q_taps`` applied circularly over the cycle (None: ``Q = 1``, as in the paper).

Timing. The update runs every ``sample_period``. At sample ``k`` of cycle ``j`` (time
``(j N + k) T_s``) it records ``e_j(k)`` and then outputs ``u_j(k)``, held until the next sample
(zero-order hold). ``e_j(k + 1)``, the effect of ``u_j(k)`` one sample later, is what the
one-sample lead ``l1 q`` uses; for the last sample, ``e_j(N)`` is the first sample of the next
cycle, so the cycle update ``u_j -> u_{j+1}`` is made at sample 0 of cycle ``j + 1``, just before
``u_{j+1}(0)`` is output. The first cycle (``j = 0``) runs with ``u_0 = 0``.

Closed form (tested): for a static plant ``y = g (r + u)`` behind the hold and a constant
reference, with ``l0 = 0``: ``u_{j+1} = (1 - gamma - g l1) u_j + l1 (1 - g) r`` for every k, so the
error converges geometrically with ratio ``1 - gamma - g l1`` (the ILC condition
``|1 - gamma - g l1| < 1``).

State and learned input persist across cycles in the Context: one discrete state vector
``[u_j (N), e_j (N), u_held, k, j, last_rmse]``. The system is float-only (``T_list=[float]``:
the buffer index is integer state), which is enough for cloning and simulation; linearize the
feedback loop without it.

Ports::

                    +-----------------------------+
    reference    -> |                             |-> learned_input    [u]  u_j(k), held (state)
    measurement  -> | IterativeLearningController |-> iteration        [-]  j (state)
                    |                             |-> last_cycle_rmse  [u]  RMS of e_{j-1} (state)
                    +-----------------------------+

No direct feedthrough (every output is discrete state).
"""

from __future__ import annotations

import sys
from typing import Optional

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem_

from drake_actuators.kernel import component, discrete_outputs, vector_inputs
from drake_actuators.params import check_finite, param, parameters, Params

__all__ = ["ILCParams", "IterativeLearningController", "IterativeLearningController_",
           "ilc_update", "static_gain_closed_form"]


@parameters
class ILCParams(Params):
    """Parameters of :class:`IterativeLearningController`."""

    samples_per_cycle: int = param("", None, "N >= 2: samples in one cycle (iteration).")
    sample_period: float = param("s", "> 0", "T_s; the cycle lasts ``N T_s``.")
    l0: float = param("-", None, "Direct gain of the learning function L(q) = l0 + l1 q, "
                      "finite (eq. (10)).", default=0.0)
    l1: float = param("-", None, "One-sample-lead gain of L(q) = l0 + l1 q, finite (eq. (10)).",
                      default=1.0)
    gamma: float = param("-", None, "Forgetting factor in [0, 1) (eq. (11)).", default=0.0)
    q_taps: Optional[tuple] = param("", None, "Symmetric FIR Q-filter taps (odd length, sum "
                                    "normally 1), applied circularly; None for Q = 1.",
                                    default=None)

    def __post_init__(self):
        n = self.samples_per_cycle
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise ValueError(f"ILCParams.samples_per_cycle = {n!r} is not allowed: must be an "
                             "integer >= 2")
        check_finite(self, "gamma", "-")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"ILCParams.gamma = {self.gamma!r} is not allowed: must be in [0, 1)")
        if self.q_taps is not None:
            t = np.asarray(self.q_taps, dtype=float)
            if t.ndim != 1 or t.size % 2 == 0 or not np.all(np.isfinite(t)) or \
                    not np.allclose(t, t[::-1]) or t.size > n:
                raise ValueError(f"ILCParams.q_taps = {self.q_taps!r} is not allowed: must be a "
                                 "finite symmetric sequence of odd length <= samples_per_cycle")
            object.__setattr__(self, "q_taps", tuple(float(v) for v in t))

    @property
    def cycle_period(self) -> float:
        """N T_s [s]."""
        return self.samples_per_cycle * self.sample_period


def ilc_update(params: ILCParams, u, e, e_next_first):
    """One iteration of eqs. (9)-(11) on whole cycles (numpy).

    ``u``, ``e``: arrays of N samples of cycle j; ``e_next_first``: e_j(N), the first error
    sample of cycle j + 1. Returns ``u_{j+1} = Q[(1 - gamma) u + l0 e + l1 e(k + 1)]``.
    """
    u = np.asarray(u, dtype=float)
    e = np.asarray(e, dtype=float)
    e_lead = np.append(e[1:], e_next_first)
    v = (1.0 - params.gamma) * u + params.l0 * e + params.l1 * e_lead
    if params.q_taps is not None:
        taps = np.asarray(params.q_taps)
        h = taps.size // 2
        ext = np.concatenate([v[-h:], v, v[:h]]) if h else v
        v = np.convolve(ext, taps, mode="valid")
    return v


def static_gain_closed_form(g, r, l1, gamma, iterations):
    """Learned input u_j, j = 0..iterations-1, for ``y = g (r + u)``, constant r, l0 = 0:
    ``u_{j+1} = (1 - gamma - g l1) u_j + l1 (1 - g) r``, ``u_0 = 0``. Returns (u_j, e_j)."""
    u = [0.0]
    for _ in range(iterations - 1):
        u.append((1.0 - gamma - g * l1) * u[-1] + l1 * (1.0 - g) * r)
    u = np.asarray(u)
    return u, r - g * (r + u)


@component("IterativeLearningController_", scope=sys.modules[__name__], params=ILCParams,
           T_list=[float])
def IterativeLearningController_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ILCParams, converter=None):
            n = params.samples_per_cycle
            self._n = n
            self._r, self._y = vector_inputs(self, ["reference", "measurement"])
            # [u (N), e (N), u_held, k, j, last_rmse]
            self._xd = self.DeclareDiscreteState(BasicVector(np.zeros(2 * n + 4)))
            self.DeclarePeriodicDiscreteUpdateEvent(params.sample_period, 0.0, self._update)
            discrete_outputs(self, self._xd, {"learned_input": 2 * n, "iteration": 2 * n + 2,
                                              "last_cycle_rmse": 2 * n + 3})

        def _update(self, context, discrete_state):
            n = self._n
            x = context.get_discrete_state(self._xd).get_value()  # view: do not modify
            e = float(self._r.Eval(context)[0] - self._y.Eval(context)[0])
            k = int(round(x[2 * n + 1]))
            j = int(round(x[2 * n + 2]))
            out = discrete_state.get_mutable_vector(self._xd).get_mutable_value()
            out[:] = x
            if k == 0 and j > 0:
                # cycle j-1 complete; e is e_{j-1}(N): learn u_j, reset the error buffer
                e_prev = x[n:2 * n]
                out[:n] = ilc_update(self.params, x[:n], e_prev, e)
                out[2 * n + 3] = np.sqrt(np.mean(e_prev ** 2))
            out[n + k] = e
            out[2 * n] = out[k]
            if k == n - 1:
                out[2 * n + 1] = 0.0
                out[2 * n + 2] = j + 1
            else:
                out[2 * n + 1] = k + 1

        def learned_input(self, context) -> np.ndarray:
            """u_j of the current cycle (N samples)."""
            return np.array(context.get_discrete_state(self._xd).get_value()[:self._n])

        def cycle_errors(self, context) -> np.ndarray:
            """The error buffer (samples of the current cycle recorded so far, the rest from
            the previous cycle)."""
            n = self._n
            return np.array(context.get_discrete_state(self._xd).get_value()[n:2 * n])

    return Impl


IterativeLearningController = IterativeLearningController_[None]
