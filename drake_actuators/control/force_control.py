"""PD force control and impedance control of a series elastic actuator / series elastic link.

Source: Calanca, Dimo, Vicario, Fiorini, Serpelloni and Legnani, "Introducing Series Elastic Links
for Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters.

Force law, eq. (10), with the derivative on the *measured* torque only::

    tau_m = -P (tau_s - tau_ref) - D dtau_s/dt                                         (10)
    tau_m = tau_ref - P (tau_s - tau_ref) - D dtau_s/dt        (feedforward=True)

``tau_s`` is the spring (SEA) or link-deflection (SEL) torque, ``tau_m`` the motor torque (the
current command of a torque-controlled drive). The torques are all in [N m], so ``P`` is
dimensionless and ``D`` is in seconds. With ``tau_ref = 0`` and ``D = 0`` it is eq. (7), which divides
the apparent motor inertia by ``P + 1`` (eq. (8)). ``feedforward=True`` is the common SEA law whose
static error is zero against a stiff environment; the default ``False`` is the paper's eq. (10),
whose static gain ``tau_s / tau_ref`` against a locked link is ``P / (P + 1)`` (0.8 for P = 4).

Impedance law, eq. (11), around an inner PD force loop (Experiment 2: P = 2, D = 0, k_des = 2 N m/rad)::

    tau_ref = -k_des (q - q_ref) + g(q),        g(q) = m g l sin(q)  (or 0)                (11)

Both are built from Drake's :class:`pydrake.systems.controllers.PidController` with ``kp = P``,
``ki = 0``, ``kd = D``, ``estimated_state = [tau_s, tau_s_dot]`` and
``desired_state = [tau_ref, 0]``: its output ``kp (tau_ref - tau_s) + kd (0 - tau_s_dot)`` is eq. (10)
with no derivative kick from a step in ``tau_ref``. The plant must therefore provide
``tau_s_dot``: for the spring of a SEA/SEL ``tau_s = k (theta - q)``, ``tau_s_dot = k (w - q')`` with
``w`` the motor velocity, an exact function of the plant state (no differentiation).

Two forms, one source:

* ``form='continuous'``: the ideal law, for linearization and frequency analysis. Direct
  feedthrough from every input to ``motor_torque``.
* ``form='sampled'`` (``period`` T, the paper's 3 kHz EtherCAT loop is ``T = 1/3000`` s)::

      [tau_s, tau_s_dot] --> ZeroOrderHold(T, 2)  (N = 0) --+
                             DiscreteTimeDelay(T, N, 2) (N > 0)   +--> PidController (static PD)
      tau_ref ----------> ZeroOrderHold(T, 1)  / DiscreteTimeDelay(T, N, 1) --+
                                                  --> [+ tau_ref_k] --> [Saturation] --> tau_m

  Timing: the holds sample their inputs at ``t = k T`` and hold them on ``[k T, (k+1) T)``, so
  ``tau_m(t) = PD(tau_s(kT), tau_s_dot(kT), tau_ref(kT))`` there -- an ideal sampler, an
  instantaneous computation and a zero-order hold on the output. Holding the *inputs* is exact here
  because the PD is static (the design note "hold after the controller" concerns controllers with
  discrete state, whose update would read the pre-update hold value). ``delay_steps = N > 0``
  replaces the holds by ``DiscreteTimeDelay(T, N)`` on the same signals: ``tau_m`` on
  ``[kT, (k+1)T)`` is ``PD(samples at (k - N) T)`` -- exactly ``N`` periods later (``N = 1`` is the
  one-sample computation/communication delay of Whitney's analysis, see :mod:`analysis.stability`),
  and 0 for the first ``N T``. (A ``DiscreteTimeDelay`` *after* a ``ZeroOrderHold`` would delay by
  ``N + 1``: at ``t = kT`` Drake feeds every discrete update the pre-update hold value, sample
  ``k - 1``.) The first sample is taken at ``t = 0``. ``motor_torque`` is a function of discrete
  state only: no direct feedthrough, hence no algebraic loop with a plant whose torque output has
  feedthrough. Saturation acts on the computed torque (the drive's current limit).

``PidController`` always carries one continuous state (the integral of ``tau_ref - tau_s``); with
``ki = 0`` it does not reach the output, so it is unobservable: a linearization shows an
uncontrollable/unobservable eigenvalue at 0 -- judge stability on ``control.minreal`` (design note
"Zero-lapped valves leave a neutral mode"). The sampled form therefore mixes continuous and discrete
state and is for simulation only (``analysis.linearize`` refuses it).

The paper's gains (Table I prints ``P = 4, D = 8`` without a unit: the readings of D), its control
rate and its Experiment 2 impedance values are in :mod:`diagrams.cases.calanca_sel`.
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (Adder, ConstantVectorSource, DiscreteTimeDelay, Gain,
                                        Multiplexer, ZeroOrderHold)

from drake_actuators.control.pid import _check_common, _saturate
from drake_actuators.kernel import component
from drake_actuators.params import check_finite, param, parameters, Params

__all__ = ["PDForceGains", "ImpedanceParams", "GravityTorqueParams", "GravityTorque", "GravityTorque_",
           "add_pd_force_controller", "make_pd_force_controller", "make_impedance_controller"]


@parameters
class PDForceGains(Params):
    """Gains of the PD force law (10) ``tau_m = -p (tau_s - tau_ref) - d dtau_s/dt``."""

    p: float = param("-", ">= 0", "Proportional gain P (torque per torque).")
    d: float = param("s", ">= 0", "Derivative gain D (torque per torque rate).", default=0.0)


@parameters
class GravityTorqueParams(Params):
    """Parameters of :class:`GravityTorque`."""

    mgl: float = param("N m", None, "m g l: link mass times gravity times distance of its centre "
                       "of mass from the joint. Finite (the sign selects the direction of the "
                       "compensation).")


@component("GravityTorque_", scope=sys.modules[__name__], params=GravityTorqueParams)
def GravityTorque_(T):
    class Impl(LeafSystem_[T]):
        """Gravity-compensation torque ``g(q) = m g l sin(q)`` of a link pivoting in a vertical plane.

        ``q = 0`` hangs straight down; ``g(q)`` is the joint torque that holds the link still
        against gravity (gravity itself applies ``-m g l sin q``).

        Ports::

                     +---------------+
            angle -->| GravityTorque |--> torque   [N m]   m g l sin(angle)
                     +---------------+

        Direct feedthrough angle -> torque; no state.
        """

        def _construct(self, params: GravityTorqueParams, converter=None):
            self._q = self.DeclareVectorInputPort("angle", 1)
            self.DeclareVectorOutputPort("torque", 1, self._calc_torque)

        def _calc_torque(self, context, out):
            q = self._q.Eval(context)[0]
            with np.errstate(invalid="ignore"):     # Build() probes outputs with NaN inputs
                out.SetAtIndex(0, self.params.mgl * np.sin(q))

    return Impl


GravityTorque = GravityTorque_[None]


@parameters
class ImpedanceParams(Params):
    """Parameters of the impedance law (11) (used by :func:`make_impedance_controller`)."""

    k_des: float = param("N m/rad", ">= 0", "Desired stiffness.")
    stiffness_for_q_estimate: float | None = param(
        "N m/rad", None, "k, > 0: estimate the link angle as ``q = theta - tau_s / k`` from the "
        "motor angle (the SEL has no encoder after the link: its encoders both read theta, "
        "Sec. IV). ``None``: ``q`` is measured.", default=None)
    mgl: float | None = param("N m", None, "m g l of the gravity term ``g(q) = m g l sin q``; "
                              "``None``: ``g = 0`` (the paper's set-up, assumed moving in a "
                              "horizontal plane).", default=None)

    def __post_init__(self):
        if self.stiffness_for_q_estimate is not None:  # its own message: "> 0 (or None)"
            check_finite(self, "stiffness_for_q_estimate", "N m/rad")
            if not self.stiffness_for_q_estimate > 0:
                raise ValueError(f"ImpedanceParams.stiffness_for_q_estimate = "
                                 f"{self.stiffness_for_q_estimate!r} [N m/rad] is not allowed: "
                                 f"must be > 0 (or None)")


def add_pd_force_controller(builder, gains: PDForceGains, form: str = "continuous",
                            period: float | None = None, delay_steps: int = 0,
                            output_limits=None, feedforward: bool = False, name: str = "pd_force"):
    """Add the PD force law (10) to ``builder``; return ``(tau_ref_in, tau_s_in, tau_s_dot_in, tau_m_out)``.

    The three input ports (size 1) are unconnected subsystem ports, to be connected or exported by
    the caller (:func:`make_pd_force_controller` exports them). Arguments as in
    :func:`make_pd_force_controller`.
    """
    if not isinstance(gains, PDForceGains):
        raise TypeError(f"gains must be PDForceGains, got {type(gains).__name__}")
    limits = _check_common(form, period, delay_steps, output_limits)
    b = builder
    meas = b.AddNamedSystem(f"{name}_measured_state", Multiplexer([1, 1]))
    des = b.AddNamedSystem(f"{name}_desired_state", Multiplexer([1, 1]))
    zero_rate = b.AddNamedSystem(f"{name}_zero_rate", ConstantVectorSource(np.zeros(1)))
    pid = b.AddNamedSystem(f"{name}_pid", PidController(kp=np.array([gains.p]), ki=np.zeros(1),
                                                        kd=np.array([gains.d])))
    b.Connect(zero_rate.get_output_port(), des.get_input_port(1))
    if form == "continuous":
        b.Connect(meas.get_output_port(), pid.get_input_port_estimated_state())
        ref_split = b.AddNamedSystem(f"{name}_reference", Gain(1.0, 1))
        ref_in = ref_split.get_input_port()
        ref_sig = ref_split.get_output_port()
    else:
        T = float(period)
        N = int(delay_steps)
        if N == 0:
            zoh_meas = b.AddNamedSystem(f"{name}_measurement_hold", ZeroOrderHold(T, 2))
            zoh_ref = b.AddNamedSystem(f"{name}_reference_hold", ZeroOrderHold(T, 1))
        else:
            # sample and delay in one discrete system: a DiscreteTimeDelay after a ZeroOrderHold
            # would read the hold's pre-update value and delay by N + 1 periods
            zoh_meas = b.AddNamedSystem(f"{name}_measurement_delay", DiscreteTimeDelay(T, N, 2))
            zoh_ref = b.AddNamedSystem(f"{name}_reference_delay", DiscreteTimeDelay(T, N, 1))
        b.Connect(meas.get_output_port(), zoh_meas.get_input_port())
        b.Connect(zoh_meas.get_output_port(), pid.get_input_port_estimated_state())
        ref_in = zoh_ref.get_input_port()
        ref_sig = zoh_ref.get_output_port()
    b.Connect(ref_sig, des.get_input_port(0))
    b.Connect(des.get_output_port(), pid.get_input_port_desired_state())
    out = pid.get_output_port_control()
    if feedforward:
        add = b.AddNamedSystem(f"{name}_feedforward", Adder(2, 1))
        b.Connect(out, add.get_input_port(0))
        b.Connect(ref_sig, add.get_input_port(1))
        out = add.get_output_port()
    return ref_in, meas.get_input_port(0), meas.get_input_port(1), _saturate(b, out, limits, name)


def make_pd_force_controller(gains: PDForceGains, form: str = "continuous",
                             period: float | None = None, delay_steps: int = 0,
                             output_limits=None, feedforward: bool = False,
                             name: str = "pd_force_controller"):
    """The PD force controller of eq. (10) as a Diagram (see the module docstring).

    ``tau_m = -P (tau_s - tau_ref) - D tau_s_dot`` (``+ tau_ref`` if ``feedforward``), derivative on
    the measurement only.

    Ports (in this order)::

                                 +---------------------+
          torque_reference   -->|                     |
          torque_measured    -->| PD force controller |--> motor_torque   [N m]
          torque_rate_measured->|                     |
                                 +---------------------+

    ``torque_reference`` tau_ref [N m], ``torque_measured`` tau_s [N m], ``torque_rate_measured``
    dtau_s/dt [N m/s] (e.g. ``k (w - q')`` from the SEA/SEL model), ``motor_torque`` tau_m [N m].

    Parameters
    ----------
    gains : PDForceGains
        P [-], D [s].
    form : {'continuous', 'sampled'}
        Continuous ideal law (direct feedthrough) or the sampled loop (holds on the inputs, no
        direct feedthrough).
    period : float or None
        Sample period T [s] (sampled form only), e.g. the paper's 1/3000 s
        (:data:`diagrams.cases.calanca_sel.CALANCA_CONTROL_PERIOD`).
    delay_steps : int
        N >= 0 sample periods of delay (sampled form only): the torque applied on ``[kT, (k+1)T)``
        is computed from the samples of ``(k - N) T``.
    output_limits : (lo, hi) or None
        Motor-torque saturation [N m] (``None`` for an open side).
    feedforward : bool
        Add ``tau_ref`` to the output (zero static error); default ``False`` is eq. (10).
    name : str
        Diagram name and prefix of its subsystems.

    Raises
    ------
    ValueError
        Unknown form; missing/invalid period; delay with the continuous form; bad limits.
    """
    b = DiagramBuilder()
    ref, tau, rate, out = add_pd_force_controller(b, gains, form=form, period=period,
                                                  delay_steps=delay_steps,
                                                  output_limits=output_limits,
                                                  feedforward=feedforward, name=name)
    b.ExportInput(ref, "torque_reference")
    b.ExportInput(tau, "torque_measured")
    b.ExportInput(rate, "torque_rate_measured")
    b.ExportOutput(out, "motor_torque")
    d = b.Build()
    d.set_name(name)
    return d


def make_impedance_controller(k_des: float, inner: PDForceGains,
                              stiffness_for_q_estimate: float | None = None,
                              gravity: float | None = None, form: str = "continuous",
                              period: float | None = None, delay_steps: int = 0,
                              output_limits=None, feedforward: bool = False,
                              name: str = "impedance_controller"):
    """Impedance controller, eq. (11), around the inner PD force loop (10), as a Diagram.

    ``tau_ref = -k_des (q - q_ref) + g(q)``, ``tau_m = -P (tau_s - tau_ref) - D tau_s_dot``. In the
    sampled form the inner loop's hold samples ``tau_ref``, i.e. ``q`` and ``q_ref`` at the same
    instants as ``tau_s``.

    Ports (in this order)::

                                 +----------------------+
          equilibrium_angle   -->|                      |
          link_angle          -->|                      |
            (or motor_angle)     | impedance controller |--> motor_torque   [N m]
          torque_measured     -->|                      |
          torque_rate_measured-->|                      |
                                 +----------------------+

    ``equilibrium_angle`` q_ref [rad], ``link_angle`` q [rad] -- or, when
    ``stiffness_for_q_estimate = k`` is given, ``motor_angle`` theta [rad] with the estimate
    ``q = theta - tau_s / k`` --, ``torque_measured`` tau_s [N m], ``torque_rate_measured``
    [N m/s]; ``motor_torque`` tau_m [N m].

    Parameters
    ----------
    k_des : float
        Desired stiffness [N m/rad], >= 0 (Experiment 2 of the paper: 2,
        :data:`diagrams.cases.calanca_sel.CALANCA_IMPEDANCE_STIFFNESS`).
    inner : PDForceGains
        Inner force-loop gains (Experiment 2 of the paper: P = 2, D = 0,
        :data:`diagrams.cases.calanca_sel.CALANCA_IMPEDANCE_INNER_GAINS`).
    stiffness_for_q_estimate : float or None
        k [N m/rad] > 0 to estimate q from the motor angle; ``None``: q is an input.
    gravity : float or None
        m g l [N m] of ``g(q) = m g l sin q`` (:class:`GravityTorque`, evaluated at the measured or
        estimated q); ``None``: ``g = 0`` (the paper's set-up, assumed horizontal).
    form, period, delay_steps, output_limits, feedforward
        Of the inner loop, see :func:`make_pd_force_controller`.
    """
    prm = ImpedanceParams(k_des=k_des, stiffness_for_q_estimate=stiffness_for_q_estimate,
                          mgl=gravity)
    b = DiagramBuilder()
    ref, tau, rate, out = add_pd_force_controller(b, inner, form=form, period=period,
                                                  delay_steps=delay_steps,
                                                  output_limits=output_limits,
                                                  feedforward=feedforward, name=f"{name}_inner")
    # tau_ref = k_des q_ref - k_des q + g(q)
    kq_ref = b.AddNamedSystem(f"{name}_k_q_ref", Gain(prm.k_des, 1))
    kq = b.AddNamedSystem(f"{name}_k_q", Gain(-prm.k_des, 1))
    n_terms = 3 if prm.mgl is not None else 2
    law = b.AddNamedSystem(f"{name}_torque_reference", Adder(n_terms, 1))
    b.Connect(kq_ref.get_output_port(), law.get_input_port(0))
    b.Connect(kq.get_output_port(), law.get_input_port(1))
    b.Connect(law.get_output_port(), ref)
    # measured torque fans out to the inner loop (and the q estimate)
    tau_split = b.AddNamedSystem(f"{name}_torque_measured", Gain(1.0, 1))
    b.Connect(tau_split.get_output_port(), tau)
    if prm.stiffness_for_q_estimate is not None:
        est = b.AddNamedSystem(f"{name}_link_angle_estimate", Adder(2, 1))
        defl = b.AddNamedSystem(f"{name}_deflection", Gain(-1.0 / prm.stiffness_for_q_estimate, 1))
        b.Connect(tau_split.get_output_port(), defl.get_input_port())
        b.Connect(defl.get_output_port(), est.get_input_port(1))
        angle_in, angle_name = est.get_input_port(0), "motor_angle"
        q_sig = est.get_output_port()
    else:
        q_split = b.AddNamedSystem(f"{name}_link_angle", Gain(1.0, 1))
        angle_in, angle_name = q_split.get_input_port(), "link_angle"
        q_sig = q_split.get_output_port()
    b.Connect(q_sig, kq.get_input_port())
    if prm.mgl is not None:
        g = b.AddNamedSystem(f"{name}_gravity", GravityTorque(GravityTorqueParams(prm.mgl)))
        b.Connect(q_sig, g.get_input_port())
        b.Connect(g.get_output_port(), law.get_input_port(2))
    b.ExportInput(kq_ref.get_input_port(), "equilibrium_angle")
    b.ExportInput(angle_in, angle_name)
    b.ExportInput(tau_split.get_input_port(), "torque_measured")
    b.ExportInput(rate, "torque_rate_measured")
    b.ExportOutput(out, "motor_torque")
    d = b.Build()
    d.set_name(name)
    return d
