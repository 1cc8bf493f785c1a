"""Figures of the Calanca et al. report section ("Introducing Series Elastic Links for Affordable
Torque-Controlled Robots"): Figs. 5-7 and the Appendix stability grid, drawn from the computations
of :class:`analysis.reproduce.calanca_sel.Workspace` (compute and plot apart)."""

from __future__ import annotations

import numpy as np

from analysis.reproduce.registry import published
from diagrams.cases import calanca_sel as cal
from diagrams.cases.calanca_sel import PROTOCOL

__all__ = ["write_figures"]


def _panels(fig):
    """The SEL's and the SEA's panels side by side: yields ``(config, axes)``, each axes added
    when its turn comes."""
    for i, c in enumerate(("sel", "sea")):
        yield c, fig.add_subplot(1, 2, i + 1)


def _finish(ax, title, xlabel, ylabel):
    """Title, axis labels, grid and legend of one panel."""
    ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")


def write_figures(ws, out_dir) -> dict:
    """Draw the Calanca figures (Figs. 5-7, the Appendix stability grid) from the report's
    Workspace ``ws`` into ``out_dir``; returns ``{file name: path}``."""
    import os
    from matplotlib.figure import Figure
    figs = {}

    def save(fig, name):
        path = os.path.join(out_dir, name)
        fig.savefig(path, dpi=110, bbox_inches="tight")
        figs[name] = path

    step, ts = PROTOCOL["exp1_step"], PROTOCOL["exp1_t_step"]
    fig = Figure(figsize=(9, 3.6))
    for c, ax in _panels(fig):
        r = ws.exp1(c)["result"]
        ax.plot(r.time, r["link_torque"], label="tau_s (ours)")
        ax.plot(r.time, r["environment_torque"], "--", label="tau_e (ours)")
        ax.step([0, ts, r.time[-1]], [0, step, step], where="post", color="k", lw=0.8,
                label="tau_ref")
        # the paper's numbers: the settled level of its static error, and its 10-90 % rise
        # (drawn from the step instant, where it starts at the earliest)
        e_pub, t_rise = published(f"exp1_{c}_static_error"), published(f"exp1_{c}_rise_time")
        ax.axhline(step * (1 - e_pub / 100), color="r", ls=":", lw=1,
                   label=f"paper: static error {e_pub:g} %")
        ax.axvspan(ts, ts + t_rise, color="r", alpha=0.1,
                   label=f"paper: 10-90 % rise {1000 * t_rise:g} ms")
        _finish(ax, f"Fig. 5: {c.upper()} torque step", "Time [s]", "Torque [N m]")
    save(fig, "calanca_fig5_steps.png")

    fig = Figure(figsize=(9, 3.6))
    for c, ax in _panels(fig):
        r = ws.exp2(c)["result"]
        ax.plot(r.time, r["environment_torque"], label="tau_e (ours)")
        ax.plot(r.time, r["link_torque"], "--", label="tau_s (ours)")
        # Prop. 1: |tau_s - tau_e| below (SEL) / above (SEA) the paper's bound x the peak
        bound = published("exp2_sel_tau_match" if c == "sel" else "exp2_sea_tau_mismatch")
        peak = float(np.max(np.abs(r["environment_torque"])))
        ax.fill_between(r.time, r["environment_torque"] - bound * peak,
                        r["environment_torque"] + bound * peak, color="r", alpha=0.12,
                        label=f"tau_e +- {bound:g} x peak (paper: tau_s "
                              + ("inside)" if c == "sel" else "leaves it)"))
        _finish(ax, f"Fig. 6: {c.upper()} impacts", "Time [s]", "Torque [N m]")
    save(fig, "calanca_fig6_impacts.png")

    fig = Figure(figsize=(9, 3.6))
    for c, ax in _panels(fig):
        pub = published(f"exp3_{c}_apparent_inertia")
        e = ws.exp3(c)
        k = e["result"].time > 0.6
        ax.plot(e["qdd"][k], e["tau_p"][k], ".", ms=1, label="simulated")
        x = np.linspace(e["qdd"][k].min(), e["qdd"][k].max(), 2)
        ax.plot(x, e["J_a_pure"] * x, label=f"fit J_a = {e['J_a_pure'] * 1e3:.2f}e-3")
        ax.plot(x, pub * x, "k:", label=f"paper J_a = {pub * 1e3:.2f}e-3")
        _finish(ax, f"Fig. 7: {c.upper()} zero-force mode", "q'' [rad/s^2]",
                "perturbation torque [N m]")
    save(fig, "calanca_fig7_inertia.png")

    g = ws.grid()
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot(1, 1, 1)
    P, h = np.array(PROTOCOL["grid_P"]), np.array(PROTOCOL["grid_h"])
    it = int(np.argmin(np.abs(np.array(PROTOCOL["grid_T"])
                              - cal.ASSUMPTIONS["control_period"]["value"])))
    ex = g["exact"][:, it, :]
    em = g["electromagnetic"][:, it, :]
    for i, p in enumerate(P):
        ax.scatter(h, np.full(h.size, p), c=["tab:green" if s else "tab:red" for s in ex[i]],
                   marker="o", s=40)
        ax.scatter(h, np.full(h.size, p), c=["k" if s else "none" for s in em[i]], marker=".", s=8)
    ax.set(xscale="log", yscale="log", xlabel="environment stiffness h [N m/rad]",
           ylabel="proportional gain P [-]",
           title="Appendix, T = 1/3000 s: exact stable (green) / unstable (red);\n"
                 "eq. (18) stable (black dot)")
    ax.grid(alpha=0.3)
    save(fig, "calanca_appendix_stability.png")
    return figs
