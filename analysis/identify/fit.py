"""The joint fit of a diagram's parameters to records (:func:`identify`) and its result."""

from __future__ import annotations

import json
import math
import os
import tempfile
import time as _time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from analysis.fitting import Transform, at_bounds, solve, uncertainty
from analysis.identify.model import (check_autodiff, declared_bounds, exported_ports,
                                     frequency_model, get_value, params_from_dict,
                                     params_to_dict, parameter_paths, reference, resolve,
                                     run_time_record, unit_of)
from analysis.identify.records import (FrequencyRecord, TargetRecord, TimeRecord,
                                       port_unit, record_from_dict, same_unit)

__all__ = ["identify", "IdentificationResult", "IdentificationError", "GRADIENTS"]

GRADIENTS = ("auto", "autodiff", "finite_differences")


class IdentificationError(ValueError):
    """A fit refused before any simulation (the message names the record, signal or
    parameter, and lists the valid ones)."""


# --------------------------------------------------------------------------- the problem

@dataclass
class _Problem:
    builder: Callable
    base: object
    names: list          # parameter paths, then "<record>.x0[k]"
    paths: list          # parameter paths only
    transforms: list
    lo: np.ndarray
    hi: np.ndarray
    records: list
    x0_slots: dict       # record name -> slice into names of its fitted initial state
    options: dict
    counters: dict = field(default_factory=lambda: {"simulations": 0, "autodiff_simulations": 0,
                                                    "linearizations": 0, "seconds": 0.0,
                                                    "autodiff_seconds": 0.0, "pool_runs": 0})

    def values(self, z):
        return [tr.to_x(v) for tr, v in zip(self.transforms, z)]

    def params_at(self, z):
        x = self.values(z)
        if isinstance(self.base, Mapping):      # a reading's named values
            return dict(self.base, **{p: x[k] for k, p in enumerate(self.paths)})
        return self.base.replace(**{p: x[k] for k, p in enumerate(self.paths)}) \
            if self.paths else self.base

    def x0_at(self, z, rec):
        sl = self.x0_slots.get(rec.name)
        return None if sl is None else np.asarray(self.values(z)[sl], float)


def _initial(rec, prob, params):
    if isinstance(rec.initial_state, np.ndarray):
        return rec.initial_state
    if rec.initial_state == "equilibrium":
        from analysis.linearization import find_equilibrium
        u0 = {k: (v if isinstance(v, float) else v[1][0]) for k, v in rec.inputs.items()}
        return find_equilibrium(prob.builder(params), inputs=u0)
    return None


def _residual_time(prob, rec, z, autodiff=False):
    params = prob.params_at(z)
    opts = prob.options
    t0 = _time.perf_counter()
    vals, grads = run_time_record(
        prob.builder, params, rec, list(rec.outputs), paths=prob.paths if autodiff else (),
        x0_fitted=prob.x0_at(z, rec), autodiff=autodiff, compiled=opts["compiled"],
        integrator=opts["integrator"], substeps=opts["substeps"],
        initial_state=_initial(rec, prob, params))
    dt = _time.perf_counter() - t0
    key = "autodiff_simulations" if autodiff else "simulations"
    prob.counters[key] += 1
    prob.counters["autodiff_seconds" if autodiff else "seconds"] += dt
    parts, jparts = [], []
    for k, y in rec.outputs.items():
        m = rec.mask[k]
        parts.append(((vals[k] - y)[m] / rec.noise[k]).ravel())
        if autodiff:
            g = grads[k][m] / rec.noise[k]          # (used N, size, n_p + n_x) in physical units
            jac = np.zeros(g.shape[:2] + (len(prob.names),))
            for j in range(len(prob.paths)):
                jac[..., j] = g[..., j] * prob.transforms[j].dx_dz(z[j])
            sl = prob.x0_slots.get(rec.name)
            if sl is not None:
                for c, j in enumerate(range(sl.start, sl.stop)):
                    jac[..., j] = g[..., len(prob.paths) + c] * prob.transforms[j].dx_dz(z[j])
            jparts.append(jac.reshape(-1, len(prob.names)))
    r = np.concatenate(parts)
    return (r, np.concatenate(jparts)) if autodiff else r


def _residual_frequency(prob, rec, z):
    G = frequency_model(prob.builder(prob.params_at(z)), rec)
    prob.counters["linearizations" if rec.method == "linearization" else "simulations"] += 1
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.log(G[rec.mask] / rec.response[rec.mask])
    if not np.all(np.isfinite(q)):
        q = np.where(np.isfinite(q), q, 50.0)
    return np.concatenate([q.real, q.imag]) / rec.noise


def _residual_targets(prob, rec, z):
    from analysis.fitting import residual
    got = rec.evaluate(prob.params_at(z))
    w = rec.weights or {}
    return np.array([w.get(t.id, 1.0) * residual(float(got[t.id]), t) for t in rec.targets])


def _residual_record(prob, rec, z):
    if isinstance(rec, TimeRecord):
        return _residual_time(prob, rec, z)
    if isinstance(rec, FrequencyRecord):
        return _residual_frequency(prob, rec, z)
    return _residual_targets(prob, rec, z)


# ------------------------------------------------------------- finite-difference columns

_ACTIVE = {}


def _fd_point(point):
    """One finite-difference run (a sweep point): the residual of record ``point["record"]``
    at ``z``; the problem is inherited by the forked worker (module state :data:`_ACTIVE`)."""
    prob = _ACTIVE["problem"]
    rec = prob.records[point["record"]]
    return {"r": _residual_record(prob, rec, np.asarray(point["z"], float)).tolist()}


def _fd_columns(prob, rec_index, z, r0, step):
    rec = prob.records[rec_index]
    zs = []
    for k in range(z.size):
        zz = z.copy()
        h = step * max(1.0, abs(z[k]))
        if zz[k] + h > prob.hi[k]:
            h = -h
        zz[k] += h
        zs.append((zz, h))
    jobs = prob.options["jobs"]
    if jobs > 1 and len(zs) > 1:
        from analysis.sweep import sweep
        _ACTIVE["problem"] = prob
        with tempfile.TemporaryDirectory() as tmp:
            res = sweep(_fd_point, [{"record": rec_index, "z": zz.tolist(), "k": k}
                                    for k, (zz, _h) in enumerate(zs)],
                        os.path.join(tmp, "fd.jsonl"), max_workers=jobs, progress=False)
        rows = []
        for item, err in zip(res, res.errors):
            if err or item is None:
                raise RuntimeError(f"finite-difference run of record {rec.name!r} failed: {err}")
            rows.append(np.asarray(item["r"]))
        prob.counters["pool_runs"] += len(zs)
    else:
        rows = [_residual_record(prob, rec, zz) for zz, _h in zs]
    return np.stack([(row - r0) / h for row, (_zz, h) in zip(rows, zs)], axis=1)


# ----------------------------------------------------------------------------- validation

def _check_fit_spec(base, fit, start):
    valid = parameter_paths(base)
    if isinstance(fit, str):
        fit = [fit]
    spec = dict(fit) if isinstance(fit, Mapping) else {p: None for p in fit}
    if not spec:
        raise IdentificationError("identify(): fit is empty: name the parameters to fit as "
                                  f".replace paths, e.g. {valid[:4]}")
    unknown = [p for p in spec if p not in valid]
    if unknown:
        raise IdentificationError(f"identify(): unknown parameter path(s) {unknown} of "
                                  f"{type(base).__name__}; the valid paths are {valid}")
    bounds = {}
    for p, b in spec.items():
        dlo, dhi, text = declared_bounds(base, p)
        unit = unit_of(base, p)
        if b is None:
            lo, hi = dlo, dhi
        else:
            lo, hi = float(b[0]), float(b[1])
            if not lo < hi:
                raise IdentificationError(f"identify(): bounds of parameter {p!r} = {b!r}: the "
                                          "lower bound must be below the upper one")
            if lo < dlo or hi > dhi:
                u = f" [{unit}]" if unit else ""
                raise IdentificationError(
                    f"identify(): bounds of parameter {p!r} = ({lo!r}, {hi!r}){u} are outside "
                    f"its declared bound {text!r} ({dlo!r}, {dhi!r})")
        x0 = float((start or {}).get(p, get_value(base, p)))
        if not (math.isfinite(x0) and lo <= x0 <= hi):
            raise IdentificationError(f"identify(): the start value of parameter {p!r} = {x0!r} "
                                      f"[{unit}] is outside its bounds ({lo!r}, {hi!r})")
        bounds[p] = (lo, hi, x0)
    unknown_start = [p for p in (start or {}) if p not in spec]
    if unknown_start:
        raise IdentificationError(f"identify(): start names {unknown_start}, which are not "
                                  f"fitted (fit: {list(spec)})")
    return bounds


def _check_records(records, diagram, port_units):
    if isinstance(records, (TimeRecord, FrequencyRecord, TargetRecord)):
        records = [records]
    records = list(records)
    if not records:
        raise IdentificationError("identify(): no records")
    names = [r.name for r in records]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise IdentificationError(f"identify(): record names {dup} are used twice: each record "
                                  "needs its own name")
    ins, outs = exported_ports(diagram) if diagram is not None else ([], [])
    unchecked = []

    def unit_for(port):
        return (port_units or {}).get(port) or port_unit(port)

    for rec in records:
        if isinstance(rec, TimeRecord):
            bad = [k for k in rec.outputs if k not in outs]
            if bad:
                raise IdentificationError(f"record {rec.name!r}: output signal(s) {bad} are not "
                                          f"exported outputs of the diagram; its outputs are {outs}")
            bad = [k for k in rec.inputs if k not in ins]
            if bad:
                raise IdentificationError(f"record {rec.name!r}: input signal(s) {bad} are not "
                                          f"exported inputs of the diagram; its inputs are {ins}")
            missing = [k for k in ins if k not in rec.inputs]
            if missing:
                raise IdentificationError(f"record {rec.name!r}: the diagram's exported input(s) "
                                          f"{missing} are not given (inputs={{...}}, a constant "
                                          "is allowed)")
            for k, y in rec.outputs.items():
                size = diagram.GetOutputPort(k).size()
                if y.shape[1] != size:
                    raise IdentificationError(f"record {rec.name!r}: signal {k!r} has {y.shape[1]}"
                                              f" entries per sample, the port has {size}")
            horizon = rec.horizon()
            for k, v in rec.inputs.items():
                if isinstance(v, float):
                    continue
                if v[1].shape[1] not in (1, diagram.GetInputPort(k).size()):
                    raise IdentificationError(f"record {rec.name!r}: input {k!r} has "
                                              f"{v[1].shape[1]} entries per sample, the port has "
                                              f"{diagram.GetInputPort(k).size()}")
                if v[0][-1] < horizon or v[0][0] > rec.time[0]:
                    raise IdentificationError(
                        f"record {rec.name!r}: input {k!r} covers [{v[0][0]:g}, {v[0][-1]:g}] s, "
                        f"shorter than the fit horizon [{rec.time[0]:g}, {horizon:g}] s")
            for k, u in rec.units.items():
                expected = unit_for(k)
                if expected is None:
                    unchecked.append(f"{rec.name}.{k}")
                elif not same_unit(u, expected):
                    raise IdentificationError(f"record {rec.name!r}: signal {k!r} is in {u!r}, "
                                              f"the port's unit is {expected!r}")
            if isinstance(rec.initial_state, np.ndarray):
                n = diagram.CreateDefaultContext().num_total_states()
                if rec.initial_state.size != n:
                    raise IdentificationError(f"record {rec.name!r}: initial_state has "
                                              f"{rec.initial_state.size} entries, the diagram's "
                                              f"state {n}")
        elif isinstance(rec, FrequencyRecord):
            if rec.input not in ins:
                raise IdentificationError(f"record {rec.name!r}: input {rec.input!r} is not an "
                                          f"exported input of the diagram; its inputs are {ins}")
            if rec.output not in outs:
                raise IdentificationError(f"record {rec.name!r}: output {rec.output!r} is not an "
                                          f"exported output of the diagram; its outputs are {outs}")
            if rec.unit is not None:
                a, b = unit_for(rec.output), unit_for(rec.input)
                if a is None or b is None:
                    unchecked.append(f"{rec.name}")
                elif not same_unit(rec.unit, f"{a}/{b}"):
                    raise IdentificationError(f"record {rec.name!r}: the response is in "
                                              f"{rec.unit!r}, the ports' unit is {a}/{b!r}")
    return records, unchecked


# -------------------------------------------------------------------------------- the fit

def identify(builder: Callable, params, fit, records, *, start: Mapping | None = None,
             gradient: str = "auto", max_nfev: int = 30, jobs: int = 1,
             integrator: str = "runge_kutta3", substeps: int = 4, compiled: bool = True,
             fd_step: float = 1e-6, diff_step: float | None = None, rank_rtol: float = 1e-5,
             corr_limit: float = 0.995,
             port_units: Mapping | None = None) -> "IdentificationResult":
    """Fit parameters of ``builder(params)`` jointly to ``records``.

    Parameters
    ----------
    builder : callable
        ``params -> Diagram`` (a builder of :mod:`diagrams`, or ``functools.partial`` of one
        with its options, e.g. ``partial(build_esea, controller="open_loop")``); not called
        when every record is a :class:`TargetRecord` (then it may be None).
    params : Params or mapping
        The base parameter set; fields not fitted keep its values. A plain mapping of named
        values (a paper's reading, with only :class:`TargetRecord` s) is a flat set: its keys
        are the paths, with no declared bounds, and ``evaluate`` receives the mapping.
    fit : list of str or dict
        ``.replace`` paths to fit (``["spring__stiffness", "arm__mass"]``), or ``{path: (lo,
        hi) or None}``; default bounds: the parameter's declared bound. A positive parameter
        is fitted in log scale, any other scaled by its start value.
    records : record or list of records
        :class:`TimeRecord`, :class:`FrequencyRecord`, :class:`TargetRecord`, mixed.
    start : dict, optional
        Start values (default: ``params``' values).
    gradient : {"auto", "autodiff", "finite_differences"}
        Jacobian of the time records: ``"autodiff"`` (AutoDiffXd through the simulation; an
        error if the diagram cannot), ``"auto"``: AutoDiffXd where the diagram converts and
        :func:`~analysis.identify.model.check_autodiff` passes, finite differences otherwise.
        Frequency and target records always use forward differences. The result's
        ``gradient`` says which was used and why.
    max_nfev : int
        Most residual evaluations of the optimiser.
    jobs : int
        Processes for the finite-difference columns (the :func:`analysis.sweep.sweep` pool);
        1: serial.
    integrator, substeps : str, int
        Fixed-step scheme (``runge_kutta2/3/5``) and steps per record sample.
    compiled : bool
        Float runs through :func:`simulation.compiled.compile_diagram`.
    fd_step : float
        Forward-difference step in the internal coordinates (log or scaled).
    diff_step : float, optional
        Only when every record is a :class:`TargetRecord`: the Jacobian is scipy's
        ``"2-point"`` forward differences of relative step ``diff_step`` in the internal
        coordinates (:func:`analysis.calibrate.fit`'s scheme: a number from a simulated model
        is not smooth below its integration accuracy, so the step is coarse).
    rank_rtol, corr_limit : float
        A Jacobian singular value below ``rank_rtol`` times the largest, or a correlation
        ``|rho| >= corr_limit``, is reported as parameters the data cannot separate.
    port_units : dict, optional
        Units of ports whose names follow no quantity of the convention.

    Notes
    -----
    Every check of the records, ports, units, paths and bounds runs before any simulation
    (:class:`IdentificationError` / :class:`~analysis.identify.records.RecordError`).
    """
    t_start, c_start = _time.perf_counter(), _time.process_time()
    if gradient not in GRADIENTS:
        raise IdentificationError(f"identify(): gradient = {gradient!r} is not allowed: must be "
                                  f"one of {GRADIENTS}")
    for name, v, lo in (("max_nfev", max_nfev, 1), ("jobs", jobs, 1), ("substeps", substeps, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise IdentificationError(f"identify(): {name} = {v!r} is not allowed: must be an "
                                      f"integer >= {lo}")
    bounds = _check_fit_spec(params, fit, start)
    if diff_step is not None and not (math.isfinite(diff_step) and diff_step > 0):
        raise IdentificationError(f"identify(): diff_step = {diff_step!r} is not allowed: must "
                                  "be finite and > 0")
    recs = [records] if isinstance(records, (TimeRecord, FrequencyRecord, TargetRecord)) \
        else list(records)
    if recs and all(isinstance(r, TargetRecord) for r in recs):
        diagram = None        # published numbers only: the model is evaluate(), no diagram
        records, unchecked = _check_records(recs, None, port_units)
    else:
        if diff_step is not None:
            raise IdentificationError("identify(): diff_step is for fits to TargetRecords only "
                                      "(time and frequency records use fd_step or AutoDiffXd)")
        diagram = builder(params)
        records, unchecked = _check_records(recs, diagram, port_units)
    paths = list(bounds)
    names, transforms, lo, hi, z0 = [], [], [], [], []
    for p in paths:
        blo, bhi, x0 = bounds[p]
        tr = Transform.choose(x0, blo, bhi)
        names.append(p)
        transforms.append(tr)
        lo.append(tr.to_z(blo) if tr.kind == "log" else blo / tr.scale)
        hi.append(tr.to_z(bhi) if tr.kind == "log" else bhi / tr.scale)
        z0.append(tr.to_z(x0))
    x0_slots = {}
    for rec in records:
        if isinstance(rec, TimeRecord) and isinstance(rec.initial_state, str) \
                and rec.initial_state == "fit":
            xc = diagram.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
            x0_slots[rec.name] = slice(len(names), len(names) + xc.size)
            for k, v in enumerate(xc):
                tr = Transform("linear", max(abs(float(v)), 1.0))   # scaled by its default
                names.append(f"{rec.name}.x0[{k}]")
                transforms.append(tr)
                lo.append(-np.inf)
                hi.append(np.inf)
                z0.append(float(v) / tr.scale)
    m = sum(r.n_samples for r in records)
    if m < len(names):
        raise IdentificationError(f"identify(): the records have {m} used samples, fewer than "
                                  f"the {len(names)} fitted unknowns {names}")
    lo, hi, z0 = np.array(lo), np.array(hi), np.clip(np.array(z0), lo, hi)
    options = dict(bounds={p: bounds[p][:2] for p in paths}, compiled=compiled,
                   integrator=integrator, substeps=substeps, jobs=jobs,
                   fd_step=fd_step, diff_step=diff_step, gradient=gradient, max_nfev=max_nfev,
                   rank_rtol=rank_rtol,
                   corr_limit=corr_limit)
    prob = _Problem(builder, params, names, paths, transforms, lo, hi, records, x0_slots,
                    options)

    # which gradient each time record gets
    grad_used, why = {}, {}
    time_recs = [r for r in records if isinstance(r, TimeRecord)]
    reason = None
    if time_recs and gradient in ("auto", "autodiff"):
        u0 = {k: (v if isinstance(v, float) else float(np.ravel(v[1][0])[0]))
              for k, v in time_recs[0].inputs.items()}
        outs = sorted({k for r in time_recs for k in r.outputs})
        reason = check_autodiff(builder, params, paths, outs, u0) if paths else None
        if reason is None and any(r.initial_state == "equilibrium" for r in time_recs
                                  if isinstance(r.initial_state, str)):
            reason = ("an equilibrium initial state depends on the parameters (its derivative is "
                      "not propagated)")
        if reason is not None and gradient == "autodiff":
            raise IdentificationError(f"identify(): gradient='autodiff' is not possible: {reason}")
    for r in records:
        if isinstance(r, TimeRecord):
            use_ad = gradient != "finite_differences" and reason is None
            grad_used[r.name] = "autodiff" if use_ad else "finite_differences"
            why[r.name] = ("AutoDiffXd through the simulation" if use_ad else
                           (reason or "gradient='finite_differences'"))
        else:
            grad_used[r.name] = "finite_differences"
            why[r.name] = ("forward differences of the linearization" if
                           isinstance(r, FrequencyRecord) and r.method == "linearization"
                           else f"forward differences (scipy '2-point', relative step "
                           f"{diff_step:g})" if diff_step is not None
                           else "forward differences")
    cache = {}

    def fun(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = [_residual_record(prob, r, z) for r in records]
        return np.concatenate(cache[key])

    def jac(z):
        r_parts = [np.asarray(p) for p in (cache.get(z.tobytes()) or
                                           [_residual_record(prob, r, z) for r in records])]
        cols = []
        for i, (rec, r0) in enumerate(zip(records, r_parts)):
            if grad_used[rec.name] == "autodiff":
                n_float = prob.counters["simulations"]
                t0 = _time.perf_counter()
                _r, J = _residual_time(prob, rec, z, autodiff=True)
                cols.append(J)
                if gradient == "auto" and n_float:
                    # one AutoDiffXd run against len(names) float runs: keep the cheaper
                    t_ad = _time.perf_counter() - t0
                    t_fd = len(names) * prob.counters["seconds"] / n_float
                    if t_fd < t_ad:
                        grad_used[rec.name] = "finite_differences"
                        why[rec.name] = (f"AutoDiffXd converts, but one AutoDiffXd run took "
                                         f"{t_ad:.3g} s against {t_fd:.3g} s for the "
                                         f"{len(names)} float runs of a forward-difference "
                                         "Jacobian: finite differences after the first Jacobian")
            else:
                cols.append(_fd_columns(prob, i, z, r0, fd_step))
        return np.concatenate(cols, axis=0)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if diff_step is None:
            sol = solve(fun, z0, lo, hi, jac=jac, max_nfev=max_nfev, x_scale=1.0)
        else:
            sol = solve(fun, z0, lo, hi, jac="2-point", diff_step=diff_step,
                        max_nfev=max_nfev, x_scale=1.0)
    z = sol.x
    r = fun(z)
    J = sol.jac if sol.jac is not None else jac(z)
    unc = uncertainty(J, r, names, rank_rtol=rank_rtol, corr_limit=corr_limit)
    return IdentificationResult._make(prob, sol, z, z0, r, unc, grad_used, why, unchecked,
                                      _time.perf_counter() - t_start,
                                      _time.process_time() - c_start)


# ------------------------------------------------------------------------------- the result

@dataclass
class IdentificationResult:
    """A fit: ``estimates`` {name: value}, ``start``, ``bounds`` {name: (lo, hi)}, ``scale``
    {name: "log"/"linear"}, ``standard_errors`` {name: value} (delta method),
    ``intervals`` {name: (lo, hi)} (95 %, in the fitted coordinate: asymmetric in log scale),
    ``correlation`` (matrix in the order of ``names``), ``residual_variance`` and ``dof``,
    ``rms`` {record: {signal: RMS of model - data in the signal's unit}}, ``warnings`` (the
    parameter combinations the data cannot separate, bounds hit, no convergence),
    ``unidentifiable`` (the combinations as {name: coefficient} in the fitted coordinates),
    ``converged``, ``at_bound``, ``message``, ``nfev``/``njev``, ``counts`` (in this process:
    float simulations, AutoDiffXd simulations, linearizations and the seconds of the
    simulations; ``pool_runs``: the finite-difference runs of the process pool), ``gradient`` {record: method}
    and ``gradient_reason``, ``initial_state`` {record: how}, ``params`` (the fitted parameter
    object), ``wall_time``/``cpu_time`` [s], ``spec`` (what reruns it) and ``coordinates``
    {name: the fitted internal coordinate (log value or scaled)}."""

    names: list
    estimates: dict
    start: dict
    bounds: dict
    scale: dict
    standard_errors: dict
    intervals: dict
    correlation: np.ndarray
    residual_variance: float
    dof: int
    rms: dict
    warnings: list
    unidentifiable: list
    converged: bool
    at_bound: list
    message: str
    nfev: int
    njev: int
    counts: dict
    gradient: dict
    gradient_reason: dict
    initial_state: dict
    noise: dict
    unchecked_units: list
    wall_time: float
    cpu_time: float
    params: object = None
    spec: dict = field(default_factory=dict)
    records: list = field(default_factory=list)
    builder: Callable | None = None
    coordinates: dict = field(default_factory=dict)

    @classmethod
    def _make(cls, prob, sol, z, z0, r, unc, grad_used, why, unchecked, wall, cpu):
        names = prob.names
        x = prob.values(z)
        est = dict(zip(names, x))
        se, iv = {}, {}
        for k, n in enumerate(names):
            tr = prob.transforms[k]
            s = unc.se_z[k]
            se[n] = float(tr.dx_dz(z[k]) * s) if np.isfinite(s) else math.inf
            a, b = z[k] - unc.t * s, z[k] + unc.t * s
            iv[n] = ((tr.to_x(a), tr.to_x(b)) if np.isfinite(s) else (-math.inf, math.inf)) \
                if tr.kind == "linear" else ((math.exp(a) if np.isfinite(s) else 0.0),
                                             (math.exp(b) if np.isfinite(s) else math.inf))
        hit = [names[k] for k in at_bounds(z, prob.lo, prob.hi)]
        warn = []
        for combo in unc.combinations:
            terms = " ".join(f"{c:+.2f} {'log ' if prob.transforms[names.index(n)].kind == 'log' else ''}{n}"
                             for n, c in combo.items())
            warn.append(f"the data cannot separate {sorted(combo)}: the combination {terms} is "
                        "not determined (only the orthogonal ones are)")
        for a, b, c in unc.pairs:
            if not any(a in combo and b in combo for combo in unc.combinations):
                warn.append(f"the data hardly separate {a!r} and {b!r}: correlation {c:+.4f}")
        for n in hit:
            k = names.index(n)
            side = "lower" if abs(z[k] - prob.lo[k]) <= abs(prob.hi[k] - z[k]) else "upper"
            warn.append(f"parameter {n!r} ended on its {side} bound "
                        f"{(prob.transforms[k].to_x(prob.lo[k] if side == 'lower' else prob.hi[k]))!r}: "
                        "its interval assumes an interior optimum")
        converged = bool(sol.status > 0)
        if not converged:
            warn.append(f"the fit did not converge ({sol.message}; {sol.nfev} evaluations of "
                        f"max_nfev={prob.options['max_nfev']})")
        # per-signal RMS at the fit
        rms, k0 = {}, 0
        params = prob.params_at(z)
        for rec in prob.records:
            n = rec.n_samples
            rr = r[k0:k0 + n]
            k0 += n
            if isinstance(rec, TimeRecord):
                rms[rec.name], j = {}, 0
                for s, y in rec.outputs.items():
                    ns = int(rec.mask[s].sum() * y.shape[1])
                    rms[rec.name][s] = float(np.sqrt(np.mean(rr[j:j + ns] ** 2)) * rec.noise[s])
                    j += ns
            elif isinstance(rec, FrequencyRecord):
                h = n // 2
                rms[rec.name] = {"log_magnitude": float(np.sqrt(np.mean((rr[:h] * rec.noise) ** 2))),
                                 "phase_rad": float(np.sqrt(np.mean((rr[h:] * rec.noise) ** 2)))}
            else:
                rms[rec.name] = {"log_ratio": float(np.sqrt(np.mean(rr ** 2)))}
        init = {}
        for rec in prob.records:
            if isinstance(rec, TimeRecord):
                s = rec.initial_state
                init[rec.name] = ("from the record" if isinstance(s, np.ndarray) else
                                  {"default": "the diagram's default state",
                                   "equilibrium": "equilibrium under the first inputs",
                                   "fit": "fitted"}[s])
        noise = {rec.name: {s: ("stated" if s in rec._stated_noise else "RMS of the signal")
                            for s in rec.outputs} for rec in prob.records
                 if isinstance(rec, TimeRecord)}
        spec = dict(builder=_builder_ref(prob.builder), base=params_to_dict(prob.base),
                    fit={p: [float(v) for v in prob.options["bounds"][p]] for p in prob.paths},
                    start={p: prob.transforms[k].to_x(z0[k]) for k, p in enumerate(prob.paths)},
                    options={k: v for k, v in prob.options.items() if k != "bounds"})
        return cls(names=list(names), estimates=est,
                   start={n: prob.transforms[k].to_x(z0[k]) for k, n in enumerate(names)},
                   bounds={n: (prob.transforms[k].to_x(prob.lo[k]) if np.isfinite(prob.lo[k])
                               else (0.0 if prob.transforms[k].kind == "log" else -math.inf),
                               prob.transforms[k].to_x(prob.hi[k]) if np.isfinite(prob.hi[k])
                               else math.inf) for k, n in enumerate(names)},
                   scale={n: prob.transforms[k].kind for k, n in enumerate(names)},
                   standard_errors=se, intervals=iv, correlation=unc.correlation,
                   residual_variance=unc.residual_variance, dof=unc.dof, rms=rms, warnings=warn,
                   unidentifiable=unc.combinations, converged=converged, at_bound=hit,
                   message=str(sol.message), nfev=int(sol.nfev), njev=int(sol.njev or 0),
                   counts=dict(prob.counters), gradient=grad_used, gradient_reason=why,
                   initial_state=init, noise=noise, unchecked_units=unchecked, wall_time=wall,
                   cpu_time=cpu, params=params, spec=spec, records=list(prob.records),
                   builder=prob.builder,
                   coordinates={n: float(z[k]) for k, n in enumerate(names)})

    # -- reading ----------------------------------------------------------------------------

    def contains(self, truth: Mapping[str, float]) -> dict:
        """{name: whether truth[name] lies in its 95 % interval}."""
        return {n: self.intervals[n][0] <= v <= self.intervals[n][1] for n, v in truth.items()}

    def summary(self) -> str:
        """A plain-text table of the estimates, errors and intervals, then the warnings."""
        lines = [f"{'parameter':34s} {'estimate':>12s} {'std err':>10s} {'95 % interval':>27s}"]
        for n in self.names:
            lo, hi = self.intervals[n]
            lines.append(f"{n:34s} {self.estimates[n]:12.5g} {self.standard_errors[n]:10.3g} "
                         f"[{lo:11.5g}, {hi:11.5g}]")
        lines.append(f"converged: {self.converged}; at a bound: {self.at_bound or 'none'}; "
                     f"{self.nfev} evaluations; gradient: {self.gradient}")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def predict(self, record=None, params=None):
        """The fitted model's response to ``record`` (default: every record): ``{signal: (N,
        k)}`` for a time record, the complex response for a frequency record, the model
        values for a target record."""
        if record is None:
            return {r.name: self.predict(r, params) for r in self.records}
        if self.builder is None:
            raise ValueError("predict(): this result has no builder (restored from JSON without "
                             "an importable builder): pass builder= to from_json")
        p = self.params if params is None else params
        if isinstance(record, TimeRecord):
            x0 = _initial_for_predict(self, record)
            vals, _ = run_time_record(self.builder, p, record, list(record.outputs),
                                      x0_fitted=x0, compiled=self.spec["options"]["compiled"],
                                      integrator=self.spec["options"]["integrator"],
                                      substeps=self.spec["options"]["substeps"],
                                      initial_state=(record.initial_state if isinstance(
                                          record.initial_state, np.ndarray) else None))
            return vals
        if isinstance(record, FrequencyRecord):
            return frequency_model(self.builder(p), record)
        return record.evaluate(p)

    # -- plain data ---------------------------------------------------------------------------

    def to_dict(self, include_records: bool = True) -> dict:
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return repr(v)
            return v
        out = {k: getattr(self, k) for k in (
            "names", "estimates", "start", "scale", "standard_errors", "residual_variance",
            "dof", "rms", "warnings", "unidentifiable", "converged", "at_bound", "message",
            "nfev", "njev", "counts", "gradient", "gradient_reason", "initial_state", "noise",
            "unchecked_units", "wall_time", "cpu_time", "spec")}
        out["bounds"] = {k: [clean(a) for a in v] for k, v in self.bounds.items()}
        out["intervals"] = {k: [clean(a) for a in v] for k, v in self.intervals.items()}
        out["standard_errors"] = {k: clean(v) for k, v in self.standard_errors.items()}
        out["correlation"] = [[None if not np.isfinite(c) else float(c) for c in row]
                              for row in np.asarray(self.correlation)]
        out["params"] = params_to_dict(self.params)
        if include_records:
            out["records"] = [r.to_dict() for r in self.records]
        return out

    def to_json(self, path: str | os.PathLike | None = None, include_records: bool = True) -> str:
        """The fit as JSON (the spec to rerun it, the records unless ``include_records=False``,
        and every result); written to ``path`` if given."""
        text = json.dumps(self.to_dict(include_records), indent=1)
        if path is not None:
            with open(path, "w") as f:
                f.write(text)
        return text

    @classmethod
    def from_json(cls, text_or_path, builder: Callable | None = None) -> "IdentificationResult":
        """A result from :meth:`to_json` (a JSON string or a file path). ``builder`` replaces
        the recorded builder reference (needed when it was a lambda)."""
        text = str(text_or_path)
        if not text.lstrip().startswith("{"):
            with open(text) as f:
                text = f.read()
        d = json.loads(text)

        def num(v):
            return float(v) if isinstance(v, str) else v
        recs = [record_from_dict(r) for r in d.get("records", [])]
        b = builder or (_builder_from_ref(d["spec"]["builder"]) if d["spec"].get("builder")
                        else None)
        kw = {k: d[k] for k in ("names", "estimates", "start", "scale", "residual_variance",
                                "dof", "rms", "warnings", "unidentifiable", "converged",
                                "at_bound", "message", "nfev", "njev", "counts", "gradient",
                                "gradient_reason", "initial_state", "noise", "unchecked_units",
                                "wall_time", "cpu_time", "spec")}
        kw["bounds"] = {k: tuple(num(a) for a in v) for k, v in d["bounds"].items()}
        kw["intervals"] = {k: tuple(num(a) for a in v) for k, v in d["intervals"].items()}
        kw["standard_errors"] = {k: num(v) for k, v in d["standard_errors"].items()}
        kw["correlation"] = np.array([[np.nan if c is None else c for c in row]
                                      for row in d["correlation"]], float)
        return cls(params=params_from_dict(d["params"]), records=recs, builder=b, **kw)

    def rerun(self, records=None, builder: Callable | None = None, **overrides):
        """Fit again with the recorded spec (base parameters, paths, bounds, start, options)
        on ``records`` (default: the recorded ones); ``overrides`` change identify()'s
        options."""
        spec = self.spec
        b = builder or self.builder or _builder_from_ref(spec["builder"])
        start = overrides.pop("start", spec["start"])
        opts = dict(spec["options"], **overrides)
        return identify(b, params_from_dict(spec["base"]),
                        {p: tuple(v) for p, v in spec["fit"].items()},
                        records if records is not None else self.records, start=start, **opts)


def _initial_for_predict(result, record):
    names = [n for n in result.names if n.startswith(f"{record.name}.x0[")]
    return np.array([result.estimates[n] for n in names]) if names else None


def _builder_ref(builder):
    import functools
    if isinstance(builder, functools.partial):
        ref = reference(builder.func)
        return None if ref is None else {"function": ref, "args": list(builder.args),
                                         "kwargs": dict(builder.keywords)}
    ref = reference(builder)
    return None if ref is None else {"function": ref, "args": [], "kwargs": {}}


def _builder_from_ref(ref):
    import functools
    if not ref:
        return None
    fn = resolve(ref["function"])
    return functools.partial(fn, *ref["args"], **ref["kwargs"]) if (ref["args"] or
                                                                    ref["kwargs"]) else fn

