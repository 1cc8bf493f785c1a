"""PID controller: one set of gains, a continuous form for analysis and a sampled form for simulation.

Control law (Leal Junior et al., "Series Elastic Actuator: Design, Analysis and Comparison", 2016,
DOI 10.5772/63573, eq. (8) is the ideal form ``C(s) = Kp + Ki/s + Kd s``). An ideal derivative is
improper (no state-space realisation), so the realisable form used here filters it::

    C(s) = kp + ki / s + kd s / (s / w_d + 1),        w_d = 2 pi f_d            (acting on e = r - y)

``f_d = derivative_filter_frequency`` [Hz] puts the filter pole far above the closed-loop bandwidth
(the default 1 kHz is 25x the ~40 Hz force bandwidth of the paper's electric SEA and above its
motor-electrical and stiff-structure modes, and adds only atan(50/1000) = 2.9 deg of lag to the
derivative term at 50 Hz). ``derivative_filter_frequency=None`` gives the paper's ideal eq. (8):
allowed for the tuning mathematics (:mod:`drake_actuators.control.tuning`) and for the sampled form
(a backward difference of an ideal derivative is proper), refused by the continuous Drake form.

Two Drake forms, one source (see :func:`add_pid`):

* ``form='continuous'``: ``to_linear_system(pid_transfer_function(gains))`` -- a continuous
  ``LinearSystem`` with direct feedthrough ``kp + kd w_d``; for linearization and Bode analysis.
* ``form='sampled'`` (period ``T``): the ideal sampler / computation / hold of a digital controller::

      e --> [discrete LinearSystem C_d(z), period T] --> [ZeroOrderHold(T)  or  DiscreteTimeDelay(T, N)]
        --> [Saturation(lo, hi)] --> u

  ``u(t) = y_k = C_d e_k`` on ``[kT, (k+1)T)`` with ``e_k = e(kT)``; ``delay_steps = N`` holds
  ``y_{k-N}`` instead (a computation/communication delay of ``N T``). The hold sits on the
  *output*: Drake applies all discrete updates of one instant simultaneously from the pre-update
  state, so a ``ZeroOrderHold`` in front of the discrete controller would feed its state update
  ``e_{k-1}`` but its feedthrough ``D e_k``; sampling the error inside the discrete system and holding
  its output realises exactly ``u_k = C_d(z) e_k`` (checked against ``control`` in the tests). The
  output is a state of the hold, so the sampled controller has no direct feedthrough (no algebraic
  loop with a plant that has one).

Discretization ``method`` of the sampled form: ``'split'`` (default) discretizes term by term --
proportional exact, integral by the zero-order-hold equivalent of ``1/s`` (``T/(z - 1)``, forward
Euler: no feedthrough from the integral), derivative by the backward difference
``kd w_d (z - 1) / ((1 + w_d T) z - 1)`` (``kd (z - 1)/(T z)`` for the ideal derivative). The
backward difference stays well behaved when ``w_d T >> 1`` (a fast filter at a slow rate), where
Tustin puts the filter pole near ``z = -1`` (ringing) and ZOH turns the derivative gain into
``kd w_d`` per sample. Any ``control.c2d`` method name (``'tustin'``, ``'zoh'``, ``'backward_diff'``,
...) instead discretizes the whole filtered ``C(s)``.

Anti-windup (``add_pid(..., output_limits=(lo, hi), anti_windup=...)``, default ``None``: no
anti-windup, the structure above). With a saturated output the integral keeps integrating the
error while the output sits on its limit ("windup") and must be unwound before the output leaves
it. ``anti_windup`` replaces the controller by one :class:`SaturatedPid` leaf (the same ``C(s)``
or split ``C_d(z)``, states ``[x_i, x_d]``: integral and derivative filter) whose output is
``u_sat = clamp(u, lo, hi)``, ``u = kp e + x_i + D e``:

* ``'clamping'`` (conditional integration): the integral stops (``x_i' = 0``, or
  ``x_i[k+1] = x_i[k]``) while ``u`` is beyond a limit and ``ki e`` drives it further out;
* ``'back_calculation'`` (Astrom and Hagglund, *Advanced PID Control*, 2006, Sec. 3.5): the
  integral is fed back the saturation excess, ``x_i' = ki e + (u_sat - u) / T_t`` (sampled:
  ``x_i[k+1] = x_i[k] + T (ki e_k + (u_sat,k - u_k) / T_t)``), with the tracking time constant
  ``T_t`` [s] (default ``sqrt(T_i T_d)`` for a PID, ``T_i = kp/ki``, ``T_d = kd/kp``, and
  ``T_i`` for a PI).

Inside the limits both are exactly the PID above (tested to round-off); the linearization at an
unsaturated point is ``C(s)``. The sampled form needs ``method='split'`` (the only one with a
separate integral state).

Drake's own :class:`pydrake.systems.controllers.PidController` is used when the plant provides
the derivative of the measured quantity (:func:`make_drake_pid`).
"""

from __future__ import annotations

import sys

import numpy as np
import control
from pydrake.systems.framework import BasicVector_, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (Adder, DiscreteTimeDelay, Gain, Saturation,
                                        ZeroOrderHold)
from pydrake.systems.controllers import PidController

from drake_actuators.control.linear import to_linear_system
from drake_actuators.kernel import component, keyed_output
from drake_actuators.scalar import clamp, where
from drake_actuators.params import param, parameters, Params

__all__ = ["PidGains", "DEFAULT_DERIVATIVE_FILTER_FREQUENCY", "pid_transfer_function",
           "pid_discrete_transfer_function", "add_pid", "add_error_pid", "make_pid_diagram",
           "make_drake_pid", "ANTI_WINDUP", "SaturatedPid", "SaturatedPid_",
           "default_tracking_time", "error_junction", "build_error_controller"]

#: Anti-windup schemes of :func:`add_pid` (``None``: none).
ANTI_WINDUP = ("clamping", "back_calculation")

DEFAULT_DERIVATIVE_FILTER_FREQUENCY = 1.0e3
"""Default derivative filter corner f_d [Hz] (assumed: the paper gives the ideal form only)."""


@parameters
class PidGains(Params):
    """Gains of a parallel PID controller acting on the error ``e = r - y``.

    The units of ``u`` and ``e`` are those of the loop (e.g. force error [N] -> motor voltage [V]).
    """

    kp: float = param("", ">= 0", "Proportional gain [u/e].")
    ki: float = param("", ">= 0", "Integral gain [u/(e s)].")
    kd: float = param("", ">= 0", "Derivative gain [u s/e].")
    derivative_filter_frequency: float | None = param(
        "Hz", "> 0", "Corner f_d of the first-order derivative filter ``kd s / (s/(2 pi f_d) + "
        "1)``, the default :data:`DEFAULT_DERIVATIVE_FILTER_FREQUENCY` (1 kHz). ``None``: ideal "
        "derivative (the paper's eq. (8)), improper, so not realisable as a continuous Drake "
        "system.", default=DEFAULT_DERIVATIVE_FILTER_FREQUENCY)

    @property
    def derivative_filter_pole(self) -> float | None:
        """w_d = 2 pi f_d [rad/s] (``None`` for the ideal derivative)."""
        f = self.derivative_filter_frequency
        return None if f is None else 2.0 * np.pi * f


def default_tracking_time(gains: PidGains) -> float:
    """T_t [s] of back-calculation: ``sqrt(T_i T_d)`` (``T_i = kp/ki``, ``T_d = kd/kp``) for a
    PID, ``T_i`` for a PI (Astrom and Hagglund 2006, Sec. 3.5)."""
    if not (gains.kp > 0 and gains.ki > 0):
        raise ValueError(f"back-calculation needs a tracking_time [s] for gains with kp = "
                         f"{gains.kp!r}, ki = {gains.ki!r} (the default sqrt(T_i T_d) needs "
                         "kp > 0 and ki > 0)")
    ti = gains.kp / gains.ki
    return float(np.sqrt(ti * gains.kd / gains.kp)) if gains.kd > 0 else float(ti)


@component("SaturatedPid_", scope=sys.modules[__name__])
def SaturatedPid_(T):
    class Impl(LeafSystem_[T]):
        """PID with a saturated output and anti-windup (see the module docstring).

        Ports::

                     +--------------+
            error -->| SaturatedPid |--> control   u_sat = clamp(kp e + x_i + D e, lo, hi)
                     |              |--> integral  x_i
                     +--------------+

        State ``[x_i, x_d]``: continuous (``period=None``: ``x_d' = w_d (e - x_d)``,
        ``D e = kd w_d (e - x_d)``) or discrete at ``period`` (the split ``C_d(z)``:
        ``x_d[k+1] = c x_d[k] + e_k``, ``D e = (kd'/a) (e_k + (c - 1) x_d[k])``, ``c = b/a``).
        """

        def _construct(self, gains: PidGains, limits, anti_windup: str, tracking_time=None,
                       period=None, converter=None):
            self.gains, self.limits, self.anti_windup = gains, tuple(limits), anti_windup
            self.tracking_time, self.period = tracking_time, period
            self._e = self.DeclareVectorInputPort("error", 1)
            if period is None:
                self._xc = self.DeclareContinuousState(2)
                state = {self.xc_ticket()}
            else:
                self._xd = self.DeclareDiscreteState(BasicVector_[T](np.zeros(2)))
                self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
                state = {self.xd_ticket()}
            self.DeclareVectorOutputPort("control", 1, keyed_output(self._law, 2),
                                         prerequisites_of_calc=state | {self._e.ticket()})
            self.DeclareVectorOutputPort("integral", 1, keyed_output(self._x, 0),
                                         prerequisites_of_calc=state)

        def _x(self, context):
            if self.period is None:
                x = context.get_continuous_state_vector()
            else:
                x = context.get_discrete_state(self._xd)
            return x.GetAtIndex(0), x.GetAtIndex(1)

        def _law(self, context):
            """(e, u unsaturated, u_sat, x_i, x_d' (continuous) or x_d[k+1] (sampled))."""
            g = self.gains
            e = self._e.Eval(context)[0]
            xi, xd = self._x(context)
            if self.period is None:
                wd = g.derivative_filter_pole
                if wd is None:                              # kd = 0: no derivative term
                    d, xd_next = 0 * e, -xd
                else:
                    d = g.kd * wd * (e - xd)
                    xd_next = wd * (e - xd)                 # x_d'
            else:
                a, b, kdd = _split_derivative(g, self.period)
                c = b / a
                d = (kdd / a) * (e + (c - 1.0) * xd)
                xd_next = c * xd + e                        # x_d[k+1]
            u = g.kp * e + xi + d
            lo, hi = self.limits
            return e, u, clamp(u, lo + 0 * u, hi + 0 * u), xi, xd_next

        def _integral_rate(self, e, u, u_sat):
            """x_i' (continuous) or (x_i[k+1] - x_i[k]) / T (sampled)."""
            drive = self.gains.ki * e
            if self.anti_windup == "clamping":
                lo, hi = self.limits
                zero = 0 * drive
                return where(u > hi, where(drive > 0, zero, drive),
                             where(u < lo, where(drive < 0, zero, drive), drive))
            return drive + (u_sat - u) / self.tracking_time

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.period is not None:         # sampled: no continuous state
                return
            e, u, u_sat, _, xd_rate = self._law(context)
            v = derivatives.get_mutable_vector()
            v.SetAtIndex(0, self._integral_rate(e, u, u_sat))
            v.SetAtIndex(1, xd_rate)

        def _update(self, context, discrete_state):
            e, u, u_sat, xi, xd_next = self._law(context)
            out = discrete_state.get_mutable_vector(self._xd)
            out.SetAtIndex(0, xi + self.period * self._integral_rate(e, u, u_sat))
            out.SetAtIndex(1, xd_next)

    return Impl


SaturatedPid = SaturatedPid_[None]


def _split_derivative(gains: PidGains, T: float):
    """(a, b, kd') of the split derivative ``kd' (z - 1) / (a z - b)`` (module docstring)."""
    wd = gains.derivative_filter_pole
    if wd is None:
        return 1.0, 0.0, gains.kd / T
    return 1.0 + wd * T, 1.0, gains.kd * wd


def pid_transfer_function(gains: PidGains) -> control.TransferFunction:
    """Continuous ``C(s) = kp + ki/s + kd s/(s/w_d + 1)`` (ideal ``kp + ki/s + kd s`` if f_d is None).

    Filtered: ``C(s) = ((kp + kd w_d) s^2 + (kp w_d + ki) s + ki w_d) / (s^2 + w_d s)``.
    Ideal: ``C(s) = (kd s^2 + kp s + ki) / s`` (improper if kd > 0).
    """
    kp, ki, kd = gains.kp, gains.ki, gains.kd
    wd = gains.derivative_filter_pole
    if wd is None:
        return control.tf([kd, kp, ki], [1.0, 0.0])
    return control.tf([kp + kd * wd, kp * wd + ki, ki * wd], [1.0, wd, 0.0])


def pid_discrete_transfer_function(gains: PidGains, period: float,
                                   method: str = "split") -> control.TransferFunction:
    """Discrete ``C_d(z)`` (dt = ``period``) used by the sampled form; see the module docstring.

    Parameters
    ----------
    gains : PidGains
    period : float
        Sample period T [s], > 0.
    method : str
        ``'split'`` (default): ``kp + ki T/(z-1) + kd w_d (z-1)/((1 + w_d T) z - 1)``;
        otherwise a ``control.c2d`` method applied to the filtered ``C(s)`` (for an ideal
        derivative only ``'backward_diff'``-like term-wise forms are proper, so use ``'split'``).
    """
    T = _check_period(period)
    kp, ki, kd = gains.kp, gains.ki, gains.kd
    wd = gains.derivative_filter_pole
    if method == "split":
        # C_d(z) = kp + ki T/(z - 1) + kd' (z - 1)/(a z - b), written over (z - 1)(a z - b)
        if wd is None:
            a, b, kdd = 1.0, 0.0, kd / T
        else:
            a, b, kdd = 1.0 + wd * T, 1.0, kd * wd
        z1 = np.array([1.0, -1.0])
        zb = np.array([a, -b])
        num = kp * np.polymul(z1, zb) + np.polyadd(np.zeros(3), ki * T * zb) \
            + kdd * np.polymul(z1, z1)
        den = np.polymul(z1, zb)
        return control.tf(num / a, den / a, T)
    if wd is None:
        raise ValueError(f"pid_discrete_transfer_function: method={method!r} discretizes the whole "
                         f"C(s), which is improper for an ideal derivative "
                         f"(derivative_filter_frequency=None); use method='split'")
    return control.c2d(pid_transfer_function(gains), T, method=method)


def _check_period(period):
    if period is None:
        raise ValueError("form='sampled' needs period [s] > 0, got None")
    try:
        ok = np.isfinite(period) and period > 0
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"period = {period!r} [s] is not allowed: must be finite and > 0")
    return float(period)


def _check_common(form, period, delay_steps, output_limits):
    if form not in ("continuous", "sampled"):
        raise ValueError(f"form = {form!r} is not allowed: must be 'continuous' or 'sampled'")
    if not (isinstance(delay_steps, (int, np.integer)) and delay_steps >= 0):
        raise ValueError(f"delay_steps = {delay_steps!r} is not allowed: must be an integer >= 0")
    if form == "continuous":
        if delay_steps:
            raise ValueError("delay_steps > 0 needs form='sampled' (a delay of N sample periods)")
        if period is not None:
            raise ValueError("period is only used by form='sampled'; pass period=None with "
                             "form='continuous'")
    else:
        _check_period(period)
    if output_limits is not None:
        lo, hi = output_limits
        lo = -np.inf if lo is None else lo
        hi = np.inf if hi is None else hi
        if np.isnan(lo) or np.isnan(hi) or not lo < hi:
            raise ValueError(f"output_limits = {output_limits!r} is not allowed: must be (lo, hi) "
                             f"with lo < hi (None for an open side)")
        return float(lo), float(hi)
    return None


def add_pid(builder, gains: PidGains, form: str = "continuous", period: float | None = None,
            delay_steps: int = 0, output_limits=None, name: str = "pid", method: str = "split",
            anti_windup: str | None = None, tracking_time: float | None = None):
    """Add a PID acting on an error signal to ``builder``; return ``(input_port, output_port)``.

    Parameters
    ----------
    builder : pydrake.systems.framework.DiagramBuilder
    gains : PidGains
    form : {'continuous', 'sampled'}
        ``'continuous'``: one continuous ``LinearSystem`` realising ``pid_transfer_function(gains)``
        (needs a derivative filter). ``'sampled'``: discrete ``C_d(z)`` -> hold (or delay) at
        ``period``; see the module docstring.
    period : float or None
        Sample period T [s] of the sampled form (required there, refused for continuous).
    delay_steps : int
        Output delay N >= 0 in sample periods (sampled form only): ``u`` on ``[kT, (k+1)T)`` is
        ``y_{k-N}``; zero for the first ``N T``.
    output_limits : (lo, hi) or None
        Saturation of the control output (``None`` for an open side), e.g. the drive voltage.
    name : str
        Prefix of the added systems' names (unique within ``builder``).
    method : str
        Discretization of the sampled form (default ``'split'``; see
        :func:`pid_discrete_transfer_function`).
    anti_windup : {None, 'clamping', 'back_calculation'}
        ``None`` (default): no anti-windup (the structure of the module docstring, unchanged).
        Otherwise the controller is one :class:`SaturatedPid` (named ``name + "_aw"``) whose
        output is already saturated at ``output_limits`` (required); see the module docstring.
    tracking_time : float, optional
        T_t [s] > 0 of ``'back_calculation'`` (default :func:`default_tracking_time`); the
        sampled form needs ``period / T_t < 2`` (a stable tracking recursion).

    Returns
    -------
    (InputPort, OutputPort)
        The error input ``e`` (size 1) and the control output ``u`` (size 1), to be connected or
        exported by the caller.
    """
    limits = _check_common(form, period, delay_steps, output_limits)
    if anti_windup is not None:
        return _add_saturated_pid(builder, gains, form, period, delay_steps, limits, name, method,
                                  anti_windup, tracking_time)
    if tracking_time is not None:
        raise ValueError("tracking_time is only used with anti_windup='back_calculation'")
    if form == "continuous":
        if gains.derivative_filter_frequency is None and gains.kd != 0:
            raise ValueError("form='continuous' with derivative_filter_frequency=None: the ideal PID "
                             "kp + ki/s + kd s is improper (numerator degree 2 > denominator degree 1) "
                             "and has no LinearSystem realisation; give a derivative filter frequency")
        ctrl = builder.AddNamedSystem(f"{name}_C", to_linear_system(pid_transfer_function(gains)))
        out = ctrl.get_output_port()
    else:
        T = float(period)
        ctrl = builder.AddNamedSystem(
            f"{name}_Cd", to_linear_system(pid_discrete_transfer_function(gains, T, method)))
        if delay_steps == 0:
            hold = builder.AddNamedSystem(f"{name}_hold", ZeroOrderHold(T, 1))
        else:
            hold = builder.AddNamedSystem(f"{name}_delay", DiscreteTimeDelay(T, int(delay_steps), 1))
        builder.Connect(ctrl.get_output_port(), hold.get_input_port())
        out = hold.get_output_port()
    return ctrl.get_input_port(), _saturate(builder, out, limits, name)


def _saturate(builder, out, limits, name):
    """``out`` through a ``Saturation(lo, hi)`` named ``{name}_saturation`` (``limits`` None:
    ``out`` itself)."""
    if limits is None:
        return out
    sat = builder.AddNamedSystem(f"{name}_saturation",
                                 Saturation(np.array([limits[0]]), np.array([limits[1]])))
    builder.Connect(out, sat.get_input_port())
    return sat.get_output_port()


def _add_saturated_pid(builder, gains, form, period, delay_steps, limits, name, method,
                       anti_windup, tracking_time):
    if anti_windup not in ANTI_WINDUP:
        raise ValueError(f"anti_windup = {anti_windup!r} is not allowed: must be None or one of "
                         f"{ANTI_WINDUP}")
    if limits is None:
        raise ValueError(f"anti_windup = {anti_windup!r} needs output_limits = (lo, hi): without "
                         "a saturation there is no windup to prevent")
    if anti_windup == "back_calculation":
        tt = default_tracking_time(gains) if tracking_time is None else tracking_time
        if isinstance(tt, bool) or not (np.isfinite(tt) and tt > 0):
            raise ValueError(f"tracking_time = {tracking_time!r} [s] is not allowed: must be "
                             "finite and > 0")
        tt = float(tt)
        if form == "sampled" and not period / tt < 2.0:
            raise ValueError(f"tracking_time = {tt:g} s with period = {period:g} s: the sampled "
                             "back-calculation recursion x_i[k+1] - x_i* = (1 - T/T_t) (x_i[k] - "
                             "x_i*) needs T/T_t < 2")
    else:
        if tracking_time is not None:
            raise ValueError("tracking_time is only used with anti_windup='back_calculation'")
        tt = None
    if form == "continuous":
        if gains.derivative_filter_frequency is None and gains.kd != 0:
            raise ValueError("form='continuous' with derivative_filter_frequency=None: the ideal "
                             "derivative has no continuous realisation; give a derivative filter "
                             "frequency")
        ctrl = builder.AddNamedSystem(f"{name}_aw", SaturatedPid(gains, limits, anti_windup, tt))
        return ctrl.get_input_port(0), ctrl.GetOutputPort("control")
    if method != "split":
        raise ValueError(f"anti_windup needs method='split' in the sampled form (a separate "
                         f"integral state), got method={method!r}")
    T = float(period)
    ctrl = builder.AddNamedSystem(f"{name}_aw", SaturatedPid(gains, limits, anti_windup, tt, T))
    if delay_steps == 0:
        hold = builder.AddNamedSystem(f"{name}_hold", ZeroOrderHold(T, 1))
    else:
        hold = builder.AddNamedSystem(f"{name}_delay", DiscreteTimeDelay(T, int(delay_steps), 1))
    builder.Connect(ctrl.GetOutputPort("control"), hold.get_input_port())
    return ctrl.get_input_port(0), hold.get_output_port()


def make_pid_diagram(gains: PidGains, form: str = "continuous", period: float | None = None,
                     delay_steps: int = 0, output_limits=None, method: str = "split",
                     name: str = "pid", anti_windup: str | None = None,
                     tracking_time: float | None = None):
    """A PID with its error junction as a Diagram: ``u = PID(reference - measurement)``.

    Ports::

                     +-----------+
        reference -->|           |
                     |    pid    |--> control
      measurement -->|           |
                     +-----------+

    ``reference`` and ``measurement`` (size 1, same unit, e.g. force [N]), ``control`` (size 1).
    The other arguments are those of :func:`add_pid`.
    """
    b = DiagramBuilder()
    e_in, u_out = add_pid(b, gains, form=form, period=period, delay_steps=delay_steps,
                          output_limits=output_limits, name=name, method=method,
                          anti_windup=anti_windup, tracking_time=tracking_time)
    junction = error_junction(b, name)
    b.Connect(junction[1].get_output_port(), e_in)
    return build_error_controller(b, junction, u_out, name)


def error_junction(builder, name: str):
    """Add ``{name}_negate`` and ``{name}_error``, the junction ``reference - measurement`` of a
    controller diagram; returns them (connect ``[1]``'s output to the controller's input)."""
    neg = builder.AddNamedSystem(f"{name}_negate", Gain(-1.0, 1))
    add = builder.AddNamedSystem(f"{name}_error", Adder(2, 1))
    builder.Connect(neg.get_output_port(), add.get_input_port(1))
    return neg, add


def build_error_controller(builder, junction, control_out, name: str):
    """Export the :func:`error_junction`'s inputs as ``reference`` and ``measurement`` and
    ``control_out`` as ``control``; build the diagram, named ``name``."""
    neg, add = junction
    builder.ExportInput(add.get_input_port(0), "reference")
    builder.ExportInput(neg.get_input_port(), "measurement")
    builder.ExportOutput(control_out, "control")
    d = builder.Build()
    d.set_name(name)
    return d


def add_error_pid(builder, gains: PidGains, name: str = "pid", **kwargs):
    """Add :func:`make_pid_diagram` ``(gains, **kwargs)`` to ``builder`` and return it.

    The returned subsystem has input ports ``reference``, ``measurement`` and output ``control``.
    """
    return builder.AddSystem(make_pid_diagram(gains, name=name, **kwargs))


def make_drake_pid(gains: PidGains) -> PidController:
    """Drake's ``PidController`` with the same gains, for a plant that outputs ``[y, ydot]``.

    ``u = kp (r - y) + kd (rdot - ydot) + ki integral(r - y) dt`` -- the ideal eq. (8) with the
    derivative taken from the measured rate (no filter; ``derivative_filter_frequency`` is ignored).

    Ports (in this order)::

                          +---------------+
        estimated_state ->|               |
          [y, ydot]       | PidController |--> control   u
        desired_state  -->|               |
          [r, rdot]       +---------------+

    Use it when the plant provides the derivative of the measured quantity (e.g. a position loop
    with a velocity output); it agrees with the filtered :func:`pid_transfer_function` for
    ``w << 2 pi f_d``. For a force loop whose rate is not measured use :func:`add_pid`.
    """
    return PidController(kp=np.array([gains.kp]), ki=np.array([gains.ki]), kd=np.array([gains.kd]))
