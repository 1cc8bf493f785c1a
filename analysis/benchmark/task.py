"""The shared torque task of the benchmark: every force-controlled subject tracks the same smooth
torque pulse with its output locked (:data:`TASK`), simulated on its nonlinear diagram
(:func:`task_metrics`): tracking RMSE, peak and RMS input power, energy per cycle (with the energy
balance checked where the model reports its losses and stored energy), and the linear model's
RMSE on the same reference beside it.
"""

from __future__ import annotations

import math

import control
import numpy as np
from scipy.integrate import trapezoid as _trapz

from analysis.benchmark.linear import stability
from analysis.benchmark.registry import Subject

__all__ = ["TASK", "TASK_METRIC_DEFINITIONS", "task_profile", "task_metrics"]

#: The shared torque-tracking task (stated here, the same for every subject): a smooth push of
#: the locked output, one per period -- rest, quintic rise 0 -> 1 in ``rise`` s, hold, quintic
#: fall, rest -- like a joint torque pulse of gait at a brisk 1 Hz; the force reference is
#: ``task_offset + task_amplitude * profile(t)``; the metrics use the last of ``cycles`` periods
#: (the first settles the start-up). ``task_amplitude`` is half of each subject's stated peak
#: force (``fraction``), so every actuator works at the same relative load.
TASK = dict(period=1.0, cycles=2, start=0.1, rise=0.15, hold=0.2, fraction=0.5)

TASK_METRIC_DEFINITIONS = {
    "task_rmse": "RMSE of the force (torque) against its reference over the last period [native]",
    "task_rmse_pct": "task_rmse / task_amplitude [%]",
    "task_rmse_joint": "r task_rmse for a linear actuator at its moment arm r [N m]",
    "task_peak_power_w": "largest |P| of the subject's input power over the last period [W]",
    "task_rms_power_w": "RMS of the input power over the last period [W]",
    "task_rmse_linear_pct": ("the same RMSE [%] of the linearized force loop driven by the "
                             "task (small-signal prediction; no saturation, friction, "
                             "efficiency map)"),
    "task_energy_per_cycle_j": ("integral of the input power over the last period [J] (output "
                                "locked: what the actuator dissipates; stored energy returns)"),
}


def _quintic(u):
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)


def task_profile(t):
    """The unit profile of :data:`TASK` at time(s) ``t`` [s] (0 ... 1, periodic)."""
    T = TASK
    tau = np.mod(np.asarray(t, dtype=float), T["period"])
    up = _quintic((tau - T["start"]) / T["rise"])
    t_down = T["start"] + T["rise"] + T["hold"]
    down = _quintic((tau - t_down) / T["rise"])
    return up - down


def _task_grid(t0, t1):
    return np.linspace(t0, t1, int(round((t1 - t0) / 5e-4)) + 1)


def _integral(t, y, t0, t1):
    """Trapezoidal integral of the samples (t, y) over [t0, t1], on the samples themselves (the
    ends interpolated): exact for a per-step log whose steps resolve a fast oscillation that the
    metrics' 0.5 ms grid would alias; equal to the grid's integral for a log on a coarser
    uniform period (the grid then only interpolates between the samples)."""
    inside = (t > t0) & (t < t1)
    tt = np.concatenate([[t0], t[inside], [t1]])
    yy = np.concatenate([[np.interp(t0, t, y)], y[inside], [np.interp(t1, t, y)]])
    return float(_trapz(yy, tt))


def task_metrics(subject: Subject) -> dict:
    """Tracking RMSE, peak/RMS input power and energy per cycle on the shared task (:data:`TASK`).

    Runs ``subject.task`` (the subject's nonlinear diagram, output locked) for ``TASK["cycles"]``
    periods and evaluates the last one. Independently, where ``subject.task_linear`` is set, the
    linearized force loop is driven by the same reference (``control.forced_response`` about the
    starting force): ``task_rmse_linear_pct``, the small-signal prediction of the tracking error
    (it misses saturation, friction and the efficiency map). ``None`` where a metric does not
    apply, with the reason in ``notes``.
    """
    out = {k: None for k in TASK_METRIC_DEFINITIONS}
    out.update(key=subject.key, label=subject.label, task_amplitude=subject.task_amplitude,
               task_basis=subject.task_basis, power_kind=None, notes=[],
               task_rmse_linear_pct=None)
    if (subject.task is None and not subject.task_linear) or subject.task_amplitude is None:
        if subject.task_skip:
            out["notes"].append(subject.task_skip)
        return out
    if not (subject.task_amplitude > 0 and math.isfinite(subject.task_amplitude)):
        raise ValueError(f"Subject {subject.key!r}: task_amplitude = {subject.task_amplitude!r} "
                         "must be > 0")
    T = subject.force_loop() if subject.force_loop is not None else None
    if T is not None:
        stable, worst = stability(T)
        if not stable:
            out["notes"].append(
                f"not simulated: the linearized force loop is unstable (largest pole real part "
                f"{worst:.3g} 1/s); the sampled loop would chatter on its limits")
            return out
    a, f0 = float(subject.task_amplitude), float(subject.task_offset)
    n, period = TASK["cycles"], TASK["period"]
    t0 = (n - 1) * period
    grid = _task_grid(t0, n * period)
    ref = f0 + a * task_profile(grid)
    if subject.task_linear and T is not None:
        tl = _task_grid(0.0, n * period)
        u = a * task_profile(tl)            # deviation from the starting force f0
        y = control.forced_response(T, tl, u).outputs
        y = np.asarray(y, dtype=float).reshape(-1)
        last = tl >= t0 - 1e-12
        out["task_rmse_linear_pct"] = float(
            100.0 * np.sqrt(np.mean((y[last] - a * task_profile(tl[last])) ** 2)) / a)
    if subject.task is None:
        if subject.task_skip:
            out["notes"].append(subject.task_skip)
        return out

    def reference(t):
        return f0 + a * float(task_profile(t))

    res = subject.task(reference, n * period)
    t = np.asarray(res["time"], dtype=float)
    force = np.interp(grid, t, np.asarray(res["force"], dtype=float))
    power = np.interp(grid, t, np.asarray(res["power"], dtype=float))
    rmse = float(np.sqrt(np.mean((force - ref) ** 2)))
    out.update(task_rmse=rmse, task_rmse_pct=100.0 * rmse / a,
               task_peak_power_w=float(np.max(np.abs(power))),
               task_rms_power_w=float(np.sqrt(np.mean(power ** 2))),
               task_energy_per_cycle_j=_integral(t, np.asarray(res["power"], dtype=float),
                                                 grid[0], grid[-1]),
               power_kind=res.get("power_kind"))
    if subject.domain == "linear" and subject.moment_arm is not None:
        out["task_rmse_joint"] = subject.moment_arm * rmse
    elif subject.domain == "rotary":
        out["task_rmse_joint"] = rmse
    if "loss_power" in res and "stored_energy" in res:
        # energy balance over the period: input = dissipated + change of the stored energy
        st = np.interp(grid, t, np.asarray(res["stored_energy"], dtype=float))
        e_loss = _integral(t, np.asarray(res["loss_power"], dtype=float), grid[0], grid[-1])
        out["task_dissipated_per_cycle_j"] = e_loss
        out["task_energy_balance_residual_j"] = (out["task_energy_per_cycle_j"] - e_loss
                                                 - float(st[-1] - st[0]))
    return out
