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
linearization, ``"sampled"`` for simulation (Tustin at :data:`ASSUMPTIONS` ``sample_period``, ZOH).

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

All values the paper leaves out are in :data:`ASSUMPTIONS` (one place, with reasons).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Integrator, PassThrough

from diagrams.ports import PREHYDRA_PORTS, annotate
from simulation.introspection import (find_subsystem, get_all_discrete_state,
                                           set_initial_state)
from drake_actuators.params import Params, check_positive
from drake_actuators.control.lead_lag import (PREHYDRA_FORCE_GAINS, PREHYDRA_MOTION_GAINS,
                                              ForceControllerGains, MotionControllerGains,
                                              make_force_controller, make_motion_controller)
from drake_actuators.electrical.servo_drive import (PREHYDRA_SERVO_DRIVE, ServoDrive,
                                                    ServoDriveParams)
from drake_actuators.hydraulic.hydrostatic import (PREHYDRA_HYDROSTATIC, PREHYDRA_SEAL_FRICTION,
                                                   HydrostaticParams, HydrostaticTransmission,
                                                   SealFriction, SealFrictionParams,
                                                   hydrostatic_state)
from drake_actuators.mechanical.linkage import (PREHYDRA_INITIAL_ANGLE, PREHYDRA_KNEE,
                                                PREHYDRA_PENDULUM, KneeGeometryParams, KneeLinkage,
                                                actuator_extension)
from drake_actuators.mechanical.linkage import moment_arm as _moment_arm
from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.pendulum import Pendulum, PendulumParams
from drake_actuators.mechanical.return_spring import (PREHYDRA_RETURN_ELEMENT, ReturnElement,
                                                      ReturnElementParams)
from drake_actuators.mechanical.rotary import RotaryInertia, RotaryInertiaParams
from drake_actuators.mechanical.series_spring import (PREHYDRA_SERIES_SPRING, LinearEndStopParams,
                                                      LinearEndStops, SeriesSpringParams,
                                                      SeriesSpringWithStops)

__all__ = ["PREHydrAParams", "PREHYDRA", "PREHYDRA_LINEAR", "ASSUMPTIONS", "build_prehydra",
           "equilibrium_state", "state_vector", "rest_angle", "CONTROLLERS", "LOADS", "MOMENT_ARM_RANGE"]

CONTROLLERS = ("force", "motion", "open_loop")
LOADS = ("pendulum", "fixed", "imposed", "multibody")
#: Sec. II: the knee moment arm ranges over 60-185 mm (average 110 mm).
MOMENT_ARM_RANGE = (0.060, 0.185)

#: Everything the paper does not give, with the reason for the value (one place).
ASSUMPTIONS = {
    "velocity_loop": dict(value="PI, zero at w_c/4, 100 Hz crossover", reason=(
        "the S20260 drive's internal velocity loop (Sec. IV) is not described; a PI loop with a "
        "100 Hz crossover is a typical tuned servo-drive velocity bandwidth and 3x the 30 Hz force "
        "loop, as the paper's cascade rule of thumb asks")),
    "motor": dict(value="J 0.16 kg cm^2, 2.7 N m peak, 8000 rpm", reason=(
        "AKM22C class datasheet values (Table II gives 0.84 N m continuous, 290 W)")),
    "drivetrain_inertia_kg_m2": dict(value=PREHYDRA_SERVO_DRIVE.drivetrain_inertia, reason=(
        "80T and 40T MXL pulleys and a 14 mm x 325 mm steel screw turning at twice the motor speed, "
        "reflected to the motor; with the rotor: 28.7 kg at the input piston")),
    "cylinder_bore_stroke": dict(value="9/16 in bore (1.60 cm^2), 6 in stroke", reason=(
        "read from the Clippard H9C-6D part code (Table II); 1100 N needs 69 bar")),
    "hose_bore_m": dict(value=PREHYDRA_HYDROSTATIC.hose_diameter, reason=(
        "Parker 550H, 0.5 m (Table II); bore not given, 4 mm assumed: fluid inertia 1.1 kg at the "
        "piston")),
    "bulk_moduli_pa": dict(value=(PREHYDRA_HYDROSTATIC.fluid_bulk_modulus,
                                  PREHYDRA_HYDROSTATIC.hose_bulk_modulus), reason=(
        "50 % glycol coolant 2.5 GPa; thermoplastic hose wall 0.5 GPa effective (about 2 % volume "
        "growth per 100 bar); column stiffness about 1e6 N/m, 17x the series spring")),
    "hose_fluid_inertia": dict(value=False, reason=(
        "the 0.5 m x 4 mm hose's fluid reflects 1.1 kg to the pistons; lumped with laminar "
        "friction only it forms a 177 Hz line mode with damping ratio 0.03, which the paper's C_F "
        "(160 Hz derivative pole) destabilises in our model. The real line is damped by unsteady "
        "friction, port losses and seal stick-slip that a one-mode laminar model lacks, and the "
        "paper's 30 Hz loop does not see it: the rigid-column limit (one volume) is used; "
        "HydrostaticParams(fluid_inertia=True) keeps the mode")),
    "dead_volume_m3": dict(value=PREHYDRA_HYDROSTATIC.dead_volume_a, reason=(
        "2 cm^3 per cylinder with its fittings and bleed screw")),
    "vapour_pressure_pa": dict(value=PREHYDRA_HYDROSTATIC.minimum_pressure, reason=(
        "water-glycol at 20 C; the paper's 'pressure drop to almost below 0 bar' (absolute)")),
    "seal_friction": dict(value="10 N Coulomb + 50 N s/m per cylinder", reason=(
        "characterised in the authors' earlier work without published numbers; the Coulomb part is "
        "left out of linear analysis (PREHYDRA_LINEAR)")),
    "output_piston_mass_kg": dict(value=0.25, reason=(
        "brass piston and rod of the output cylinder plus the series element's input shaft")),
    "return_pretension_n": dict(value=PREHYDRA_RETURN_ELEMENT.pretension, reason=(
        "retracts against the pendulum's 57.2 N (Sec. VI-A) plus 2 x 10 N seal break-away")),
    "series_spring_stops": dict(value="5.8 MN/m, 200 N s/m", reason=(
        "steel housing shoulders, 100x the spring")),
    "cylinder_end_stops": dict(value="0 and 152.4 mm, 1e7 N/m, 2000 N s/m", reason=(
        "the output cylinder's travel ends: at 0 the return element holds the pendulum at rest")),
    "knee_geometry_m": dict(value=(PREHYDRA_KNEE.h_knee, PREHYDRA_KNEE.d_knee), reason=(
        "h, d not printed; r(theta_knee = 0) = d = 60 mm and r(65 deg) = 185 mm give Sec. II's range "
        "(and -59.1 N of pendulum weight at -43.8 deg against the measured -57.2 N)")),
    "sample_period_s": dict(value=1e-3, reason=(
        "the Simulink Real-Time rate is not given; 1 kHz (ZOH lag 5.4 deg at 30 Hz)")),
    "controller_discretization": dict(value="tustin", reason="C_F, C_theta given in s"),
    "filter_gain": dict(value="P_f = p_f", reason="unit DC gain of the 10 Hz filter of C_theta"),
    "pendulum_gravity": dict(value=True, reason=(
        "Sec. IV-A says gravity is neglected in the transfer functions, but the anti-resonance "
        "'caused by the pendulum eigenfrequency' independent of the moment arm (Fig. 8) needs the "
        "gravity stiffness m g l cos(theta); the linearization keeps it (gravity=False drops it)")),
}


@dataclass(frozen=True)
class PREHydrAParams(Params):
    """Everything :func:`build_prehydra` needs (defaults: :data:`PREHYDRA`)."""

    drive: ServoDriveParams = PREHYDRA_SERVO_DRIVE
    hydraulics: HydrostaticParams = PREHYDRA_HYDROSTATIC
    seal_friction: SealFrictionParams = PREHYDRA_SEAL_FRICTION
    output_piston_mass: float = ASSUMPTIONS["output_piston_mass_kg"]["value"]
    return_element: ReturnElementParams = PREHYDRA_RETURN_ELEMENT
    series_spring: SeriesSpringParams = PREHYDRA_SERIES_SPRING
    end_stops: LinearEndStopParams = LinearEndStopParams(
        lower=0.0, upper=PREHYDRA_HYDROSTATIC.stroke, stiffness=1e7, damping=2000.0)
    knee: KneeGeometryParams = PREHYDRA_KNEE
    pendulum: PendulumParams = PREHYDRA_PENDULUM
    force_gains: ForceControllerGains = PREHYDRA_FORCE_GAINS
    motion_gains: MotionControllerGains = PREHYDRA_MOTION_GAINS
    sample_period: float = ASSUMPTIONS["sample_period_s"]["value"]
    gravity: bool = ASSUMPTIONS["pendulum_gravity"]["value"]

    def __post_init__(self):
        # the nested sets and the kinds of every field are checked by Params (check_field_types)
        check_positive(self, "output_piston_mass", "kg")
        check_positive(self, "sample_period", "s")



#: The set-up of Sec. V with the values of :data:`ASSUMPTIONS`.
PREHYDRA = PREHydrAParams()
#: The same for linear analysis: Coulomb seal friction removed (its regularised slope at v = 0
#: would act as a 1e4 N s/m damper), viscous seal friction kept.
PREHYDRA_LINEAR = PREHYDRA.replace(seal_friction=dataclasses.replace(PREHYDRA_SEAL_FRICTION,
                                                                     coulomb_force=0.0))


def _sum(b, ports, name):
    add = b.AddNamedSystem(name, Adder(len(ports), 1))
    for i, p in enumerate(ports):
        b.Connect(p, add.get_input_port(i))
    return add.get_output_port()


def build_prehydra(params: PREHydrAParams = PREHYDRA, controller: str = "force",
                   form: str = "continuous", load: str = "pendulum",
                   moment_arm: float | None = None, fixed_angle: float = -16 * np.pi / 180,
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
        :data:`PREHYDRA` and runs for the point-mass reading (``inertia=None``). Its energy is not
        in ``stored_energy`` (the plant has no such port).
    moment_arm : float or None
        Constant moment arm r0 [m] (linearization of Sec. IV-A) or None for r(theta).
    fixed_angle : float
        Pendulum angle [rad] held with ``load="fixed"`` (default -16 deg).
    initial_angle : float or None
        Default pendulum angle [rad] (pendulum / imposed loads; default the rest angle -43.8 deg).
    """
    from drake_actuators.params import check_instance, check_number
    check_instance("build_prehydra", "params", params, PREHydrAParams)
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
    q0 = PREHYDRA_INITIAL_ANGLE if initial_angle is None else float(initial_angle)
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
                P.motion_gains, form, period, P.pendulum, P.knee))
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


def equilibrium_state(params: PREHydrAParams = PREHYDRA, angle: float = -16 * np.pi / 180,
                      load: str = "pendulum", moment_arm: float | None = None,
                      force_offset: float = 0.0) -> dict:
    """An equilibrium of ``build_prehydra(params, load=load, moment_arm=moment_arm, ...)`` with the
    pendulum (or the fixed / imposed angle) at rest at ``angle``.

    Returns ``{subsystem name: state}`` for :func:`simulation.simulator.simulate` /
    :func:`analysis.linearize.linearize` (``at={'state': ...}`` after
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


def rest_angle(params: PREHydrAParams = PREHYDRA) -> float:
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
