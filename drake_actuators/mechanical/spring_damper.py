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

The equations are shared with the rotational
:class:`~drake_actuators.mechanical.rotary.TorsionalSpringDamper` (one implementation,
parameterised by the domain's port names, in ``drake_actuators/mechanical/_two_ended.py``).
The method ``tension(context)`` returns ``f``.
"""

from __future__ import annotations

import sys
from drake_actuators.mechanical._two_ended import TRANSLATIONAL, define_spring_damper
from drake_actuators.params import param, parameters, Params

__all__ = ["SpringDamperParams", "SpringDamper", "SpringDamper_"]


@parameters
class SpringDamperParams(Params):
    """Parameters of :class:`SpringDamper`."""

    stiffness: float = param("N/m", "> 0", "k.")
    damping: float = param("N s/m", ">= 0", "c.", default=0.0)
    free_offset: float = param("m", None, "l0: the value of ``x_b - x_a`` at which the spring is "
                               "unloaded.", default=0.0)


#: ``SpringDamper_[T]``: the translational instance of the shared two-flange compliance
#: (:func:`drake_actuators.mechanical._two_ended.define_spring_damper`).
SpringDamper_ = define_spring_damper("SpringDamper_", SpringDamperParams, TRANSLATIONAL,
                                     scope=sys.modules[__name__])

SpringDamper = SpringDamper_[None]
