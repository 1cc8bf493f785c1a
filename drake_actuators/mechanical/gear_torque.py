"""Static torque laws of the harmonic drive: the gear with its output locked, and the gear on a
joint whose inertia (rotor included) another system integrates.

Both are eq. (5) of Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched
Parallel Elastic Actuator", Actuators (2019), DOI 10.3390/act8040067, Section 3.1, without its
inertia terms, solved for ``tau_out`` by
:func:`~drake_actuators.mechanical.harmonic_drive.solve_output_torque` (the efficiency map
``f(w_m, tau_out)`` of eqs. (2)-(4), the forward / back-driven branches and the clamp as in
:mod:`drake_actuators.mechanical.harmonic_drive`)::

    LockedGearTorque:  w_m = 0,          T = r_g tau_m                 tau_out = T f(0, tau_out)
    GearJointTorque:   w_m = r_g w,      T = r_g (tau_m - d w_m)
                       tau_out = T f(w_m, tau_out)     if T w_m >= 0   (motor drives)
                       T = tau_out f(w_m, tau_out)     if T w_m <  0   (load drives)
                       joint_torque = tau_out + load_torque

``LockedGearTorque`` is the gear of a locked-output test (no motion: no inertial or damping
torque, the forward branch). ``GearJointTorque`` is the gear when the rotor and gearbox inertias
are already part of the joint's inertia -- a MultibodyPlant joint actuator with rotor inertia
``J_m + J_g / r_g^2`` and gear ratio ``r_g`` -- so the efficiency acts on the electromagnetic
torque only: identical to :class:`~drake_actuators.mechanical.harmonic_drive.GearedDrive` when
``f = 1``; with the Table 3 map GearedDrive also weighs the rotor's inertial torque
``r_g^2 J_m a`` by ``f``.

Sign convention: ``motor_torque`` is the electromagnetic torque ``C_tau i`` on the rotor,
positive in the sense that turns the load towards positive angle; ``joint_torque`` and
``output_torque`` act on the joint, positive towards positive angle; ``load_torque`` is the other
external torque on the joint (spring, end stops), same sign.

Ports (the Drake ``@system`` blocks)::

                  +------------------+
    motor_torque ->| LockedGearTorque |-> joint_torque [N m]  tau_out
                  +------------------+

                      +-----------------+
    motor_torque     ->|                 |-> joint_torque           [N m]   tau_out + load_torque
    load_torque      ->|                 |-> output_torque          [N m]   tau_out
    angle            ->| GearJointTorque |-> motor_angular_velocity [rad/s] w_m = r_g w
    angular_velocity ->|                 |-> mechanical_power_in    [W]     tau_m w_m
                      |                 |-> efficiency             [-]     f(w_m, tau_out)
                      +-----------------+

inputs ``motor_torque`` [N m], ``load_torque`` [N m], ``angle`` [rad] (declared so that the
system drives a joint through :func:`diagrams.multibody.add_joint_actuators`'s ports; unused),
``angular_velocity`` [rad/s] (joint side). No state. Direct feedthrough: ``LockedGearTorque``
from ``motor_torque`` (declared); ``GearJointTorque`` declares none of its own (Python's
default: any output may depend on any input), Drake's symbolic analysis finds that its law
depends on ``motor_torque``, ``load_torque`` (the joint torque only) and ``angular_velocity``.
No algebraic loop forms: a joint's angle and velocity are state outputs of the plant. (Asking ``HasDirectFeedthrough`` of ``GearJointTorque`` alone starts Drake's
symbolic sparsity analysis; on symbolic variables the solve is an opaque function of its
inputs, see :mod:`~drake_actuators.mechanical.harmonic_drive`, "Expression form", so that it
takes 0.03 s for every pair -- with the unrolled Newton tree it took more than 5 minutes, and
each Build of the locked CPEA diagram ~3 s.)

Idealisations: rigid gear (no flexspline compliance), no backlash, no Coulomb friction beyond the
efficiency map; the fixed Newton iteration count of ``solve_output_torque``.
"""

from __future__ import annotations

import sys

from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import component, law_outputs, vector_inputs
from drake_actuators.mechanical.harmonic_drive import (HarmonicDriveParams, efficiency,
                                                       solve_output_torque)

__all__ = ["LockedGearTorque", "LockedGearTorque_", "GearJointTorque", "GearJointTorque_"]


@component("LockedGearTorque_", scope=sys.modules[__name__], params=HarmonicDriveParams)
def LockedGearTorque_(T):
    class Impl(LeafSystem_[T]):
        """Joint torque of the harmonic drive with its output locked: eq. (5) at ``w_m = 0``
        (see the module docstring). ``LockedGearTorque(params)``, ``params`` a
        :class:`~drake_actuators.mechanical.harmonic_drive.HarmonicDriveParams`."""

        def _construct(self, params: HarmonicDriveParams, converter=None):
            self._tm = self.DeclareVectorInputPort("motor_torque", 1)
            self.DeclareVectorOutputPort("joint_torque", 1, self._calc,
                                         prerequisites_of_calc={self._tm.ticket()})

        def _calc(self, context, out):
            tm = self._tm.Eval(context)[0]
            out.SetAtIndex(0, solve_output_torque(self.params, self.params.ratio * tm, 0.0 * tm))

    return Impl


LockedGearTorque = LockedGearTorque_[None]


@component("GearJointTorque_", scope=sys.modules[__name__], params=HarmonicDriveParams)
def GearJointTorque_(T):
    class Impl(LeafSystem_[T]):
        """Harmonic-drive output torque on a joint whose inertia includes the reflected rotor
        (see the module docstring). ``GearJointTorque(params)``, ``params`` a
        :class:`~drake_actuators.mechanical.harmonic_drive.HarmonicDriveParams`."""

        def _construct(self, params: HarmonicDriveParams, converter=None):
            self._tm, self._tl, self._q, self._w = vector_inputs(
                self, ["motor_torque", "load_torque", "angle", "angular_velocity"])
            law_outputs(self, self._law, ["joint_torque", "output_torque", "motor_angular_velocity",
                                          "mechanical_power_in", "efficiency"], depends=None)

        def _law(self, context):
            p = self.params
            w = self._w.Eval(context)[0]
            tm = self._tm.Eval(context)[0]
            wm = p.ratio * w
            Tg = p.ratio * (tm - p.motor_damping * wm)
            tau = solve_output_torque(p, Tg, wm)
            return dict(joint_torque=tau + self._tl.Eval(context)[0], output_torque=tau,
                        motor_angular_velocity=wm, mechanical_power_in=tm * wm,
                        efficiency=efficiency(p, wm, tau))

    return Impl


GearJointTorque = GearJointTorque_[None]
