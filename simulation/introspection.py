"""Introspection of built Diagrams: exported port names, subsystems by name or path, which leaf
owns which slice of the state vector, and setting a (sub)system's initial state.

These are the helpers that both the diagrams (operating points, state vectors) and the analysis
(simulate, diagnostics, linearize) need, so they live below both, in the run machinery:
``analysis -> diagrams -> simulation -> drake_actuators`` and never back. :mod:`simulation.simulator` re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from pydrake.systems.framework import Diagram, PortDataType

from simulation.compiled import get_all_discrete_state, set_all_discrete_state

__all__ = ["is_vector_port", "vector_input_names", "vector_output_names", "walk", "walk_contexts",
           "find_subsystem", "StateOwner", "state_owners", "owner_of", "set_initial_state",
           "get_all_discrete_state", "set_all_discrete_state"]



def is_vector_port(port) -> bool:
    """True for a vector-valued port (an abstract one cannot be logged or fixed to numbers)."""
    return port.get_data_type() == PortDataType.kVectorValued


def vector_input_names(diagram) -> list[str]:
    """Names of the exported vector-valued input ports of ``diagram``, in port order."""
    return [diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())
            if is_vector_port(diagram.get_input_port(i))]


def vector_output_names(diagram) -> list[str]:
    """Names of the exported vector-valued output ports of ``diagram``, in port order."""
    return [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())
            if is_vector_port(diagram.get_output_port(i))]


def walk(system, prefix=""):
    """Yield (path, system) for ``system``'s subsystems, depth first; paths joined with '/'."""
    if isinstance(system, Diagram):
        for sub in system.GetSystems():
            path = f"{prefix}{sub.get_name()}"
            yield path, sub
            if isinstance(sub, Diagram):
                yield from walk(sub, path + "/")


def walk_contexts(diagram, ctx, prefix=""):
    """Like :func:`walk` but also yield each subsystem's context, found from ``diagram``'s ``ctx``
    (works whether or not ``diagram`` is itself nested in a larger diagram)."""
    for sub in diagram.GetSystems():
        path = f"{prefix}{sub.get_name()}"
        sc = diagram.GetSubsystemContext(sub, ctx)
        yield path, sub, sc
        if isinstance(sub, Diagram):
            yield from walk_contexts(sub, sc, path + "/")


def find_subsystem(diagram, name: str):
    """Return the subsystem of ``diagram`` (at any depth) called ``name``.

    ``name`` is either a path ``"outer/inner/leaf"`` relative to ``diagram`` or a bare system name
    that is unique in the tree. Raises ValueError listing the names otherwise.
    """
    items = list(walk(diagram))
    for path, sub in items:
        if path == name:
            return sub
    matches = [sub for path, sub in items if sub.get_name() == name]
    if len(matches) == 1:
        return matches[0]
    if len(matches) > 1:
        raise ValueError(f"subsystem name {name!r} is ambiguous; use a path among "
                         f"{[p for p, s in items if s.get_name() == name]}")
    raise ValueError(f"no subsystem named {name!r}; available: {[p for p, _ in items]}")


@dataclass(frozen=True)
class StateOwner:
    """Which leaf system owns a slice of a diagram's state vector."""

    path: str        #: leaf path relative to the diagram ('/'-joined names)
    start: int       #: first global index in the diagram's state vector
    size: int        #: number of states owned
    kind: str        #: 'continuous' or 'discrete'

    def locate(self, global_index: int) -> int:
        return global_index - self.start


def state_owners(diagram, kind: str = "continuous") -> list[StateOwner]:
    """Map the diagram's state to leaf systems; ``kind`` is 'continuous' or 'discrete' (all
    discrete groups concatenated).

    The map is measured, not assumed: the root state is set to 0, 1, 2, ... on a scratch context
    and each leaf's sub-context is read back.
    """
    ctx = diagram.CreateDefaultContext()
    if kind == "continuous":
        n = ctx.num_continuous_states()
        if n == 0:
            return []
        ctx.SetContinuousState(np.arange(n, dtype=float))
    elif kind == "discrete":
        n = ctx.num_total_states() - ctx.num_continuous_states() - ctx.num_abstract_states()
        if n == 0:
            return []
        set_all_discrete_state(ctx, np.arange(n, dtype=float))
    else:
        raise ValueError(f"kind must be 'continuous' or 'discrete', got {kind!r}")
    owners = []
    for path, sub, sc in walk_contexts(diagram, ctx):
        if isinstance(sub, Diagram):
            continue
        if kind == "continuous":
            v = sc.get_continuous_state_vector().CopyToVector()
        else:
            v = get_all_discrete_state(sc)
        if v.size:
            owners.append(StateOwner(path, int(round(v[0])), int(v.size), kind))
    return sorted(owners, key=lambda o: o.start)



def owner_of(owners, index):
    """The :class:`StateOwner` of ``owners`` (from :func:`state_owners`) holding state entry
    ``index`` of the whole diagram, or None."""
    for o in owners:
        if o.start <= index < o.start + o.size:
            return o
    return None


def set_initial_state(diagram, root_context, initial_state):
    """Set ``diagram``'s state inside ``root_context`` (the root context ``diagram`` lives in).

    ``initial_state`` is ``None`` (keep the defaults), a full vector ``[x_continuous, x_discrete]``
    or a dict ``{subsystem name or path: vector}`` (the vector sets that subsystem's continuous
    state, then its discrete state if it has both).
    """
    if initial_state is None:
        return
    if isinstance(initial_state, Mapping):
        for name, value in initial_state.items():
            sub = find_subsystem(diagram, name)
            _set_vector_state(sub.GetMyMutableContextFromRoot(root_context), value,
                              f"initial_state[{name!r}]")
    else:
        _set_vector_state(diagram.GetMyMutableContextFromRoot(root_context), initial_state,
                          "initial_state")


def _set_vector_state(ctx, value, what):
    x = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    nc = ctx.num_continuous_states()
    nd = ctx.num_total_states() - nc - ctx.num_abstract_states()
    if x.size != nc + nd:
        raise ValueError(f"{what} has {x.size} entries; the system has {nc} continuous and "
                         f"{nd} discrete states ({nc + nd} in total)")
    if nc:
        ctx.SetContinuousState(x[:nc])
    if nd:
        set_all_discrete_state(ctx, x[nc:])


#: Public names of the helpers (the underscored ones are kept for the modules that used them).
walk, walk_contexts, owner_of = walk, walk_contexts, owner_of
