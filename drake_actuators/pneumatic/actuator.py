"""Rack-and-pinion pneumatic rotary actuator (PA), optionally hybrid with a direct-drive motor
(HPEA).

Source: "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study", Section 3.4, eqs. (10)-(21). Two chamber groups (CGs) of area ``A_g`` drive a rack that
turns the output shaft through a pinion of pitch radius ``r_p``; each CG is filled or exhausted by
its own proportional valve (command ``u_j`` [V])::

    tau_A1 = tau_P1 + tau_M,HPEA                                                      (10)
    tau_P1 = r_p F_p,        F_p = A_g (P_1 - P_2)                                   (11)-(12)
    P_j_dot = (k R T m_dot_j - k P_j V_j_dot) / V_j                                   (14)
    V_1 = V_01 + A_g r_p theta,   V_2 = V_02 - A_g r_p theta                          (15)
    m_dot_j = u_j A_vgain mu_j(P_j)           (eqs. 16-20, :mod:`~drake_actuators.pneumatic.valve`)
    tau_F1 = r_p F_f(r_p theta_dot, F_drive)                                          (21)

``F_f`` is the seal friction on the rack, a Karnopp stick-slip law
(:func:`drake_actuators.mechanical.friction.stick_slip_friction`) with Coulomb level ``F_c``,
static level ``F_s``, viscous coefficient ``C_vf`` and a stick band ``|r_p theta_dot| <
stick_velocity``. Two readings of eq. (21):

* The printed viscous term ``C_vf theta_dot`` lacks ``r_p``: with C_vf = 355 N s/m (a *linear*
  coefficient, Section 6.1) read as N m s/rad it would be 750 N m at the trajectory's 2.1 rad/s,
  ten times the actuator's 69 N m. It is read as seal damping on the rack:
  ``tau_F1 = r_p (F_c sgn(v) + C_vf v)``, ``v = r_p theta_dot`` (0.35 N m s/rad at the joint).
* The stuck case balances the *driving* force. Eq. (21) names ``F_p`` (the PA); for the HPEA the
  motor torque also acts on the stuck shaft, and a head pressing on the arm loads it too, so the
  driving force here is ``F_drive = (tau_P1 + tau_M,HPEA + tau_load) / r_p``, with ``tau_load``
  the optional ``load_torque`` input (identical to eq. 21 for the PA when it is unconnected).

The ``torque`` output is the net torque on joint 1, ``tau_A1 - tau_F1`` (eq. 1); the pistons,
rods, gears and the HPEA rotor add no inertia (eq. 7).

Ports (the Drake ``@system`` block)::

                        +---------------------------+
    voltage [2] [V]  -->|                           |--> torque               [N m] tau_A1 - tau_F1
    angle [rad]      -->|                           |--> pressure [2]         [Pa]  P_1, P_2 (state)
    angular_velocity -->|  PneumaticRotaryActuator  |--> mass_flow [2]        [kg/s] into CG 1, 2
    motor_torque     -->|                           |--> pneumatic_torque     [N m] tau_P1 (state)
     (optional, 0)      |                           |--> actuator_torque      [N m] tau_A1 (eq. 10)
    load_torque      -->|                           |--> friction_torque      [N m] tau_F1 (eq. 21)
     (optional, 0)      |                           |--> volume [2]           [m^3] V_1, V_2
                        |                           |--> pneumatic_power      [W] tau_P1 theta_dot
                        |                           |--> friction_loss_power  [W] tau_F1 theta_dot
                        +---------------------------+

``motor_torque`` [N m] is the HPEA motor command tau_M,HPEA, clamped to ``+-motor_torque_limit``
(the motor's peak torque); unconnected it is 0 (the PA). ``load_torque`` [N m] is the sum of the
*other* torques on the joint in its positive direction (e.g. the contact torque ``-tau_CT1`` of
eq. 1); it is used only in the stuck case of the friction law, so a shaft held by the seals
against a head stays held (up to ``r_p F_s``) instead of chattering at the edge of the stick
band; unconnected it is 0 (the literal eq. 21). Direct feedthrough: ``torque``, ``friction_torque``
and ``friction_loss_power`` from ``angular_velocity``, ``motor_torque`` and ``load_torque``;
``actuator_torque`` from ``motor_torque``; ``pneumatic_power`` from ``angular_velocity``;
``mass_flow`` from ``voltage``; ``volume`` from ``angle``; ``pressure`` and ``pneumatic_torque``
depend on the state only. The derivatives depend on ``voltage``, ``angle`` and
``angular_velocity``, not on ``motor_torque`` or ``load_torque``.

State: ``[P_1, P_2] / PRESSURE_STATE_UNIT`` [bar] (continuous; the ports are in Pa), default
``initial_pressures`` (both
``(P_atm + P_s)/2`` unless given: the equilibrium of eqs. (67)-(68) at rest with no load).

Energy: ``pneumatic_power`` is the mechanical power the gas delivers to the shaft,
``friction_loss_power`` the power dissipated by the seals (>= 0).

End of stroke: with ``stroke`` given, eq. (15) holds for the rack position ``x = r_p theta`` in
``[0, stroke]``; beyond either end the piston rests on its end cap, so the chamber keeps its
end-of-stroke volume (the dead volume: ``V_1 = V_01`` for ``x < 0``, ``V_2 = V_02 - A_g stroke``
for ``x > stroke``) with ``V_j_dot = 0`` while the shaft turns on. Without ``stroke`` the volumes
follow eq. (15) until the numerical floor ``minimum_volume``. That floor is no physical volume: a
chamber held at 1e-7 m^3 (0.5 % of the arm PA's dead volume) and vented at full opening has the
pressure eigenvalue ``-k R T A_v dmu/dP / V`` = -3.3e6 1/s at ``P = P_atm`` (the regularised
root of eq. 17, slope ``1/sqrt(w)``), which limits explicit RK3 to 0.76 us steps (measured: the PA
after a withdraw reaction swings past ``theta = 0`` and spent 420,000 steps there); at the dead
volume the same eigenvalue is -1.7e4 1/s. Give ``stroke`` whenever the shaft can leave the
stroke.

Idealisations: see :mod:`~drake_actuators.pneumatic.valve` and
:mod:`~drake_actuators.pneumatic.chamber`; no end-stop *force*: a shaft driven past the end of
the stroke is not stopped by the actuator (the end cap's impact on the rack and the mechanism's
joint limit are not modelled; the chamber volume stops changing, see above), rigid rack and
pinion without backlash, both cylinders of a group lumped.
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, keyed_output, vector_inputs
from drake_actuators.mechanical.friction import stick_slip_friction
from drake_actuators.params import param, parameters, Params
from drake_actuators.pneumatic.chamber import chamber_volume, pressure_rate
from drake_actuators.pneumatic.valve import (AIR_GAS_CONSTANT, ProportionalValveParams,
                                             critical_pressure_ratio, valve_mass_flow)
from drake_actuators.scalar import clamp, where

__all__ = ["PneumaticActuatorParams", "PneumaticRotaryActuator", "PneumaticRotaryActuator_",
           "PRESSURE_STATE_UNIT"]


@parameters
class PneumaticActuatorParams(Params):
    """Parameters of :class:`PneumaticRotaryActuator` (eqs. 10-21)."""

    valve: ProportionalValveParams = param("", None, "The (identical) valves of both chamber "
                                           "groups, with the gas k, T, P_s, P_atm.")
    piston_area: float = param("m^2", "> 0", "A_g: area of each chamber group.")
    pinion_radius: float = param("m", "> 0", "r_p: pitch radius of the pinion.")
    volume_1_at_zero: float = param("m^3", "> 0", "V_01: chamber-group 1 volume at theta = 0 "
                                    "(eq. 15).")
    volume_2_at_zero: float = param("m^3", "> 0", "V_02: chamber-group 2 volume at theta = 0 "
                                    "(eq. 15).")
    coulomb_friction: float = param("N", ">= 0", "F_c: seal Coulomb friction on the rack.")
    static_friction: float = param("N", ">= coulomb_friction", "F_s: seal break-away friction.")
    viscous_friction: float = param("N s/m", ">= 0", "C_vf: seal viscous coefficient on the rack.")
    stick_velocity: float = param("m/s", "> 0", "On the rack: half-width of the Karnopp stick "
                                  "band.")
    motor_torque_limit: float = param("N m", ">= 0", "tau_M,HPEA,max: clamp of the "
                                      "``motor_torque`` input.", default=0.0)
    gas_constant: float = param("J/(kg K)", "> 0", "R (default: air).", default=AIR_GAS_CONSTANT)
    minimum_volume: float = param("m^3", "> 0", "Lower bound of each volume.", default=1e-7)
    initial_pressures: tuple | None = param("Pa", None, "Default [P_1, P_2], two finite values "
                                            "> 0; None gives both ``(P_atm + P_s)/2``.",
                                            default=None)
    stroke: float | None = param(
        "m", "> 0", "The rack stroke, or None (default): the volumes follow eq. (15) for "
        "``0 <= r_p theta <= stroke`` and keep their end-of-stroke values beyond (module "
        "docstring, \"End of stroke\"); ``volume_2_at_zero - piston_area stroke`` (CG 2's dead "
        "volume) must be > 0. None: eq. (15) down to ``minimum_volume``.", default=None)

    def __post_init__(self):
        if self.stroke is not None:
            dead_2 = self.volume_2_at_zero - self.piston_area * self.stroke
            if not dead_2 > 0:
                raise ValueError(f"PneumaticActuatorParams.stroke = {self.stroke!r} [m] is not "
                                 f"allowed: CG 2's end-of-stroke volume volume_2_at_zero - "
                                 f"piston_area stroke = {dead_2!r} m^3 must be > 0 (stroke < "
                                 f"{self.volume_2_at_zero / self.piston_area!r} m)")
        if self.initial_pressures is not None:
            p = tuple(self.initial_pressures)
            if len(p) != 2 or not all(np.isfinite(v) and v > 0 for v in p):
                raise ValueError(f"PneumaticActuatorParams.initial_pressures = "
                                 f"{self.initial_pressures!r} [Pa] is not allowed: must be two "
                                 "finite values > 0")

    @property
    def default_pressures(self) -> tuple:
        """[P_1, P_2] of the default state [Pa]."""
        if self.initial_pressures is not None:
            return tuple(float(v) for v in self.initial_pressures)
        mid = 0.5 * (self.valve.atmospheric_pressure + self.valve.supply_pressure)
        return (mid, mid)

    @property
    def max_pneumatic_torque(self) -> float:
        """r_p A_g (P_s - P_atm) [N m]: the pneumatic torque with one CG at supply, one vented."""
        return float(self.pinion_radius * self.piston_area
                     * (self.valve.supply_pressure - self.valve.atmospheric_pressure))

    def volumes(self, angle, angular_velocity):
        """((V_1, V_1_dot), (V_2, V_2_dot)) of eq. (15) [m^3, m^3/s] (any scalar type); with
        ``stroke``, constant at the end-of-stroke volumes beyond the stroke."""
        x = self.pinion_radius * angle
        xd = self.pinion_radius * angular_velocity
        if self.stroke is not None:
            zero = 0.0 * xd
            xd = where(x < 0.0 * x, zero, where(x > 0.0 * x + self.stroke, zero, xd))
            x = clamp(x, 0.0, self.stroke)
        return (chamber_volume(x, xd, self.volume_1_at_zero, self.piston_area, 1.0,
                               self.minimum_volume),
                chamber_volume(x, xd, self.volume_2_at_zero, self.piston_area, -1.0,
                               self.minimum_volume))

    def pressure_rates(self, pressures, voltages, angle, angular_velocity):
        """[P_1_dot, P_2_dot] [Pa/s] (eqs. 14-20) and the mass flows [kg/s] (any scalar type)."""
        v = self.valve
        k = v.heat_capacity_ratio
        (V1, V1d), (V2, V2d) = self.volumes(angle, angular_velocity)
        m1 = valve_mass_flow(voltages[0], pressures[0], v)
        m2 = valve_mass_flow(voltages[1], pressures[1], v)
        return ((pressure_rate(pressures[0], V1, V1d, m1, k, self.gas_constant, v.temperature),
                 pressure_rate(pressures[1], V2, V2d, m2, k, self.gas_constant, v.temperature)),
                (m1, m2))

    def friction_torque(self, angular_velocity, driving_torque, factor=1.0):
        """tau_F1 [N m] of eq. (21) with the seal friction levels scaled by ``factor``."""
        r = self.pinion_radius
        return r * stick_slip_friction(r * angular_velocity, driving_torque / r,
                                       factor * self.coulomb_friction,
                                       factor * self.static_friction,
                                       factor * self.viscous_friction, self.stick_velocity)


def _float_pressure_rates(p: PneumaticActuatorParams):
    """A float-only closure computing the same [P_1_dot, P_2_dot] as
    :meth:`PneumaticActuatorParams.pressure_rates` (eqs. 14-20), evaluating only the valve branch
    in use (the generic form evaluates every branch for the symbolic ``if_then_else``). The
    scalar-conversion tests check that both agree."""
    v = p.valve
    k = v.heat_capacity_ratio
    kRT = k * p.gas_constant * v.temperature
    pcr = float(critical_pressure_ratio(k))
    scale = v.discharge_coefficient / v.temperature ** 0.5
    c1, c2 = v.sonic_coefficient * scale, v.subsonic_coefficient * scale
    e1, e2, w2 = 1.0 / k, (k - 1.0) / k, v.regularisation ** 2
    umax, gain, Ps, Pa = v.max_voltage, v.area_gain, v.supply_pressure, v.atmospheric_pressure
    A, rp, vmin = p.piston_area, p.pinion_radius, p.minimum_volume
    V01, V02 = p.volume_1_at_zero, p.volume_2_at_zero
    stroke = p.stroke

    def mdot(u, P):
        u = umax if u > umax else (-umax if u < -umax else u)
        if u > 0:
            pu, pd = Ps, P
        else:
            pu, pd = P, Pa
        r = pd / pu
        if r <= pcr:
            mu = c1 * pu
        else:
            x = 1.0 - r ** e2
            mu = c2 * pu * r ** e1 * x / (x * x + w2) ** 0.25
        return u * gain * mu

    def rates(P1, P2, u1, u2, theta, omega):
        xs, xd = rp * theta, A * rp * omega
        if stroke is not None:
            if xs < 0.0:
                xs, xd = 0.0, 0.0
            elif xs > stroke:
                xs, xd = stroke, 0.0
        V1 = V01 + A * xs
        V1d = xd
        if V1 < vmin:
            V1, V1d = vmin, 0.0
        V2 = V02 - A * xs
        V2d = -xd
        if V2 < vmin:
            V2, V2d = vmin, 0.0
        return ((kRT * mdot(u1, P1) - k * P1 * V1d) / V1,
                (kRT * mdot(u2, P2) - k * P2 * V2d) / V2)

    return rates


#: [Pa] The chamber pressures are held in the state as ``P / PRESSURE_STATE_UNIT`` (bar).
#: Drake's error control is absolute in each state's own unit (docs/DESIGN_NOTES.md, "Where
#: the integrator's steps go"): held in Pa, accuracy 1e-4 asked for 1e-4 Pa on 1e5-6e5 Pa
#: and the arm runs took 10,500 steps in 3 s; held in bar they take 2,000-3,000 (the 1 kHz
#: sample instants) with MIF and RMSE within 0.11 % of a converged run (accuracy 1e-7).
#: (The hydraulic models hold MPa, :data:`drake_actuators.hydraulic.hydrostatic.PRESSURE_STATE_UNIT`:
#: their pressures are ten to a hundred times higher.)
PRESSURE_STATE_UNIT = 1.0e5


@component("PneumaticRotaryActuator_", scope=sys.modules[__name__], params=PneumaticActuatorParams)
def PneumaticRotaryActuator_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.pneumatic.actuator`."""

        def _construct(self, params: PneumaticActuatorParams, converter=None):
            u = PRESSURE_STATE_UNIT
            self.DeclareContinuousState(BasicVector_[T]([v / u for v in params.default_pressures]))
            self._u, self._th, self._w, self._tm, self._tl = vector_inputs(
                self, {"voltage": 2, "angle": 1, "angular_velocity": 1, "motor_torque": 1,
                       "load_torque": 1})
            st = self.all_state_ticket()
            drive = {st, self._w.ticket(), self._tm.ticket(), self._tl.ticket()}
            self.DeclareVectorOutputPort("torque", 1, keyed_output(self.torques, 3),
                                         prerequisites_of_calc=drive)
            self.DeclareVectorOutputPort("pressure", 2, self._calc_p, prerequisites_of_calc={st})
            self.DeclareVectorOutputPort("mass_flow", 2, self._calc_m,
                                         prerequisites_of_calc={st, self._u.ticket()})
            self.DeclareVectorOutputPort("pneumatic_torque", 1, self._calc_tp,
                                         prerequisites_of_calc={st})
            self.DeclareVectorOutputPort("actuator_torque", 1, self._calc_ta,
                                         prerequisites_of_calc={st, self._tm.ticket()})
            self.DeclareVectorOutputPort("friction_torque", 1, keyed_output(self.torques, 2),
                                         prerequisites_of_calc=drive)
            self.DeclareVectorOutputPort("volume", 2, self._calc_vol,
                                         prerequisites_of_calc={self._th.ticket()})
            self.DeclareVectorOutputPort("pneumatic_power", 1, self._calc_pp,
                                         prerequisites_of_calc={st, self._w.ticket()})
            self.DeclareVectorOutputPort("friction_loss_power", 1, self._calc_fl,
                                         prerequisites_of_calc=drive)

            self._fast = _float_pressure_rates(params) if T is float else None

        # ------------------------------------------------------------------ helpers
        def _pressures(self, context):
            x = context.get_continuous_state_vector()
            return x.GetAtIndex(0) * PRESSURE_STATE_UNIT, x.GetAtIndex(1) * PRESSURE_STATE_UNIT

        def pneumatic_torque(self, context):
            """tau_P1 = r_p A_g (P_1 - P_2) [N m] (eqs. 11-12)."""
            p = self.params
            P1, P2 = self._pressures(context)
            return p.pinion_radius * p.piston_area * (P1 - P2)

        def motor_torque(self, context):
            """The clamped HPEA motor torque [N m] (0 when ``motor_torque`` is unconnected)."""
            if not self._tm.HasValue(context):
                return 0.0 * self.pneumatic_torque(context)
            lim = self.params.motor_torque_limit
            return clamp(self._tm.Eval(context)[0], -lim, lim)

        def torques(self, context):
            """(tau_P1, tau_A1, tau_F1, tau_A1 - tau_F1) [N m]."""
            if self._fast is not None:          # float: the same equations without dispatch
                p = self.params
                x = context.get_continuous_state_vector()
                tp = p.pinion_radius * p.piston_area * PRESSURE_STATE_UNIT * (
                    x.GetAtIndex(0) - x.GetAtIndex(1))
                tm = 0.0
                if self._tm.HasValue(context):
                    lim = p.motor_torque_limit
                    tm = self._tm.Eval(context)[0]
                    tm = lim if tm > lim else (-lim if tm < -lim else tm)
                ta = tp + tm
                tl = self._tl.Eval(context)[0] if self._tl.HasValue(context) else 0.0
                tf = p.friction_torque(self._w.Eval(context)[0], ta + tl)
                return tp, ta, tf, ta - tf
            tp = self.pneumatic_torque(context)
            ta = tp + self.motor_torque(context)
            tl = self._tl.Eval(context)[0] if self._tl.HasValue(context) else 0.0 * ta
            tf = self.params.friction_torque(self._w.Eval(context)[0], ta + tl)
            return tp, ta, tf, ta - tf

        # ------------------------------------------------------------------ dynamics
        def DoCalcTimeDerivatives(self, context, derivatives):
            if self._fast is not None:
                x = context.get_continuous_state_vector()
                u = self._u.Eval(context)
                r1, r2 = self._fast(x.GetAtIndex(0) * PRESSURE_STATE_UNIT,
                                    x.GetAtIndex(1) * PRESSURE_STATE_UNIT, u[0], u[1],
                                    self._th.Eval(context)[0], self._w.Eval(context)[0])
                d = derivatives.get_mutable_vector()
                d.SetAtIndex(0, r1 / PRESSURE_STATE_UNIT)
                d.SetAtIndex(1, r2 / PRESSURE_STATE_UNIT)
                return
            rates, _ = self.params.pressure_rates(self._pressures(context), self._u.Eval(context),
                                                  self._th.Eval(context)[0],
                                                  self._w.Eval(context)[0])
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, rates[0] / PRESSURE_STATE_UNIT)
            d.SetAtIndex(1, rates[1] / PRESSURE_STATE_UNIT)

        # ------------------------------------------------------------------ outputs
        def _calc_p(self, context, out):
            P1, P2 = self._pressures(context)
            out.SetAtIndex(0, P1)
            out.SetAtIndex(1, P2)

        def _calc_m(self, context, out):
            v = self.params.valve
            u = self._u.Eval(context)
            P1, P2 = self._pressures(context)
            out.SetAtIndex(0, valve_mass_flow(u[0], P1, v))
            out.SetAtIndex(1, valve_mass_flow(u[1], P2, v))

        def _calc_tp(self, context, out):
            out.SetAtIndex(0, self.pneumatic_torque(context))

        def _calc_ta(self, context, out):
            out.SetAtIndex(0, self.pneumatic_torque(context) + self.motor_torque(context))

        def _calc_vol(self, context, out):
            th = self._th.Eval(context)[0]
            (V1, _), (V2, _) = self.params.volumes(th, 0.0 * th)
            out.SetAtIndex(0, V1)
            out.SetAtIndex(1, V2)

        def _calc_pp(self, context, out):
            out.SetAtIndex(0, self.pneumatic_torque(context) * self._w.Eval(context)[0])

        def _calc_fl(self, context, out):
            out.SetAtIndex(0, self.torques(context)[2] * self._w.Eval(context)[0])

    return Impl


PneumaticRotaryActuator = PneumaticRotaryActuator_[None]
