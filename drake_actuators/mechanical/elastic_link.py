"""Series elastic link (SEL): a massless compliant plastic link whose deflection is the torque sensor.

Calanca, Dimo, Vicario, Fiorini, Serpelloni, Legnani, "Introducing Series Elastic Links for
Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters.

Cantilever-beam stiffness (Section II, Fig. 2, :class:`HollowTubeLinkParams`)
-----------------------------------------------------------------------------
A tube of length ``L``, Young's modulus ``E`` and area moment of inertia ``I`` bends under a tip
force ``F_e`` (eq. (5)) by ``dx = -L^3 F_e / (3 I E)``; with ``dx = L (theta - q)`` and
``tau_e = L F_e`` this is an equivalent torsional spring (eq. (6))::

    tau_e = (3 I E / L) (theta - q) = k_eq (theta - q),     I = pi (R^4 - r^4) / 4   (Section IV)

The paper's tube (Section IV) and what eq. (6) gives for it are in
:mod:`diagrams.cases.calanca_sel` (``CALANCA_SEL_TUBE``).

SeriesElasticLink (Fig. 1(a) / Fig. 2(b), eqs. (1)-(2))
-------------------------------------------------------
A **massless** link of stiffness ``k`` (= ``k_eq``) with a small internal damping ``d_l`` (plastic
hysteresis) between the motor angle ``theta`` and the tip angle ``q``. The tip may touch a surface
at ``q_w`` (the unilateral law of :mod:`drake_actuators.mechanical.contact`, stiffness ``h``,
damping ``c``) and carries an external perturbation torque ``tau_p`` (positive along +q, e.g. a
hand). The massless tip balances (no algebraic loop: the node is solved here)::

    k (theta - q) + d_l (w - q') + tau_p = f_c(q, q')           (link push + perturbation = contact)
    f_c = h pen + c q'  if pen = q - q_w > 0 and h pen + c q' > 0, else 0

which is piecewise linear in ``q'`` with a strictly decreasing left-minus-right side, hence a
unique solution, in closed form per branch::

    contact:  q' = (k (theta - q) + d_l w + tau_p - h pen) / (d_l + c)   if pen > 0 and f_c > 0
    free:     q' = w + (k (theta - q) + tau_p) / d_l

(the free branch is consistent whenever the contact branch is rejected). One continuous state,
the tip angle ``q``. ``d_l > 0`` is required: with ``d_l = 0`` the free massless tip has no
dynamics (``q`` would jump to ``theta + tau_p/k``).

**Torque sensing.** ``link_torque`` is ``tau_s = k (theta - q) + d_l (w - q')``, the torque the
link's deformation carries (the strain-gauge reading, eq. (2) plus the hysteresis term); it acts
on the tip along +q, and its reaction on the motor is ``-tau_s`` (eq. (1),
``J_m theta'' = tau_m - tau_s``). From the balance, ``tau_s = f_c - tau_p`` at every instant:
Proposition 1 (the deflection measures the interaction torque) holds exactly, not only in steady
state -- ``tau_s = tau_e`` against the surface, ``tau_s = -tau_p`` under a free perturbation.

Ports::

                          +-------------------+
    angle               ->|                   |-> link_torque           [N m]   tau_s (on the tip; -tau_s on the motor)
    angular_velocity    ->|                   |-> environment_torque    [N m]   f_c >= 0, the surface's force sensor (tau_e)
    surface_angle       ->| SeriesElasticLink |-> tip_angle             [rad]   q, state
    perturbation_torque ->|                   |-> tip_angular_velocity  [rad/s] q'
                          |                   |-> in_contact            [-]     1.0 while f_c > 0 else 0.0
                          |                   |-> stored_energy         [J]     k (theta - q)^2/2 + h pen^2/2
                          |                   |-> loss_power            [W]     d_l (w - q')^2 + contact loss
                          +-------------------+

``angle`` is ``theta`` and ``angular_velocity`` its rate ``w`` (from the motor inertia's state);
``surface_angle`` is ignored when ``contact is None`` (free link). Only ``tip_angle`` is free of
direct feedthrough. Power balance, for a stationary surface::

    tau_s w + tau_p q' = d/dt(stored_energy) + loss_power

with the contact loss of :func:`~drake_actuators.mechanical.contact.contact_law` (``c q'^2`` while
pushing, ``-h pen q'`` while penetrated but released).

Idealisations: small deflections (linear cantilever, eq. (5)), massless link (``J_l << J_m``),
viscous internal damping instead of hysteresis, one bending mode, no gravity.
"""

from __future__ import annotations

import sys
from typing import Optional

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, state_outputs, vector_inputs
from drake_actuators.mechanical.contact import ContactParams
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import maximum, where

__all__ = ["HollowTubeLinkParams", "SeriesElasticLinkParams", "SeriesElasticLink",
           "SeriesElasticLink_"]

_MODULE_DOC = __doc__


@parameters
class HollowTubeLinkParams(Params):
    """A hollow circular tube used as a cantilever link (Section II, eqs. (5)-(6); Section IV)."""

    outer_diameter: float = param("m", "> 0", "D.")
    inner_diameter: float = param("m", "[0, outer_diameter)", "d (0: a solid rod).")
    length: float = param("m", "> 0", "L.")
    youngs_modulus: float = param("Pa", "> 0", "E.")
    density: Optional[float] = param("kg/m^3", "> 0", "rho, optional: needed only for :attr:`mass` "
                                     "and :attr:`link_inertia`.", default=None)

    @property
    def outer_radius(self) -> float:
        """R = D/2 [m]."""
        return 0.5 * self.outer_diameter

    @property
    def inner_radius(self) -> float:
        """r = d/2 [m]."""
        return 0.5 * self.inner_diameter

    @property
    def area_moment_of_inertia(self) -> float:
        """I = pi (R^4 - r^4)/4 [m^4] (Section IV; = pi (D^4 - d^4)/64)."""
        return np.pi * (self.outer_radius ** 4 - self.inner_radius ** 4) / 4.0

    @property
    def bending_stiffness(self) -> float:
        """E I [N m^2]."""
        return self.youngs_modulus * self.area_moment_of_inertia

    @property
    def equivalent_torsional_stiffness(self) -> float:
        """k_eq = 3 E I / L [N m/rad] (eq. (6))."""
        return 3.0 * self.bending_stiffness / self.length

    def tip_deflection(self, force):
        """dx = -L^3 F / (3 E I) [m] of the tip under a perpendicular tip force F [N] (eq. (5))."""
        return -self.length ** 3 * force / (3.0 * self.bending_stiffness)

    @property
    def cross_section_area(self) -> float:
        """pi (R^2 - r^2) [m^2]."""
        return np.pi * (self.outer_radius ** 2 - self.inner_radius ** 2)

    def _need_density(self, what):
        if self.density is None:
            raise ValueError(f"HollowTubeLinkParams.density = None is not allowed for {what}: "
                             "must be a value > 0 [kg/m^3]")
        return self.density

    @property
    def mass(self) -> float:
        """rho A L [kg] (requires ``density``)."""
        return self._need_density("mass") * self.cross_section_area * self.length

    @property
    def link_inertia(self) -> float:
        """m L^2/3 [kg m^2]: uniform slender tube about its root (requires ``density``)."""
        self._need_density("link_inertia")
        return self.mass * self.length ** 2 / 3.0


@parameters
class SeriesElasticLinkParams(Params):
    """Parameters of :class:`SeriesElasticLink`."""

    stiffness: float = param("N m/rad", "> 0", "k: equivalent torsional stiffness k_eq, eq. (6).")
    link_damping: float = param("N m s/rad", "> 0", "d_l: internal (hysteresis) damping, viscous.")
    contact: Optional[ContactParams] = param("", None, "The surface at the tip (h [N m/rad], c "
                                             "[N m s/rad]); None: a free link (the "
                                             "``surface_angle`` input is then ignored).",
                                             default=None)


@component("SeriesElasticLink_", scope=sys.modules[__name__], params=SeriesElasticLinkParams)
def SeriesElasticLink_(T):
    class Impl(LeafSystem_[T]):

        def _construct(self, params: SeriesElasticLinkParams, converter=None):
            self.DeclareContinuousState(1)  # [tip angle q]
            self._th, self._w, self._qw, self._tp = vector_inputs(
                self, ["angle", "angular_velocity", "surface_angle", "perturbation_torque"])
            law_outputs(self, self.solve, ["link_torque", "environment_torque"], depends=None)
            state_outputs(self, ["tip_angle"])
            law_outputs(self, self.solve, ["tip_angular_velocity", "in_contact", "stored_energy",
                                           "loss_power"], depends=None)

        def _q(self, context):
            return context.get_continuous_state_vector().GetAtIndex(0)

        def solve(self, context) -> dict:
            """Solve the massless tip balance; returns every output quantity (see module doc)."""
            p = self.params
            k, dl = p.stiffness, p.link_damping
            q = self._q(context)
            th = self._th.Eval(context)[0]
            w = self._w.Eval(context)[0]
            tp = self._tp.Eval(context)[0]
            zero = 0.0 * q
            e = th - q
            push = k * e + tp                       # elastic + perturbation torque on the tip
            qd_free = w + push / dl
            if p.contact is None:
                qd, f, flag, e_c, loss_c = qd_free, zero, zero, zero, zero
            else:
                h, c = p.contact.stiffness, p.contact.damping
                pen_raw = q - self._qw.Eval(context)[0]
                qd_con = (push + dl * w - h * pen_raw) / (dl + c)
                f_con = h * pen_raw + c * qd_con
                touching = pen_raw > 0
                qd = where(touching, where(f_con > 0, qd_con, qd_free), qd_free)
                f = where(touching, where(f_con > 0, f_con, zero), zero)
                flag = where(touching, where(f_con > 0, 1.0 + zero, zero), zero)
                # while penetrated but released, the stateless surface's h pen^2/2 is dissipated
                loss_c = where(touching, where(f_con > 0, c * qd * qd, -h * pen_raw * qd), zero)
                pen = maximum(pen_raw, zero)
                e_c = 0.5 * h * pen * pen
            dv = w - qd
            return dict(link_torque=k * e + dl * dv, environment_torque=f, tip_angle=q,
                        tip_angular_velocity=qd, in_contact=flag,
                        stored_energy=0.5 * k * e * e + e_c, loss_power=dl * dv * dv + loss_c)

        def DoCalcTimeDerivatives(self, context, derivatives):
            derivatives.get_mutable_vector().SetAtIndex(0, self.solve(context)["tip_angular_velocity"])

    Impl.__doc__ = _MODULE_DOC
    return Impl


SeriesElasticLink = SeriesElasticLink_[None]
