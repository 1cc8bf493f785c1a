"""Double-acting hydraulic cylinder: two compressible chambers, internal leakage, piston force.

Physical nonlinear model (absolute pressures) whose linearization at the centred piston is the
load-pressure model of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573, Section 3.2, eq. (18) and Table 3.

Chamber volumes (``x`` = piston position, +x extends the cylinder, i.e. increases ``V_a``)::

    V_a(x) = V_a0 + A_a x            V_b(x) = V_b0 - A_b x

Pressure build-up (continuity with a constant bulk modulus ``beta``; ``Q_a``, ``Q_b`` flow INTO the
chambers, ``Cl`` the internal leakage across the piston from a to b)::

    dp_a/dt = beta / V_a * (Q_a - A_a v - Cl (p_a - p_b))
    dp_b/dt = beta / V_b * (Q_b + A_b v + Cl (p_a - p_b))

Piston force (acts on the piston in +x; the piston/rod mass is a separate inertia driven by it)::

    F = A_a p_a - A_b p_b

Load-pressure form (the paper's model). Take ``V_a0 = V_b0 = Vt/2``, ``A_a = A_b = A``, linearize
at ``x = 0`` and subtract the two pressure equations, with ``p_L = p_a - p_b`` and the load flow
``Q_L = (Q_a - Q_b)/2`` (mean of the flow into a and the flow out of b)::

    dp_L/dt = (2 beta / Vt) [(Q_a - Q_b) - 2 A v - 2 Cl p_L]
    =>  Vt / (4 beta) dp_L/dt = Q_L - A v - Cl p_L                                  (18)
    =>  F(s) = A p_L(s) = 4 beta A / (Vt s + 4 beta Cl) * (Q_L(s) - A s X1(s))

so the paper's total leakage coefficient (Merritt's ``C_tp = C_ip + C_ep / 2``; there is no
external leakage here) maps one to one onto ``leakage_coefficient``: ``Cl_paper = Cl``, not
``Cl/2``. (Eq. (18) as printed reads ``4 beta / (V s + Cl)``; the textbook form above has
``4 beta Cl`` in the denominator.) The sum mode ``p_a + p_b`` is unforced at this point (a pole at
``s = 0`` that neither ``Q_L`` nor ``v`` excites nor ``F`` observes). See
:meth:`HydraulicCylinderParams.from_load_pressure_model`.

Ports (the Drake ``@system`` block)::

                    +-------------------+
    volume_flow_a ->|                   |-> pressure_a      [Pa]  absolute, max(z_a, p_min)
    volume_flow_b ->| HydraulicCylinder |-> pressure_b      [Pa]  absolute, max(z_b, p_min)
    position      ->|                   |-> force           [N]   A_a p_a - A_b p_b, on the piston in +x
    velocity      ->|                   |-> load_pressure   [Pa]  p_a - p_b
                    |                   |-> stored_energy   [J]   sum V_i/(2 beta) (p_i - p_ref_i)^2
                    |                   |-> loss_power      [W]   Cl (p_a - p_b)^2
                    +-------------------+

``pressure_a``, ``pressure_b``, ``force``, ``load_pressure`` and ``loss_power`` depend on the state
only (no direct feedthrough, so a cylinder-mass loop has no algebraic loop); ``stored_energy``
depends on ``position`` through the volumes.

States: ``z_a``, ``z_b`` [Pa]: the absolute chamber pressures ``p_a``, ``p_b`` above the cavitation
floor, below it the floor minus the cavity volume times ``beta / V`` (see Idealisations); defaults
``initial_pressure_a``, ``initial_pressure_b``. The pressure derivatives in the equations above hold
for ``z``; ``p = max(z, minimum_pressure)``.

Stored energy. ``E = sum_i V_i(x) / (2 beta) (p_i - p_ref_i)^2`` with ``p_ref`` the initial
pressures: the energy of a linear fluid compliance ``C_i = V_i / beta`` charged from ``p_ref``. For
a fixed piston (``V`` constant) ``dE/dt = sum_i (p_i - p_ref_i) Q_i - Cl p_L (p_L - p_Lref)``
exactly (``p_Lref = p_ref_a - p_ref_b``; for equal reference pressures the last term is
``-loss_power``); with piston motion the compression work ``-(p_i - p_ref_i) dV_i`` enters, plus a
term ``dV_i/dt (p_i - p_ref_i)^2 / (2 beta)`` of relative size ``(p - p_ref) / (2 beta)`` (< 0.5 %
at 100 bar and ``beta`` = 1.23 GPa): the linear-compliance idealisation.

Idealisations:

* constant bulk modulus (no entrained air, no pressure-dependent ``beta``) and constant
  temperature; hose and dead volumes are lumped into ``V_a0``, ``V_b0``;
* cavitation: the absolute pressure never falls below ``minimum_pressure`` (the vapour pressure /
  gas-release floor). Each state ``z_i`` is the chamber pressure while ``z_i >= minimum_pressure``;
  the pressure is ``p_i = max(z_i, minimum_pressure)`` and the derivative above is evaluated with
  these floored pressures for every ``z_i``. So when the chamber is expanded faster than it is fed,
  the pressure stays at the floor (``dp_i/dt = 0``: the fluid cavitates and the growing volume fills
  with vapour at constant pressure) while ``z_i`` keeps falling: ``(minimum_pressure - z_i) V_i / beta``
  is the cavity volume (to first order). When the chamber is compressed again the cavity collapses
  first, at constant pressure, and the pressure rises once ``z_i`` is back at the floor. This
  idealises cavitation as an instantaneous phase change with no gas release and no collapse impact.
  (Gating the derivative to 0 when ``p <= minimum_pressure`` and ``dp/dt < 0`` has the same pressure
  trajectory on the way down, forgets the cavity, and makes the derivative discontinuous on the
  floor: an error-controlled integrator then chatters there and Drake's Simulator stops with a step
  below 1e-14 s; the formulation here has a derivative continuous in the state);
* the stroke: the piston is meant to stay in ``|x| <= stroke/2``, where both chambers keep a positive
  dead volume (validated). Outside it the volumes are held at their end-of-stroke values (a floor at
  the dead volume, never zero or negative); the cylinder has no end stops of its own, the mechanical
  model must provide them;
* no friction (a separate friction/damper element acts on the piston mass), no external leakage;
* ``F`` is the fluid force with absolute pressures; the ambient pressure on the rod cross-section,
  ``-(A_a - A_b) p_atm``, is not included (it vanishes for a double-rod cylinder, ``A_a = A_b``).
"""

from __future__ import annotations

import sys
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE
from drake_actuators.kernel import component, continuous_state, law_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, maximum

__all__ = ["HydraulicCylinderParams", "HydraulicCylinder", "HydraulicCylinder_"]


@parameters
class HydraulicCylinderParams(Params):
    """Parameters of :class:`HydraulicCylinder`."""

    area_a: float = param("m^2", "> 0", "A_a: piston area on the a side (cap, extends for +x).")
    area_b: float = param("m^2", "> 0", "A_b: piston area on the b side (rod).")
    bulk_modulus: float = param("Pa", "> 0", "beta (effective, including hose compliance).")
    chamber_volume_a: float = param("m^3", "> 0", "V_a0: chamber a volume at position 0, "
                                    "including hose/dead volume.")
    chamber_volume_b: float = param("m^3", "> 0", "V_b0: chamber b volume at position 0, "
                                    "including hose/dead volume.")
    stroke: float = param("m", "> 0", "Total piston travel, centred on 0 (``|x| <= stroke/2``); "
                          "both chambers must keep a positive volume at its ends: "
                          "``V_a0 - A_a stroke/2 > 0`` and ``V_b0 - A_b stroke/2 > 0``.")
    leakage_coefficient: float = param(
        "m^3/(s Pa)", ">= 0", "Cl: internal leakage across the piston, ``Cl (p_a - p_b)`` from a "
        "to b. Equals the paper's total leakage coefficient of eq. (18) (module docstring).",
        default=0.0)
    minimum_pressure: float = param("Pa", ">= 0", "Absolute: cavitation floor.", default=0.0)
    initial_pressure_a: float = param(
        "Pa", ">= minimum_pressure", "Absolute (default one standard atmosphere): default state "
        "and reference pressure of ``stored_energy``, chamber a.", default=ATMOSPHERIC_PRESSURE)
    initial_pressure_b: float = param(
        "Pa", ">= minimum_pressure", "Absolute (default one standard atmosphere): default state "
        "and reference pressure of ``stored_energy``, chamber b.", default=ATMOSPHERIC_PRESSURE)

    def __post_init__(self):
        half = 0.5 * self.stroke
        for side, v0, area in (("a", self.chamber_volume_a, self.area_a),
                               ("b", self.chamber_volume_b, self.area_b)):
            if not v0 - area * half > 0:
                raise ValueError(
                    f"HydraulicCylinderParams.stroke = {self.stroke!r} [m] is not allowed: chamber "
                    f"{side} would vanish at |x| = {v0 / area!r} m < stroke/2 (chamber_volume_{side} "
                    f"= {v0!r} m^3, area_{side} = {area!r} m^2); must be < {2 * v0 / area!r}")

    def volumes(self, x):
        """(V_a, V_b) [m^3] at piston position ``x`` [m] (held at the stroke ends outside it)."""
        xc = clamp(x, -0.5 * self.stroke, 0.5 * self.stroke)
        return self.chamber_volume_a + self.area_a * xc, self.chamber_volume_b - self.area_b * xc

    @classmethod
    def from_load_pressure_model(cls, area: float, bulk_modulus: float, total_volume: float,
                                 total_leakage_coefficient: float, stroke: float | None = None,
                                 minimum_pressure: float = 0.0,
                                 initial_pressure: float = ATMOSPHERIC_PRESSURE
                                 ) -> "HydraulicCylinderParams":
        """A symmetric cylinder whose centred linearization is ``Vt/(4 beta) dp_L/dt = Q_L - A v
        - Cl p_L`` (eq. (18) of DOI 10.5772/63573).

        ``area_a = area_b = area``, ``chamber_volume_a = chamber_volume_b = total_volume / 2``,
        ``leakage_coefficient = total_leakage_coefficient`` (one to one, see the module docstring),
        both initial pressures ``initial_pressure`` [Pa]. ``stroke`` [m] defaults to 90 % of the
        travel ``total_volume / area`` at whose ends a chamber would vanish.
        """
        if stroke is None:
            stroke = 0.9 * total_volume / area
        return cls(area_a=area, area_b=area, bulk_modulus=bulk_modulus,
                   chamber_volume_a=0.5 * total_volume, chamber_volume_b=0.5 * total_volume,
                   stroke=stroke, leakage_coefficient=total_leakage_coefficient,
                   minimum_pressure=minimum_pressure, initial_pressure_a=initial_pressure,
                   initial_pressure_b=initial_pressure)


@component("HydraulicCylinder_", scope=sys.modules[__name__], params=HydraulicCylinderParams)
def HydraulicCylinder_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring of :mod:`drake_actuators.hydraulic.cylinder`."""

        def _construct(self, params: HydraulicCylinderParams, converter=None):
            self.DeclareContinuousState(
                BasicVector_[T]([params.initial_pressure_a, params.initial_pressure_b]))
            self._qa, self._qb, self._x, self._v = vector_inputs(
                self, ["volume_flow_a", "volume_flow_b", "position", "velocity"])
            law_outputs(self, self._law, ["pressure_a", "pressure_b", "force", "load_pressure"])
            self.DeclareVectorOutputPort("stored_energy", 1, self._calc_energy)
            law_outputs(self, self._law, ["loss_power"])

        def _state(self, context):
            return continuous_state(context)

        def _p(self, context):
            """Absolute pressures (p_a, p_b) [Pa]: the states held at the cavitation floor."""
            pmin = self.params.minimum_pressure
            z_a, z_b = self._state(context)
            return maximum(z_a, pmin + 0 * z_a), maximum(z_b, pmin + 0 * z_b)

        def DoCalcTimeDerivatives(self, context, derivatives):
            P = self.params
            p_a, p_b = self._p(context)
            v_a, v_b = P.volumes(self._x.Eval(context)[0])
            v = self._v.Eval(context)[0]
            leak = P.leakage_coefficient * (p_a - p_b)
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, P.bulk_modulus / v_a * (self._qa.Eval(context)[0] - P.area_a * v - leak))
            d.SetAtIndex(1, P.bulk_modulus / v_b * (self._qb.Eval(context)[0] + P.area_b * v + leak))

        def _law(self, context):
            """The outputs that depend on the state only (a few operations on the pressures)."""
            P = self.params
            p_a, p_b = self._p(context)
            dp = p_a - p_b
            return dict(pressure_a=p_a, pressure_b=p_b, force=P.area_a * p_a - P.area_b * p_b,
                        load_pressure=dp, loss_power=P.leakage_coefficient * dp * dp)

        def _calc_energy(self, context, out):
            P = self.params
            p_a, p_b = self._p(context)
            v_a, v_b = P.volumes(self._x.Eval(context)[0])
            da = p_a - P.initial_pressure_a
            db = p_b - P.initial_pressure_b
            out.SetAtIndex(0, (v_a * da * da + v_b * db * db) / (2.0 * P.bulk_modulus))

    return Impl


HydraulicCylinder = HydraulicCylinder_[None]
