"""Loop transfer functions of any diagram, broken at a named signal.

:func:`loop_transfer` opens a feedback loop of a built Diagram at one signal -- an output port of
a subsystem that feeds input ports of others -- and linearizes the open loop::

          injected u_i                          return u_r
      ---->[consumer inputs] --> ... the rest of the loop ... --> [producer output]---->
                                                                      (cut here)

The open loop is a **copy of the diagram with that connection cut**: every subsystem is cloned
(``System.Clone()``, i.e. scalar conversion) into a new diagram of the same structure, the
consumers of the signal are fed from a new exported input ``loop_injection`` and the producer's
output is exported as ``loop_return``. Nothing else changes: the subsystems keep their order and
names, so the state vector, the state owners' paths and the other exported ports are those of
the original. The copy is linearized with :func:`analysis.linearization.linearize` at the operating
point of the *original* diagram (:func:`analysis.linearization.operating_context` of ``at``), with
``loop_injection`` held at the value the signal has there, so the open loop is linearized at
exactly the closed loop's point (an equilibrium of one is an equilibrium of the other).

Sign convention: ``L(s) = -u_r(s) / u_i(s)``. For a negative-feedback loop (a controller acting on
``reference - measurement``) this is the usual loop transfer function -- ``L = C G`` for the
ESEA broken at its armature voltage -- so :func:`analysis.frequency.margins`, python-control's
``nyquist_plot`` (encirclements of -1) and ``feedback(L, 1)`` apply to it as they stand.

Where the signal is inside a sub-diagram (``at="force_controller/pid_C.y0"``) the sub-diagrams
on the way to it are rebuilt the same way, and an exported output of a sub-diagram fed by the
signal counts as a consumer (the signal leaves the sub-diagram through it). At the top level
the diagram's own exported outputs are observations, not part of a loop: they keep the
producer's value (the return).
"""

from __future__ import annotations

from typing import Mapping

import control
import numpy as np
from pydrake.systems.framework import (Diagram, DiagramBuilder, InputPortIndex, OutputPort,
                                       OutputPortIndex)
from pydrake.systems.primitives import PassThrough

from .linearization import linearize, operating_context, port_help
from simulation.introspection import get_all_discrete_state, walk

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

__all__ = ["loop_transfer", "break_loop", "INJECTION", "RETURN"]

#: Names of the ports the cut copy exports: the injected signal (input) and its return (output).
INJECTION, RETURN = "loop_injection", "loop_return"


def _path_of(diagram, system):
    """The '/'-joined path of ``system`` in ``diagram`` and the chain of systems to it."""
    for path, sub in walk(diagram):
        if sub is system:
            chain, cur = [], diagram
            for part in path.split("/"):
                cur = cur.GetSubsystemByName(part)
                chain.append(cur)
            return path, chain
    raise ValueError(f"system {system.get_name()!r} is not part of diagram "
                     f"{diagram.get_name()!r}")


def _output_ports(system):
    return [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]


def _resolve(diagram, at):
    """(producer system, output port index, chain of systems from the root, description)."""
    if isinstance(at, OutputPort):
        sys_ = at.get_system()
        if sys_ is diagram:
            at = at.get_name()
        else:
            path, chain = _path_of(diagram, sys_)
            return sys_, int(at.get_index()), chain, f"{path}.{at.get_name()}"
    if isinstance(at, tuple) and len(at) == 2:
        at = f"{at[0]}.{at[1]}"
    if not isinstance(at, str):
        raise TypeError(f"at must be a signal name 'subsystem.port' (or an exported output name, "
                        f"or an OutputPort), got {type(at).__name__}")
    exported = _output_ports(diagram)
    if at in exported:                  # an exported output: the signal it exports
        sys_, k = diagram.get_output_port_locator(diagram.GetOutputPort(at).get_index())
        path, chain = _path_of(diagram, sys_)
        return sys_, int(k), chain, f"{path}.{sys_.get_output_port(int(k)).get_name()}"
    sysname, dot, port = at.rpartition(".")
    if not dot:
        raise ValueError(f"at = {at!r} is neither an exported output of {diagram.get_name()!r} "
                         f"({exported}) nor a signal 'subsystem.port' (subsystem path with "
                         f"'/').{port_help(diagram, [at], 'output')}")
    from simulation.introspection import find_subsystem
    sys_ = find_subsystem(diagram, sysname)
    names = _output_ports(sys_)
    if port not in names:
        raise ValueError(f"subsystem {sysname!r} has no output port {port!r}; its output ports "
                         f"are {names}")
    path, chain = _path_of(diagram, sys_)
    return sys_, names.index(port), chain, f"{path}.{port}"


def _consumers(diagram, producer, k):
    """Input ports (system, index) of ``diagram``'s subsystems fed by ``producer`` output k."""
    return [(dst, int(i)) for (dst, i), (src, j) in diagram.connection_map().items()
            if src is producer and int(j) == k]


def _input_spec(sys_, i):
    return f"{sys_.get_name()}.{sys_.get_input_port(i).get_name()}"


def _copy(diagram, chain, producer, k, to, top):
    """A copy of ``diagram`` with the signal (producer, k) cut; see the module docstring.

    ``chain``: the systems from ``diagram``'s child down to the producer. Returns
    (new diagram, list of the cut consumers as text)."""
    b = DiagramBuilder()
    new, cut = {}, []
    child = chain[0]
    for sub in diagram.GetSystems():
        if sub is child and len(chain) > 1:
            copy, cut = _copy(sub, chain[1:], producer, k, to, top=False)
        else:
            try:
                copy = sub.Clone()
            except Exception as err:
                raise ValueError(f"loop_transfer: subsystem {sub.get_name()!r} "
                                 f"({type(sub).__name__}) cannot be copied (it does not support "
                                 f"scalar conversion: {err}); the loop cannot be cut in a copy"
                                 ) from err
        copy.set_name(sub.get_name())
        new[id(sub)] = b.AddSystem(copy)
    level_has_producer = len(chain) == 1
    inj = None
    if level_has_producer:
        size = producer.get_output_port(k).size()
        inj = b.AddSystem(PassThrough(size))
        inj.set_name("_loop_injection")
        targets = _consumers(diagram, producer, k)
        if to is not None:
            wanted = set(to)
            names = [_input_spec(s, i) for s, i in targets]
            unknown = sorted(wanted - set(names))
            if unknown:
                raise ValueError(f"to = {unknown}: not fed by the signal; it feeds {names}")
            targets = [(s, i) for s, i in targets if _input_spec(s, i) in wanted]
        cut_set = {(id(s), i) for s, i in targets}
        cut += [_input_spec(s, i) for s, i in targets]
    else:
        cut_set = set()
    for (dst, i), (src, j) in diagram.connection_map().items():
        dst_new = new[id(dst)].get_input_port(int(i))
        if (id(dst), int(i)) in cut_set:
            b.Connect(inj.get_output_port(), dst_new)
        else:
            b.Connect(new[id(src)].get_output_port(int(j)), dst_new)
    for n in range(diagram.num_input_ports()):
        name = diagram.get_input_port(n).get_name()
        locs = diagram.GetInputPortLocators(InputPortIndex(n))
        b.ExportInput(new[id(locs[0][0])].get_input_port(int(locs[0][1])), name)
        for s, i in locs[1:]:
            b.ConnectInput(name, new[id(s)].get_input_port(int(i)))
    for n in range(diagram.num_output_ports()):
        name = diagram.get_output_port(n).get_name()
        s, j = diagram.get_output_port_locator(OutputPortIndex(n))
        if level_has_producer and not top and s is producer and int(j) == k and to is None:
            b.ExportOutput(inj.get_output_port(), name)       # the signal leaves through it
            cut.append(f"{diagram.get_name()} output {name!r}")
        else:
            b.ExportOutput(new[id(s)].get_output_port(int(j)), name)
    if level_has_producer:
        b.ExportInput(inj.get_input_port(), INJECTION)
        b.ExportOutput(new[id(producer)].get_output_port(k), RETURN)
    else:
        b.ExportInput(new[id(child)].GetInputPort(INJECTION), INJECTION)
        b.ExportOutput(new[id(child)].GetOutputPort(RETURN), RETURN)
    d = b.Build()
    d.set_name(diagram.get_name())
    return d, cut


def break_loop(diagram: Diagram, at: str | OutputPort, to: str | Sequence[str] | None = None
               ) -> tuple[Diagram, dict[str, Any]]:
    """A copy of ``diagram`` with the signal ``at`` cut (see :func:`loop_transfer`).

    Returns ``(copy, info)``: the copy has every port of ``diagram`` plus the input
    :data:`INJECTION` (feeding the cut consumers) and the output :data:`RETURN` (the producer's
    output); ``info`` is a dict with ``signal`` (the resolved ``'path.port'``), ``cut`` (the
    consumers now fed by the injection), ``producer`` and ``port_index``.
    """
    if not isinstance(diagram, Diagram):
        raise TypeError(f"loop_transfer() needs a pydrake Diagram, got {type(diagram).__name__}")
    for n in (INJECTION, RETURN):
        if diagram.HasInputPort(n) or diagram.HasOutputPort(n):
            raise ValueError(f"diagram {diagram.get_name()!r} already has a port named {n!r}")
    producer, k, chain, signal = _resolve(diagram, at)
    to = None if to is None else ([to] if isinstance(to, str) else list(to))
    copy, cut = _copy(diagram, chain, producer, k, to, top=True)
    if not cut:
        raise ValueError(f"signal {signal!r} feeds no input port inside {diagram.get_name()!r}: "
                         "there is no loop to break there")
    return copy, {"signal": signal, "cut": cut, "producer": producer, "port_index": k}


def _reaches(A, B, C, D) -> bool:
    """Whether the injection reaches the return structurally (exact zeros: no path)."""
    if np.any(D != 0):
        return True
    n = A.shape[0]
    if n == 0:
        return False
    reach = np.any(B != 0, axis=1)
    An = A != 0
    for _ in range(n):
        nxt = reach | np.any(An[:, reach], axis=1)
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    return bool(np.any(C[:, reach] != 0))


def loop_transfer(diagram: Diagram, at: str | OutputPort, to: str | Sequence[str] | None = None,
                  operating_point: Mapping | None = None,
                  equilibrium: str = "require", tol: float = 1e-6) -> control.StateSpace:
    """The open loop of ``diagram`` broken at the signal ``at``, linearized: ``L = -u_r / u_i``.

    Parameters
    ----------
    diagram : pydrake Diagram
        The closed loop (continuous, or discrete with one rate: what
        :func:`analysis.linearization.linearize` takes). It is not modified.
    at : str or OutputPort
        The signal: ``"subsystem.port"`` (an output port of a subsystem; nested subsystems as a
        path ``"outer/inner.port"`` or a unique bare name), the name of an exported output of
        ``diagram`` (the signal it exports, e.g. the ESEA's ``"voltage"``), or an OutputPort.
    to : str or list of str, optional
        Cut only the connections into these consumers (``"subsystem.port"`` input ports at the
        signal's level); default every input the signal feeds.
    operating_point : dict, optional
        ``{'inputs': ..., 'state': ..., 'time': ...}`` of the closed loop, as ``at`` of
        :func:`analysis.linearization.linearize` (inputs not given are 0, the state the default).
    equilibrium, tol
        As in :func:`analysis.linearization.linearize` (``'require'``: the point must be an
        equilibrium; ``'taylor'``: a first-order Taylor approximation anywhere).

    Returns
    -------
    control.StateSpace
        ``L`` from the injected signal to minus its return, with the states of the diagram
        (input/output labels ``"<path>:<port> (injected)"``, ``"-<path>:<port> (return)"``).
        Attributes: ``signal`` (the resolved ``'path.port'``), ``cut`` (the consumers fed by
        the injection), ``linearization`` and ``operating_point`` as in ``linearize``
        (``operating_point['signal']`` is the signal's value there).

    Raises
    ------
    ValueError
        An unknown signal (the ports are listed), a signal that feeds nothing, or one whose
        return does not depend on the injection (it is on no loop); everything
        :func:`analysis.linearization.linearize` raises.

    Examples
    --------
    >>> from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
    >>> from diagrams.esea import build_esea
    >>> from analysis.frequency import margins
    >>> L = loop_transfer(build_esea(LEAL_JUNIOR_2016_ESEA), at="voltage")   # C(s) G(s) of the ESEA
    >>> round(margins(L)["phase_margin_deg"])
    65
    """
    from drake_actuators.params import check_number
    check_number("loop_transfer()", "tol", tol, positive=True)
    copy, info = break_loop(diagram, at, to)
    ctx = operating_context(diagram, operating_point)
    producer, k = info["producer"], info["port_index"]
    u0 = np.asarray(producer.get_output_port(k).Eval(producer.GetMyContextFromRoot(ctx)),
                    dtype=float).ravel()
    op = dict(operating_point or {})
    inputs = dict(op.get("inputs") or {})
    inputs[INJECTION] = u0
    x0 = np.concatenate([ctx.get_continuous_state_vector().CopyToVector(),
                         get_all_discrete_state(ctx)])
    G = linearize(copy, INJECTION, RETURN,
                  at={"inputs": inputs, "state": x0, "time": ctx.get_time()},
                  equilibrium=equilibrium, tol=tol)
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    if not _reaches(A, B, C, D):
        raise ValueError(f"signal {info['signal']!r} is on no feedback loop: its return does not "
                         f"depend on the injected value (cut: {info['cut']})")
    size = u0.size
    sig = info["signal"].replace(".", ":")        # python-control refuses '.' in names
    lab = [sig] if size == 1 else [f"{sig}[{i}]" for i in range(size)]
    L = control.ss(A, -B, C, -D, G.dt, states=G.state_labels,
                   inputs=[f"{s} (injected)" for s in lab], outputs=[f"-{s} (return)" for s in lab],
                   name=f"L@{sig}")
    L.signal, L.cut = info["signal"], info["cut"]
    L.linearization = G.linearization
    L.operating_point = dict(G.operating_point, signal=u0)
    L.operating_point["inputs"].pop(INJECTION, None)
    return L
