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
from dataclasses import dataclass
from typing import Optional

from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import component, keyed_output
from drake_actuators.mechanical.contact import ContactParams, contact_law
from drake_actuators.params import check_finite, check_nonnegative, check_positive, Params
from drake_actuators.scalar import where

_MODULE_DOC = __doc__

__all__ = ["ClutchedSpringParams", "ClutchedParallelSpring", "ClutchedParallelSpring_",
           "PENZLIN_2019_PE", "EndStopParams", "EndStops", "EndStops_"]


@dataclass(frozen=True)
class ClutchedSpringParams(Params):
    """Parameters of :class:`ClutchedParallelSpring`.

    Attributes
    ----------
    stiffness : float
        K_PE [N m/rad], > 0 (Table 3: 30).
    update_period : float
        [s], > 0 (default 1e-4: the 10 kHz controller rate): period of the clutch update.
    fixed_equilibrium : float or None
        [rad]. None (default): engaging latches the current angle (unloaded engagement).
        A number: engaging always latches this equilibrium (the paper's 0.35 rad).
    initially_engaged : bool
        Clutch state at t = 0 (default False).
    initial_equilibrium : float
        phi_eq [rad] at t = 0 (default 0.35, Table 3); used if ``initially_engaged``.
    """

    stiffness: float
    update_period: float = 1e-4
    fixed_equilibrium: Optional[float] = None
    initially_engaged: bool = False
    initial_equilibrium: float = 0.35

    def __post_init__(self):
        check_positive(self, "stiffness", "N m/rad")
        check_positive(self, "update_period", "s")
        if self.fixed_equilibrium is not None:
            check_finite(self, "fixed_equilibrium", "rad")
        check_finite(self, "initial_equilibrium", "rad")
        if not isinstance(self.initially_engaged, (bool, int)) or \
                self.initially_engaged not in (0, 1):
            raise ValueError(f"ClutchedSpringParams.initially_engaged = "
                             f"{self.initially_engaged!r} is not allowed: must be True or False")


#: Table 3 of Penzlin et al. (2019): K_PE = 30 N m/rad, phi_eq = 0.35 rad (fixed-equilibrium mode).
PENZLIN_2019_PE = ClutchedSpringParams(stiffness=30.0, fixed_equilibrium=0.35,
                                       initial_equilibrium=0.35)


@dataclass(frozen=True)
class EndStopParams(Params):
    """Parameters of :class:`EndStops`.

    Attributes
    ----------
    lower, upper : float
        Stop angles [rad], ``lower < upper``.
    stiffness : float
        h [N m/rad], > 0: stop stiffness.
    damping : float
        c [N m s/rad], >= 0 (default 0).
    """

    lower: float
    upper: float
    stiffness: float
    damping: float = 0.0

    def __post_init__(self):
        check_finite(self, "lower", "rad")
        check_finite(self, "upper", "rad")
        if not self.lower < self.upper:
            raise ValueError(f"EndStopParams.lower = {self.lower!r} [rad] is not allowed: must be "
                             f"< upper = {self.upper!r} [rad]")
        check_positive(self, "stiffness", "N m/rad")
        check_nonnegative(self, "damping", "N m s/rad")

    @property
    def contact(self) -> ContactParams:
        """The :class:`ContactParams` of each stop."""
        return ContactParams(stiffness=self.stiffness, damping=self.damping)


@component("ClutchedParallelSpring_", scope=sys.modules[__name__], params=ClutchedSpringParams)
def ClutchedParallelSpring_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ClutchedSpringParams, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = params
            self._q = self.DeclareVectorInputPort("angle", 1)
            self._w = self.DeclareVectorInputPort("angular_velocity", 1)
            self._cmd = self.DeclareVectorInputPort("clutch_command", 1)
            x0 = [1.0 if params.initially_engaged else 0.0, params.initial_equilibrium, 0.0]
            self._xd = self.DeclareDiscreteState(BasicVector_[T](x0))
            self.DeclarePeriodicDiscreteUpdateEvent(params.update_period, 0.0, self._update)
            state = {self.xd_ticket()}
            angle = {self.xd_ticket(), self._q.ticket()}
            self.DeclareVectorOutputPort("torque", 1, self._calc_torque,
                                         prerequisites_of_calc=angle)
            self.DeclareVectorOutputPort("engaged", 1, keyed_output(self._state, 0),
                                         prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("equilibrium_angle", 1, keyed_output(self._state, 1),
                                         prerequisites_of_calc=state)
            self.DeclareVectorOutputPort("stored_energy", 1, self._calc_energy,
                                         prerequisites_of_calc=angle)
            self.DeclareVectorOutputPort("released_energy", 1, keyed_output(self._state, 2),
                                         prerequisites_of_calc=state)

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

        def _calc_torque(self, context, out):
            out.SetAtIndex(0, self.torque(context))

        def _calc_energy(self, context, out):
            eng, phi_eq, _ = self._state(context)
            out.SetAtIndex(0, self._spring(context, eng, phi_eq)[1])

    Impl.__doc__ = _MODULE_DOC
    return Impl


ClutchedParallelSpring = ClutchedParallelSpring_[None]


@component("EndStops_", scope=sys.modules[__name__], params=EndStopParams)
def EndStops_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: EndStopParams, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = params
            self._contact = params.contact
            self._q = self.DeclareVectorInputPort("angle", 1)
            self._w = self.DeclareVectorInputPort("angular_velocity", 1)
            for name in ["torque", "in_contact", "stored_energy", "loss_power"]:
                self.DeclareVectorOutputPort(name, 1, keyed_output(self.law, name))

        def law(self, context):
            """Combined law of both stops: dict with torque, in_contact, stored_energy,
            loss_power."""
            q = self._q.Eval(context)[0]
            w = self._w.Eval(context)[0]
            lo = contact_law(self._contact, self.params.lower - q, -w)
            up = contact_law(self._contact, q - self.params.upper, w)
            return dict(torque=lo["force"] - up["force"],
                        in_contact=lo["in_contact"] + up["in_contact"],
                        stored_energy=lo["stored_energy"] + up["stored_energy"],
                        loss_power=lo["loss_power"] + up["loss_power"])

    Impl.__doc__ = _MODULE_DOC
    return Impl


EndStops = EndStops_[None]
