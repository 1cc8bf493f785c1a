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

import sys


from drake_actuators.mechanical._two_ended import TRANSLATIONAL, define_inertia
from drake_actuators.params import param, parameters, Params

__all__ = ["MassParams", "Mass", "Mass_"]


@parameters
class MassParams(Params):
    """Parameters of :class:`Mass`."""

    mass: float = param("kg", "> 0", "m.")
    ground_stiffness: float = param("N/m", ">= 0", "kg: load-interface stiffness K_L of eq. (6).",
                                    default=0.0)
    ground_damping: float = param("N s/m", ">= 0", "cg: load-interface viscous coefficient C_L of "
                                  "eq. (6).", default=0.0)
    ground_position: float = param("m", None, "x0: position at which the ground spring is "
                                   "unloaded.", default=0.0)


#: ``Mass_[T]``: the shared lumped-inertia implementation with the translational port names.
Mass_ = define_inertia("Mass_", MassParams, TRANSLATIONAL, scope=sys.modules[__name__],
                       inertia_field="mass", damping_field="ground_damping",
                       stiffness_field="ground_stiffness", offset_field="ground_position",
                       ground_output="ground_force")
Mass = Mass_[None]
