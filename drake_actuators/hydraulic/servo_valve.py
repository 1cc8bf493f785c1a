"""Four-way, critically centred (zero-lapped) servo valve with a first-order pilot stage.

Nonlinear model whose linearization at the centred operating point is the servo-valve block of
Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and Comparison",
2016, DOI 10.5772/63573, Section 3.2, eq. (17)::

    Q_s(s) / v_i(s) = Kvp / (tau s + 1) * Kp * Kc * Kv                               (17)

Spool (pilot stage of first order, with the saturation of the spool travel)::

    tau * dxv/dt = clamp(g * u, -1, 1) - xv          xv in [-1, 1] normalised spool opening

Metering edges (orifice law per edge, ``Q = Kq * |xv| * sqrt(dp)``, signed regularised square root
``sqrt_signed`` so the law is differentiable through ``dp = 0`` and flow reverses when the pressure
difference does). Flows are positive INTO the chambers a and b::

    xv >= 0 (P -> A, B -> T):   Q_a =  Kq xv sqrt(Ps - p_a),   Q_b = -Kq xv sqrt(p_b - Pt)
    xv <  0 (A -> T, P -> B):   Q_a =  Kq xv sqrt(p_a - Pt),   Q_b = -Kq xv sqrt(Ps - p_b)

Linearization. With the load flow ``Q_L = (Q_a - Q_b) / 2`` and the load pressure
``p_L = p_a - p_b`` on the symmetric line ``p_a + p_b = Ps + Pt`` (both edges see the same drop)::

    Q_L = Kq xv sqrt((Ps - Pt - sgn(xv) p_L) / 2)

so the small-signal flow gain at the centred spool ``xv = 0`` (spool at its steady state
``xv = g u``) and the pressure-flow coefficient are::

    K_flow = dQ_L/du = g Kq sqrt((Ps - Pt - p_L) / 2)            (xv >= 0 branch)
    K_c    = -dQ_L/dp_L = Kq xv / (4 sqrt((Ps - Pt - sgn(xv) p_L) / 2))   (0 at xv = 0)

The paper's overall gain ``Kvp * Kp * Kc * Kv`` of eq. (17) [m^3/s per V] is ``K_flow`` here; Table 3
lists ``Kp``, ``Kc`` and ``Kv`` but not the pilot-stage gain ``Kvp``, so the overall gain is not
given by the paper and must be chosen (:meth:`ServoValveParams.from_linear_gain`). At ``xv = 0`` a
zero-lapped valve without internal leakage has ``K_c = 0``, which is the paper's assumption
"the leakage of the servo valve stages was neglected".

Ports (the Drake ``@system`` block)::

                 +--------------+
    voltage    ->|              |-> volume_flow_a       [m^3/s] into chamber a
    pressure_a ->|  ServoValve  |-> volume_flow_b       [m^3/s] into chamber b
    pressure_b ->|              |-> spool_position      [-]     xv (state only)
                 |              |-> supply_volume_flow  [m^3/s] drawn from the supply
                 |              |-> loss_power          [W]     throttling loss of the edges
                 +--------------+

``volume_flow_a``/``volume_flow_b``/``supply_volume_flow``/``loss_power`` have direct feedthrough
from the pressures but not from ``voltage`` (the spool is a state); ``spool_position`` depends on
the state only. The loss is ``sum_edges Q_edge * dp_edge = Ps Q_s - Pt Q_t - p_a Q_a - p_b Q_b``
(supply power minus the hydraulic power delivered to the chambers and the tank), >= 0.

State: ``xv`` (one continuous state, default 0).

Idealisations: ideal zero-lapped critically centred spool (no overlap, no underlap, no radial
clearance leakage, so no flow at ``xv = 0``), symmetric matched edges of equal coefficient ``Kq``,
constant supply and tank pressures (ideal pressure source), first-order spool dynamics whose
saturation acts on the commanded opening (the spool never leaves ``[-1, 1]`` from a state inside
it), turbulent orifice law with a constant discharge coefficient (lumped in ``Kq``), no flow forces.
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, state_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, sqrt_signed, where

__all__ = ["ServoValveParams", "ServoValve", "ServoValve_", "ATMOSPHERIC_PRESSURE"]

#: Standard atmosphere [Pa] (absolute), the default tank pressure.
ATMOSPHERIC_PRESSURE = 1.01325e5


def _edge_flows(xv, p_a, p_b, Kq, Ps, Pt, w):
    """(Q_a, Q_b) into the chambers for the spool opening ``xv`` (any scalar type)."""
    pos = xv >= 0
    q_a = where(pos, Kq * xv * sqrt_signed(Ps - p_a, w), Kq * xv * sqrt_signed(p_a - Pt, w))
    q_b = where(pos, -Kq * xv * sqrt_signed(p_b - Pt, w), -Kq * xv * sqrt_signed(Ps - p_b, w))
    return q_a, q_b


@parameters
class ServoValveParams(Params):
    """Parameters of :class:`ServoValve`."""

    time_constant: float = param("s", "> 0", "tau: first-order pilot-stage time constant (eq. "
                                 "(17)).")
    command_gain: float = param("1/V", "> 0", "g: commanded normalised spool opening per volt; "
                                "``|u| >= 1/g`` saturates.")
    flow_coefficient: float = param("m^3/(s sqrt(Pa))", "> 0", "Kq: per metering edge at full "
                                    "opening, ``Q = Kq xv sqrt(dp)``.")
    supply_pressure: float = param("Pa", "> 0", "Ps, absolute.")
    tank_pressure: float = param("Pa", "[0, supply_pressure)", "Pt, absolute (default one "
                                 "standard atmosphere).", default=ATMOSPHERIC_PRESSURE)
    regularisation_pressure: float = param(
        "Pa", "> 0", "Width of the signed square root near ``dp = 0``; below it the orifice law "
        "is linear (laminar-like), relative error ``O((w/dp)^2)`` above it.", default=1e3)

    # ---------------------------------------------------------------- linear analysis helpers
    def _load_flow(self, xv, load_pressure):
        """Q_L = (Q_a - Q_b)/2 on the symmetric line p_a + p_b = Ps + Pt (any scalar type)."""
        s = self.supply_pressure + self.tank_pressure
        p_a = 0.5 * (s + load_pressure)
        p_b = 0.5 * (s - load_pressure)
        q_a, q_b = _edge_flows(xv, p_a, p_b, self.flow_coefficient, self.supply_pressure,
                               self.tank_pressure, self.regularisation_pressure)
        return 0.5 * (q_a - q_b)

    def _check_load_pressure(self, load_pressure):
        span = self.supply_pressure - self.tank_pressure
        if not abs(load_pressure) < span:
            raise ValueError(f"load_pressure = {load_pressure!r} [Pa] is not allowed: must be in "
                             f"(-{span}, {span}) (Ps - Pt)")

    def flow_gain(self, load_pressure: float = 0.0) -> float:
        """Small-signal flow gain dQ_L/du [m^3/s per V] at ``xv = 0`` (xv >= 0 branch).

        ``g * dQ_L/dxv`` with the spool at its steady state ``xv = g u``, at the load pressure
        ``p_L = p_a - p_b`` [Pa] with ``p_a + p_b = Ps + Pt``; ``= g Kq sqrt((Ps - Pt - p_L)/2)``
        up to the regularisation (exact for the model: computed by automatic differentiation).
        """
        self._check_load_pressure(load_pressure)
        xv = AutoDiffXd(0.0, np.array([1.0]))
        q = self._load_flow(xv, load_pressure)
        return float(self.command_gain * q.derivatives()[0])

    def pressure_flow_coefficient(self, load_pressure: float = 0.0, xv: float = 0.0) -> float:
        """K_c = -dQ_L/dp_L [m^3/(s Pa)] at spool opening ``xv`` and load pressure ``p_L``.

        Along ``p_a + p_b = Ps + Pt``; ``= Kq xv / (4 sqrt((Ps - Pt - sgn(xv) p_L)/2))`` up to the
        regularisation (0 at ``xv = 0``: zero-lapped valve without leakage).
        """
        self._check_load_pressure(load_pressure)
        if not abs(xv) <= 1.0:
            raise ValueError(f"xv = {xv!r} is not allowed: must be in [-1, 1]")
        pl = AutoDiffXd(float(load_pressure), np.array([1.0]))
        q = self._load_flow(float(xv), pl)
        return float(-q.derivatives()[0])

    @classmethod
    def from_linear_gain(cls, flow_gain: float, time_constant: float, supply_pressure: float,
                         tank_pressure: float = ATMOSPHERIC_PRESSURE, load_pressure: float = 0.0,
                         command_gain: float = 0.1, regularisation_pressure: float = 1e3
                         ) -> "ServoValveParams":
        """Parameters whose small-signal gain dQ_L/du at ``xv = 0``, ``p_L = load_pressure`` is
        ``flow_gain``.

        Parameters
        ----------
        flow_gain : float
            [m^3/s per V], > 0. In Leal Junior et al. 2016 (DOI 10.5772/63573) this is the overall
            gain ``Kvp * Kp * Kc * Kv`` of eq. (17); Table 3 does not list the pilot-stage gain
            ``Kvp``, so the value is the user's choice.
        time_constant : float
            tau [s] (Table 3: 0.0015 s).
        supply_pressure, tank_pressure : float
            Ps, Pt [Pa] absolute.
        load_pressure : float
            p_L [Pa] of the operating point, ``|p_L| < Ps - Pt`` (default 0, centred).
        command_gain : float
            g [1/V] (default 0.1: a +-10 V rated command opens the spool fully; assumed, a common
            servo-valve rating). The flow at full opening is ``flow_gain / g`` at that load pressure.
        regularisation_pressure : float
            [Pa], see :class:`ServoValveParams`.
        """
        if not (np.isfinite(flow_gain) and flow_gain > 0):
            raise ValueError(f"flow_gain = {flow_gain!r} [m^3/s/V] is not allowed: must be > 0")
        unit = cls(time_constant=time_constant, command_gain=command_gain, flow_coefficient=1.0,
                   supply_pressure=supply_pressure, tank_pressure=tank_pressure,
                   regularisation_pressure=regularisation_pressure)
        k1 = unit.flow_gain(load_pressure)   # gain per unit Kq (the model is linear in Kq)
        return cls(time_constant=time_constant, command_gain=command_gain,
                   flow_coefficient=float(flow_gain / k1), supply_pressure=supply_pressure,
                   tank_pressure=tank_pressure, regularisation_pressure=regularisation_pressure)


@component("ServoValve_", scope=sys.modules[__name__], params=ServoValveParams)
def ServoValve_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.hydraulic.servo_valve`."""

        def _construct(self, params: ServoValveParams, converter=None):
            self.DeclareContinuousState(1)
            self._u, self._pa, self._pb = vector_inputs(
                self, ["voltage", "pressure_a", "pressure_b"])
            law_outputs(self, self._law, ["volume_flow_a", "volume_flow_b"], depends=None)
            state_outputs(self, ["spool_position"])
            law_outputs(self, self._law, ["supply_volume_flow", "loss_power"], depends=None)

        def _xv(self, context):
            return context.get_continuous_state_vector().GetAtIndex(0)

        def flows(self, context):
            """(Q_a, Q_b) [m^3/s] into the chambers."""
            p = self.params
            return _edge_flows(self._xv(context), self._pa.Eval(context)[0],
                               self._pb.Eval(context)[0], p.flow_coefficient, p.supply_pressure,
                               p.tank_pressure, p.regularisation_pressure)

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self.params
            xv = self._xv(context)
            cmd = clamp(p.command_gain * self._u.Eval(context)[0], -1.0, 1.0)
            derivatives.get_mutable_vector().SetAtIndex(0, (cmd - xv) / p.time_constant)

        def _law(self, context):
            """The flows (the orifice law once) and the supply flow and loss from them."""
            p = self.params
            q_a, q_b = self.flows(context)
            pos = self._xv(context) >= 0
            q_s = where(pos, q_a, q_b)       # flow drawn from the supply port
            q_t = where(pos, -q_b, -q_a)     # flow returned to the tank port
            p_a = self._pa.Eval(context)[0]
            p_b = self._pb.Eval(context)[0]
            return dict(volume_flow_a=q_a, volume_flow_b=q_b, supply_volume_flow=q_s,
                        loss_power=p.supply_pressure * q_s - p.tank_pressure * q_t
                        - p_a * q_a - p_b * q_b)

    return Impl


ServoValve = ServoValve_[None]
