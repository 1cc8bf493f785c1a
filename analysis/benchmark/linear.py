"""Linear metrics of a benchmark subject, from its linearized models on the common test.

:func:`linear_metrics` (definitions in :data:`METRIC_DEFINITIONS`): closed-loop bandwidth and the
phase lag there, phase margin, the largest resonance, ``|Z|`` at 1 Hz and 10 Hz, the apparent
inertia in zero-force mode (a fit of ``|Z| = m w^2`` over the subject's stated band), their
joint-equivalent values at a stated moment arm, and power density and dynamic range where the
subject states the data (else ``None``: "n/a", never a guess).
"""

from __future__ import annotations

import math

import control
import numpy as np

from analysis.benchmark.registry import Subject
from analysis.frequency import (apparent_inertia, bandwidth, frequency_response, margins,
                                minimal_poles, phase_at, resonances)

__all__ = ["METRIC_DEFINITIONS", "INERTIA_SLOPE_TOLERANCE", "linear_metrics", "stability"]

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

#: ``|log-slope - 2|`` of ``|Z|`` over the zero-force band below which the band is
#: inertia-dominated.
INERTIA_SLOPE_TOLERANCE = 0.15


def stability(sys) -> tuple[bool, float]:
    """(stable, largest real part of the minimal realization's poles [1/s])."""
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
        stable, worst = stability(T)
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
        ok, worst = stability(C)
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
