"""Passive return element of the PREHydrA: a pretensioned full-stroke spring and a cord-engaged
end-of-stroke spring (tension only).

"Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait Restoration
Exoskeleton Technology", Sec. III-A, Figs. 3-4, Table II items 16-17. The single-acting hydrostatic
transmission can only push; the return element retracts the actuator: "a low stiffness spring over
the entire range of motion [an Amatec T32890 cut in half, about 1 kN/m] and a stiffer spring
[Amatec E1000-115-2750M, 7.76 kN/m] engaged only when the actuator extended beyond 110 mm using a
simple Dyneema cord". Both springs hang on cords around the output cylinder, so each can only pull
(a cord goes slack instead of pushing). The full-stroke spring is pretensioned: its cord is taut
already at ``x = 0`` (the force offset of Fig. 3).

Law (``x`` = output-cylinder extension [m], the actuator displacement of Fig. 3)::

    f_1 = k_1 max(x - x_1, 0),   x_1 = -F_0 / k_1        full-stroke spring, pretension F_0 at x = 0
    f_2 = k_2 max(x - x_e, 0),   x_e = 110 mm            end-of-stroke spring on its cord
    return_force = f_1 + f_2 + c v (while any cord is taut)   >= 0 (Fig. 3, "made positive")
    force = -return_force                                 on the rod, +x (it retracts)

Ports::

               +---------------+
    position ->|               |-> force               [N]  on the rod, +x (<= 0: never pushes)
    velocity ->| ReturnElement |-> return_force        [N]  f_1 + f_2 (+ damping), >= 0
               |               |-> end_spring_engaged  [-]  1.0 while the cord of spring 2 is taut
               |               |-> stored_energy       [J]  k_1 max(x-x_1,0)^2/2 + k_2 max(x-x_e,0)^2/2
               |               |-> loss_power          [W]  c v^2 while a cord is taut
               +---------------+

No state; direct feedthrough from both inputs (``stored_energy`` from ``position`` only). Power
balance: ``-force v = d/dt(stored_energy) + loss_power``. Idealisations: linear springs, massless
inextensible cords, no hysteresis (Fig. 3 shows some: cord dissipation, fluid effects and backlash,
Sec. III-A; ``damping`` is a viscous stand-in, 0 by default).
"""

from __future__ import annotations

import sys
import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import maximum, where

_MODULE_DOC = __doc__

__all__ = ["ReturnElementParams", "ReturnElement", "ReturnElement_", "cord_spring_force",
           "return_force"]


@parameters
class ReturnElementParams(Params):
    """Parameters of :class:`ReturnElement`."""

    full_stroke_stiffness: float = param("N/m", "> 0", "k_1.")
    pretension: float = param("N", ">= 0", "F_0: force of the full-stroke spring at ``x = 0``.")
    end_stroke_stiffness: float = param("N/m", "> 0", "k_2.")
    engagement: float = param("m", ">= 0", "x_e: extension at which the cord of the end-of-stroke "
                              "spring becomes taut.")
    damping: float = param("N s/m", ">= 0", "c: viscous stand-in for cord dissipation, acts while "
                           "a cord is taut.", default=0.0)

    @property
    def full_stroke_slack_position(self) -> float:
        """x_1 = -F_0 / k_1 [m]: where the full-stroke cord would go slack."""
        return -self.pretension / self.full_stroke_stiffness


def cord_spring_force(stiffness, slack_position, x):
    """Tension-only spring on a cord: ``k max(x - x_s, 0)`` (scalar-generic; >= 0, never pushes)."""
    return stiffness * maximum(x - slack_position, 0.0 * x)


def return_force(params: ReturnElementParams, x):
    """Static return force ``f_1 + f_2`` [N] at extension(s) ``x`` [m] (NumPy arrays welcome)."""
    x = np.asarray(x, dtype=float)
    f1 = params.full_stroke_stiffness * np.maximum(x - params.full_stroke_slack_position, 0.0)
    f2 = params.end_stroke_stiffness * np.maximum(x - params.engagement, 0.0)
    return f1 + f2


@component("ReturnElement_", scope=sys.modules[__name__], params=ReturnElementParams)
def ReturnElement_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ReturnElementParams, converter=None):
            self._x, self._v = vector_inputs(self, ["position", "velocity"])
            law_outputs(self, self.law, ["force", "return_force", "end_spring_engaged",
                                         "loss_power"], depends=None)
            law_outputs(self, self.law, ["stored_energy"], depends={self._x.ticket()})

        def law(self, context):
            P = self.params
            x = self._x.Eval(context)[0]
            v = self._v.Eval(context)[0]
            zero = 0.0 * x
            e1 = maximum(x - P.full_stroke_slack_position, zero)
            e2 = maximum(x - P.engagement, zero)
            taut = where(x > P.full_stroke_slack_position, 1.0 + zero,
                         where(x > P.engagement, 1.0 + zero, zero))
            spring = P.full_stroke_stiffness * e1 + P.end_stroke_stiffness * e2
            raw = spring + taut * P.damping * v
            total = maximum(raw, zero)       # a cord cannot push, even while damping
            loss = where(raw > 0, taut * P.damping * v * v, -spring * v)
            return dict(force=-total, return_force=total,
                        end_spring_engaged=where(x > P.engagement, 1.0 + zero, zero),
                        stored_energy=0.5 * P.full_stroke_stiffness * e1 * e1
                        + 0.5 * P.end_stroke_stiffness * e2 * e2,
                        loss_power=loss)

    Impl.__doc__ = _MODULE_DOC
    return Impl


ReturnElement = ReturnElement_[None]
