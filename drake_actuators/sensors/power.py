"""Ideal power meters: the power through a rotary shaft and into the two chambers of a cylinder.

Power is the product of the effort and the flow of a power port (bond-graph convention), so
each meter multiplies the two signals of a port it is connected across::

    P_shaft      = tau w                              ShaftPower       [W]
    P_hydraulic  = p_a Q_a + p_b Q_b                  HydraulicPower   [W]

``ShaftPower`` is the power balance the clutched parallel elastic actuator's report uses for its
joint (``tau_out w_l``, the gearbox output power into the joint: Penzlin, Fincan, Li, Ji,
Leonhardt, Ngo, "Design and Analysis of a Clutched Parallel Elastic Actuator", Actuators (2019),
DOI 10.3390/act8040067, Section 3.1, eq. (5)); ``HydraulicPower`` is the power the servo valve
delivers into the chambers of the hydraulic SEA (Leal Junior, de Andrade, Bento Filho, "Series
Elastic Actuator: Design, Analysis and Comparison", 2016, DOI 10.5772/63573, Section 3.2, the
valve and cylinder of eqs. (17)-(18)).

Sign convention: ``P > 0`` is power flowing in the direction the signals define: for
``ShaftPower`` from the element that applies ``torque`` into the body turning at
``angular_velocity`` (torque and speed positive in the same sense); for ``HydraulicPower``
into the chambers (flows ``Q_a``, ``Q_b`` positive into chambers a and b, as the
:class:`~drake_actuators.hydraulic.servo_valve.ServoValve` outputs them). The pressures are the
absolute chamber pressures, so ``HydraulicPower`` counts ``p Q`` against vacuum, not against
the tank (subtract ``P_t (Q_a + Q_b)`` for the latter; the two agree whenever the valve's
flows into both chambers cancel).

Ports (the Drake ``@system`` blocks)::

                       +------------+
    torque           ->| ShaftPower |-> power [W]  tau w
    angular_velocity ->|            |
                       +------------+

                       +----------------+
    pressure_a       ->|                |
    volume_flow_a    ->| HydraulicPower |-> power [W]  p_a Q_a + p_b Q_b
    pressure_b       ->|                |
    volume_flow_b    ->|                |
                       +----------------+

inputs ``torque`` [N m], ``angular_velocity`` [rad/s]; ``pressure_a``, ``pressure_b`` [Pa],
``volume_flow_a``, ``volume_flow_b`` [m^3/s]. No state; the output has direct feedthrough from
every input (in a diagram the inputs are state outputs or stateless laws of states, so no
algebraic loop forms).

Idealisations: exact (no sensor dynamics, noise or sampling); a meter takes no power from the
port it measures.
"""

from __future__ import annotations

import sys

from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, vector_inputs

__all__ = ["ShaftPower", "ShaftPower_", "HydraulicPower", "HydraulicPower_"]


@component("ShaftPower_", scope=sys.modules[__name__])
def ShaftPower_(T):
    class Impl(LeafSystem_[T]):
        """``power = torque * angular_velocity`` [W] (see the module docstring)."""

        def _construct(self, converter=None):
            self._t, self._w = vector_inputs(self, ["torque", "angular_velocity"])
            self.DeclareVectorOutputPort("power", 1, self._calc)

        def _calc(self, context, out):
            out.SetAtIndex(0, self._t.Eval(context)[0] * self._w.Eval(context)[0])

    return Impl


ShaftPower = ShaftPower_[None]


@component("HydraulicPower_", scope=sys.modules[__name__])
def HydraulicPower_(T):
    class Impl(LeafSystem_[T]):
        """``power = p_a Q_a + p_b Q_b`` [W] into two chambers (see the module docstring)."""

        def _construct(self, converter=None):
            self._u = vector_inputs(self, ["pressure_a", "volume_flow_a", "pressure_b",
                                           "volume_flow_b"])
            self.DeclareVectorOutputPort("power", 1, self._calc)

        def _calc(self, context, out):
            pa, qa, pb, qb = (p.Eval(context)[0] for p in self._u)
            out.SetAtIndex(0, pa * qa + pb * qb)

    return Impl


HydraulicPower = HydraulicPower_[None]
