"""Single-acting hydrostatic transmission: input cylinder - hose - output cylinder, and seal friction.

The flexible fluid transmission of "Design, Control and Evaluation of the Electro-Hydrostatic
Actuator, PREHydrA, for Gait Restoration Exoskeleton Technology" (Fig. 1: input cylinder C_in,
hose D, output cylinder C_out; Table II items 11-15: two modified Clippard H9C-6D brass cylinders,
a 50 % ethane-1,2-diol coolant, a 0.5 m Parker 550H thermoplastic hose). Only the cap sides are
filled; the rod sides vent to atmosphere, so the column "can only be in compression" (Sec. IV-A):
pulling the input piston back faster than the load follows "would create a vacuum between input
piston and fluid and subsequently cause deaeration".

HydrostaticTransmission
-----------------------
Two lumped fluid volumes (each cylinder chamber with half the hose) joined by the hose's fluid
inertance and laminar resistance. Side a is the input piston (+x_a pushes fluid into the hose),
side b the output piston (+x_b extends the output cylinder)::

    V_a(x_a) = V_a,dead + A_a (stroke - x_a),     V_b(x_b) = V_b,dead + A_b x_b      (cylinder fluid)
    C_a = V_a / beta_f + V_h/2 (1/beta_f + 1/beta_h)    (fluid + hose-wall compliance) [m^3/Pa]
    C_b = V_b / beta_f + V_h/2 (1/beta_f + 1/beta_h)
    dz_a/dt = (A_a v_a - Q) / C_a
    dz_b/dt = (Q - A_b v_b) / C_b
    I dQ/dt = p_a - p_b - R Q,    I = rho L_h / a_h,   R = 128 mu L_h / (pi D_h^4)   (Poiseuille)
    p_i = max(z_i, p_min)                                 absolute pressure, never below p_min
    force_a = -A_a (p_a - p_atm)      on the input piston, +x_a (the fluid resists pushing)
    force_b = +A_b (p_b - p_atm)      on the output piston, +x_b

(``fluid_inertia=False``: one volume ``C_a + C_b``, ``p_a = p_b``, ``Q = 0``: the rigid-column limit,
whose energy is ``(C_a + C_b)(p - p_atm)^2/2`` with the same expressions.)

The fluid's own force on a piston is ``A p_i >= A p_min >= 0``: the column never pulls. The states
``z_i`` follow the flows below the floor too, so ``V_cav,i = C_i (p_min - z_i) > 0`` is the cavity
(vapour / released air) volume that a pulling piston opens: the "would-pull" record. It collapses
first when the piston pushes again (as in :mod:`drake_actuators.hydraulic.cylinder`). A fourth
state integrates the time during which a cavity is open (``cavitation_time``).

Energy (exact for fixed pistons, see below)::

    E = sum_i [C_i (p_i - p_atm)^2 / 2 + (p_atm - p_min) V_cav,i] + I Q^2 / 2
    dE/dt = A_a (p_a - p_atm) v_a - A_b (p_b - p_atm) v_b - R Q^2   (+ dC_i/dt (p_i - p_atm)^2/2)

i.e. ``-force_a v_a - force_b v_b = dE/dt + loss_power``. The cavity term is the work the
atmosphere stores behind a vacuum. The bracketed term comes from the volume change of the chambers
(relative size ``(p - p_atm) / (2 beta)``, below 0.1 % at 60 bar): the linear-compliance
idealisation.

Ports::

                  +-------------------------+
    position_a  ->|                         |-> force_a          [N]     on the input piston, state only
    velocity_a  ->|                         |-> force_b          [N]     on the output piston, state only
    position_b  ->| HydrostaticTransmission |-> pressure_a       [Pa]    absolute, state only
    velocity_b  ->|                         |-> pressure_b       [Pa]    absolute, state only
                  |                         |-> volume_flow      [m^3/s] hose flow a -> b, state
                  |                         |-> cavity_volume    [m^3]   sum of V_cav,i (positions)
                  |                         |-> cavitation_time  [s]     state
                  |                         |-> stored_energy    [J]     (positions)
                  |                         |-> loss_power       [W]     R Q^2, state only
                  +-------------------------+

State ``[z_a / p_u, z_b / p_u, Q, t_cav]`` with ``p_u`` = :data:`PRESSURE_STATE_UNIT` = 1 MPa: the
pressure states are held in MPa (:func:`hydrostatic_state` builds the vector from pressures in Pa;
every port stays SI). The equations are the ones above, in the variable ``z / p_u``. The reason is
the integrator, not the physics: Drake 1.51's error-controlled integrators measure the local error
as the unweighted infinity norm of the continuous state (pydrake exposes no state weights), so
``accuracy`` is an absolute tolerance in the state's own unit. In Pa, ``accuracy = 1e-4`` asked for
1e-4 Pa per step (1.6e-8 N on the 1.6 cm^2 piston, 3e-11 of a 3 MPa working pressure) while the
positions and velocities beside it were held to 1e-4 m and m/s: the pressure states set every step
(RK3 took ~1 us steps at a held force). In MPa the same accuracy is 100 Pa (0.016 N on the piston),
in line with the rest of the diagram.

Idealisations: constant bulk moduli, isothermal, no leakage past the seals (the paper's filling
procedure keeps the column closed), laminar hose flow, lumped (one-mode) hose, cavitation as an
instant phase change at ``p_min`` with no gas release delay.

SealFriction
------------
The friction of one cylinder's seals (Sec. III-A: "the friction of both cylinders", characterised
in the authors' earlier work) as a regularised Coulomb plus viscous law::

    force = -(F_c tanh(v / v_w) + c v),       loss_power = -force v >= 0

Ports: ``velocity`` [m/s] -> ``force`` [N] (on the piston, +x), ``loss_power`` [W]; direct
feedthrough. For linear analysis use ``coulomb_force = 0`` (the tanh's slope ``F_c / v_w`` at
``v = 0`` would act as a very large viscous term).
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.symbolic import Expression
from pydrake.symbolic import tanh as _sym_tanh
from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.hydraulic.servo_valve import ATMOSPHERIC_PRESSURE
from drake_actuators.kernel import component, law_outputs, scalar_output, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, maximum, where

_MODULE_DOC = __doc__

__all__ = ["HydrostaticParams", "HydrostaticTransmission", "HydrostaticTransmission_",
           "SealFrictionParams", "SealFriction", "SealFriction_", "PRESSURE_STATE_UNIT", "hydrostatic_state"]

#: [Pa] unit of the pressure states of :class:`HydrostaticTransmission` (1 MPa; see its docstring:
#: Drake's error control is absolute in the state's unit).
PRESSURE_STATE_UNIT = 1.0e6


def hydrostatic_state(pressure_a, pressure_b=None, volume_flow=0.0, cavitation_time=0.0) -> list:
    """The continuous state of :class:`HydrostaticTransmission` for the (unbounded) pressures
    ``z_a``, ``z_b`` [Pa] (``pressure_b`` default ``pressure_a``), hose flow [m^3/s] and
    cavitation time [s]: ``[z_a / p_u, z_b / p_u, Q, t_cav]``, ``p_u`` = :data:`PRESSURE_STATE_UNIT`."""
    pb = pressure_a if pressure_b is None else pressure_b
    for name, v in (("pressure_a", pressure_a), ("pressure_b", pb), ("volume_flow", volume_flow),
                    ("cavitation_time", cavitation_time)):
        if not np.isfinite(v):
            raise ValueError(f"hydrostatic_state: {name} = {v!r} must be finite")
    return [pressure_a / PRESSURE_STATE_UNIT, pb / PRESSURE_STATE_UNIT, volume_flow,
            cavitation_time]



@parameters
class HydrostaticParams(Params):
    """Parameters of :class:`HydrostaticTransmission`."""

    area_a: float = param("m^2", "> 0", "A_a: input piston area.")
    area_b: float = param("m^2", "> 0", "A_b: output piston area.")
    stroke: float = param("m", "> 0", "Piston travel of both cylinders (positions clamped to "
                          "[0, stroke] in the volumes).")
    dead_volume_a: float = param("m^3", "> 0", "Fluid left in the input cylinder and its fittings "
                                 "at the end of travel.")
    dead_volume_b: float = param("m^3", "> 0", "Fluid left in the output cylinder and its "
                                 "fittings at the end of travel.")
    hose_length: float = param("m", "> 0", "L_h: hose length.")
    hose_diameter: float = param("m", "> 0", "D_h: hose inner diameter.")
    fluid_bulk_modulus: float = param("Pa", "> 0", "beta_f.")
    hose_bulk_modulus: float = param("Pa", "> 0", "beta_h: effective modulus of the hose wall "
                                     "(``V_h / beta_h`` is its compliance).")
    fluid_density: float = param("kg/m^3", "> 0", "rho.")
    fluid_viscosity: float = param("Pa s", "> 0", "mu (dynamic).")
    minimum_pressure: float = param("Pa", ">= 0", "p_min, absolute: vapour / deaeration floor.",
                                    default=2.3e3)
    ambient_pressure: float = param("Pa", ">= minimum_pressure", "p_atm: pressure on the vented "
                                    "rod sides.", default=ATMOSPHERIC_PRESSURE)
    initial_pressure: float = param("Pa", ">= minimum_pressure", "Absolute: default state of both "
                                    "volumes (default p_atm).", default=ATMOSPHERIC_PRESSURE)
    fluid_inertia: bool = param(
        "", None, "True (default): the hose fluid's inertance and resistance join the two volumes. "
        "False: one volume, ``p_a = p_b``, ``dz/dt = (A_a v_a - A_b v_b) / (C_a + C_b)`` for both "
        "states and ``Q = 0`` (the rigid-column limit, for a model band below the line's first "
        "mode).", default=True)

    @property
    def hose_volume(self) -> float:
        """V_h [m^3]."""
        return np.pi * self.hose_diameter ** 2 / 4.0 * self.hose_length

    @property
    def inertance(self) -> float:
        """I = rho L_h / a_h [kg/m^4]."""
        return self.fluid_density * self.hose_length / (np.pi * self.hose_diameter ** 2 / 4.0)

    @property
    def resistance(self) -> float:
        """R = 128 mu L_h / (pi D_h^4) [Pa s/m^3]."""
        return 128.0 * self.fluid_viscosity * self.hose_length / (np.pi * self.hose_diameter ** 4)

    def compliances(self, x_a, x_b):
        """(C_a, C_b) [m^3/Pa] at piston positions ``x_a``, ``x_b`` [m]."""
        s = self.stroke
        va = self.dead_volume_a + self.area_a * (s - clamp(x_a, 0.0 * x_a, s + 0.0 * x_a))
        vb = self.dead_volume_b + self.area_b * clamp(x_b, 0.0 * x_b, s + 0.0 * x_b)
        hose = 0.5 * self.hose_volume * (1.0 / self.fluid_bulk_modulus + 1.0 / self.hose_bulk_modulus)
        return va / self.fluid_bulk_modulus + hose, vb / self.fluid_bulk_modulus + hose

    def column_stiffness(self, x_a, x_b) -> float:
        """Quasi-static stiffness [N/m] between the pistons (both volumes in series, hose inertance
        neglected) in output-piston coordinates for equal areas: ``1 / (C_a/A_a^2 + C_b/A_b^2)``."""
        ca, cb = self.compliances(x_a, x_b)
        return 1.0 / (ca / self.area_a ** 2 + cb / self.area_b ** 2)


@component("HydrostaticTransmission_", scope=sys.modules[__name__], params=HydrostaticParams)
def HydrostaticTransmission_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: HydrostaticParams, converter=None):
            self._I = params.inertance
            self._R = params.resistance
            self.DeclareContinuousState(BasicVector_[T](hydrostatic_state(params.initial_pressure)))
            self._xa, self._va, self._xb, self._vb = vector_inputs(
                self, ["position_a", "velocity_a", "position_b", "velocity_b"])
            law_outputs(self, self._law, ["force_a", "force_b", "pressure_a", "pressure_b",
                                          "volume_flow"])
            self.DeclareVectorOutputPort("cavity_volume", 1,
                                         scalar_output(lambda c: sum(self.cavity_volumes(c))))
            law_outputs(self, self._law, ["cavitation_time"])
            self.DeclareVectorOutputPort("stored_energy", 1, scalar_output(self.stored_energy))
            law_outputs(self, self._law, ["loss_power"])

        def _x(self, context):
            """(z_a, z_b [Pa], Q [m^3/s], t_cav [s]) from the state (pressures held in MPa)."""
            s = context.get_continuous_state_vector()
            u = PRESSURE_STATE_UNIT
            return (u * s.GetAtIndex(0), u * s.GetAtIndex(1), s.GetAtIndex(2), s.GetAtIndex(3))

        def _p(self, context):
            pmin = self.params.minimum_pressure
            za, zb, _, _ = self._x(context)
            return maximum(za, pmin + 0 * za), maximum(zb, pmin + 0 * zb)

        def _law(self, context):
            """The outputs that depend on the state only (a few operations on the state)."""
            P = self.params
            pa, pb = self._p(context)
            _, _, q, t_cav = self._x(context)
            return dict(force_a=-P.area_a * (pa - P.ambient_pressure),
                        force_b=P.area_b * (pb - P.ambient_pressure), pressure_a=pa, pressure_b=pb,
                        volume_flow=q, cavitation_time=t_cav, loss_power=self._R * q ** 2)

        def _c(self, context):
            return self.params.compliances(self._xa.Eval(context)[0], self._xb.Eval(context)[0])

        def cavity_volumes(self, context):
            """(V_cav,a, V_cav,b) [m^3]: C_i max(p_min - z_i, 0)."""
            pmin = self.params.minimum_pressure
            za, zb, _, _ = self._x(context)
            ca, cb = self._c(context)
            return (ca * maximum(pmin - za, 0 * za), cb * maximum(pmin - zb, 0 * zb))

        def stored_energy(self, context):
            P = self.params
            pa, pb = self._p(context)
            ca, cb = self._c(context)
            q = self._x(context)[2]
            va, vb = self.cavity_volumes(context)
            dpa, dpb = pa - P.ambient_pressure, pb - P.ambient_pressure
            return (0.5 * ca * dpa * dpa + 0.5 * cb * dpb * dpb + 0.5 * self._I * q * q
                    + (P.ambient_pressure - P.minimum_pressure) * (va + vb))

        def DoCalcTimeDerivatives(self, context, derivatives):
            P = self.params
            za, zb, q, _ = self._x(context)
            pa, pb = self._p(context)
            ca, cb = self._c(context)
            va = self._va.Eval(context)[0]
            vb = self._vb.Eval(context)[0]
            pmin = P.minimum_pressure
            d = derivatives.get_mutable_vector()
            u = PRESSURE_STATE_UNIT                   # the pressure states are z / u
            if P.fluid_inertia:
                d.SetAtIndex(0, (P.area_a * va - q) / (ca * u))
                d.SetAtIndex(1, (q - P.area_b * vb) / (cb * u))
                d.SetAtIndex(2, (pa - pb - self._R * q) / self._I)
            else:
                rate = (P.area_a * va - P.area_b * vb) / ((ca + cb) * u)
                d.SetAtIndex(0, rate)
                d.SetAtIndex(1, rate)
                d.SetAtIndex(2, 0.0 * q)
            one = 1.0 + 0.0 * za
            d.SetAtIndex(3, where(za < pmin, one, where(zb < pmin, one, 0.0 * za)))

    Impl.__doc__ = _MODULE_DOC
    return Impl


HydrostaticTransmission = HydrostaticTransmission_[None]


@parameters
class SealFrictionParams(Params):
    """Parameters of :class:`SealFriction`."""

    coulomb_force: float = param("N", ">= 0", "F_c.")
    viscous_coefficient: float = param("N s/m", ">= 0", "c.")
    velocity_width: float = param("m/s", "> 0", "v_w: tanh regularisation width of the Coulomb "
                                  "term (default 1 mm/s).", default=1e-3)


@component("SealFriction_", scope=sys.modules[__name__], params=SealFrictionParams)
def SealFriction_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: SealFrictionParams, converter=None):
            self._v = self.DeclareVectorInputPort("velocity", 1)
            law_outputs(self, self._law, ["force", "loss_power"], depends=None)

        def friction(self, context):
            P = self.params
            v = self._v.Eval(context)[0]
            arg = v / P.velocity_width
            th = _sym_tanh(arg) if isinstance(arg, Expression) else np.tanh(arg)
            return -(P.coulomb_force * th + P.viscous_coefficient * v)

        def _law(self, context):
            f = self.friction(context)
            return dict(force=f, loss_power=-f * self._v.Eval(context)[0])

    Impl.__doc__ = _MODULE_DOC
    return Impl


SealFriction = SealFriction_[None]
