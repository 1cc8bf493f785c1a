"""Clutched parallel spring and adjustable end stops of a Clutched Parallel Elastic Actuator.

Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator", Actuators (2019),
Section 2.2 (design) and Section 3.1, eq. (6).

ClutchedParallelSpring
----------------------
Coil springs pull on a cable drum; the lifting armature of a bistable solenoid fixes the drum's
ratchet disc "in a certain position to define the zero position of the springs" (Sec. 2.2). While
the clutch is engaged the spring acts in parallel with the gearbox output on the load, eq. (6)::

    tau_PE = K_PE (phi_eq - phi_l)     engaged
           = 0                         released (drum free, springs slack)

``torque`` = ``tau_PE`` acts on the load in +phi (the project's sign convention: a positive torque
at a port acts in that port's positive motion direction).

The clutch is a discrete (sampled) element: a periodic discrete update at ``update_period``
(default 1e-4 s, the 10 kHz real-time controller rate of Sec. 3.2) reads ``clutch_command``
(``>= 0.5`` engage, ``< 0.5`` release) and the load ``angle``:

* **released -> engage**: ``engaged := 1`` and ``phi_eq`` latches

  - the *current* angle ``phi_l`` (``fixed_equilibrium=None``, the default): a real ratchet fixes
    the drum where it is, the spring engages unloaded and stores 0 J at the latch; or
  - ``fixed_equilibrium`` (e.g. the paper's 0.35 rad of Table 3, about the 20 deg preload of
    Sec. 3.4 / Fig. 13): the experiments set the equilibrium there. Engaging away from it stores
    ``K (phi_eq - phi_l)^2 / 2`` instantly -- energy that the physical device gets from the
    pre-tensioning (by hand or by the motor), *not* accounted for in ``released_energy``.
* **engaged -> release**: ``engaged := 0``; the stored spring energy ``K (phi_eq - phi_l)^2 / 2`` is
  dropped (the springs snap slack with the drum free: in the model the energy goes into nothing)
  and added to ``released_energy``. ``phi_eq`` keeps its last value (reported, unused).
* otherwise the state is held (the bistable magnet needs no holding current).

Energy bookkeeping: ``stored_energy + released_energy`` is continuous across every release event
and across an engage at the current angle (it stores 0); with a conservative load the sum
``load energy + stored_energy + released_energy`` is a constant of motion except at an engage in
``fixed_equilibrium`` mode, which injects the pre-tension energy.

Discrete state (one group, kept in the Context): ``[engaged (0/1), phi_eq [rad],
released_energy [J]]``, initialised to ``[initially_engaged, initial_equilibrium, 0]``. Being
discrete, the latch also works for AutoDiffXd (derivatives are carried through ``phi_eq`` when it
latches the angle) and Expression.

Ports::

                       +------------------------+
    angle            ->|                        |-> torque            [N m]  tau_PE, on the load
    angular_velocity ->| ClutchedParallelSpring |-> engaged           [-]    1.0 / 0.0 (state)
    clutch_command   ->|                        |-> equilibrium_angle [rad]  phi_eq (state)
                       |                        |-> stored_energy     [J]    K (phi_eq - phi_l)^2/2
                       |                        |                            while engaged, else 0
                       |                        |-> released_energy   [J]    (state)
                       +------------------------+

Feedthrough: ``angle -> torque, stored_energy``; ``engaged``, ``equilibrium_angle`` and
``released_energy`` depend on the discrete state only. ``angular_velocity`` is accepted for port
uniformity with the other rotary elements (the spring is undamped) and feeds no output;
``clutch_command`` acts only through the sampled update (no feedthrough).

Idealisations: linear spring (Table 3: 30 N m/rad), massless cable drum, instant and rigid
ratchet engagement at the sample instant (no solenoid dynamics, no ratchet tooth pitch), no
spring stroke limit (add :class:`EndStops`).

EndStops
--------
The adjustable end position limitation (Sec. 2.2, item (7): 120 deg of swivel range in the
exoskeleton version) as two one-sided stiff spring-dampers, the law of
:func:`drake_actuators.mechanical.contact.contact_law`::

    lower stop: f_lo = law(pen = lower - phi, rate = -w)     pushes +phi
    upper stop: f_up = law(pen = phi - upper, rate = +w)     pushes -phi
    torque = f_lo - f_up

Ports::

                       +----------+
    angle            ->|          |-> torque         [N m]  f_lo - f_up, on the load
    angular_velocity ->| EndStops |-> in_contact     [-]    1.0 while a stop pushes
                       |          |-> stored_energy  [J]    h pen^2/2 of the touched stop
                       |          |-> loss_power     [W]    as in contact_law (exact power balance
                       +----------+                         -torque w = dE/dt + loss)

No state; every output has direct feedthrough from both inputs, except ``stored_energy`` (angle
only).
"""

from __future__ import annotations

import sys
from typing import Optional

from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, law_outputs, vector_inputs
from drake_actuators.mechanical.contact import ContactParams, stops_law
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import where

_MODULE_DOC = __doc__

__all__ = ["ClutchedSpringParams", "ClutchedParallelSpring", "ClutchedParallelSpring_",
           "EndStopParams", "EndStops", "EndStops_"]


@parameters
class ClutchedSpringParams(Params):
    """Parameters of :class:`ClutchedParallelSpring`."""

    stiffness: float = param("N m/rad", "> 0", "K_PE.")
    update_period: float = param("s", "> 0", "Period of the clutch update (e.g. the "
                                 "controller's rate).")
    initial_equilibrium: float = param("rad", None, "phi_eq at t = 0; used if "
                                       "``initially_engaged``.")
    fixed_equilibrium: Optional[float] = param(
        "rad", None, "None (default): engaging latches the current angle (unloaded engagement). "
        "A number: engaging always latches this equilibrium.", default=None)
    initially_engaged: bool = param("", None, "Clutch state at t = 0.", default=False)


@parameters
class EndStopParams(Params):
    """Parameters of :class:`EndStops`."""

    lower: float = param("rad", "< upper", "Lower stop angle.")
    upper: float = param("rad", None, "Upper stop angle.")
    stiffness: float = param("N m/rad", "> 0", "h: stop stiffness.")
    damping: float = param("N m s/rad", ">= 0", "c.", default=0.0)

    @property
    def contact(self) -> ContactParams:
        """The :class:`ContactParams` of each stop."""
        return ContactParams(stiffness=self.stiffness, damping=self.damping)


@component("ClutchedParallelSpring_", scope=sys.modules[__name__], params=ClutchedSpringParams)
def ClutchedParallelSpring_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ClutchedSpringParams, converter=None):
            self._q, self._w, self._cmd = vector_inputs(
                self, ["angle", "angular_velocity", "clutch_command"])
            x0 = [1.0 if params.initially_engaged else 0.0, params.initial_equilibrium, 0.0]
            self._xd = self.DeclareDiscreteState(BasicVector_[T](x0))
            self.DeclarePeriodicDiscreteUpdateEvent(params.update_period, 0.0, self._update)
            state = {self.xd_ticket()}
            angle = {self.xd_ticket(), self._q.ticket()}
            law_outputs(self, self._spring_law, ["torque"], depends=angle)
            law_outputs(self, self._state_law, ["engaged", "equilibrium_angle"], depends=state)
            law_outputs(self, self._spring_law, ["stored_energy"], depends=angle)
            law_outputs(self, self._state_law, ["released_energy"], depends=state)

        def _state(self, context):
            x = context.get_discrete_state(self._xd)
            return x.GetAtIndex(0), x.GetAtIndex(1), x.GetAtIndex(2)

        def _spring(self, context, eng, phi_eq):
            """(torque, stored energy) for the given clutch state at the current angle."""
            q = self._q.Eval(context)[0]
            dq = phi_eq - q
            zero = 0.0 * dq
            on = eng >= 0.5
            tau = where(on, self.params.stiffness * dq, zero)
            energy = where(on, 0.5 * self.params.stiffness * dq * dq, zero)
            return tau, energy

        def _update(self, context, discrete_state):
            eng, phi_eq, released = self._state(context)
            q = self._q.Eval(context)[0]
            cmd = self._cmd.Eval(context)[0]
            zero = 0.0 * q
            _, energy = self._spring(context, eng, phi_eq)
            cmd_on = cmd >= 0.5
            was_on = eng >= 0.5
            latch = q if self.params.fixed_equilibrium is None \
                else self.params.fixed_equilibrium + zero
            new_eng = where(cmd_on, 1.0 + zero, zero)
            new_eq = where(cmd_on, where(was_on, phi_eq, latch), phi_eq)
            new_released = released + where(cmd_on, zero, energy)   # energy is 0 if released
            out = discrete_state.get_mutable_vector(self._xd)
            out.SetAtIndex(0, new_eng)
            out.SetAtIndex(1, new_eq)
            out.SetAtIndex(2, new_released)

        def torque(self, context):
            """tau_PE of eq. (6) (0 when released) at the current state and angle."""
            eng, phi_eq, _ = self._state(context)
            return self._spring(context, eng, phi_eq)[0]

        def _spring_law(self, context):
            eng, phi_eq, _ = self._state(context)
            return dict(zip(("torque", "stored_energy"), self._spring(context, eng, phi_eq)))

        def _state_law(self, context):
            return dict(zip(("engaged", "equilibrium_angle", "released_energy"),
                            self._state(context)))

    Impl.__doc__ = _MODULE_DOC
    return Impl


ClutchedParallelSpring = ClutchedParallelSpring_[None]


@component("EndStops_", scope=sys.modules[__name__], params=EndStopParams)
def EndStops_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: EndStopParams, converter=None):
            self._contact = params.contact
            self._q, self._w = vector_inputs(self, ["angle", "angular_velocity"])
            law_outputs(self, self.law, ["torque", "in_contact", "stored_energy", "loss_power"],
                        depends=None)

        def law(self, context):
            """Combined law of both stops: dict with torque, in_contact, stored_energy,
            loss_power."""
            law = stops_law(self._contact, self.params.lower, self.params.upper,
                            self._q.Eval(context)[0], self._w.Eval(context)[0])
            law["torque"] = law.pop("force")
            return law

    Impl.__doc__ = _MODULE_DOC
    return Impl


EndStops = EndStops_[None]
