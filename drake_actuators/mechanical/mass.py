"""Translating mass, optionally tied to ground by a spring-damper: the SEA load interface.

Governing equation (Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573, eqs. (6) and (20),
``M x2'' + CL x2' + KL x2 = f``)::

    m x'' = force - kg (x - x0) - cg x'

With ``kg = cg = 0`` it is a free mass (the piston, or the nut/carriage of eq. (5) when it is not
lumped into the motor inertia). ``force`` is the external force on the mass, positive in +x (in a
SEA: the spring's ``force_b``).

Ports (the Drake ``@system`` block)::

              +--------+
    force   ->|        |-> position       [m]    x, state
              |  Mass  |-> velocity       [m/s]  v, state
              |        |-> ground_force   [N]    kg (x - x0) + cg v, transmitted to ground
              |        |-> stored_energy  [J]    m v^2/2 + kg (x - x0)^2/2
              |        |-> loss_power     [W]    cg v^2
              +--------+

State: ``[position, velocity]`` (continuous); no output has direct feedthrough.
Power balance: ``force v = d/dt(stored_energy) + loss_power``.
Natural frequency ``wn = sqrt(kg/m)``, damping ratio ``zeta = cg / (2 sqrt(kg m))``.

Idealisations: rigid body, linear ground spring and damper, no stroke limit, no gravity (add it
as a constant force).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_actuators.params import check_finite, check_nonnegative, check_positive

__all__ = ["MassParams", "Mass", "Mass_", "LEAL_JUNIOR_2016_ESEA_LOAD"]


@dataclass(frozen=True)
class MassParams:
    """Parameters of :class:`Mass`.

    Attributes
    ----------
    mass : float
        m [kg], > 0.
    ground_stiffness : float
        kg [N/m], >= 0 (default 0): load-interface stiffness K_L of eq. (6).
    ground_damping : float
        cg [N s/m], >= 0 (default 0): load-interface viscous coefficient C_L of eq. (6).
    ground_position : float
        x0 [m] (default 0): position at which the ground spring is unloaded.
    """

    mass: float
    ground_stiffness: float = 0.0
    ground_damping: float = 0.0
    ground_position: float = 0.0

    def __post_init__(self):
        check_positive(self, "mass", "kg")
        check_nonnegative(self, "ground_stiffness", "N/m")
        check_nonnegative(self, "ground_damping", "N s/m")
        check_finite(self, "ground_position", "m")


# Leal Junior et al. (2016, DOI 10.5772/63573), Table 1: movable arm sub-assembly mass M = 1.261 kg,
# load stiffness KL = 3.303e6 N/m (printed "3.303 +06"), load damping CL = 8.08 N s/m (eq. (6)).
LEAL_JUNIOR_2016_ESEA_LOAD = MassParams(mass=1.261, ground_stiffness=3.303e6, ground_damping=8.08)


@TemplateSystem.define("Mass_")
def Mass_(T):
    class Impl(LeafSystem_[T]):
        """Mass on a ground spring-damper, eq. (6) of Leal Junior et al. (2016); see the module docstring."""

        def _construct(self, params: MassParams, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, MassParams):
                raise TypeError(f"Mass: params must be MassParams, got {type(params).__name__}")
            self.params = params
            self.DeclareContinuousState(2)  # [position, velocity]
            self._force = self.DeclareVectorInputPort("force", 1)
            state = {self.all_state_ticket()}
            self.DeclareVectorOutputPort("position", 1, self._calc_x, prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("velocity", 1, self._calc_v, prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("ground_force", 1, self._calc_ground,
                                         prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("stored_energy", 1, self._calc_energy,
                                         prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("loss_power", 1, self._calc_loss,
                                         prerequisites_of_calc=state)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, converter=converter)

        def _x(self, context):
            s = context.get_continuous_state_vector()
            return s.GetAtIndex(0), s.GetAtIndex(1)

        def ground_force(self, context):
            """kg (x - x0) + cg v [N]: the force the mass pushes into ground (resists +x motion)."""
            p = self.params
            x, v = self._x(context)
            return p.ground_stiffness * (x - p.ground_position) + p.ground_damping * v

        def DoCalcTimeDerivatives(self, context, derivatives):
            _, v = self._x(context)
            f = self._force.Eval(context)[0]
            out = derivatives.get_mutable_vector()
            out.SetAtIndex(0, v)
            out.SetAtIndex(1, (f - self.ground_force(context)) / self.params.mass)

        def _calc_x(self, context, out):
            out.SetAtIndex(0, self._x(context)[0])

        def _calc_v(self, context, out):
            out.SetAtIndex(0, self._x(context)[1])

        def _calc_ground(self, context, out):
            out.SetAtIndex(0, self.ground_force(context))

        def _calc_energy(self, context, out):
            p = self.params
            x, v = self._x(context)
            dx = x - p.ground_position
            out.SetAtIndex(0, 0.5 * p.mass * v * v + 0.5 * p.ground_stiffness * dx * dx)

        def _calc_loss(self, context, out):
            _, v = self._x(context)
            out.SetAtIndex(0, self.params.ground_damping * v * v)

    return Impl


Mass = Mass_[None]
