"""Proportional pneumatic valve: sonic/subsonic orifice mass flow into one chamber group.

Governing law ("Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study", Section 3.4, eqs. (16)-(20); the standard ideal-gas orifice model of Richer and
Hurmuzlu)::

    m_dot = A_v mu                                                                   (16)

    mu = C1 Cf P_u / sqrt(T)                                     P_d / P_u <= P_cr    (17)
    mu = C2 Cf P_u / sqrt(T) (P_d/P_u)^(1/k) sqrt(1 - (P_d/P_u)^((k-1)/k))   otherwise

    P_cr = (2 / (k + 1))^(k / (k - 1))         (0.5283 for k = 1.4)

    A_v > 0 (filling):  P_u = P_s, P_d = P       A_v <= 0 (exhausting): P_u = P, P_d = P_atm
                                                                                  (18)-(19)
    A_v = u A_vgain,   u clamped to [-u_max, u_max]                                  (20)

``P`` is the chamber-group pressure, ``m_dot`` the mass flow *into* the chamber (negative when
exhausting). Eqs. (18)-(19) print ``P_1`` for the chamber pressure of both valves; it is ``P_j``.

The coefficients C1, C2 follow from the ideal-gas isentropic nozzle::

    C1 = sqrt(k/R (2/(k+1))^((k+1)/(k-1))) = 0.04042 sqrt(K) s/m   (k = 1.4, R = 287 J/(kg K))
    C2 = sqrt(2 k / (R (k - 1)))           = 0.15617 sqrt(K) s/m

which the paper's values C1 = 0.0404 and C2 = 0.156 (Section 6.1) match to 0.05 % and 0.1 %
(:func:`ideal_gas_coefficients`). With the ideal-gas values the two branches of eq. (17) meet
exactly at ``P_cr`` (sonic flow is the maximum of the subsonic expression); with the paper's
rounded values the jump at ``P_cr`` is 0.07 % of the choked flow.

Regularisation: ``sqrt(1 - r^((k-1)/k))`` has an infinite slope at equal pressures (``r = 1``), so
the root is replaced by :func:`drake_actuators.scalar.sqrt_signed` with width ``regularisation`` (in
units of ``1 - r^((k-1)/k)``; 1e-4, i.e. about 200 Pa pressure difference at 6 bar): the flow is
exactly zero at equal pressures, differentiable there, and within a relative ``(w/x)^2 / 4`` of eq.
(17) elsewhere (9e-8 at the critical ratio). Outside the paper's range (``P_d > P_u``: a chamber
above the supply, or below the atmosphere while exhausting, which eqs. (18)-(19) exclude) the
signed root gives the *reverse* flow, to first order in the pressure difference, instead of a NaN.

Ports of :class:`ProportionalValve` (the Drake ``@system`` block)::

                +--------------------+
    voltage  -->|                    |--> mass_flow     [kg/s] into the chamber
    pressure -->| ProportionalValve  |--> orifice_area  [m^2]  A_v (signed, eq. 20)
                +--------------------+

Both outputs have direct feedthrough (``orifice_area`` from ``voltage`` only). No state.

Idealisations: no valve dynamics (spool response much faster than the 3 Hz position loop), no
dead band or leakage at ``u = 0``, constant supply and atmospheric pressures, constant gas
temperature ``T`` at the orifice, a linear area gain up to the saturation ``u_max``.
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, sqrt_signed, where

__all__ = ["ATMOSPHERIC_PRESSURE", "AIR_GAS_CONSTANT", "AIR_HEAT_CAPACITY_RATIO",
           "ASSUMED_AIR_TEMPERATURE", "ProportionalValveParams",
           "critical_pressure_ratio", "ideal_gas_coefficients", "flow_function",
           "valve_mass_flow", "ProportionalValve", "ProportionalValve_"]

#: Standard atmosphere [Pa] (absolute).
ATMOSPHERIC_PRESSURE = 1.01325e5
#: Specific gas constant of dry air R [J/(kg K)] (the paper calls it "the universal gas
#: constant"; its C1, C2 of Section 6.1 are consistent with R = 287 J/(kg K), see
#: :func:`ideal_gas_coefficients`).
AIR_GAS_CONSTANT = 287.0
#: Ratio of specific heats of air k [-].
AIR_HEAT_CAPACITY_RATIO = 1.4
#: Air temperature T [K]: *assumed* 293.15 K (20 degC room/supply temperature); the paper does not
#: give T. It enters the flow as 1/sqrt(T) and the chamber law as R T.
ASSUMED_AIR_TEMPERATURE = 293.15


def critical_pressure_ratio(k):
    """P_cr = (2/(k+1))^(k/(k-1)) [-], the ratio P_d/P_u below which the orifice is choked."""
    return (2.0 / (k + 1.0)) ** (k / (k - 1.0))


def ideal_gas_coefficients(k: float = AIR_HEAT_CAPACITY_RATIO, R: float = AIR_GAS_CONSTANT):
    """(C1, C2) [sqrt(K) s/m] of eq. (17) for an ideal gas.

    ``C1 = sqrt(k/R (2/(k+1))^((k+1)/(k-1)))``, ``C2 = sqrt(2k/(R(k-1)))``. For air (k = 1.4,
    R = 287 J/(kg K)) they are 0.040418 and 0.156174, the paper's 0.0404 and 0.156 rounded.
    """
    c1 = np.sqrt(k / R * (2.0 / (k + 1.0)) ** ((k + 1.0) / (k - 1.0)))
    c2 = np.sqrt(2.0 * k / (R * (k - 1.0)))
    return float(c1), float(c2)


@parameters
class ProportionalValveParams(Params):
    """Parameters of the proportional valve, eqs. (16)-(20)."""

    area_gain: float = param("m^2/V", "> 0", "A_vgain: orifice area per volt (eq. 20).")
    sonic_coefficient: float = param("sqrt(K) s/m", "> 0", "C1 (eq. 17, choked branch).")
    subsonic_coefficient: float = param("sqrt(K) s/m", "> 0", "C2 (eq. 17, subsonic branch).")
    # unit "" where the messages had none before (the units are in the docs)
    discharge_coefficient: float = param("", "(0, 1]", "Cf [-].")
    supply_pressure: float = param("Pa", "> atmospheric_pressure", "P_s, absolute.")
    atmospheric_pressure: float = param("Pa", "> 0", "P_atm, absolute (default one standard "
                                        "atmosphere).", default=ATMOSPHERIC_PRESSURE)
    temperature: float = param("K", "> 0", "T (default :data:`ASSUMED_AIR_TEMPERATURE`, assumed).",
                               default=ASSUMED_AIR_TEMPERATURE)
    heat_capacity_ratio: float = param("", "> 1", "k [-].", default=AIR_HEAT_CAPACITY_RATIO)
    max_voltage: float = param("V", "> 0", "u_max: the command at which the orifice is fully "
                               "open; ``|u|`` is clamped to it.", default=10.0)
    regularisation: float = param("", "> 0", "w [-]: width of the signed square root at equal "
                                  "pressures (module docstring).", default=1e-4)

    @property
    def critical_pressure_ratio(self) -> float:
        """P_cr [-] for this valve's ``heat_capacity_ratio``."""
        return float(critical_pressure_ratio(self.heat_capacity_ratio))

    def max_mass_flow(self) -> float:
        """Choked mass flow into a chamber at full opening [kg/s]:
        ``u_max A_vgain C1 Cf P_s / sqrt(T)``."""
        return float(self.max_voltage * self.area_gain * self.sonic_coefficient
                     * self.discharge_coefficient * self.supply_pressure
                     / np.sqrt(self.temperature))


# the Enfield LS-V05s valve of the arm-safety paper (Section 6.1 item 3) is
# :data:`diagrams.cases.arm_safety.VALVE`


def flow_function(p_up, p_down, params: ProportionalValveParams):
    """mu [kg/(s m^2)] of eq. (17) for upstream/downstream pressures [Pa] (any scalar type).

    Regularised at ``p_down = p_up`` (see the module docstring); positive for ``p_down < p_up``.
    """
    k = params.heat_capacity_ratio
    pcr = critical_pressure_ratio(k)
    scale = params.discharge_coefficient / np.sqrt(params.temperature)
    r = p_down / p_up
    choked = params.sonic_coefficient * scale * p_up
    subsonic = (params.subsonic_coefficient * scale * p_up * r ** (1.0 / k)
                * sqrt_signed(1.0 - r ** ((k - 1.0) / k), params.regularisation))
    return where(r <= pcr, choked, subsonic)


def valve_mass_flow(voltage, pressure, params: ProportionalValveParams):
    """Mass flow [kg/s] into a chamber at ``pressure`` [Pa] for the command ``voltage`` [V].

    Eqs. (16)-(20): the command is clamped to ``+-max_voltage``; ``u > 0`` fills from the supply,
    ``u <= 0`` exhausts to the atmosphere.
    """
    u = clamp(voltage, -params.max_voltage, params.max_voltage)
    area = u * params.area_gain
    filling = u > 0
    mu = where(filling, flow_function(params.supply_pressure, pressure, params),
               flow_function(pressure, params.atmospheric_pressure, params))
    return area * mu


@component("ProportionalValve_", scope=sys.modules[__name__], params=ProportionalValveParams)
def ProportionalValve_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.pneumatic.valve`."""

        def _construct(self, params: ProportionalValveParams, converter=None):
            self._u, self._p = vector_inputs(self, ["voltage", "pressure"])
            self.DeclareVectorOutputPort("mass_flow", 1, self._calc_flow)
            self.DeclareVectorOutputPort("orifice_area", 1, self._calc_area,
                                         prerequisites_of_calc={self._u.ticket()})

        def _calc_flow(self, context, out):
            out.SetAtIndex(0, valve_mass_flow(self._u.Eval(context)[0], self._p.Eval(context)[0],
                                              self.params))

        def _calc_area(self, context, out):
            p = self.params
            out.SetAtIndex(0, clamp(self._u.Eval(context)[0], -p.max_voltage, p.max_voltage)
                           * p.area_gain)

    return Impl


ProportionalValve = ProportionalValve_[None]
