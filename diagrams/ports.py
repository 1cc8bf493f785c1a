"""Which builder option provides which exported port: errors that say how to get a port.

A builder's exported ports depend on its mode (``build_esea(load_mode="external")`` has the load
inputs ``load_position``/``load_velocity`` and the output ``load_force``; the default
``load_mode="interface"`` has none of them). Every builder of :mod:`diagrams` records on the
diagram it returns (attribute ``build_info``, a :class:`BuildInfo`) the options it was built
with and the table of the ports that only some options export. A port lookup that fails
(:func:`analysis.linearization.linearize`, :func:`analysis.loop.loop_transfer`,
:func:`diagrams.multibody.add_joint_actuators`, :func:`missing_port_message`) then names the
mode that has the port, e.g.::

    esea (build_esea(controller='continuous', load_mode='interface')) has no input port
    'load_position'; its input ports are ['force_reference']. 'load_position' is exported with
    load_mode='external': build_esea(..., load_mode='external').

The attribute is plain Python: a ``Clone()`` or a compiled copy does not carry it (the message
then lists the ports only).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["BuildInfo", "annotate", "connect", "port_hint", "missing_port_message", "port_names",
           "SEA_PORTS", "SEA_JOINT_DRIVE", "SEL_PORTS", "SEL_JOINT_DRIVE", "CPEA_PORTS",
           "PREHYDRA_PORTS"]


def _fmt_options(opts: dict) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in opts.items())


@dataclass(frozen=True)
class BuildInfo:
    """How a diagram was built and which options export which ports.

    Attributes
    ----------
    builder : str
        The builder's name, e.g. ``"build_esea"``.
    options : dict
        The options it was built with (after defaults and overrides were merged); a key
        ``"params.<field>"`` is a field of the builder's parameters.
    providers : dict
        ``{(kind, port name): {option: allowed values}}`` with kind ``"input"``/``"output"``:
        the port exists when every listed option takes one of its values. Ports that every
        mode has are not listed.
    joint_drive : str or None
        How to drive a MultibodyPlant joint with this actuator (a recipe), if it can.
    """

    builder: str
    options: dict
    providers: dict = field(default_factory=dict)
    joint_drive: str | None = None

    def describe(self) -> str:
        return f"{self.builder}({_fmt_options(self.options)})"

    def hint(self, name: str, kind: str) -> str:
        """A sentence naming the options that export port ``name`` (``""`` if none known)."""
        need = self.providers.get((kind, name))
        if need is None:
            return ""
        parts = []
        for opt, values in need.items():
            vals = tuple(values)
            if len(vals) == 1:
                parts.append(f"{opt}={vals[0]!r}")
            else:
                parts.append(f"{opt} in {vals!r}")
        call = {opt: tuple(v)[0] for opt, v in need.items()
                if self.options.get(opt) not in tuple(v)}
        kw = {k: v for k, v in call.items() if not k.startswith("params.")}
        pr = {k[len("params."):]: v for k, v in call.items() if k.startswith("params.")}
        args = ([f"params.replace({_fmt_options(pr)})"] if pr else []) + \
            ([_fmt_options(kw)] if kw else [])
        fix = f": {self.builder}({', '.join(args) if pr else '..., ' + args[0]})" if call else ""
        return f" {kind.capitalize()} {name!r} is exported with {' and '.join(parts)}{fix}."


def annotate(diagram, builder: str, options: dict, providers: dict | None = None,
             joint_drive: str | None = None):
    """Record a :class:`BuildInfo` on ``diagram`` (attribute ``build_info``); returns it."""
    diagram.build_info = BuildInfo(builder, dict(options), dict(providers or {}), joint_drive)
    return diagram


def connect(builder, source, target, ports) -> None:
    """Connect output ports of ``source`` to input ports of ``target`` in ``builder``: ``ports``
    a list of names both share, or a mapping {output name: input name} (wired in its order)."""
    pairs = ports.items() if isinstance(ports, dict) else ((n, n) for n in ports)
    for out, inp in pairs:
        builder.Connect(source.GetOutputPort(out), target.GetInputPort(inp))


def port_names(system, kind: str) -> list[str]:
    """The names of ``system``'s input (``kind="input"``) or output ports, in order."""
    if kind == "input":
        return [system.get_input_port(i).get_name() for i in range(system.num_input_ports())]
    return [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]


def port_hint(system, name: str, kind: str) -> str:
    """The :meth:`BuildInfo.hint` of ``system`` for port ``name`` (``""`` without build info)."""
    info = getattr(system, "build_info", None)
    return info.hint(name, kind) if isinstance(info, BuildInfo) else ""


def missing_port_message(system, name: str, kind: str, what: str | None = None) -> str:
    """``"<system> has no <kind> port '<name>'; its <kind> ports are [...]."`` plus the builder
    option that exports it, when the system carries a :class:`BuildInfo`."""
    info = getattr(system, "build_info", None)
    who = what or repr(system.get_name())
    if isinstance(info, BuildInfo):
        who += f" ({info.describe()})"
    return (f"{who} has no {kind} port {name!r}; its {kind} ports are "
            f"{port_names(system, kind)}.{port_hint(system, name, kind)}")


_CLOSED = ("continuous", "sampled")

#: Ports of :func:`diagrams.esea.build_esea` and :func:`diagrams.hsea.build_hsea` by mode.
SEA_PORTS = {
    ("input", "force_reference"): {"controller": _CLOSED},
    ("input", "voltage"): {"controller": ("open_loop",)},
    ("input", "load_velocity"): {"load_mode": ("imposed", "external")},
    ("input", "load_position"): {"load_mode": ("external",)},
    ("output", "load_force"): {"load_mode": ("external",)},
}

#: How a linear SEA drives a MultibodyPlant joint.
SEA_JOINT_DRIVE = (
    "a MultibodyPlant joint is driven through load_mode='external' ({builder}(params, "
    "load_mode='external'), which needs no arm) and JointDrive({name}, torque_output="
    "'load_force', angle_input='load_position', velocity_input='load_velocity', "
    "gear_ratio=<moment arm [m/rad], or 1 for a prismatic joint>)")

#: Ports of :func:`diagrams.sel.build_sel` by mode.
SEL_PORTS = {
    ("input", "torque_reference"): {"controller": ("force",)},
    ("input", "equilibrium_angle"): {"controller": ("impedance",)},
    ("input", "motor_torque"): {"controller": ("open_loop",)},
    ("input", "surface_angle"): {"link": ("internal",)},
    ("input", "perturbation_torque"): {"link": ("internal",)},
    ("input", "link_angle"): {"link": ("multibody",), "params.config": ("sea",)},
    ("input", "link_angular_velocity"): {"link": ("multibody",), "params.config": ("sea",)},
    ("output", "link_torque_on_load"): {"link": ("multibody",), "params.config": ("sea",)},
    ("output", "environment_torque"): {"link": ("internal",)},
    ("output", "in_contact"): {"link": ("internal",)},
    ("output", "link_angle"): {"link": ("internal",)},
    ("output", "link_angular_velocity"): {"link": ("internal",)},
}

#: How the SEL/SEA drives a MultibodyPlant joint.
SEL_JOINT_DRIVE = (
    "a MultibodyPlant joint is driven by the SEA without its rigid link: build_sel(params."
    "replace(config='sea'), link='multibody') and JointDrive(actuator) (its default ports "
    "link_torque_on_load, link_angle, link_angular_velocity), or diagrams.multibody."
    "build_sea_on_multibody")

#: Ports of :func:`diagrams.cpea.build_cpea` by mode.
CPEA_PORTS = {
    ("input", "current_command"): {"controller": ("open_loop",)},
    ("input", "angle_reference"): {"controller": ("sampled", "continuous", "ilc")},
    ("input", "external_torque"): {"external_torque": (True,), "load": ("leaf", "none")},
    ("output", "learned_input"): {"controller": ("ilc",)},
    ("output", "angle_command"): {"controller": ("ilc",)},
    ("output", "ilc_last_rmse"): {"controller": ("ilc",)},
}

#: Ports of :func:`diagrams.prehydra.build_prehydra` by mode.
PREHYDRA_PORTS = {
    ("input", "force_reference"): {"controller": ("force",)},
    ("input", "angle_reference"): {"controller": ("motion",)},
    ("input", "velocity_command"): {"controller": ("open_loop",)},
    ("input", "pendulum_angular_velocity"): {"load": ("imposed",)},
    ("output", "force_reference"): {"controller": ("motion",)},
    ("output", "feedforward"): {"controller": ("motion",)},
}
