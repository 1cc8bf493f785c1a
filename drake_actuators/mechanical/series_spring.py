"""Series elastic element with a limited stroke, and translational end stops.

SeriesSpringWithStops
---------------------
The series elastic element of "Design, Control and Evaluation of the Electro-Hydrostatic Actuator,
PREHydrA, for Gait Restoration Exoskeleton Technology", Sec. III-B, Table II item 18: "two
compression springs for forward and backward motion" (Amatec D12940, 58.35 kN/m; the text's
58 kN/m gives about 700 N m/rad with the 110 mm average moment arm) in a support housing, "the
stroke of the springs was 8 mm in both directions, resulting in a maximum force of 464 N". Each
spring works in one direction, so the element is one linear spring of stiffness ``k`` over
``|d| <= s``; beyond, the housing's stops engage (stiff unilateral contacts, the law of
:func:`drake_actuators.mechanical.contact.contact_law`)::

    d = x_b - x_a - l0                             (SpringDamper convention: tension positive)
    f = k d + c (v_b - v_a) + f_up - f_lo          acts on flange a, -f on flange b
    f_up = contact(pen = d - s, rate = +d'),   f_lo = contact(pen = -s - d, rate = -d')

Flange a is the output-cylinder rod, flange b the load (knee linkage); the actuator force measured
by the load cell after the element is ``force_b = -f`` (positive pushing the load in +x).

Ports::

                 +-----------------------+
    position_a ->|                       |-> force          [N]  f, on a
    velocity_a ->| SeriesSpringWithStops |-> force_b        [N]  -f, on b (F_out)
    position_b ->|                       |-> deflection     [m]  d
    velocity_b ->|                       |-> in_stop        [-]  1.0 while a stop pushes
                 |                       |-> stored_energy  [J]  k d^2/2 + stop energy
                 |                       |-> loss_power     [W]  c d'^2 + stop losses
                 +-----------------------+

LinearEndStops
--------------
Two stiff one-sided stops on a translating body (the output cylinder's travel ends)::

    force = contact(pen = lower - x, rate = -v) - contact(pen = x - upper, rate = v)   on the body, +x

Ports: ``position`` [m], ``velocity`` [m/s] -> ``force`` [N], ``in_contact`` [-], ``stored_energy``
[J], ``loss_power`` [W]. Both components are stateless with direct feedthrough; power balances
are exact (``-f d' = dE/dt + loss`` for the spring, ``-force v = dE/dt + loss`` for the stops).
"""

from __future__ import annotations

import sys
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, vector_inputs
from drake_actuators.mechanical.contact import ContactParams, contact_law, stops_law
from drake_actuators.params import param, parameters, Params

_MODULE_DOC = __doc__

__all__ = ["SeriesSpringParams", "SeriesSpringWithStops", "SeriesSpringWithStops_",
           "LinearEndStopParams", "LinearEndStops", "LinearEndStops_"]


@parameters
class SeriesSpringParams(Params):
    """Parameters of :class:`SeriesSpringWithStops`."""

    stiffness: float = param("N/m", "> 0", "k.")
    stroke: float = param("m", "> 0", "s: free deflection each way before the stops.")
    stop_stiffness: float = param("N/m", "> 0", "Stiffness of the housing's stops.")
    damping: float = param("N s/m", ">= 0", "c.", default=0.0)
    stop_damping: float = param("N s/m", ">= 0", "Damping of the housing's stops.", default=0.0)
    free_offset: float = param("m", None, "l0.", default=0.0)

    @property
    def max_spring_force(self) -> float:
        """k s [N]: the force at the stops (464 N for the paper's element)."""
        return self.stiffness * self.stroke


@component("SeriesSpringWithStops_", scope=sys.modules[__name__], params=SeriesSpringParams)
def SeriesSpringWithStops_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: SeriesSpringParams, converter=None):
            self._stop = ContactParams(stiffness=params.stop_stiffness, damping=params.stop_damping)
            self._xa, self._va, self._xb, self._vb = vector_inputs(
                self, ["position_a", "velocity_a", "position_b", "velocity_b"])
            law_outputs(self, self.law, ["force", "force_b", "deflection", "in_stop", "loss_power"],
                        depends=None)
            law_outputs(self, self.law, ["stored_energy"],
                        depends={self._xa.ticket(), self._xb.ticket()})

        def law(self, context):
            P = self.params
            d = self._xb.Eval(context)[0] - self._xa.Eval(context)[0] - P.free_offset
            dd = self._vb.Eval(context)[0] - self._va.Eval(context)[0]
            up = contact_law(self._stop, d - P.stroke, dd)
            lo = contact_law(self._stop, -P.stroke - d, -dd)
            f = P.stiffness * d + P.damping * dd + up["force"] - lo["force"]
            return dict(force=f, force_b=-f, deflection=d,
                        in_stop=up["in_contact"] + lo["in_contact"],
                        stored_energy=0.5 * P.stiffness * d * d + up["stored_energy"]
                        + lo["stored_energy"],
                        loss_power=P.damping * dd * dd + up["loss_power"] + lo["loss_power"])

    Impl.__doc__ = _MODULE_DOC
    return Impl


SeriesSpringWithStops = SeriesSpringWithStops_[None]


@parameters
class LinearEndStopParams(Params):
    """Parameters of :class:`LinearEndStops`."""

    lower: float = param("m", "< upper", "Lower stop position.")
    upper: float = param("m", None, "Upper stop position.")
    stiffness: float = param("N/m", "> 0", "Stop stiffness.")
    damping: float = param("N s/m", ">= 0", "Stop damping.", default=0.0)


@component("LinearEndStops_", scope=sys.modules[__name__], params=LinearEndStopParams)
def LinearEndStops_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: LinearEndStopParams, converter=None):
            self._c = ContactParams(stiffness=params.stiffness, damping=params.damping)
            self._x, self._v = vector_inputs(self, ["position", "velocity"])
            law_outputs(self, self.law, ["force", "in_contact", "loss_power"], depends=None)
            law_outputs(self, self.law, ["stored_energy"], depends={self._x.ticket()})

        def law(self, context):
            return stops_law(self._c, self.params.lower, self.params.upper,
                             self._x.Eval(context)[0], self._v.Eval(context)[0])

    Impl.__doc__ = _MODULE_DOC
    return Impl


LinearEndStops = LinearEndStops_[None]
