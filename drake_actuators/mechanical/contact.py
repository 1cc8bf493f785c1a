"""Unilateral rotary contact with a stiff surface (a spring-damper that only pushes).

The environment of Calanca et al., "Introducing Series Elastic Links for Affordable
Torque-Controlled Robots", IEEE Robotics and Automation Letters (Appendix, Fig. 8: the environment
is a spring of stiffness ``h``; Experiments 1-2: a stiff surface / metal surface hit by the link),
with a viscous term. The surface sits at ``q_w`` (``surface_angle``); the body at ``q``
(``angle``, angular velocity ``w``) penetrates it when ``q > q_w``::

    pen = q - q_w
    f   = h pen + c w    if pen > 0 and h pen + c w > 0      (the surface pushes: "in contact")
        = 0              otherwise                          (no pulling, no force when apart)

``f >= 0`` is the torque the surface applies against the body's +q motion: ``torque = -f`` acts
on the body, ``environment_torque = +f`` is what a force sensor mounted on the environment reads
(the paper's ``tau_e``). A plain linear spring-damper (not Hunt-Crossley): the damper term makes
the force jump by ``c w`` at first touch, and the contact releases (``f = 0``) as soon as
``h pen + c w`` would turn negative, i.e. when the body withdraws faster than the surface recovers.

Ports::

                       +---------------+
    angle            ->|               |-> torque              [N m]  -f, on the body
    angular_velocity ->| RotaryContact |-> environment_torque  [N m]  +f, on the surface (tau_e)
    surface_angle    ->|               |-> penetration         [rad]  max(q - q_w, 0)
                       |               |-> in_contact          [-]    1.0 while f > 0 else 0.0
                       |               |-> stored_energy       [J]    h pen^2/2  (pen > 0)
                       |               |-> loss_power          [W]    see below
                       +---------------+

Energy bookkeeping (exact power balance ``f w = d/dt(stored_energy) + loss_power`` for a fixed
surface): ``loss_power = c w^2`` while pushing; while ``pen > 0`` but released (``h pen + c w <= 0``,
which implies ``w < 0``) the elastic energy ``h pen^2/2`` is counted as dissipated at the rate
``-h pen w >= 0`` (the stateless surface cannot hold it); ``0`` when apart.

No state; every output has direct feedthrough. Idealisations: massless surface, stationary (the
surface velocity is not an input: ``surface_angle`` may be moved, but the damper acts on the body's
absolute velocity ``w``), linear in penetration.
"""

from __future__ import annotations

import sys
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, vector_inputs
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import maximum, where

_MODULE_DOC = __doc__

__all__ = ["ContactParams", "RotaryContact", "RotaryContact_", "contact_law", "stops_law"]


@parameters
class ContactParams(Params):
    """Parameters of :class:`RotaryContact` (and of the tip contact of ``SeriesElasticLink``)."""

    stiffness: float = param("N m/rad", "> 0", "h: environment stiffness (Fig. 8 of the paper).")
    damping: float = param("N m s/rad", ">= 0", "c.", default=0.0)


def contact_law(params: ContactParams, raw_penetration, velocity):
    """The unilateral spring-damper law, scalar-generic.

    Parameters
    ----------
    params : ContactParams
    raw_penetration : scalar
        ``q - q_w`` [rad] (positive: penetrating).
    velocity : scalar
        ``q'`` [rad/s] of the body.

    Returns
    -------
    dict with ``force`` (f >= 0 [N m], against +q), ``in_contact`` (1.0/0.0, f > 0),
    ``penetration`` (max(pen, 0) [rad]), ``stored_energy`` [J] and ``loss_power`` [W]
    (see the module docstring).
    """
    h, c = params.stiffness, params.damping
    pen_raw, w = raw_penetration, velocity
    zero = 0.0 * pen_raw
    f_raw = h * pen_raw + c * w
    touching = pen_raw > 0
    force = where(touching, where(f_raw > 0, f_raw, zero), zero)
    flag = where(touching, where(f_raw > 0, 1.0 + zero, zero), zero)
    loss = where(touching, where(f_raw > 0, c * w * w, -h * pen_raw * w), zero)
    pen = maximum(pen_raw, zero)
    return dict(force=force, in_contact=flag, penetration=pen,
                stored_energy=0.5 * h * pen * pen, loss_power=loss)


def stops_law(params: ContactParams, lower, upper, position, velocity):
    """Two :func:`contact_law` stops, at ``lower`` and ``upper`` of ``position``, scalar-generic.

    Returns
    -------
    dict with ``force`` (the lower stop's minus the upper's, along +position), ``in_contact``
    (the number of stops touching), ``stored_energy`` [J] and ``loss_power`` [W] (both stops').
    """
    lo = contact_law(params, lower - position, -velocity)
    up = contact_law(params, position - upper, velocity)
    return dict(force=lo["force"] - up["force"], in_contact=lo["in_contact"] + up["in_contact"],
                stored_energy=lo["stored_energy"] + up["stored_energy"],
                loss_power=lo["loss_power"] + up["loss_power"])


@component("RotaryContact_", scope=sys.modules[__name__], params=ContactParams)
def RotaryContact_(T):
    class Impl(LeafSystem_[T]):
        def _construct(self, params: ContactParams, converter=None):
            self._q, self._w, self._qw = vector_inputs(
                self, ["angle", "angular_velocity", "surface_angle"])
            law_outputs(self, self._outputs, ["torque", "environment_torque", "penetration",
                                              "in_contact", "stored_energy", "loss_power"],
                        depends=None)

        def law(self, context):
            """:func:`contact_law` at the current inputs."""
            q = self._q.Eval(context)[0]
            return contact_law(self.params, q - self._qw.Eval(context)[0], self._w.Eval(context)[0])

        def _outputs(self, context):
            r = self.law(context)
            return dict(r, torque=-r["force"], environment_torque=r["force"])

    Impl.__doc__ = _MODULE_DOC
    return Impl


RotaryContact = RotaryContact_[None]
