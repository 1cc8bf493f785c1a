"""The figures of "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study" (Figs. 7-16, the collision animation), drawn from the runs that
:mod:`analysis.reproduce.arm_safety` computes (compute and plot apart), with the paper's values
beside ours where a figure states one.
"""

from __future__ import annotations

import os

import numpy as np

from analysis.arm_collision import ISO_HEAD_LIMIT
from analysis.reproduce.registry import published
from diagrams.cases import arm_safety as case
from diagrams.cases.arm_safety import DRD, PROTOCOL

#: The Figs. 13-14 covering as the texts name it ("1 cm 15 kN/m").
_COV = case.ARM_SAFETY.covering
_COVERING = f"{100 * _COV.thickness:g} cm {_COV.stiffness / 1e3:g} kN/m"
#: The ISO/TS 15066 head limit as the texts name it ("130 N"), from analysis.iso15066.
_LIMIT = f"{ISO_HEAD_LIMIT:g} N"
#: The four actuators of the comparison, in the figures' order.
_ACTS = list(case.ACTUATORS)


#: (figure, actuator) -> the claim of the MIF the paper states for that panel (Figs. 11-14).
_FIG_MIF_CLAIM = {(11, "cea"): "mif_constrained_cea", (11, "pa"): "mif_constrained_pa",
                  (13, "sea"): "mif_sea_limit_cycle", (14, "pa"): "mif_covering_unconstrained_pa",
                  (14, "hpea"): "mif_covering_unconstrained_hpea"}


#: (reaction, DRD) of a Fig. 15 curve -> the key of its optimum claim (fig15_<act>_<key>_opt).
_OPT_KEY = {("none", 0.0): "nr", ("tao", DRD): "tao", ("wta", DRD): "wta"}


def curve(ws, a, reaction, drd):
    """``(stiffness, MIF)`` arrays of one Figs. 15-16 curve of the report's sweep."""
    d = ws.fig15_16()
    ks = sorted(k for (aa, rr, dd, k) in d if aa == a and rr == reaction and dd == drd)
    return np.array(ks), np.array([d[(a, reaction, drd, k)] for k in ks])


def draw_figures(ws, out_dir) -> list:
    """Figs. 7-16 of the paper from the report's runs (``ws``: the report's Workspace),
    written as PNGs into ``out_dir``; returns their file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    figs = []
    # Figs. 7-8 (and 9-10): motion control
    for a, fig_no in zip(_ACTS, (7, 8, 9, 10)):
        r = ws.run(a, "none", False, 2.0)
        t = r.time
        fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
        ax[0].plot(t, r["desired"][0], label="desired")
        ax[0].plot(t, r["angle"], "--", label="actual")
        ax[0].set_ylabel("joint angle [rad]")
        ax[1].plot(t, r["actuator_torque"], label="actuator torque on the joint")
        ax[1].set_ylabel("torque [N m]")
        ax[2].plot(t, 1e3 * (r["desired"][0] - r["angle"]), label=f"RMSE {r.rmse * 1e3:.1f} mrad")
        e_max = published(f"max_error_{a}", None)
        if e_max is not None:       # the paper's largest error (a bound, or 'up to' for the PA)
            for sgn in (1, -1):
                ax[2].axhline(sgn * e_max, color="r", ls=":", lw=0.8,
                              label=f"paper: |error| < {e_max:g} mrad, RMSE "
                                    f"{published(f'rmse_{a}'):g} mrad" if sgn > 0 else None)
        ax[2].set_ylabel("position error [mrad]")
        if "friction_torque" in r.signals and "friction_estimate" in r.signals:
            R = case.ARM_SAFETY.motor.gear_ratio if a in ("cea", "sea") else 1.0
            ax[3].plot(t, R * r["friction_torque"], label="actual")
            ax[3].plot(t, R * r["friction_estimate"], "--", label="estimated")
        ax[3].set_ylabel("friction torque (joint side) [N m]")
        ax[3].set_xlabel("time [s]")
        for x in ax:
            if x.get_lines():
                x.legend(loc="best", fontsize=8)
            x.grid(True)
        fig.suptitle(f"Fig. {fig_no}: motion control, {a.upper()}")
        name = f"arm_safety_fig{fig_no}_{a}.png"
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=90)
        plt.close(fig)
        figs.append(name)
    # Figs. 11-14: impact forces
    for fig_no, head, cov in ((11, "constrained", False), (12, "unconstrained", False),
                              (13, "constrained", True), (14, "unconstrained", True)):
        fig, axs = plt.subplots(1, len(_ACTS), figsize=(3.2 * len(_ACTS), 3), sharey=True)
        for ax, a in zip(np.atleast_1d(axs), _ACTS):
            r = ws.run(a, head, cov)
            m = r.time >= 2.0
            ax.plot(r.time[m], r["contact_force"][m], label=f"{a.upper()} MIF {r.mif:.0f} N")
            pub = published(_FIG_MIF_CLAIM.get((fig_no, a), ""), None)
            if pub is not None:
                ax.axhline(pub, color="k", ls="--", lw=0.8, label=f"paper MIF {pub:g} N")
            ax.axhline(ISO_HEAD_LIMIT, color="r", ls=":", label=f"{_LIMIT} limit")
            ax.set_xlabel("time [s]")
            ax.legend(fontsize=7)
            ax.grid(True)
        np.atleast_1d(axs)[0].set_ylabel("impact force [N]")
        fig.suptitle(f"Fig. {fig_no}: {head} head, "
                     f"{_COVERING + ' covering' if cov else 'no covering'}")
        fig.tight_layout()
        name = f"arm_safety_fig{fig_no}.png"
        fig.savefig(os.path.join(out_dir, name), dpi=90)
        plt.close(fig)
        figs.append(name)
    d = ws.fig15_16()
    acts = sorted({a for (a, _, _, _) in d}, key=["cea", "sea", "pa", "hpea"].index)
    for fig_no, curves in ((15, [("none", 0.0, "NR"), ("tao", DRD, "TAO"),
                                 ("wta", DRD, "WTA")]),
                           (16, [("wta", x, f"WTA, DRD {1e3 * x:g} ms")
                                 for x in PROTOCOL["drd_fig16"] + ((0.1,) if ws.full else ())])):
        fig, axs = plt.subplots(1, len(acts), figsize=(3.6 * len(acts), 3), sharey=True)
        for ax, a in zip(np.atleast_1d(axs), acts):
            for reaction, drd, label in curves:
                k, m = curve(ws, a, reaction, drd)
                line, = ax.plot(k / 1e3, m, "o-", ms=3, label=label)
                # the paper's MIF at the optimal stiffness, where it states one (Sec. 6.3.2);
                # the stiffness of its optimum is not stated: a level across the axis
                pub = published(f"fig15_{a}_{_OPT_KEY.get((reaction, drd), '')}_opt", None)
                if fig_no == 15 and pub is not None:
                    ax.axhline(pub, color=line.get_color(), ls="--", lw=0.8,
                               label=f"paper {label} optimum {pub:g} N")
            ax.axhline(ISO_HEAD_LIMIT, color="r", ls=":", label=f"{_LIMIT} limit")
            ax.set_title(a.upper())
            ax.set_xlabel("covering stiffness [kN/m]")
            ax.legend(fontsize=7)
            ax.grid(True)
        np.atleast_1d(axs)[0].set_ylabel("MIF [N]")
        fig.suptitle(f"Fig. {fig_no}: constrained head, {100 * _COV.thickness:g} cm covering" +
                     (f", DRD {1e3 * DRD:g} ms" if fig_no == 15 else ", WTA"))
        fig.tight_layout()
        name = f"arm_safety_fig{fig_no}.png"
        fig.savefig(os.path.join(out_dir, name), dpi=90)
        plt.close(fig)
        figs.append(name)
    return figs


def animation_section(ws, out_dir, figs):
    """The CEA's constrained collision with the covering drawn by Meshcat on the arm's
    MultibodyPlant, as a static HTML page in the report folder (:mod:`analysis.animation`)."""
    from analysis.animation import collision_animation
    name = "arm_safety_collision_cea_covering.html"
    head = "### See the collision\n\n"
    try:
        r = ws.run("cea", "constrained", True)
        collision_animation(r, os.path.join(out_dir, name), covering=case.ARM_SAFETY.covering)
    except Exception as err:           # no free port for Meshcat's server, say: not a row
        return head + f"The animation could not be drawn ({type(err).__name__}: {err})."
    figs.append(name)
    return (head + f"[{name}]({name}): the CEA meeting the constrained head through the "
            f"{100 * _COV.thickness:g} cm, {_COV.stiffness / 1e3:g} kN/m covering (MIF "
            f"{r.mif:.0f} N), drawn by Drake's Meshcat on the arm's "
            "MultibodyPlant from the simulated joint angle, four times slower than real time "
            "(open the file in a browser; it needs no server).")
