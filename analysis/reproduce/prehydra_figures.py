"""Figures of the PREHydrA report section ("Design, Control and Evaluation of the Electro-Hydrostatic
Actuator, PREHydrA, for Gait Restoration Exoskeleton Technology", Figs. 3, 8-10, 14-16): drawing
only, from the computations of an :class:`analysis.workspaces.prehydra.Workspace` (the claims and
comparisons are in :mod:`analysis.reproduce.prehydra`)."""

from __future__ import annotations

import os

import numpy as np

from analysis import frequency as fr
from diagrams.cases.prehydra import (KNEE_SWING_RETURN_FORCE_REQUIREMENT, PREHYDRA_RETURN_ELEMENT,
                                     PROTOCOL, STATED, prehydra_design_arm)
from drake_actuators.control.lead_lag import skewed_sine
from drake_actuators.mechanical.return_spring import return_force

#: The linearization angle as the titles quote it ("-16 deg").
_ANGLE = f"{np.degrees(PROTOCOL['design_angle']):.0f} deg"


def draw_figures(ws, out_dir, fast=False) -> list:
    """Draw the figures into ``out_dir``; returns their file names."""
    from matplotlib.figure import Figure
    figs = []

    def save(fig, name):
        fig.savefig(os.path.join(out_dir, name), dpi=110, bbox_inches="tight")
        figs.append(name)

    # Fig. 3
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot(1, 1, 1)
    x = np.linspace(0, 0.15, 300)
    ax.plot(1000 * x, return_force(PREHYDRA_RETURN_ELEMENT, x), label="return element (ours)")
    ax.axhline(KNEE_SWING_RETURN_FORCE_REQUIREMENT, color="k", ls=":",
               label=f"{KNEE_SWING_RETURN_FORCE_REQUIREMENT:g} N knee swing (paper)")
    ax.set(xlabel="actuator extension x [mm]", ylabel="return force [N]",
           title="Fig. 3: return force over the stroke")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, "prehydra_fig3_return_force.png")

    # Fig. 8 / 10
    f = np.logspace(-1, 2.5, 800)
    fig = Figure(figsize=(7, 6))
    a1, a2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=None)
    for r0 in PROTOCOL["moment_arms"]:
        d = fr.frequency_response(ws.plant(r0), f)
        a1.semilogx(f, d.mag_db, label=f"r = {r0 * 1000:.0f} mm")
        a2.semilogx(f, d.phase_deg)
    f_pub = STATED["prehydra_fig8_antiresonance"]
    a1.axvline(f_pub, color="k", ls=":", label=f"paper: anti-resonance {f_pub:g} Hz")
    a1.set(ylabel="|F_out/u_v| [dB re 1 N s/m]", title="Fig. 8: force plant u_v -> F_out")
    a2.set(xlabel="frequency [Hz]", ylabel="phase [deg]")
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    a1.legend(fontsize="small", ncol=2)
    save(fig, "prehydra_fig8_force_plant.png")

    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot(1, 1, 1)
    r0 = prehydra_design_arm()
    for load, lab in (("pendulum", "dynamic load (pendulum)"), ("fixed", "fixed load")):
        ax.semilogx(f, fr.frequency_response(ws.plant(r0, load), f).mag_db, label=lab)
    f_pub = STATED["prehydra_fig10_fixed_load_band"]
    ax.axvline(f_pub, color="k", ls=":", label=f"paper: differ up to ~{f_pub:g} Hz")
    ax.set(xlabel="frequency [Hz]", ylabel="|F_out/u_v| [dB re 1 N s/m]",
           title=f"Fig. 10: force plant at {_ANGLE} (r = {r0 * 1000:.0f} mm)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    save(fig, "prehydra_fig10_fixed_load.png")

    # Fig. 9
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot(1, 1, 1)
    for r0 in PROTOCOL["moment_arms"]:
        ax.semilogx(f, fr.frequency_response(ws.closed_force(r0), f).mag_db, label=f"r = {r0 * 1000:.0f} mm")
    ax.set(xlabel="frequency [Hz]", ylabel="|theta_p/F_ref| [dB re 1 rad/N]",
           title="Fig. 9: motion plant (force loop closed)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small", ncol=2)
    save(fig, "prehydra_fig9_motion_plant.png")

    # Fig. 15
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot(1, 1, 1)
    fz = np.logspace(-1, 1.2, 300)
    for r0 in (PROTOCOL["moment_arms"][0], PROTOCOL["moment_arms"][-1]):
        ax.loglog(fz, np.abs(fr.frequency_response(ws.impedance(r0), fz).complex),
                  label=f"model, r = {r0 * 1000:.0f} mm")
    for fh in PROTOCOL["excitation_frequencies"]:
        ax.loglog([fh], [ws.simulated_impedance(fh)], "ko")
    ax.plot([], [], "ko", label="simulated (pi/2) MAE / amplitude")
    ax.set(xlabel="frequency [Hz]", ylabel="|F_out/theta_p| [N/rad]",
           title="Fig. 15: output impedance band (force loop closed)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    save(fig, "prehydra_fig15_impedance.png")

    # Fig. 14
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot(1, 1, 1)
    fs = PROTOCOL["excitation_frequencies"]
    ax.plot(fs, [ws.tracking_run(x)["mae"] for x in fs], "o-",
            label=f"ours, {PROTOCOL['excitation_range']} rad p-p")
    f_mae, mae_pub = fs[-1], STATED["prehydra_fig14_mae_5p5hz"]
    ax.plot([f_mae], [mae_pub], "k*", ms=12, label=f"paper: {mae_pub:g} N at {f_mae:g} Hz")
    ax.set(xlabel="excitation frequency [Hz]", ylabel="force MAE [N]",
           title="Fig. 14: zero-force tracking error")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, "prehydra_fig14_mae.png")

    # Fig. 16
    steps = PROTOCOL["step_times"] if not fast else PROTOCOL["fast_step_times"]
    fig = Figure(figsize=(8, 9))
    axs = [fig.add_subplot(4, 1, i + 1) for i in range(4)]
    for ts in steps:
        run = ws.motion_run(ts)
        r = run["result"]
        t = r.time - PROTOCOL["motion_pre"]
        axs[0].plot(t, np.degrees(r["pendulum_angle"]), label=f"t_step = {ts:g} s")
        axs[0].plot(t, np.degrees(skewed_sine(t, ts, run["q_rest"], PROTOCOL["theta_f"])), "k:", lw=0.7)
        axs[1].plot(t, r["output_velocity"])
        axs[2].plot(t, r["input_velocity"])
        axs[3].plot(t, r["output_pressure"] / 1e5)
    axs[0].set(ylabel="theta_p [deg]", title="Fig. 16: motion tracking (dotted: references)")
    axs[1].set(ylabel="v_out [m/s]")
    axs[2].set(ylabel="v_in [m/s]")
    axs[3].set(ylabel="p_out abs [bar]", xlabel="time from step start [s]")
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].legend(fontsize="small")
    save(fig, "prehydra_fig16_motion.png")
    return figs
