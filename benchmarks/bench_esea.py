"""Speed of the open-loop ESEA Drake diagram against the same model in plain NumPy/SciPy.

Model: the electric series elastic actuator of Leal Junior, de Andrade, Bento Filho, "Series
Elastic Actuator: Design, Analysis and Comparison" (2016, DOI 10.5772/63573), Section 2, with the
Section 2.3 parameters (``diagrams.cases.leal_junior_2016.LEAL_JUNIOR_2016_ESEA``), no controller, a
constant armature voltage and the arm on its load interface. State ``[theta, w, i, x2, v2]``::

    theta' = w
    w'     = (Kt i - C_T w + r f) / J_T                  eq. (2), f = spring tension on the nut
    i'     = (V - R i - Kb w) / L                        eq. (1)
    x2'    = v2
    v2'    = (-f - K_L x2 - C_L v2) / M                  eq. (6)
    f      = K (x2 - r theta) + C (v2 - r w),   r = n p / (2 pi)       eq. (5)
    force  = -f                                         (the spring's compression force)

Timed, in one process, each the median of ``--repeat`` runs over ``--t-final`` seconds:

1. ``analysis.simulate`` (the public path: diagram clone, input source, log sink, divergence
   monitor, stall guard), Drake ``runge_kutta3`` at ``accuracy``;
2. the same diagram in a bare ``pydrake`` ``Simulator`` with the same integrator settings, which
   exposes ``get_num_derivative_evaluations()``; a counting probe wrapped around the diagram shows
   that ``analysis.simulate`` makes the same number of evaluations;
3. the NumPy right-hand side integrated by ``scipy.integrate.solve_ivp`` (``RK23``, the same
   ``rtol`` and maximum step);
4. optional: the diagram converted to symbolic (``ToSymbolic``), its (affine) derivatives
   decomposed into ``A, B`` and simulated as a C++ ``LinearSystem`` (no Python per evaluation).

Plus the cost of one derivative evaluation in isolation (``EvalTimeDerivatives`` on a context
whose state changes every call, against one call of the NumPy function).

Run from the repository root: ``python benchmarks/bench_esea.py`` (``--help`` for options). A
script, not a test: it prints numbers and checks only that the models agree.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import pathlib
import platform
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.integrate

try:
    import drake_actuators  # noqa: F401  (installed with `pip install -e .`)
except ImportError:  # run from a source checkout: the repository root is this file's parent's parent
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pydrake.symbolic import DecomposeAffineExpressions, Expression, MakeVectorVariable, Variable
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem

from analysis import simulate
from simulation.simulator import state_owners
from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA
from diagrams.esea import build_esea

INTEGRATOR = "runge_kutta3"


# --------------------------------------------------------------------------- NumPy reference
def numpy_model(params):
    """(rhs(t, x, V), force(x)) of the open-loop ESEA, state [theta, w, i, x2, v2]."""
    m, s, a = params.motor, params.spring, params.arm
    r = params.transmission.ratio
    if params.transmission.efficiency != 1.0:
        raise ValueError("the NumPy reference models a lossless transmission (efficiency 1)")
    L, R, Kb, Kt = m.armature_inductance, m.armature_resistance, m.back_emf_constant, m.torque_constant
    J, Cm = m.rotor_inertia, m.viscous_friction
    K, C = s.stiffness, s.damping
    M, KL, CL, x0 = a.mass, a.ground_stiffness, a.ground_damping, a.ground_position
    l0 = s.free_offset

    def rhs(t, x, V):
        th, w, i, x2, v2 = x
        f = K * (x2 - r * th - l0) + C * (v2 - r * w)      # tension, acts on the nut
        return np.array([w,
                         (Kt * i + r * f - Cm * w) / J,
                         (V - R * i - Kb * w) / L,
                         v2,
                         (-f - KL * (x2 - x0) - CL * v2) / M])

    def force(x):
        th, w, i, x2, v2 = x
        return -(K * (x2 - r * th - l0) + C * (v2 - r * w))

    return rhs, force


def run_numpy(rhs, x0, t_final, voltage, rtol, atol, max_step):
    calls = [0]

    def f(t, x):
        calls[0] += 1
        return rhs(t, x, voltage)

    t0 = time.perf_counter()
    sol = scipy.integrate.solve_ivp(f, (0.0, t_final), x0, method="RK23", rtol=rtol, atol=atol,
                                    max_step=max_step)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return dict(wall=wall, nfev=sol.nfev, calls=calls[0], steps=sol.t.size - 1, x=sol.y[:, -1])


# --------------------------------------------------------------------------- Drake runs
def run_analysis_simulate(diagram, t_final, voltage, accuracy, max_step):
    t0 = time.perf_counter()
    res = simulate(diagram, t_final, inputs={"voltage": voltage}, log=["force"],
                   integrator=INTEGRATOR, accuracy=accuracy, max_step=max_step)
    wall = time.perf_counter() - t0
    return dict(wall=wall, advance=res.wall_time, force=float(res["force"][-1]),
                x=res.final_state, steps=res.time.size - 1)


def _simulator_for(system, input_name, voltage, accuracy, max_step):
    b = DiagramBuilder()
    plant = b.AddSystem(system)
    src = b.AddSystem(ConstantVectorSource(np.array([voltage])))
    b.Connect(src.get_output_port(0), plant.GetInputPort(input_name))
    root = b.Build()
    sim = Simulator(root)
    ResetIntegratorFromFlags(sim, INTEGRATOR, max_step)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    return sim, root, plant


def run_bare_simulator(system, t_final, voltage, accuracy, max_step, input_name="voltage"):
    """Bare pydrake Simulator: wall time of Initialize + AdvanceTo, derivative evaluation count."""
    sim, root, plant = _simulator_for(system, input_name, voltage, accuracy, max_step)
    t0 = time.perf_counter()
    sim.Initialize()
    sim.AdvanceTo(t_final)
    wall = time.perf_counter() - t0
    integ = sim.get_integrator()
    pc = plant.GetMyContextFromRoot(sim.get_context())
    return dict(wall=wall, nfev=integ.get_num_derivative_evaluations(),
                steps=integ.get_num_steps_taken(), x=pc.get_continuous_state_vector().CopyToVector(),
                force=float(plant.GetOutputPort("force").Eval(pc)[0]) if plant.HasOutputPort("force")
                else float(plant.get_output_port(0).Eval(pc)[0]))


class _CountingProbe(LeafSystem):
    """A zero-derivative state: Drake evaluates it with every derivative evaluation of the root."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(1)
        self.count = 0

    def DoCalcTimeDerivatives(self, context, derivatives):
        self.count += 1
        derivatives.get_mutable_vector().SetAtIndex(0, 0.0)


def count_analysis_simulate_evaluations(params, t_final, voltage, accuracy, max_step):
    """Derivative evaluations made by analysis.simulate, counted by a probe in the diagram."""
    b = DiagramBuilder()
    esea = b.AddSystem(build_esea(params, controller="open_loop", load_mode="interface"))
    probe = b.AddSystem(_CountingProbe())
    b.ExportInput(esea.GetInputPort("voltage"), "voltage")
    b.ExportOutput(esea.GetOutputPort("force"), "force")
    d = b.Build()
    # the probe has no scalar conversion, so simulate() runs this diagram itself (once)
    simulate(d, t_final, inputs={"voltage": voltage}, log=["force"], integrator=INTEGRATOR,
             accuracy=accuracy, max_step=max_step)
    return probe.count


def symbolic_linear_system(diagram):
    """The diagram converted to Expression, its affine xdot = A x + B u and force = C x + D u."""
    ds = diagram.ToSymbolic()
    ctx = ds.CreateDefaultContext()
    n = ctx.num_continuous_states()
    x = MakeVectorVariable(n, "x")
    u = Variable("u")
    ctx.SetContinuousState(x)
    ds.GetInputPort("voltage").FixValue(ctx, np.array([Expression(u)]))
    xd = ds.EvalTimeDerivatives(ctx).CopyToVector()
    y = ds.GetOutputPort("force").Eval(ctx)
    M, c = DecomposeAffineExpressions(list(xd), list(x) + [u])
    N, d = DecomposeAffineExpressions(list(y), list(x) + [u])
    if np.any(c != 0) or np.any(d != 0):
        raise ValueError("the symbolic model has an affine offset; not a LinearSystem")
    A, B = M[:, :n], M[:, n:]
    C, D = N[:, :n], N[:, n:]
    b = DiagramBuilder()
    lin = b.AddSystem(LinearSystem(A, B, C, D))
    b.ExportInput(lin.get_input_port(), "voltage")
    b.ExportOutput(lin.get_output_port(), "force")
    out = b.Build()
    out.set_name("esea_symbolic_linear")
    return out


# --------------------------------------------------------------------------- per-evaluation cost
def per_eval_drake(diagram, x0, voltage, n):
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("voltage").FixValue(ctx, np.array([voltage]))
    xs = x0 + 1e-6 * np.arange(n)[:, None]          # a new state each call: no cache hits
    t0 = time.perf_counter()
    for k in range(n):
        ctx.SetContinuousState(xs[k])
        diagram.EvalTimeDerivatives(ctx)
    return (time.perf_counter() - t0) / n


def per_eval_numpy(rhs, x0, voltage, n):
    xs = x0 + 1e-6 * np.arange(n)[:, None]
    t0 = time.perf_counter()
    for k in range(n):
        rhs(0.0, xs[k], voltage)
    return (time.perf_counter() - t0) / n


def median_of(fn, repeat):
    runs = [fn() for _ in range(repeat)]
    walls = [r["wall"] for r in runs]
    best = runs[int(np.argsort(walls)[len(walls) // 2])]
    return dict(best, wall=statistics.median(walls), walls=walls)


# --------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-final", type=float, default=0.2, help="simulated time [s] (default 0.2)")
    ap.add_argument("--voltage", type=float, default=2.0, help="armature voltage [V] (default 2)")
    ap.add_argument("--accuracy", type=float, default=1e-6,
                    help="Drake target accuracy = solve_ivp rtol (default 1e-6)")
    ap.add_argument("--atol", type=float, default=1e-9, help="solve_ivp atol (default 1e-9)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per timing, median (default 5)")
    ap.add_argument("--n-eval", type=int, default=5000,
                    help="calls for the per-evaluation micro-benchmark (default 5000)")
    ap.add_argument("--no-symbolic", action="store_true", help="skip the symbolic/LinearSystem path")
    args = ap.parse_args(argv)

    params = LEAL_JUNIOR_2016_ESEA
    T, V, acc = args.t_final, args.voltage, args.accuracy
    max_step = T / 100.0                     # analysis.simulate's default
    diagram = build_esea(params, controller="open_loop", load_mode="interface")
    owners = [(o.path, o.size) for o in state_owners(diagram)]
    if owners != [("motor", 3), ("arm", 2)]:
        raise RuntimeError(f"unexpected state layout {owners}; expected motor[3], arm[2]")
    x0 = diagram.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
    rhs, force_np = numpy_model(params)

    print("Open-loop ESEA (Leal Junior et al. 2016, DOI 10.5772/63573, Sec. 2 parameters)")
    print(f"  {T:g} s at {V:g} V, Drake {INTEGRATOR} accuracy {acc:g}, max step {max_step:g} s; "
          f"solve_ivp RK23 rtol {acc:g}, atol {args.atol:g}; median of {args.repeat} runs")
    print(f"  Python {platform.python_version()}, drake {importlib.metadata.version('drake')}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()}")

    # warm-up (imports, first-call costs)
    run_analysis_simulate(diagram, T / 10, V, acc, max_step / 10)
    run_numpy(rhs, x0, T / 10, V, acc, args.atol, max_step / 10)

    a = median_of(lambda: run_analysis_simulate(diagram, T, V, acc, max_step), args.repeat)
    s = median_of(lambda: run_bare_simulator(diagram.Clone(), T, V, acc, max_step), args.repeat)
    n = median_of(lambda: run_numpy(rhs, x0, T, V, acc, args.atol, max_step), args.repeat)
    n_sim_evals = count_analysis_simulate_evaluations(params, T, V, acc, max_step)
    sym = None
    if not args.no_symbolic:
        t0 = time.perf_counter()
        lin = symbolic_linear_system(diagram)
        t_convert = time.perf_counter() - t0
        sym = median_of(lambda: run_bare_simulator(lin.Clone(), T, V, acc, max_step), args.repeat)
        sym["convert"] = t_convert

    f_np = force_np(n["x"])
    rel = lambda f: abs(f - f_np) / abs(f_np)
    print("\nFinal force at t = %g s:" % T)
    print(f"  analysis.simulate  {a['force']:.9g} N   (rel. diff to NumPy {rel(a['force']):.2e})")
    print(f"  bare Simulator     {s['force']:.9g} N   (rel. diff {rel(s['force']):.2e})")
    print(f"  NumPy/solve_ivp    {f_np:.9g} N")
    if sym is not None:
        print(f"  symbolic -> LinearSystem {sym['force']:.9g} N   (rel. diff {rel(sym['force']):.2e})")
    print(f"  final states: Drake {np.array2string(s['x'], precision=6)}\n"
          f"                NumPy {np.array2string(n['x'], precision=6)}")
    ok = all(rel(f) < 1e-3 for f in [a["force"], s["force"]] + ([sym["force"]] if sym else []))
    print(f"  agreement within 1e-3 relative: {'YES' if ok else 'NO'}")

    rows = [("analysis.simulate (Drake, Python leaf systems)", a["wall"], n_sim_evals, a["steps"]),
            ("bare pydrake Simulator, same diagram", s["wall"], s["nfev"], s["steps"]),
            ("NumPy rhs + scipy solve_ivp RK23", n["wall"], n["nfev"], n["steps"])]
    if sym is not None:
        rows.append(("symbolic -> C++ LinearSystem, bare Simulator", sym["wall"], sym["nfev"],
                     sym["steps"]))
    print("\n%-48s %10s %9s %7s %12s %10s" % ("run", "wall [ms]", "xdot evals", "steps",
                                               "us / eval", "vs NumPy"))
    for name, wall, nfev, steps in rows:
        print("%-48s %10.2f %9d %7d %12.2f %10.2f" % (name, 1e3 * wall, nfev, steps,
                                                      1e6 * wall / nfev, wall / n["wall"]))
    print(f"\n  analysis.simulate: {n_sim_evals} derivative evaluations counted by a probe in the "
          f"diagram (bare Simulator: {s['nfev']}); AdvanceTo alone {1e3 * a['advance']:.2f} ms of "
          f"{1e3 * a['wall']:.2f} ms")
    print(f"  ratio drake/numpy (analysis.simulate): {a['wall'] / n['wall']:.2f}")
    print(f"  ratio drake/numpy (bare Simulator):    {s['wall'] / n['wall']:.2f}")
    if sym is not None:
        print(f"  ratio symbolic LinearSystem/numpy:     {sym['wall'] / n['wall']:.3f} "
              f"(one-off symbolic conversion + decomposition {1e3 * sym['convert']:.2f} ms)")

    d_eval = per_eval_drake(diagram, x0, V, args.n_eval)
    n_eval = per_eval_numpy(rhs, x0, V, args.n_eval)
    print(f"\nOne derivative evaluation in isolation ({args.n_eval} calls, new state each call):")
    print(f"  Drake EvalTimeDerivatives: {1e6 * d_eval:8.2f} us")
    print(f"  NumPy rhs:                 {1e6 * n_eval:8.2f} us   (ratio {d_eval / n_eval:.1f})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
