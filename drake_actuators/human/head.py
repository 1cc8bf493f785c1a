"""Human head models for robot-collision studies, with an optional compliant covering.

From "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison
Study" (Sec. 4). The robot surface (the end effector, EE) at ``x_robot`` approaches the head from
the ``+x`` side (it moves towards ``-x``); the head surface is at ``x_head``.

Contact law (eqs. 22, 24-26), with the raw overlap ``delta = x_head + d_foam - x_robot``::

    F = 0                                   delta <= 0                    (apart)
    F = K_head (delta - d_p),               delta > 0
    d_p = min(delta / (K_foam/K_head + 1), d_foam - d_min)                (eq. 26)

which is eq. (25): while the covering is not bottomed out ``F = K_sum delta`` with the series
stiffness ``K_sum = K_head K_foam/(K_head + K_foam)`` (eq. 24), and once its thickness reaches
``d_min`` it is rigid and ``F = K_head (delta - (d_foam - d_min))``. The one formula makes the
force **continuous at bottoming out** (both branches equal ``K_sum delta`` there). Without a
covering ``d_foam = 0`` and ``F = K_head max(x_head - x_robot, 0)`` (eq. 22). ``F >= 0`` always:
the contact **only pushes** (no damping term, so no pull on separation). ``K_foam = 0`` is allowed
(an air gap of ``d_foam - d_min``, the limit case of Fig. 16).

Force on the robot: ``+F`` along ``+x`` (pushing the EE back); on the head ``-F`` (eq. 27). For a
horizontal joint, the contact torque on joint 1 is ``tau_CT1 = L_1 F`` (eq. 23, small deflection),
opposing the joint's motion into the head.

ConstrainedHead (Fig. 4): the head's far side is fixed, ``x_head`` is a parameter. No state.

Ports::

                   +-----------------+
    position  ---->| ConstrainedHead |-> force                 [N]  F, on the robot (+x)
    (x_robot, m)   |                 |-> covering_compression  [m]  d_p
                   |                 |-> stored_energy         [J]
                   +-----------------+

UnconstrainedHead (Fig. 5, eq. 27): the head is a mass on the neck's spring and damper::

    m_head x_head'' = -F + K_neck (x_head0 - x_head) - C_neck x_head'

Ports::

                   +-------------------+
    position  ---->| UnconstrainedHead |-> force                 [N]   F, on the robot (+x)
    (x_robot, m)   |                   |-> head_position         [m]   x_head, state
                   |                   |-> head_velocity         [m/s] state
                   |                   |-> covering_compression  [m]
                   |                   |-> overlap               [m]   max(delta, 0)
                   |                   |-> stored_energy         [J]  contact + neck + kinetic
                   |                   |-> loss_power            [W]  C_neck v^2
                   +-------------------+

State ``[x_head, x_head']`` starting at ``[x_head0, 0]``. ``force`` has direct feedthrough from
``position``; ``head_position``/``head_velocity`` do not.

Energy: the stored contact energy is ``K_foam d_p^2/2 + K_head (delta - d_p)^2/2`` (the foam's
share frozen at ``d_p = d_foam - d_min`` once bottomed out, the rigid limit stores no more).

References: Sec. 4 of the paper above; head parameters of ISO/TS 15066:2016 and the neck model it
cites (m_head = 4.4 kg, K_head = 150 kN/m, K_neck = 5 kN/m, C_neck = 130 kN s/m as printed).
"""

from __future__ import annotations

import sys

from pydrake.systems.framework import BasicVector_, LeafSystem_

from drake_actuators.kernel import (component, continuous_state, keyed_output, law_outputs,
                                    state_outputs)
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import maximum, minimum

__all__ = ["HeadParams", "CoveringParams", "covering_contact", "ConstrainedHead",
           "ConstrainedHead_", "UnconstrainedHead", "UnconstrainedHead_"]


@parameters
class HeadParams(Params):
    """Head (and neck) parameters."""

    stiffness: float = param("N/m", "> 0", "K_head (eq. 22).")
    mass: float = param("kg", "> 0", "m_head (eq. 27; unused by the constrained head).")
    position: float = param("m", None, "x_head: the head surface (constrained) or its equilibrium "
                            "x_head0 (unconstrained); default 0.", default=0.0)
    neck_stiffness: float = param("N/m", ">= 0", "K_neck (default 0: no neck).", default=0.0)
    neck_damping: float = param("N s/m", ">= 0", "C_neck (default 0: no neck).", default=0.0)


@parameters
class CoveringParams(Params):
    """Compliant (foam) covering on the robot surface (eqs. 24-26)."""

    stiffness: float = param("N/m", ">= 0", "K_foam (0: an air gap down to ``min_thickness``).")
    thickness: float = param("m", "> 0", "d_foam, uncompressed thickness.")
    min_thickness: float = param("m", "[0, thickness]", "d_min, the fully compressed thickness.")


# the head, neck and covering of the arm-safety paper (Sec. 6.1 items 5-7) are
# :data:`diagrams.cases.arm_safety.HEAD` and :data:`diagrams.cases.arm_safety.COVERING`


def covering_contact(x_robot, x_head, head_stiffness, covering: CoveringParams | None = None):
    """Contact force of eqs. (22)/(24)-(26), scalar-generic.

    Returns
    -------
    dict with ``force`` F >= 0 [N] (on the robot along +x), ``compression`` d_p [m],
    ``overlap`` max(delta, 0) [m] and ``stored_energy`` [J].
    """
    kh = head_stiffness
    d_foam = 0.0 if covering is None else covering.thickness
    delta_raw = x_head + d_foam - x_robot
    zero = 0.0 * delta_raw
    delta = maximum(delta_raw, zero)
    if covering is None:
        dp = zero
        e_foam = zero
    else:
        kf = covering.stiffness
        dp = minimum(delta / (kf / kh + 1.0), zero + (covering.thickness - covering.min_thickness))
        e_foam = 0.5 * kf * dp * dp
    head_defl = delta - dp
    force = kh * head_defl
    return dict(force=force, compression=dp, overlap=delta,
                stored_energy=e_foam + 0.5 * kh * head_defl * head_defl)


def _check(head, covering, who):
    if not isinstance(head, HeadParams):
        raise TypeError(f"{who}: head must be HeadParams, got {type(head).__name__}")
    if covering is not None and not isinstance(covering, CoveringParams):
        raise TypeError(f"{who}: covering must be CoveringParams or None, "
                        f"got {type(covering).__name__}")


def _declare_head(system, head, covering, who):
    """What both heads do first: check and keep the parameters, declare the ``position`` input."""
    _check(head, covering, who)
    system.head, system.covering = head, covering
    system._x = system.DeclareVectorInputPort("position", 1)


@component("ConstrainedHead_", scope=sys.modules[__name__])
def ConstrainedHead_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, head: HeadParams, covering: CoveringParams | None = None,
                       converter=None):
            _declare_head(self, head, covering, "ConstrainedHead")
            self.DeclareVectorOutputPort("force", 1, self._force_calc())
            law_outputs(self, self.contact, {"covering_compression": "compression",
                                             "stored_energy": "stored_energy",
                                             "overlap": "overlap"}, depends=None)

        def contact(self, context):
            return covering_contact(self._x.Eval(context)[0], self.head.position,
                                    self.head.stiffness, self.covering)

        def _force_calc(self):
            h = self.head
            kh, xh, cov = h.stiffness, h.position, self.covering
            x_port = self._x
            if cov is None:
                def calc(context, out):       # fast path: eq. (22)
                    d = xh - x_port.Eval(context)[0]
                    if isinstance(d, float):
                        out.SetAtIndex(0, kh * d if d > 0.0 else 0.0)
                    else:
                        out.SetAtIndex(0, kh * maximum(d, 0.0 * d))
                return calc
            return keyed_output(self.contact, "force")

    return Impl


ConstrainedHead = ConstrainedHead_[None]


@component("UnconstrainedHead_", scope=sys.modules[__name__])
def UnconstrainedHead_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, head: HeadParams, covering: CoveringParams | None = None,
                       converter=None):
            _declare_head(self, head, covering, "UnconstrainedHead")
            self.DeclareContinuousState(BasicVector_[T]([head.position, 0.0]), 1, 1, 0)
            law_outputs(self, self.contact, ["force"], depends=None)
            state_outputs(self, ["head_position", "head_velocity"])
            law_outputs(self, self._law, ["covering_compression", "overlap", "stored_energy"],
                        depends=None)
            law_outputs(self, self._dissipation, ["loss_power"])

        def _state(self, context):
            return continuous_state(context)

        def contact(self, context):
            xh, _ = self._state(context)
            return covering_contact(self._x.Eval(context)[0], xh, self.head.stiffness,
                                    self.covering)

        def DoCalcTimeDerivatives(self, context, derivatives):
            h = self.head
            xh, vh = self._state(context)
            f = self.contact(context)["force"]
            a = (-f + h.neck_stiffness * (h.position - xh) - h.neck_damping * vh) / h.mass
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, vh)
            d.SetAtIndex(1, a)

        def _law(self, context):
            """The outputs that read the robot position: the covering's compression, the overlap
            and the stored energy (contact + head kinetic + neck spring)."""
            h = self.head
            xh, vh = self._state(context)
            c = self.contact(context)
            return {"covering_compression": c["compression"], "overlap": c["overlap"],
                    "stored_energy": (c["stored_energy"] + 0.5 * h.mass * vh * vh
                                      + 0.5 * h.neck_stiffness * (xh - h.position) ** 2)}

        def _dissipation(self, context):
            """The neck damper's loss C_neck v^2 (state only)."""
            vh = self._state(context)[1]
            return {"loss_power": self.head.neck_damping * vh * vh}

    return Impl


UnconstrainedHead = UnconstrainedHead_[None]
