"""One benchmark for every actuator: the same metrics, computed by the same code.

Each actuator of the library enters as a :class:`Subject`: a label, where it comes from, and
callables that return its linearized models on a *stated common test*:

``force_loop()``
    the closed force (torque) loop from the reference to the force measured by the actuator's
    own sensor and closed by its own controller, with the output **locked** (Robinson's
    force-bandwidth test; for the rotary links, pressed on a stiff surface), a python-control
    system; ``None`` for a subject without such a loop (``why_not`` says why);
``current_loop()``
    a drive's closed current loop with the output locked, for a subject whose torque mode is
    open loop through its gear (no joint torque sensor: the CPEA); its own column, never the
    torque loop's;
``impedance()``
    ``Z = F / X`` (``tau / theta`` for rotary outputs): the force the environment applies to
    move the output by X, with the controller on and a **zero force reference** (the
    "transparency" test), python-control;
``loop_gain()``
    the open loop L(s) at the controller's output, for the phase margin (optional).

:func:`linear_metrics` computes, uniformly (definitions in :data:`METRIC_DEFINITIONS`):
closed-loop bandwidth and the phase lag there, phase margin, the largest resonance, ``|Z|`` at
1 Hz and 10 Hz, and the apparent inertia in zero-force mode (a fit of ``|Z| = m w^2`` over the
subject's stated band, :func:`analysis.frequency.apparent_inertia`); plus power density and dynamic
range where the subject states a mass, a peak force, a peak speed and a force resolution (else
``None``: "n/a", never a guess).

**Normalisation.** The papers' actuators differ in kind (linear force actuators of a few hundred
N; rotary joints of a few N m) and scale. Every row keeps its native units, and a linear actuator
that states a moment arm r [m/rad] (the joint it was designed for, or a stated common arm) also
gets joint-equivalent values: torque ``r F``, angle ``x / r``, so ``Z_joint = r^2 Z`` and
``m_joint = r^2 m``. Bandwidth, phase and margins are scale-free.

**Shared task** (:data:`TASK`, :func:`task_metrics`): every force-controlled subject tracks the
same smooth torque pulse with its output locked, scaled to a stated fraction of its stated peak
force, simulated on its nonlinear diagram: tracking RMSE, peak and RMS input power, energy per
cycle (with the energy balance checked where the model reports its losses and stored energy),
and the linear model's RMSE on the same reference beside it.

Subjects that have an arm-collision plug-in (``diagrams.arm_actuator.ArmActuator``) also get the
safety and tracking metrics of the arm-safety study (:func:`arm_metrics`) and, since their 1 kHz
controllers cannot be linearized with the continuous plant, *simulated* frequency metrics
(:func:`arm_frequency_metrics`: stepped sines, :mod:`analysis.excitation`): position tracking
and the impedance felt at the joint while the controller holds its position.

Each frequency column measures one kind of loop (:data:`COLUMN_KINDS`); a subject without a loop
of that kind gets a word in the cell instead of a number (``none``: it has no such loop;
``unstable``: it has one, unstable; a bound such as ``< 1`` where the measured points bracket no
crossing) and the reason in the notes (:attr:`Subject.why_not`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Callable

import control
import numpy as np
from scipy.integrate import trapezoid as _trapz

from analysis.frequency import (apparent_inertia, bandwidth, frequency_response, margins,
                                minimal_poles, phase_at, resonances)

__all__ = ["Subject", "SUBJECTS", "register_subject", "linear_metrics", "run_benchmark",
           "arm_metrics", "arm_point", "ARM_CASES", "ARM_METRIC_DEFINITIONS", "iso_speed_check",
           "iso_point", "arm_effective_mass", "arm_run_options", "TASK", "TASK_METRIC_DEFINITIONS", "task_profile", "task_metrics", "run_task",
           "write_task_table", "write_arm_table", "benchmark_figures", "report_section",
           "write_table", "METRIC_DEFINITIONS", "builtin_subjects", "COLUMN_KINDS",
           "arm_frequency_point", "arm_frequency_metrics", "merge_arm_frequency",
           "write_arm_frequency_table"]

METRIC_DEFINITIONS = {
    "bandwidth_hz": ("torque/force loop: joint torque (force) measured by the actuator's own "
                     "sensor and closed by its own controller, output locked (the rotary links "
                     "pressed on a stiff surface); first frequency where |F/F_ref| is 3 dB below "
                     "its DC gain (linearized)"),
    "phase_at_bandwidth_deg": "phase of that F/F_ref at its bandwidth (negative: lag)",
    "phase_margin_deg": "phase margin of that torque/force loop's loop gain L(s)",
    "resonance_hz": ("highest-frequency peak of that |F/F_ref| with >= 1 dB prominence in "
                     "0.1 Hz-10 kHz"),
    "current_loop_bandwidth_hz": ("drive current loop, output locked: -3 dB frequency of "
                                  "tau/tau_cmd = r_g C_tau i/i_cmd for a subject whose torque "
                                  "mode is open loop through its gear (no joint torque sensor: "
                                  "the CPEA); not a torque loop"),
    "current_loop_phase_margin_deg": "phase margin of that current loop",
    "z_1hz": ("|Z| at 1 Hz [N/m or N m/rad], zero force (torque) reference, the torque/force "
              "controller on"),
    "z_10hz": "|Z| at 10 Hz [N/m or N m/rad], zero force reference",
    "apparent_inertia": ("fit of |Z| = m w^2 over the subject's zero-force band [kg or kg m^2], "
                         "only where |Z| rises as w^2 there (log-slope within 2 +- 0.15)"),
    "z_1hz_joint": "r^2 |Z(1 Hz)| with the stated moment arm r [N m/rad]",
    "z_10hz_joint": "r^2 |Z(10 Hz)| [N m/rad]",
    "apparent_inertia_joint": "r^2 m [kg m^2]",
    "position_bandwidth_hz": (
        "position loop, reference angle -> joint angle: -3 dB frequency. The CPEA: its own "
        "cascade linearized (re its DC gain); the arm joints: simulated stepped sines of the "
        "reference with its derivatives at the stated amplitude (ARM_EXCITATION), re 0 dB "
        "(exact tracking), interpolated in (log f, dB) between the measured points up to the "
        "first one whose coherence is below 0.9 (the joint no longer follows the reference as a "
        "sinusoid); `< f`, `f1-f2`, `> f`: the crossing lies below, between or above the "
        "measured points"),
    "z_1hz_position_control": (
        "arm joints: |tau_ext / theta| at 1 Hz [N m/rad] with the position controller holding "
        "its reference, an external joint torque of the stated amplitude (simulated stepped "
        "sines): what a person pushing the arm feels"),
    "z_10hz_position_control": "the same at 10 Hz [N m/rad]",
    "apparent_inertia_position_control": (
        "fit of that |Z| = m w^2 over the stated inertia band [kg m^2], only where |Z| rises as "
        "w^2 there (log-slope within 2 +- 0.15)"),
    "power_density_w_per_kg": "peak force x peak speed / mass (stated data)",
    "dynamic_range": "peak force / force resolution (stated data)",
}

#: The kind of loop each frequency column measures (a subject's ``why_not`` is keyed by these).
COLUMN_KINDS = {
    "bandwidth_hz": "torque_loop", "phase_at_bandwidth_deg": "torque_loop",
    "phase_margin_deg": "torque_loop", "resonance_hz": "torque_loop",
    "current_loop_bandwidth_hz": "current_loop", "current_loop_phase_margin_deg": "current_loop",
    "z_1hz": "zero_force", "z_10hz": "zero_force", "apparent_inertia": "zero_force",
    "z_1hz_joint": "zero_force", "z_10hz_joint": "zero_force",
    "apparent_inertia_joint": "zero_force", "position_bandwidth_hz": "position_loop",
    "z_1hz_position_control": "position_impedance",
    "z_10hz_position_control": "position_impedance",
    "apparent_inertia_position_control": "position_impedance",
}

#: What each kind of loop is, for the notes.
KIND_NAMES = {"torque_loop": "torque/force loop", "current_loop": "drive current loop",
              "zero_force": "zero-force impedance", "position_loop": "position loop",
              "position_impedance": "holding-position impedance"}


@dataclass(frozen=True)
class Subject:
    """One actuator on the common test (see the module docstring).

    Attributes
    ----------
    key, label : str
    source : str
        Where the model comes from (paper title, or "library").
    domain : {"linear", "rotary"}
        Native output: force [N] / position [m], or torque [N m] / angle [rad].
    force_loop, impedance, loop_gain : callables returning python-control LTI systems (or None)
    current_loop, current_loop_gain : callables or None
        A drive's closed current loop (output locked) and its loop gain, for a subject whose
        torque mode is open loop (``current_loop_bandwidth_hz``, never ``bandwidth_hz``).
    why_not : dict
        ``{kind: (word, reason)}`` for the kinds of :data:`COLUMN_KINDS` the subject has no
        (usable) loop of: the word goes in the table's cells (``"no loop"`` is shown as
        ``none``), the reason in its notes.
    zero_force_band : (float, float)
        [Hz] band of the apparent-inertia fit (where ``|Z|`` is inertia-dominated).
    moment_arm : float or None
        r [m/rad] of a linear actuator's joint (joint-equivalent values).
    mass, peak_force, peak_speed, force_resolution : float or None
        Stated data [kg, N or N m, m/s or rad/s, N or N m] for power density and dynamic range.
    position_loop : callable or None
        The closed position loop (reference angle -> angle), python-control, for subjects whose
        own controller is a position controller (the CPEA cascade): ``position_bandwidth_hz``.
    task : callable or None
        ``task(reference, t_final) -> dict(time, force, power, power_kind[, loss_power,
        stored_energy])``: the subject's nonlinear diagram simulated on the shared torque task
        (:data:`TASK`) with the force reference ``reference(t)`` [native units], output locked as
        in ``force_loop`` (:func:`task_metrics`).
    task_amplitude : float or None
        Peak of the task's force reference above ``task_offset`` [N or N m].
    task_offset : float
        Constant force the task starts from (a load held against gravity) [N or N m].
    task_basis : str
        Where ``task_amplitude`` comes from (stated data).
    task_linear : bool
        Also drive ``force_loop`` (whose input is the force reference) with the task: the linear
        prediction ``task_rmse_linear_pct``.
    task_skip : str
        Why the task is not simulated (``task`` None), when it is not.
    arm_actuator : str or None
        Name of its arm-collision plug-in (``diagrams.arm_safety.make_actuator``: "cea", "sea",
        "pa", "hpea") for the collision, tracking and ISO/TS 15066 metrics (:func:`arm_metrics`).
    notes : str
    """

    key: str
    label: str
    source: str
    domain: str
    force_loop: Callable | None
    impedance: Callable | None = None
    loop_gain: Callable | None = None
    zero_force_band: tuple = (0.5, 2.0)
    moment_arm: float | None = None
    mass: float | None = None
    peak_force: float | None = None
    peak_speed: float | None = None
    force_resolution: float | None = None
    arm_actuator: str | None = None
    position_loop: Callable | None = None
    task: Callable | None = None
    task_amplitude: float | None = None
    task_offset: float = 0.0
    task_basis: str = ""
    task_linear: bool = False
    task_skip: str = ""
    notes: str = ""
    current_loop: Callable | None = None
    current_loop_gain: Callable | None = None
    why_not: dict = field(default_factory=dict)

    def __post_init__(self):
        bad = [k for k in self.why_not if k not in KIND_NAMES]
        if bad:
            raise ValueError(f"Subject {self.key!r}: why_not keys {bad} must be among "
                             f"{sorted(KIND_NAMES)}")
        if self.domain not in ("linear", "rotary"):
            raise ValueError(f"Subject {self.key!r}: domain = {self.domain!r} must be 'linear' or "
                             "'rotary'")
        if self.moment_arm is not None and not (self.moment_arm > 0 and math.isfinite(self.moment_arm)):
            raise ValueError(f"Subject {self.key!r}: moment_arm = {self.moment_arm!r} [m/rad] must "
                             "be > 0")
        lo, hi = self.zero_force_band
        if not (0 < lo < hi):
            raise ValueError(f"Subject {self.key!r}: zero_force_band = {self.zero_force_band!r} "
                             "must be 0 < f_lo < f_hi [Hz]")


SUBJECTS: dict = {}

#: |log-slope - 2| of |Z| over the zero-force band below which the band is inertia-dominated.
INERTIA_SLOPE_TOLERANCE = 0.15


def register_subject(subject: Subject) -> Subject:
    if subject.key in SUBJECTS:
        raise ValueError(f"benchmark subject {subject.key!r} registered twice")
    SUBJECTS[subject.key] = subject
    return subject


def _stable(sys) -> tuple[bool, float]:
    p = minimal_poles(sys)
    worst = float(np.max(p.real)) if p.size else -math.inf
    return bool(worst < 0), worst


def _mag(sys, f):
    return float(frequency_response(sys, np.array([f])).mag[0])


def _missing(out, kind, word, reason):
    """Mark ``kind`` (a key of :data:`KIND_NAMES`) as missing in a row, first reason kept."""
    out["missing"].setdefault(kind, [word, reason])


def linear_metrics(subject: Subject) -> dict:
    """The linear metrics of one subject (``None`` where a metric does not apply; the row's
    ``missing`` says, per kind of loop, the cell's word and why)."""
    out = {k: None for k in METRIC_DEFINITIONS}
    out.update(key=subject.key, label=subject.label, domain=subject.domain, notes=[],
               missing={})
    for kind, (word, reason) in subject.why_not.items():
        _missing(out, kind, word, reason)
    if subject.notes:
        out["notes"].append(subject.notes)
    stable = None
    if subject.force_loop is not None:
        T = subject.force_loop()
        stable, worst = _stable(T)
        out["max_real_pole"] = worst
        if stable:
            with np.errstate(all="ignore"):
                dc = np.asarray(control.dcgain(T), dtype=float)
            if not np.all(np.isfinite(dc)):
                # an uncontrollable/unobservable neutral mode (e.g. the unused integrator of a
                # PD law built on Drake's PidController) makes the DC gain 0/0: drop it
                T = control.minreal(control.tf(T), verbose=False)
            try:
                bw = bandwidth(T, f_min=0.01, f_max=2e4, n=4000)
            except ValueError as err:
                bw = None
                out["notes"].append(f"no bandwidth: {err}")
            out["bandwidth_hz"] = bw
            if bw is not None and math.isfinite(bw):
                out["phase_at_bandwidth_deg"] = float(phase_at(T, bw, f_start=1e-3))
            peaks = resonances(T, 0.1, 1e4, min_prominence_db=1.0)
            out["resonance_hz"] = float(peaks[-1][0]) if peaks else None
        else:
            why = (f"force loop unstable (largest pole real part {worst:.3g} 1/s): no frequency "
                   "metrics")
            out["notes"].append(why)
            _missing(out, "torque_loop", "unstable", why)
            _missing(out, "zero_force", "unstable", why)
        if subject.loop_gain is not None:
            m = margins(subject.loop_gain())
            out["phase_margin_deg"] = m.get("phase_margin_deg")
            out["stability_margin"] = m.get("stability_margin")
            pm = out["phase_margin_deg"]
            if stable and pm is not None and pm < 0:
                out["notes"].append(
                    f"the closed loop is stable but the loop gain has several crossovers; "
                    f"python-control's phase margin is the smallest, {pm:.0f} deg at "
                    f"{m.get('gain_crossover_hz', float('nan')):.0f} Hz (stability margin "
                    f"{m.get('stability_margin', float('nan')):.3f}: a conditionally stable, "
                    "lightly damped mode there)")
    else:
        _missing(out, "torque_loop", "no loop", "")
    out["stable"] = stable
    if subject.current_loop is not None:
        C = subject.current_loop()
        ok, worst = _stable(C)
        if ok:
            out["current_loop_bandwidth_hz"] = bandwidth(C, f_min=0.01, f_max=2e4, n=4000)
            if subject.current_loop_gain is not None:
                out["current_loop_phase_margin_deg"] = margins(
                    subject.current_loop_gain()).get("phase_margin_deg")
        else:
            _missing(out, "current_loop", "unstable", f"current loop unstable (largest pole "
                     f"real part {worst:.3g} 1/s)")
    else:
        _missing(out, "current_loop", "no loop", "")
    if subject.position_loop is not None:
        try:
            out["position_bandwidth_hz"] = bandwidth(subject.position_loop(), f_min=0.01,
                                                     f_max=2e4, n=4000)
        except ValueError as err:
            out["notes"].append(f"no position bandwidth: {err}")
    elif subject.arm_actuator is None:
        _missing(out, "position_loop", "no loop", "")
    if subject.arm_actuator is None:
        _missing(out, "position_impedance", "no loop", "")
    else:
        for kind in ("position_loop", "position_impedance"):
            _missing(out, kind, "not run", "simulated by analysis.benchmark."
                     "arm_frequency_metrics (merge_arm_frequency)")
    if subject.impedance is not None and stable is not False:
        Z = subject.impedance()
        out["z_1hz"], out["z_10hz"] = _mag(Z, 1.0), _mag(Z, 10.0)
        lo, hi = subject.zero_force_band
        slope = math.log10(_mag(Z, hi) / _mag(Z, lo)) / math.log10(hi / lo)
        out["impedance_slope_in_band"] = slope
        if abs(slope - 2.0) <= INERTIA_SLOPE_TOLERANCE:
            out["apparent_inertia"] = apparent_inertia(Z, np.linspace(lo, hi, 9))
        else:
            out["notes"].append(
                f"|Z| is not inertia-dominated in {lo:g}-{hi:g} Hz (log-slope {slope:.2f}, an "
                f"inertia is 2): no apparent inertia")
        if subject.domain == "linear" and subject.moment_arm is not None:
            r2 = subject.moment_arm ** 2
            out["z_1hz_joint"], out["z_10hz_joint"] = r2 * out["z_1hz"], r2 * out["z_10hz"]
            out["apparent_inertia_joint"] = (None if out["apparent_inertia"] is None
                                             else r2 * out["apparent_inertia"])
        elif subject.domain == "rotary":
            out["z_1hz_joint"], out["z_10hz_joint"] = out["z_1hz"], out["z_10hz"]
            out["apparent_inertia_joint"] = out["apparent_inertia"]
    elif subject.impedance is None:
        _missing(out, "zero_force", "no loop", "")
    return _stated_metrics(subject, out)


def _stated_metrics(subject, out):
    if None not in (subject.mass, subject.peak_force, subject.peak_speed):
        out["power_density_w_per_kg"] = subject.peak_force * subject.peak_speed / subject.mass
    if None not in (subject.peak_force, subject.force_resolution):
        out["dynamic_range"] = subject.peak_force / subject.force_resolution
    return out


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
        stable, worst = _stable(T)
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


#: The collision cases of the arm-safety metrics: (head, covering) at 0.25 m/s (Sec. 6.1).
ARM_CASES = (("constrained", False), ("constrained", True), ("unconstrained", False),
             ("unconstrained", True))

ARM_METRIC_DEFINITIONS = {
    "mif_<head>[_covered]": ("maximum impact force [N] on the constrained / unconstrained head at "
                             "0.25 m/s, without / with the 1 cm 15 kN/m covering (arm-safety "
                             "study, no reaction)"),
    "under_limit_<case>": "MIF below the 130 N skull/forehead limit (ISO/TS 15066 Table A.2)",
    "tracking_rmse_mrad": "RMSE of joint 1 against the quintic reference over the first 2 s",
    "iso_force_<case>": ("the ISO/TS 15066 two-body model's peak force at 0.25 m/s for the arm's "
                         "effective mass I_r1/L_1^2 (analysis.iso15066)"),
    "iso_ratio_<case>": "simulated MIF / ISO model force (> 1: the controller pushes on)",
    "z_1hz_position_control, apparent_inertia_position_control": (
        "the holding-position impedance of the benchmark table (simulated, analysis.excitation): "
        "what a person pushing the arm feels with the controller on"),
    "joint_inertia": "I_r1 = m_R L_1^2 [kg m^2], the joint's inertia with the actuator's (eq. 7)",
}


def _case_key(head, covered):
    return f"{head}{'_covered' if covered else ''}"


def arm_run_options() -> dict:
    """Integration settings of every arm-collision run of the benchmark and the design
    exploration: the arm-safety reproduction's (``analysis.reproduce.arm_safety.PROTOCOL``), so
    the same case gives the same MIF in every table."""
    from analysis.reproduce.arm_safety import PROTOCOL
    return dict(t_final=PROTOCOL["t_final"], integrator=PROTOCOL["integrator"],
                accuracy=PROTOCOL["accuracy"])


def arm_effective_mass(actuator) -> float:
    """m_R = I_r1 / L_1^2 [kg] of the arm-safety joint 1 driven by ``actuator`` (a name or an
    ArmActuator): the link, payload and the actuator's own inertia (eq. 7) at the EE
    (:func:`analysis.iso15066.effective_mass_of_joint`)."""
    from pydrake.systems.framework import DiagramBuilder

    from analysis import iso15066 as iso
    from diagrams.arm_actuator import ArmContext
    from diagrams.arm_safety import ARM_SAFETY, make_actuator
    p = ARM_SAFETY
    inertia = make_actuator(actuator).add_to(
        DiagramBuilder(), ArmContext(link_inertia=p.arm_inertia)).inertia
    return iso.effective_mass_of_joint(p.arm_inertia + inertia, p.length)


def arm_point(point: dict) -> dict:
    """One collision run (top level: picklable for :func:`analysis.sweep.sweep`)."""
    from analysis.arm_collision import simulate_arm_collision
    from diagrams.arm_safety import ARM_SAFETY
    cov = ARM_SAFETY.covering if point["covered"] else None
    r = simulate_arm_collision(point["actuator"], head=point["head"], covering=cov,
                               log=("angle", "desired", "contact_force"), **arm_run_options())
    return dict(mif=float(r.mif), rmse=float(r.rmse))


def arm_metrics(subjects, out_path: str, executor=None, cases=ARM_CASES,
                progress: bool = False) -> dict:
    """Collision, tracking and ISO/TS 15066 metrics of the subjects with an arm plug-in.

    The runs go through :func:`analysis.sweep.sweep` (parallel, resumable, ``out_path``).
    Returns ``{subject key: {metric: value}}``.
    """
    from analysis import iso15066 as iso
    from analysis.sweep import sweep
    from analysis.arm_collision import ISO_HEAD_LIMIT
    from diagrams.arm_safety import ARM_SAFETY
    subs = [s for s in subjects if s.arm_actuator is not None]
    grid = [dict(actuator=s.arm_actuator, head=h, covered=c) for s in subs for h, c in cases]
    res = sweep(arm_point, grid, out_path, executor=executor, progress=progress)
    p = ARM_SAFETY
    cov = iso.Covering(p.covering.stiffness, p.covering.thickness, p.covering.min_thickness)
    out = {}
    for s in subs:
        m_r = arm_effective_mass(s.arm_actuator)
        row = dict(effective_mass_kg=m_r)
        for g, r in zip(grid, res):
            if g["actuator"] != s.arm_actuator or r is None:
                continue
            k = _case_key(g["head"], g["covered"])
            a = iso.assess_transient_contact("skull_forehead", m_r, speed=0.25,
                                             covering=cov if g["covered"] else None,
                                             constrained=g["head"] == "constrained")
            row[f"mif_{k}"] = r["mif"]
            row[f"under_limit_{k}"] = bool(r["mif"] < ISO_HEAD_LIMIT)
            row[f"iso_force_{k}"] = a.force_at_speed
            row[f"iso_ratio_{k}"] = r["mif"] / a.force_at_speed
            row["tracking_rmse_mrad"] = 1e3 * r["rmse"]
        out[s.key] = row
    return out


def arm_frequency_point(point: dict) -> dict:
    """One simulated frequency test of an arm joint (top level: picklable for
    :func:`analysis.sweep.sweep`): ``{"actuator", "kind": "tracking" | "impedance",
    "protocol": {overrides of ARM_EXCITATION}}`` -> ``ExcitationResponse.to_dict()``."""
    from analysis._benchmark_subjects import arm_excitation
    return arm_excitation(point["actuator"], point["kind"],
                          protocol=point.get("protocol") or None).to_dict()


#: A simulated point whose fit explains less of the output's variance than this (gamma^2) is not
#: a sinusoidal response to the excitation: a position loop does not track the reference there.
MIN_COHERENCE = 0.9


def _tracking_bandwidth(e):
    """(bandwidth [Hz] or None, missing mark or None) of a simulated tracking response ``e``:
    the -3 dB crossing re 0 dB (:func:`analysis.excitation.sampled_bandwidth`) among the points
    up to the first one with coherence below :data:`MIN_COHERENCE` (the joint no longer follows
    the reference as a sinusoid there); a bound ``< f``, a bracket ``f1-f2`` or ``> f`` when the
    measured points bracket no crossing."""
    from analysis.excitation import ExcitationResponse, sampled_bandwidth
    f, coh, db = e.f_hz, e.coherence, e.mag_db
    bad = np.nonzero(coh < MIN_COHERENCE)[0]
    n = int(bad[0]) if bad.size else f.size
    amp = f"amplitude {1e3 * e.amplitude:g} mrad"
    if n == 0:
        return None, [f"< {f[0]:g}", f"at {f[0]:g} Hz the joint's motion is not a sinusoid at "
                      f"the reference's frequency (coherence {coh[0]:.2f}; {amp})"]
    sub = ExcitationResponse(f_hz=f[:n], response=e.response[:n], amplitude=e.amplitude,
                             input=e.input, output=e.output)
    try:
        bw = sampled_bandwidth(sub, reference=1.0)
    except ValueError:
        return None, [f"< {f[0]:g}", f"|theta/theta_d| is already {db[0]:.1f} dB at {f[0]:g} Hz "
                      f"({amp})"]
    if bw is not None:
        return bw, None
    if n < f.size:
        return None, [f"{f[n - 1]:g}-{f[n]:g}", (
            f"within 3 dB of 0 dB up to {f[n - 1]:g} Hz; at {f[n]:g} Hz the joint no longer "
            f"follows the reference as a sinusoid (coherence {coh[n]:.2f}, |theta/theta_d| "
            f"{db[n]:.1f} dB, phase {e.phase_deg[n]:.0f} deg; {amp})")]
    return None, [f"> {f[-1]:g}", f"within 3 dB of 0 dB up to {f[-1]:g} Hz ({amp})"]


def arm_frequency_metrics(subjects, out_path: str, executor=None, protocol=None,
                          progress: bool = False) -> dict:
    """Simulated frequency metrics of the subjects with an arm plug-in.

    Position tracking (``desired`` with its derivatives -> ``angle``) and the holding-position
    impedance (``external_torque`` -> ``angle``, inverted) of
    :func:`analysis._benchmark_subjects.build_arm_joint_test`, by stepped sines
    (:func:`analysis._benchmark_subjects.arm_excitation`, protocol
    :data:`analysis._benchmark_subjects.ARM_EXCITATION` updated by ``protocol``); the runs go
    through :func:`analysis.sweep.sweep` (parallel, resumable, ``out_path``). Returns
    ``{subject key: {metric: value, "tracking": dict, "impedance": dict, "missing": {...}}}``
    (the two dicts: ``ExcitationResponse.to_dict()``).
    """
    from analysis._benchmark_subjects import ARM_EXCITATION
    from analysis.excitation import ExcitationResponse
    from analysis.sweep import sweep
    x = dict(ARM_EXCITATION, **(protocol or {}))
    subs = [s for s in subjects if s.arm_actuator is not None]
    grid = [dict(actuator=s.arm_actuator, kind=k, protocol=dict(protocol or {}))
            for s in subs for k in ("tracking", "impedance")]
    res = sweep(arm_frequency_point, grid, out_path, executor=executor, progress=progress)
    out = {}
    for s in subs:
        row = dict(missing={}, notes=[])
        for g, r in zip(grid, res):
            if g["actuator"] != s.arm_actuator or r is None:
                continue
            row[g["kind"]] = r
            e = ExcitationResponse.from_dict(r)
            if g["kind"] == "tracking":
                row["tracking_amplitude"] = e.amplitude
                bw, mark = _tracking_bandwidth(e)
                row["position_bandwidth_hz"] = bw
                if mark:
                    row["missing"]["position_loop"] = mark
                low = [f"{f:g} Hz ({c:.2f})" for f, c in zip(e.f_hz, e.coherence)
                       if c < MIN_COHERENCE]
                if low:
                    row["notes"].append(
                        f"position tracking: coherence below {MIN_COHERENCE:g} at "
                        + ", ".join(low) + ": the joint's motion there is not a sinusoid at the "
                        "reference's frequency (friction, saturation or a limit cycle): the "
                        "table gives its fundamental")
            else:
                row["impedance_amplitude"] = e.amplitude
                low = [f"{f:g} Hz ({c:.2f})" for f, c in zip(e.f_hz, e.coherence)
                       if c < MIN_COHERENCE]
                if low:
                    row["notes"].append(
                        f"holding-position impedance: coherence below {MIN_COHERENCE:g} at "
                        + ", ".join(low)
                        + ": the joint's motion there is not a sinusoid at the push's frequency "
                        "(stick-slip friction at this amplitude): |Z| is its fundamental's")
                z = 1.0 / e.mag
                zf = dict(zip(np.round(e.f_hz, 9), z))
                row["z_1hz_position_control"] = zf.get(1.0)
                row["z_10hz_position_control"] = zf.get(10.0)
                cf = dict(zip(np.round(e.f_hz, 9), e.coherence))
                row["coherence"] = {k: float(cf[f]) for k, f in (
                    ("z_1hz_position_control", 1.0), ("z_10hz_position_control", 10.0))
                    if f in cf}
                lo, hi = x["inertia_band"]
                band = (e.f_hz >= lo - 1e-9) & (e.f_hz <= hi + 1e-9)
                if band.sum() >= 2:
                    fb, zb = e.f_hz[band], z[band]
                    slope = math.log10(zb[-1] / zb[0]) / math.log10(fb[-1] / fb[0])
                    row["impedance_slope_in_band"] = slope
                    if abs(slope - 2.0) <= INERTIA_SLOPE_TOLERANCE:
                        w2 = (2 * np.pi * fb) ** 2
                        row["apparent_inertia_position_control"] = float(
                            np.sum(zb * w2) / np.sum(w2 * w2))
                    else:
                        row["notes"].append(
                            f"holding-position |Z| is not inertia-dominated in {lo:g}-{hi:g} Hz "
                            f"(log-slope {slope:.2f}, an inertia is 2): no apparent inertia")
        out[s.key] = row
    return out


def merge_arm_frequency(rows, arm_frequency) -> list:
    """Rows of :func:`run_benchmark` with :func:`arm_frequency_metrics`' values filled in (the
    arm subjects' position-loop and holding-position columns, their marks and notes)."""
    for r in rows:
        a = arm_frequency.get(r["key"])
        if not a:
            continue
        for k in ("position_bandwidth_hz", "z_1hz_position_control", "z_10hz_position_control",
                  "apparent_inertia_position_control", "tracking_amplitude",
                  "impedance_amplitude", "coherence"):
            if k in a:
                r[k] = a[k]
        missing = r.setdefault("missing", {})
        for kind in ("position_loop", "position_impedance"):
            if missing.get(kind, [None])[0] == "not run":
                del missing[kind]
        missing.update(a.get("missing", {}))
        r.setdefault("notes", []).extend(a.get("notes", []))
    return rows


def builtin_subjects() -> dict:
    """The library's actuators with their common-test models (imported lazily)."""
    from analysis import _benchmark_subjects  # noqa: F401  (importing registers them)
    return SUBJECTS


def _selected(keys):
    subs = builtin_subjects()
    keys = list(subs) if keys is None else list(keys)
    unknown = [k for k in keys if k not in subs]
    if unknown:
        raise ValueError(f"unknown benchmark subject(s) {unknown}; registered: {sorted(subs)}")
    return [subs[k] for k in keys]


def run_benchmark(keys=None) -> list:
    """:func:`linear_metrics` of the subjects ``keys`` (default: all registered)."""
    return [linear_metrics(s) for s in _selected(keys)]


_COLUMNS = [("label", "Actuator", "{}"),
            ("bandwidth_hz", "Torque/force loop bw [Hz]", "{:.3g}"),
            ("phase_at_bandwidth_deg", "Torque/force loop phase at bw [deg]", "{:.0f}"),
            ("phase_margin_deg", "Torque/force loop PM [deg]", "{:.0f}"),
            ("resonance_hz", "Torque/force loop resonance [Hz]", "{:.3g}"),
            ("current_loop_bandwidth_hz", "Drive current loop bw, open-loop torque [Hz]",
             "{:.3g}"),
            ("z_1hz", "\\|Z\\| 1 Hz, zero torque ref (native)", "{:.3g}"),
            ("z_10hz", "\\|Z\\| 10 Hz, zero torque ref (native)", "{:.3g}"),
            ("z_10hz_joint", "\\|Z\\| 10 Hz, zero torque ref [N m/rad]", "{:.3g}"),
            ("apparent_inertia_joint", "Apparent inertia, zero torque ref [kg m^2]", "{:.3g}"),
            ("position_bandwidth_hz", "Position loop bw [Hz]", "{:.3g}"),
            ("z_1hz_position_control", "\\|Z\\| 1 Hz, holding position [N m/rad]", "{:.3g}"),
            ("z_10hz_position_control", "\\|Z\\| 10 Hz, holding position [N m/rad]", "{:.3g}"),
            ("apparent_inertia_position_control", "Apparent inertia, holding position "
             "[kg m^2]", "{:.3g}"),
            ("power_density_w_per_kg", "Power density [W/kg]", "{:.3g}"),
            ("dynamic_range", "Dynamic range", "{:.3g}")]


def _cell(v, fmt):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return fmt.format(v)


def _row_cell(r, key, fmt):
    """A table cell: the value, or the word of the row's ``missing`` mark for the column's kind
    (``none``, ``unstable``, a bound), or ``n/a``."""
    v = r.get(key)
    if v is not None and not (isinstance(v, float) and not math.isfinite(v)):
        c = r.get("coherence", {}).get(key)
        # a simulated point whose output is not a sinusoid says so in its cell
        return fmt.format(v) + ("" if c is None or c >= MIN_COHERENCE else
                                f" (gamma^2 {c:.2f})")
    mark = r.get("missing", {}).get(COLUMN_KINDS.get(key))
    if mark:
        return "none" if mark[0] == "no loop" else mark[0]
    return "n/a"


def _mark_notes(r):
    return [f"{KIND_NAMES[k]}: {why}" for k, (word, why) in r.get("missing", {}).items()
            if why and word != "not run"]


def write_table(rows, md_path=None, json_path=None) -> str:
    """The benchmark table as Markdown (returned, and written to ``md_path``) and JSON.

    Cells: the value (a simulated one with its coherence gamma^2 when that is below
    :data:`MIN_COHERENCE`); ``none`` where the subject has no loop of the column's kind,
    ``unstable`` where it is unstable, a bound (``< 1``) where the measured points bracket no
    crossing, ``not run`` where a simulated metric was not computed; ``n/a`` where stated
    data are missing. The reasons follow the table."""
    lines = ["| " + " | ".join(c[1] for c in _COLUMNS) + " |",
             "|" + "---|" * len(_COLUMNS)]
    for r in rows:
        lines.append("| " + " | ".join(_row_cell(r, k, f) for k, _, f in _COLUMNS) + " |")
    notes = [f"- {r['label']}: {n}" for r in rows for n in r.get("notes", []) + _mark_notes(r)]
    text = "\n".join(lines + ([""] + notes if notes else []))
    if md_path:
        with open(md_path, "w") as f:
            f.write(text + "\n")
    if json_path:
        with open(json_path, "w") as f:
            json.dump(dict(definitions=METRIC_DEFINITIONS, column_kinds=COLUMN_KINDS, rows=rows),
                      f, indent=1, default=float)
    return text


def write_arm_frequency_table(arm_frequency: dict, subjects=None) -> str:
    """The arm joints' measured points (Markdown): ``|theta/theta_d|`` [dB] and phase [deg] of the
    tracking test and ``|Z|`` [N m/rad] of the holding-position test at each frequency, with the
    coherence (gamma^2) of each fit."""
    subjects = SUBJECTS if subjects is None else subjects
    if not arm_frequency:
        return ""
    first = next(iter(arm_frequency.values()))
    ft = first.get("tracking", {}).get("f_hz", [])
    fi = first.get("impedance", {}).get("f_hz", [])
    head = (["Actuator"] + [f"tracking {f:g} Hz: dB, deg (gamma^2)" for f in ft]
            + [f"\\|Z\\| {f:g} Hz [N m/rad] (gamma^2)" for f in fi])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, a in arm_frequency.items():
        t, z = a.get("tracking"), a.get("impedance")
        cells = [subjects[key].label if key in subjects else key]
        if t:
            cells += [f"{m:+.1f}, {p:.0f} ({c:.2f})" for m, p, c in
                      zip(t["mag_db"], t["phase_deg"], t["coherence"])]
        else:
            cells += ["not run"] * len(ft)
        if z:
            cells += [f"{10 ** (-m / 20):.3g} ({c:.2f})" for m, c in
                      zip(z["mag_db"], z["coherence"])]
        else:
            cells += ["not run"] * len(fi)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fr_db(sys, f):
    from analysis.frequency import frequency_response as fr
    d = fr(sys, f)
    return 20 * np.log10(np.maximum(d.mag, 1e-300)), d.phase_deg


def _short(label):
    return label.split(" (")[0]


def _log_axis(ax, axis="x"):
    from matplotlib.ticker import LogLocator, NullFormatter
    a = ax.xaxis if axis == "x" else ax.yaxis
    a.set_major_locator(LogLocator(base=10.0))
    a.set_minor_formatter(NullFormatter())


def _barh(ax, items, xlabel, title):
    """Horizontal bars on a log axis for ``items`` = [(label, value, color, hatch[, bound])]:
    measured values as bars; a ``bound`` ``(lo, hi)`` (either may be None) where the measured
    points bracket the value, drawn as an interval with an arrow on an open end; subjects with
    neither are left out (named in the notes, not drawn)."""
    rows_ = []
    for it in items:
        lab, v, c, h = it[:4]
        bound = it[4] if len(it) > 4 else None
        if (v is not None and v > 0) or bound:
            rows_.append((lab, v, c, h, bound))
    vals = []
    for y, (lab, v, c, h, bound) in enumerate(rows_):
        if v is not None and v > 0:
            ax.barh(y, v, color=c, hatch=h, edgecolor="k", linewidth=0.4)
            ax.text(v * 1.08, y, f"{v:.3g}", va="center", fontsize=7)
            vals.append(v)
        else:
            lo, hi = bound
            vals += [x for x in (lo, hi) if x]
            if lo and hi:
                ax.plot([lo, hi], [y, y], "-", color=c, lw=6, solid_capstyle="butt")
                ax.text(hi * 1.08, y, f"{lo:g}-{hi:g}", va="center", fontsize=7)
            elif hi:
                ax.plot([hi], [y], "<", color=c, ms=9)
                ax.text(hi * 1.15, y, f"< {hi:g}", va="center", fontsize=7)
            else:
                ax.plot([lo], [y], ">", color=c, ms=9)
                ax.text(lo * 1.15, y, f"> {lo:g}", va="center", fontsize=7)
    if not rows_:
        ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")
        ax.set_title(title, fontsize=8)
        return
    ax.set_yticks(range(len(rows_)), [r[0] for r in rows_], fontsize=7)
    ax.set_ylim(len(rows_) - 0.5, -0.5)
    ax.set_xscale("log")
    lo = 10 ** math.floor(math.log10(min(vals) / 2.0))
    hi = 10 ** math.ceil(math.log10(max(vals) * 4.0))
    ax.set_xlim(lo, hi)
    _log_axis(ax)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_title(title, fontsize=8)
    ax.grid(True, which="both", axis="x", lw=0.3, alpha=0.5)


def _bound_of(mark):
    """(lo, hi) of a ``< f`` / ``f1-f2`` / ``> f`` mark word, or None."""
    if not mark:
        return None
    w = mark[0]
    try:
        if w.startswith("<"):
            return (None, float(w[1:]))
        if w.startswith(">"):
            return (float(w[1:]), None)
        if "-" in w:
            a, b = w.split("-")
            return (float(a), float(b))
    except ValueError:
        return None
    return None


def benchmark_figures(rows, out_dir, subjects=None, arm_frequency=None) -> list:
    """The benchmark's figures, subjects grouped by what they are (force/torque actuators; arm
    joints), log axes with units, only measured values drawn; returns the PNG names.

    ``benchmark_bars.png``: force/torque actuators (torque-loop bandwidth, zero-torque
    ``|Z(10 Hz)|`` at the joint, the CPEA's own current and position loops) and arm joints
    (simulated: position-loop bandwidth, holding-position ``|Z|`` at 1 and 10 Hz, the tracking
    magnitude at each measured frequency); ``benchmark_force_bode.png``: the closed
    torque/force loops; ``benchmark_impedance.png``: zero-torque-reference impedance of the
    force/torque actuators beside the arm joints' holding-position impedance (``arm_frequency``:
    the output of :func:`arm_frequency_metrics`; without it the arm panels say "not run")."""
    import os
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    subjects = SUBJECTS if subjects is None else subjects
    arm_frequency = arm_frequency or {}
    names = []
    color = {r["key"]: f"C{i % 10}" for i, r in enumerate(rows)}
    force = [r for r in rows if subjects[r["key"]].arm_actuator is None]
    arm = [r for r in rows if subjects[r["key"]].arm_actuator is not None]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    _barh(axes[0, 0], [(_short(r["label"]), r.get("bandwidth_hz"), color[r["key"]], None)
                       for r in force], "bandwidth [Hz]",
          "Force/torque actuators: closed torque/force loop\n(own sensor, own controller, "
          "output locked)")
    _barh(axes[0, 1], [(_short(r["label"]), r.get("z_10hz_joint"), color[r["key"]], None)
                       for r in force], "|Z(10 Hz)| joint-equivalent [N m/rad]",
          "Force/torque actuators: impedance at 10 Hz,\nzero torque reference")
    other = ([(_short(r["label"]) + ": current loop", r.get("current_loop_bandwidth_hz"),
               color[r["key"]], "//") for r in force if r.get("current_loop_bandwidth_hz")]
             + [(_short(r["label"]) + ": position cascade", r.get("position_bandwidth_hz"),
                 color[r["key"]], None) for r in force if r.get("position_bandwidth_hz")])
    _barh(axes[0, 2], other, "bandwidth [Hz]",
          "Force/torque actuators: other loops (not torque)\nhatched: current loop, output "
          "locked; plain: position")
    amp = next((r.get("tracking_amplitude") for r in arm if r.get("tracking_amplitude")), None)
    zamp = next((r.get("impedance_amplitude") for r in arm if r.get("impedance_amplitude")),
                None)
    a_txt = f"A = {1e3 * amp:g} mrad" if amp else "not run"
    z_txt = f"{zamp:g} N m" if zamp else "not run"
    items = [(_short(r["label"]), r.get("position_bandwidth_hz"), color[r["key"]], None,
              _bound_of(r.get("missing", {}).get("position_loop"))) for r in arm]
    _barh(axes[1, 0], items, "bandwidth [Hz] (interval: between two measured points)",
          f"Arm joints (simulated): position loop, reference\nwith derivatives, {a_txt}, "
          "re 0 dB")
    ax = axes[1, 1]
    width = 0.38
    keys = ("z_1hz_position_control", "z_10hz_position_control")
    shown = [r for r in arm if any(r.get(k) for k in keys)]
    vals_all = [r[k] for r in shown for k in keys if r.get(k)]
    for j, (k, f_lab, h) in enumerate(((keys[0], "1 Hz", None), (keys[1], "10 Hz", "//"))):
        y = np.arange(len(shown)) + (j - 0.5) * width
        for yy, r in zip(y, shown):
            if r.get(k):
                ax.barh(yy, r[k], height=width, color=color[r["key"]], hatch=h,
                        edgecolor="k", linewidth=0.4)
    if shown:
        ax.set_yticks(np.arange(len(shown)), [_short(r["label"]) for r in shown], fontsize=7)
        ax.set_ylim(len(shown) - 0.5, -0.5)
    if vals_all:
        ax.set_xscale("log")
        ax.set_xlim(10 ** math.floor(math.log10(min(vals_all) / 2.0)),
                    10 ** math.ceil(math.log10(max(vals_all) * 2.0)))
        _log_axis(ax)
    else:
        ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")
    ax.set_xlabel("|Z| at the joint [N m/rad]", fontsize=8)
    ax.set_title(f"Arm joints (simulated): impedance holding position,\nexternal torque "
                 f"{z_txt}; plain 1 Hz, hatched 10 Hz", fontsize=8)
    ax.grid(True, which="both", axis="x", lw=0.3, alpha=0.5)
    ax = axes[1, 2]
    floor = -30.0
    for r in arm:
        t = arm_frequency.get(r["key"], {}).get("tracking")
        if t:
            db = np.asarray(t["mag_db"])
            coh = np.asarray(t["coherence"])
            ax.semilogx(t["f_hz"], np.maximum(db, floor), "-", color=color[r["key"]],
                        label=_short(r["label"]))
            for fk, v, c in zip(t["f_hz"], db, coh):
                ax.plot([fk], [max(v, floor)], "v" if v < floor else "o", color=color[r["key"]],
                        mfc=color[r["key"]] if c >= MIN_COHERENCE else "none", ms=6)
    ax.axhline(-3.0, color="k", lw=0.5, ls=":")
    ax.set_ylim(floor - 2.0, 3.0)
    ft = sorted({fk for r in arm for fk in arm_frequency.get(r["key"], {}).get(
        "tracking", {}).get("f_hz", [])})
    if ft:
        from matplotlib.ticker import NullFormatter
        ax.set_xticks(ft, [f"{fk:g}" for fk in ft])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlim(ft[0] / 1.3, ft[-1] * 1.3)
    ax.set_xlabel("frequency [Hz]", fontsize=8)
    ax.set_ylabel("|theta / theta_d| [dB]", fontsize=8)
    ax.set_title(f"Arm joints (simulated): position tracking, {a_txt}\n(open marker: coherence "
                 f"< {MIN_COHERENCE:g}; v: below {floor:g} dB)", fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    fig.suptitle("Cross-actuator benchmark: each panel one kind of loop (see the table)")
    fig.tight_layout()
    names.append("benchmark_bars.png")
    fig.savefig(os.path.join(out_dir, names[-1]), dpi=110)
    plt.close(fig)

    f = np.logspace(-1, 3.5, 400)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    fig2, (b1, b2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in force:
        s = subjects[r["key"]]
        i_col = color[r["key"]]
        if r.get("stable"):
            T = s.force_loop()
            with np.errstate(all="ignore"):
                dc = np.asarray(control.dcgain(T), dtype=float)
            if not np.all(np.isfinite(dc)):
                T = control.minreal(control.tf(T), verbose=False)
                dc = np.asarray(control.dcgain(T), dtype=float)
            db, ph = _fr_db(T, f)
            a1.semilogx(f, db - 20 * np.log10(abs(float(dc))), color=i_col, label=r["label"])
            a2.semilogx(f, ph, color=i_col)
        if s.impedance is not None and r.get("stable") is not False:
            r2 = (s.moment_arm ** 2 if (s.domain == "linear" and s.moment_arm) else
                  (1.0 if s.domain == "rotary" else None))
            if r2 is not None:
                zdb, _ = _fr_db(s.impedance(), f)
                b1.semilogx(f, zdb + 20 * np.log10(r2), color=i_col, label=r["label"])
    a1.set_ylabel("|F/F_ref| / DC [dB]")
    a1.axhline(-3, color="k", lw=0.5, ls=":")
    a1.legend(fontsize=7)
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    fig.suptitle("Closed torque/force loops, own sensor, output locked (normalised to DC)")
    fig.tight_layout()
    names.append("benchmark_force_bode.png")
    fig.savefig(os.path.join(out_dir, names[-1]), dpi=110)
    fz = []
    for r in arm:
        z = arm_frequency.get(r["key"], {}).get("impedance")
        if z:
            zdb = -np.asarray(z["mag_db"])
            b2.semilogx(z["f_hz"], zdb, ":", color=color[r["key"]], lw=0.8, label=r["label"])
            for fk, v, c in zip(z["f_hz"], zdb, z["coherence"]):
                b2.plot([fk], [v], "o", color=color[r["key"]], ms=6,
                        mfc=color[r["key"]] if c >= MIN_COHERENCE else "none")
            fz = sorted(set(fz) | set(z["f_hz"]))
    if fz:
        from matplotlib.ticker import NullFormatter
        b2.set_xticks(fz, [f"{fk:g}" for fk in fz])
        b2.xaxis.set_minor_formatter(NullFormatter())
    for ax in (b1, b2):
        ax.set_xlabel("frequency [Hz]")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    b1.set_ylabel("|Z| joint-equivalent [dB re 1 N m/rad]")
    b1.set_title("Force/torque actuators: zero torque reference (linearized)", fontsize=9)
    b1.legend(fontsize=6)
    b2.set_ylabel("|Z| at the joint [dB re 1 N m/rad]")
    b2.set_title(f"Arm joints: holding position, external torque {z_txt} (simulated;\n"
                 f"measured points, open: coherence < {MIN_COHERENCE:g})", fontsize=9)
    if b2.get_legend_handles_labels()[0]:
        b2.legend(fontsize=7)
    else:
        b2.text(0.5, 0.5, "not run", transform=b2.transAxes, ha="center")
    fig2.tight_layout()
    names.append("benchmark_impedance.png")
    fig2.savefig(os.path.join(out_dir, names[-1]), dpi=110)
    plt.close(fig)
    plt.close(fig2)
    return names


def iso_point(point: dict) -> float:
    """MIF [N] of one collision at ``point["speed"]`` m/s (top level: picklable)."""
    from analysis.arm_collision import simulate_arm_collision
    from diagrams.arm_safety import ARM_SAFETY
    p = ARM_SAFETY.replace(contact_speed=float(point["speed"]))
    cov = p.covering if point["covered"] else None
    return float(simulate_arm_collision(point["actuator"], head=point["head"], covering=cov,
                                        params=p, log=("angle", "desired", "contact_force"),
                                        **arm_run_options()).mif)


def iso_speed_check(actuator: str, out_path: str, head: str = "constrained",
                    covered: bool = False, speeds=(0.05, 0.1, 0.15, 0.25), executor=None,
                    known: dict | None = None) -> dict:
    """ISO/TS 15066's permissible speed against the speed at which the simulated MIF meets it.

    Simulates the arm-collision diagram at each contact speed (through :func:`analysis.sweep.sweep`),
    finds the speed ``v_sim`` where the MIF crosses the skull/forehead limit (130 N) by linear
    interpolation, and compares it with the two-body model's ``v_iso`` for the arm's effective
    mass I_r1 / L_1^2 (constrained head: mu = m_R; free head: with the 4.4 kg head; the covering's
    two-slope law included). ``gap = v_sim / v_iso - 1``; ``model_ratio`` is the simulated MIF over
    the model's force at each speed: above 1 the actuator's controller keeps pushing during the
    impact (energy the two-body model has not got), below 1 the arm's compliance or friction takes
    part of the energy.
    """
    from analysis import iso15066 as iso
    from analysis.sweep import sweep
    from analysis.arm_collision import ISO_HEAD_LIMIT
    from diagrams.arm_safety import ARM_SAFETY
    sp = [float(v) for v in speeds]
    if sorted(sp) != sp or len(sp) < 2 or sp[0] <= 0:
        raise ValueError(f"speeds = {speeds!r} must be >= 2 increasing values > 0 [m/s]")
    # ``known``: {speed: MIF} of runs already made with exactly these settings (the report's
    # arm metrics at the protocol's contact speed): not simulated again
    known = {float(v): m for v, m in (known or {}).items() if m is not None}
    grid = [dict(actuator=actuator, head=head, covered=bool(covered), speed=v) for v in sp
            if v not in known]
    done = dict(zip((g["speed"] for g in grid),
                    sweep(iso_point, grid, out_path, executor=executor, progress=False)))
    mifs = [known[v] if v in known else done[v] for v in sp]
    p = ARM_SAFETY
    m_r = arm_effective_mass(actuator)
    cov = (iso.Covering(p.covering.stiffness, p.covering.thickness, p.covering.min_thickness)
           if covered else None)
    model = [iso.assess_transient_contact("skull_forehead", m_r, speed=v, covering=cov,
                                          constrained=head == "constrained") for v in sp]
    v_iso = model[0].max_speed
    # a run whose arm never reaches the head (MIF 0: it lags the reference by more than the head
    # placement allows) says nothing about the force at that speed
    m = np.array([np.nan if (x is None or x <= 0) else x for x in mifs])
    v_sim = None
    above = np.nonzero(m >= ISO_HEAD_LIMIT)[0]
    note = ""
    if above.size and above[0] > 0 and np.isfinite(m[above[0] - 1]):
        i = above[0]
        v_sim = float(sp[i - 1] + (ISO_HEAD_LIMIT - m[i - 1]) * (sp[i] - sp[i - 1])
                      / (m[i] - m[i - 1]))
    elif not above.size and np.any(np.isfinite(m)):
        note = (f"the MIF stays under 130 N up to {sp[-1]:g} m/s: v_sim > {sp[-1]:g} m/s")
    else:
        note = ("no crossing of 130 N between two runs that hit the head (a run that never "
                "reaches the head has MIF 0 and is left out)")
    return dict(actuator=actuator, head=head, covered=bool(covered), speeds=sp, note=note,
                mif=[None if not np.isfinite(x) else float(x) for x in m],
                model_force=[a.force_at_speed for a in model],
                model_ratio=[None if not np.isfinite(x) else float(x / a.force_at_speed)
                             for x, a in zip(m, model)],
                effective_mass_kg=m_r, v_iso=v_iso, v_sim=v_sim,
                gap=None if v_sim is None else v_sim / v_iso - 1.0)


_ARM_COLUMNS = [("mif_constrained", "MIF constrained [N]"),
                ("mif_constrained_covered", "MIF constrained, covering [N]"),
                ("mif_unconstrained", "MIF free head [N]"),
                ("mif_unconstrained_covered", "MIF free head, covering [N]"),
                ("tracking_rmse_mrad", "Tracking RMSE [mrad]"),
                ("iso_force_constrained", "ISO model F, constrained [N]"),
                ("iso_ratio_constrained", "MIF / ISO model"),
                ("z_1hz_position_control", "\\|Z\\| 1 Hz, holding position [N m/rad]"),
                ("apparent_inertia_position_control", "Apparent inertia, holding position "
                 "[kg m^2]"),
                ("joint_inertia", "I_r1 [kg m^2]")]


def write_arm_table(arm_rows: dict, subjects=None) -> str:
    """The collision/tracking table (Markdown); ``*`` marks a MIF under the 130 N limit."""
    subjects = SUBJECTS if subjects is None else subjects
    lines = ["| Actuator | " + " | ".join(c[1] for c in _ARM_COLUMNS) + " |",
             "|---|" + "---|" * len(_ARM_COLUMNS)]
    for key, r in arm_rows.items():
        cells = []
        for c, _ in _ARM_COLUMNS:
            v = r.get(c)
            txt = "n/a" if v is None else f"{v:.3g}"
            if c.startswith("mif_") and r.get("under_limit_" + c[4:]):
                txt += " *"
            cells.append(txt)
        lines.append(f"| {subjects[key].label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_task(keys=None) -> list:
    """:func:`task_metrics` of the subjects ``keys`` (default: all registered)."""
    return [task_metrics(s) for s in _selected(keys)]


_TASK_COLUMNS = [("task_amplitude", "Amplitude (native)", "{:.4g}"),
                 ("task_rmse_pct", "RMSE [%]", "{:.3g}"),
                 ("task_rmse_linear_pct", "RMSE, linear model [%]", "{:.3g}"),
                 ("task_rmse_joint", "RMSE joint [N m]", "{:.3g}"),
                 ("task_peak_power_w", "Peak power [W]", "{:.3g}"),
                 ("task_rms_power_w", "RMS power [W]", "{:.3g}"),
                 ("task_energy_per_cycle_j", "Energy/cycle [J]", "{:.3g}"),
                 ("power_kind", "Power measured", "{}")]


def write_task_table(task_rows) -> str:
    """The shared-task table (Markdown), with the amplitude basis and notes below it."""
    lines = ["| Actuator | " + " | ".join(c[1] for c in _TASK_COLUMNS) + " |",
             "|---|" + "---|" * len(_TASK_COLUMNS)]
    for r in task_rows:
        lines.append(f"| {r['label']} | "
                     + " | ".join(_cell(r.get(k), f) for k, _, f in _TASK_COLUMNS) + " |")
    notes = [f"- {r['label']}: amplitude = {r['task_basis']}" for r in task_rows
             if r.get("task_basis")]
    notes += [f"- {r['label']}: {n}" for r in task_rows for n in r.get("notes", [])]
    return "\n".join(lines + ([""] + notes if notes else []))


#: Grids of the report's design exploration (analysis.design): the arm SEA's K_s1 [N m/rad], the
#: covering thickness [m] x stiffness [N/m] for the CEA and the SEA, without reaction and with WTA
#: after the paper's 25 ms delay.
DESIGN_GRIDS = dict(sea_stiffness=(5e3, 1e4, 2e4, 4e4, 8e4),
                    covering_thickness=(0.005, 0.01, 0.02, 0.03),
                    covering_stiffness=(2.5e3, 7.5e3, 15e3, 25e3, 50e3),
                    covering_actuators=("cea", "sea"), reactions=(("none", 0.0), ("wta", 0.025)))


#: Contact speeds [m/s] of the report's ISO/TS 15066 permissible-speed check.
ISO_SPEEDS = (0.05, 0.1, 0.15, 0.25)

#: Arm actuators of the report's ISO/TS 15066 permissible-speed check.
ISO_ACTUATORS = ("cea", "sea", "pa", "hpea")

#: ``DRAKE_ACTUATORS_FAST=1`` (set by the test command): :func:`report_section` produces every
#: table, figure and text of the section on fewer points -- the arm metrics without the covering
#: (constrained and free head; the covering columns n/a), the ISO check for the CEA and the PA
#: at two speeds (the highest kept: a MIF under 130 N is still stated up to 0.25 m/s) and the
#: design exploration on 2 spring stiffnesses (the paper's among them) and one thickness x 3
#: stiffnesses of covering per actuator and reaction. Without it (the report)
#: :data:`ISO_ACTUATORS`, :data:`ISO_SPEEDS` and :data:`DESIGN_GRIDS` are used.
FAST = bool(os.environ.get("DRAKE_ACTUATORS_FAST"))
FAST_PROTOCOL = dict(arm_cases=(("constrained", False), ("unconstrained", False)),
                     iso_actuators=("cea", "pa"), iso_speeds=(0.1, 0.25),
                     design_grids=dict(DESIGN_GRIDS, sea_stiffness=(1e4, 2e4),
                                       covering_thickness=(0.01,),
                                       covering_stiffness=(2.5e3, 15e3, 50e3)),
                     arm_excitation=dict(tracking_f_hz=(2.0, 8.0), impedance_f_hz=(10.0, 20.0)))


def _design_section(out_dir, grids=None):
    import os

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analysis import design
    g = DESIGN_GRIDS if grids is None else grids
    sea = design.arm_sea_tradeoff(g["sea_stiffness"], os.path.join(out_dir, "design_sea.jsonl"))
    lines = ["| K_s1 [kN m/rad] | MIF [N] | MIF, 1 cm covering [N] | tracking RMSE [mrad] |",
             "|---|---|---|---|"]
    for r in sea:
        mark = " (paper)" if r["stiffness"] == design.ARM_SEA_STIFFNESS else ""
        lines.append(f"| {r['stiffness'] / 1e3:g}{mark} | " + " | ".join(
            _cell(r[k], "{:.0f}") for k in ("mif", "mif_covered", "tracking_rmse_mrad")) + " |")
    results = []
    for a in g["covering_actuators"]:
        for reaction, drd in g["reactions"]:
            results.append(design.covering_tradeoff(
                a, g["covering_thickness"], g["covering_stiffness"],
                os.path.join(out_dir, f"design_covering_{a}_{reaction}.jsonl"),
                reaction=reaction, drd=drd or 0.025))
    opt = ["| Actuator | Reaction | Thickness [mm] | K of least MIF [kN/m] | MIF [N] | ISO model "
           "optimum K [kN/m] | ISO model F [N] |", "|---|---|---|---|---|---|---|"]
    for r in results:
        for o in design.covering_optimum(r):
            edge = "" if o["interior"] else " (grid edge)"
            opt.append(f"| {r['actuator'].upper()} | "
                       + ("none" if r["reaction"] == "none" else
                          f"{r['reaction'].upper()} {1e3 * r['drd']:g} ms")
                       + f" | {1e3 * o['thickness']:g} | "
                       + _cell(None if o["stiffness"] is None else o["stiffness"] / 1e3, "{:g}")
                       + edge + " | " + _cell(o["mif"], "{:.0f}") + " | "
                       + _cell(o.get("iso_stiffness", 0) / 1e3, "{:g}") + " | "
                       + _cell(o.get("iso_force"), "{:.0f}") + " |")
    fig = design.plot_covering_tradeoff(results)
    name = "design_covering.png"
    fig.savefig(os.path.join(out_dir, name), dpi=100)
    plt.close(fig)
    text = ("### Design exploration on the arm-safety task (constrained head, 0.25 m/s)\n\n"
            "**Arm SEA spring K_s1** (`analysis.design.arm_sea_tradeoff`; the gains of eqs. "
            "48-53 follow K_s1). Above sqrt(K_s1 / (J_1 R^2)) = w_in the torque gain K_tau_p1 "
            "turns negative (the loop softens the spring; already so at the paper's 20 kN m/rad, "
            "see the arm-safety section): a stiffer spring lowers the MIF but tracks worse, "
            "until the arm lags so far that it never reaches the head (MIF 0).\n\n"
            + "\n".join(lines)
            + "\n\n**Covering thickness x stiffness** (`analysis.design.covering_tradeoff`; "
            f"d_min = {design.COVERING_MIN_RATIO:g} d, assumed). For each thickness the swept "
            "stiffness of least MIF, beside the ISO/TS 15066 two-body model's optimum for the "
            "same covering and speed. The model, which has no controller, prefers softer and "
            "softer foam as the sheet thickens; the simulation does not go below the force the "
            "position controller pushes with (a soft sheet is crushed to d_min by the push), so "
            "its optimum stays stiffer and its MIF higher, and a thicker sheet stops helping "
            "once it no longer bottoms out. With the WTA reaction 25 ms after first contact the "
            "push is withdrawn while the foam is still compressing: a soft, thick sheet then "
            "keeps the MIF far below 130 N and below the model (which transfers the whole "
            "kinetic energy), and the least MIF sits at the softest swept foam.\n\n"
            + "\n".join(opt))
    return text, [name]


def report_section(out_dir, fast=None) -> dict:
    """The benchmark's section of the reproduction report: table, definitions, figures.

    ``fast`` (default: :data:`FAST`, i.e. ``DRAKE_ACTUATORS_FAST=1``) runs the ISO check and the
    design exploration on :data:`FAST_PROTOCOL`'s reduced grids."""
    import os
    fast = FAST if fast is None else fast
    iso_speeds = FAST_PROTOCOL["iso_speeds"] if fast else ISO_SPEEDS
    iso_actuators = FAST_PROTOCOL["iso_actuators"] if fast else ISO_ACTUATORS
    rows = run_benchmark()
    arm_freq = arm_frequency_metrics(
        list(SUBJECTS.values()), os.path.join(out_dir, "benchmark_arm_frequency.jsonl"),
        protocol=FAST_PROTOCOL["arm_excitation"] if fast else None)
    merge_arm_frequency(rows, arm_freq)
    table = write_table(rows, os.path.join(out_dir, "benchmark.md"),
                        os.path.join(out_dir, "benchmark.json"))
    figs = benchmark_figures(rows, out_dir, arm_frequency=arm_freq)
    from analysis._benchmark_subjects import ARM_EXCITATION
    xa = dict(ARM_EXCITATION, **(FAST_PROTOCOL["arm_excitation"] if fast else {}))
    arm_freq_text = (
        "### Arm joints: simulated frequency response (stepped sines)\n\n"
        "The arm joints' 1 kHz sampled controllers cannot be linearized with the continuous "
        "plant: `analysis.excitation.simulated_frequency_response` simulates the joint, its "
        "actuator, controller and encoder (`analysis._benchmark_subjects.build_arm_joint_test`, "
        "no head) once per frequency from rest at theta_0 = 1.257 rad, discards "
        f"{xa['settle_time']:g} s, and fits {xa['periods']} whole periods of the joint angle by "
        "least squares at the excitation frequency; gamma^2 is the fraction of the angle's "
        "variation that the fitted sinusoid explains (1: linear; less: friction, saturation or "
        "a limit cycle, whose fundamental the table then gives). **Tracking**: the reference "
        f"theta_0 + A sin(w t) with its exact derivatives, A = {1e3 * xa['tracking_amplitude']:g} "
        "mrad; |theta/theta_d| and its phase. **Holding position**: the reference held, an "
        f"external torque of {xa['impedance_amplitude']:g} N m amplitude on the joint "
        f"({xa['impedance_amplitude'] / 0.85:.0f} N at the end effector); |Z| = "
        "|tau_ext/theta|. Small amplitudes, so that friction and saturation show as what they "
        "are: a different amplitude gives a different response.\n\n"
        + write_arm_frequency_table(arm_freq))
    task_rows = run_task()
    with open(os.path.join(out_dir, "benchmark_task.json"), "w") as f:
        json.dump(dict(task=TASK, definitions=TASK_METRIC_DEFINITIONS, rows=task_rows), f,
                  indent=1, default=float)
    with open(os.path.join(out_dir, "benchmark_task.md"), "w") as f:
        f.write(write_task_table(task_rows) + "\n")
    task_text = (
        "### Shared torque task (output locked)\n\n"
        f"Every force-controlled subject tracks the same pulse (period {TASK['period']:g} s: "
        f"quintic rise in {TASK['rise']:g} s, hold {TASK['hold']:g} s, quintic fall), scaled to "
        f"{100 * TASK['fraction']:.0f} % of its stated peak force; metrics over the last of "
        f"{TASK['cycles']} periods, input power as each model measures it. The linear column "
        "drives the linearized force loop with the same reference (an independent check of the "
        "simulation where the loop is nearly linear). Output locked: the energy per cycle is "
        "what the actuator dissipates (the energy balance input = losses + stored-energy change "
        "holds to "
        + ", ".join(f"{abs(r['task_energy_balance_residual_j']):.1e} J ({r['label'].split(' (')[0]})"
                    for r in task_rows if r.get("task_energy_balance_residual_j") is not None)
        + ").\n\n" + write_task_table(task_rows))
    arm_rows = arm_metrics(list(SUBJECTS.values()), os.path.join(out_dir, "benchmark_arm.jsonl"),
                           cases=FAST_PROTOCOL["arm_cases"] if fast else ARM_CASES)
    # what a person pushing the arm feels, beside the collision metrics (the arm frequency
    # test's holding-position impedance; I_r1 = m_R L_1^2 for comparison)
    from diagrams.arm_safety import ARM_SAFETY as _p
    for key, r in arm_rows.items():
        a = arm_freq.get(key, {})
        r["z_1hz_position_control"] = a.get("z_1hz_position_control")
        r["apparent_inertia_position_control"] = a.get("apparent_inertia_position_control")
        if r.get("effective_mass_kg") is not None:
            r["joint_inertia"] = r["effective_mass_kg"] * _p.length ** 2
    arm_table = write_arm_table(arm_rows)
    defs = "\n".join(f"- `{k}`: {v}" for k, v in METRIC_DEFINITIONS.items())
    from analysis._benchmark_subjects import COMMON_MOMENT_ARM
    intro = ("Every actuator on the same test, computed by the same code (`analysis.benchmark`). "
             "Native units are kept; linear actuators get joint-equivalent values at the common "
             f"moment arm r = {COMMON_MOMENT_ARM * 1e3:.0f} mm (PREHydrA's average knee arm). "
             "Each frequency column measures one kind of loop, named in its header and defined "
             "below; a subject without a loop of that kind says so in the cell: `none` (no such "
             "loop), `unstable` (a loop, unstable), `< f`, `f1-f2`, `> f` (a crossing below, "
             "between or above the measured frequencies), with the reason under the table; "
             "`n/a`: the metric does not apply (e.g. |Z| not inertia-dominated in the band, see "
             "the notes) or the data "
             "to compute it are not stated. "
             "The CPEA has no joint torque sensor: its torque mode is the drive's current loop, "
             "open loop through the gear, in its own column beside (not among) the torque "
             "loops. The arm joints' columns are simulated (stepped sines), the others "
             "linearized."
             + (" (DRAKE_ACTUATORS_FAST=1: the arm metrics, the ISO check and the design "
                "exploration on reduced grids, `analysis.benchmark.FAST_PROTOCOL`.)" if fast else ""))
    arm_defs = "\n".join(f"- `{k}`: {v}" for k, v in ARM_METRIC_DEFINITIONS.items())
    iso_cases = (("constrained", False), ("constrained", True), ("unconstrained", False))
    # the arm metrics above already ran every case at the protocol's contact speed
    from diagrams.arm_safety import ARM_SAFETY as _arm
    arm_key = {s.arm_actuator: k for k, s in SUBJECTS.items() if s.arm_actuator is not None}
    checks = [iso_speed_check(a, os.path.join(out_dir,
                                              f"benchmark_iso_{a}_{_case_key(h, c)}.jsonl"),
                              head=h, covered=c, speeds=iso_speeds,
                              known={_arm.contact_speed: arm_rows.get(arm_key.get(a), {}).get(
                                  f"mif_{_case_key(h, c)}")})
              for h, c in iso_cases for a in iso_actuators]
    iso_lines = ["| Actuator | Head | Covering | v_iso [m/s] | v_sim [m/s] | gap | MIF / model "
                 f"force at {iso_speeds[0]:g} ... {iso_speeds[-1]:g} m/s |",
                 "|---|---|---|---|---|---|---|"]
    for c in checks:
        ratios = ", ".join("n/a" if x is None else f"{x:.2f}" for x in c["model_ratio"])
        iso_lines.append(f"| {c['actuator'].upper()} | {c['head']} | "
                         f"{'1 cm' if c['covered'] else 'none'} | {c['v_iso']:.3f} | "
                         + (("> " + f"{c['speeds'][-1]:g}" if "stays under" in c["note"]
                             else "n/a") if c["v_sim"] is None else f"{c['v_sim']:.3f}") + " | "
                         + ("n/a" if c["gap"] is None else f"{100 * c['gap']:+.0f} %")
                         + f" | {ratios} |")
    iso_text = ("### ISO/TS 15066 permissible speed against the simulations\n\n"
                "v_iso = F_max / sqrt(mu k) for the arm's effective mass I_r1 / L_1^2 "
                "(`analysis.iso15066`; free head: mu with the 4.4 kg head; covering: the two-slope "
                "energy law of the 1 cm, 15 kN/m foam); v_sim = the contact speed at which the "
                "simulated MIF reaches 130 N (interpolated over "
                + ", ".join(f"{v:g}" for v in iso_speeds) + " m/s; "
                f"`> {iso_speeds[-1]:g}`: the MIF is under 130 N at every speed; `n/a`: the "
                "lowest speed whose "
                "run reaches the head -- the SEA lags too far at 0.05 m/s -- already exceeds "
                "130 N). The gap is the actuator pushing during the "
                "impact: the simulated MIF is above the two-body model's force by a margin that "
                "matters most at low speed (the ratios), so the standard's relation "
                "over-estimates the permissible speed of a position-controlled arm, least for the "
                "compliant pneumatic ones; with the covering, a ratio below 1 is the foam and the "
                "arm's own compliance taking energy the model gives to the head. On the free head "
                "the gap is largest: the model lets the 4.4 kg head recoil (mu < m_R), while in "
                "the simulation the neck is stiff on the impact's time scale and the MIF at 0.25 "
                "m/s is within 1 % of the constrained one (the table above).\n\n"
                + "\n".join(iso_lines))
    design_text, design_figs = _design_section(
        out_dir, FAST_PROTOCOL["design_grids"] if fast else None)
    task_defs = "\n".join(f"- `{k}`: {v}" for k, v in TASK_METRIC_DEFINITIONS.items())
    sections = [table, "Definitions:", defs] + [f"![{n}]({n})" for n in figs] + [
        arm_freq_text, task_text, task_defs] + [
        "### Collision and tracking on the arm-safety task (joint 1 at 0.25 m/s into a head; "
        "`*`: under the 130 N limit)", arm_table, arm_defs, iso_text, design_text] + [
        f"![{n}]({n})" for n in design_figs]
    return dict(title="Cross-actuator benchmark", intro=intro, sections=sections,
                json=dict(rows=rows, task=task_rows, arm=arm_rows, iso_speed=checks,
                          arm_frequency=arm_freq, figures=figs + design_figs))
