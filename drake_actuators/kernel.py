"""The component kernel: the Drake bookkeeping every scalar-generic component repeats, in one place.

A component of this library is a ``LeafSystem_[T]`` templated on the scalar type (float,
``AutoDiffXd``, symbolic ``Expression``) with pydrake's
:class:`~pydrake.systems.scalar_conversion.TemplateSystem`. Written by hand, each one repeats the
same lines: a ``_construct_copy`` that replays the constructor for scalar conversion and
``Clone``, the check that its parameters are of the right class, and nothing that tells a tool
*which* component with *which* parameters a leaf is. :func:`component` owns that::

    @component("ArmJoint_", scope=sys.modules[__name__], params=ArmJointParams)
    def ArmJoint_(T):
        class Impl(LeafSystem_[T]):
            def _construct(self, params: ArmJointParams, converter=None):
                ...                     # state, ports, the law: self.params is set
        return Impl

The decorated template is an ordinary ``TemplateSystem`` (``ArmJoint_[float]``,
``ArmJoint_[None]``, ``ToAutoDiffXd``, ``ToSymbolic`` as before). The kernel adds to ``Impl``:

* the opening: ``LeafSystem_[T].__init__(self, converter)`` and, with ``params=``,
  ``self.params = <the parameters argument>`` before ``_construct`` runs, so a component's
  ``_construct`` starts with its state and ports (``component(..., opening=False)``: the
  component does both itself -- another base initialisation, parameters computed from its
  arguments);
* the construction record: the arguments ``_construct`` was called with (``converter``
  excluded), kept on the instance, so
* ``_construct_copy`` -- the copy constructor the scalar conversion calls -- is generated: it
  calls ``_construct`` again with the recorded arguments (a component defining its own keeps it);
* with ``params=SomeParams``: the parameters argument (the first positional one, or the keyword
  ``params``) must be an instance of that class, else a ``TypeError`` naming the component, the
  class wanted and the class given -- before any port is declared;
* :meth:`component_key` -- ``(class, args, kwargs)``, hashable when every argument is (the
  frozen ``Params`` dataclasses are), ``None`` otherwise. Two leaves with the same key are the
  same law: their class and every constructor argument agree. The compiled path
  (:mod:`simulation.compiled`) uses it to check each distinct component's symbolic form
  against its float law once per process rather than once per diagram (the check was 60 % of
  compiling the arm-collision diagram).

A component's law is thus a pure function of ``component_key()`` and its context: the property
both the scalar conversion and the compiled path rely on. A component must not read mutable
global state in its law, or change its own attributes after construction.

Three helpers replace the small methods components wrote again and again under other names
(``_out``, ``_make``, ``_make_calc``, ``_state_calc``, ``_x``):

* :func:`scalar_output` -- ``scalar_output(fn)`` is the calc callback of a size-1
  ``DeclareVectorOutputPort`` that writes ``fn(context)``::

      self.DeclareVectorOutputPort("moment_arm", 1, scalar_output(self._r))

* :func:`keyed_output` -- ``keyed_output(law, key)`` writes ``law(context)[key]``, for a
  component whose law returns all its outputs at once (a dict, or a tuple indexed by number)::

      for name in ["force", "stored_energy", "loss_power"]:
          self.DeclareVectorOutputPort(name, 1, keyed_output(self.law, name))

* :func:`continuous_state` -- ``continuous_state(context)``: the continuous state as a tuple
  ``(x_0, x_1, ...)`` of scalars of the system's type, for the law to unpack.

One declares a component's input ports in one line:

* :func:`vector_inputs` -- ``self._q, self._w, self._f = vector_inputs(self, ["angle",
  "angular_velocity", "force"])``: size-1 input ports in order (a dict ``{name: size}`` for
  other sizes), returned for the law to ``Eval``; the standard motion inputs of a rotary
  component are ``["angle", "angular_velocity"]``, of a linear one ``["position", "velocity"]``.

Three declare a component's output ports in one line each, with the dependencies Drake needs to
tell state outputs from direct feedthrough:

* :func:`state_outputs` -- ``state_outputs(self, ["angle", "angular_velocity", "current"])``:
  output ``i`` is continuous state ``i``, depending on the state only;
* :func:`law_outputs` -- ``law_outputs(self, self._law, ["torque", "stored_energy",
  "loss_power"])``: each port writes one entry of the dict the law returns (``depends=``: what
  the law reads; a dict ``{port: law key}`` names a port otherwise than its entry);
* :func:`discrete_outputs` -- ``discrete_outputs(self, self._xd, {"current_command": 1,
  "voltage": (5, 6)})``: ports that are entries of a discrete state group, depending on the
  discrete state only.

Parameters are declared once with unit, bound and doc as field metadata
(:func:`drake_actuators.params.param`, :func:`drake_actuators.params.parameters`), which also
write the parameter class's ``Attributes`` docstring and check every bound.

They only move where the same operations are written: a component's values do not change.
"""

from __future__ import annotations

import inspect

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

__all__ = ["component", "component_key", "continuous_state", "discrete_outputs",
           "keyed_output", "law_outputs", "scalar_output", "state_outputs", "vector_inputs"]


def component_key(system):
    """The hashable identity of a kernel component (``None`` for any other system, or when an
    argument is unhashable): equal keys mean the same class and constructor arguments."""
    fn = getattr(system, "component_key", None)
    return fn() if callable(fn) else None


def scalar_output(fn):
    """The calc callback of a size-1 output port that writes ``fn(context)`` (a scalar of the
    system's type) into the port's value."""
    def calc(context, out):
        out.SetAtIndex(0, fn(context))
    return calc


def keyed_output(law, key):
    """The calc callback of a size-1 output port that writes ``law(context)[key]``: one entry of
    the dict (or tuple) ``law`` returns."""
    def calc(context, out):
        values = law(context)
        try:
            out.SetAtIndex(0, values[key])
        except (KeyError, IndexError):
            have = sorted(values) if isinstance(values, dict) else f"{len(values)} entries"
            name = getattr(law, "__qualname__", repr(law))
            raise KeyError(f"output port calc: the law {name} returned no entry {key!r} "
                           f"(it returns {have}); declare the port with one of those keys, "
                           "or map the port name to one ({port: key})") from None
    return calc


def continuous_state(context):
    """The continuous state of ``context`` as a tuple of its scalars ``(x_0, x_1, ...)``."""
    x = context.get_continuous_state_vector()
    return tuple(map(x.GetAtIndex, range(x.size())))


def vector_inputs(system, names):
    """Declare one vector input port per entry of ``names``, in order, and return the ports.
    ``names``: a list of port names (each port of size 1), or a dict ``{name: size}``
    (``{"voltage": 2, "angle": 1}``). The input-side counterpart of :func:`state_outputs` and
    :func:`law_outputs`: ``self._x, self._v = vector_inputs(self, ["position", "velocity"])``."""
    sizes = names if isinstance(names, dict) else {name: 1 for name in names}
    return [system.DeclareVectorInputPort(name, size) for name, size in sizes.items()]


def _tickets(system, depends):
    if depends is None:
        return None
    if depends == "state":
        return {system.all_state_ticket()}
    return set(depends)


def state_outputs(system, names, depends="state"):
    """Declare one size-1 output port per continuous state, in order: ``names[i]`` writes
    ``x_i``. ``depends``: ``"state"`` (the default: the outputs depend on the state only, so they
    carry no direct feedthrough), ``None`` (Drake's default, every source) or a set of tickets.
    Returns the ports."""
    tickets = _tickets(system, depends)
    extra = {} if tickets is None else {"prerequisites_of_calc": tickets}
    return [system.DeclareVectorOutputPort(name, 1, _state_entry(i), **extra)
            for i, name in enumerate(names)]


def _state_entry(i):
    # reads x_i alone: a port read does not build the whole state tuple (the CPEA gait run read
    # its state ports 343,000 times, 1.7 s of 12 s CPU, through continuous_state)
    def calc(context, out):
        out.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(i))
    return calc


def law_outputs(system, law, names, depends="state"):
    """Declare one size-1 output port per name, each writing ``law(context)[name]``: a
    component whose law returns its outputs together (a dict) declares them in one line.
    ``names``: a list of port names that are the law's keys, or a dict ``{port name: law key}``
    for ports named otherwise than the law's entry (``{"covering_compression": "compression"}``).
    ``depends`` as for :func:`state_outputs`: what ``law`` reads (``"state"``, ``None`` for
    every source, or a set of tickets such as ``{self.all_state_ticket(), port.ticket()}``).
    Returns the ports."""
    tickets = _tickets(system, depends)
    extra = {} if tickets is None else {"prerequisites_of_calc": tickets}
    keys = names if isinstance(names, dict) else {name: name for name in names}
    return [system.DeclareVectorOutputPort(name, 1, keyed_output(law, key), **extra)
            for name, key in keys.items()]


def discrete_outputs(system, group, names):
    """Declare one output port per entry of ``names`` (``{port name: index}``, in order), each
    writing entries of the discrete state group ``group`` (the index ``DeclareDiscreteState``
    returned): an ``int`` index gives a size-1 port, a tuple of indices a port of that size
    (``{"voltage": (5, 6)}``). The ports depend on the discrete state only (prerequisite
    ``xd_ticket()``), so they carry no direct feedthrough. Returns the ports."""
    def calc_of(idx):
        def calc(context, out):
            x = context.get_discrete_state(group)
            for i, j in enumerate(idx):
                out.SetAtIndex(i, x.GetAtIndex(j))
        return calc
    ports = []
    for name, idx in names.items():
        idx = (idx,) if isinstance(idx, int) else tuple(idx)
        ports.append(system.DeclareVectorOutputPort(name, len(idx), calc_of(idx),
                                                    prerequisites_of_calc={system.xd_ticket()}))
    return ports


def component(name: str, *, scope, params: type | None = None, T_list=None,
              opening: bool = True):
    """Decorate a template function ``f(T) -> Impl`` into a ``TemplateSystem`` named ``name``
    (in module ``scope``) with the kernel's bookkeeping (see the module docstring).

    ``Impl`` derives from ``LeafSystem_[T]`` and defines ``_construct(self, ..., converter=None)``
    (it may omit ``_construct_copy``). ``params``: the class the parameters argument (the first
    after ``self``, positional or by its name) must be an instance of. ``T_list``: as for
    ``TemplateSystem.define`` (default: float, AutoDiffXd, Expression).

    ``opening`` (default True): before ``_construct`` runs, the kernel calls
    ``LeafSystem_[T].__init__(self, converter)`` and, with ``params=``, sets ``self.params`` to
    the parameters argument, so ``_construct`` starts with its state and ports.
    ``opening=False``: ``_construct`` does both itself (a different base initialisation,
    parameters computed from the arguments).
    """
    short = name.rstrip("_")

    def decorate(template):
        def instantiate(T):
            Impl = template(T)
            construct = Impl.__dict__.get("_construct")
            if construct is None:
                raise TypeError(f"component {short}: its class must define _construct")
            base_init = LeafSystem_[T].__init__
            # the parameters argument: the first after self (its name and default)
            first = next(iter(list(inspect.signature(construct).parameters.values())[1:]), None)
            first_name = first.name if first is not None else None
            first_default = _DEFAULT if first is None or first.default is first.empty \
                else first.default

            def _construct(self, *args, converter=None, **kwargs):
                given = args[0] if args else kwargs.get(first_name, first_default)
                if params is not None and given is not _DEFAULT \
                        and not isinstance(given, params):
                    raise TypeError(f"{short}: params must be {params.__name__}, got "
                                    f"{type(given).__name__}")
                self._construction = (args, kwargs)
                if opening:
                    base_init(self, converter)
                    if params is not None and given is not _DEFAULT:
                        self.params = given
                construct(self, *args, converter=converter, **kwargs)

            def _construct_copy(self, other, converter=None):
                args, kwargs = other._construction
                _construct(self, *args, converter=converter, **kwargs)

            def component_key(self):
                args, kwargs = self._construction
                # the instantiation's module and name ("ArmJoint_[float]"): a key never
                # equates a float leaf with its AutoDiffXd or Expression conversion
                cls = type(self)
                key = (cls.__module__, cls.__qualname__, args, tuple(sorted(kwargs.items())))
                try:
                    hash(key)
                except TypeError:
                    return None
                return key

            _construct.__doc__ = construct.__doc__
            Impl._construct = _construct
            if "_construct_copy" not in Impl.__dict__:
                Impl._construct_copy = _construct_copy
            Impl.component_key = component_key
            return Impl

        instantiate.__name__ = getattr(template, "__name__", name)
        instantiate.__doc__ = template.__doc__
        kw = {} if T_list is None else {"T_list": T_list}
        return TemplateSystem.define(name, scope=scope, **kw)(instantiate)

    return decorate


_DEFAULT = object()
