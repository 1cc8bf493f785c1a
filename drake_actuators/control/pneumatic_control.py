"""Position and model-based pressure control of the pneumatic (PA) and hybrid (HPEA) actuators.

Source: "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study", Section 5.3, eqs. (54)-(76), and the collision reactions of Section 5.4. One discrete
LeafSystem sampled every ``T`` (1 ms in Section 6.1) computes, at ``t = k T`` from the encoder angle
``theta_hat``, the sensed pressures ``P_hat_j`` and the reference ``[theta_d, dtheta_d, ddtheta_d,
dddtheta_d]``:

Velocity estimate (backward difference + first-order low pass, cutoff ``f_c``; the acceleration
estimate is the same operation on the velocity estimate)::

    w_hat[k] = a w_hat[k-1] + (1 - a) (theta_hat[k] - theta_hat[k-1]) / T,   a = exp(-2 pi f_c T)

Position loop, PD plus acceleration and friction feedforward (eqs. 54-56)::

    tau_p1d = I_hat ddtheta_d + tau_F_hat + K_pp (theta_d - theta_hat) + K'_dp (dtheta_d - w_hat)
    tau_F_hat = eq. (21) with F_c, F_s, C_vf times ``friction_estimate_factor`` (0.75, Sec. 6.2),
                evaluated at w_hat and F_hat_p = A_g (P_hat_1 - P_hat_2)
    P_1d = (P_atm + P_s + dP_d) / 2,  P_2d = (P_atm + P_s - dP_d) / 2,  dP_d = tau_p1d / (A_g r_p)

HPEA motor (eq. 57): ``tau_M = clamp(K_pm e + K_dm (dtheta_d - w_hat), +-tau_M,max)``.

Pressure loops, model-based PI (eqs. 64-66), for ``j = 1, 2``::

    Ptilde_j  = Pdot_jd + K'_p1 (P_jd - P_hat_j) + K_i1 sum_k T (P_jd - P_hat_j)         (64)
    m_dot_dj  = (k P_hat_j Vdot_hat_j + Ptilde_j V_hat_j) / (k R T)                        (65)
    u_j       = clamp(m_dot_dj / (mu_dj A_vgain), +-u_valvemax)                            (66)

Two readings, stated here:

* Eq. (64) prints ``P_jd`` as its first term; dimensionally (``Ptilde`` is a pressure *rate*,
  eq. 65) and by its derivation (eq. 71, ``P_dot_d``), it is the desired pressure rate
  ``Pdot_jd``. It is computed analytically from eqs. (54), (67)-(69) like eq. (41) of the paper's SEA controller:
  ``Pdot_1d = -Pdot_2d = [I_hat dddtheta_d + K_pp (dtheta_d - w_hat) + K'_dp (ddtheta_d -
  a_hat)] / (2 A_g r_p)`` (the friction-estimate derivative, impulsive at velocity reversals, is
  left out). ``pressure_rate_feedforward=False`` drops the term.
* ``mu_dj`` of eq. (66) is the flow function of eq. (17) for the direction of the *desired* flow
  (``m_dot_dj > 0``: from the supply into the CG, ``mu(P_s, P_hat_j)``; else from the CG to the
  atmosphere, ``mu(P_hat_j, P_atm)``) evaluated at the *current* (sensed) chamber pressure: the
  valve delivers eq. (16) at the pressure it sees now, so this is the exact inverse of the valve
  model, which the tuning derivation assumes (``m_dot = m_dot_d``, eq. 72). It is floored at
  ``min_flow_fraction`` times the choked flow so a reading at or beyond ``P_s`` (sensor noise)
  saturates the valve in the right direction instead of dividing by zero.

``V_hat_j``, ``Vdot_hat_j`` are eq. (15) at ``theta_hat``, ``w_hat``. The integrals use the
rectangle rule including the current error. No anti-windup (the paper states none).

Systematic tuning (eqs. 58-63, 74-76), :func:`pneumatic_gains`::

    w_p = 2 pi f_bw / (zeta_p + sqrt(1 + zeta_p^2)),   w_m = w_d = 5 w_p
    K_pp = I_hat w_p^2, K'_dp = 2 I_hat zeta_p w_p, K_pm = I_hat w_m^2, K_dm = 2 I_hat zeta_m w_m
    K'_p1 = 2 zeta_d w_d,  K_i1 = w_d^2

Collision reactions (Section 5.4), through the ``reaction`` input (0 none, 1 TAO, 2 WTA, applied
from the next sample; the pressure integrators are frozen while a reaction is active)::

    TAO: u_1 = u_2 = -u_valvemax                (HPEA also tau_M = 0)
    WTA: u_1 = -u_valvemax, u_2 = +u_valvemax   (HPEA also tau_M = -tau_M,max)

Ports (the Drake ``@system`` block)::

                         +------------------------------+
    measured_angle    -->|                              |--> voltage [2]               [V]  u_1, u_2
    pressure [2]      -->|                              |--> motor_torque              [N m] tau_M
    desired [4]       -->| PneumaticPositionController  |--> desired_pressure [2]      [Pa]
    reaction          -->|                              |--> desired_torque            [N m] tau_p1d
     (optional, 0)       |                              |--> estimated_friction_torque [N m]
                         |                              |--> estimated_angular_velocity [rad/s]
                         +------------------------------+

Every output is a function of the discrete state only (held between samples): no direct
feedthrough. Discrete state: ``[theta_prev, w_hat, a_hat, I_1, I_2, u_1, u_2, tau_M, P_1d, P_2d,
tau_p1d, tau_F_hat]``; the first sample is taken at ``t = 0`` with ``theta_prev =
initial_angle``.
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, discrete_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams
from drake_actuators.pneumatic.valve import flow_function
from drake_actuators.scalar import clamp, maximum, where

__all__ = ["PneumaticControlGains", "pneumatic_gains", "natural_frequency",
           "PneumaticControllerParams", "PneumaticPositionController",
           "PneumaticPositionController_"]

_N_STATE = 12


def natural_frequency(bandwidth_hz: float, damping_ratio: float) -> float:
    """w_n = 2 pi f_bw / (zeta + sqrt(1 + zeta^2)) [rad/s] (eqs. 37, 52, 62)."""
    if not (np.isfinite(bandwidth_hz) and bandwidth_hz > 0):
        raise ValueError(f"bandwidth_hz = {bandwidth_hz!r} [Hz] is not allowed: must be > 0")
    if not (np.isfinite(damping_ratio) and damping_ratio > 0):
        raise ValueError(f"damping_ratio = {damping_ratio!r} is not allowed: must be > 0")
    return float(2 * np.pi * bandwidth_hz / (damping_ratio + np.sqrt(1 + damping_ratio ** 2)))


@parameters
class PneumaticControlGains(Params):
    """Gains of eqs. (54), (57) and (64)."""

    position_p: float = param("N m/rad", ">= 0", "K_pp.")
    position_d: float = param("N m s/rad", ">= 0", "K'_dp.")
    motor_p: float = param("N m/rad", ">= 0", "K_pm (HPEA).")
    motor_d: float = param("N m s/rad", ">= 0", "K_dm (HPEA).")
    pressure_p: float = param("1/s", ">= 0", "K'_p1.")
    pressure_i: float = param("1/s^2", ">= 0", "K_i1.")


def pneumatic_gains(inertia: float, bandwidth_hz: float, damping_ratio: float,
                    motor_damping_ratio: float | None = None,
                    pressure_damping_ratio: float | None = None) -> PneumaticControlGains:
    """Systematic tuning of eqs. (58)-(63) and (74)-(76).

    Parameters
    ----------
    inertia : float
        I_hat_r1 [kg m^2], > 0 (eq. 7: I_1 + m_payload L_1^2).
    bandwidth_hz : float
        f_bw [Hz] of the position loop (Sec. 6.1: 3 Hz).
    damping_ratio : float
        zeta_p (Sec. 6.1: "all desired zeta = 0.7"); also zeta_m and zeta_d unless given.

    Examples
    --------
    >>> g = pneumatic_gains(4.75 + 3 * 0.85 ** 2, 3.0, 0.7)
    >>> round(g.position_p, 1), round(g.pressure_p, 2), round(g.pressure_i, 1)
    (666.3, 68.7, 2407.9)
    """
    if not (np.isfinite(inertia) and inertia > 0):
        raise ValueError(f"inertia = {inertia!r} [kg m^2] is not allowed: must be > 0")
    zm = damping_ratio if motor_damping_ratio is None else motor_damping_ratio
    zd = damping_ratio if pressure_damping_ratio is None else pressure_damping_ratio
    wp = natural_frequency(bandwidth_hz, damping_ratio)                   # (62)
    wm = 5.0 * wp                                                         # (63)
    wd = 5.0 * wp                                                         # (76)
    return PneumaticControlGains(position_p=inertia * wp ** 2,            # (58)
                                 position_d=2 * inertia * damping_ratio * wp,   # (59)
                                 motor_p=inertia * wm ** 2,               # (60)
                                 motor_d=2 * inertia * zm * wm,           # (61)
                                 pressure_p=2 * zd * wd,                  # (74)
                                 pressure_i=wd ** 2)                      # (75)


@parameters
class PneumaticControllerParams(Params):
    """Parameters of :class:`PneumaticPositionController`."""

    actuator: PneumaticActuatorParams = param(
        "", None, "The controller's model of the actuator (geometry, valve, gas, friction levels "
        "before ``friction_estimate_factor``, the motor limit tau_M,HPEA,max).")
    gains: PneumaticControlGains = param("", None, "See :func:`pneumatic_gains`.")
    inertia_estimate: float = param("kg m^2", "> 0", "I_hat_r1.")
    friction_estimate_factor: float = param("", ">= 0", "F_hat = factor F for F_c, F_s, C_vf "
                                            "(Sec. 6.2: 0.75).")
    sample_period: float = param("s", "> 0", "T (Sec. 6.1: 1e-3).")
    velocity_cutoff_hz: float = param("Hz", "> 0", "f_c of the velocity/acceleration low pass "
                                      "(the paper's is assumed, "
                                      ":data:`diagrams.cases.arm_safety.PNEUMATIC_ASSUMPTIONS`).")
    pressure_rate_feedforward: bool = param("", None, "Include Pdot_jd in eq. (64) (see the "
                                            "module docstring).")
    hybrid: bool = param("", None, "True for the HPEA (motor loop eq. 57 active), False for the PA "
                         "(tau_M = 0).", default=False)
    initial_angle: float = param("rad", None, "theta_prev of the default state (the arm's rest "
                                 "angle).", default=0.0)
    min_flow_fraction: float = param("", "(0, 1]", "Floor of mu_dj relative to the choked flow "
                                     "function at the supply (1e-3).", default=1e-3)

    @property
    def filter_coefficient(self) -> float:
        """a = exp(-2 pi f_c T) of the velocity/acceleration low pass."""
        return float(np.exp(-2 * np.pi * self.velocity_cutoff_hz * self.sample_period))

    @property
    def motor_torque_limit(self) -> float:
        """tau_M,HPEA,max [N m] (0 for the PA)."""
        return float(self.actuator.motor_torque_limit) if self.hybrid else 0.0


@component("PneumaticPositionController_", scope=sys.modules[__name__], params=PneumaticControllerParams)
def PneumaticPositionController_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.control.pneumatic_control`."""

        def _construct(self, params: PneumaticControllerParams, converter=None):
            a = params.actuator
            mid = 0.5 * (a.valve.atmospheric_pressure + a.valve.supply_pressure)
            x0 = np.zeros(_N_STATE)
            x0[0] = params.initial_angle
            x0[8] = x0[9] = mid
            self._xd = self.DeclareDiscreteState(BasicVector_[T](list(x0)))
            self._th, self._p, self._ref, self._r = vector_inputs(
                self, {"measured_angle": 1, "pressure": 2, "desired": 4, "reaction": 1})
            self.DeclarePeriodicDiscreteUpdateEvent(params.sample_period, 0.0, self._update)
            discrete_outputs(self, self._xd, {
                "voltage": (5, 6), "motor_torque": 7, "desired_pressure": (8, 9),
                "desired_torque": 10, "estimated_friction_torque": 11,
                "estimated_angular_velocity": 1})

        # ----------------------------------------------------------------- one sample
        def compute(self, x, theta, pressures, desired, reaction):
            """The next discrete state from the state ``x`` and the sampled inputs (any T)."""
            prm = self.params
            act, g, v = prm.actuator, prm.gains, prm.actuator.valve
            Ts, alpha = prm.sample_period, prm.filter_coefficient
            Ag, rp = act.piston_area, act.pinion_radius
            th_prev, w_prev, a_prev = x[0], x[1], x[2]
            # velocity / acceleration estimates (backward difference + first-order low pass)
            w = alpha * w_prev + (1 - alpha) * (theta - th_prev) / Ts
            acc = alpha * a_prev + (1 - alpha) * (w - w_prev) / Ts
            th_d, w_d, a_d, j_d = desired[0], desired[1], desired[2], desired[3]
            e, ed = th_d - theta, w_d - w
            P1, P2 = pressures[0], pressures[1]
            # friction estimate (55)-(56) and position loop (54)
            tf_hat = act.friction_torque(w, rp * Ag * (P1 - P2), prm.friction_estimate_factor)
            tau_d = (prm.inertia_estimate * a_d + tf_hat + g.position_p * e
                     + g.position_d * ed)
            dP = tau_d / (Ag * rp)                                               # (69)
            mid = 0.5 * (v.atmospheric_pressure + v.supply_pressure)
            P1d, P2d = mid + 0.5 * dP, mid - 0.5 * dP                            # (67)-(68)
            if prm.pressure_rate_feedforward:
                tau_d_rate = (prm.inertia_estimate * j_d + g.position_p * ed
                              + g.position_d * (a_d - acc))
                P1d_rate = tau_d_rate / (2 * Ag * rp)
            else:
                P1d_rate = 0.0 * tau_d
            normal = reaction < 0.5
            e1, e2 = P1d - P1, P2d - P2
            I1 = where(normal, x[3] + Ts * e1, x[3])
            I2 = where(normal, x[4] + Ts * e2, x[4])
            (V1, V1d), (V2, V2d) = act.volumes(theta, w)
            k, RT = v.heat_capacity_ratio, act.gas_constant * v.temperature
            mu_floor = (prm.min_flow_fraction * v.sonic_coefficient * v.discharge_coefficient
                        * v.supply_pressure / np.sqrt(v.temperature))
            us = []
            for Pj, ej, Ij, Vj, Vjd, rate in ((P1, e1, I1, V1, V1d, P1d_rate),
                                              (P2, e2, I2, V2, V2d, -P1d_rate)):
                Pt = rate + g.pressure_p * ej + g.pressure_i * Ij                # (64)
                mdot = (k * Pj * Vjd + Pt * Vj) / (k * RT)                      # (65)
                mu = where(mdot > 0, flow_function(v.supply_pressure, Pj, v),
                           flow_function(Pj, v.atmospheric_pressure, v))
                mu = maximum(mu, mu_floor)
                us.append(clamp(mdot / (mu * v.area_gain), -v.max_voltage, v.max_voltage))  # (66)
            lim = prm.motor_torque_limit
            if prm.hybrid:
                tm = clamp(g.motor_p * e + g.motor_d * ed, -lim, lim)           # (57)
            else:
                tm = 0.0 * tau_d
            umax = v.max_voltage
            u1 = where(reaction > 0.5, 0.0 * us[0] - umax, us[0])
            u2 = where(reaction > 1.5, 0.0 * us[1] + umax,
                       where(reaction > 0.5, 0.0 * us[1] - umax, us[1]))
            tm = where(reaction > 1.5, 0.0 * tm - lim, where(reaction > 0.5, 0.0 * tm, tm))
            return [theta, w, acc, I1, I2, u1, u2, tm, P1d, P2d, tau_d, tf_hat]

        def _update(self, context, discrete_state):
            x = context.get_discrete_state_vector().CopyToVector()
            reaction = self._r.Eval(context)[0] if self._r.HasValue(context) else 0.0
            new = self.compute(x, self._th.Eval(context)[0], self._p.Eval(context),
                               self._ref.Eval(context), reaction)
            out = discrete_state.get_mutable_vector()
            for i, val in enumerate(new):
                out.SetAtIndex(i, val)

    return Impl


PneumaticPositionController = PneumaticPositionController_[None]
