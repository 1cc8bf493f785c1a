"""PREHydrA knee actuator on the pendulum test set-up: force control (Fig. 5), motion control
(Fig. 6) and the fixed-load plant (Fig. 10).

Paper: "Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait
Restoration Exoskeleton Technology" (Fig. 1 schematic, Sec. III design, Sec. IV control and
linearization, Sec. V set-up with Table II, Sec. VI results).

Signal flow (causality of the design card; every element is a LeafSystem)::

    u_v -> ServoDrive (PI velocity loop, M = 28.7 kg reflected) -> x_in, v_in
             ^ force = force_a (fluid) + seal friction (input cylinder)
    x_in, v_in, x_out, v_out -> HydrostaticTransmission -> p_in, p_out, force_a, force_b
    output piston Mass <- force_b + seal friction + ReturnElement + LinearEndStops + SEA force (on a)
    x_out, v_out -> SeriesSpringWithStops (a: rod, b: knee linkage) -> F_out = force_b (load cell)
    KneeLinkage: X(theta), r(theta) w  -> SEA b ;  r(theta) F_out -> Pendulum (gravity) -> theta, w

Controllers (``controller=``): ``"force"`` C_F on F_ref - F_out (input ``force_reference``),
``"motion"`` C_theta + FF cascaded around C_F (input ``angle_reference``), ``"open_loop"`` (input
``velocity_command``, the plant u_v -> F_out of Figs. 8 and 10). ``form="continuous"`` for
linearization, ``"sampled"`` for simulation (Tustin at ``params.sample_period``, ZOH).

Load side (``load=``): ``"pendulum"`` (Fig. 5/6), ``"fixed"`` (the linkage held at
``fixed_angle``: the fixed-load plant of Fig. 10), ``"imposed"`` (the pendulum angle follows the
exported input ``pendulum_angular_velocity`` [rad/s], integrated from the initial angle: the output
impedance theta_p -> F_out of Figs. 14-15), ``"multibody"`` (the pendulum as a MultibodyPlant
joint, for a pendulum that is a rigid body: see :func:`build_prehydra`).

Moment arm (``moment_arm=``): None (default) uses r(theta) of Sec. IV-A; a number r0 [m] uses the
constant arm of the paper's linearization ("Let's assume a constant moment arm").

Exported ports
--------------
inputs: ``force_reference`` [N] | ``angle_reference`` [rad] | ``velocity_command`` [m/s]; then
``pendulum_angular_velocity`` [rad/s] with ``load="imposed"``.
outputs (in this order): ``force`` [N] (F_out, load cell, + pushing), ``velocity_command`` [m/s],
``pendulum_angle`` [rad], ``pendulum_angular_velocity`` [rad/s], ``input_position`` [m],
``input_velocity`` [m/s], ``output_position`` [m], ``output_velocity`` [m/s], ``input_pressure``,
``output_pressure`` [Pa] (absolute), ``return_force`` [N] (>= 0), ``spring_deflection`` [m],
``moment_arm`` [m], ``motor_torque`` [N m], ``cavity_volume`` [m^3], ``cavitation_time`` [s],
``motor_power`` [W], ``stored_energy`` [J], ``loss_power`` [W]; with ``controller="motion"`` also
``force_reference`` [N] (C_theta + FF) and ``feedforward`` [N].

The paper's set-up (:data:`diagrams.cases.prehydra.PREHYDRA`) and all values the paper leaves out
(:data:`diagrams.cases.prehydra.ASSUMPTIONS`, one place, with reasons) are in the case module
:mod:`diagrams.cases.prehydra`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Integrator, PassThrough

from diagrams.ports import PREHYDRA_PORTS, annotate
from simulation.introspection import (find_subsystem, get_all_discrete_state,
                                           set_initial_state)
from drake_actuators.params import Params, check_positive
from drake_actuators.control.lead_lag import (ForceControllerGains, MotionControllerGains,
                                              make_force_controller, make_motion_controller)
from drake_actuators.electrical.servo_drive import ServoDrive, ServoDriveParams
from drake_actuators.hydraulic.hydrostatic import (HydrostaticParams, HydrostaticTransmission,
                                                   SealFriction, SealFrictionParams,
                                                   hydrostatic_state)
from drake_actuators.mechanical.linkage import KneeGeometryParams, KneeLinkage, actuator_extension
from drake_actuators.mechanical.linkage import moment_arm as _moment_arm
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.pendulum import Pendulum, PendulumParams
from drake_actuators.mechanical.return_spring import ReturnElement, ReturnElementParams
from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
from drake_actuators.mechanical.series_spring import (LinearEndStopParams, LinearEndStops,
                                                      SeriesSpringParams, SeriesSpringWithStops)

__all__ = ["PREHydrAParams", "build_prehydra", "equilibrium_state", "state_vector", "rest_angle",
           "CONTROLLERS", "LOADS"]

CONTROLLERS = ("force", "motion", "open_loop")
LOADS = ("pendulum", "fixed", "imposed", "multibody")
@dataclass(frozen=True)
class PREHydrAParams(Params):
    """Everything :func:`build_prehydra` needs (the paper's set-up:
    :data:`diagrams.cases.prehydra.PREHYDRA`)."""

    drive: ServoDriveParams
    hydraulics: HydrostaticParams
    seal_friction: SealFrictionParams
    output_piston_mass: float                  # [kg] output piston, rod and spring input shaft
    return_element: ReturnElementParams
    series_spring: SeriesSpringParams
    end_stops: LinearEndStopParams             # the output cylinder's travel ends
    knee: KneeGeometryParams
    pendulum: PendulumParams
    force_gains: ForceControllerGains
    motion_gains: MotionControllerGains
    sample_period: float                       # [s] of the sampled controllers
    gravity: bool = True                       # generic: the pendulum swings on gravity

    def __post_init__(self):
        # the nested sets and the kinds of every field are checked by Params (check_field_types)
        check_positive(self, "output_piston_mass", "kg")
        check_positive(self, "sample_period", "s")


def _sum(b, ports, name):
    add = b.AddNamedSystem(name, Adder(len(ports), 1))
    for i, p in enumerate(ports):
        b.Connect(p, add.get_input_port(i))
    return add.get_output_port()


def build_prehydra(params: PREHydrAParams, controller: str = "force",
                   form: str = "continuous", load: str = "pendulum",
                   moment_arm: float | None = None, fixed_angle: float | None = None,
                   initial_angle: float | None = None) -> Diagram:
    """Build the PREHydrA knee set-up (see the module docstring for the ports).

    Parameters
    ----------
    params : PREHydrAParams
    controller : {"force", "motion", "open_loop"}
    form : {"continuous", "sampled"}
    load : {"pendulum", "fixed", "imposed", "multibody"}
        ``"multibody"``: the pendulum is a MultibodyPlant joint built from ``params.pendulum``
        (:func:`diagrams.multibody.pendulum_sdf`); a rigid body needs J >= m l^2, which the
        paper's 0.48 kg m^2 with 4 kg at 0.4 m (0.64 kg m^2) is not, so it raises for
        :data:`diagrams.cases.prehydra.PREHYDRA` and runs for the point-mass reading (``inertia=None``). Its energy is not
        in ``stored_energy`` (the plant has no such port).
    moment_arm : float or None
        Constant moment arm r0 [m] (linearization of Sec. IV-A) or None for r(theta).
    fixed_angle : float or None
        Pendulum angle [rad] held with ``load="fixed"`` (required there; the paper's -16 deg is
        :data:`diagrams.cases.prehydra.PREHYDRA_DESIGN_ANGLE`).
    initial_angle : float or None
        Default pendulum angle [rad] (pendulum / imposed loads; None: the knee's reference angle
        ``params.knee.reference_angle``, the paper's rest angle -43.8 deg).
    """
    from drake_actuators.params import check_instance, check_number
    check_instance("build_prehydra", "params", params, PREHydrAParams)
    if load == "fixed" and fixed_angle is None:
        raise ValueError("build_prehydra: load = 'fixed' needs fixed_angle [rad]")
    if fixed_angle is not None:
        check_number("build_prehydra", "fixed_angle", fixed_angle, "rad")
    if initial_angle is not None:
        check_number("build_prehydra", "initial_angle", initial_angle, "rad")
    if moment_arm is not None:
        check_number("build_prehydra", "moment_arm", moment_arm, "m", positive=True)
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of {CONTROLLERS}")
    if load not in LOADS:
        raise ValueError(f"load = {load!r} is not allowed: must be one of {LOADS}")
    if form not in ("continuous", "sampled"):
        raise ValueError(f"form = {form!r} is not allowed: must be 'continuous' or 'sampled'")
    P = params
    knee_p = P.knee.with_constant_arm(moment_arm)
    q0 = P.knee.reference_angle if initial_angle is None else float(initial_angle)
    b = DiagramBuilder()
    drive = b.AddNamedSystem("drive", ServoDrive(P.drive))
    fr_in = b.AddNamedSystem("input_friction", SealFriction(P.seal_friction))
    hyd = b.AddNamedSystem("hydraulics", HydrostaticTransmission(P.hydraulics))
    piston = b.AddNamedSystem("output_piston", Mass(MassParams(mass=P.output_piston_mass)))
    fr_out = b.AddNamedSystem("output_friction", SealFriction(P.seal_friction))
    ret = b.AddNamedSystem("return_element", ReturnElement(P.return_element))
    stops = b.AddNamedSystem("cylinder_stops", LinearEndStops(P.end_stops))
    sea = b.AddNamedSystem("series_spring", SeriesSpringWithStops(P.series_spring))
    link = b.AddNamedSystem("knee", KneeLinkage(knee_p))

    b.Connect(drive.GetOutputPort("velocity"), fr_in.GetInputPort("velocity"))
    b.Connect(_sum(b, [hyd.GetOutputPort("force_a"), fr_in.GetOutputPort("force")], "drive_load"),
              drive.GetInputPort("force"))
    b.Connect(drive.GetOutputPort("position"), hyd.GetInputPort("position_a"))
    b.Connect(drive.GetOutputPort("velocity"), hyd.GetInputPort("velocity_a"))
    xo, vo = piston.GetOutputPort("position"), piston.GetOutputPort("velocity")
    b.Connect(xo, hyd.GetInputPort("position_b"))
    b.Connect(vo, hyd.GetInputPort("velocity_b"))
    for s in (fr_out, ret, stops):
        if s is not fr_out:
            b.Connect(xo, s.GetInputPort("position"))
        b.Connect(vo, s.GetInputPort("velocity"))
    b.Connect(xo, sea.GetInputPort("position_a"))
    b.Connect(vo, sea.GetInputPort("velocity_a"))
    b.Connect(_sum(b, [hyd.GetOutputPort("force_b"), fr_out.GetOutputPort("force"),
                       ret.GetOutputPort("force"), stops.GetOutputPort("force"),
                       sea.GetOutputPort("force")], "piston_forces"), piston.GetInputPort("force"))
    b.Connect(link.GetOutputPort("position"), sea.GetInputPort("position_b"))
    b.Connect(link.GetOutputPort("velocity"), sea.GetInputPort("velocity_b"))
    b.Connect(sea.GetOutputPort("force_b"), link.GetInputPort("force"))

    stores = [drive.GetOutputPort("stored_energy"), hyd.GetOutputPort("stored_energy"),
              piston.GetOutputPort("stored_energy"), ret.GetOutputPort("stored_energy"),
              stops.GetOutputPort("stored_energy"), sea.GetOutputPort("stored_energy")]
    losses = [fr_in.GetOutputPort("loss_power"), fr_out.GetOutputPort("loss_power"),
              hyd.GetOutputPort("loss_power"), ret.GetOutputPort("loss_power"),
              stops.GetOutputPort("loss_power"), sea.GetOutputPort("loss_power")]
    imposed_input = None
    if load == "pendulum":
        if P.gravity:
            pend = b.AddNamedSystem("pendulum", Pendulum(P.pendulum))
        else:
            pend = b.AddNamedSystem("pendulum", RotaryInertia(RotaryInertiaParams(
                inertia=P.pendulum.effective_inertia)))
            losses.append(pend.GetOutputPort("loss_power"))
        b.Connect(link.GetOutputPort("torque"), pend.GetInputPort("torque"))
        q, w = pend.GetOutputPort("angle"), pend.GetOutputPort("angular_velocity")
        stores.append(pend.GetOutputPort("stored_energy"))
    elif load == "multibody":
        # the pendulum as a MultibodyPlant joint (diagrams.multibody.pendulum_sdf): the knee
        # linkage's torque into its actuation, its angle and velocity out of its state
        from pydrake.systems.primitives import Demultiplexer
        from diagrams.multibody import add_pendulum_plant
        if not P.gravity:
            raise ValueError("load = 'multibody' models the pendulum with gravity: it needs "
                             "params.gravity = True")
        plant, _ = add_pendulum_plant(b, P.pendulum, initial_angle=q0)
        b.Connect(link.GetOutputPort("torque"), plant.get_actuation_input_port())
        split = b.AddNamedSystem("pendulum_state", Demultiplexer(2, 1))
        b.Connect(plant.get_state_output_port(), split.get_input_port())
        q, w = split.get_output_port(0), split.get_output_port(1)
        pend = None
    elif load == "fixed":
        qs = b.AddNamedSystem("fixed_angle", ConstantVectorSource([float(fixed_angle)]))
        ws = b.AddNamedSystem("fixed_velocity", ConstantVectorSource([0.0]))
        q, w = qs.get_output_port(), ws.get_output_port()
        pend = None
    else:
        wi = b.AddNamedSystem("imposed_velocity", PassThrough(1))
        integ = b.AddNamedSystem("imposed_angle", Integrator(1))
        b.Connect(wi.get_output_port(), integ.get_input_port())
        q, w = integ.get_output_port(), wi.get_output_port()
        imposed_input = wi.get_input_port()
        pend = None
    b.Connect(q, link.GetInputPort("angle"))
    b.Connect(w, link.GetInputPort("angular_velocity"))

    cmd = b.AddNamedSystem("velocity_command", PassThrough(1))
    b.Connect(cmd.get_output_port(), drive.GetInputPort("velocity_command"))
    period = P.sample_period if form == "sampled" else None
    mc = None
    if controller == "open_loop":
        b.ExportInput(cmd.get_input_port(), "velocity_command")
    else:
        fc = b.AddNamedSystem("force_controller", make_force_controller(
            P.force_gains, form, period,
            velocity_limit=P.drive.max_velocity if form == "sampled" else None))
        b.Connect(sea.GetOutputPort("force_b"), fc.GetInputPort("measurement"))
        b.Connect(fc.GetOutputPort("control"), cmd.get_input_port())
        if controller == "force":
            b.ExportInput(fc.GetInputPort("reference"), "force_reference")
        else:
            mc = b.AddNamedSystem("motion_controller", make_motion_controller(
                P.motion_gains, P.pendulum, P.knee, form, period))
            b.Connect(q, mc.GetInputPort("angle"))
            b.Connect(mc.GetOutputPort("force_reference"), fc.GetInputPort("reference"))
            b.ExportInput(mc.GetInputPort("angle_reference"), "angle_reference")
    if imposed_input is not None:
        b.ExportInput(imposed_input, "pendulum_angular_velocity")

    b.ExportOutput(sea.GetOutputPort("force_b"), "force")
    b.ExportOutput(cmd.get_output_port(), "velocity_command")
    b.ExportOutput(q, "pendulum_angle")
    b.ExportOutput(w, "pendulum_angular_velocity")
    b.ExportOutput(drive.GetOutputPort("position"), "input_position")
    b.ExportOutput(drive.GetOutputPort("velocity"), "input_velocity")
    b.ExportOutput(xo, "output_position")
    b.ExportOutput(vo, "output_velocity")
    b.ExportOutput(hyd.GetOutputPort("pressure_a"), "input_pressure")
    b.ExportOutput(hyd.GetOutputPort("pressure_b"), "output_pressure")
    b.ExportOutput(ret.GetOutputPort("return_force"), "return_force")
    b.ExportOutput(sea.GetOutputPort("deflection"), "spring_deflection")
    b.ExportOutput(link.GetOutputPort("moment_arm"), "moment_arm")
    b.ExportOutput(drive.GetOutputPort("motor_torque"), "motor_torque")
    b.ExportOutput(hyd.GetOutputPort("cavity_volume"), "cavity_volume")
    b.ExportOutput(hyd.GetOutputPort("cavitation_time"), "cavitation_time")
    b.ExportOutput(drive.GetOutputPort("motor_power"), "motor_power")
    b.ExportOutput(_sum(b, stores, "stored_energy_sum"), "stored_energy")
    b.ExportOutput(_sum(b, losses, "loss_power_sum"), "loss_power")
    if mc is not None:
        b.ExportOutput(mc.GetOutputPort("force_reference"), "force_reference")
        b.ExportOutput(mc.GetOutputPort("feedforward"), "feedforward")
    if load == "imposed":
        integ.set_default_integral_value([q0])
    d = b.Build()
    d.set_name("prehydra")
    return annotate(d, "build_prehydra", {"controller": controller, "form": form, "load": load},
                    PREHYDRA_PORTS)


def equilibrium_state(params: PREHydrAParams, angle: float, load: str = "pendulum", moment_arm: float | None = None,
                      force_offset: float = 0.0) -> dict:
    """An equilibrium of ``build_prehydra(params, load=load, moment_arm=moment_arm, ...)`` with the
    pendulum (or the fixed / imposed angle) at rest at ``angle``.

    Returns ``{subsystem name: state}`` for :func:`simulation.simulator.simulate` /
    :func:`analysis.linearization.linearize` (``at={'state': ...}`` after
    :func:`state_vector`) -- computed in closed form: the actuator force that holds the pendulum
    against gravity ``F* = m g l sin(angle) / r(angle)`` (0 without gravity, ``+force_offset``),
    the series-spring deflection ``-F*/k``, the output piston at ``X(angle) + F*/k``, the pressure that
    balances the piston (return element, spring, no stops), the input piston at the same
    displacement, the drive integral that holds the fluid force, controller states 0 (their error
    is 0 there). With ``load="fixed"`` the angle is the fixed angle and ``force_offset`` is F*.
    Also contains the key ``"force"`` (F*) and ``"pressure"`` [Pa] (the ``"hydraulics"`` state
    holds it in MPa: :func:`drake_actuators.hydraulic.hydrostatic.hydrostatic_state`).
    """
    P = params
    knee = P.knee.with_constant_arm(moment_arm)
    grav = P.gravity and load in ("pendulum", "multibody")
    f_star = (P.pendulum.gravity_gain * np.sin(angle) / _moment_arm(knee, angle) if grav else 0.0) \
        + force_offset
    k = P.series_spring.stiffness
    x_link = float(actuator_extension(knee, angle))
    x_out = x_link + f_star / k
    hyd = P.hydraulics
    ret = P.return_element
    f_ret = ret.full_stroke_stiffness * max(x_out - ret.full_stroke_slack_position, 0.0) \
        + ret.end_stroke_stiffness * max(x_out - ret.engagement, 0.0)
    # piston: A_b (p - p_atm) - f_ret - F* = 0  (SEA force on the rod is -F*)
    p = hyd.ambient_pressure + (f_ret + f_star) / hyd.area_b
    x_in = x_out * hyd.area_b / hyd.area_a
    f_fluid = -hyd.area_a * (p - hyd.ambient_pressure)
    D = P.drive
    z = -f_fluid / (D.reflected_mass * D.loop_frequency ** 2 / 4.0)
    out = {"drive": [x_in, 0.0, z], "hydraulics": hydrostatic_state(p),
           "output_piston": [x_out, 0.0], "force": f_star, "pressure": p}
    if load == "pendulum":
        out["pendulum"] = [angle, 0.0]
    elif load == "multibody":
        out["pendulum_plant"] = [angle, 0.0]      # the plant's [q, v]
    elif load == "imposed":
        out["imposed_angle"] = [angle]
    return out


def rest_angle(params: PREHydrAParams) -> float:
    """Pendulum angle [rad] at rest on the retracted cylinder (Sec. VI-A): the output piston at its
    stop (x = 0) and the series spring stretched by the weight, ``X(theta) = -F*(theta)/k``."""
    import scipy.optimize
    from drake_actuators.mechanical.linkage import actuator_extension as X
    k = params.series_spring.stiffness

    def res(q):
        f = params.pendulum.gravity_gain * np.sin(q) / _moment_arm(params.knee, q) \
            if params.gravity else 0.0
        return float(X(params.knee, q)) + f / k
    q0 = params.knee.reference_angle
    return float(scipy.optimize.brentq(res, q0 - 0.2, q0 + 0.2))


def state_vector(diagram: Diagram, states: dict) -> np.ndarray:
    """The full state vector of ``diagram`` with the subsystem states of ``states`` set (others
    default; keys that are not subsystems are ignored)."""
    ctx = diagram.CreateDefaultContext()
    sub = {}
    for k, v in states.items():
        try:
            find_subsystem(diagram, k)
        except Exception:
            continue
        sub[k] = v
    set_initial_state(diagram, ctx, sub)
    xc = ctx.get_continuous_state_vector().CopyToVector()
    return np.concatenate([xc, get_all_discrete_state(ctx)])
