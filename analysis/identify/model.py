"""The model side of identification: parameter paths and their declared bounds, the diagram
run on a record's inputs (float, or AutoDiffXd for the gradient), and the frequency response.

Parameter paths are the ``.replace`` paths of :mod:`drake_actuators.params`
(``spring__stiffness``): :func:`parameter_paths` lists every real-valued field of a parameter
tree, :func:`declared_bounds` reads the bound a field declares with ``param()``.

A time record is run in a harness (one ``TrajectorySource`` per exported input, zero-order hold
or linear between its samples) by Drake's ``Simulator`` with a **fixed-step** integrator
(``substeps`` steps per record sample): the model is then a smooth function of its parameters,
so finite differences and AutoDiffXd agree to round-off (an error-controlled integrator's step
choices would make it piecewise). The AutoDiffXd run converts the harness with
``ToAutoDiffXd()`` after giving the leaves that hold a fitted parameter set, in the construction
record the conversion replays, a copy whose fitted fields are AutoDiffXd seeds (private to that
run, it skips the float checks), so the AutoDiffXd leaves are constructed from the seeds;
:func:`check_autodiff` verifies, before a fit uses it, that the derivatives so obtained equal
finite differences of the float model's state derivatives and outputs at a perturbed state (a
leaf that reads a parameter outside its construction record would fail that check, and the
fit then falls back to finite differences, saying why).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Callable, Mapping, Sequence

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue
from pydrake.systems.analysis import Simulator, Simulator_
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from simulation.compiled import compile_diagram, transfer_state
from drake_actuators.params import Params, _field_kinds, _parse_bound, field_info

__all__ = ["parameter_paths", "declared_bounds", "get_value", "params_to_dict",
           "params_from_dict", "reference", "resolve", "run_time_record", "check_autodiff",
           "frequency_model", "exported_ports", "seeded_autodiff"]


# --- parameter paths ------------------------------------------------------------------------

def parameter_paths(params, prefix: str = "") -> list[str]:
    """Every real-valued (``float``) field of the parameter tree ``params`` as a ``.replace``
    path (``motor__viscous_friction``), nested sets recursed. A plain mapping of named values
    (a paper's reading: ``{"fluid_bulk_modulus": 1.4e9, ...}``) is a flat parameter set: its
    real-valued keys are the paths."""
    if isinstance(params, Mapping):
        return [prefix + k for k, v in params.items()
                if isinstance(v, (int, float)) and not isinstance(v, bool)]
    out = []
    for name, kind, _opt, _target in _field_kinds(type(params)):
        value = getattr(params, name)
        if kind == "float" and value is not None:
            out.append(prefix + name)
        elif dataclasses.is_dataclass(value) and isinstance(value, Params):
            out.extend(parameter_paths(value, prefix + name + "__"))
    return out


def _owner(params, path: str):
    """(the parameter set holding the field, the field name) of ``path``."""
    *heads, leaf = path.split("__")
    obj = params
    for h in heads:
        obj = getattr(obj, h)
    return obj, leaf


def get_value(params, path: str) -> float:
    if isinstance(params, Mapping):
        return float(params[path])
    obj, leaf = _owner(params, path)
    return float(getattr(obj, leaf))


def declared_bounds(params, path: str) -> tuple[float, float, str]:
    """``(lo, hi, text)`` of the bound the field at ``path`` declares (``(-inf, inf, "")``
    when none; always for a mapping of values); a bound naming another field reads its
    value."""
    if isinstance(params, Mapping):
        return -math.inf, math.inf, ""
    obj, leaf = _owner(params, path)
    info = field_info(obj).get(leaf)
    if not info or not info.get("bound"):
        return -math.inf, math.inf, ""
    b = _parse_bound(info["bound"])
    lo = getattr(obj, b.lo) if isinstance(b.lo, str) else b.lo
    hi = getattr(obj, b.hi) if isinstance(b.hi, str) else b.hi
    return float(lo), float(hi), info["bound"]


def unit_of(params, path: str) -> str:
    if isinstance(params, Mapping):
        return ""
    obj, leaf = _owner(params, path)
    return (field_info(obj).get(leaf) or {}).get("unit", "")


# --- plain data: parameter objects and functions ----------------------------------------------

def reference(obj) -> str | None:
    """``"module:qualname"`` of a module-level function or class (None for a lambda or a
    closure)."""
    mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", "")
    if not mod or "<" in qual:
        return None
    return f"{mod}:{qual}"


def resolve(ref: str):
    mod, qual = ref.split(":")
    obj = importlib.import_module(mod)
    for part in qual.split("."):
        obj = getattr(obj, part)
    return obj


def params_to_dict(p) -> dict:
    """A parameter tree as JSON-ready data (``{"__class__": "module:qualname", field: ...}``;
    a mapping of values: ``{"__class__": None, name: value, ...}``)."""
    if isinstance(p, Mapping):
        return {"__class__": None, **p}
    out = {"__class__": reference(type(p))}
    for f in dataclasses.fields(p):
        v = getattr(p, f.name)
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            out[f.name] = params_to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = {"__tuple__": [params_to_dict(x) if dataclasses.is_dataclass(x) else x
                                         for x in v]}
        else:
            out[f.name] = v
    return out


def params_from_dict(d: Mapping):
    """The inverse of :func:`params_to_dict` (validated by the class, as any instance)."""
    if d.get("__class__") is None:
        return {k: v for k, v in d.items() if k != "__class__"}
    cls = resolve(d["__class__"])
    kw = {}
    for k, v in d.items():
        if k == "__class__":
            continue
        if isinstance(v, Mapping) and "__class__" in v:
            v = params_from_dict(v)
        elif isinstance(v, Mapping) and "__tuple__" in v:
            v = tuple(params_from_dict(x) if isinstance(x, Mapping) else x for x in v["__tuple__"])
        kw[k] = v
    return cls(**kw)


# --- ports ----------------------------------------------------------------------------------

def exported_ports(diagram) -> tuple[list[str], list[str]]:
    """(exported vector input names, exported vector output names)."""
    from simulation.introspection import vector_input_names, vector_output_names
    return vector_input_names(diagram), vector_output_names(diagram)


# --- the run of a time record -------------------------------------------------------------------

def _source(value, size, interpolation):
    if isinstance(value, float):
        return ConstantVectorSource(np.full(size, value))
    t, u = value
    if u.shape[1] != size:
        u = np.broadcast_to(u, (u.shape[0], size))
    make = (PiecewisePolynomial.ZeroOrderHold if interpolation == "zoh"
            else PiecewisePolynomial.FirstOrderHold)
    return TrajectorySource(make(t, np.ascontiguousarray(u.T)))


def _harness(plant, record, outputs):
    b = DiagramBuilder()
    b.AddSystem(plant)
    ins, _ = exported_ports(plant)
    for name in ins:
        port = plant.GetInputPort(name)
        src = b.AddSystem(_source(record.inputs[name], port.size(), record.interpolation))
        b.Connect(src.get_output_port(0), port)
    for name in outputs:
        b.ExportOutput(plant.GetOutputPort(name), name)
    return b.Build()


def _ad_params(p, replacements: Mapping[int, Mapping[str, object]]):
    """A copy of the parameter tree ``p`` in which the sets whose ``id`` is a key of
    ``replacements`` get those fields replaced (AutoDiffXd values), without the float checks."""
    if not (dataclasses.is_dataclass(p) and not isinstance(p, type)):
        return p
    changes = {}
    for f in dataclasses.fields(p):
        v = getattr(p, f.name)
        nv = _ad_params(v, replacements)
        if nv is not v:
            changes[f.name] = nv
    changes.update(replacements.get(id(p), {}))
    if not changes:
        return p
    new = object.__new__(type(p))
    for f in dataclasses.fields(p):
        object.__setattr__(new, f.name, changes.get(f.name, getattr(p, f.name)))
    return new


def _contains(p, target) -> bool:
    if p is target:
        return True
    if dataclasses.is_dataclass(p) and not isinstance(p, type):
        return any(_contains(getattr(p, f.name), target) for f in dataclasses.fields(p))
    return False


def _leaves(system):
    out = []

    def walk(sys):
        if hasattr(sys, "GetSystems"):
            for child in sys.GetSystems():
                walk(child)
        else:
            out.append(sys)
    walk(system)
    return out


def _ad_class(leaf):
    """The AutoDiffXd instantiation of a float leaf's TemplateSystem (None if not found)."""
    import sys
    cls = type(leaf)
    name = cls.__name__.split("\U0001d4e3")[0]
    template = getattr(sys.modules.get(cls.__module__), name, None)
    try:
        return template[AutoDiffXd]
    except Exception:  # noqa: BLE001 - not a TemplateSystem
        return None


def seeded_autodiff(system, params, paths, seeds):
    """``system.ToAutoDiffXd()`` in which every leaf whose construction arguments hold a
    parameter set of ``paths`` is constructed with a copy whose seeded fields are the
    AutoDiffXd ``seeds`` (also what its constructor derives from them). The float diagram is not
    changed; the AutoDiffXd leaves keep the float arguments as their construction record, so a
    later conversion from them (Drake's symbolic direct-feedthrough test) builds from numbers.

    Returns ``(autodiff system, paths no leaf holds)``."""
    owners = {}
    for path, s in zip(paths, seeds):
        obj, leaf = _owner(params, path)
        owners.setdefault(id(obj), (obj, {}))[1][leaf] = s
    found, seeded, classes = set(), {}, {}
    for leaf in _leaves(system):
        rec = getattr(leaf, "_construction", None)
        if rec is None:
            continue
        args, kwargs = rec
        hit = set()

        def swap(a):
            repl = {k: v[1] for k, v in owners.items() if _contains(a, v[0])}
            hit.update(repl)
            return _ad_params(a, repl) if repl else a
        new = (tuple(swap(a) for a in args), {k: swap(v) for k, v in kwargs.items()})
        cls = _ad_class(leaf) if hit else None
        if cls is not None:
            found |= hit
            seeded[id(leaf)] = new
            classes[cls] = cls.__dict__.get("_construct_copy")
    missing = [p for p in paths if id(_owner(params, p)[0]) not in found]

    def patch(cls, original):
        def _construct_copy(self, other, converter=None):
            rec = seeded.get(id(other))
            if rec is None:
                return original(self, other, converter=converter)
            cls._construct(self, *rec[0], converter=converter, **rec[1])
            self._construction = other._construction
        return _construct_copy
    try:
        for cls, original in classes.items():
            cls._construct_copy = patch(cls, original)
        ad = system.ToAutoDiffXd()
    finally:
        for cls, original in classes.items():
            cls._construct_copy = original
    return ad, missing


_SCHEMES = ("runge_kutta2", "runge_kutta3", "runge_kutta5")


def _integrate(simulator, scheme, h):
    """A fixed-step integrator of step ``h`` (Drake's ``ResetIntegratorFromFlags``)."""
    from pydrake.systems.analysis import ResetIntegratorFromFlags
    if scheme not in _SCHEMES:
        raise ValueError(f"integrator = {scheme!r} is not allowed: must be one of {_SCHEMES} "
                         "(run with fixed steps)")
    ad = isinstance(simulator, Simulator_[AutoDiffXd])
    integ = ResetIntegratorFromFlags(simulator, scheme, AutoDiffXd(h) if ad else h)
    if not integ.get_fixed_step_mode():
        integ.set_fixed_step_mode(True)


def run_time_record(builder: Callable, params, record, outputs: Sequence[str], *,
                    paths: Sequence[str] = (), x0_fitted: np.ndarray | None = None,
                    autodiff: bool = False, compiled: bool = True,
                    integrator: str = "runge_kutta3", substeps: int = 4,
                    initial_state=None) -> tuple[dict, dict | None]:
    """Simulate ``builder(params)`` on ``record``'s inputs; the model's ``outputs`` at the
    record's times, ``{name: (N, k)}``, and with ``autodiff`` their derivatives
    ``{name: (N, k, n)}`` with respect to ``paths`` (then the fitted initial state entries).

    ``initial_state``: the full state vector (None: the diagram's default); ``x0_fitted``
    overrides the continuous state (fitted: its entries are seeded after the parameters).
    """
    plant = builder(params)
    n_p = len(paths)
    n_x = 0 if x0_fitted is None else x0_fitted.size
    n = n_p + n_x
    # the initial state in the plant's own layout (full vector, continuous part first)
    pctx = plant.CreateDefaultContext()
    if initial_state is not None:
        full = np.asarray(initial_state, float)
        nc = pctx.num_continuous_states()
        pctx.SetContinuousState(full[:nc])
        if full.size > nc:
            _set_discrete(pctx, full[nc:])
    if x0_fitted is not None:
        pctx.SetContinuousState(np.asarray(x0_fitted, float))
    if autodiff:
        seeds = [AutoDiffXd(get_value(params, p), np.eye(n)[k]) for k, p in enumerate(paths)]
        harness, missing = seeded_autodiff(_harness(plant, record, outputs), params, paths,
                                           seeds)
        if missing:
            raise LookupError(f"no leaf of the diagram holds the parameter set of {missing} "
                              "unchanged (the builder derives it), so AutoDiffXd cannot seed it")
        simulator = Simulator_[AutoDiffXd](harness)
        ctx = simulator.get_mutable_context()
        inner = harness.GetMutableSubsystemContext(harness.GetSystems()[0], ctx)
        xc = pctx.get_continuous_state_vector().CopyToVector()
        x = [AutoDiffXd(float(v), np.eye(n)[n_p + k] if x0_fitted is not None else np.zeros(n))
             for k, v in enumerate(xc)]
        if x:
            inner.SetContinuousState(np.array(x, dtype=object))
        xd = _get_discrete(pctx)
        if xd.size:
            _set_discrete(inner, [AutoDiffXd(float(v), np.zeros(n)) for v in xd])
    else:
        inner_plant = compile_diagram(plant) if compiled else plant
        harness = _harness(inner_plant, record, outputs)
        simulator = Simulator(harness)
        ctx = simulator.get_mutable_context()
        inner = harness.GetMutableSubsystemContext(inner_plant, ctx)
        if inner_plant is plant:
            inner.SetStateAndParametersFrom(pctx)
        else:
            transfer_state(plant, pctx, inner_plant, inner)
    t = record.time
    ctx.SetTime(float(t[0]))
    h = float(np.min(np.diff(t))) / substeps
    _integrate(simulator, integrator, h)
    simulator.Initialize()
    ports = [harness.GetOutputPort(k) for k in outputs]
    vals = {k: np.empty((t.size, p.size())) for k, p in zip(outputs, ports)}
    grads = {k: np.zeros((t.size, p.size(), n_p + (0 if x0_fitted is None else x0_fitted.size)))
             for k, p in zip(outputs, ports)} if autodiff else None
    for i, ti in enumerate(t):
        if ti > ctx.get_time():
            simulator.AdvanceTo(float(ti))
        for k, p in zip(outputs, ports):
            y = p.Eval(ctx)
            if autodiff:
                vals[k][i] = ExtractValue(y).ravel()
                g = ExtractGradient(y)
                if g.size:
                    grads[k][i, :, :g.shape[1]] = g
            else:
                vals[k][i] = y
    return vals, grads


def _set_discrete(ctx, xd):
    k = 0
    for g in range(ctx.num_discrete_state_groups()):
        v = ctx.get_mutable_discrete_state(g)
        m = v.size()
        v.SetFromVector(np.asarray(xd[k:k + m], dtype=object if m and not isinstance(
            xd[k], float) else float))
        k += m


def _get_discrete(ctx):
    from simulation.introspection import get_all_discrete_state
    return get_all_discrete_state(ctx)


def check_autodiff(builder, params, paths, outputs, u0: Mapping, rtol: float = 1e-5,
                   seed: int = 0) -> str | None:
    """None when the AutoDiffXd seeding of ``paths`` gives the same derivatives of the state
    derivatives and of ``outputs`` as central differences of the float model (at the default
    state plus a seeded perturbation, inputs ``u0``); otherwise the reason it does not."""
    plant = builder(params)
    n = len(paths)
    seeds = [AutoDiffXd(get_value(params, p), np.eye(n)[k]) for k, p in enumerate(paths)]
    try:
        ad, missing = seeded_autodiff(plant, params, paths, seeds)
    except Exception as err:  # noqa: BLE001 - a leaf without AutoDiffXd: say which
        return f"the diagram does not convert to AutoDiffXd with seeded parameters ({err})"
    if missing:
        return (f"no leaf holds the parameter set of {missing} unchanged (the builder derives "
                "it from the parameters)")
    rng = np.random.default_rng(seed)
    ctx = plant.CreateDefaultContext()
    xc = ctx.get_continuous_state_vector().CopyToVector()
    x = xc + 1e-3 * (1 + np.abs(xc)) * rng.standard_normal(xc.size)
    ins, _ = exported_ports(plant)

    def float_eval(p):
        d = builder(p)
        c = d.CreateDefaultContext()
        c.SetContinuousState(x)
        for name in ins:
            port = d.GetInputPort(name)
            port.FixValue(c, np.full(port.size(), float(u0.get(name, 0.0))) + 0.1)
        parts = [d.EvalTimeDerivatives(c).CopyToVector()] if x.size else []
        parts += [np.asarray(d.GetOutputPort(o).Eval(c), float) for o in outputs]
        return np.concatenate(parts)

    actx = ad.CreateDefaultContext()
    actx.SetContinuousState(np.array([AutoDiffXd(v, np.zeros(n)) for v in x], dtype=object))
    for name in ins:
        port = ad.GetInputPort(name)
        port.FixValue(actx, np.array([AutoDiffXd(float(u0.get(name, 0.0)) + 0.1, np.zeros(n))
                                      for _ in range(port.size())], dtype=object))
    parts = [ad.EvalTimeDerivatives(actx).CopyToVector()] if x.size else []
    parts += [ad.GetOutputPort(o).Eval(actx) for o in outputs]
    yad = np.concatenate([np.asarray(v, dtype=object) for v in parts])
    G = np.zeros((yad.size, n))
    g = ExtractGradient(yad)
    if g.size:
        G[:, :g.shape[1]] = g
    for k, path in enumerate(paths):
        v = get_value(params, path)
        h = 1e-6 * max(abs(v), 1e-12)
        hi = float_eval(params.replace(**{path: v + h}))
        lo = float_eval(params.replace(**{path: v - h}))
        fd = (hi - lo) / (2 * h)
        scale = np.maximum(np.abs(fd), np.abs(G[:, k])).max() + 1e-300
        if np.max(np.abs(fd - G[:, k])) > rtol * scale + 1e-12 * np.abs(hi).max():
            return (f"the AutoDiffXd derivative with respect to {path!r} differs from central "
                    f"differences (max {np.max(np.abs(fd - G[:, k])):.3g} against a scale "
                    f"{scale:.3g}): a leaf computes from it at construction")
    return None


# --- frequency responses --------------------------------------------------------------------

def frequency_model(diagram, record) -> np.ndarray:
    """The model's complex response at ``record``'s frequencies: the linearization at
    ``record.at`` (``method="linearization"``) or the simulated stepped sines."""
    if record.method == "linearization":
        from analysis.linearization import linearize
        ss = linearize(diagram, record.input, record.output, at=record.at)
        A, B, C, D = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C, ss.D))
        iu, iy = record.input_index, record.output_index
        out = np.empty(record.omega.size, complex)
        eye = np.eye(A.shape[0])
        for k, w in enumerate(record.omega):
            if A.size:
                x = np.linalg.solve(1j * w * eye - A, B[:, iu])
                out[k] = C[iy] @ x + D[iy, iu]
            else:
                out[k] = D[iy, iu]
        return out
    from analysis.excitation import simulated_frequency_response
    r = simulated_frequency_response(diagram, record.input, record.output, record.f_hz,
                                     record.amplitude, at=record.at)
    return np.asarray(r.response, complex)
