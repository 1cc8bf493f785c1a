"""The figures and tables of the Leal Junior et al. reproduction (drawing only: the numbers come
from the workspace and the readings).

Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and Comparison"
(2016, DOI 10.5772/63573). :func:`write_figures_and_tables` draws Figs. 15, 16, 21, 22, 25, 26
and 27 of the paper from our models (with the paper's published values from the registered
claims beside ours) and writes the report's extra tables: the assumptions of the case
:mod:`diagrams.cases.leal_junior_2016`, the alternative readings against the section's claims,
the valve flow-gain inference and the ESEA inverse problems
(:mod:`analysis.reproduce.leal_junior_2016_readings`).
"""

from __future__ import annotations

import numpy as np

from analysis.frequency import frequency_response
from analysis.reproduce.leal_junior_2016_readings import (ENTRY_LABEL, esea_alternatives,
                                                          esea_s4_modes, esea_s4_slow_tail,
                                                          esea_step_inverse, esea_tuning_inverse,
                                                          hsea_alternatives,
                                                          hsea_flow_gain_inference)
from analysis.reproduce.registry import claim, published
from analysis.workspaces.leal_junior_2016 import fmt
from diagrams.cases import leal_junior_2016 as leal

__all__ = ["write_figures_and_tables"]


def _kq_table(inf):
    lines = ["#### The valve flow gain the Sec. 3.3 claims need with the Table 4 gains "
             "(`hsea_flow_gain_inference`)", "",
             inf["text"], "",
             "| K_Q [m^3/s/V] | x rated | Bandwidth [Hz] | Lag at bandwidth [deg] | Largest peak "
             "[Hz] | Overshoot (linear) [%] | Settling (linear) [s] |",
             "|---|---|---|---|---|---|---|"]
    for kq, m in inf["grid"]:
        lines.append(f"| {kq:.3g} | {kq / inf['kq_doc']:.2g} | {fmt(m['bandwidth_hz'])} | "
                     f"{fmt(m['phase_lag_deg'])} | {fmt(m['peak_hz'])} | "
                     f"{fmt(m['linear_overshoot'])} | {fmt(m['linear_settling'], 2)} |")
    return "\n".join(lines)


#: The loop metrics of the alternatives tables and the row each is compared with (the claims'
#: values, tolerances and checks; overshoot and settling of the linear loop).
_ALT_METRICS = (("bandwidth_hz", "bandwidth"), ("phase_lag_deg", "phase"),
                ("resonance_hz", "resonance"), ("linear_overshoot", "overshoot"),
                ("linear_settling", "settling"))


def _alt_within(key, alts):
    """Per variant, which of the section's claims (``{key}_bandwidth`` ...) its linear loop
    metrics reproduce (analysis.calibrate.within; an unstable or missing value does not)."""
    from analysis.calibrate import Target, within
    ts = {m: Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
          for m, c in ((m, claim(f"{key}_{r}")) for m, r in _ALT_METRICS)}
    return [{m: bool(np.isfinite(v[m]) and v[m] > 0 and within(float(v[m]), t))
             for m, t in ts.items()} for _, v in alts]


def _alt_table(title, alts, key=None):
    """The alternatives table; with ``key`` (``"esea_s2"``, ``"hsea_s3"``) each value the
    section's claim reproduces is marked ``ok``, with the count per variant and a summary:
    the joint reading of the ambiguous values against that section's five numbers."""
    ok = _alt_within(key, alts) if key else [{} for _ in alts]
    head = ("| Variant | Stable | Bandwidth [Hz] | Lag at bandwidth [deg] | Resonance [Hz] | "
            "Overshoot (linear) [%] | Settling (linear) [s] |")
    lines = [f"#### {title}", "", head + (" reproduced |" if key else ""),
             "|---|---|---|---|---|---|---|" + ("---|" if key else "")]
    for (name, m), o in zip(alts, ok):
        cells = [fmt(m[k], 2 if k == "linear_settling" else 3) + (" ok" if o.get(k) else "")
                 for k, _ in _ALT_METRICS]
        lines.append(f"| {name} | {'yes' if m['stable'] else 'no'} | " + " | ".join(cells) + " |"
                     + (f" {sum(o.values())}/{len(o)} |" if key else ""))
    if key:
        n = [sum(o.values()) for o in ok]
        best = max(range(len(alts)), key=lambda i: n[i])
        sign = {"approx": "", "greater": "> ", "less": "< "}
        pubs = ", ".join(f"{r} {sign[claim(f'{key}_{r}').check]}{published(f'{key}_{r}'):g}"
                         for _, r in _ALT_METRICS)
        lines += ["", (
            f"Against the section's claims ({pubs}; each with its row's tolerance, overshoot and "
            f"settling of the linear loop): the interpretation reproduces {n[0]} of "
            f"{len(_ALT_METRICS)}; "
            + (f"'{alts[best][0]}' reproduces the most, {n[best]}; " if n[best] > n[0] else
               "no variant reproduces more; ")
            + ("one reading reproduces all of them." if max(n) == len(_ALT_METRICS) else
               "no reading of these values reproduces all of them.")
            + " The bandwidth is the -3 dB point of |F/F_ref|, as in the rows (which also read "
            "the crossover, see them).")]
    return "\n".join(lines)


def _assumption_table():
    lines = ["#### Values the paper leaves out or states ambiguously (one place per diagram)", "",
             "| Diagram | Name | Used | Table | Reason |", "|---|---|---|---|---|"]
    for dname, assumptions in leal.ASSUMPTIONS.items():
        for k, a in assumptions.items():
            v = a["value"]
            lines.append(f"| {dname} | {k} | {v if isinstance(v, str) else f'{v:.4g}'} | "
                         f"{a.get('table', '-')} | {a['reason']} |")
    return "\n".join(lines)


def _esea_inverse_section(ws):
    """The ESEA inverse problems (Table 2 from eqs. (9)-(10); the Sec. 2.3 step; Sec. 4 modes)."""
    inv = esea_tuning_inverse(ws)
    lines = ["#### Which reading makes Table 2 the output of eqs. (9)-(10) "
             "(`esea_tuning_inverse`)", "", inv["text"], "",
             "| Entries changed (eq. (9) met exactly with Table 2) | Phase margin with Table 2 "
             "[deg] | Crossover [Hz] | Overshoot (linear) [%] | Settling (linear) [s] |",
             "|---|---|---|---|---|"]
    for q in inv["pairs"]:
        fac = ", ".join(f"{ENTRY_LABEL[k]} x{v:.3g}" for k, v in q["factors"].items())
        lines.append(f"| {fac} | {q['pm']:.2f} | {q['fc_hz']:.2f} | {fmt(q['overshoot'])} | "
                     f"{fmt(q['settling'], 3)} |")
    lines += ["", "#### The Table 1 value the Sec. 2.3 step claims need (`esea_step_inverse`)", "",
              esea_step_inverse(ws)["text"], "",
              "#### The Sec. 4 ESEA's modes (`esea_s4_modes`, `esea_s4_slow_tail`)", "",
              esea_s4_modes(ws)["text"] + ". " + esea_s4_slow_tail(ws)["text"]]
    return "\n".join(lines)



def _bode_marker(label: str, setup: str) -> dict:
    """A Bode figure's published point: the -3 dB bandwidth and the lag there of ``setup``
    (``"esea_s2"``, ...), read from its ``<setup>_bandwidth`` and ``<setup>_phase`` claims;
    ``label`` is formatted with ``bw`` and ``ph``."""
    bw, ph = published(f"{setup}_bandwidth"), published(f"{setup}_phase")
    return dict(label=label.format(bw=bw, ph=ph), f_hz=bw, mag_db=-3.0, phase_deg=-ph)


def _step_marker(label: str, setup: str, **style) -> dict:
    """A step figure's published overshoot and settling time of ``setup``, from its claims."""
    return dict(label=label, overshoot=published(f"{setup}_overshoot"),
                settling_time=published(f"{setup}_settling"), **style)


def write_figures_and_tables(ws, out_dir):
    """Figures 15, 16, 21, 22, 25, 26, 27 of the paper from our models, and the extra tables."""
    import matplotlib.pyplot as plt
    from analysis.plots import bode_plot, impedance_plot, step_plot
    import os
    figs = {}
    f = np.logspace(-1, np.log10(5e3), 1500)

    def fr(key):
        return frequency_response(ws.closed_loop(key), f)

    def save(fig, name):
        path = os.path.join(out_dir, name)
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        figs[name] = path
        return name

    f_res = published("hsea_s3_resonance")          # Hz, the HSEA's stated resonance
    z_hf = published("esea_s4_impedance_hf")        # dB re 1 N/m, the spring's |Z| (Fig. 27)
    save(bode_plot([("ESEA, Sec. 2 set-up (ours)", fr("esea_s2"))],
                   title="Fig. 15: ESEA closed-loop F/F_ref",
                   published=[_bode_marker("paper: bandwidth {bw:g} Hz, lag > {ph:g} deg",
                                           "esea_s2")],
                   mag_label="|F/F_ref|"), "fig15_esea_bode.png")
    if ws.metrics("hsea_s3")["stable"]:
        save(bode_plot([("HSEA, Sec. 3 set-up (ours, gains by the paper's method)",
                         fr("hsea_s3"))],
                       title="Fig. 21: HSEA closed-loop F/F_ref (Table 4's gains are unstable "
                             "on this plant)",
                       published=[_bode_marker("paper: bandwidth {bw:g} Hz at {ph:g} deg",
                                               "hsea_s3"),
                                  dict(label=f"paper: resonance {f_res:g} Hz", f_hz=f_res,
                                       mag_db=float(20 * np.log10(abs(ws.closed_loop("hsea_s3")(
                                           2j * np.pi * f_res)))), color="tab:gray")],
                       mag_label="|F/F_ref|"), "fig21_hsea_bode.png")
    else:  # an unstable closed loop has no meaningful frequency response: show the plant
        save(bode_plot([("HSEA plant, valve voltage -> force (ours)",
                         frequency_response(ws.plant("hsea_s3"), f))],
                       title="Fig. 21 replaced: the HSEA closed loop is unstable with the Table 4 "
                             "gains;\nthe open-loop plant F/u",
                       published=[dict(label=f"paper: resonance {f_res:g} Hz", f_hz=f_res,
                                       mag_db=float(20 * np.log10(abs(ws.plant("hsea_s3")(
                                           2j * np.pi * f_res)))))],
                       mag_label="|F/u|", mag_unit="dB re 1 N/V"), "fig21_hsea_bode.png")
    s4 = [(lab, fr(key)) for key, lab in (("esea_s4", "ESEA, Sec. 4 (ours)"),
                                          ("hsea_s4", "HSEA, Sec. 4 (ours)"))
          if ws.metrics(key)["stable"]]
    s4_skipped = [lab for key, lab in (("esea_s4", "ESEA"), ("hsea_s4", "HSEA"))
                  if not ws.metrics(key)["stable"]]
    save(bode_plot(s4,
                   title="Fig. 25: closed-loop F/F_ref, spring 3.336e6 N/m, output locked"
                   + (f"\n({', '.join(s4_skipped)}: unstable, not shown)" if s4_skipped else ""),
                   published=[_bode_marker("paper ESEA: {bw:g} Hz at {ph:g} deg", "esea_s4"),
                              _bode_marker("paper HSEA: {bw:g} Hz at {ph:g} deg", "hsea_s4")],
                   mag_label="|F/F_ref|"), "fig25_sec4_bode.png")

    def step_curves(keys_labels):
        curves, skipped = [], []
        for key, label in keys_labels:
            info, res, err = ws.step(key)
            if res is not None:
                curves.append((label, res.time, res["force"]))
            else:
                skipped.append(label.split(" (")[0])
        return curves, skipped

    def note(skipped):
        return f" ({', '.join(skipped)}: unstable, not shown)" if skipped else ""

    c, sk = step_curves([("esea_s2", "ESEA Sec. 2 (ours, sampled)")])
    save(step_plot(c, title="Fig. 16: ESEA 1 N force step" + note(sk),
                   published=[_step_marker("paper", "esea_s2")],
                   ylabel="Force", unit="N"), "fig16_esea_step.png")
    c, sk = step_curves([("hsea_s3", "HSEA Sec. 3 (ours, sampled)")])
    if c:
        save(step_plot(c, title="Fig. 22: HSEA 1 N force step" + note(sk),
                       published=[_step_marker("paper", "hsea_s3")],
                       ylabel="Force", unit="N"), "fig22_hsea_step.png")
    c, sk = step_curves([("esea_s4", "ESEA Sec. 4 (ours)"), ("hsea_s4", "HSEA Sec. 4 (ours)")])
    save(step_plot(c, title="Fig. 26: 1 N steps, common spring, output locked" + note(sk),
                   published=[_step_marker("paper ESEA", "esea_s4"),
                              _step_marker("paper HSEA", "hsea_s4", color="tab:gray")],
                   ylabel="Force", unit="N"), "fig26_sec4_steps.png")
    fz = np.logspace(-1, 4, 1500)
    zc, zs = [], []
    for key, label in (("esea_s4", "ESEA (ours)"), ("hsea_s4", "HSEA (ours)")):
        if ws.metrics(key)["stable"]:
            zc.append((label, frequency_response(ws.impedance(key), fz)))
        else:
            zs.append(label.split(" (")[0])
    save(impedance_plot(zc, title="Fig. 27: output impedance F/X, spring 3.336e6 N/m" + note(zs),
                        published=[dict(label="spring stiffness (paper: |130| dB)",
                                        f_hz=[1e3, 1e4], mag_db=[z_hf, z_hf])]),
         "fig27_impedance.png")

    sections = [
        _assumption_table(),
        _alt_table("How the ambiguous Table 1 readings move the ESEA (Sec. 2) results",
                   esea_alternatives(ws), "esea_s2"),
        _alt_table("How the missing/ambiguous Table 3 values move the HSEA (Sec. 3) results "
                   "(the Sec. 3 set-up's retuned gains unless stated)", hsea_alternatives(ws),
                   "hsea_s3"),
        _kq_table(hsea_flow_gain_inference(ws)),
        _esea_inverse_section(ws),
        "#### Figures\n\n" + "\n".join(f"![{n}]({n})" for n in figs),
    ]
    intro = ("Our models are the papers' equations as Drake systems; the interpretations of "
             "ambiguous table entries are listed in the first table below, and the effect of each "
             "alternative reading in the next two.")
    return dict(intro=intro, sections=sections, json=dict(figures=list(figs)))
