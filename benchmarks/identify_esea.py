"""Benchmark: the four-parameter fit of the electric SEA from a 0.5 s, 1 kHz record.

The record is simulated by the library (the open-loop electric SEA of
:data:`analysis.identify.examples.ESEA_EXAMPLE`, a +-5 V square wave of 7 Hz with a 23 Hz one on
top), the motor angle
quantized by the 80,000 counts/rev encoder law (``drake_actuators.sensors.encoder``) and the
force given 0.2 N of Gaussian load-cell noise; the fit starts 30 % off the true motor viscous
friction, spring stiffness, spring damping and arm mass.

    python benchmarks/identify_esea.py [--gradient auto|autodiff|finite_differences] [--jobs N]

prints the estimates against the truth, the number of simulations (float and AutoDiffXd), the
time per simulation, the CPU time, and as its last line ``fit time: X s`` (wall clock of
:func:`analysis.identify.identify`). ``--jobs N`` runs the finite-difference columns in the
process pool of :func:`analysis.sweep.sweep`.
"""

from __future__ import annotations

import argparse
import time
import numpy as np

from analysis.identify import TimeRecord, identify
from analysis.identify.examples import ESEA_EXAMPLE, ESEA_PATHS as PATHS, \
    build_esea_open_loop as BUILD
from analysis.identify.model import get_value, run_time_record
from drake_actuators.sensors.encoder import EncoderParams, quantize_angle

FORCE_NOISE = 0.2   # N
ENCODER = EncoderParams(counts_per_revolution=80_000)


def make_record(seed: int = 0) -> tuple[TimeRecord, dict]:
    t = np.arange(0.0, 0.5, 1e-3)
    u = 5.0 * np.sign(np.sin(2 * np.pi * 7 * t) + 0.6 * np.sin(2 * np.pi * 23 * t) + 1e-9)
    probe = TimeRecord("probe", t, inputs={"voltage": u},
                       outputs={"force": t, "motor_angle": t})
    y, _ = run_time_record(BUILD, ESEA_EXAMPLE, probe, ["force", "motor_angle"])
    rng = np.random.default_rng(seed)
    q = ENCODER.resolution
    angle = np.array([quantize_angle(a, ENCODER.counts_per_revolution)
                      for a in y["motor_angle"][:, 0]])
    force = y["force"][:, 0] + FORCE_NOISE * rng.standard_normal(t.size)
    rec = TimeRecord("square_wave", t, inputs={"voltage": u},
                     outputs={"force": force, "motor_angle": angle},
                     noise={"force": FORCE_NOISE, "motor_angle": q / np.sqrt(12)},
                     units={"voltage": "V", "force": "N", "motor_angle": "rad"})
    return rec, {p: get_value(ESEA_EXAMPLE, p) for p in PATHS}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gradient", default="finite_differences",
                    choices=["auto", "autodiff", "finite_differences"])
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args(argv)
    rec, truth = make_record()
    start = {p: v * (1.3 if k % 2 == 0 else 1 / 1.3) for k, (p, v) in enumerate(truth.items())}
    c0 = time.process_time()
    res = identify(BUILD, ESEA_EXAMPLE, PATHS, rec, start=start,
                   gradient=args.gradient, jobs=args.jobs)
    cpu = time.process_time() - c0
    print(res.summary())
    for p in PATHS:
        lo, hi = res.intervals[p]
        print(f"{p:28s} true {truth[p]:11.5g}  fitted {res.estimates[p]:11.5g}  "
              f"95 % [{lo:.5g}, {hi:.5g}]  {'inside' if lo <= truth[p] <= hi else 'OUTSIDE'}")
    c = res.counts
    print(f"gradient: {res.gradient['square_wave']} ({res.gradient_reason['square_wave']}); "
          f"jobs: {args.jobs}")
    print(f"simulations: {c['simulations'] + c['pool_runs']} float"
          + (f" ({c['pool_runs']} of them in the pool)" if c["pool_runs"] else "")
          + (f" ({c['seconds'] / c['simulations'] * 1e3:.1f} ms each, build + compile + run, "
             "in this process)" if c["simulations"] else "")
          + f", {c['autodiff_simulations']} AutoDiffXd"
          + (f" ({c['autodiff_seconds'] / c['autodiff_simulations']:.2f} s each)"
             if c["autodiff_simulations"] else ""))
    print(f"optimiser: {res.nfev} residual evaluations, {res.njev} Jacobians; converged "
          f"{res.converged}")
    print(f"CPU time of this process: {cpu:.2f} s (the pool's workers not included)")
    print(f"fit time: {res.wall_time:.2f} s")


if __name__ == "__main__":
    main()
