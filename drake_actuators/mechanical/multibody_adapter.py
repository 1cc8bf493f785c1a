"""A point of a MultibodyPlant body seen by a 1-D contact model (position, velocity in; force out).

A contact model of the library (a head, a covering, a surface: e.g.
:class:`~drake_actuators.human.head.ConstrainedHead`) takes the position of the robot's surface
along one direction and returns the force on the robot along that direction. This adapter makes a
plant body look like that. For the point P fixed in body B (``point_B`` = p_BoP_B, in B's frame)
and the unit world direction ``n = direction_W / |direction_W|``::

    position = n . p_WP,              p_WP = X_WB p_BoP_B
    velocity = n . v_WP,              v_WP = v_WBo + w_WB x (R_WB p_BoP_B)
    F_Bq_W   = [0 (torque), f n (force)]   applied at P (p_BoBq_B = p_BoP_B)

So a head against an arm built from URDF sees exactly the end-effector coordinate the plant
computes, and pushes back through the plant's dynamics (the torque about a joint is the exact
``r x F``, not a small-angle approximation). The kinematics are those of the arm-collision study
of "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A Comparison Study"
(Sec. 6.1: the head acts on the end effector at L_1 along the world x axis), here for any body
and direction.

Sign convention: ``position`` and ``velocity`` grow when P moves along ``+n``; ``force`` ``f`` is
the force *on the robot* along ``+n`` (a head on the ``-n`` side of P, which the robot
approaches moving towards ``-n``, pushes it back with ``f > 0``: the convention of
:mod:`drake_actuators.human.head`), applied to the body as the world-frame spatial force ``f n``
at P.

Ports (the Drake ``@system`` block)::

                              +---------------------+
    body_poses              ->|                     |-> position      [m]   n . p_WP
    body_spatial_velocities ->| PointContactAdapter |-> velocity      [m/s] n . v_WP
    force                   ->|                     |-> spatial_force (abstract) f n at P
                              +---------------------+

inputs ``body_poses`` and ``body_spatial_velocities`` (abstract: the plant's
``get_body_poses_output_port()``, ``get_body_spatial_velocities_output_port()``), ``force``
[N]; output ``spatial_force``: a list of one ``ExternallyAppliedSpatialForce`` for the plant's
``get_applied_spatial_force_input_port()``. No state. Declared dependencies (direct
feedthrough): ``position`` from ``body_poses`` only, ``velocity`` from ``body_poses`` and
``body_spatial_velocities``, ``spatial_force`` from ``force`` only -- the plant's poses do not
feed through from its applied force, so position / velocity -> contact model -> force -> plant
is no algebraic loop.

Construction: ``PointContactAdapter(body_index, point_B, direction_W)``; ``point_B`` [m] and
``direction_W`` [-] finite 3-vectors, ``direction_W`` non-zero (normalised here). Converts to
AutoDiffXd and Expression with the plant.

Idealisations: one point and one fixed world direction (no tangential force, no moving normal:
the contact model's 1-D law is projected on ``n`` as the plant moves); the body index is not
checked against the plant (:func:`diagrams.multibody.add_point_contact` looks it up by name).
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform_
from pydrake.multibody.math import SpatialForce_, SpatialVelocity_
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component

__all__ = ["PointContactAdapter", "PointContactAdapter_"]


@component("PointContactAdapter_", scope=sys.modules[__name__])
def PointContactAdapter_(T):
    class Impl(LeafSystem_[T]):
        """A point of a MultibodyPlant body seen by a 1-D contact model: ``position``,
        ``velocity`` of P along ``n`` out, the contact ``force`` [N] back as the plant's applied
        spatial force ``f n`` at P (see the module docstring)."""

        def _construct(self, body_index, point_B, direction_W, converter=None):
            d = np.asarray(direction_W, dtype=float).ravel()
            pb = np.asarray(point_B, dtype=float).ravel()
            if d.size != 3 or pb.size != 3 or not np.all(np.isfinite(d)) \
                    or not np.all(np.isfinite(pb)):
                raise ValueError(f"point_B = {point_B!r} and direction_W = {direction_W!r} must "
                                 "be finite 3-vectors")
            nrm = float(np.linalg.norm(d))
            if nrm == 0:
                raise ValueError("direction_W = [0, 0, 0] is not allowed: it needs a direction")
            self._body, self._p, self._n = body_index, pb, d / nrm
            self._poses = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform_[T]()]))
            self._vels = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([SpatialVelocity_[T]()]))
            self._force = self.DeclareVectorInputPort("force", 1)
            poses_t = self.input_port_ticket(self._poses.get_index())
            vels_t = self.input_port_ticket(self._vels.get_index())
            force_t = self.input_port_ticket(self._force.get_index())
            # declared dependencies: the plant's poses do not feed through from its applied force,
            # so position/velocity -> head -> force -> spatial_force -> plant is no algebraic loop
            self.DeclareVectorOutputPort("position", 1, self._calc_position,
                                         prerequisites_of_calc={poses_t})
            self.DeclareVectorOutputPort("velocity", 1, self._calc_velocity,
                                         prerequisites_of_calc={poses_t, vels_t})
            self.DeclareAbstractOutputPort(
                "spatial_force", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[T]()]),
                self._calc_force, prerequisites_of_calc={force_t})

        def _pose(self, context):
            return self._poses.Eval(context)[int(self._body)]

        def _calc_position(self, context, output):
            p_WP = self._pose(context).multiply(self._p)
            output.SetAtIndex(0, self._n.dot(p_WP))

        def _calc_velocity(self, context, output):
            X = self._pose(context)
            V = self._vels.Eval(context)[int(self._body)]
            p_BoP_W = X.rotation().multiply(self._p)
            v_WP = V.Shift(p_BoP_W).translational()
            output.SetAtIndex(0, self._n.dot(v_WP))

        def _calc_force(self, context, output):
            f = self._force.Eval(context)[0]
            F = ExternallyAppliedSpatialForce_[T]()
            F.body_index = self._body
            F.p_BoBq_B = self._p
            F.F_Bq_W = SpatialForce_[T](np.zeros(3), self._n * f)
            output.set_value([F])

    return Impl


PointContactAdapter = PointContactAdapter_[None]
