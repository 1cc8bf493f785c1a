"""The benchmark's section of the reproduction report (:func:`report_section`): the tables, the
definitions, the figures, the ISO/TS 15066 permissible-speed check and the design exploration of
:mod:`analysis.design`, on the report's grids (:data:`DESIGN_GRIDS`, :data:`ISO_SPEEDS`,
:data:`ISO_ACTUATORS`) or, with ``DRAKE_ACTUATORS_FAST=1``, on :data:`FAST_PROTOCOL`'s."""

from __future__ import annotations

import json
import os

from analysis import design
from analysis.benchmark.arm import (ARM_CASES, ARM_EXCITATION, ARM_METRIC_DEFINITIONS,
                                    arm_frequency_metrics, arm_metrics, case_key,
                                    iso_speed_check, merge_arm_frequency)
from analysis.benchmark.figures import benchmark_figures
from analysis.benchmark.linear import METRIC_DEFINITIONS
from analysis.benchmark.registry import SUBJECTS
from analysis.benchmark.run import run_benchmark, run_task
from analysis.benchmark.subjects import COMMON_MOMENT_ARM
from analysis.benchmark.tables import (format_cell, write_arm_frequency_table, write_arm_table,
                                       write_table, write_task_table)
from analysis.benchmark.task import TASK, TASK_METRIC_DEFINITIONS
from diagrams.cases.arm_safety import ARM_SAFETY

__all__ = ["report_section", "DESIGN_GRIDS", "ISO_SPEEDS", "ISO_ACTUATORS", "FAST",
           "FAST_PROTOCOL"]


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
    # pyplot on the Agg backend when the section is drawn, not when the module is imported (a
    # notebook importing the benchmark keeps its backend)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = DESIGN_GRIDS if grids is None else grids
    sea = design.arm_sea_tradeoff(g["sea_stiffness"], os.path.join(out_dir, "design_sea.jsonl"))
    lines = ["| K_s1 [kN m/rad] | MIF [N] | MIF, 1 cm covering [N] | tracking RMSE [mrad] |",
             "|---|---|---|---|"]
    for r in sea:
        mark = " (paper)" if r["stiffness"] == design.ARM_SEA_STIFFNESS else ""
        lines.append(f"| {r['stiffness'] / 1e3:g}{mark} | " + " | ".join(
            format_cell(r[k], "{:.0f}") for k in ("mif", "mif_covered", "tracking_rmse_mrad"))
            + " |")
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
                       + format_cell(None if o["stiffness"] is None else o["stiffness"] / 1e3, "{:g}")
                       + edge + " | " + format_cell(o["mif"], "{:.0f}") + " | "
                       + format_cell(o.get("iso_stiffness", 0) / 1e3, "{:g}") + " | "
                       + format_cell(o.get("iso_force"), "{:.0f}") + " |")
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
    xa = dict(ARM_EXCITATION, **(FAST_PROTOCOL["arm_excitation"] if fast else {}))
    arm_freq_text = (
        "### Arm joints: simulated frequency response (stepped sines)\n\n"
        "The arm joints' 1 kHz sampled controllers cannot be linearized with the continuous "
        "plant: `analysis.excitation.simulated_frequency_response` simulates the joint, its "
        "actuator, controller and encoder (`analysis.benchmark.arm.build_arm_joint_test`, "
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
    for key, r in arm_rows.items():
        a = arm_freq.get(key, {})
        r["z_1hz_position_control"] = a.get("z_1hz_position_control")
        r["apparent_inertia_position_control"] = a.get("apparent_inertia_position_control")
        if r.get("effective_mass_kg") is not None:
            r["joint_inertia"] = r["effective_mass_kg"] * ARM_SAFETY.length ** 2
    arm_table = write_arm_table(arm_rows)
    defs = "\n".join(f"- `{k}`: {v}" for k, v in METRIC_DEFINITIONS.items())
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
    arm_key = {s.arm_actuator: k for k, s in SUBJECTS.items() if s.arm_actuator is not None}
    checks = [iso_speed_check(a, os.path.join(out_dir,
                                              f"benchmark_iso_{a}_{case_key(h, c)}.jsonl"),
                              head=h, covered=c, speeds=iso_speeds,
                              known={ARM_SAFETY.contact_speed: arm_rows.get(arm_key.get(a), {}).get(
                                  f"mif_{case_key(h, c)}")})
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
