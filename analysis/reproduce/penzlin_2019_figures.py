"""Figures of the Penzlin et al. (2019) report (:mod:`analysis.reproduce.penzlin_2019`): the
Fig. 12 step, the Table 5 RMSE per iteration, Figs. 13-15 and the Bode plot of the cascade's
loops, drawn from the report's :class:`~analysis.reproduce.penzlin_2019.Workspace` (computations
there, drawing here, as :mod:`analysis.frequency` / :mod:`analysis.plots`).

Paper: Penzlin, Fincan, Li, Ji, Leonhardt, Ngo, "Design and Analysis of a Clutched Parallel
Elastic Actuator", Actuators (2019).
"""

from __future__ import annotations

import os

import numpy as np

from analysis.reproduce.registry import published
from diagrams.cases import penzlin_2019 as case

__all__ = ["draw_figures"]

_P = case.PENZLIN_2019_CPEA


def draw_figures(ws, out_dir, powers) -> list:
    """Draw the report's figures of ``ws`` into ``out_dir``; ``powers``: the logged power
    signals of Fig. 14 (electrical, motor mechanical, joint). Returns the file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    figs = []

    def save(fig, name):
        fig.savefig(os.path.join(out_dir, name), dpi=110, bbox_inches="tight")
        plt.close(fig)
        figs.append(name)

    # Fig. 12 step
    s = ws.step()
    r = s["result"]
    fig, ax = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    ax[0].plot(r.time, np.degrees(r["angle"]), label="load angle (ours)")
    t_pub = published("fig12_settling_time")
    ax[0].axhline(case.PROTOCOL["step_deg"], color="k", ls=":",
                  label=f"set point {case.PROTOCOL['step_deg']:g} deg")
    ax[0].axvline(t_pub, color="r", ls="--", label=f"paper: set point reached ~{t_pub:g} s")
    ax[0].axvline(s["info"]["SettlingTime"], color="C0", ls="--", label="ours: 2 % settling")
    ax[0].set_ylabel("angle [deg]")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"Fig. 12: {case.PROTOCOL['step_deg']:g} deg step without spring (rigid), cascade at "
                    f"{1e-3 / _P.sample_period:g} kHz")
    ax[1].plot(r.time, r["motor_current"], label="motor current")
    ax[1].plot(r.time, r["current_command"], "--", label="current command")
    i_max = published("fig12_current_limit")
    ax[1].axhline(i_max, color="r", ls=":", label=f"{i_max:g} A limit")
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("current [A]")
    ax[1].legend(fontsize=8)
    save(fig, "penzlin_fig12_step.png")

    # Table 5 RMSE per iteration
    n = ws.cycles
    g, e = ws.gait("rigid"), ws.gait("engaged")
    it = np.arange(1, n + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(np.arange(1, 8), case.TABLE5, "ko-", label="paper, Table 5")
    ax.semilogy(it, [c["rmse_deg"] for c in g["cycles"]], "s-", label="ours, rigid")
    ax.semilogy(it, [c["rmse_deg"] for c in e["cycles"]], "^--", label="ours, with spring")
    ax.set_xlabel("iteration (gait cycle)")
    ax.set_ylabel("RMSE [deg]")
    ax.set_title("Table 5: ILC RMSE per iteration")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    save(fig, "penzlin_table5_rmse.png")

    # Fig. 13 angle + current (last cycle and all)
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(g["time"], np.degrees(g["reference"]), "k:", label="reference (Table 4)")
    ax[0].plot(g["time"], np.degrees(g["signals"]["angle"]), label="rigid")
    ax[0].plot(e["time"], np.degrees(e["signals"]["angle"]), "--",
               label=f"spring {_P.spring.stiffness:g} N m/rad, "
                     f"{np.degrees(_P.spring.fixed_equilibrium):.0f} deg")
    ax[0].set_ylabel("load angle [deg]")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Fig. 13: hip trajectory with ILC, all cycles")
    ax[1].plot(g["time"], g["signals"]["motor_current"], label="rigid")
    ax[1].plot(e["time"], e["signals"]["motor_current"], "--", label="with spring")
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("motor current [A]")
    ax[1].legend(fontsize=8)
    save(fig, "penzlin_fig13_angle_current.png")

    # Fig. 14 powers, evaluation cycle
    j = min(case.PROTOCOL["evaluation_cycle"], n)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for a, p, lab in zip(ax, powers, ("electrical input v i [W]", "motor mechanical C i w_m [W]",
                                      "joint tau_out w_l [W]")):
        for res, name, ls in ((g, "rigid", "-"), (e, "with spring", "--")):
            k = (res["time"] >= (j - 1) * case.T_GAIT) & (res["time"] < j * case.T_GAIT)
            a.plot(res["time"][k] - (j - 1) * case.T_GAIT, res["signals"][p][k], ls, label=name)
        a.set_ylabel(lab)
        a.legend(fontsize=8)
    ax[0].set_title(f"Fig. 14: power in gait cycle {j} (paper: peak "
                    f"{published('fig14_peak_power_rigid'):g} -> "
                    f"{published('fig14_peak_power_spring'):g} W, electrical)")
    ax[-1].set_xlabel("time in cycle [s]")
    save(fig, "penzlin_fig14_power.png")

    # Fig. 15 characteristic values
    keys = [(name, f, tuple(published(f"{cid}_{tag}") for tag in ("rigid", "spring")))
            for name, f, cid in (
                ("peak current", lambda c: c["peak_current"], "fig13_peak_current"),
                ("peak power", lambda c: c["electrical_power"]["peak"], "fig14_peak_power"),
                ("RMS power", lambda c: c["electrical_power"]["rms"], "fig14_rms_power"),
                ("energy/cycle", lambda c: c["electrical_power"]["energy"], "fig15_energy"))]
    red_ours = [100 * (f(ws.eval_cycle("rigid")) - f(ws.eval_cycle("engaged")))
                / f(ws.eval_cycle("rigid")) for _, f, _ in keys]
    red_pap = [100 * (a - b) / a for _, _, (a, b) in keys]
    fig, ax = plt.subplots(figsize=(7, 4))
    x = np.arange(len(keys))
    ax.bar(x - 0.2, red_pap, 0.4, label="paper")
    ax.bar(x + 0.2, red_ours, 0.4, label="ours (electrical)")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, [k[0] for k in keys])
    ax.set_ylabel("reduction by the spring [%]")
    ax.set_title("Fig. 15: reduction of the characteristic values")
    ax.legend()
    save(fig, "penzlin_fig15_reduction.png")

    # Bode of the loops
    import control
    L = ws.loops()
    f = np.logspace(-1, 3, 400)
    w = 2 * np.pi * f
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for c, ls in (("rigid", "-"), ("engaged", "--")):
        for key, lab in (("speed_loop", "speed open loop"), ("position_loop", "position open loop")):
            resp = control.frequency_response(L[c][key], w)
            mag, ph = np.abs(resp.complex).ravel(), np.unwrap(np.angle(resp.complex).ravel())
            ax[0].semilogx(f, 20 * np.log10(mag), ls, label=f"{lab}, {c}")
            ax[1].semilogx(f, np.degrees(ph), ls, label=f"{lab}, {c}")
    ax[0].axhline(0, color="k", lw=0.6)
    ax[0].set_ylabel("magnitude [dB]")
    ax[1].set_ylabel("phase [deg]")
    ax[1].set_xlabel("frequency [Hz]")
    ax[0].legend(fontsize=7)
    ax[0].set_title("Linearized cascade loops at rest at 20 deg, with and without spring")
    save(fig, "penzlin_loops_bode.png")
    return figs
