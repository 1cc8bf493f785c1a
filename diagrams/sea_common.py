"""Parts shared by the series elastic actuator diagrams: the series spring and its load side.

The load side of a linear SEA is one of (Leal Junior et al., "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573):

``"interface"``
    the movable arm of mass M on the load interface (stiffness K_L, damping C_L to ground),
    eqs. (6) and (20): the set-up of Sections 2.3 and 3.3;
``"fixed"``
    the output locked (x_b = 0): Robinson's closed-loop force-bandwidth test, Fig. 23, used in
    Section 4 where "the load stiffness and viscous damping ... is not considered";
``"imposed"``
    the output moved by an imposed load velocity (exported input ``load_velocity`` [m/s],
    integrated to the position): Robinson's output-impedance test, Fig. 24;
``"external"``
    no load in the diagram: the load-side motion comes in through the exported inputs
    ``load_position`` [m] and ``load_velocity`` [m/s] and the spring's force on the load goes out
    as ``load_force`` [N] (``force_b``, +x), so an outside system -- a LeafSystem
    :class:`~drake_actuators.mechanical.mass.Mass`, or a MultibodyPlant joint through a moment
    arm (``diagrams.multibody``) -- closes the loop (force in, position and velocity out).

The spring is a :class:`~drake_actuators.mechanical.spring_damper.SpringDamper` with flange a on
the drive (ball nut or piston) and flange b on the load side; the measured actuator force is the
spring's compression force ``force_b`` (positive when the drive pushes the load in +x).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Integrator, PassThrough

from drake_actuators.control.pid import PidGains, make_pid_diagram

from drake_actuators.mechanical.mass import Mass, MassParams
from drake_actuators.mechanical.spring_damper import SpringDamper, SpringDamperParams

__all__ = ["LOAD_MODES", "CONTROLLER_FORMS", "SAMPLE_PERIOD", "add_spring_and_load",
           "export_load_inputs", "export_load_force", "add_force_controller",
           "resolve_load_mode"]

LOAD_MODES = ("interface", "fixed", "imposed", "external")
CONTROLLER_FORMS = ("continuous", "sampled", "open_loop")
#: [s] Default period of the builders' sampled controller form: 10 kHz, a generic choice well
#: above the force-loop bands of series elastic actuators (tens to hundreds of Hz).
SAMPLE_PERIOD = 1e-4


def resolve_load_mode(params, load_mode: str | None = None) -> str:
    """The load mode a SEA builder builds: ``load_mode`` if given, else ``params.load_mode``,
    validated together with the parameters it needs (after the override is merged, so
    ``P.replace(arm=None)`` with ``load_mode="external"`` is allowed).

    Raises ValueError for an unknown mode (listing :data:`LOAD_MODES`) and for ``"interface"``
    without ``params.arm``.
    """
    mode = params.load_mode if load_mode is None else load_mode
    if mode not in LOAD_MODES:
        raise ValueError(f"load_mode = {mode!r} is not allowed: must be one of {LOAD_MODES}")
    if mode == "interface" and params.arm is None:
        src = "params.load_mode" if load_mode is None else "load_mode"
        raise ValueError(f"{type(params).__name__}.arm = None is not allowed with load mode "
                         f"'interface' ({src}): the movable arm on its load interface needs "
                         "MassParams (arm=...); without an arm use load_mode 'fixed', "
                         "'imposed' or 'external'")
    return mode


def add_spring_and_load(builder: DiagramBuilder, spring: SpringDamperParams,
                        load_mode: str, arm: MassParams | None = None, prefix: str = ""):
    """Add the series spring and the chosen load side; wire the load side to flange b.

    Parameters
    ----------
    builder : DiagramBuilder
    spring : SpringDamperParams
        The series elastic element.
    load_mode : {"interface", "fixed", "imposed", "external"}
        See the module docstring.
    arm : MassParams, optional
        Required for ``"interface"``: the movable arm with the load interface.
    prefix : str
        Prefix of the added systems' names.

    Returns
    -------
    dict
        ``spring`` (the SpringDamper, whose ``position_a``/``velocity_a`` inputs the caller
        connects to the drive), ``arm`` (the Mass or None), ``load_position`` and ``load_velocity``
        (output ports of the load-side motion), for ``"imposed"`` and ``"external"``
        ``load_velocity_input`` and for ``"external"`` also ``load_position_input`` (the input
        ports to export: see :func:`export_load_ports`).
    """
    if load_mode not in LOAD_MODES:
        raise ValueError(f"load_mode = {load_mode!r} is not allowed: must be one of {LOAD_MODES}")
    s = builder.AddNamedSystem(prefix + "spring", SpringDamper(spring))
    out = {"spring": s, "arm": None}
    if load_mode == "interface":
        if arm is None:
            raise ValueError("load_mode 'interface' needs the arm's MassParams (arm=...)")
        m = builder.AddNamedSystem(prefix + "arm", Mass(arm))
        builder.Connect(s.GetOutputPort("force_b"), m.GetInputPort("force"))
        xb, vb = m.GetOutputPort("position"), m.GetOutputPort("velocity")
        out["arm"] = m
    elif load_mode == "fixed":
        ground = builder.AddNamedSystem(prefix + "ground", ConstantVectorSource(np.zeros(1)))
        xb = vb = ground.get_output_port()
    elif load_mode == "external":
        x_in = builder.AddNamedSystem(prefix + "load_position", PassThrough(1))
        v_in = builder.AddNamedSystem(prefix + "load_velocity", PassThrough(1))
        xb, vb = x_in.get_output_port(), v_in.get_output_port()
        out["load_position_input"] = x_in.get_input_port()
        out["load_velocity_input"] = v_in.get_input_port()
    else:
        v_in = builder.AddNamedSystem(prefix + "load_velocity", PassThrough(1))
        integ = builder.AddNamedSystem(prefix + "load_position", Integrator(1))
        builder.Connect(v_in.get_output_port(), integ.get_input_port())
        xb, vb = integ.get_output_port(), v_in.get_output_port()
        out["load_velocity_input"] = v_in.get_input_port()
    builder.Connect(xb, s.GetInputPort("position_b"))
    builder.Connect(vb, s.GetInputPort("velocity_b"))
    out["load_position"], out["load_velocity"] = xb, vb
    return out


def export_load_inputs(builder: DiagramBuilder, load: dict):
    """Export the load-side inputs of :func:`add_spring_and_load`'s result ``load``:
    ``load_velocity`` (``"imposed"``), or ``load_position`` then ``load_velocity``
    (``"external"``); nothing for the other modes."""
    if "load_position_input" in load:
        builder.ExportInput(load["load_position_input"], "load_position")
    if "load_velocity_input" in load:
        builder.ExportInput(load["load_velocity_input"], "load_velocity")


def export_load_force(builder: DiagramBuilder, load: dict):
    """Export ``load_force`` [N] = the spring's ``force_b`` (on the load, +x) when the load is
    external; nothing for the other modes. Call it after the builder's other outputs so their
    indices do not move."""
    if "load_position_input" in load:
        builder.ExportOutput(load["spring"].GetOutputPort("force_b"), "load_force")


def check_sea_builder_args(where: str, params, params_class, controller: str,
                           sample_period, delay_steps, anti_windup, tracking_time) -> None:
    """The ESEA/HSEA builders' arguments, before any work: ``params`` of ``params_class``;
    ``sample_period`` and ``delay_steps`` only where the controller samples (they would be
    ignored otherwise), a number > 0 and an integer >= 0; ``tracking_time`` only with
    ``anti_windup="back_calculation"``, a number > 0. Errors name the argument."""
    from drake_actuators.params import check_instance, check_number
    check_instance(where, "params", params, params_class)
    if sample_period is not None:
        if controller != "sampled":
            raise ValueError(f"{where}: sample_period = {sample_period!r} is not allowed with "
                             f"controller = {controller!r}: only controller = 'sampled' samples "
                             "(the argument would be ignored)")
        check_number(where, "sample_period", sample_period, "s", positive=True)
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or delay_steps < 0:
        raise ValueError(f"{where}: delay_steps = {delay_steps!r} is not allowed: must be an "
                         "integer >= 0")
    if delay_steps and controller != "sampled":
        raise ValueError(f"{where}: delay_steps = {delay_steps!r} is not allowed with "
                         f"controller = {controller!r}: only controller = 'sampled' delays")
    if tracking_time is not None:
        if anti_windup != "back_calculation":
            raise ValueError(f"{where}: tracking_time = {tracking_time!r} is only used by "
                             f"anti_windup = 'back_calculation' (got anti_windup = "
                             f"{anti_windup!r}): the argument would be ignored")
        check_number(where, "tracking_time", tracking_time, "s", positive=True)


def add_force_controller(builder: DiagramBuilder, gains: PidGains, controller: str,
                         measurement, actuator_input, command_limit: float,
                         sample_period: float, delay_steps: int = 0,
                         command_name: str = "voltage", anti_windup: str | None = None,
                         tracking_time: float | None = None):
    """Close the force loop of a SEA: PID on (force_reference - measurement) -> actuator command.

    Parameters
    ----------
    builder : DiagramBuilder
    gains : PidGains
    controller : {"continuous", "sampled", "open_loop"}
        ``continuous``: the PID as a continuous LinearSystem (for linearization); ``sampled``: the
        discretized PID at ``sample_period`` with a zero-order hold, ``delay_steps`` of delay and the
        command saturated at +-``command_limit``; ``open_loop``: no controller, the command is
        exported as the input ``command_name``.
    measurement : OutputPort
        The sensed force [N].
    actuator_input : InputPort
        The actuator's command input (motor voltage, valve voltage).
    anti_windup : {None, "clamping", "back_calculation"}
        Anti-windup of the saturated sampled PID (:func:`drake_actuators.control.pid.add_pid`);
        ``None`` (default, the papers' controllers) has none. Only with ``controller="sampled"``
        (the continuous form has no saturation).
    tracking_time : float, optional
        T_t [s] of ``"back_calculation"``.

    The command is also available as the output of the PassThrough named ``command_name``, which
    the caller exports. Exports the input ``force_reference`` (closed loop) or ``command_name``.
    Returns the PassThrough.
    """
    if controller not in CONTROLLER_FORMS:
        raise ValueError(f"controller = {controller!r} is not allowed: must be one of "
                         f"{CONTROLLER_FORMS}")
    if (anti_windup is not None or tracking_time is not None) and controller != "sampled":
        raise ValueError(f"anti_windup = {anti_windup!r} needs controller = 'sampled' (got "
                         f"{controller!r}): only the sampled controller saturates its command "
                         f"at +-{command_limit:g}")
    cmd = builder.AddNamedSystem(command_name, PassThrough(1))
    builder.Connect(cmd.get_output_port(), actuator_input)
    if controller == "open_loop":
        builder.ExportInput(cmd.get_input_port(), command_name)
        return cmd
    sampled = controller == "sampled"
    pid = builder.AddNamedSystem("force_controller", make_pid_diagram(
        gains, form=controller, period=sample_period if sampled else None,
        delay_steps=delay_steps,
        output_limits=(-command_limit, command_limit) if sampled else None,
        **({} if anti_windup is None else dict(anti_windup=anti_windup,
                                               tracking_time=tracking_time))))
    builder.ExportInput(pid.GetInputPort("reference"), "force_reference")
    builder.Connect(measurement, pid.GetInputPort("measurement"))
    builder.Connect(pid.GetOutputPort("control"), cmd.get_input_port())
    return cmd


def export_sum(builder: DiagramBuilder, ports, name: str):
    """Export the sum of the size-1 output ``ports`` under ``name`` (an Adder named ``name_sum``)."""
    add = builder.AddNamedSystem(name + "_sum", Adder(len(ports), 1))
    for i, p in enumerate(ports):
        builder.Connect(p, add.get_input_port(i))
    builder.ExportOutput(add.get_output_port(), name)


def export_energy(builder: DiagramBuilder, stores, losses, load: dict):
    """Export ``stored_energy`` and ``loss_power``, adding the arm's when the load side has one."""
    stores, losses = list(stores), list(losses)
    if load.get("arm") is not None:
        stores.append(load["arm"].GetOutputPort("stored_energy"))
        losses.append(load["arm"].GetOutputPort("loss_power"))
    export_sum(builder, stores, "stored_energy")
    export_sum(builder, losses, "loss_power")
