"""A compiled path for float simulation: fused groups built from the components' own symbolic form.

(Over 800 lines: one pipeline -- partition, per-leaf symbolic check, C++ fusion, Python codegen,
state transfer -- moved here whole from ``drake_actuators``; its split by stage is not done yet.)

:func:`compile_diagram` takes a built ``Diagram`` and returns a new ``Diagram`` with the same
exported input and output ports (names, sizes, order) in which the *compilable* leaf systems are
fused: a leaf is compilable when it converts to ``symbolic.Expression``, has only vector ports,
no abstract state and no witness functions, and its symbolic form gives its float law at the
operating point and at perturbations of it (some components leave a non-smooth detail out of
their Expression form on purpose, so that they linearize: those stay as they are). The fused
leaves are wired into a sub-diagram, converted with ``ToSymbolic()`` and evaluated once on
symbolic state, input and time variables, so there is no second hand-written copy of any
equation. Two kinds of group:

* **continuous** (continuous state or none): by default (``backend="drake"``) one C++
  ``SymbolicVectorSystem`` carrying the dynamics and every output (or, where that one output
  port would close an algebraic loop through a kept leaf, one stateless SVS per set of inputs
  the outputs depend on), a ``Multiplexer`` for the inputs and ``Demultiplexer``s for the
  outputs -- a derivative evaluation calls no Python; or (``"numba"``/``"python"``) the
  expression trees printed as straight-line code (:func:`codegen`, one assignment per distinct
  sub-expression) behind one Python leaf, jitted by numba (``error_model="numpy"``) if asked.
* **discrete** (discrete state only, one periodic update at offset 0), one per period: with
  the drake backend and at most :data:`DISCRETE_SVS_MAX_CHARS` printed characters, in C++ --
  a ``ZeroOrderHold`` holds the state and samples a stateless ``SymbolicVectorSystem`` that
  computes the update from it and the inputs, outputs that pick a held state come from a
  stateless ``AffineSystem`` (:func:`_add_zoh_group`; drake 1.51's discrete
  ``SymbolicVectorSystem`` cannot sit in a diagram with continuous state); otherwise the update
  and outputs as generated Python behind one leaf (Drake interprets trees without sharing, so
  a large update is faster as generated code with its common sub-expressions shared).

Leaves that are not compiled are kept as they are (``Clone()``, or ``recreate()`` for a
:class:`FloatOnlySystem`); ``compiled.compile_info`` lists the groups and, for every kept
leaf, why. The uncompiled diagram stays the source for AutoDiffXd, symbolic analysis and
linearization (with the drake backend the compiled diagram converts to AutoDiffXd too when
every kept leaf does).

Semantics and limits
--------------------
* ``if_then_else`` becomes a conditional expression; sub-expressions shared by both branches
  are hoisted and evaluated eagerly, through wrappers that return inf/NaN where plain Python
  would raise (``codegen(..., safe=True)``), so an untaken branch cannot fail.
* Each output declares its true dependencies (time, state, which inputs) from the variables of
  its expression, so fusing never creates an algebraic loop the original did not have, and
  Drake caches output values as tightly as possible.
* The drake backend's ``SymbolicVectorSystem`` starts at zero state, so its state is the
  deviation from the default state (``x = x0 + z``): results equal the original up to
  round-off, not to the bit (Drake also reorders the floating-point operations of an
  Expression). :func:`transfer_state` maps a state of the original diagram onto the compiled one.
* A stateless ``SymbolicVectorSystem`` needs one dummy state (drake's SVS demands dynamics
  when the Diagram evaluates every subsystem's derivatives), and that evaluation copies its
  whole variable Environment: about 1 us per derivative evaluation of the diagram, read or
  not. The layout keeps them few: the CEA arm run went from four to one (16 systems to 9),
  0.178 -> 0.135 s CPU for its 10,740 evaluations, trajectories identical to the bit.
* numba-generated modules are cached under ``$DRAKE_ACTUATORS_CACHE`` (default
  ``~/.cache/drake_actuators``) by the source's hash.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.symbolic import Expression, ExpressionKind, FormulaKind, Variable
from pydrake.systems.framework import (BasicVector, Diagram, DiagramBuilder, DiagramBuilder_,
                                       LeafSystem, PortDataType)

from drake_actuators.kernel import component_key

__all__ = ["compile_diagram", "CompiledSubsystem", "FloatOnlySystem", "codegen", "transfer_state",
           "CompileError", "get_all_discrete_state", "set_all_discrete_state"]


class CompileError(ValueError):
    """A diagram (or expression) cannot be compiled; the message says which part and why."""


# --------------------------------------------------------------------------- float-only systems

class FloatOnlySystem(LeafSystem):
    """Base of the project's float-only Python LeafSystems: records its constructor arguments
    so that diagram transforms (:func:`compile_diagram`) can build an equal, independent copy
    with :meth:`recreate` (``Clone()`` needs scalar conversion, which these systems lack)."""

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        def __init__(self, *args, __init=init, __cls=cls, **kwargs):
            if type(self) is __cls:
                self._recreate_args = (args, kwargs)
            __init(self, *args, **kwargs)

        __init__.__doc__ = init.__doc__
        cls.__init__ = __init__

    def recreate(self):
        """A new system built with the same constructor arguments (and the same name)."""
        args, kwargs = getattr(self, "_recreate_args", ((), {}))
        new = type(self)(*args, **kwargs)
        new.set_name(self.get_name())
        return new


def _same_default_state(a, b) -> bool:
    ca, cb = a.CreateDefaultContext(), b.CreateDefaultContext()
    if ca.num_continuous_states() != cb.num_continuous_states():
        return False
    if not np.array_equal(ca.get_continuous_state_vector().CopyToVector(),
                          cb.get_continuous_state_vector().CopyToVector()):
        return False
    return all(np.array_equal(ca.get_discrete_state(i).CopyToVector(),
                              cb.get_discrete_state(i).CopyToVector())
               for i in range(ca.num_discrete_state_groups()))


def _copy_leaf(leaf):
    """An independent copy of ``leaf`` with the same default state.

    ``MultibodyPlant.Clone()`` (drake 1.51) resets the joints' default positions to zero; they
    are copied back. Any other copy whose default state differs is an error."""
    try:
        copy = leaf.Clone()
    except Exception as err:
        if hasattr(leaf, "_construct_copy"):
            # a TemplateSystem restricted to float (T_list=[float]) has no T -> T converter
            # for Clone(), but its copy constructor works
            copy = type(leaf)(leaf)
            copy.set_name(leaf.get_name())
        elif not isinstance(leaf, FloatOnlySystem):
            raise CompileError(
                f"system {leaf.get_name()!r} of type {type(leaf).__name__} can neither be cloned "
                f"({err}) nor recreated; derive it from simulation.compiled.FloatOnlySystem "
                "or give it scalar conversion (TemplateSystem)") from err
        else:
            copy = leaf.recreate()
    if not _same_default_state(leaf, copy) and hasattr(leaf, "GetDefaultPositions"):
        copy.SetDefaultPositions(leaf.GetDefaultPositions())
    if not _same_default_state(leaf, copy):
        raise CompileError(f"the copy of system {leaf.get_name()!r} ({type(leaf).__name__}) has "
                           "another default state than the original")
    return copy


# --------------------------------------------------------------------------- diagram graph

@dataclass
class _Graph:
    leaves: list = field(default_factory=list)      # [(path, leaf)]
    edges: dict = field(default_factory=dict)       # (leaf, in_idx) -> (leaf, out_idx)
    inputs: list = field(default_factory=list)      # [(name, [(leaf, in_idx)])]
    outputs: list = field(default_factory=list)     # [(name, (leaf, out_idx))]


def _resolve_out(system, index):
    while isinstance(system, Diagram):
        system, index = system.get_output_port_locator(index)
    return system, int(index)


def _resolve_in(system, index):
    if not isinstance(system, Diagram):
        return [(system, int(index))]
    out = []
    for sub, i in system.GetInputPortLocators(index):
        out += _resolve_in(sub, i)
    return out


def _flatten(diagram) -> _Graph:
    g = _Graph()

    def walk(d, prefix):
        for sub in d.GetSystems():
            path = prefix + sub.get_name()
            if isinstance(sub, Diagram):
                walk(sub, path + "/")
            else:
                g.leaves.append((path, sub))
        # connection_map() is ordered by the systems' addresses: sort it by the subsystems'
        # order, so that the fused groups (their outputs' order, the generated code) are the
        # same in every process
        order = {id(sub): k for k, sub in enumerate(d.GetSystems())}
        for (dst, i), (src, j) in sorted(d.connection_map().items(),
                                         key=lambda c: (order[id(c[0][0])], int(c[0][1]))):
            s = _resolve_out(src, j)
            for leaf_in in _resolve_in(dst, i):
                g.edges[leaf_in] = s

    walk(diagram, "")
    from pydrake.systems.framework import InputPortIndex, OutputPortIndex
    for i in range(diagram.num_input_ports()):
        g.inputs.append((diagram.get_input_port(i).get_name(),
                         _resolve_in(diagram, InputPortIndex(i))))
    for i in range(diagram.num_output_ports()):
        g.outputs.append((diagram.get_output_port(i).get_name(),
                          _resolve_out(diagram, OutputPortIndex(i))))
    return g


def _operating_inputs(leaf, root_ctx) -> dict:
    """The leaf's input values in the diagram's default context (those that can be evaluated)."""
    out = {}
    try:
        ctx = leaf.GetMyContextFromRoot(root_ctx)
    except Exception:
        return out
    for i in range(leaf.num_input_ports()):
        try:
            out[i] = np.array(leaf.get_input_port(i).Eval(ctx), float)
        except Exception:
            pass
    return out


#: A leaf with more states than this (e.g. the ILC's per-sample buffers) is not fused.
MAX_LEAF_STATES = 64


def _classify(leaf, exclude, operating_inputs, symbolic=None):
    """``(group key, '')`` for a compilable leaf -- ``"continuous"`` (continuous state or none)
    or ``("discrete", period)`` (discrete state only, one periodic update at offset 0) -- or
    ``(None, reason)``. ``symbolic`` (a dict), if given, receives ``id(leaf)`` -> the checked
    Expression form, which :func:`_group_symbolic` then wires instead of converting again."""
    name = leaf.get_name()
    if name in exclude or type(leaf).__name__ in exclude:
        return None, "excluded"
    ports = [leaf.get_input_port(i) for i in range(leaf.num_input_ports())] + \
            [leaf.get_output_port(i) for i in range(leaf.num_output_ports())]
    if any(p.get_data_type() != PortDataType.kVectorValued for p in ports):
        return None, "abstract-valued port"
    ctx = leaf.CreateDefaultContext()
    if ctx.num_abstract_states():
        return None, "abstract state"
    if ctx.num_abstract_parameters():
        return None, "abstract parameters"
    try:
        if leaf.GetWitnessFunctions(ctx):
            return None, "witness functions"
    except Exception:
        pass
    if leaf.num_output_ports() == 0 and ctx.num_continuous_states() == 0:
        return None, "no outputs and no state (a sink)"
    if "LogSink" in type(leaf).__name__:
        return None, "log sink"
    n_states = ctx.num_continuous_states() + _get_discrete(ctx).size
    if n_states > MAX_LEAF_STATES:
        return None, (f"{n_states} states (more than MAX_LEAF_STATES = {MAX_LEAF_STATES}: a "
                      "buffer, whose symbolic form would be too large to fuse)")
    key = "continuous"
    if ctx.num_discrete_state_groups():
        if ctx.num_continuous_states():
            return None, "both continuous and discrete state"
        attr = leaf.GetUniquePeriodicDiscreteUpdateAttribute()
        if attr is None:
            return None, "discrete state without one periodic update"
        if attr.offset_sec() != 0.0:
            return None, f"periodic update with offset {attr.offset_sec():g} s (only 0 fuses)"
        key = ("discrete", attr.period_sec())
    try:
        sym = _law_leaf(leaf).ToSymbolic()
    except Exception:
        return None, "no symbolic scalar conversion"
    why = _checked_law(leaf, sym, operating_inputs)
    if why:
        return None, why
    if symbolic is not None:
        symbolic[id(leaf)] = sym
    return key, ""


#: Outcomes of the per-leaf check by (:func:`drake_actuators.kernel.component_key`, operating
#: inputs): a kernel component is a pure function of its class and constructor arguments, so
#: its symbolic form is checked against its float law once per process (a sweep or the report
#: builds the same motor, joint and controller hundreds of times). Leaves without a key are
#: checked every time.
_CHECKED: dict = {}


def _checked_law(leaf, sym, operating_inputs):
    """:func:`_symbolic_differs`, remembered per component key and operating point."""
    key = component_key(leaf)
    if key is not None:
        key = (key, tuple(sorted((i, tuple(np.asarray(u, float).ravel()))
                                 for i, u in operating_inputs.items())))
        if key in _CHECKED:
            return _CHECKED[key]
    why = _symbolic_differs(leaf, sym, operating_inputs)
    if key is not None:
        _CHECKED[key] = why
    return why


def _law_leaf(leaf):
    """The leaf whose ``Expression`` form is fused: ``leaf.compiled_form()`` where the leaf has
    one (a float copy whose symbolic form keeps what the leaf's own leaves out so that it
    linearizes, e.g. an encoder's quantization), else the leaf. The per-leaf check still
    compares that form with the leaf's own float law."""
    form = getattr(leaf, "compiled_form", None)
    return form() if callable(form) else leaf


def get_all_discrete_state(ctx) -> np.ndarray:
    """Every discrete state group of ``ctx``, concatenated in group order."""
    n = ctx.num_discrete_state_groups()
    return np.concatenate([ctx.get_discrete_state(i).CopyToVector() for i in range(n)]) \
        if n else np.zeros(0)


def set_all_discrete_state(ctx, x):
    """Set every discrete state group of ``ctx`` from one vector (the inverse of
    :func:`get_all_discrete_state`)."""
    k = 0
    for i in range(ctx.num_discrete_state_groups()):
        m = ctx.get_discrete_state(i).size()
        ctx.SetDiscreteState(i, x[k:k + m])
        k += m


_get_discrete, _set_discrete = get_all_discrete_state, set_all_discrete_state


def _discrete_update(system, ctx):
    dv = system.EvalUniquePeriodicDiscreteUpdate(ctx)
    return np.concatenate([dv.get_vector(i).CopyToVector() for i in range(dv.num_groups())])


#: Largest expanded tree (nodes visited without sharing) a fused group may print or hand to a
#: SymbolicVectorSystem: Drake evaluates an Expression as a tree, so a law that reuses a
#: sub-expression inside nested conditionals can grow exponentially when leaves are fused.
MAX_TREE_NODES = 200_000


#: A discrete group whose update and outputs print to at most this many characters
#: (``Expression.to_string()``, summed) runs in C++ (a ZeroOrderHold sampling a stateless
#: SymbolicVectorSystem, :func:`_add_zoh_group`); a larger one as generated Python behind one
#: leaf. Drake interprets an Expression as a tree, without the sharing of common
#: sub-expressions that the generated code has: measured on the arm runs (3 s, 3,000 updates,
#: CPU s, C++ / Python): CEA controller + detector (1,676 tree nodes, 12,056 characters, 47
#: shared lines) 0.27 / 0.29; PA controller (14,917 nodes, 131,361 characters, 181 lines)
#: 1.00 / 0.46. (The SEA's is 8,752 nodes / 58,386 characters, the HPEA's 15,002 / 132,059.)
#: The printed length is the measure because C++ computes it about 15x faster than a Python
#: walk of the tree counts nodes (1 ms against 15 ms for the CEA's update); it was 4,000 tree
#: nodes, which split the four arm controllers the same way.
DISCRETE_SVS_MAX_CHARS = 30_000


class _TooLarge(Exception):
    pass


class _Opaque(Exception):
    """An uninterpreted function in a symbolic form: a component's stand-in for a law that has
    no closed expression on variables (the harmonic drive's solve), for structural analysis
    only -- it cannot be evaluated, so the leaf is not compilable."""


def _printed_length(exprs) -> int:
    """Characters of ``exprs`` printed (Expressions; floats count 0)."""
    return sum(len(e.to_string()) for e in exprs if isinstance(e, Expression))


def _fits(exprs, budget) -> bool:
    """Whether the expanded trees of ``exprs`` have at most ``budget`` nodes. Every node
    prints at least one character of its own (a digit, a name, an operator or a bracket), so a
    printed length within the budget decides it in C++; only a longer one is counted.

    Printing expands shared sub-expressions: only for expressions built from leaves that each
    passed the per-leaf check (whose trees are counted by the capped walk). TODO: a fused
    group could still expand exponentially through repeated substitution; a C++ size bound
    (none in pydrake's symbolic API) would close that."""
    exprs = list(exprs)
    if _printed_length(exprs) <= budget:
        return True
    try:
        _tree_size(exprs, budget)
    except _TooLarge:
        return False
    return True


def _tree_size(exprs, budget=MAX_TREE_NODES) -> int:
    """Nodes of the expanded trees of ``exprs`` (Expressions or floats), stopping at
    ``budget`` (then :class:`_TooLarge`)."""
    count = 0
    stack = [e for e in exprs if isinstance(e, Expression)]
    leaf_kinds = (ExpressionKind.Constant, ExpressionKind.Var, ExpressionKind.NaN)
    pop, push, extend = stack.pop, stack.append, stack.extend
    while stack:
        e = pop()
        count += 1
        if count > budget:
            raise _TooLarge(count)
        k = e.get_kind()
        if k in leaf_kinds:
            continue
        if k == ExpressionKind.UninterpretedFunction:
            raise _Opaque(e.to_string().split("(")[0])
        for a in e.Unapply()[1]:
            t = type(a)
            if t is Expression:
                push(a)
            elif t is not float and t is not int:           # the Formula of an if-then-else
                extend(_formula_exprs(a))
    return count


def _formula_exprs(f):
    k = f.get_kind()
    if k in (FormulaKind.True_, FormulaKind.False_):
        return []
    args = f.Unapply()[1]
    if k in _CMP:
        return [a for a in args if isinstance(a, Expression)]
    return [x for a in args for x in _formula_exprs(a)]


def _evaluate(v):
    return np.array([e.Evaluate() if isinstance(e, Expression) else float(e) for e in v])


def _symbolic_differs(leaf, sym, operating_inputs, n_points=4, seed=0):
    """'' if ``leaf``'s symbolic form gives its float outputs and derivatives at a few points
    (the operating point ``operating_inputs`` and random perturbations of it and of the default
    state), else the reason. Some components give their Expression form a deliberately
    different law (an encoder's quantization is left out so that it linearizes); they must
    stay as they are."""
    rng = np.random.default_rng(seed)
    fctx = leaf.CreateDefaultContext()
    sctx = sym.CreateDefaultContext()
    x0 = fctx.get_continuous_state_vector().CopyToVector()
    d0 = _get_discrete(fctx)
    u0 = [np.asarray(operating_inputs.get(i, np.zeros(leaf.get_input_port(i).size())), float)
          for i in range(leaf.num_input_ports())]
    compared = 0
    for k in range(n_points):
        r = (lambda v: v) if k == 0 else (
            lambda v: v * (1 + 0.1 * rng.standard_normal(v.shape)) + 0.1 * rng.standard_normal(v.shape))
        x, us, t = r(x0), [r(u) for u in u0], 0.0 if k == 0 else float(rng.uniform(0, 2))
        xd = r(d0)
        try:
            fctx.SetTime(t)
            if x.size:
                fctx.SetContinuousState(x)
            if xd.size:
                _set_discrete(fctx, xd)
            for i, u in enumerate(us):
                leaf.get_input_port(i).FixValue(fctx, u)
            want = [leaf.get_output_port(j).Eval(fctx).copy() for j in range(leaf.num_output_ports())]
            if x.size:
                want.append(leaf.EvalTimeDerivatives(fctx).CopyToVector())
            if xd.size:
                want.append(_discrete_update(leaf, fctx))
        except Exception:
            continue              # not a valid point for the float law: say nothing about it
        try:
            sctx.SetTime(t)
            if x.size:
                sctx.SetContinuousState([Expression(v) for v in x])
            if xd.size:
                _set_discrete(sctx, [Expression(v) for v in xd])
            for i, u in enumerate(us):
                sym.get_input_port(i).FixValue(sctx, [Expression(v) for v in u])
            got = [_evaluate(sym.get_output_port(j).Eval(sctx)) for j in range(sym.num_output_ports())]
            if x.size:
                got.append(_evaluate(sym.EvalTimeDerivatives(sctx).CopyToVector()))
            if xd.size:
                got.append(_evaluate(_discrete_update(sym, sctx)))
        except Exception as err:
            return f"symbolic form fails where the float law does not ({err})"
        for a, b in zip(want, got):
            atol = 1e-12 * (1 + np.max(np.abs(a), initial=0))
            # np.allclose's test, written out (it costs 60 us a call, a tenth of the check);
            # np.allclose itself decides what the plain test rejects (inf == inf)
            if not (np.all(np.abs(a - b) <= atol + 1e-12 * np.abs(b))
                    or np.allclose(a, b, rtol=1e-12, atol=atol)):
                return f"symbolic form differs from the float law (e.g. {a} vs {b})"
        compared += 1
    if compared == 0:
        return "float law could not be evaluated at any test point"
    # and on free variables: a law that evaluates its Expression to a number internally
    # (value_of) works on constants but not on the symbols the fused group is built from
    try:
        sctx.SetTime(Expression(Variable("t")))
        if x0.size:
            sctx.SetContinuousState([Expression(Variable(f"x{i}")) for i in range(x0.size)])
        if d0.size:
            _set_discrete(sctx, [Expression(Variable(f"d{i}")) for i in range(d0.size)])
        for i in range(sym.num_input_ports()):
            n = sym.get_input_port(i).size()
            sym.get_input_port(i).FixValue(sctx, [Expression(Variable(f"u{i}_{j}"))
                                                  for j in range(n)])
        exprs = []
        for j in range(sym.num_output_ports()):
            exprs += list(sym.get_output_port(j).Eval(sctx))
        if x0.size:
            exprs += list(sym.EvalTimeDerivatives(sctx).CopyToVector())
        if d0.size:
            exprs += list(_discrete_update(sym, sctx))
    except Exception as err:
        return f"symbolic form needs numeric values ({str(err).splitlines()[0]})"
    # counted by the capped walk, not printed: a law whose Expression shares sub-expressions
    # (a DAG) can expand to an exponentially large tree, which to_string() would build in full
    # (the CPEA's geared drive: > 2 GB before the printer gave up); the walk stops at the budget.
    # Once per distinct component and process (_checked_law), so its cost is not per compile.
    try:
        _tree_size(exprs, MAX_TREE_NODES // 10)
    except _TooLarge:
        return f"symbolic form larger than {MAX_TREE_NODES // 10} tree nodes"
    except _Opaque as e:
        return f"symbolic form holds the opaque function {e} (structure only)"
    return ""


# --------------------------------------------------------------------------- code generation

_UNARY = {
    ExpressionKind.Log: "math.log", ExpressionKind.Exp: "math.exp",
    ExpressionKind.Sqrt: "math.sqrt", ExpressionKind.Sin: "math.sin",
    ExpressionKind.Cos: "math.cos", ExpressionKind.Tan: "math.tan",
    ExpressionKind.Asin: "math.asin", ExpressionKind.Acos: "math.acos",
    ExpressionKind.Atan: "math.atan", ExpressionKind.Sinh: "math.sinh",
    ExpressionKind.Cosh: "math.cosh", ExpressionKind.Tanh: "math.tanh",
    ExpressionKind.Abs: "abs", ExpressionKind.Ceil: "math.ceil",
    ExpressionKind.Floor: "math.floor",
}
_BINARY = {ExpressionKind.Atan2: "math.atan2", ExpressionKind.Min: "min",
           ExpressionKind.Max: "max"}
_CMP = {FormulaKind.Eq: "==", FormulaKind.Neq: "!=", FormulaKind.Gt: ">", FormulaKind.Geq: ">=",
        FormulaKind.Lt: "<", FormulaKind.Leq: "<="}


class _Printer:
    """Prints Expression/Formula trees as straight-line Python with common sub-expressions
    shared. Nodes are keyed structurally (kind + the keys of their children), so a sub-tree
    that occurs many times is printed once."""

    def __init__(self, names: dict, safe: bool = False):
        self.names = names
        self.safe = safe          # Variable id -> source text ("x[0]", "t", ...)
        self.lines: list[str] = []
        self.memo: dict = {}

    def _tmp(self, key, text):
        v = self.memo.get(key)
        if v is None:
            v = f"_{len(self.memo)}"
            self.memo[key] = v
            self.lines.append(f"    {v} = {text}")
        return v

    def expr(self, e) -> str:
        if isinstance(e, (float, int)):
            return repr(float(e))
        k = e.get_kind()
        if k == ExpressionKind.Constant:
            return repr(float(e.Evaluate()))
        if k == ExpressionKind.Var:
            var = list(e.GetVariables())[0]
            try:
                return self.names[var.get_id()]
            except KeyError:
                raise CompileError(f"expression has a free variable {var.get_name()!r} that is "
                                   "neither a state, an input nor time") from None
        if k == ExpressionKind.NaN:
            return "math.nan"
        if k == ExpressionKind.UninterpretedFunction:
            raise CompileError(f"cannot compile an uninterpreted function: {e}")
        _, args = e.Unapply()
        if k == ExpressionKind.IfThenElse:
            c = self.formula(args[0])
            a, b = self.expr(args[1]), self.expr(args[2])
            return self._tmp(("ite", c, a, b), f"({a} if {c} else {b})")
        sub = [self.expr(a) for a in args]
        if k == ExpressionKind.Add:
            return self._tmp(("+",) + tuple(sub), " + ".join(sub))
        if k == ExpressionKind.Mul:
            return self._tmp(("*",) + tuple(sub), " * ".join(sub))
        if k == ExpressionKind.Div:
            text = f"_div({sub[0]}, {sub[1]})" if self.safe else f"{sub[0]} / {sub[1]}"
            return self._tmp(("/",) + tuple(sub), text)
        if k == ExpressionKind.Pow:
            base, ex = sub
            if ex == "2.0":
                return self._tmp(("^2", base), f"{base} * {base}")
            text = f"_pow({base}, {ex})" if self.safe else f"{base} ** {ex}"
            return self._tmp(("^", base, ex), text)
        if k in _UNARY:
            fn = _UNARY[k]
            if self.safe and fn in _SAFE:
                fn = _SAFE[fn]
            return self._tmp((fn, sub[0]), f"{fn}({sub[0]})")
        if k in _BINARY:
            return self._tmp((_BINARY[k],) + tuple(sub), f"{_BINARY[k]}({sub[0]}, {sub[1]})")
        raise CompileError(f"cannot compile expression kind {k}: {e}")

    def formula(self, f) -> str:
        k = f.get_kind()
        if k == FormulaKind.True_:
            return "True"
        if k == FormulaKind.False_:
            return "False"
        _, args = f.Unapply()
        if k in _CMP:
            a, b = self.expr(args[0]), self.expr(args[1])
            return self._tmp((_CMP[k], a, b), f"({a} {_CMP[k]} {b})")
        if k in (FormulaKind.And, FormulaKind.Or):
            op = " and " if k == FormulaKind.And else " or "
            sub = sorted(self.formula(a) for a in args)
            return self._tmp((op,) + tuple(sub), "(" + op.join(sub) + ")")
        if k == FormulaKind.Not:
            a = self.formula(args[0])
            return self._tmp(("not", a), f"(not {a})")
        raise CompileError(f"cannot compile formula kind {k}: {f}")


_SAFE = {"math.sqrt": "_sqrt", "math.log": "_log", "math.asin": "_asin", "math.acos": "_acos",
         "math.exp": "_exp"}

#: Plain-Python versions of the operations that raise where C returns inf/NaN; the generated
#: code hoists sub-expressions out of conditionals, so a branch that is not taken may still
#: compute, e.g., the square root of a negative pressure difference. (numba's
#: ``error_model="numpy"`` gives the C semantics without these.)
_SAFE_PRELUDE = """
def _div(a, b):
    try:
        return a / b
    except ZeroDivisionError:
        return math.copysign(math.inf, a) if a != 0 else math.nan


def _pow(a, b):
    try:
        r = a ** b
    except (ZeroDivisionError, OverflowError):
        return math.inf
    return r if isinstance(r, float) else math.nan


def _domain(f):
    def g(x):
        try:
            return f(x)
        except (ValueError, OverflowError):
            return math.nan if x == x and f is not math.exp else math.inf
    return g


_sqrt, _log, _asin, _acos, _exp = (_domain(f) for f in (math.sqrt, math.log, math.asin,
                                                        math.acos, math.exp))
"""


def codegen(functions: dict, names: dict, safe: bool = False) -> str:
    """Python source of one function per entry of ``functions``.

    ``functions`` maps a function name to a list of scalar ``Expression``s; each generated
    function has the signature ``name(t, x, u, out)`` and writes ``out[i] = expressions[i]``.
    ``names`` maps ``Variable.get_id()`` to the source text that reads it (``"t"``,
    ``"x[3]"``, ``"u[0]"``). ``safe=True`` (for plain Python) prints division, powers and the
    partial functions through wrappers that return inf/NaN instead of raising.
    """
    src = ["import math", _SAFE_PRELUDE if safe else "", ""]
    for fname, exprs in functions.items():
        p = _Printer(names, safe)
        results = [p.expr(e) for e in exprs]
        src.append(f"def {fname}(t, x, u, out):")
        src += p.lines
        src += [f"    out[{i}] = {r}" for i, r in enumerate(results)]
        if not results:
            src.append("    pass")
        src.append("")
    return "\n".join(src)


def _cache_dir() -> Path:
    return Path(os.environ.get("DRAKE_ACTUATORS_CACHE",
                               Path.home() / ".cache" / "drake_actuators"))


def _load(source: str, fnames, backend: str):
    """The generated functions, jitted with numba (``backend='numba'``) or plain Python."""
    digest = hashlib.sha1((backend + source).encode()).hexdigest()[:16]
    if backend == "python":
        ns: dict = {"math": math}
        exec(compile(source, f"<compiled {digest}>", "exec"), ns)
        return {f: ns[f] for f in fnames}
    if backend != "numba":
        raise ValueError(f"backend = {backend!r} is not allowed: must be 'numba' or 'python'")
    header = ("import math\nimport numba\n"
              "_jit = numba.njit(cache=True, error_model='numpy', fastmath=False)\n")
    body = source.replace("import math\n", "", 1)
    body = body.replace("\ndef ", "\n@_jit\ndef ")
    text = header + body
    d = _cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"da_compiled_{digest}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    modname = f"da_compiled_{digest}"
    mod = sys.modules.get(modname)
    if mod is None:
        spec = importlib.util.spec_from_file_location(modname, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        sys.modules[modname] = mod
    return {f: getattr(mod, f) for f in fnames}


# --------------------------------------------------------------------------- compiled system

class CompiledSubsystem(LeafSystem):
    """Generated dynamics and outputs of a fused group of leaf systems, behind one Python leaf.

    Ports: ``u0 .. u{m-1}`` (the group's inputs, in the order of :attr:`input_names`) and
    ``y0 .. y{p-1}`` (its outputs, :attr:`output_names`). State: the fused leaves' states
    concatenated (:attr:`state_layout`): continuous, or -- with ``period`` -- discrete, updated
    by one periodic event (offset 0) with the generated ``xdot`` function as the update.
    """

    def __init__(self, *, n_state, x0, input_sizes, output_sizes, fns, output_deps,
                 source, input_names, output_names, state_layout, members, period=None):
        super().__init__()
        self.source = source
        self.input_names, self.output_names = input_names, output_names
        self.state_layout, self.members = state_layout, members
        self._n = n_state
        self._discrete = period is not None
        self._in = [self.DeclareVectorInputPort(f"u{i}", s) for i, s in enumerate(input_sizes)]
        self._u = np.zeros(sum(input_sizes))
        self._uslices = []
        k = 0
        for s in input_sizes:
            self._uslices.append(slice(k, k + s))
            k += s
        self._f = fns["xdot"]
        if n_state and self._discrete:
            self.DeclareDiscreteState(BasicVector(np.asarray(x0, float)))
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        elif n_state:
            self.DeclareContinuousState(BasicVector(np.asarray(x0, float)))
        self._y = []
        for j, size in enumerate(output_sizes):
            fn = fns[f"y{j}"]
            t_dep, x_dep, ins = output_deps[j]
            tickets = set()
            if t_dep:
                tickets.add(self.time_ticket())
            if x_dep:
                tickets.add(self.xd_ticket() if self._discrete else self.xc_ticket())
            for i in ins:
                tickets.add(self.input_port_ticket(self._in[i].get_index()))
            if not tickets:
                tickets.add(self.nothing_ticket())
            self._y.append(self.DeclareVectorOutputPort(
                f"y{j}", size, self._make_calc(fn, size, ins), prerequisites_of_calc=tickets))

    def _read_u(self, context, which=None):
        u = self._u
        for i in (range(len(self._in)) if which is None else which):
            u[self._uslices[i]] = self._in[i].Eval(context)
        return u

    def _x(self, context):
        if not self._n:
            return np.zeros(0)
        if self._discrete:
            return context.get_discrete_state_vector().value()
        return context.get_continuous_state_vector().value()

    def _make_calc(self, fn, size, ins):
        def calc(context, out):
            fn(context.get_time(), self._x(context), self._read_u(context, ins),
               out.get_mutable_value())
        return calc

    def _update(self, context, discrete_state):
        x = context.get_discrete_state_vector().CopyToVector()
        out = np.empty_like(x)
        self._f(context.get_time(), x, self._read_u(context), out)
        discrete_state.get_mutable_vector().SetFromVector(out)


class _CompiledContinuousSubsystem(CompiledSubsystem):
    """A :class:`CompiledSubsystem` with continuous state. (Only this one overrides
    ``DoCalcTimeDerivatives``: Drake calls a Python override at every derivative evaluation,
    even for a leaf without continuous state.)"""

    def DoCalcTimeDerivatives(self, context, derivatives):
        self._f(context.get_time(), context.get_continuous_state_vector().value(),
                self._read_u(context), derivatives.get_mutable_vector().get_mutable_value())


def _group_symbolic(members, g, group_inputs, group_outputs, shift=False, discrete=False,
                    symbolic=None):
    """Wire the Expression forms of ``members`` into a symbolic sub-diagram and return a dict: ``xdot`` and ``outs`` (Expressions), ``names`` (variable id -> source text),
    ``n``, ``x0``, ``layout`` (member path, start, size), ``deps`` per output (time, state,
    input indices), and the variables ``t``, ``xs``, ``us``."""
    # the members' Expression forms (checked by _classify, else converted here) wired as in
    # the diagram: no float clones and no second conversion of the sub-diagram
    symbolic = {} if symbolic is None else symbolic
    b = DiagramBuilder_[Expression]()
    clones = {}
    for path, leaf in members:
        c = symbolic.pop(id(leaf), None) or _law_leaf(leaf).ToSymbolic()
        c.set_name(path.replace("/", "__"))
        clones[id(leaf)] = b.AddSystem(c)
    member_ids = set(clones)
    for (dst, i), (src, j) in g.edges.items():
        if id(dst) in member_ids and id(src) in member_ids:
            b.Connect(clones[id(src)].get_output_port(j), clones[id(dst)].get_input_port(i))
    for k, locs in enumerate(group_inputs):
        first = True
        for leaf, i in locs:
            port = clones[id(leaf)].get_input_port(i)
            if first:
                idx = b.ExportInput(port, f"u{k}")
                first = False
            else:
                b.ConnectInput(idx, port)
    for k, (leaf, j) in enumerate(group_outputs):
        b.ExportOutput(clones[id(leaf)].get_output_port(j), f"y{k}")
    sym = b.Build()
    # the default state, from the float laws (in the order of the members, as the diagram
    # orders its subsystems' states)
    layout, parts = [], []
    k = 0
    for path, leaf in members:
        lc = _law_leaf(leaf).CreateDefaultContext()
        xl = _get_discrete(lc) if discrete else lc.get_continuous_state_vector().CopyToVector()
        if xl.size:
            layout.append((path, k, xl.size))
            parts.append(xl)
            k += xl.size
    x0 = np.concatenate(parts) if parts else np.zeros(0)
    ctx = sym.CreateDefaultContext()
    n = x0.size
    names = {}
    t = Variable("t")
    names[t.get_id()] = "t"
    ctx.SetTime(Expression(t))
    xs = [Variable(f"x{i}") for i in range(n)]
    for i, v in enumerate(xs):
        names[v.get_id()] = f"x[{i}]"
    if n:
        # shift=True: the state variable is the deviation from the default state (x = x0 + z),
        # so a system whose default state is zero (SymbolicVectorSystem) starts at x0
        xe = [Expression(v) + float(a) if shift and a != 0 else Expression(v)
              for v, a in zip(xs, x0)]
        if discrete:
            _set_discrete(ctx, xe)
        else:
            ctx.SetContinuousState(xe)
    in_ids = []
    us_all = []
    off = 0
    for k in range(sym.num_input_ports()):
        size = sym.get_input_port(k).size()
        vs = [Variable(f"u{k}_{i}") for i in range(size)]
        us_all += vs
        for i, v in enumerate(vs):
            names[v.get_id()] = f"u[{off + i}]"
        in_ids.append({v.get_id() for v in vs})
        sym.get_input_port(k).FixValue(ctx, [Expression(v) for v in vs])
        off += size
    if discrete:
        # the update of the deviation: z+ = f(x0 + z) - x0
        xdot = [e - float(a) if shift and a != 0 else e
                for e, a in zip(_discrete_update(sym, ctx), x0)]
    else:
        xdot = list(sym.EvalTimeDerivatives(ctx).CopyToVector()) if n else []
    outs = [list(sym.get_output_port(k).Eval(ctx)) for k in range(sym.num_output_ports())]
    deps = []
    for exprs in outs:
        ids = set()
        for e in exprs:
            if isinstance(e, Expression):
                ids |= {v.get_id() for v in e.GetVariables()}
        deps.append((t.get_id() in ids, any(v.get_id() in ids for v in xs),
                     [k for k, s in enumerate(in_ids) if ids & s]))
    return dict(xdot=xdot, outs=outs, names=names, n=n, x0=x0, layout=layout, deps=deps,
                t=t, xs=xs, us=us_all)


def _shifted(gs):
    """A discrete group's symbolic form (:func:`_group_symbolic` with ``shift=False``) in the
    deviation ``z = x - x0`` from its default state: the update ``z+ = f(x0 + z) - x0`` and the
    outputs at ``x0 + z`` (what ``shift=True`` builds, by substitution instead of a second
    conversion of the group)."""
    sub = {v: Expression(v) + float(a) for v, a in zip(gs["xs"], gs["x0"]) if a != 0}
    if not sub:
        return gs

    def at(e):
        return e.Substitute(sub) if isinstance(e, Expression) else e
    xdot = [at(e) - float(a) if a != 0 else at(e) for e, a in zip(gs["xdot"], gs["x0"])]
    return dict(gs, xdot=xdot, outs=[[at(e) for e in o] for o in gs["outs"]])


def _add_drake_group(b, gs, in_sizes, prefix="compiled", period=0.0, merge_outputs=False):
    """The fused group as C++ systems: a ``SymbolicVectorSystem`` for the dynamics (state x,
    all inputs u, the outputs that depend on no input), one stateless ``SymbolicVectorSystem``
    per set of inputs the other outputs depend on (input [x; those inputs] -- one SVS for all of
    them would make every such output depend on every input, and so close loops that the
    original diagram does not have), ``Multiplexer``s gathering inputs and ``Demultiplexer``s
    splitting outputs. No Python runs in a derivative evaluation.

    ``merge_outputs``: every output from the dynamics SVS (its one output port then depends on
    every input; :func:`compile_diagram` falls back when that closes an algebraic loop). A
    stateless SVS costs about 1 us at every derivative evaluation of the diagram even when
    nothing reads it (the Diagram evaluates every subsystem's derivatives and the SVS its
    dummy state's, copying its whole Environment), so the CEA's two took a tenth of its run.

    Returns ``(ports_in, out_ports, state)``: for each group input the list of ports its
    source must feed, for each group output its port, and the state record (or None)."""
    from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem
    t, xs, us = gs["t"], gs["xs"], gs["us"]
    outs, deps = gs["outs"], gs["deps"]
    ports_in = [[] for _ in in_sizes]
    u_of, k0 = [], 0
    for size in in_sizes:
        u_of.append(list(us[k0:k0 + size]))
        k0 += size
    out_ports = [None] * len(outs)
    if period > 0:
        return _add_zoh_group(b, gs, in_sizes, prefix, period, ports_in, out_ports, u_of)

    def split(system, js, name):
        dm = b.AddNamedSystem(name, Demultiplexer([len(outs[j]) for j in js]))
        b.Connect(system.get_output_port(0), dm.get_input_port(0))
        for k, j in enumerate(js):
            out_ports[j] = dm.get_output_port(k)

    free = [j for j, d in enumerate(deps) if merge_outputs or not d[2]]
    dyn = None
    state_system = None
    n = gs["n"]
    x_port = None
    if n:
        y1 = [e for j in free for e in outs[j]]
        x_of_z = [Expression(z) + float(a) if a != 0 else Expression(z)
                  for z, a in zip(xs, gs["x0"])]
        rest = [j for j in range(len(outs)) if j not in free]
        # the stateless output systems below are written in the SVS's own state z = x - x0
        # (the variables xs), so they are fed z, not x
        z_out = [Expression(z) for z in xs] if rest else []
        kw = dict(time=t, state=xs, dynamics=gs["xdot"], output=x_of_z + y1 + z_out,
                  time_period=period)
        if us:
            kw["input"] = us
        dyn = b.AddNamedSystem(f"{prefix}_dynamics", SymbolicVectorSystem(**kw))
        if us:
            mux = b.AddNamedSystem(f"{prefix}_inputs", Multiplexer(list(in_sizes)))
            b.Connect(mux.get_output_port(0), dyn.get_input_port(0))
            for k in range(len(in_sizes)):
                ports_in[k].append(mux.get_input_port(k))
        state_system = f"{prefix}_dynamics"
        sizes = [n] + [len(outs[j]) for j in free] + ([n] if rest else [])
        dm = b.AddNamedSystem(f"{prefix}_state_outputs", Demultiplexer(sizes))
        b.Connect(dyn.get_output_port(0), dm.get_input_port(0))
        if rest:
            x_port = dm.get_output_port(len(sizes) - 1)      # z
        for k, j in enumerate(free):
            out_ports[j] = dm.get_output_port(k + 1)
    else:
        rest = list(range(len(outs)))
    by_inputs = {}
    for j in rest:
        by_inputs.setdefault(tuple(deps[j][2]), []).append(j)
    for q, (ins, js) in enumerate(by_inputs.items()):
        y2 = [e for j in js for e in outs[j]]
        inputs = (list(xs) if n else []) + [v for i in ins for v in u_of[i]]
        ff = _stateless_svs(b, f"{prefix}_outputs{q}", t, y2, inputs)
        if inputs:
            sizes = ([n] if n else []) + [in_sizes[i] for i in ins]
            cat = b.AddNamedSystem(f"{prefix}_outputs{q}_inputs", Multiplexer(sizes))
            b.Connect(cat.get_output_port(0), ff.get_input_port(0))
            if n:
                b.Connect(x_port, cat.get_input_port(0))
            for m, i in enumerate(ins):
                ports_in[i].append(cat.get_input_port(m + (1 if n else 0)))
        split(ff, js, f"{prefix}_outputs{q}_split")
    state = None
    if dyn is not None:        # the SVS's state z = x - x0
        state = dict(system=state_system, layout=gs["layout"],
                     offset=np.asarray(gs["x0"], float), discrete=period > 0)
    return ports_in, out_ports, state


def _selection(exprs, xs):
    """``(D, y0)`` with ``exprs == D xs + y0`` when every expression is a constant, a variable
    of ``xs`` or ``c * x`` / ``x + a`` / ``c * x + a`` of one (so that ``D z + y0`` performs the
    same float operations as the expression); else None."""
    idx = {v.get_id(): i for i, v in enumerate(xs)}
    D, y0 = np.zeros((len(exprs), len(xs))), np.zeros(len(exprs))
    for r, e in enumerate(exprs):
        if not isinstance(e, Expression):
            y0[r] = float(e)
            continue
        terms = [e]
        if e.get_kind() == ExpressionKind.Add:
            terms = list(e.Unapply()[1])
            if len(terms) != 2:
                return None
        for term in terms:
            k = term.get_kind()
            if k == ExpressionKind.Constant:
                y0[r] += term.Evaluate()
            elif k == ExpressionKind.Var and term.GetVariables().size() == 1:
                (v,) = list(term.GetVariables())
                if v.get_id() not in idx or D[r].any():
                    return None
                D[r, idx[v.get_id()]] = 1.0
            elif k == ExpressionKind.Mul:
                a = list(term.Unapply()[1])
                if (len(a) != 2 or a[0].get_kind() != ExpressionKind.Constant
                        or a[1].get_kind() != ExpressionKind.Var or D[r].any()):
                    return None
                (v,) = list(a[1].GetVariables())
                if v.get_id() not in idx:
                    return None
                D[r, idx[v.get_id()]] = a[0].Evaluate()
            else:
                return None
    return D, y0


def _stateless_svs(b, name, t, output, inputs):
    """A SymbolicVectorSystem ``y = f(t, inputs)`` without state of its own (an SVS must have
    dynamics: the Diagram calls every subsystem's derivative evaluation and drake's SVS demands
    dynamics there; so one dummy state with zero derivative, whose error estimate is zero, so
    it never limits a step, and whose evaluation reads no input)."""
    from pydrake.systems.primitives import SymbolicVectorSystem
    dummy = Variable(f"{name}_dummy_state")
    kw = dict(time=t, output=output, state=[dummy], dynamics=[Expression(0.0)])
    if inputs:
        kw["input"] = inputs
    return b.AddNamedSystem(name, SymbolicVectorSystem(**kw))


def _add_zoh_group(b, gs, in_sizes, prefix, period, ports_in, out_ports, u_of):
    """A fused discrete group in C++: its state ``z = x - x0`` held by a ``ZeroOrderHold``
    (period ``period``, offset 0, default 0, i.e. x = x0), sampling a stateless
    ``SymbolicVectorSystem`` that computes the update ``z+ = f(x0 + z, u) - x0`` from the held
    state and all the group's inputs; the group's outputs from stateless SVSs of ``z`` and the
    inputs each depends on. At a sample instant the hold takes the update evaluated on the
    pre-update state, as Drake does for a periodic discrete update: the same sequence of states
    as the original leaves. (drake 1.51's discrete ``SymbolicVectorSystem`` cannot be used: it
    asserts when the Simulator evaluates the diagram's time derivatives.)"""
    from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer, ZeroOrderHold
    t, xs, us = gs["t"], gs["xs"], gs["us"]
    outs, deps, n = gs["outs"], gs["deps"], gs["n"]
    zoh = b.AddNamedSystem(f"{prefix}_state", ZeroOrderHold(period, n))
    z_port = zoh.get_output_port()
    upd = _stateless_svs(b, f"{prefix}_update", t, list(gs["xdot"]), list(xs) + list(us))
    cat = b.AddNamedSystem(f"{prefix}_update_inputs", Multiplexer([n] + list(in_sizes)))
    b.Connect(cat.get_output_port(0), upd.get_input_port(0))
    b.Connect(z_port, cat.get_input_port(0))
    for k in range(len(in_sizes)):
        ports_in[k].append(cat.get_input_port(k + 1))
    b.Connect(upd.get_output_port(0), zoh.get_input_port())
    # outputs that pick one held state (times a coefficient, plus a constant) or are constant:
    # one stateless AffineSystem y = D z + y0 (the same float operations as the SVS; Drake
    # evaluates no derivative of a system without state, unlike a stateless SVS's dummy)
    picks = [j for j in range(len(outs)) if not deps[j][0] and not deps[j][2]
             and _selection(outs[j], xs) is not None]
    if picks:
        D = np.vstack([_selection(outs[j], xs)[0] for j in picks])
        y0 = np.concatenate([_selection(outs[j], xs)[1] for j in picks])
        sel = b.AddNamedSystem(f"{prefix}_held_outputs", AffineSystem(
            np.zeros((0, 0)), np.zeros((0, n)), np.zeros(0), np.zeros((D.shape[0], 0)), D, y0))
        b.Connect(z_port, sel.get_input_port())
        dm = b.AddNamedSystem(f"{prefix}_held_outputs_split",
                              Demultiplexer([len(outs[j]) for j in picks]))
        b.Connect(sel.get_output_port(), dm.get_input_port(0))
        for k, j in enumerate(picks):
            out_ports[j] = dm.get_output_port(k)
    by_inputs = {}
    for j in range(len(outs)):
        if j not in picks:
            by_inputs.setdefault(tuple(deps[j][2]), []).append(j)
    for q, (ins, js) in enumerate(by_inputs.items()):
        y = [e for j in js for e in outs[j]]
        sv = _stateless_svs(b, f"{prefix}_outputs{q}", t, y,
                            list(xs) + [v for i in ins for v in u_of[i]])
        sizes = [n] + [in_sizes[i] for i in ins]
        mux = b.AddNamedSystem(f"{prefix}_outputs{q}_inputs", Multiplexer(sizes))
        b.Connect(mux.get_output_port(0), sv.get_input_port(0))
        b.Connect(z_port, mux.get_input_port(0))
        for m, i in enumerate(ins):
            ports_in[i].append(mux.get_input_port(m + 1))
        dm = b.AddNamedSystem(f"{prefix}_outputs{q}_split",
                              Demultiplexer([len(outs[j]) for j in js]))
        b.Connect(sv.get_output_port(0), dm.get_input_port(0))
        for k, j in enumerate(js):
            out_ports[j] = dm.get_output_port(k)
    state = dict(system=f"{prefix}_state", layout=gs["layout"],
                 offset=np.asarray(gs["x0"], float), discrete=True)
    return ports_in, out_ports, state


def _plan(g, groups):
    """Each group's inputs (distinct sources outside it, each once) and outputs (read outside it
    or exported); returns ``(group_of, ginfo)``."""
    group_of = {id(leaf): key for key, mem in groups.items() for _, leaf in mem}
    ext_in = {}
    for name, locs in g.inputs:
        for leaf, i in locs:
            ext_in[(id(leaf), i)] = name

    ginfo = {}
    for key, mem in groups.items():
        gin, in_key = [], {}
        for path, leaf in mem:
            for i in range(leaf.num_input_ports()):
                src = g.edges.get((leaf, i))
                if src is not None:
                    if group_of.get(id(src[0])) == key:
                        continue
                    k = ("leaf", id(src[0]), src[1])
                elif (id(leaf), i) in ext_in:
                    k = ("export", ext_in[(id(leaf), i)])
                else:
                    continue        # unconnected: stays unconnected (an error if evaluated)
                if k not in in_key:
                    in_key[k] = len(gin)
                    gin.append({"key": k, "locs": [], "size": leaf.get_input_port(i).size(),
                                "src": src})
                gin[in_key[k]]["locs"].append((leaf, i))
        ginfo[key] = {"members": mem, "inputs": gin, "in_key": in_key, "outputs": [],
                      "out_key": {}, "in_ports": [], "out_ports": []}

    def need_out(src):
        gi = ginfo[group_of[id(src[0])]]
        k = (id(src[0]), src[1])
        if k not in gi["out_key"]:
            gi["out_key"][k] = len(gi["outputs"])
            gi["outputs"].append(src)
    for (dst, i), src in g.edges.items():
        if id(src[0]) in group_of and group_of.get(id(dst)) != group_of[id(src[0])]:
            need_out(src)
    for name, src in g.outputs:
        if id(src[0]) in group_of:
            need_out(src)

    return group_of, ginfo


def compile_diagram(diagram, *, exclude=(), backend: str | None = None) -> Diagram:
    """A Diagram equal to ``diagram`` whose compilable leaves run fused (see the module
    docstring for what is compilable and how each kind of group runs).

    Parameters
    ----------
    diagram : pydrake Diagram (float)
    exclude : iterable of str
        Leaf names or type names to keep as they are.
    backend : {None, 'drake', 'numba', 'python'}
        Continuous groups: ``None``/``'drake'`` as C++ ``SymbolicVectorSystem``s (the fastest
        measured here), ``'numba'`` or ``'python'`` as generated code behind one Python leaf.
        Discrete groups: C++ (a ``ZeroOrderHold`` sampling a ``SymbolicVectorSystem``) with
        the drake backend up to :data:`DISCRETE_SVS_MAX_CHARS` printed characters, else generated
        Python.

    Returns
    -------
    Diagram
        Same exported ports (names, sizes, order). ``compiled.compile_info`` is a dict:
        ``groups`` (group name -> fused leaf paths), ``kept`` (leaf path -> why it is not
        fused), ``states`` (how each fused state maps to the original leaves, used by
        :func:`transfer_state`), ``source`` (generated code, if any).

    Raises
    ------
    TypeError
        ``diagram`` is not a Diagram.
    ValueError
        An unknown ``backend``.
    CompileError
        A kept leaf that can neither be copied nor recreated, a copy whose default state
        differs, or an expression that cannot be printed.
    """
    if not isinstance(diagram, Diagram):
        raise TypeError(f"compile_diagram() needs a pydrake Diagram, got {type(diagram).__name__}")
    if backend is None:
        backend = "drake"
    if backend not in ("drake", "numba", "python"):
        raise ValueError(f"backend = {backend!r} is not allowed: must be 'drake', 'numba' or "
                         "'python'")
    exclude = set(exclude)
    g = _flatten(diagram)
    root_ctx = diagram.CreateDefaultContext()
    groups, kept, symbolic = {}, [], {}
    for path, leaf in g.leaves:
        key, why = _classify(leaf, exclude, _operating_inputs(leaf, root_ctx), symbolic)
        if key is None:
            kept.append((path, leaf, why))
        else:
            groups.setdefault(key, []).append((path, leaf))
    while True:
        group_of, ginfo = _plan(g, groups)
        too_large = None
        for key, gi in ginfo.items():
            discrete = key != "continuous"
            # drake backend, discrete group: a ZeroOrderHold of the state sampling a stateless
            # SymbolicVectorSystem update (_add_zoh_group)
            gi["backend"] = backend
            # a discrete group is first built unshifted (the generated-Python leaf holds x);
            # only a small one, which the drake backend runs in C++, is shifted below
            gi["gs"] = _group_symbolic(gi["members"], g, [x["locs"] for x in gi["inputs"]],
                                       gi["outputs"],
                                       shift=(backend == "drake" and not discrete),
                                       discrete=discrete, symbolic=symbolic)
            exprs = list(gi["gs"]["xdot"]) + [e for o in gi["gs"]["outs"] for e in o]
            if not _fits(exprs, MAX_TREE_NODES):
                too_large = key
                break
            if discrete and backend == "drake":
                if _printed_length(exprs) > DISCRETE_SVS_MAX_CHARS:
                    # interpreted without sharing, a large update costs more in C++ than the
                    # generated Python (which shares common sub-expressions) costs with its call
                    gi["backend"] = "python"
                else:     # the ZeroOrderHold starts at zero: it holds z = x - x0
                    gi["gs"] = _shifted(gi["gs"])
        if too_large is None:
            break
        for path, leaf in groups.pop(too_large):      # keep that group's leaves as they are
            kept.append((path, leaf, f"its fused group's expressions exceed {MAX_TREE_NODES} "
                                     "tree nodes"))

    def assemble(merge):
        # merge: every output of the continuous group from its dynamics SVS (see
        # _add_drake_group); Build() refuses it if that closes an algebraic loop
        b = DiagramBuilder()
        info = {"members": [p for mem in groups.values() for p, _ in mem],
                "groups": {("continuous" if k == "continuous" else f"discrete {k[1]:g} s"):
                           [p for p, _ in mem] for k, mem in groups.items()},
                "kept": {p: why for p, _, why in kept}, "backend": backend, "source": "",
                "states": []}
        n_discrete = 0
        for key, gi in ginfo.items():
            discrete = key != "continuous"
            group_backend, gs = gi["backend"], gi["gs"]
            in_sizes = [x["size"] for x in gi["inputs"]]
            if group_backend == "drake":
                prefix = "compiled" if not discrete else f"compiled_discrete{n_discrete}"
                n_discrete += discrete
                gi["in_ports"], gi["out_ports"], state = _add_drake_group(
                    b, gs, in_sizes, prefix=prefix, period=key[1] if discrete else 0.0,
                    merge_outputs=merge)
                if state:
                    info["states"].append(state)
            else:
                fns = {"xdot": gs["xdot"]}
                fns.update({f"y{j}": o for j, o in enumerate(gs["outs"])})
                source = codegen(fns, gs["names"], safe=(group_backend == "python"))
                name = "compiled" if not discrete else f"compiled_discrete{n_discrete}"
                n_discrete += discrete
                cls = _CompiledContinuousSubsystem if gs["n"] and not discrete else CompiledSubsystem
                comp = cls(
                    period=key[1] if discrete else None,
                    n_state=gs["n"], x0=gs["x0"], input_sizes=in_sizes,
                    output_sizes=[len(o) for o in gs["outs"]], fns=_load(source, list(fns), group_backend),
                    output_deps=gs["deps"], source=source,
                    input_names=[str(x["key"]) for x in gi["inputs"]],
                    output_names=[f"{src[0].get_name()}.{src[0].get_output_port(src[1]).get_name()}"
                                  for src in gi["outputs"]],
                    state_layout=gs["layout"], members=[p for p, _ in gi["members"]])
                comp.set_name(name)
                b.AddSystem(comp)
                info["source"] += source
                if gs["n"]:
                    info["states"].append(dict(system=name, layout=gs["layout"],
                                               offset=np.zeros(gs["n"]), discrete=discrete))
                gi["in_ports"] = [[comp.get_input_port(k)] for k in range(len(in_sizes))]
                gi["out_ports"] = [comp.get_output_port(j) for j in range(len(gi["outputs"]))]
        copies = {}
        for path, leaf, _ in kept:
            c = b.AddSystem(_copy_leaf(leaf))
            c.set_name(path.replace("/", "__"))
            copies[id(leaf)] = c

        def out_port(src):
            leaf, j = src
            if id(leaf) in group_of:
                gi = ginfo[group_of[id(leaf)]]
                return gi["out_ports"][gi["out_key"][(id(leaf), j)]]
            return copies[id(leaf)].get_output_port(j)

        for (dst, i), src in g.edges.items():             # kept leaves' inputs
            if id(dst) in copies:
                b.Connect(out_port(src), copies[id(dst)].get_input_port(i))
        for gi in ginfo.values():                         # groups' inputs from outside them
            for k, x in enumerate(gi["inputs"]):
                if x["key"][0] == "leaf":
                    for port in gi["in_ports"][k]:
                        b.Connect(out_port(x["src"]), port)
        for name, locs in g.inputs:                       # exported inputs
            targets = []
            for leaf, i in locs:
                if id(leaf) in group_of:
                    gi = ginfo[group_of[id(leaf)]]
                    ports = gi["in_ports"][gi["in_key"][("export", name)]]
                else:
                    ports = [copies[id(leaf)].get_input_port(i)]
                for port in ports:
                    if all(p is not port for p in targets):
                        targets.append(port)
            idx = None
            for port in targets:
                if idx is None:
                    idx = b.ExportInput(port, name)
                else:
                    b.ConnectInput(idx, port)
            if idx is None:
                raise CompileError(f"exported input {name!r} feeds no leaf")
        for name, src in g.outputs:
            b.ExportOutput(out_port(src), name)
        d = b.Build()
        return b, d, info

    try:
        b, d, info = assemble(True)
    except RuntimeError as err:
        if "algebraic loop" not in str(err).lower():
            raise
        b, d, info = assemble(False)
    d.set_name(diagram.get_name())
    d.compile_info = info
    return d


def transfer_state(source_diagram, source_context, compiled, compiled_context):
    """Copy the state of ``source_diagram`` (in its own root context ``source_context``) into
    ``compiled`` (made by :func:`compile_diagram` from it), in ``compiled_context``."""
    src = _flatten(source_diagram)
    by_path = {path: leaf.GetMyContextFromRoot(source_context) for path, leaf in src.leaves}
    info = getattr(compiled, "compile_info", {})
    states = {st["system"]: st for st in info.get("states", [])}
    for sub in compiled.GetSystems():
        sc = compiled.GetMutableSubsystemContext(sub, compiled_context)
        st = states.get(sub.get_name())
        if st is not None:
            x = np.zeros(st["offset"].size)
            for path, start, n in st["layout"]:
                oc = by_path[path]
                x[start:start + n] = (_get_discrete(oc) if st["discrete"] else
                                      oc.get_continuous_state_vector().CopyToVector())
            if st["discrete"]:
                sc.SetDiscreteState(0, x - st["offset"])
            else:
                sc.SetContinuousState(x - st["offset"])
            continue
        if sub.get_name().startswith("compiled"):
            continue
        path = sub.get_name().replace("__", "/")
        oc = by_path[path]
        if oc.num_continuous_states():
            sc.SetContinuousState(oc.get_continuous_state_vector().CopyToVector())
        for gi in range(oc.num_discrete_state_groups()):
            sc.SetDiscreteState(gi, oc.get_discrete_state(gi).CopyToVector())
        for ai in range(oc.num_abstract_states()):
            sc.get_mutable_abstract_state(ai).SetFrom(oc.get_abstract_state(ai))
