"""Benchmark: the pneumatic arm actuator (PA) with the 1 cm covering, withdraw reaction (WTA)
25 ms after detection, 3 s at the arm-safety protocol's accuracy 1e-4 -- the run that took
430,019 steps (100-300 s) before the chamber volumes stopped at the end of the rack stroke.

Prints, for the compiled diagram (the default) and the Python leaves: wall and CPU time, steps,
derivative evaluations, the MIF and the tracking RMSE, and the CPU time as a multiple of the
plain-NumPy CEA reference (``benchmarks/arm_collision.py``'s velocity Verlet) measured in the
same process (the issue's target: <= 10x). HPEA likewise with ``--actuator hpea``.

Usage: ``python benchmarks/pa_wta.py [--actuator pa|hpea] [--no-python-leaves]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from arm_collision import numpy_verlet  # noqa: E402
from analysis.arm_collision import simulate_arm_collision  # noqa: E402
from diagrams.cases.arm_safety import ARM_SAFETY  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--actuator", default="pa", choices=("pa", "hpea"))
    ap.add_argument("--accuracy", type=float, default=1e-4)
    ap.add_argument("--no-python-leaves", action="store_true",
                    help="skip the uncompiled run")
    a = ap.parse_args(argv)
    c0 = time.process_time()
    numpy_verlet()
    cpu_np = time.process_time() - c0
    print(f"NumPy CEA reference (velocity Verlet, dt 1e-5, 3 s): {cpu_np:.2f} s CPU")
    print(f"{'run':28s} {'wall s':>7s} {'CPU s':>7s} {'steps':>7s} {'evals':>8s} {'MIF N':>8s} "
          f"{'RMSE mrad':>9s} {'CPU / NumPy CEA':>15s}")
    for compiled in (True,) if a.no_python_leaves else (True, False):
        t0, c0 = time.perf_counter(), time.process_time()
        r = simulate_arm_collision(a.actuator, covering=ARM_SAFETY.covering, reaction="wta",
                                   drd=0.025, accuracy=a.accuracy, compiled=compiled)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        label = f"{a.actuator.upper()} WTA, " + ("compiled" if compiled else "python leaves")
        print(f"{label:28s} {wall:7.2f} {cpu:7.2f} {r.info['steps']:7d} "
              f"{r.info['derivative_evaluations']:8d} {r.mif:8.2f} {1e3 * r.rmse:9.2f} "
              f"{cpu / cpu_np:15.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
