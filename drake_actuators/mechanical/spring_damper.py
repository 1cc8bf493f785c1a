"""Linear translational spring-damper: the series elastic element of a SEA.

Governing law (Leal Junior et al., "Series Elastic Actuator: Design, Analysis and Comparison",
2016, DOI 10.5772/63573, eqs. (5)-(6) and (19)-(20), the force ``f`` between the action
sub-assembly and the movable arm)::

    f = k (x_b - x_a - l0) + c (v_b - v_a)          acts on flange a, -f on flange b

``f`` is positive in tension (flange b further along +x than a by more than the free offset
``l0``). A SEA whose nut (a) pushes the arm (b) forward compresses the spring: ``f < 0`` on a,
``force_b = -f > 0`` pushes b forward; the sensed actuator output force is ``force_b``.

Ports (the Drake ``@system`` block)::

                 +----------------+
    position_a ->|                |-> force           [N]   f, acts on a
    velocity_a ->|  SpringDamper  |-> force_b         [N]   -f, acts on b
    position_b ->|                |-> deflection      [m]   x_b - x_a - l0
    velocity_b ->|                |-> stored_energy   [J]   k (x_b - x_a - l0)^2 / 2
                 |                |-> loss_power      [W]   c (v_b - v_a)^2
                 +----------------+

All outputs have direct feedthrough from the inputs (a compliance has no state: in a diagram its
inputs come from the state outputs of the inertias on both sides, so no algebraic loop forms).

Idealisations: massless, linear, no stroke limit.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_actuators.params import check_finite, check_nonnegative, check_positive

__all__ = ["SpringDamperParams", "SpringDamper", "SpringDamper_"]


@dataclass(frozen=True)
class SpringDamperParams:
    """Parameters of :class:`SpringDamper`.

    Attributes
    ----------
    stiffness : float
        k [N/m], > 0.
    damping : float
        c [N s/m], >= 0 (default 0).
    free_offset : float
        l0 [m], the value of ``x_b - x_a`` at which the spring is unloaded (default 0).
    """

    stiffness: float
    damping: float = 0.0
    free_offset: float = 0.0

    def __post_init__(self):
        check_positive(self, "stiffness", "N/m")
        check_nonnegative(self, "damping", "N s/m")
        check_finite(self, "free_offset", "m")


@TemplateSystem.define("SpringDamper_")
def SpringDamper_(T):
    class Impl(LeafSystem_[T]):
        """See the module docstring."""

        def _construct(self, params: SpringDamperParams, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, SpringDamperParams):
                raise TypeError(f"SpringDamper: params must be SpringDamperParams, got {type(params).__name__}")
            self.params = params
            self._xa = self.DeclareVectorInputPort("position_a", 1)
            self._va = self.DeclareVectorInputPort("velocity_a", 1)
            self._xb = self.DeclareVectorInputPort("position_b", 1)
            self._vb = self.DeclareVectorInputPort("velocity_b", 1)
            self.DeclareVectorOutputPort("force", 1, self._calc_force)
            self.DeclareVectorOutputPort("force_b", 1, self._calc_force_b)
            self.DeclareVectorOutputPort("deflection", 1, self._calc_deflection)
            self.DeclareVectorOutputPort("stored_energy", 1, self._calc_energy)
            self.DeclareVectorOutputPort("loss_power", 1, self._calc_loss)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, converter=converter)

        def _rel(self, context):
            dx = self._xb.Eval(context)[0] - self._xa.Eval(context)[0] - self.params.free_offset
            dv = self._vb.Eval(context)[0] - self._va.Eval(context)[0]
            return dx, dv

        def tension(self, context):
            """f = k (x_b - x_a - l0) + c (v_b - v_a) [N]."""
            dx, dv = self._rel(context)
            return self.params.stiffness * dx + self.params.damping * dv

        def _calc_force(self, context, out):
            out.SetAtIndex(0, self.tension(context))

        def _calc_force_b(self, context, out):
            out.SetAtIndex(0, -self.tension(context))

        def _calc_deflection(self, context, out):
            out.SetAtIndex(0, self._rel(context)[0])

        def _calc_energy(self, context, out):
            dx, _ = self._rel(context)
            out.SetAtIndex(0, 0.5 * self.params.stiffness * dx * dx)

        def _calc_loss(self, context, out):
            _, dv = self._rel(context)
            out.SetAtIndex(0, self.params.damping * dv * dv)

    return Impl


SpringDamper = SpringDamper_[None]
