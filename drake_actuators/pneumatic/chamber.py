"""Pneumatic chamber group: pressure dynamics of a gas volume changed by a piston.

Governing law ("Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study", Section 3.4, eqs. (13)-(15); energy balance of an ideal gas with a polytropic
index ``k`` and the supply temperature ``T`` for the inflowing gas)::

    V P_dot + k P V_dot = k R T m_dot                                                (13)
    P_dot = (k R T m_dot - k P V_dot) / V                                            (14)
    V = V_0 + s A x,    V_dot = s A x_dot                                            (15)

``x`` is the piston (rack) displacement, ``A`` the piston area of the chamber group, ``s = +1`` for
a group that grows with ``x`` (CG 1 of the paper: ``V_1 = V_01 + A_g r_p theta``) and ``s = -1`` for
one that shrinks (CG 2: ``V_2 = V_02 - A_g r_p theta``); ``V_0`` is the volume at ``x = 0``
including the dead volume of ports and tubing. ``k = 1`` is the isothermal, ``k = 1.4`` the
adiabatic chamber: with ``m_dot = 0`` eq. (13) integrates to ``P V^k = const``.

The volume is bounded below by ``minimum_volume`` (a piston driven past the end of its stroke is
not modelled: the end stop belongs to the mechanism), so eq. (14) never divides by zero. That
floor is a numerical guard, not a volume: the pressure's time constant scales with ``V``, so a
chamber held at it is orders of magnitude stiffer than any real one (the arm PA vented at 1e-7
m^3: eigenvalue -3.3e6 1/s). Where the piston can be driven past its stroke, limit the position
to the stroke instead (:class:`~drake_actuators.pneumatic.actuator.PneumaticActuatorParams`
``stroke``: the volume stays at the dead volume).

Ports of :class:`ChamberGroup` (the Drake ``@system`` block)::

                 +---------------+
    mass_flow -->|               |--> pressure  [Pa]  P (state)
    position  -->| ChamberGroup  |--> volume    [m^3] V (eq. 15)
    velocity  -->|               |--> force     [N]   s A P on the piston, along +x (state only)
                 +---------------+

State: ``P`` [Pa] (one continuous state, default ``initial_pressure``). ``pressure`` and ``force``
depend on the state only; ``volume`` has direct feedthrough from ``position``.

Idealisations: ideal gas, uniform pressure and the polytropic energy balance of eq. (13) with the
inflow at ``T`` (no heat transfer model), no leakage, massless piston.
"""

from __future__ import annotations

import sys
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, state_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.pneumatic.valve import (AIR_GAS_CONSTANT, AIR_HEAT_CAPACITY_RATIO,
                                             ASSUMED_AIR_TEMPERATURE, ATMOSPHERIC_PRESSURE)
from drake_actuators.scalar import maximum, where

__all__ = ["ChamberGroupParams", "chamber_volume", "pressure_rate", "ChamberGroup",
           "ChamberGroup_"]


@parameters
class ChamberGroupParams(Params):
    """Parameters of :class:`ChamberGroup`, eqs. (13)-(15)."""

    piston_area: float = param("m^2", "> 0", "A (A_g of the paper: the total area of the group).")
    volume_at_zero: float = param("m^3", "> 0", "V_0: the volume at ``x = 0`` (V_01 or V_02 of "
                                  "eq. 15).")
    direction: float = param("", None, "s, +1 (volume grows with x) or -1 (shrinks).", default=1.0)
    # unit "" (none in the message, as before)
    polytropic_index: float = param("", "[1, 10]", "k [-] (1: isothermal, 1.4: adiabatic air, as "
                                    "in eq. 13).", default=AIR_HEAT_CAPACITY_RATIO)
    gas_constant: float = param("J/(kg K)", "> 0", "R (default: air).", default=AIR_GAS_CONSTANT)
    temperature: float = param("K", "> 0", "T (assumed: see :mod:`drake_actuators.pneumatic.valve`).",
                               default=ASSUMED_AIR_TEMPERATURE)
    minimum_volume: float = param("m^3", "> 0", "V_min: lower bound of V (default 0.1 cm^3).",
                                  default=1e-7)
    initial_pressure: float = param("Pa", "> 0", "Default state (default one standard "
                                    "atmosphere).", default=ATMOSPHERIC_PRESSURE)

    def __post_init__(self):
        if self.direction not in (1.0, -1.0):
            raise ValueError(f"ChamberGroupParams.direction = {self.direction!r} is not allowed: "
                             "must be +1 or -1")


def chamber_volume(position, velocity, volume_at_zero, area, direction, minimum_volume):
    """(V, V_dot) of eq. (15), V bounded below by ``minimum_volume`` (then V_dot = 0)."""
    v_raw = volume_at_zero + direction * area * position
    v = maximum(v_raw, minimum_volume)
    vdot = direction * area * velocity
    vdot = where(v_raw >= minimum_volume, vdot, 0.0 * vdot)
    return v, vdot


def pressure_rate(pressure, volume, volume_rate, mass_flow, k, R, T):
    """P_dot [Pa/s] of eq. (14): ``(k R T m_dot - k P V_dot) / V`` (any scalar type)."""
    return (k * R * T * mass_flow - k * pressure * volume_rate) / volume


@component("ChamberGroup_", scope=sys.modules[__name__], params=ChamberGroupParams)
def ChamberGroup_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.pneumatic.chamber`."""

        def _construct(self, params: ChamberGroupParams, converter=None):
            self.DeclareContinuousState(BasicVector_[T]([params.initial_pressure]))
            self._m, self._x, self._v = vector_inputs(self, ["mass_flow", "position", "velocity"])
            st = {self.all_state_ticket()}
            state_outputs(self, ["pressure"])
            self.DeclareVectorOutputPort("volume", 1, self._calc_vol,
                                         prerequisites_of_calc={self._x.ticket()})
            self.DeclareVectorOutputPort("force", 1, self._calc_f, prerequisites_of_calc=st)

        def _volume(self, context):
            p = self.params
            return chamber_volume(self._x.Eval(context)[0], self._v.Eval(context)[0],
                                  p.volume_at_zero, p.piston_area, p.direction, p.minimum_volume)

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self.params
            P = context.get_continuous_state_vector().GetAtIndex(0)
            V, Vdot = self._volume(context)
            derivatives.get_mutable_vector().SetAtIndex(
                0, pressure_rate(P, V, Vdot, self._m.Eval(context)[0], p.polytropic_index,
                                 p.gas_constant, p.temperature))

        def _calc_vol(self, context, out):
            p = self.params
            x = self._x.Eval(context)[0]
            out.SetAtIndex(0, maximum(p.volume_at_zero + p.direction * p.piston_area * x,
                                      p.minimum_volume))

        def _calc_f(self, context, out):
            p = self.params
            out.SetAtIndex(0, p.direction * p.piston_area
                           * context.get_continuous_state_vector().GetAtIndex(0))

    return Impl


ChamberGroup = ChamberGroup_[None]
