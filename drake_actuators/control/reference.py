"""Periodic hip reference by Fourier synthesis, and the parallel-spring fit of a torque-angle profile.

Reference trajectory (Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator",
Actuators (2019), Section 4, eq. (12) with Table 4)::

    phi_hip(t) = sum_{i=0}^{k} m_i cos(2 pi f_i t + dphi_i)                               (12)

The paper prints ``cos(f_i t + dphi_i)`` with ``f_i`` in Hz; the ``2 pi`` is implied by the unit
(``f_i t`` in rad with f in Hz would make the 0.47 Hz term repeat every 13.4 s, not once per gait
cycle). Column ``i = 0`` of Table 4 ("shift") is the constant offset: ``f_0 = 0``, ``dphi_0 = 0``,
so its term is ``m_0``. Its derivatives are exact::

    d^n phi / dt^n = sum_i m_i w_i^n cos(w_i t + dphi_i + n pi / 2),     w_i = 2 pi f_i

Spring selection (same paper, eq. (13), a linear least-squares fit of the joint torque over the
joint angle of one gait cycle)::

    tau_spring(phi) = K (phi - phi_eq)                                                    (13)

Note the sign: eq. (13) is the torque profile the spring should *supply* along the motion; the
spring's own torque on the load, eq. (6), is ``tau_PE = K_PE (phi_eq - phi_l)``.

The motion-lab torque data of the paper are not published, so :func:`model_hip_torque` gives the
torque the paper's pendulum test load (eqs. (7)-(8), Table 3: ``J = m l^2 = 0.8 kg m^2``,
``m = 5 kg``, ``l = 0.4 m``) needs to follow the reference: ``tau = J phi'' + m g l sin(phi)``.

Public API
----------
* :class:`FourierReference` (SI: Hz, rad); the paper's Table 4 is
  :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_HIP_FOURIER`
* :func:`fourier_angle`, :func:`fourier_derivatives`, :func:`gait_period`,
  :func:`harmonic_fourier_table`
* :func:`make_hip_reference_source` -> :class:`FourierReferenceSource` (a Drake ``LeafSystem``)
* :func:`fit_parallel_spring` -> :class:`SpringFit`, :func:`model_hip_torque`
"""

from __future__ import annotations

import sys
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import LeafSystem_
from drake_actuators.kernel import component
from drake_actuators.scalar import cos as _cos

__all__ = ["FourierReference", "fourier_angle", "fourier_derivatives",
           "gait_period", "harmonic_fourier_table", "FourierReferenceSource",
           "make_hip_reference_source", "SpringFit", "fit_parallel_spring", "model_hip_torque"]


def _as_float_tuple(name, values):
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"FourierReference.{name} = {values!r} is not allowed: "
                         "must be a sequence of finite real numbers") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"FourierReference.{name} = {values!r} is not allowed: "
                         "must be a non-empty 1-D sequence")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"FourierReference.{name} = {values!r} is not allowed: must be finite")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class FourierReference:
    """Coefficients of the cosine sum of eq. (12), in SI units.

    Attributes
    ----------
    frequencies : tuple of float
        f_i [Hz], >= 0; a term with ``f_i = 0`` is a constant ``m_i cos(dphi_i)`` (the offset).
    magnitudes : tuple of float
        m_i [rad], finite.
    phases : tuple of float
        dphi_i [rad], finite; added inside the cosine (``cos(2 pi f_i t + dphi_i)``).

    Notes
    -----
    All three have the same length. Use :meth:`from_degrees` for a table printed in degrees.
    """

    frequencies: tuple
    magnitudes: tuple
    phases: tuple

    def __post_init__(self):
        f = _as_float_tuple("frequencies", self.frequencies)
        m = _as_float_tuple("magnitudes", self.magnitudes)
        p = _as_float_tuple("phases", self.phases)
        if not (len(f) == len(m) == len(p)):
            raise ValueError(f"FourierReference: frequencies, magnitudes and phases must have the "
                             f"same length, got {len(f)}, {len(m)}, {len(p)}")
        if min(f) < 0:
            raise ValueError(f"FourierReference.frequencies = {f!r} [Hz] is not allowed: "
                             "must be >= 0")
        object.__setattr__(self, "frequencies", f)
        object.__setattr__(self, "magnitudes", m)
        object.__setattr__(self, "phases", p)

    @classmethod
    def from_degrees(cls, frequencies_hz, magnitudes_deg, phases_deg):
        """Build from a table in Hz / degrees / degrees (magnitudes and phases converted to rad)."""
        return cls(frequencies=tuple(frequencies_hz),
                   magnitudes=tuple(np.radians(np.asarray(magnitudes_deg, dtype=float))),
                   phases=tuple(np.radians(np.asarray(phases_deg, dtype=float))))


def _check_table(table):
    if not isinstance(table, FourierReference):
        raise ValueError(f"table = {table!r} is not allowed: must be a FourierReference")


def fourier_derivatives(t, table, order):
    """Time derivative of order ``order`` of eq. (12), exact.

    Parameters
    ----------
    t : float or array_like
        Time [s], finite.
    table : FourierReference
    order : int
        0 (angle [rad]), 1 (angular velocity [rad/s]), 2 (acceleration [rad/s^2]), ... (>= 0).

    Returns
    -------
    float or ndarray
        ``d^order phi / dt^order`` [rad/s^order], same shape as ``t``.
    """
    _check_table(table)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order = {order!r} is not allowed: must be an integer >= 0")
    t_arr = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t_arr)):
        raise ValueError(f"t = {t!r} [s] is not allowed: must be finite")
    w = 2.0 * np.pi * np.asarray(table.frequencies)
    m = np.asarray(table.magnitudes)
    p = np.asarray(table.phases)
    # w**0 = 1 also for w = 0 (numpy: 0.0**0 == 1), so the offset survives order 0 only
    amp = m * w ** int(order)
    arg = np.multiply.outer(t_arr, w) + p + int(order) * (np.pi / 2.0)
    out = np.sum(amp * np.cos(arg), axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def fourier_angle(t, table):
    """Eq. (12): ``phi(t) = sum_i m_i cos(2 pi f_i t + dphi_i)`` [rad] (see :func:`fourier_derivatives`)."""
    return fourier_derivatives(t, table, 0)


def gait_period(table):
    """Cycle period ``1 / f_1`` [s], f_1 the smallest non-zero frequency of ``table``."""
    _check_table(table)
    f = [fi for fi in table.frequencies if fi > 0]
    if not f:
        raise ValueError("FourierReference has no non-zero frequency: gait_period is undefined")
    return 1.0 / min(f)


def harmonic_fourier_table(table):
    """The table with each ``f_i`` replaced by ``n_i f_1`` (exactly periodic with period 1/f_1).

    ``n_i = round(f_i / f_min)`` and ``f_1 = sum n_i f_i / sum n_i^2`` (least squares). For
    :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_HIP_FOURIER` this gives ``n = 0..6`` and
    ``f_1 = 0.474505 Hz``.
    """
    _check_table(table)
    f = np.asarray(table.frequencies)
    if not np.any(f > 0):
        raise ValueError("FourierReference has no non-zero frequency: no harmonic series")
    n = np.round(f / f[f > 0].min())
    f1 = float(np.sum(n * f) / np.sum(n * n))
    return FourierReference(frequencies=tuple(n * f1), magnitudes=table.magnitudes,
                            phases=table.phases)




@component("FourierReferenceSource_", scope=sys.modules[__name__])
def FourierReferenceSource_(T):
    class Impl(LeafSystem_[T]):
        """Drake source of eq. (12) evaluated exactly at the context time (scalar-generic).

        Ports (the Drake ``@system`` block)::

            +-----------------------+
            |                       |-> angle                 [rad]     phi(t)
            | FourierReferenceSource|-> angular_velocity      [rad/s]   (if with_derivatives)
            |                       |-> angular_acceleration  [rad/s^2] (if with_derivatives)
            +-----------------------+

        With ``output_units='deg'`` the same ports carry deg, deg/s, deg/s^2 (for plotting
        against the paper only; diagrams use rad). No inputs, no state; outputs depend on time
        only. Converts to AutoDiffXd and Expression, so a diagram that contains it linearizes.
        """

        def _construct(self, table, output_units="rad", with_derivatives=True,
                       converter=None):
            _check_table(table)
            if output_units not in ("rad", "deg"):
                raise ValueError(f"output_units = {output_units!r} is not allowed: "
                                 "must be 'rad' or 'deg'")
            self.table = table
            self.output_units = output_units
            self.with_derivatives = with_derivatives
            self._scale = 1.0 if output_units == "rad" else 180.0 / math.pi
            time_only = {self.time_ticket()}
            names = ["angle"] + (["angular_velocity", "angular_acceleration"]
                                 if with_derivatives else [])
            for order, name in enumerate(names):
                self.DeclareVectorOutputPort(name, 1, self._make_calc(order),
                                             prerequisites_of_calc=time_only)

        def _make_calc(self, order):
            def calc(context, output):
                t = context.get_time()
                total = 0.0 * t
                for f, m, ph in zip(self.table.frequencies, self.table.magnitudes,
                                    self.table.phases):
                    w = 2.0 * math.pi * f
                    total = total + m * w ** order * _cos(w * t + ph + order * math.pi / 2)
                output.SetAtIndex(0, self._scale * total)
            return calc

    return Impl


FourierReferenceSource = FourierReferenceSource_[None]


def make_hip_reference_source(table, output_units="rad", with_derivatives=True):
    """A :class:`FourierReferenceSource` of ``table`` (a :class:`FourierReference`, e.g.
    :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_HIP_FOURIER`)."""
    return FourierReferenceSource(table, output_units=output_units,
                                  with_derivatives=with_derivatives)


class SpringFit(NamedTuple):
    """Result of :func:`fit_parallel_spring`."""

    stiffness: float
    """K [N m/rad]."""
    equilibrium_angle: float
    """phi_eq [rad]."""
    r_squared: float
    """Coefficient of determination of the fit, 1 - SS_res / SS_tot (<= 1)."""


def fit_parallel_spring(angle, torque):
    """Eq. (13): least-squares ``tau = K (phi - phi_eq)`` over a torque-angle profile.

    Parameters
    ----------
    angle : array_like
        phi [rad], at least 2 finite samples, not all equal.
    torque : array_like
        tau [N m], same length, finite, not all equal (K = 0 leaves phi_eq undefined).

    Returns
    -------
    SpringFit
        ``(stiffness K [N m/rad], equilibrium_angle phi_eq [rad], r_squared)``.
    """
    phi = np.asarray(angle, dtype=float).ravel()
    tau = np.asarray(torque, dtype=float).ravel()
    if phi.size != tau.size:
        raise ValueError(f"angle and torque must have the same length, got {phi.size} and {tau.size}")
    if phi.size < 2:
        raise ValueError(f"angle has {phi.size} samples: at least 2 are needed")
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(tau))):
        raise ValueError("angle and torque must be finite")
    if np.ptp(phi) == 0:
        raise ValueError("angle is constant: the stiffness is undefined")
    A = np.column_stack([phi, np.ones_like(phi)])
    (k, b), *_ = np.linalg.lstsq(A, tau, rcond=None)
    ss_tot = float(np.sum((tau - tau.mean()) ** 2))
    if ss_tot == 0 or k == 0:
        raise ValueError("torque does not vary with angle (K = 0): phi_eq is undefined")
    ss_res = float(np.sum((tau - (k * phi + b)) ** 2))
    return SpringFit(stiffness=float(k), equilibrium_angle=float(-b / k),
                     r_squared=1.0 - ss_res / ss_tot)


def model_hip_torque(t, table, inertia, m, l, g=9.81):
    """Torque [N m] the pendulum load of eqs. (7)-(8) needs to follow eq. (12).

    ``tau(t) = J phi''(t) + m g l sin(phi(t))`` with ``phi`` from :func:`fourier_angle`.

    Parameters
    ----------
    t : float or array_like
        Time [s].
    table : FourierReference
    inertia : float
        J [kg m^2] about the axis, > 0 (paper: ``m l^2 = 0.8``).
    m : float
        Pendulum mass [kg], > 0.
    l : float
        Distance of the mass from the axis [m], > 0.
    g : float
        Gravitational acceleration [m/s^2], >= 0.
    """
    for name, value, lo_ok in (("inertia", inertia, lambda v: v > 0), ("m", m, lambda v: v > 0),
                               ("l", l, lambda v: v > 0), ("g", g, lambda v: v >= 0)):
        try:
            ok = math.isfinite(value) and lo_ok(value)
        except TypeError:
            ok = False
        if not ok:
            rng = ">= 0" if name == "g" else "> 0"
            raise ValueError(f"model_hip_torque: {name} = {value!r} is not allowed: "
                             f"must be finite and {rng}")
    phi = fourier_derivatives(t, table, 0)
    acc = fourier_derivatives(t, table, 2)
    return inertia * acc + m * g * l * np.sin(phi)
