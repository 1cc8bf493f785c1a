"""Lead-lag force and motion controllers with gravity feedforward (the PREHydrA knee actuator's),
and the skewed-sine reference.

"Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration
Exoskeleton Technology", Sec. IV-B (force controller, Fig. 5), Sec. IV-C (motion controller and
gravity feedforward, Fig. 6) and Sec. VI-B (reference).

Force controller (PID with leaky integrator and finite derivative, on the load-cell force error
``e_F = F_ref - F_out``; output: the drive's velocity command ``u_v`` [m/s])::

    C_F(s) = k_F (s + z_iF)/(s + p_iF) (s + z_dF)/(s + p_dF)
    k_F = 1.77e-2 m/(N s), p_iF = 1.89 rad/s, z_iF = z_dF = 100.5 rad/s, p_dF = 1005 rad/s

Motion controller (PD-type lead with a low-pass filter, on ``e_theta = theta_ref - theta_p``;
output: force reference [N]) and gravity feedforward::

    C_theta(s) = k_theta (s + z_d)/(s + p_d) p_f/(s + p_f)
    k_theta = 1.35e4 N/rad, z_d = 10 rad/s, p_d = 100.5 rad/s, p_f = 63 rad/s  (P_f = p_f: unit DC
    gain of the filter, assumed -- the paper names P_f without a value)
    FF = m g l sin(theta_ref) / r(theta_ref)                       [N]
    F_ref = C_theta e_theta + FF

(``FF`` is the actuator force that holds the pendulum against gravity: the gravity torque on the
pendulum is ``-m g l sin(theta)``, the actuator torque ``r F``.)

Two forms, one source (the python-control transfer functions above): ``form='continuous'`` a
continuous ``LinearSystem`` for linearization; ``form='sampled'`` the Tustin discretization at the
real-time target's period followed by a ``ZeroOrderHold`` (the output is held, so the sampled
controller has no direct feedthrough; see :mod:`drake_actuators.control.linear`).

Reference of the motion experiments (Sec. VI-B)::

    theta_r(t) = theta_0 + (theta_f - theta_0) t / t_step - (theta_f - theta_0)/(2 pi) sin(2 pi t / t_step)

held at ``theta_f`` after ``t_step`` (and at ``theta_0`` before 0); its peak velocity is
``2 (theta_f - theta_0) / t_step`` at ``t_step / 2``.
"""

from __future__ import annotations

import sys

import control
import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Adder, Gain, Saturation, ZeroOrderHold

from drake_actuators.control.linear import to_linear_system
from drake_actuators.control.pid import build_error_controller, error_junction
from drake_actuators.kernel import component
from drake_actuators.mechanical.linkage import KneeGeometryParams, moment_arm
from drake_actuators.mechanical.pendulum import PendulumParams, _sin
from drake_actuators.params import param, parameters, Params

__all__ = ["ForceControllerGains", "MotionControllerGains", "force_controller_tf", "motion_controller_tf",
           "make_tf_controller", "make_force_controller", "make_motion_controller",
           "GravityFeedforward", "GravityFeedforward_", "gravity_feedforward",
           "skewed_sine", "skewed_sine_velocity", "skewed_sine_peak_velocity", "CONTROLLER_FORMS"]

CONTROLLER_FORMS = ("continuous", "sampled")


@parameters
class ForceControllerGains(Params):
    """C_F of Sec. IV-B."""

    gain: float = param("m/(N s)", "> 0", "k_F.")
    integrator_pole: float = param("rad/s", "> 0", "p_iF.")
    integrator_zero: float = param("rad/s", "> 0", "z_iF.")
    derivative_zero: float = param("rad/s", "> 0", "z_dF.")
    derivative_pole: float = param("rad/s", "> 0", "p_dF.")


@parameters
class MotionControllerGains(Params):
    """C_theta of Sec. IV-C."""

    gain: float = param("N/rad", "> 0", "k_theta.")
    derivative_zero: float = param("rad/s", "> 0", "z_d.")
    derivative_pole: float = param("rad/s", "> 0", "p_d.")
    filter_pole: float = param("rad/s", "> 0", "p_f.")
    filter_gain: float | None = param("rad/s", "> 0", "P_f; None: ``P_f = p_f``, unit DC gain.",
                                      default=None)


def force_controller_tf(g: ForceControllerGains) -> control.TransferFunction:
    """C_F(s) [m/s per N] as a python-control transfer function."""
    s = control.tf("s")
    return g.gain * (s + g.integrator_zero) / (s + g.integrator_pole) \
        * (s + g.derivative_zero) / (s + g.derivative_pole)


def motion_controller_tf(g: MotionControllerGains) -> control.TransferFunction:
    """C_theta(s) [N/rad] as a python-control transfer function."""
    s = control.tf("s")
    pf = g.filter_pole if g.filter_gain is None else g.filter_gain
    return g.gain * (s + g.derivative_zero) / (s + g.derivative_pole) * pf / (s + g.filter_pole)


def make_tf_controller(tf, form: str = "continuous", period: float | None = None,
                       output_limits=None, name: str = "controller", method: str = "tustin"):
    """``u = C(reference - measurement)`` as a Diagram with ports ``reference``, ``measurement``
    -> ``control``. ``form='sampled'``: ``C`` discretized at ``period`` [s] with ``method`` and its
    output held by a ``ZeroOrderHold`` (then saturated to ``output_limits`` if given)."""
    if form not in CONTROLLER_FORMS:
        raise ValueError(f"form = {form!r} is not allowed: must be one of {CONTROLLER_FORMS}")
    b = DiagramBuilder()
    junction = error_junction(b, name)
    if form == "continuous":
        if period is not None:
            raise ValueError("period is only used by form='sampled'")
        c = b.AddNamedSystem(f"{name}_C", to_linear_system(tf))
        out = c.get_output_port()
    else:
        if period is None or not (np.isfinite(period) and period > 0):
            raise ValueError(f"form='sampled' needs period [s] > 0, got {period!r}")
        c = b.AddNamedSystem(f"{name}_Cd", to_linear_system(tf, dt=float(period), method=method))
        hold = b.AddNamedSystem(f"{name}_hold", ZeroOrderHold(float(period), 1))
        b.Connect(c.get_output_port(), hold.get_input_port())
        out = hold.get_output_port()
    b.Connect(junction[1].get_output_port(), c.get_input_port())
    if output_limits is not None:
        sat = b.AddNamedSystem(f"{name}_saturation", Saturation([output_limits[0]], [output_limits[1]]))
        b.Connect(out, sat.get_input_port())
        out = sat.get_output_port()
    return build_error_controller(b, junction, out, name)


def make_force_controller(gains: ForceControllerGains,
                          form: str = "continuous", period: float | None = None,
                          velocity_limit: float | None = None):
    """C_F: ``reference`` F_ref [N], ``measurement`` F_out [N] -> ``control`` u_v [m/s]."""
    lim = None if velocity_limit is None else (-velocity_limit, velocity_limit)
    return make_tf_controller(force_controller_tf(gains), form, period, lim, "force_controller")


@component("GravityFeedforward_", scope=sys.modules[__name__])
def GravityFeedforward_(T):
    class Impl(LeafSystem_[T]):
        """``angle_reference`` [rad] -> ``force`` [N] = m g l sin(theta_ref) / r(theta_ref)."""

        def _construct(self, pendulum: PendulumParams, knee: KneeGeometryParams,
                       converter=None):
            self.pendulum, self.knee = pendulum, knee
            self._q = self.DeclareVectorInputPort("angle_reference", 1)
            self.DeclareVectorOutputPort("force", 1, self._calc)

        def _calc(self, context, out):
            q = self._q.Eval(context)[0]
            out.SetAtIndex(0, self.pendulum.gravity_gain * _sin(q) / moment_arm(self.knee, q))

    return Impl


GravityFeedforward = GravityFeedforward_[None]


def gravity_feedforward(theta, pendulum: PendulumParams, knee: KneeGeometryParams):
    """FF [N] = m g l sin(theta) / r(theta) (NumPy)."""
    theta = np.asarray(theta, dtype=float)
    return pendulum.gravity_gain * np.sin(theta) / moment_arm(knee, theta)


def make_motion_controller(gains: MotionControllerGains, pendulum: PendulumParams,
                           knee: KneeGeometryParams, form: str = "continuous",
                           period: float | None = None, feedforward: bool = True):
    """C_theta + FF (Fig. 6): ``angle_reference``, ``angle`` [rad] -> ``force_reference`` [N]
    and ``feedforward`` [N]. ``feedforward=False`` drops FF (the output ``feedforward`` is 0)."""
    b = DiagramBuilder()
    c = b.AddNamedSystem("C_theta", make_tf_controller(motion_controller_tf(gains), form, period,
                                                       None, "motion_controller"))
    ref = b.AddNamedSystem("angle_reference", Gain(1.0, 1))
    b.Connect(ref.get_output_port(), c.GetInputPort("reference"))
    add = b.AddNamedSystem("force_reference_sum", Adder(2, 1))
    b.Connect(c.GetOutputPort("control"), add.get_input_port(0))
    if feedforward:
        ff = b.AddNamedSystem("gravity_feedforward", GravityFeedforward(pendulum, knee))
        b.Connect(ref.get_output_port(), ff.get_input_port())
        ffp = ff.get_output_port()
    else:
        ff = b.AddNamedSystem("gravity_feedforward", Gain(0.0, 1))
        b.Connect(ref.get_output_port(), ff.get_input_port())
        ffp = ff.get_output_port()
    b.Connect(ffp, add.get_input_port(1))
    b.ExportInput(ref.get_input_port(), "angle_reference")
    b.ExportInput(c.GetInputPort("measurement"), "angle")
    b.ExportOutput(add.get_output_port(), "force_reference")
    b.ExportOutput(ffp, "feedforward")
    d = b.Build()
    d.set_name("motion_controller")
    return d


def skewed_sine(t, t_step: float, theta_0: float, theta_f: float):
    """theta_r(t) [rad] of Sec. VI-B (NumPy; held at the ends outside [0, t_step])."""
    t = np.asarray(t, dtype=float)
    tc = np.clip(t, 0.0, t_step)
    d = theta_f - theta_0
    return theta_0 + d * tc / t_step - d / (2 * np.pi) * np.sin(2 * np.pi * tc / t_step)


def skewed_sine_velocity(t, t_step: float, theta_0: float, theta_f: float):
    """d theta_r / dt [rad/s] (0 outside [0, t_step])."""
    t = np.asarray(t, dtype=float)
    inside = (t >= 0) & (t <= t_step)
    d = theta_f - theta_0
    return np.where(inside, d / t_step * (1 - np.cos(2 * np.pi * t / t_step)), 0.0)


def skewed_sine_peak_velocity(t_step: float, theta_0: float, theta_f: float) -> float:
    """2 (theta_f - theta_0) / t_step [rad/s], reached at t_step / 2."""
    return 2.0 * (theta_f - theta_0) / t_step
