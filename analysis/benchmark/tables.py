"""The benchmark's tables (Markdown): the linear and simulated frequency metrics
(:func:`write_table`, also JSON), the arm joints' measured points
(:func:`write_arm_frequency_table`), the collision and tracking metrics (:func:`write_arm_table`)
and the shared task (:func:`write_task_table`)."""

from __future__ import annotations

import json
import math

from analysis.benchmark.arm import MIN_COHERENCE
from analysis.benchmark.linear import METRIC_DEFINITIONS
from analysis.benchmark.registry import COLUMN_KINDS, KIND_NAMES, SUBJECTS

__all__ = ["format_cell", "write_table", "write_arm_frequency_table", "write_arm_table",
           "write_task_table"]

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


def format_cell(v, fmt):
    """``fmt`` of ``v``, or ``n/a`` for None or a non-finite float."""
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
                     + " | ".join(format_cell(r.get(k), f) for k, _, f in _TASK_COLUMNS) + " |")
    notes = [f"- {r['label']}: amplitude = {r['task_basis']}" for r in task_rows
             if r.get("task_basis")]
    notes += [f"- {r['label']}: {n}" for r in task_rows for n in r.get("notes", [])]
    return "\n".join(lines + ([""] + notes if notes else []))
