"""Series elastic link (SEL) and series elastic actuator (SEA) joints under torque control.

Paper: Calanca et al., "Introducing Series Elastic Links for Affordable Torque-Controlled Robots",
IEEE Robotics and Automation Letters: models (1)-(2) (SEL: motor inertia on a massless elastic link,
Fig. 1(a)) and (3)-(4) (SEA: motor inertia, spring, rigid link inertia, Fig. 1(b)), the link stiffness
of eq. (6), PD torque control eq. (10) at 3 kHz, impedance control eq. (11), Table I.

Configurations (``SELParams.config``)::

    "sel":  tau_m -> [J_m + J_DT, d_m] -theta-> SeriesElasticLink(k_eq, d_l) -q-> surface / hand
                          ^ -tau_s                    | tau_s (strain gauges), tau_e (force sensor)
    "sea":  tau_m -> [J_m + J_DT, d_m] -theta-> TorsionalSpringDamper(k) -q-> [J_link] -> surface / hand
                          ^ -tau_s                    | tau_s = k (theta - q) (two encoders)

The motor side carries J_m + J_DT in both (the paper's masked inertia (J_m + J_DT)/(P + 1) of
Experiment 3). The environment is a stiff surface at ``surface_angle`` (contact only pushes) and a
perturbation torque on the link (a hand), both exported inputs; a free link is a surface out of reach.

Exported ports
--------------
inputs: ``torque_reference`` [N m] (``controller="force"``), or ``equilibrium_angle`` [rad]
(``controller="impedance"``), or ``motor_torque`` [N m] (``controller="open_loop"``);
``surface_angle`` [rad]; ``perturbation_torque`` [N m] (on the link, +q).
outputs: ``link_torque`` (tau_s, the torque the controller feeds back), ``link_torque_rate``,
``environment_torque`` (tau_e, the surface's force sensor), ``motor_torque``, ``motor_angle``,
``motor_angular_velocity``, ``link_angle``, ``link_angular_velocity``, ``in_contact``,
``stored_energy``, ``loss_power``.

``link="multibody"`` (SEA only): the actuator without its link, to drive a joint of a
MultibodyPlant (``diagrams.multibody``). The rigid link inertia and the surface contact are left
out (the plant is the link); inputs ``link_angle`` [rad], ``link_angular_velocity`` [rad/s] (the
joint's q, q'), then the controller input; outputs ``link_torque``, ``link_torque_rate``,
``motor_torque``, ``motor_angle``, ``motor_angular_velocity``, ``link_torque_on_load`` (tau_s, the
spring's torque on the link, +q; direct feedthrough from ``link_angle``), ``stored_energy`` and
``loss_power`` (motor and spring only: the link's kinetic energy is the plant's).

The paper's values (Table I), everything it leaves out (``ASSUMPTIONS``) and the presets are in
:mod:`diagrams.cases.calanca_sel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain, Multiplexer, PassThrough

from diagrams.ports import SEL_JOINT_DRIVE, SEL_PORTS, annotate, connect
from drake_actuators.params import Params
from drake_actuators.control.force_control import (PDForceGains, make_impedance_controller,
                                                   make_pd_force_controller)
from drake_actuators.mechanical.contact import RotaryContact
from drake_actuators.mechanical.elastic_link import SeriesElasticLink, SeriesElasticLinkParams
from drake_actuators.mechanical.rotary import (RotaryInertia, RotaryInertiaParams, TorsionalSpringDamper,
                                               TorsionalSpringDamperParams)
from diagrams.sea_common import export_sum

__all__ = ["SELParams", "build_sel", "CONFIGS", "CONTROLLERS", "LINKS"]

CONFIGS = ("sel", "sea")
CONTROLLERS = ("force", "impedance", "open_loop")
LINKS = ("internal", "multibody")


@dataclass(frozen=True)
class SELParams(Params):
    """Parameters of :func:`build_sel`.

    Attributes
    ----------
    config : {"sel", "sea"}
    motor : RotaryInertiaParams
        J_m + J_DT and d_m on the motor side.
    link : SeriesElasticLinkParams
        The elastic link (SEL) with its contact law; for the SEA its ``contact`` is the surface.
    sea_spring : TorsionalSpringDamperParams
        The SEA's spring (the paper's k = 78 N m/rad).
    sea_link : RotaryInertiaParams
        The SEA's rigid link (J_RLFS with the force-sensor support, or J_RL).
    gains : PDForceGains
        Torque controller of eq. (10).
    impedance_stiffness : float
        k_des [N m/rad] of eq. (11).
    impedance_inner_gains : PDForceGains
        The inner force loop of eq. (11) (the paper's Experiment 2: P = 2, D = 0).
    control_period : float
        [s] sampled form period (the paper's 3 kHz).
    delay_steps : int
        Samples of delay in the sampled form.
    """

    config: str
    motor: RotaryInertiaParams
    link: SeriesElasticLinkParams
    sea_spring: TorsionalSpringDamperParams
    sea_link: RotaryInertiaParams
    gains: PDForceGains
    impedance_stiffness: float
    impedance_inner_gains: PDForceGains
    control_period: float
    delay_steps: int

    def __post_init__(self):
        if self.config not in CONFIGS:
            raise ValueError(f"SELParams.config = {self.config!r} is not allowed: must be one of "
                             f"{CONFIGS}")
        if not (np.isfinite(self.impedance_stiffness) and self.impedance_stiffness >= 0):
            raise ValueError(f"SELParams.impedance_stiffness = {self.impedance_stiffness!r} "
                             "[N m/rad] is not allowed: must be >= 0")
        if not (np.isfinite(self.control_period) and self.control_period > 0):
            raise ValueError(f"SELParams.control_period = {self.control_period!r} [s] is not "
                             "allowed: must be > 0")
        if not (isinstance(self.delay_steps, (int, np.integer))
                and not isinstance(self.delay_steps, (bool, np.bool_)) and self.delay_steps >= 0):
            raise ValueError(f"SELParams.delay_steps = {self.delay_steps!r} is not allowed: must "
                             "be an integer >= 0")


    @property
    def stiffness(self) -> float:
        """The series stiffness [N m/rad] of the configuration (k_eq or k)."""
        return self.link.stiffness if self.config == "sel" else self.sea_spring.stiffness


def build_sel(params: SELParams, controller: str = "force", form: str = "sampled",
              feedforward: bool = False, link: str = "internal") -> Diagram:
    """Build the SEL or SEA joint.

    Parameters
    ----------
    params : SELParams
        E.g. :data:`diagrams.cases.calanca_sel.CALANCA_SEL` or ``CALANCA_SEA`` (or a variant).
    controller : {"force", "impedance", "open_loop"}
        PD torque control (eq. 10), impedance control (eq. 11 over an inner PD loop) or none.
    form : {"continuous", "sampled"}
        Controller form: continuous (for linearization) or sampled at ``params.control_period``
        with ``params.delay_steps`` of delay.
    feedforward : bool
        Add the torque reference as a feedforward to the PD law (not the paper's eq. (10)); for
        ``controller="impedance"`` to its inner PD loop. Not allowed with ``"open_loop"``.
    link : {"internal", "multibody"}
        ``"internal"``: the link (and surface) is part of the diagram (the default, every port
        above). ``"multibody"`` (``config="sea"`` only): no link inertia and no surface; the link
        motion comes in through ``link_angle`` / ``link_angular_velocity`` and the spring torque
        on the link goes out as ``link_torque_on_load``, for a MultibodyPlant joint
        (``diagrams.multibody.connect_actuator_to_joint``).
    """
    from drake_actuators.params import check_flag, check_instance
    check_instance("build_sel", "params", params, SELParams)
    check_flag("build_sel", "feedforward", feedforward)
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of {CONTROLLERS}")
    if form not in ("continuous", "sampled"):
        raise ValueError(f"form = {form!r} is not allowed: must be 'continuous' or 'sampled'")
    if link not in LINKS:
        raise ValueError(f"link = {link!r} is not allowed: must be one of {LINKS}")
    if link == "multibody" and params.config != "sea":
        raise ValueError(f"link = 'multibody' needs params.config = 'sea' (got "
                         f"{params.config!r}): the SEL's elastic link has no rigid link to "
                         "replace")
    if feedforward and controller == "open_loop":
        raise ValueError("feedforward = True is not allowed with controller = 'open_loop': it "
                         "needs 'force' or 'impedance'")
    if link == "multibody":
        return _build_sea_multibody(params, controller, form, feedforward)
    b = DiagramBuilder()
    motor, motor_sum = _add_motor(b, params)
    surface, perturb = _export_inputs(b, "surface_angle", "perturbation_torque")
    rate, rate_mux = _add_torque_rate(b, params, motor)
    stores = [motor.GetOutputPort("stored_energy")]
    losses = [motor.GetOutputPort("loss_power")]

    if params.config == "sel":
        link = b.AddNamedSystem("elastic_link", SeriesElasticLink(params.link))
        connect(b, motor, link, ["angle", "angular_velocity"])
        b.Connect(surface, link.GetInputPort("surface_angle"))
        b.Connect(perturb, link.GetInputPort("perturbation_torque"))
        tau_s = link.GetOutputPort("link_torque")
        tau_e = link.GetOutputPort("environment_torque")
        q, qd = link.GetOutputPort("tip_angle"), link.GetOutputPort("tip_angular_velocity")
        contact_flag = link.GetOutputPort("in_contact")
        stores.append(link.GetOutputPort("stored_energy"))
        losses.append(link.GetOutputPort("loss_power"))
    else:
        spring = b.AddNamedSystem("spring", TorsionalSpringDamper(params.sea_spring))
        rlink = b.AddNamedSystem("rigid_link", RotaryInertia(params.sea_link))
        contact = b.AddNamedSystem("surface", RotaryContact(params.link.contact))
        link_sum = b.AddNamedSystem("link_torques", Adder(3, 1))
        b.Connect(motor.GetOutputPort("angle"), spring.GetInputPort("angle_a"))
        b.Connect(motor.GetOutputPort("angular_velocity"), spring.GetInputPort("angular_velocity_a"))
        b.Connect(rlink.GetOutputPort("angle"), spring.GetInputPort("angle_b"))
        b.Connect(rlink.GetOutputPort("angular_velocity"), spring.GetInputPort("angular_velocity_b"))
        b.Connect(rlink.GetOutputPort("angle"), contact.GetInputPort("angle"))
        b.Connect(rlink.GetOutputPort("angular_velocity"), contact.GetInputPort("angular_velocity"))
        b.Connect(surface, contact.GetInputPort("surface_angle"))
        b.Connect(spring.GetOutputPort("torque_b"), link_sum.get_input_port(0))
        b.Connect(contact.GetOutputPort("torque"), link_sum.get_input_port(1))
        b.Connect(perturb, link_sum.get_input_port(2))
        b.Connect(link_sum.get_output_port(), rlink.GetInputPort("torque"))
        tau_s = spring.GetOutputPort("torque_b")
        tau_e = contact.GetOutputPort("environment_torque")
        q, qd = rlink.GetOutputPort("angle"), rlink.GetOutputPort("angular_velocity")
        contact_flag = contact.GetOutputPort("in_contact")
        stores += [spring.GetOutputPort("stored_energy"), rlink.GetOutputPort("stored_energy"),
                   contact.GetOutputPort("stored_energy")]
        losses += [spring.GetOutputPort("loss_power"), rlink.GetOutputPort("loss_power"),
                   contact.GetOutputPort("loss_power")]
    b.Connect(qd, rate_mux.get_input_port(1))
    cmd = _close_loop(b, params, controller, form, feedforward, motor_sum, tau_s,
                      rate.get_output_port(), q)

    b.ExportOutput(tau_s, "link_torque")
    b.ExportOutput(rate.get_output_port(), "link_torque_rate")
    b.ExportOutput(tau_e, "environment_torque")
    b.ExportOutput(cmd.get_output_port(), "motor_torque")
    b.ExportOutput(motor.GetOutputPort("angle"), "motor_angle")
    b.ExportOutput(motor.GetOutputPort("angular_velocity"), "motor_angular_velocity")
    b.ExportOutput(q, "link_angle")
    b.ExportOutput(qd, "link_angular_velocity")
    b.ExportOutput(contact_flag, "in_contact")
    export_sum(b, stores, "stored_energy")
    export_sum(b, losses, "loss_power")
    d = b.Build()
    d.set_name(f"{params.config}_{controller}")
    return annotate(d, "build_sel", _sel_options(params, controller, form, "internal"), SEL_PORTS,
                    SEL_JOINT_DRIVE)


def _sel_options(params, controller, form, link):
    return {"controller": controller, "form": form, "link": link, "params.config": params.config}


def _export_inputs(b: DiagramBuilder, *names: str) -> list:
    """A PassThrough named and exported as each input of ``names`` (in order); their outputs."""
    outs = []
    for name in names:
        s = b.AddNamedSystem(name, PassThrough(1))
        b.ExportInput(s.get_input_port(), name)
        outs.append(s.get_output_port())
    return outs


def _add_motor(b: DiagramBuilder, params: SELParams):
    """The motor-side inertia J_m + J_DT with its torque sum (input 0: tau_m, input 1: -tau_s)."""
    motor = b.AddNamedSystem("motor", RotaryInertia(params.motor))
    motor_sum = b.AddNamedSystem("motor_torques", Adder(2, 1))
    b.Connect(motor_sum.get_output_port(), motor.GetInputPort("torque"))
    return motor, motor_sum


def _add_torque_rate(b: DiagramBuilder, params: SELParams, motor):
    """tau_s' = k (theta' - q'); the caller connects q' to input 1 of the returned multiplexer."""
    k = params.stiffness
    rate = b.AddNamedSystem("torque_rate", MatrixGain(np.array([[k, -k]])))
    rate_mux = b.AddNamedSystem("rate_mux", Multiplexer([1, 1]))
    b.Connect(rate_mux.get_output_port(), rate.get_input_port())
    b.Connect(motor.GetOutputPort("angular_velocity"), rate_mux.get_input_port(0))
    return rate, rate_mux


def _close_loop(b: DiagramBuilder, params: SELParams, controller: str, form: str,
                feedforward: bool, motor_sum, tau_s, tau_s_rate, q):
    """Apply -tau_s to the motor and close the torque loop of eq. (10), or the impedance loop of
    eq. (11), onto the motor torque; ``open_loop`` exports ``motor_torque`` instead.

    ``tau_s``/``tau_s_rate`` are the sensed torque and its rate, ``q`` the link angle (impedance
    control). Returns the motor-torque PassThrough (the command, exported as an output).
    """
    neg = b.AddNamedSystem("reaction", MatrixGain(np.array([[-1.0]])))
    b.Connect(tau_s, neg.get_input_port())
    b.Connect(neg.get_output_port(), motor_sum.get_input_port(1))
    cmd = b.AddNamedSystem("motor_torque", PassThrough(1))
    b.Connect(cmd.get_output_port(), motor_sum.get_input_port(0))
    kw = dict(form=form, period=params.control_period if form == "sampled" else None,
              delay_steps=params.delay_steps if form == "sampled" else 0)
    if controller == "open_loop":
        b.ExportInput(cmd.get_input_port(), "motor_torque")
        return cmd
    if controller == "force":
        c = b.AddNamedSystem("torque_controller",
                             make_pd_force_controller(params.gains, feedforward=feedforward, **kw))
        b.ExportInput(c.GetInputPort("torque_reference"), "torque_reference")
    else:
        c = b.AddNamedSystem("impedance_controller", make_impedance_controller(
            params.impedance_stiffness, params.impedance_inner_gains, feedforward=feedforward,
            **kw))
        b.ExportInput(c.GetInputPort("equilibrium_angle"), "equilibrium_angle")
        b.Connect(q, c.GetInputPort("link_angle"))
    b.Connect(tau_s, c.GetInputPort("torque_measured"))
    b.Connect(tau_s_rate, c.GetInputPort("torque_rate_measured"))
    b.Connect(c.GetOutputPort("motor_torque"), cmd.get_input_port())
    return cmd


def _build_sea_multibody(params: SELParams, controller: str, form: str,
                         feedforward: bool) -> Diagram:
    """The SEA of :func:`build_sel` without its rigid link and surface (``link="multibody"``)."""
    b = DiagramBuilder()
    motor, motor_sum = _add_motor(b, params)
    q, qd = _export_inputs(b, "link_angle", "link_angular_velocity")
    rate, rate_mux = _add_torque_rate(b, params, motor)
    b.Connect(qd, rate_mux.get_input_port(1))
    spring = b.AddNamedSystem("spring", TorsionalSpringDamper(params.sea_spring))
    connect(b, motor, spring, {"angle": "angle_a", "angular_velocity": "angular_velocity_a"})
    b.Connect(q, spring.GetInputPort("angle_b"))
    b.Connect(qd, spring.GetInputPort("angular_velocity_b"))
    tau_s = spring.GetOutputPort("torque_b")
    cmd = _close_loop(b, params, controller, form, feedforward, motor_sum, tau_s,
                      rate.get_output_port(), q)
    b.ExportOutput(tau_s, "link_torque")
    b.ExportOutput(rate.get_output_port(), "link_torque_rate")
    b.ExportOutput(cmd.get_output_port(), "motor_torque")
    b.ExportOutput(motor.GetOutputPort("angle"), "motor_angle")
    b.ExportOutput(motor.GetOutputPort("angular_velocity"), "motor_angular_velocity")
    b.ExportOutput(tau_s, "link_torque_on_load")
    export_sum(b, [motor.GetOutputPort("stored_energy"), spring.GetOutputPort("stored_energy")],
               "stored_energy")
    export_sum(b, [motor.GetOutputPort("loss_power"), spring.GetOutputPort("loss_power")],
               "loss_power")
    d = b.Build()
    d.set_name(f"sea_{controller}_actuator")
    return annotate(d, "build_sel", _sel_options(params, controller, form, "multibody"),
                    SEL_PORTS, SEL_JOINT_DRIVE)
