"""Benchmark: CEA, constrained head, no covering, 3 s -- library vs plain NumPy velocity Verlet.

The library runs are ``analysis.arm_collision.simulate_arm_collision("cea")`` (error-controlled RK3
at the arm-safety protocol's accuracy 1e-4, the 1 kHz controller as a discrete system), compiled
(the default: continuous leaves fused into C++ SymbolicVectorSystems), compiled "cold" (as the
first diagram of a process: the compiled path checks each distinct component's symbolic form
against its float law once per process, and the cold run forgets those checks before each
call), with the Python leaves as built, and compiled at accuracy 1e-3. The NumPy reference integrates the same equations
(eqs. 1, 3-5, 22-23, 30-31 with the Sec. 6.2 encoder and friction estimates) with the paper's
fixed-step velocity Verlet at dt = 1e-5 s in a plain Python loop. The converged reference MIF is
the Richardson extrapolation of Verlet at dt and dt/2 (cheap: two Verlet runs);
``--ref-accuracy 1e-6`` cross-checks it with the compiled library at a tight accuracy.

Usage: ``python benchmarks/arm_collision.py [--accuracy A] [--ref-accuracy A] [--repeat N]``;
prints wall and CPU times (CPU time is the fair measure on a shared machine) of the whole call
(build, compile, simulate, logs) and of the simulation alone, steps, derivative evaluations,
each MIF's error against the converged value and the NumPy/library CPU ratios (> 1: library
faster), best of ``--repeat`` runs each, taken round robin (every configuration once per round,
so a slow phase of a shared machine falls on all alike). Exit code 1 if a library MIF is more than 1 % from the
reference.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.arm_collision import simulate_arm_collision  # noqa
from diagrams.arm_safety import head_position_for, reference_spec  # noqa
from diagrams.cases.arm_safety import ARM_SAFETY  # noqa
from simulation.compiled import _CHECKED  # noqa
from drake_actuators.control.joint_control import cea_gains, lowpass_alpha, quintic_reference  # noqa


def numpy_verlet(dt=1e-5, t_final=3.0, p=ARM_SAFETY):
    """Plain-Python/NumPy fixed-step velocity Verlet of the CEA + constrained head."""
    m = p.motor
    R, tc, cv, vs = m.gear_ratio, m.coulomb, m.viscous, m.stick_velocity
    I = p.arm_inertia + m.reflected_inertia
    L, kh = p.length, p.head.stiffness
    xh = head_position_for(p, None)
    spec = reference_spec(p)
    g = cea_gains(p.bandwidth_hz, p.zeta)
    kp, kd = g.kp, g.kd
    T = p.sample_period
    al = lowpass_alpha(p.velocity_cutoff_hz, T)
    f = p.friction_factor
    tch, cvh, vsh = f * tc, f * cv, p.controller_stick_velocity
    tmax = m.torque_limit
    q = 2 * np.pi / p.encoder.counts_per_revolution
    cos = np.cos
    n_per = int(round(T / dt))

    def fric(v, d, c, s, visc, band):
        if abs(v) >= band:
            return (c if v > 0 else -c) + visc * v
        h = min(max(d, -s), s)
        return h if h * v >= 0 else 0.0

    def acc(th, w, tau_m):
        F = kh * (xh - L * cos(th))
        F = F if F > 0 else 0.0
        # eq. (5): the stuck case holds the motor against its driving torque, the motor
        # torque plus the reflected contact torque -L F / R (CEADrive's load_torque)
        tau = R * (tau_m - fric(R * w, tau_m - L * F / R, tc, tc, cv, vs))
        return (tau - L * F) / I, F

    th, w = p.initial_angle, 0.0
    th_prev, vhat, tau_m = th, 0.0, 0.0
    a, F = acc(th, w, tau_m)
    fmax = 0.0
    nsteps = int(round(t_final / dt))
    for k in range(nsteps):
        if k % n_per == 0:                       # 1 kHz controller sample at t = k dt
            t = k * dt
            thq = q * np.floor(abs(th) / q + 0.5) * (1 if th >= 0 else -1)
            qd, vd, ad, _ = quintic_reference(t, spec)
            vhat = vhat + al * ((thq - th_prev) / T - vhat)
            th_prev = thq
            tn = I / R * (ad + kp * (qd - thq) + kd * (vd - vhat))
            tau_m = min(max(tn + fric(R * vhat, tn, tch, tch, cvh, vsh), -tmax), tmax)
            a, F = acc(th, w, tau_m)
        th += w * dt + 0.5 * a * dt * dt
        wh = w + 0.5 * a * dt
        a, F = acc(th, wh, tau_m)
        w = wh + 0.5 * a * dt
        if F > fmax:
            fmax = F
    return fmax


def _cpu(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=1e-5, help="Verlet step [s]")
    ap.add_argument("--accuracy", type=float, default=1e-4,
                    help="RK3 accuracy of the library runs (the arm-safety protocol's 1e-4)")
    ap.add_argument("--ref-accuracy", type=float, default=None,
                    help="also run the compiled library at this accuracy as a second reference "
                         "(1e-6 takes ~30 s, 1e-7 ~250 s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, the fastest counts")
    a = ap.parse_args(argv)
    log = ("contact_force", "angle", "desired")
    runs = {}

    def cold(**kw):
        # as the first diagram of a process: the compiled path's per-component check of the
        # symbolic form against the float law is remembered per process (kernel components
        # are pure functions of their constructor arguments); forget it before the call
        _CHECKED.clear()
        return simulate_arm_collision("cea", log=log, **kw)

    configs = {}
    for label, kw in (("compiled", dict(compiled=True)),
                      ("compiled, cold", dict(compiled=True, cold=True)),
                      ("python leaves", dict(compiled=False)),
                      ("compiled, accuracy 1e-3", dict(compiled=True, accuracy=1e-3))):
        kw.setdefault("accuracy", a.accuracy)
        fn = cold if kw.pop("cold", False) else (
            lambda **k: simulate_arm_collision("cea", log=log, **k))
        configs[label] = (fn, kw)
    # round robin, the fastest of each counts: a slow phase of a shared machine then falls on
    # every run alike instead of on whichever ran during it
    best = {}
    for _ in range(max(1, a.repeat)):
        for label, (fn, kw) in configs.items():
            out = _cpu(lambda: fn(**kw))
            if label not in best or out[2] < best[label][2]:
                best[label] = out
        out = _cpu(lambda: numpy_verlet(a.dt))
        if "numpy" not in best or out[2] < best["numpy"][2]:
            best["numpy"] = out
    for label, (fn, kw) in configs.items():
        r, wall, cpu = best[label]
        runs[label] = (r, wall, cpu, kw["accuracy"])
    mif_np, wall_np, cpu_np = best["numpy"]
    mif_np2, _, _ = _cpu(lambda: numpy_verlet(a.dt / 2))
    ref = mif_np2 + (mif_np2 - mif_np) / 3.0      # Richardson: Verlet is second order
    print(f"converged reference MIF (Richardson of Verlet at dt {a.dt:g} and {a.dt / 2:g}): "
          f"{ref:.3f} N")
    if a.ref_accuracy:
        r, _, cpu = _cpu(lambda: simulate_arm_collision("cea", log=log, accuracy=a.ref_accuracy))
        print(f"  cross-check: compiled RK3 at accuracy {a.ref_accuracy:g}: MIF {r.mif:.3f} N "
              f"({100 * (r.mif / ref - 1):+.3f} %), {r.info['steps']} steps, {cpu:.1f} s CPU")
    # "CPU s" is the whole simulate_arm_collision call (build, compile, simulate, read the
    # logs); "sim CPU s" is Simulator.AdvanceTo alone (ArmRun.info["cpu_time"])
    print(f"{'run':34s} {'wall s':>7s} {'CPU s':>7s} {'sim CPU':>7s} {'steps':>7s} "
          f"{'evals':>7s} {'MIF N':>9s} {'MIF err':>8s} {'NumPy/lib':>9s} {'NumPy/sim':>9s}")
    print(f"{'NumPy velocity Verlet dt %g' % a.dt:34s} {wall_np:7.2f} {cpu_np:7.2f} "
          f"{cpu_np:7.2f} {int(round(3.0 / a.dt)):7d} {'':>7s} {mif_np:9.3f} "
          f"{100 * (mif_np / ref - 1):+7.3f}% {1.0:9.2f} {1.0:9.2f}")
    for label, (r, wall, cpu, acc) in runs.items():
        name = f"library RK3 {label}" if "accuracy" in label else \
            f"library RK3 {acc:g}, {label}"
        sim = r.info["cpu_time"]
        print(f"{name:34s} {wall:7.2f} {cpu:7.2f} {sim:7.2f} {r.info['steps']:7d} "
              f"{r.info['derivative_evaluations']:7d} {r.mif:9.3f} "
              f"{100 * (r.mif / ref - 1):+7.3f}% {cpu_np / cpu:9.2f} {cpu_np / sim:9.2f}")
    ok = all(abs(r.mif / ref - 1) < 0.01 for r, *_ in runs.values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
