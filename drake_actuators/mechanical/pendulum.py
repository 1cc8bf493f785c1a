"""Pendulum load: gravity torque element and a stand-alone pendulum inertia.

The passive load of Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator",
Actuators (2019), Section 3.1, eqs. (7)-(8): a dumbbell disc of
mass ``m`` at a lever ``l``::

    tau_g,out + tau_PE = m l^2 phi_l'' + m g l sin(phi_l)                                   (7)

``phi = 0`` is the pendulum hanging straight down (stable), ``+phi`` the direction of the load's
positive torque. Table 3: ``m = 5 kg``, ``l = 0.4 m`` (Sec. 4), ``g = 9.81 m/s^2`` and
``J_Load = 0.8 kg m^2 = m l^2`` (a point mass; the set is
:data:`diagrams.cases.penzlin_2019.PENZLIN_2019_PENDULUM`).

PendulumGravity
---------------
Only the gravity torque of eq. (7), for a load whose inertia ``m l^2`` already belongs to a rigid
drive body elsewhere in the diagram (e.g. lumped with the gearbox output in a ``RotaryInertia``);
this element is stateless and adds no inertia::

    torque           = -m g l sin(phi)        on the load, +phi
    potential_energy =  m g l (1 - cos(phi))  (0 hanging down; torque = -d/dphi potential_energy)

Ports::

             +-----------------+
    angle  ->| PendulumGravity |-> torque            [N m]
             |                 |-> potential_energy  [J]
             +-----------------+

Both outputs have direct feedthrough from ``angle``.

Pendulum
--------
The full eq. (8) for stand-alone use (inertia plus gravity, the same gravity law)::

    J phi'' = torque - m g l sin(phi),      J = inertia (default m l^2)

State ``[angle, angular_velocity]``. Ports::

              +----------+
    torque  ->|          |-> angle             [rad]    state
              | Pendulum |-> angular_velocity  [rad/s]  state
              |          |-> stored_energy     [J]      J w^2/2 + m g l (1 - cos(phi))
              +----------+

No output has direct feedthrough. Power balance: ``torque w = d/dt(stored_energy)`` (no
friction). Small-angle natural frequency ``sqrt(m g l / J)``; with an engaged parallel spring of
stiffness K it becomes ``sqrt((K + m g l) / J)``.
"""

from __future__ import annotations

import sys
from typing import Optional

from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, continuous_state, law_outputs, state_outputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import sin as _sin, cos as _cos

_MODULE_DOC = __doc__

__all__ = ["PendulumParams", "PendulumGravity", "PendulumGravity_",
           "Pendulum", "Pendulum_"]


@parameters
class PendulumParams(Params):
    """Parameters of :class:`PendulumGravity` and :class:`Pendulum`."""

    mass: float = param("kg", "> 0", "m.")
    length: float = param("m", "> 0", "l: distance of the mass from the axis.")
    g: float = param("m/s^2", "> 0", "Gravitational acceleration (default: the standard 9.81, "
                     "a generic value).", default=9.81)
    inertia: Optional[float] = param(
        "kg m^2", "> 0", "J, about the axis; None (default) means the point mass ``m l^2``. Use "
        ":attr:`effective_inertia` for the value in use.", default=None)

    @property
    def effective_inertia(self) -> float:
        """J [kg m^2]: ``inertia`` if given, else ``m l^2``."""
        return self.inertia if self.inertia is not None else self.mass * self.length ** 2

    @property
    def gravity_gain(self) -> float:
        """m g l [N m]: the amplitude of the gravity torque (its small-angle stiffness)."""
        return self.mass * self.g * self.length


@component("PendulumGravity_", scope=sys.modules[__name__], params=PendulumParams)
def PendulumGravity_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: PendulumParams, converter=None):
            self._q = self.DeclareVectorInputPort("angle", 1)
            law_outputs(self, self._law, ["torque", "potential_energy"], depends=None)

        def _law(self, context):
            q = self._q.Eval(context)[0]
            return dict(torque=-self.params.gravity_gain * _sin(q),
                        potential_energy=self.params.gravity_gain * (1.0 - _cos(q)))

    Impl.__doc__ = _MODULE_DOC
    return Impl


PendulumGravity = PendulumGravity_[None]


@component("Pendulum_", scope=sys.modules[__name__], params=PendulumParams)
def Pendulum_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: PendulumParams, converter=None):
            self._J = params.effective_inertia
            self._mgl = params.gravity_gain
            self.DeclareContinuousState(2)  # [angle, angular_velocity]
            self._tau = self.DeclareVectorInputPort("torque", 1)
            state_outputs(self, ["angle", "angular_velocity"])
            law_outputs(self, self._law, ["stored_energy"])

        def _x(self, context):
            return continuous_state(context)

        def DoCalcTimeDerivatives(self, context, derivatives):
            q, w = self._x(context)
            tau = self._tau.Eval(context)[0]
            out = derivatives.get_mutable_vector()
            out.SetAtIndex(0, w)
            out.SetAtIndex(1, (tau - self._mgl * _sin(q)) / self._J)

        def _law(self, context):
            q, w = self._x(context)
            return dict(stored_energy=0.5 * self._J * w * w + self._mgl * (1.0 - _cos(q)))

    Impl.__doc__ = _MODULE_DOC
    return Impl


Pendulum = Pendulum_[None]
