"""Current-controlled motor drive: PI current loop on the R-L armature, with limits.

The innermost loop of the cascaded control of Penzlin et al., "Design and Analysis of a Clutched
Parallel Elastic Actuator", Actuators (2019), Section 3.2: a PI current controller running on
the motor drive (a Maxon ESCON 50/8 at 53.6 kHz) around the armature of the EC90 flat motor,
whose constants are in Table 3. Section 3.1 of the paper models the motor as an ideal current
controlled torque source ``tau = C_tau i_m``; this component resolves that idealisation into the
drive's current loop (continuous form: the 53.6 kHz sampling is far above the loop bandwidth)::

    i_ref = clamp(current_command, -I_max, I_max)                   command limit
    e     = i_ref - i
    v_pi  = kp e + ki z                                             PI law
    v     = clamp(v_pi, -V_s, V_s)                                  supply (bridge) saturation
    dz/dt = 0  if (v_pi > V_s and e > 0) or (v_pi < -V_s and e < 0),  e otherwise   (anti-windup)
    L di/dt = v - R i - w / C_omega                                 armature (inductance)

``w`` is the motor angular velocity (input), ``1/C_omega`` the back-EMF constant [V s/rad]
(Table 3 gives the *speed* constant C_omega = 7.35 rad/(V s)). The anti-windup is conditional
integration: the integral is frozen while the output is saturated in the direction the error
pushes it, so it recovers immediately when the saturation ends.

Gain design (:meth:`CurrentDriveParams.designed`): pole-zero cancellation. With
``C(s) = kp (s + ki/kp)/s`` and the armature ``P(s) = 1/(L s + R)`` (back-EMF as a disturbance),
``ki/kp = R/L`` cancels the electrical pole, the loop gain is ``kp/(L s)`` and the closed loop
``i/i_ref = 1/(1 + s L/kp)`` is first order with time constant ``tau = L/kp``; ``kp = 2 pi f_bw L``
gives the bandwidth ``f_bw``. A back-EMF step is rejected with the (uncancelled) electrical time
constant L/R, 1.27 ms for Table 3.

Ports (the Drake ``@system`` block)::

                       +------------------------+
    current_command  ->|                        |-> current           [A]   state
    angular_velocity ->| CurrentControlledDrive |-> torque            [N m] C_tau i, state only
                       |                        |-> voltage           [V]   v, feedthrough from
                       |                        |                           current_command
                       |                        |-> electrical_power  [W]   v i (from the supply)
                       |                        |-> loss_power        [W]   R i^2, state only
                       |                        |-> stored_energy     [J]   L i^2/2, state only
                       +------------------------+

State: ``[current i [A], PI integral z [A s]]`` (continuous). Inputs: ``current_command`` [A],
``angular_velocity`` [rad/s]. Power balance (exact, also while saturated)::

    v i = d/dt(L i^2/2) + R i^2 + (w / C_omega) i

The last term is the power converted by the back-EMF; the shaft receives ``C_tau i w``. Table 3
is consistent: 1/C_omega = 1/7.35 = 0.13605 V s/rad vs C_tau = 0.136 N m/A (0.04 % apart, the
rounding of the table), so the conversion is lossless to that precision.

Idealisations: the current *limit* acts on the reference (as a drive's current limit does); the
actual current is not clipped and can exceed it when the back-EMF exceeds the supply (the drive
cannot hold the command and ``v`` saturates). Continuous PI (no sampling, PWM or dead time), an
ideal bridge (no switching or conduction loss: ``v i`` is the power drawn from the supply), equal
per-phase constants of the brushless motor lumped into DC equivalents.
"""

from __future__ import annotations

import sys

import numpy as np
from pydrake.systems.framework import LeafSystem_

from drake_actuators.kernel import (component, continuous_state, law_outputs, state_outputs,
                                    vector_inputs)
from drake_actuators.params import param, parameters, Params
from drake_actuators.scalar import clamp, where

__all__ = ["CurrentDriveParams", "CurrentControlledDrive", "CurrentControlledDrive_"]


@parameters
class CurrentDriveParams(Params):
    """Parameters of :class:`CurrentControlledDrive`.

    Notes
    -----
    Use :meth:`designed` to set ``kp, ki`` from a closed-loop bandwidth.
    """

    torque_constant: float = param("N m/A", "> 0", "C_tau (torque output ``C_tau i``).")
    speed_constant: float = param("rad/(V s)", "> 0", "C_omega; the back-EMF is ``w / C_omega``.")
    resistance: float = param("Ohm", "> 0", "Armature resistance R.")
    inductance: float = param("H", "> 0", "Armature inductance L.")
    current_limit: float = param("A", "> 0", "I_max: the current command is clamped to "
                                 "``[-I_max, I_max]``.")
    supply_voltage: float = param("V", "> 0", "V_s: the PI output is clamped to ``[-V_s, V_s]``.")
    kp: float = param("V/A", "> 0", "Proportional gain.")
    ki: float = param("V/(A s)", ">= 0", "Integral gain.")

    @classmethod
    def designed(cls, torque_constant: float, speed_constant: float, resistance: float,
                 inductance: float, current_limit: float, supply_voltage: float,
                 bandwidth_hz: float) -> "CurrentDriveParams":
        """Parameters with the PI designed by pole-zero cancellation.

        ``kp = 2 pi f_bw L`` and ``ki = kp R / L = 2 pi f_bw R``: the PI zero cancels the
        electrical pole ``-R/L`` and the closed loop is ``1/(1 + s/(2 pi f_bw))``.

        Raises
        ------
        ValueError
            If ``bandwidth_hz`` is not finite and > 0 (or any other field is invalid).
        """
        try:
            ok = bool(np.isfinite(bandwidth_hz)) and bandwidth_hz > 0
        except TypeError:
            ok = False
        if not ok:
            raise ValueError(f"CurrentDriveParams.designed: bandwidth_hz = {bandwidth_hz!r} [Hz] "
                             f"is not allowed: must be finite and > 0")
        # ki = kp R/L written without the division, so an invalid L or R reaches the field
        # validation of __post_init__ (which names it) instead of dividing by zero
        kp = 2.0 * np.pi * bandwidth_hz * inductance
        ki = 2.0 * np.pi * bandwidth_hz * resistance
        return cls(torque_constant=torque_constant, speed_constant=speed_constant,
                   resistance=resistance, inductance=inductance, current_limit=current_limit,
                   supply_voltage=supply_voltage, kp=float(kp), ki=float(ki))

    @property
    def back_emf_constant(self) -> float:
        """1 / C_omega [V s/rad]."""
        return 1.0 / self.speed_constant

    @property
    def electrical_time_constant(self) -> float:
        """L / R [s] (the open-loop armature pole)."""
        return self.inductance / self.resistance

    @property
    def closed_loop_time_constant(self) -> float:
        """L / kp [s]: the closed-loop time constant when ``ki/kp = R/L`` (see :meth:`designed`)."""
        return self.inductance / self.kp

    @property
    def closed_loop_bandwidth_hz(self) -> float:
        """kp / (2 pi L) [Hz]: the closed-loop bandwidth when ``ki/kp = R/L``."""
        return self.kp / (2.0 * np.pi * self.inductance)


@component("CurrentControlledDrive_", scope=sys.modules[__name__], params=CurrentDriveParams)
def CurrentControlledDrive_(T):
    class Impl(LeafSystem_[T]):
        """PI current-controlled drive on an R-L armature; see the module docstring."""

        def _construct(self, params: CurrentDriveParams, converter=None):
            self.DeclareContinuousState(2)  # [current, PI integral]
            self._cmd, self._w = vector_inputs(self, ["current_command", "angular_velocity"])
            with_cmd = {self.all_state_ticket(), self._cmd.ticket()}
            state_outputs(self, ["current"])
            law_outputs(self, self._law, ["torque"])
            law_outputs(self, self._supply, ["voltage", "electrical_power"], depends=with_cmd)
            law_outputs(self, self._law, ["loss_power", "stored_energy"])

        def _x(self, context):
            return continuous_state(context)

        def _control(self, context):
            """``(v, v_pi, e)``: saturated voltage, unsaturated PI output, current error."""
            p = self.params
            i, z = self._x(context)
            cmd = self._cmd.Eval(context)[0]
            # bounds as T-typed values (0*x + c): scalar.clamp returns the bound itself when
            # saturated, and a bare float there gives an AutoDiffXd with an empty gradient, which
            # Drake's linearization cannot stack with the others (crash)
            i_ref = clamp(cmd, 0.0 * cmd - p.current_limit, 0.0 * cmd + p.current_limit)
            e = i_ref - i
            v_pi = p.kp * e + p.ki * z
            v = clamp(v_pi, 0.0 * v_pi - p.supply_voltage, 0.0 * v_pi + p.supply_voltage)
            return v, v_pi, e

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self.params
            i, _ = self._x(context)
            w = self._w.Eval(context)[0]
            v, v_pi, e = self._control(context)
            zero = 0.0 * e
            # conditional integration: freeze while saturated in the direction of the error
            dz = where(v_pi > p.supply_voltage, where(e > 0, zero, e),
                       where(v_pi < -p.supply_voltage, where(e < 0, zero, e), e))
            out = derivatives.get_mutable_vector()
            out.SetAtIndex(0, (v - p.resistance * i - w / p.speed_constant) / p.inductance)
            out.SetAtIndex(1, dz)

        def _law(self, context):
            """The outputs that depend on the state only: torque C_tau i, loss R i^2 and stored
            energy L i^2/2."""
            p = self.params
            i = self._x(context)[0]
            return {"torque": p.torque_constant * i, "loss_power": p.resistance * i * i,
                    "stored_energy": 0.5 * p.inductance * i * i}

        def _supply(self, context):
            """The outputs that read the command: voltage v and electrical power v i."""
            v = self._control(context)[0]
            return {"voltage": v, "electrical_power": v * self._x(context)[0]}

        def steady_state(self, current_command, angular_velocity=0.0):
            """Closed-form unsaturated equilibrium ``(current [A], integral [A s], voltage [V])``.

            With ``ki > 0`` the integral drives ``e`` to 0: ``i = clamp(i_cmd)``,
            ``v = R i + w / C_omega`` and ``z = v / ki``. Valid while ``|v| <= V_s``; raises
            ``ValueError`` otherwise (the drive then cannot hold the command) or if ``ki = 0``.
            """
            p = self.params
            if p.ki == 0:
                raise ValueError("steady_state: ki = 0 (P-only loop) has no integral equilibrium")
            i = float(np.clip(current_command, -p.current_limit, p.current_limit))
            v = p.resistance * i + angular_velocity / p.speed_constant
            if abs(v) > p.supply_voltage:
                raise ValueError(f"steady_state: the required voltage {v!r} [V] exceeds the supply "
                                 f"voltage {p.supply_voltage} [V]; the drive saturates")
            return i, v / p.ki, v

    return Impl


CurrentControlledDrive = CurrentControlledDrive_[None]
