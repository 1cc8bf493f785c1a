"""Linearization of a Diagram between named exported ports, as a python-control ``StateSpace``.

:func:`linearize` picks inputs and outputs by exported port name (lists of names give a MIMO
model) and returns ``control.StateSpace`` so every python-control tool (bode, margins,
step_info, feedback) applies. The operating point is ``at = {'inputs': {...}, 'state': ...,
'time': ...}``; exported vector inputs that are not linearized are held at
``at['inputs'][name]`` or **0** if not given.

Two linearizations, and the result says which one it is (``result.linearization``):

- ``equilibrium='require'`` (default) -- Drake's ``Linearize`` with
  ``equilibrium_check_tolerance=tol``; a point with ``|xdot| > tol`` (continuous) or
  ``|x[n+1] - x[n]| > tol`` (discrete) raises ValueError naming the worst state and its system.
  ``result.linearization == 'equilibrium'``.
- ``equilibrium='taylor'`` -- Drake's ``FirstOrderTaylorApproximation`` at any point:
  ``xdot = A x + B u + f0``, ``y = C x + D u + y0`` (A, B, C, D are returned as the model;
  ``result.f0`` and ``result.y0`` hold the affine terms over all the linearized inputs, so
  ``xdot(x0, u0) = A x0 + B u0 + f0``; the derivative itself is
  ``result.operating_point['residual']``, the outputs there ``['outputs']``). ``result.linearization == 'taylor'``.

Discrete diagrams (one periodic update, e.g. a sampled controller) give a discrete StateSpace
with ``dt`` = the sample period. A diagram that mixes continuous and discrete state cannot be
linearized by Drake: build it with the controller's continuous form.
"""

from __future__ import annotations

from typing import Mapping

import control
import numpy as np
import scipy.optimize
from pydrake.systems.framework import Diagram, InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize

from simulation.introspection import get_all_discrete_state
from simulation.simulator import (_constant_vector, set_initial_state, state_owners,
                                  vector_input_names, vector_output_names)

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

    from numpy.typing import ArrayLike
    from pydrake.systems.framework import Context

__all__ = ["linearize", "find_equilibrium", "operating_context", "port_help"]


def _as_list(names) -> list[str]:
    if names is None:
        return []
    if isinstance(names, str):
        return [names]
    return list(names)


def _labels(diagram, names, getter):
    labels = []
    for n in names:
        size = getter(n).size()
        labels += [n] if size == 1 else [f"{n}[{k}]" for k in range(size)]
    return labels


def port_help(diagram: Diagram, names: Iterable[str], kind: str) -> str:
    """Which builder option exports the missing ports ``names`` of ``diagram`` (kind
    ``"input"``/``"output"``), from the ``build_info`` the builders of :mod:`diagrams` record
    (:mod:`diagrams.ports`); ``""`` when the diagram carries none or no option has them."""
    info = getattr(diagram, "build_info", None)
    hint = getattr(info, "hint", None)
    if not callable(hint):
        return ""
    text = "".join(hint(n, kind) for n in names)
    return f"{text} This diagram is {info.describe()}." if text else ""


def operating_context(diagram: Diagram, at: Mapping | None = None) -> Context:
    """A context of ``diagram`` at the operating point ``at`` (see :func:`linearize`).

    Every exported vector input is fixed at ``at['inputs'][name]`` (broadcast to the port size)
    or 0; the state is ``at['state']`` (full vector or ``{subsystem: vector}``) or the default;
    the time is ``at['time']`` (default 0).
    """
    at = dict(at or {})
    extra = set(at) - {"inputs", "state", "time"}
    if extra:
        raise ValueError(f"operating point keys must be 'inputs', 'state', 'time'; got {sorted(extra)}")
    u = dict(at.get("inputs") or {})
    names = vector_input_names(diagram)
    unknown = [n for n in u if n not in names]
    if unknown:
        raise ValueError(f"unknown input port(s) {unknown} in at['inputs']; the diagram's exported "
                         f"vector inputs are {names}.{port_help(diagram, unknown, 'input')}")
    from drake_actuators.params import check_number
    t = check_number("operating point", "at['time']", at.get("time", 0.0), "s")
    ctx = diagram.CreateDefaultContext()
    ctx.SetTime(t)
    set_initial_state(diagram, ctx, at.get("state"))
    _require_finite_state(diagram, ctx)
    for n in names:
        port = diagram.GetInputPort(n)
        port.FixValue(ctx, _constant_vector(u.get(n, 0.0), port.size(), n))
    return ctx


def _require_finite_state(diagram, ctx):
    """A NaN or inf in the operating point's state raises ValueError naming the entry (its
    index in the state vector ``[x_continuous, x_discrete]`` and the leaf system owning it)."""
    nc = ctx.num_continuous_states()
    parts = (("continuous", ctx.get_continuous_state_vector().CopyToVector(), 0),
             ("discrete", get_all_discrete_state(ctx), nc))
    for kind, x, offset in parts:
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            k = int(bad[0])
            owner = next((o for o in state_owners(diagram, kind)
                          if o.start <= k < o.start + o.size), None)
            where = f" (system {owner.path!r}, local index {owner.locate(k)})" if owner else ""
            raise ValueError(
                f"operating point: state entry {offset + k}{where} = {x[k]!r} is not allowed: "
                f"must be finite ({bad.size} non-finite {kind} state entries, first shown; "
                "at['state'] or the default state)")


def _residual(diagram, ctx):
    """(residual vector, kind): xdot for continuous, x[n+1]-x[n] for discrete state."""
    if ctx.num_continuous_states():
        return diagram.EvalTimeDerivatives(ctx).CopyToVector(), "continuous"
    if ctx.num_discrete_state_groups():
        xn = diagram.EvalUniquePeriodicDiscreteUpdate(ctx)
        nxt = np.concatenate([xn.get_vector(i).CopyToVector() for i in range(xn.num_groups())])
        return nxt - get_all_discrete_state(ctx), "discrete"
    return np.zeros(0), "none"


def _describe_worst(diagram, ctx):
    r, kind = _residual(diagram, ctx)
    k = int(np.argmax(np.abs(r)))
    owner = next((o for o in state_owners(diagram, kind) if o.start <= k < o.start + o.size), None)
    what = "|xdot|" if kind == "continuous" else "|x[n+1] - x[n]|"
    sysname = f"{owner.path!r}, local index {owner.locate(k)}" if owner else "?"
    return f"max {what} = {abs(r[k]):.6g} at state index {k} (system {sysname})"


def linearize(diagram: Diagram, input: str | Sequence[str] | None,
              output: str | Sequence[str] | None, at: Mapping | None = None,
              equilibrium: str = "require",
              tol: float = 1e-6, state_names: bool = True) -> control.StateSpace:
    """Linearize ``diagram`` from exported input(s) ``input`` to exported output(s) ``output``.

    Parameters
    ----------
    diagram : pydrake Diagram
        Diagram with named exported ports; it is not modified.
    input, output : str or list of str
        Exported vector port names; lists give a MIMO model whose inputs/outputs are stacked in
        the order given. ``None`` or ``[]`` gives no inputs/outputs.
    at : dict, optional
        Operating point ``{'inputs': {name: value}, 'state': vector | {subsystem: vector} | None,
        'time': float}``. Exported inputs not in ``input`` are held at ``at['inputs'][name]``
        or 0; the linearized inputs' nominal values are also taken from ``at['inputs']`` (or 0).
        ``state=None`` uses the default context state.
    equilibrium : {'require', 'taylor'}
        ``'require'``: the point must be an equilibrium within ``tol`` (Drake ``Linearize``),
        else ValueError. ``'taylor'``: first-order Taylor approximation at any point.
    tol : float
        Equilibrium check tolerance on ``|xdot|`` (or ``|x[n+1] - x[n]|``).
    state_names : bool
        Label the states ``"<leaf path>[k]"`` after the leaf systems that own them.

    Returns
    -------
    control.StateSpace
        Continuous, or discrete with ``dt`` = sample period. Inputs/outputs are named after the
        ports (``name`` for size-1 ports, ``name[k]`` otherwise). Extra attributes:
        ``linearization`` ('equilibrium' or 'taylor'), ``operating_point`` (dict with the
        state ``x0``, the inputs, time and residual), and for 'taylor' ``f0`` and ``y0``.

    Raises
    ------
    ValueError
        Unknown port names, a non-equilibrium point with ``equilibrium='require'``, or a
        diagram mixing continuous and discrete state.
    """
    if not isinstance(diagram, Diagram):
        raise TypeError(f"linearize() needs a pydrake Diagram, got {type(diagram).__name__}")
    from drake_actuators.params import check_number
    tol = check_number("linearize()", "tol", tol, positive=True)
    if equilibrium not in ("require", "taylor"):
        raise ValueError(f"equilibrium must be 'require' or 'taylor', got {equilibrium!r}")
    ins, outs = _as_list(input), _as_list(output)
    vin, vout = vector_input_names(diagram), vector_output_names(diagram)
    bad_in = [n for n in ins if n not in vin]
    if bad_in:
        raise ValueError(f"unknown input port(s) {bad_in}; the diagram's exported vector inputs "
                         f"are {vin}.{port_help(diagram, bad_in, 'input')}")
    bad_out = [n for n in outs if n not in vout]
    if bad_out:
        raise ValueError(f"unknown output port(s) {bad_out}; the diagram's exported vector "
                         f"outputs are {vout}.{port_help(diagram, bad_out, 'output')}")
    ctx = operating_context(diagram, at)
    nc = ctx.num_continuous_states()
    nd = ctx.num_total_states() - nc - ctx.num_abstract_states()
    if nc and nd:
        raise ValueError(
            f"diagram {diagram.get_name()!r} mixes {nc} continuous and {nd} discrete states "
            f"(discrete owners: {[o.path for o in state_owners(diagram, 'discrete')]}); Drake "
            "cannot linearize a hybrid system. Build the diagram with the controller's "
            "continuous form for linear analysis (the sampled form is for time simulation).")
    if ctx.num_abstract_states():
        raise ValueError("diagram has abstract state; it cannot be linearized")

    constant = _constant_pairs(diagram, ctx, ins, outs)

    def one(i_name, o_name):
        if o_name is not None and (i_name, o_name) in constant:
            # the output depends on neither the state nor this input: C = 0, D = 0. Drake
            # 1.51 reads past the empty AutoDiffXd gradient of such an output and crashes
            lin = one(i_name, None)
            p_o = diagram.GetOutputPort(o_name).size()
            m_i = diagram.GetInputPort(i_name).size() if i_name else 0
            return _Linearization(lin, np.zeros((p_o, nc + nd)), np.zeros((p_o, m_i)))
        ip = diagram.GetInputPort(i_name).get_index() if i_name else InputPortSelection.kNoInput
        op = diagram.GetOutputPort(o_name).get_index() if o_name else OutputPortSelection.kNoOutput
        if equilibrium == "taylor":
            return FirstOrderTaylorApproximation(diagram, ctx, ip, op)
        try:
            return Linearize(diagram, ctx, ip, op, equilibrium_check_tolerance=tol)
        except RuntimeError as err:
            if "equilibrium" in str(err):
                raise ValueError(f"operating point is not an equilibrium: "
                                 f"{_describe_worst(diagram, ctx)}; tol = {tol:g}. Pass "
                                 "equilibrium='taylor' for a Taylor approximation, or use "
                                 "find_equilibrium() for the state") from err
            raise

    n = nc + nd
    first = one(ins[0] if ins else None, outs[0] if outs else None)
    A = np.asarray(first.A()).reshape(n, n)
    B_cols, C_rows, D_blocks = [], [], {}
    in_sizes = [diagram.GetInputPort(k).size() for k in ins]
    out_sizes = [diagram.GetOutputPort(k).size() for k in outs]
    for i, iname in enumerate(ins):
        for j, oname in enumerate(outs):
            lin = first if (i == 0 and j == 0) else one(iname, oname)
            D_blocks[j, i] = np.asarray(lin.D()).reshape(out_sizes[j], in_sizes[i])
            if j == 0:
                B_cols.append(np.asarray(lin.B()).reshape(n, in_sizes[i]))
            if i == 0:
                C_rows.append(np.asarray(lin.C()).reshape(out_sizes[j], n))
    if not ins:
        for j, oname in enumerate(outs):
            lin = first if j == 0 else one(None, oname)
            C_rows.append(np.asarray(lin.C()).reshape(out_sizes[j], n))
    if not outs:
        for i, iname in enumerate(ins):
            lin = first if i == 0 else one(iname, None)
            B_cols.append(np.asarray(lin.B()).reshape(n, in_sizes[i]))
    m, p = sum(in_sizes), sum(out_sizes)
    B = np.hstack(B_cols) if B_cols else np.zeros((n, 0))
    C = np.vstack(C_rows) if C_rows else np.zeros((0, n))
    D = np.block([[D_blocks[j, i] for i in range(len(ins))] for j in range(len(outs))]) \
        if ins and outs else np.zeros((p, m))
    dt = first.time_period() if nd else 0
    kwargs = dict(inputs=_labels(diagram, ins, diagram.GetInputPort),
                  outputs=_labels(diagram, outs, diagram.GetOutputPort))
    if state_names and n:
        labels = []
        for o in state_owners(diagram, "continuous" if nc else "discrete"):
            labels += [f"{o.path}[{k}]" for k in range(o.size)]
        if len(labels) == n and len(set(labels)) == n:
            kwargs["states"] = labels
    if n == 0:  # python-control wants a (0, 0) A for a static gain
        A = np.zeros((0, 0))
    sys = control.ss(A, B, C, D, dt, **kwargs)
    x0 = np.concatenate([ctx.get_continuous_state_vector().CopyToVector(), get_all_discrete_state(ctx)])
    residual, _ = _residual(diagram, ctx)
    sys.linearization = "taylor" if equilibrium == "taylor" else "equilibrium"
    sys.operating_point = {
        "state": x0, "time": ctx.get_time(), "residual": residual,
        "inputs": {k: diagram.GetInputPort(k).Eval(ctx).copy() for k in vector_input_names(diagram)},
    }
    if equilibrium == "taylor":
        # the affine terms of the whole MIMO model (Drake's f0/y0 of one port pair only cover
        # that pair's input): xdot = A x + B u + f0, y = C x + D u + y0 at (x0, u0)
        u0 = np.concatenate([np.asarray(diagram.GetInputPort(k).Eval(ctx)).ravel()
                             for k in ins]) if ins else np.zeros(0)
        yop = np.concatenate([np.asarray(diagram.GetOutputPort(k).Eval(ctx)).ravel()
                              for k in outs]) if outs else np.zeros(0)
        sys.f0 = (residual - A @ x0 - B @ u0) if n else np.zeros(0)
        if nd and n:  # discrete: x[n+1] = A x + B u + f0, and the residual is x[n+1] - x[n]
            sys.f0 = residual + x0 - A @ x0 - B @ u0
        sys.y0 = yop - C @ x0 - D @ u0 if outs else np.zeros(0)
        sys.operating_point["outputs"] = yop
    return sys


class _Linearization:
    """A Drake linearization without outputs with the C, D of a constant output attached."""

    def __init__(self, lin, C, D):
        self._lin, self._C, self._D = lin, C, D

    def A(self):
        return self._lin.A()

    def B(self):
        return self._lin.B()

    def C(self):
        return self._C

    def D(self):
        return self._D

    def time_period(self):
        return self._lin.time_period()


def _constant_pairs(diagram, ctx, ins, outs) -> set:
    """The (input name or None, output name) pairs whose output depends on neither the state nor
    that input: its AutoDiffXd value, evaluated as Drake's Linearize does (the state and that one
    input seeded together), carries no derivatives at all (e.g. a locked load's position)."""
    if not outs:
        return set()
    from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
    try:
        ad = diagram.ToAutoDiffXd()
    except RuntimeError:            # Drake's Linearize will say why (as before)
        return set()
    actx = ad.CreateDefaultContext()
    actx.SetTimeStateAndParametersFrom(ctx)
    ad.FixInputPortsFrom(diagram, ctx, actx)
    nc = ctx.num_continuous_states()
    x0 = np.concatenate([ctx.get_continuous_state_vector().CopyToVector(), get_all_discrete_state(ctx)])

    def seed(i_name):
        """Seed [x; u_i] as Drake does; returns the input port to reset (or None)."""
        u0 = np.zeros(0) if i_name is None else \
            np.asarray(diagram.GetInputPort(i_name).Eval(ctx), dtype=float).ravel()
        xa = InitializeAutoDiff(np.concatenate([x0, u0])).ravel() if x0.size + u0.size else []
        if nc:
            actx.SetContinuousState(xa[:nc])
        k = nc
        for g in range(ctx.num_discrete_state_groups()):
            size = ctx.get_discrete_state(g).size()
            actx.SetDiscreteState(g, xa[k:k + size])
            k += size
        if i_name is None:
            return None
        port = ad.GetInputPort(i_name)
        port.FixValue(actx, xa[x0.size:])
        return port, u0

    def empty(o):
        return all(v.derivatives().size == 0 for v in ad.GetOutputPort(o).Eval(actx))

    seed(None)
    stateless = [o for o in outs if empty(o)]
    pairs = {(None, o) for o in stateless}
    for i in ins if stateless else ():
        port, u0 = seed(i)
        pairs |= {(i, o) for o in stateless if empty(o)}
        port.FixValue(actx, [AutoDiffXd(float(v)) for v in u0])
    return pairs


def find_equilibrium(diagram: Diagram, inputs: Mapping | None = None,
                     guess: ArrayLike | None = None, tol: float = 1e-10,
                     time: float = 0.0, residual_tol: float | None = None) -> np.ndarray:
    """Continuous state ``x`` with ``xdot(x, u) = 0`` for constant inputs ``u``.

    Parameters
    ----------
    diagram : pydrake Diagram
    inputs : dict, optional
        Exported input name -> constant value; inputs not given are 0 (as in :func:`linearize`).
    guess : array, optional
        Initial continuous state; default the default context's.
    tol : float
        ``scipy.optimize.root`` (MINPACK hybrd, i.e. fsolve) relative tolerance on x.
    time : float
        Time at which the derivatives are evaluated [s].
    residual_tol : float, optional
        Accepted ``max |xdot|`` at the solution; default ``1e-8 * (1 + max |xdot(guess)|)``.

    Returns
    -------
    ndarray
        The continuous state vector (discrete state, if any, stays at its default).

    Raises
    ------
    RuntimeError
        If the solver does not converge or the residual stays above ``residual_tol``.
    """
    from drake_actuators.params import check_number
    tol = check_number("find_equilibrium()", "tol", tol, positive=True)
    if residual_tol is not None:
        residual_tol = check_number("find_equilibrium()", "residual_tol", residual_tol,
                                    positive=True)
    ctx = operating_context(diagram, {"inputs": inputs or {}, "time": time})
    n = ctx.num_continuous_states()
    if n == 0:
        raise ValueError("find_equilibrium: the diagram has no continuous state")
    x0 = ctx.get_continuous_state_vector().CopyToVector() if guess is None \
        else np.asarray(guess, dtype=float).ravel()
    if x0.size != n:
        raise ValueError(f"guess has {x0.size} entries, the diagram has {n} continuous states")
    bad = np.flatnonzero(~np.isfinite(x0))
    if bad.size:
        raise ValueError(f"find_equilibrium(): guess[{int(bad[0])}] = {x0[bad[0]]!r} is not "
                         f"allowed: must be finite ({bad.size} non-finite entries)")

    def f(x):
        ctx.SetContinuousState(x)
        return diagram.EvalTimeDerivatives(ctx).CopyToVector()

    r0 = np.max(np.abs(f(x0)))
    sol = scipy.optimize.root(f, x0, method="hybr", tol=tol)
    res = np.max(np.abs(f(sol.x)))
    limit = residual_tol if residual_tol is not None else 1e-8 * (1.0 + r0)
    if not np.all(np.isfinite(sol.x)) or res > limit:
        raise RuntimeError(f"find_equilibrium did not converge: max |xdot| = {res:.3g} "
                           f"(limit {limit:.3g}) after {sol.nfev} evaluations; solver says: "
                           f"{sol.message}")
    return sol.x
