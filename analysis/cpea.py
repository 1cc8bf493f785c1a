"""Linear analysis of the clutched parallel elastic actuator's cascade (diagrams.cpea):
the open and closed speed and position loops, linearized from the diagram itself.

Paper: Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator", Actuators
(2019) (the cascade of Fig. 6). It lives here, not in :mod:`diagrams.cpea`, because it uses the
analysis layer (linearize, margins): imports point down, ``analysis -> diagrams``.
"""

from __future__ import annotations

import control

from analysis.frequency import margins
from analysis.linearization import linearize
from diagrams.cpea import CPEAParams, build_cpea, rest_point

__all__ = ["loop_transfer_functions"]


def loop_transfer_functions(config: str = "rigid", *, params: CPEAParams, angle: float = None):
    """Linearized open loops of the cascade (python-control), at rest at ``angle``.

    Returns a dict with ``plant_speed`` (current_command -> motor speed, the drive's current
    loop closed), ``speed_loop`` (the PI speed controller times it: the speed open loop),
    ``speed_closed`` (motor-speed reference -> motor speed), ``position_loop`` (open position
    loop with the speed loop closed: kp_pos r_g x speed_closed x (1/(r_g s))) and
    ``position_closed`` (angle_reference -> angle of the continuous diagram), ``margins_speed``
    and ``margins_position`` (gain margin [-], phase margin [deg], crossovers [Hz]).

    ``params`` (keyword-only, required): the paper's set is
    :data:`diagrams.cases.penzlin_2019.PENZLIN_2019_CPEA`. The operating point is the equilibrium
    at ``angle`` [rad] (default: the spring's fixed equilibrium for ``engaged``, the same for the
    others so they compare at one point) with the holding current.
    """
    phi0 = params.spring.fixed_equilibrium if angle is None else angle
    g = params.gains
    r = params.gear.ratio
    d_ol = build_cpea(config, "open_loop", params=params, end_stops=False,
                      open_loop_form="continuous")
    at = rest_point(d_ol, params, config, phi0)
    P = linearize(d_ol, "current_command", ["motor_angular_velocity", "angle"], at=at,
                  equilibrium="taylor")
    Pw = control.ss(P.A, P.B, P.C[0:1, :], P.D[0:1, :])
    Pq = control.ss(P.A, P.B, P.C[1:2, :], P.D[1:2, :])
    Cw = control.tf([g.kp_speed, g.ki_speed], [1.0, 0.0])
    Lw = control.minreal(Cw * control.tf(Pw), verbose=False)
    # position open loop with the speed loop closed: i = Cw (w_ref - w_m), w_m = Pw i,
    # angle = Pq i  ->  angle / w_ref = Cw Pq / (1 + Cw Pw), and w_ref = r kp_pos (phi_cmd - phi)
    Gq = control.minreal(Cw * control.tf(Pq) / (1 + Cw * control.tf(Pw)), verbose=False)
    Lq = control.minreal(r * g.kp_position * Gq, verbose=False)
    return dict(plant_speed=Pw, speed_loop=Lw, position_loop=Lq,
                speed_closed=control.feedback(Lw, 1), position_closed=control.feedback(Lq, 1),
                margins_speed=margins(Lw), margins_position=margins(Lq), operating_point=at)
