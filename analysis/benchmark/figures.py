"""The benchmark's figures: subjects grouped by what they are (force/torque actuators; arm joints),
log axes with units, only measured values drawn (:func:`benchmark_figures`)."""

from __future__ import annotations

import math
import os

import control
import numpy as np
from matplotlib.ticker import LogLocator, NullFormatter

from analysis.benchmark.arm import MIN_COHERENCE
from analysis.benchmark.registry import SUBJECTS
from analysis.frequency import frequency_response

__all__ = ["benchmark_figures"]


def _not_run(ax):
    """An arm panel without data (the arm runs were not made) says so."""
    ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center")


def _legend_or_not_run(ax):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    else:
        _not_run(ax)

def _fr_db(sys, f):
    d = frequency_response(sys, f)
    return 20 * np.log10(np.maximum(d.mag, 1e-300)), d.phase_deg


def _short(label):
    return label.split(" (")[0]


def _log_axis(ax, axis="x"):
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
        _not_run(ax)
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
    the output of :func:`analysis.benchmark.arm.arm_frequency_metrics`; without it the arm
    panels say "not run")."""
    # pyplot on the Agg backend when a figure is drawn, not when the module is imported: a
    # notebook that imports the benchmark keeps its own backend until it draws these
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
        _not_run(ax)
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
        ax.set_xticks(ft, [f"{fk:g}" for fk in ft])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlim(ft[0] / 1.3, ft[-1] * 1.3)
    ax.set_xlabel("frequency [Hz]", fontsize=8)
    ax.set_ylabel("|theta / theta_d| [dB]", fontsize=8)
    ax.set_title(f"Arm joints (simulated): position tracking, {a_txt}\n(open marker: coherence "
                 f"< {MIN_COHERENCE:g}; v: below {floor:g} dB)", fontsize=8)
    _legend_or_not_run(ax)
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
    _legend_or_not_run(b2)
    fig2.tight_layout()
    names.append("benchmark_impedance.png")
    fig2.savefig(os.path.join(out_dir, names[-1]), dpi=110)
    plt.close(fig)
    plt.close(fig2)
    return names
