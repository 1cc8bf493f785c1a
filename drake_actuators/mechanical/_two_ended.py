"""Domain-generic partial models shared by the translational and the rotational elements.

Modelica's ``PartialCompliant`` idea: a linear compliance (spring-damper between two flanges) and a
lumped inertia on a ground spring-damper are the same equations in every mechanical domain; only
the port names, parameter field names and units differ. The two factories here write each model
once and are instantiated per domain:

* :func:`define_spring_damper` -- ``SpringDamper`` (position/velocity/force) and
  ``TorsionalSpringDamper`` (angle/angular_velocity/torque)::

      e = k (s_b - s_a - s0) + c (v_b - v_a)      acts on flange a, -e on flange b

* :func:`define_inertia` -- ``Mass`` and ``RotaryInertia``::

      M v' = effort - kg (s - s0) - cg v,   s' = v

Each factory returns a ``TemplateSystem`` (scalar-generic: float, AutoDiffXd, Expression) made
with :func:`drake_actuators.kernel.component`.
This module is private: the public classes live in ``spring_damper.py`` and ``rotary.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import (component, continuous_state, law_outputs, state_outputs,
                                    vector_inputs)

__all__ = ["Domain", "TRANSLATIONAL", "ROTATIONAL", "define_spring_damper", "define_inertia"]


@dataclass(frozen=True)
class Domain:
    """Port names of one mechanical domain (one quantity per port, SI units)."""

    position: str      # "position" [m] or "angle" [rad]
    velocity: str      # "velocity" [m/s] or "angular_velocity" [rad/s]
    effort: str        # "force" [N] or "torque" [N m]


TRANSLATIONAL = Domain("position", "velocity", "force")
ROTATIONAL = Domain("angle", "angular_velocity", "torque")


def define_spring_damper(name: str, params_type: type, domain: Domain, scope, doc=None):
    """Define a two-ended linear spring-damper ``TemplateSystem`` named ``name``.

    ``params_type`` must have the fields ``stiffness``, ``damping`` and ``free_offset``.
    Inputs, in order: ``{position}_a``, ``{velocity}_a``, ``{position}_b``, ``{velocity}_b``.
    Outputs, in order: ``{effort}`` (on a), ``{effort}_b`` (on b), ``deflection``,
    ``stored_energy``, ``loss_power`` -- all with direct feedthrough (no state).
    ``scope`` is the module the template belongs to (``sys.modules[__name__]`` of the caller);
    ``doc`` the class docstring of the instantiations (default: that module's docstring).
    """
    d = domain

    @component(name, scope=scope, params=params_type)
    def template(T):
        class Impl(LeafSystem_[T]):

            def _construct(self, params, converter=None):
                self._xa, self._va, self._xb, self._vb = vector_inputs(
                    self, [f"{d.position}_a", f"{d.velocity}_a", f"{d.position}_b",
                           f"{d.velocity}_b"])
                law_outputs(self, self._law, [d.effort, f"{d.effort}_b", "deflection",
                                              "stored_energy", "loss_power"], depends=None)

            def _rel(self, context):
                dx = self._xb.Eval(context)[0] - self._xa.Eval(context)[0] - self.params.free_offset
                dv = self._vb.Eval(context)[0] - self._va.Eval(context)[0]
                return dx, dv

            def tension(self, context):
                """k (s_b - s_a - s0) + c (v_b - v_a): the force/torque acting on flange a."""
                return self._law(context)[d.effort]

            def _law(self, context):
                p = self.params
                dx, dv = self._rel(context)
                e = p.stiffness * dx + p.damping * dv
                return {d.effort: e, f"{d.effort}_b": -e, "deflection": dx,
                        "stored_energy": 0.5 * p.stiffness * dx * dx,
                        "loss_power": p.damping * dv * dv}

        Impl.__doc__ = doc if doc is not None else getattr(scope, "__doc__", None)
        return Impl

    return template


def define_inertia(name: str, params_type: type, domain: Domain, scope, *, inertia_field: str,
                   damping_field: str, stiffness_field: str, offset_field: str,
                   ground_output: Optional[str] = None, doc=None):
    """Define a lumped inertia on a ground spring-damper ``TemplateSystem`` named ``name``.

    ``M v' = effort - kg (s - s0) - cg v`` with ``M, cg, kg, s0`` read from ``params`` fields
    ``inertia_field``, ``damping_field``, ``stiffness_field``, ``offset_field``.
    State ``[s, v]``. Input: ``{effort}``. Outputs, in order: ``{position}``, ``{velocity}``,
    then ``ground_output`` (``kg (s - s0) + cg v``, only if a name is given), ``stored_energy``
    (``M v^2/2 + kg (s - s0)^2/2``), ``loss_power`` (``cg v^2``); all depend on state only.
    """
    d = domain

    @component(name, scope=scope, params=params_type)
    def template(T):
        class Impl(LeafSystem_[T]):

            def _construct(self, params, converter=None):
                self._M = getattr(params, inertia_field)
                self._cg = getattr(params, damping_field)
                self._kg = getattr(params, stiffness_field)
                self._s0 = getattr(params, offset_field)
                self.DeclareContinuousState(2)  # [position, velocity]
                self._effort = self.DeclareVectorInputPort(d.effort, 1)
                state_outputs(self, [d.position, d.velocity])
                law_outputs(self, self._law, ([] if ground_output is None else [ground_output])
                            + ["stored_energy", "loss_power"])

            def _x(self, context):
                return continuous_state(context)

            def ground_force(self, context):
                """kg (s - s0) + cg v: the force/torque the body pushes into ground."""
                x, v = self._x(context)
                return self._kg * (x - self._s0) + self._cg * v

            def DoCalcTimeDerivatives(self, context, derivatives):
                _, v = self._x(context)
                f = self._effort.Eval(context)[0]
                out = derivatives.get_mutable_vector()
                out.SetAtIndex(0, v)
                out.SetAtIndex(1, (f - self.ground_force(context)) / self._M)

            def _law(self, context):
                x, v = self._x(context)
                dx = x - self._s0
                out = {"stored_energy": 0.5 * self._M * v * v + 0.5 * self._kg * dx * dx,
                       "loss_power": self._cg * v * v}
                if ground_output is not None:
                    out[ground_output] = self._kg * dx + self._cg * v
                return out

        Impl.__doc__ = doc if doc is not None else getattr(scope, "__doc__", None)
        return Impl

    return template
