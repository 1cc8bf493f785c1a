"""Claims of "Design, Control and Evaluation of the Electro-Hydrostatic Actuator, PREHydrA, for Gait
Restoration Exoskeleton Technology", and how we compute each.

Model: :mod:`diagrams.prehydra` (servo drive with a PI velocity loop, rigid-column hydrostatic
transmission with the vapour floor, seal friction, return element, series spring with stops, knee
linkage, pendulum with gravity), controllers of :mod:`drake_actuators.control.lead_lag`. The case
:mod:`diagrams.cases.prehydra` holds the paper's numbers (``STATED``), the values it leaves out
(``ASSUMPTIONS``), the experiment protocols it leaves open (``PROTOCOL``) and the set-ups (its
``Workspace``); this module registers the claims and compares, the figures are drawn by
:mod:`analysis.reproduce.prehydra_figures`. No parameter or tolerance was chosen to match a
published number.

Where the resonances come from (constant moment arm r, linearized at theta_p = -16 deg):

* anti-resonance of u_v -> F_out: the pendulum swinging on gravity alone,
  ``sqrt(m g l cos(theta) / J)`` = sqrt(4 * 9.81 * 0.4 * cos 16 / 0.48) / 2 pi = 0.89 Hz, independent
  of r: the zero of ``F/x = k (J s^2 + m g l cos) / (J s^2 + m g l cos + k r^2)``;
* resonance: the pendulum inertia on the series spring (in series with the fluid column) through
  the moment arm, ``sqrt((m g l cos + k_eff r^2) / J)``, k_eff = (1/58 kN/m + 1/k_column)^-1: 3.3 Hz
  at r = 60 mm to 9.9 Hz at 185 mm (the drive's velocity loop makes the input piston a velocity
  source, so the reflected drive mass of 28.7 kg does not enter).
"""

from __future__ import annotations

import functools
import os

import numpy as np

from analysis import frequency as fr
from analysis.reproduce.prehydra_figures import draw_figures
from analysis.reproduce.registry import (Claim, Outcome, assumptions_section, claim, published,
                                         register)
from analysis.workspaces.prehydra import Workspace as SharedWorkspace
from diagrams.cases import prehydra as case
from diagrams.cases.prehydra import (AVERAGE_ARM, CASCADE_FACTOR, FASTEST_STEP, KNEE_STROKE,
                                     KNEE_SWING_RETURN_FORCE_REQUIREMENT,
                                     MEASURED_ACTUATOR_VELOCITY, NONLINEAR_ONLY,
                                     PAPER_FULL_SWING_DEG, PREHYDRA_INITIAL_ANGLE, PREHYDRA_KNEE,
                                     PREHYDRA_PENDULUM, PREHYDRA_RETURN_ELEMENT, PRETENSION_TRIED,
                                     PROTOCOL, REQUIRED_ACTUATOR_VELOCITY, STATED, UNSTATED,
                                     constant_force_angles, prehydra_design_arm, unstated_bounds,
                                     variant)
from drake_actuators.control.lead_lag import (force_controller_tf, skewed_sine,
                                              skewed_sine_peak_velocity, skewed_sine_velocity)
from drake_actuators.mechanical.linkage import moment_arm
from drake_actuators.mechanical.return_spring import return_force

PAPER = case.PAPER
FAST = bool(os.environ.get("DRAKE_ACTUATORS_FAST"))

#: The linearization angle as the texts quote it ("-16 deg").
_ANGLE = f"{np.degrees(PROTOCOL['design_angle']):.0f} deg"
#: The range of the constant moment arms as the texts quote it ("60-185 mm").
_ARMS_MM = f"{1000 * PROTOCOL['moment_arms'][0]:.0f}-{1000 * PROTOCOL['moment_arms'][-1]:.0f} mm"


def _design_arm():
    return prehydra_design_arm()


class Workspace(SharedWorkspace):
    """The shared :class:`analysis.workspaces.prehydra.Workspace` (the report's entry point)."""


# ------------------------------------------------------------------------ rows
def _reg(id, where, quantity, unit, compute, tolerance=0.10, check="approx", how=""):
    """Register the claim ``id`` with its published value from the case's
    :data:`diagrams.cases.prehydra.STATED`."""
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=STATED[id],
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


def _antires_all(ws):
    out = {}
    for r0 in PROTOCOL["moment_arms"]:
        a = fr.antiresonances(ws.plant(r0), 0.2, 3.0)
        out[r0] = a[0][0] if a else float("nan")
    return out


def _antires(ws):
    vals = _antires_all(ws)
    v = vals[AVERAGE_ARM]
    p = PREHYDRA_PENDULUM
    c = np.cos(PROTOCOL["design_angle"])
    f_pub = published("prehydra_fig8_antiresonance")
    j_needed = p.gravity_gain * c / (2 * np.pi * f_pub) ** 2
    l_needed = p.effective_inertia * (2 * np.pi * f_pub) ** 2 / (p.mass * p.g * c)
    return Outcome(value=v, explained=True, explanation=(
        f"the zero of F/x is the pendulum on gravity alone, sqrt(m g l cos("
        f"{abs(np.degrees(PROTOCOL['design_angle'])):.0f} deg)/J) = "
        f"{v:.3f} Hz for m = {p.mass:g} kg, l = {p.length:g} m, J = {p.effective_inertia:g} kg m^2 "
        f"(Sec. V), at every moment arm "
        f"({min(vals.values()):.3f}-{max(vals.values()):.3f} Hz over {_ARMS_MM}). The paper's "
        f"{f_pub:g} Hz "
        f"would need J = {j_needed:.2f} kg m^2 or l = {l_needed:.3f} m; note the paper also says "
        "gravity was neglected in its transfer functions, which leaves no finite anti-resonance. "
        f"The printed values are not those of one rigid body: J = {p.effective_inertia:g} kg m^2 is "
        f"below m l^2 = {p.mass * p.length ** 2:.2f} kg m^2, the least inertia of {p.mass:g} kg with "
        f"its centre of mass at {p.length:g} m; with that point-mass inertia the same formula gives "
        f"{v * np.sqrt(p.effective_inertia / (p.mass * p.length ** 2)):.3f} Hz"),
        details={f"r={k * 1000:.0f}mm": x for k, x in vals.items()})


def _antires_spread(ws):
    vals = list(_antires_all(ws).values())
    v = (max(vals) - min(vals)) / np.mean(vals)
    return Outcome(value=v, explanation=f"relative spread over {_ARMS_MM}: {v:.2e}")


def _resonance(r0):
    def compute(ws):
        res = fr.resonances(ws.plant(r0), 1.0, 30.0)
        v = res[0][0]
        k = case.PREHYDRA_LINEAR.series_spring.stiffness
        p = PREHYDRA_PENDULUM
        c = p.gravity_gain * np.cos(PROTOCOL["design_angle"])
        est = np.sqrt((c + k * r0 ** 2) / p.effective_inertia) / (2 * np.pi)
        return Outcome(value=v, explanation=(
            f"pendulum inertia on the series spring through r = {r0 * 1000:.0f} mm: sqrt((m g l cos "
            f"+ k r^2)/J) = {est:.2f} Hz with k = {k / 1e3:g} kN/m alone; the fluid column in series "
            f"lowers it to {v:.2f} Hz"), details=dict(spring_only_estimate=est))
    return compute


#: Band-edge criteria tried for Fig. 10's "up to about 10 Hz" (the paper states none): the
#: magnitude ratio in dB (3: the row's; 6: a factor 2; 10) and a phase difference in deg.
FIXED_BAND_CRITERIA_DB = (3.0, 6.0, 10.0)
FIXED_BAND_PHASE_DEG = 10.0


def _band_ratio(ws, values=None):
    """(f [Hz], G_pend / G_fixed) at the design arm (Fig. 10); ``values``: :func:`diagrams.cases.prehydra.variant`."""
    r0 = _design_arm()
    if values is None:
        Gp, Gf = ws.plant(r0, "pendulum"), ws.plant(r0, "fixed")
    else:
        Gp, Gf = ws.plant(r0, "pendulum", values), ws.plant(r0, "fixed", values)
    f = np.logspace(-1, 2.3, 4000)
    return f, fr.frequency_response(Gp, f).complex / fr.frequency_response(Gf, f).complex


def _band_edge(f, x, thr):
    """The highest frequency of ``f`` where ``x`` exceeds ``thr`` (nan: nowhere)."""
    bad = np.nonzero(x > thr)[0]
    return float(f[bad[-1]]) if bad.size else float("nan")


def _fixed_band(ws):
    r0 = _design_arm()
    Gp = ws.plant(r0, "pendulum")
    f, q = _band_ratio(ws)
    db = 20 * np.log10(np.abs(q))
    dph = np.abs(np.degrees(np.angle(q)))

    def edge(x, thr):
        return _band_edge(f, x, thr)
    v = edge(np.abs(db), 3.0)
    # the paper states no criterion for "a significant change": the band edge by other ones
    by_db = {thr: edge(np.abs(db), thr) for thr in FIXED_BAND_CRITERIA_DB}
    phase_edge = edge(dph, FIXED_BAND_PHASE_DEG)
    f_pub = published("prehydra_fig10_fixed_load_band")
    at_pub = float(np.interp(np.log(f_pub), np.log(f), np.abs(db)))
    near = min(by_db, key=lambda thr: abs(by_db[thr] / f_pub - 1))
    fres = fr.resonances(Gp, 1, 30)[0][0]
    explained = abs(by_db[near] / f_pub - 1) <= 0.10
    return Outcome(value=v, explained=explained, explanation=(
        f"highest frequency where the pendulum and fixed-load plants (theta = {_ANGLE}, r = "
        f"{r0 * 1000:.0f} mm) differ by more than 3 dB: {v:.1f} Hz (above the {fres:.1f} Hz "
        "resonance the pendulum inertia blocks the linkage and both tend to k_eff/s). The paper "
        "reads 'a significant change ... up to about "
        f"{f_pub:g} Hz' off its Fig. 10 without a criterion, and the edge is set by the criterion, "
        "not the model: the magnitudes differ by "
        + ", ".join(f"more than {thr:g} dB up to {x:.1f} Hz" for thr, x in by_db.items())
        + f"; at {f_pub:g} Hz they still differ by {at_pub:.1f} dB (a factor "
        f"{10 ** (at_pub / 20):.2f}), and the phases differ by more than "
        f"{FIXED_BAND_PHASE_DEG:g} deg only up to {phase_edge:.1f} Hz (the 180 deg between the "
        f"anti-resonance and the {fres:.1f} Hz resonance). "
        + (f"With a {near:g} dB criterion (a factor {10 ** (near / 20):.2f}) ours is "
           f"{by_db[near]:.1f} Hz, the paper's "
           "value; our resonance is inside the paper's 'between 3 and 10 Hz' (Sec. V)"
           if explained else "no criterion tried gives the paper's value")),
        details=dict(edge_by_db=by_db, phase_edge_hz=phase_edge, db_at_published=at_pub,
                     resonance_hz=fres))


def _force_crossover(ws):
    r0 = _design_arm()
    fc, pm = ws.force_loop(r0)
    C = force_controller_tf(case.PREHYDRA_FORCE_GAINS)
    f_pub = published("prehydra_force_crossover")
    c30 = abs(complex(C(2j * np.pi * f_pub)))
    g_needed = 1.0 / c30
    k_needed = g_needed * 2 * np.pi * f_pub
    k = case.PREHYDRA_LINEAR.series_spring.stiffness
    fluid, hose = case.ASSUMPTIONS["bulk_moduli_pa"]["value"]
    col = 1.0 / (1.0 / k_needed - 1.0 / k) if k_needed < k else float("inf")
    return Outcome(value=fc, explained=True, explanation=(
        f"C_F (paper's gains) times our plant at {_ANGLE} crosses 0 dB at {fc:.1f} Hz (PM "
        f"{pm:.0f} deg). "
        f"|C_F(j 2pi {f_pub:g} Hz)| = {c30:.4f} m/(N s): a {f_pub:g} Hz crossover needs "
        f"|G({f_pub:g} Hz)| = {g_needed:.0f} N s/m, "
        f"i.e. an effective series stiffness k_eff = {k_needed / 1e3:.0f} kN/m (G ~ k_eff/s above the "
        f"resonance): the {k / 1e3:g} kN/m spring in series with a fluid column of {col / 1e3:.0f} "
        f"kN/m. Ours is about 1000 kN/m (assumed bulk moduli {fluid / 1e9:g}/{hose / 1e9:g} GPa, "
        "1.6 cm^2 bore): the paper's column was "
        "about 5x softer (entrained air, hose) or its plant model had that compliance"
        + _crossover_by_drive(ws)),
        details=dict(phase_margin=pm, k_eff_needed=k_needed, column_needed=col))


def _crossover_by_drive(ws):
    """The other unstated value that gives the published force crossover alone: the drive's
    velocity-loop crossover (joint readings), and the cascade rule it then breaks."""
    from analysis.calibrate import value_needed
    t = _targets(("prehydra_force_crossover",))[0]
    doc = {n: u["documented"] for n, u in UNSTATED.items()}
    x, _ = value_needed(lambda v: {t.id: reading_output(ws, t.id, v)}, t, "velocity_bandwidth",
                        unstated_bounds("velocity_bandwidth"), base=doc, rtol=0.02, max_evals=8)
    if x is None:
        lo, hi = unstated_bounds("velocity_bandwidth")
        return f"; no drive velocity loop between {lo:g} and {hi:g} Hz gives it with our column"
    return (f"; with our column, a drive velocity loop at {_fmt_value('velocity_bandwidth', x)} "
            f"instead of the assumed {doc['velocity_bandwidth']:g} Hz gives it too, below the "
            f"{CASCADE_FACTOR:g} x {t.published:g} Hz that a cascade's inner loop is placed at "
            "(ASSUMPTIONS['velocity_loop']): the two unstated values trade, see the joint readings")


def _force_pm(ws):
    r0 = _design_arm()
    fc, pm = ws.force_loop(r0)
    C = force_controller_tf(case.PREHYDRA_FORCE_GAINS)
    f_pub, pm_pub = published("prehydra_force_crossover"), published("prehydra_force_phase_margin")
    ph30 = np.degrees(np.angle(complex(C(2j * np.pi * f_pub))))
    return Outcome(value=pm, explained=True, explanation=(
        f"PM {pm:.0f} deg at our {fc:.0f} Hz crossover. The paper's {pm_pub:g} deg at {f_pub:g} Hz: "
        f"C_F adds {ph30:+.0f} deg at {f_pub:g} Hz and a spring-like plant above its resonance "
        f"gives -90 deg, so {pm_pub:g} deg means a further {180 - 90 + ph30 - pm_pub:.0f} deg of lag "
        f"at {f_pub:g} Hz in the paper's "
        "plant (drive velocity loop, delays) that the stated components do not determine; our drive "
        f"loop (assumed 100 Hz PI) adds about 12 deg"), details=dict(crossover_hz=fc))


def _motion(which):
    def compute(ws):
        r0 = _design_arm()
        fc, pm = ws.motion_loop(r0)
        v = fc if which == "fc" else pm
        return Outcome(value=v, explanation=(
            f"C_theta times the closed-force-loop plant F_ref -> theta_p (Fig. 9) at r = "
            f"{r0 * 1000:.0f} mm: crossover {fc:.2f} Hz, phase margin {pm:.1f} deg"),
            details=dict(crossover_hz=fc, phase_margin=pm))
    return compute


def _mae(f_hz):
    def compute(ws):
        run = ws.tracking_run(f_hz)
        Z = ws.impedance(float(moment_arm(PREHYDRA_KNEE, 0.0)))
        zmag = abs(complex(Z(2j * np.pi * f_hz)))
        lin = 2 / np.pi * zmag * 0.5 * PROTOCOL["excitation_range"]
        pub = published("prehydra_fig14_mae_5p5hz")
        need = run["mae"] and pub / run["mae"] * PROTOCOL["excitation_range"]
        gap = pub / run["mae"] if run["mae"] else float("inf")
        # the paper's 61 N is measured; its own model of the same loop (Fig. 15) falls short of
        # its measured impedance by "almost factor 2" (Sec. VI-A): a model value between half
        # the measurement and the measurement is that stated deviation
        explained = 1.0 <= gap <= 2.0
        return Outcome(value=run["mae"], explained=explained, explanation=(
            f"zero-force tracking, imposed {PROTOCOL['excitation_range']} rad p-p sinusoid about 0 at "
            f"{f_hz} Hz (assumed range: Fig. 14's ranges are not tabulated): MAE {run['mae']:.1f} N "
            f"({run['mae_torque']:.2f} N m); linear estimate (2/pi)|Z| A = {lin:.1f} N with |Z| = "
            f"{zmag:.0f} N/rad; {pub:g} N would take about {need:.2f} rad p-p in this model. The "
            f"{pub:g} N is measured, and the paper finds its measured impedance 'almost factor 2' above its own "
            "model's (Fig. 15; sensor noise, quantisation, friction, play, none of which its model "
            f"or ours has): the measurement is {gap:.2f}x our model here"
            + (", within that stated deviation" if explained else ", outside that deviation")),
            details=dict(mae_torque=run["mae_torque"], linear_estimate=lin, impedance=zmag))
    return compute


def _mae_trend(ws):
    fs = PROTOCOL["excitation_frequencies"]
    m = [ws.tracking_run(f)["mae"] for f in fs]
    v = m[-1] / m[0]
    return Outcome(value=v, explanation=(
        "MAE at " + ", ".join(f"{f} Hz: {x:.1f} N" for f, x in zip(fs, m))),
        details={f"{f}Hz": x for f, x in zip(fs, m)})


def _inside_band(ws):
    rows, inside = {}, 0
    for f_hz in PROTOCOL["excitation_frequencies"]:
        z_sim = ws.simulated_impedance(f_hz)
        lo = abs(complex(ws.impedance(PROTOCOL["moment_arms"][0])(2j * np.pi * f_hz)))
        hi = abs(complex(ws.impedance(PROTOCOL["moment_arms"][-1])(2j * np.pi * f_hz)))
        rows[f"{f_hz}Hz"] = (z_sim, lo, hi)
        inside += int(lo <= z_sim <= hi)
    v = inside / len(rows)
    return Outcome(value=v, explanation=(
        "simulated (pi/2) MAE / amplitude vs the linear band [Z(60 mm), Z(185 mm)] [N/rad]: "
        + ", ".join(f"{k}: {a:.0f} in [{b:.0f}, {c:.0f}]" for k, (a, b, c) in rows.items())
        + ". The paper's measurements lie up to 2x above its band (noise, quantisation, friction, "
        "play), which a noise-free model cannot show"), details=rows)


def _ref_velocity(ts):
    def compute(ws):
        v = skewed_sine_peak_velocity(ts, PROTOCOL["theta_0_paper"], PROTOCOL["theta_f"])
        return Outcome(value=v, explanation=f"2 (theta_f - theta_0)/t_step with theta_0 = "
                       f"{PROTOCOL['theta_0_paper']:g} rad")
    return compute


def _actuator_velocity_peak(ts):
    t = np.linspace(0, ts, 4001)
    th = skewed_sine(t, ts, PROTOCOL["theta_0_paper"], PROTOCOL["theta_f"])
    w = skewed_sine_velocity(t, ts, PROTOCOL["theta_0_paper"], PROTOCOL["theta_f"])
    return float(np.max(moment_arm(PREHYDRA_KNEE, th) * w))


def _act_velocity(ts):
    def compute(ws):
        v = _actuator_velocity_peak(ts)
        return Outcome(value=v, explanation=(
            "max over the reference of r(theta_r) dtheta_r/dt with the assumed knee geometry "
            f"(h = {1000 * PREHYDRA_KNEE.h_knee:.0f} mm, d = {1000 * PREHYDRA_KNEE.d_knee:.0f} mm)"))
    return compute


def _step_for_required(ws):
    import scipy.optimize
    v = scipy.optimize.brentq(
        lambda ts: _actuator_velocity_peak(ts) - REQUIRED_ACTUATOR_VELOCITY, 0.1, 1.0)
    return Outcome(value=v, explanation="t_step at which max r(theta_r) dtheta_r/dt = "
                   f"{REQUIRED_ACTUATOR_VELOCITY:g} m/s")


#: The unstated values of the pretension tried (:data:`diagrams.cases.prehydra.PRETENSION_TRIED`).
_PRETENSION_TRIED_VALUES = (("return_pretension", PRETENSION_TRIED),)


def _overshoot(ws):
    run = ws.motion_run(FASTEST_STEP)
    alt = ws.motion_run(FASTEST_STEP, _PRETENSION_TRIED_VALUES)
    fc, pm = ws.force_loop(_design_arm())
    commanded = np.degrees(PROTOCOL["theta_f"] - PROTOCOL["theta_0_paper"])
    paper_overshoot = PAPER_FULL_SWING_DEG - commanded
    between = published("prehydra_fig16_overshoot_0p35s") < run["overshoot_deg"] < paper_overshoot
    return Outcome(value=run["overshoot_deg"], explained=between, explanation=(
        f"max theta_p - {np.degrees(PROTOCOL['theta_f']):.0f} deg in the simulated "
        f"{FASTEST_STEP:g} s step (sampled controllers, nonlinear model): "
        f"{run['overshoot_deg']:.1f} deg, a swing of {run['swing_deg']:.1f} deg from rest; "
        f"output-piston velocity peak {run['max_output_velocity']:.2f} m/s. The paper's own "
        "numbers for this experiment disagree: Sec. VII's 'a few degrees' against the abstract's "
        f"'full swing ({PAPER_FULL_SWING_DEG:g} deg) within 0.35 s ({MEASURED_ACTUATOR_VELOCITY:g} "
        f"m/s actuator velocity)', whose {MEASURED_ACTUATOR_VELOCITY:g} m/s is the measured peak "
        "(Sec. VI-B: higher than the reference's "
        f"{published('prehydra_fig16_actuator_velocity_0.35s'):g} m/s 'due to the overshoot'), "
        f"and whose {PAPER_FULL_SWING_DEG:g} deg is {paper_overshoot:.1f} deg more than the "
        f"commanded theta_f - theta_0 = {commanded:.1f} deg: a measured overshoot of about "
        f"{paper_overshoot:.0f} deg, with the pendulum reaching its mechanical end stop (Sec. "
        f"VI-B). Ours ({run['overshoot_deg']:.1f} deg, {run['max_output_velocity']:.2f} m/s) "
        + ("lies between the two statements" if between else "is outside both statements")
        + f". Not caused by the unstated return pretension (with {PRETENSION_TRIED:g} N instead "
        f"of {case.ASSUMPTIONS['return_pretension_n']['value']:g} N: {alt['overshoot_deg']:.1f} "
        f"deg); our force loop differs ({fc:.0f} Hz / {pm:.0f} deg vs "
        f"{published('prehydra_force_crossover'):g} Hz / "
        f"{published('prehydra_force_phase_margin'):g} deg) and the model has no end stops"),
        details=dict(max_output_velocity=run["max_output_velocity"],
                     max_input_velocity=run["max_input_velocity"], cavity=run["cavity"],
                     swing_deg=run["swing_deg"], paper_swing_overshoot_deg=float(paper_overshoot),
                     overshoot_at_pretension_tried=alt["overshoot_deg"]))


def _min_pressure(ws):
    run = ws.motion_run(FASTEST_STEP)
    alt = ws.motion_run(FASTEST_STEP, _PRETENSION_TRIED_VALUES)
    v = run["min_pressure"] / 1e5
    v_alt = alt["min_pressure"] / 1e5
    bound = published("prehydra_fig16_min_pressure_0p35s")
    f0 = case.ASSUMPTIONS["return_pretension_n"]["value"]
    area = case.PREHYDRA.hydraulics.area_b
    floor = case.ASSUMPTIONS["vapour_pressure_pa"]["value"] / 1e5
    # the dip is the output piston's force balance: the pendulum pulls the column through the
    # series spring against the return element, so less return force lowers p by 1/A
    slope = (v - v_alt) / (f0 - PRETENSION_TRIED)          # bar per N of pretension
    needed = f0 - (v - bound) / slope if slope > 0 else float("nan")
    explained = v_alt < bound and slope > 0 and v_alt > floor
    return Outcome(value=v, explained=explained, explanation=(
        f"minimum absolute output pressure {v:.3f} bar at t = {run['t_min_pressure']:.3f} s of the "
        f"{FASTEST_STEP:g} s step (vapour floor {floor:.3f} bar); largest cavity "
        f"{run['cavity'] * 1e6:.2f} cm^3. The dip comes just before the velocity peak of the "
        "input piston, as in the paper. It is the output piston's force balance: the pendulum "
        "pulls the column through the series spring against the return element, so every N of "
        f"return force less lowers it by 1/A = {1e-5 / area:.4f} bar (A = {area * 1e4:.2f} "
        f"cm^2). With the return pretension at {PRETENSION_TRIED:g} N instead of the assumed "
        f"{f0:g} N (unstated: 57.2 N of pendulum weight + 2 x 10 N assumed seal break-away, "
        f"rounded up) the dip is {v_alt:.3f} bar ({(v - v_alt) / (f0 - PRETENSION_TRIED):.4f} "
        f"bar/N, the 1/A above); the paper's 'almost below 0 bar' (< {bound:g} bar) needs a "
        f"pretension below {needed:.1f} N, {f0 - needed:.1f} N ({100 * (f0 - needed) / f0:.0f} %) "
        "under our assumption (or as much less output-seal friction): the difference is within the "
        "unstated return element and seal values, not a property of the model"),
        details=dict(cavity=run["cavity"], min_pressure_at_pretension_tried=v_alt,
                     pretension_tried=PRETENSION_TRIED, pretension_needed=needed,
                     bar_per_newton=slope))


def _return_force(ws):
    v = float(return_force(PREHYDRA_RETURN_ELEMENT, KNEE_STROKE))
    need = KNEE_SWING_RETURN_FORCE_REQUIREMENT
    return Outcome(value=v, explanation=(
        f"f_1 + f_2 at the {1000 * KNEE_STROKE:.0f} mm knee stroke (Table I): {v:.0f} N; {need:g} N "
        f"is reached at {1000 * _x_at(need):.0f} mm (pretension "
        f"{case.ASSUMPTIONS['return_pretension_n']['value']:g} N assumed)"))


def _x_at(f):
    xs = np.linspace(0, 0.16, 16001)
    return float(xs[np.argmax(return_force(PREHYDRA_RETURN_ELEMENT, xs) >= f)])


def _weight(ws):
    q = PREHYDRA_INITIAL_ANGLE       # the pendulum at rest on the retracted actuator (Sec. VI-A)
    v = float(PREHYDRA_PENDULUM.gravity_gain * np.sin(q) / moment_arm(PREHYDRA_KNEE, q))
    return Outcome(value=v, explanation=(
        f"m g l sin({q:g})/r({q:g}) = {v:.1f} N with r = {moment_arm(PREHYDRA_KNEE, q) * 1000:.1f} mm "
        "of the assumed geometry"))


def _rot_stiffness(ws):
    k, r = case.PREHYDRA.series_spring.stiffness, AVERAGE_ARM
    return Outcome(value=k * r ** 2, explanation=f"k r^2 = {k / 1e3:g} kN/m x ({r:.3f} m)^2")


_reg("prehydra_weight_on_actuator", "Sec. VI-A", "pendulum weight on the actuator at -43.8 deg",
     "N", _weight, tolerance=0.05, how="m g l sin(theta)/r(theta), assumed h, d")
_reg("prehydra_rotational_stiffness", "Sec. III-B", "rotational series stiffness at 110 mm",
     "N m/rad", _rot_stiffness, tolerance=0.02, how="k r^2")
_reg("prehydra_fig3_return_force", "Fig. 3, Sec. III-A", f"return force at the "
     f"{1000 * KNEE_STROKE:.0f} mm knee stroke vs the {KNEE_SWING_RETURN_FORCE_REQUIREMENT:g} N "
     "swing requirement", "N", _return_force, check="greater", how="ReturnElement law")
_reg("prehydra_fig8_antiresonance", "Fig. 8, Sec. IV-A", "force-plant anti-resonance", "Hz",
     _antires, tolerance=0.10, how=f"linearized u_v -> F_out at {_ANGLE}, constant r = "
     f"{1000 * AVERAGE_ARM:.0f} mm")
_reg("prehydra_fig8_antiresonance_spread", "Fig. 8", "relative spread of the anti-resonance over "
     f"{_ARMS_MM} ('not much' influenced)", "-", _antires_spread, check="less",
     how="six constant moment arms")
# Sec. V: the eigenfrequency "between 3 and 10 Hz changes significantly" over the moment arms:
# a range, so the shortest arm's resonance must not be below 3 Hz nor the longest's above 10 Hz
# (it was checked as 3 Hz +- 10 % and 10 Hz +- 10 %)
_reg("prehydra_fig8_resonance_60mm", "Fig. 8, Sec. V", "force-plant resonance at r = 60 mm "
     "(inside 'between 3 and 10 Hz': not below 3 Hz)", "Hz", _resonance(PROTOCOL["moment_arms"][0]),
     check="greater", how="linearized u_v -> F_out, constant r")
_reg("prehydra_fig8_resonance_185mm", "Fig. 8, Sec. V", "force-plant resonance at r = 185 mm "
     "(inside 'between 3 and 10 Hz': not above 10 Hz)", "Hz", _resonance(PROTOCOL["moment_arms"][-1]),
     check="less", how="linearized u_v -> F_out, constant r")
_reg("prehydra_fig10_fixed_load_band", "Fig. 10", "fixed-load plant differs up to about", "Hz",
     _fixed_band, tolerance=0.10,
     how=f"highest f with |20 log(G_pend/G_fixed)| > 3 dB at {_ANGLE}")
_reg("prehydra_force_crossover", "Sec. IV-B", f"force-loop bandwidth (crossover) at {_ANGLE}",
     "Hz", _force_crossover, tolerance=0.10, how="first |C_F G| = 1 crossing in 5-200 Hz")
_reg("prehydra_force_phase_margin", "Sec. IV-B", f"force-loop phase margin at {_ANGLE}",
     "deg", _force_pm, tolerance=0.10, how="phase of C_F G at that crossover")
_reg("prehydra_motion_crossover", "Sec. IV-C, Fig. 9", "motion-loop bandwidth (crossover)", "Hz",
     _motion("fc"), tolerance=0.10, how="C_theta x (F_ref -> theta_p with C_F closed)")
_reg("prehydra_motion_phase_margin", "Sec. IV-C", "motion-loop phase margin", "deg",
     _motion("pm"), tolerance=0.10, how="same loop")
_reg("prehydra_fig14_mae_5p5hz", "Fig. 14, Sec. VI-A", "zero-force tracking MAE at 5.5 Hz", "N",
     _mae(5.5), tolerance=0.10, how="sampled force loop, imposed sinusoidal pendulum motion "
     "(PROTOCOL range)")
_reg("prehydra_fig14_mae_grows_with_frequency", "Fig. 14", "MAE(5.5 Hz) / MAE(1 Hz) (grows with "
     "frequency)", "-", _mae_trend, check="greater", how="same runs at 1, 3, 5.5 Hz")
_reg("prehydra_fig15_simulated_inside_model_band", "Fig. 15", "fraction of simulated impedances "
     "inside the constant-arm model band", "-", _inside_band, tolerance=0.0,
     how="nonlinear sampled runs of Fig. 14 vs linearized theta_p -> F_out at 60 and 185 mm")
for _ts in PROTOCOL["step_times"]:
    _reg(f"prehydra_fig16_ref_velocity_{_ts:g}s", "Sec. VI-B", f"peak reference velocity, "
         f"t_step = {_ts:g} s", "rad/s", _ref_velocity(_ts), tolerance=0.02,
         how="skewed-sine formula")
for _ts in PROTOCOL["step_times"]:
    _reg(f"prehydra_fig16_actuator_velocity_{_ts:g}s", "Sec. VI-B", f"peak actuator velocity, "
         f"t_step = {_ts:g} s", "m/s", _act_velocity(_ts), tolerance=0.05,
         how="r(theta_r) x reference velocity")
_reg("prehydra_fig16_step_for_0892", "Sec. VI-B", "step time giving the "
     f"{REQUIRED_ACTUATOR_VELOCITY:g} m/s requirement",
     "s", _step_for_required, tolerance=0.05, how="root of the peak actuator velocity")
_reg("prehydra_fig16_overshoot_0p35s", "Fig. 16, Sec. VI-B", "overshoot at t_step = 0.35 s ('a few "
     "degrees')", "deg", _overshoot, check="less", how="simulated motion control")
_reg("prehydra_fig16_min_pressure_0p35s", "Fig. 16, Sec. VI-B", "minimum absolute pressure at "
     "t_step = 0.35 s ('almost below 0 bar')", "bar", _min_pressure, check="less",
     how="simulated motion control, output-cylinder pressure")


# ------------------------------------------------------------------------ joint readings
#: The rows the unstated values move (and those they might break), read jointly.
READING_TARGETS = (
    "prehydra_fig3_return_force", "prehydra_fig8_antiresonance", "prehydra_fig8_resonance_60mm",
    "prehydra_fig8_resonance_185mm", "prehydra_fig10_fixed_load_band",
    "prehydra_force_crossover", "prehydra_force_phase_margin", "prehydra_motion_crossover",
    "prehydra_motion_phase_margin", "prehydra_fig14_mae_5p5hz",
    "prehydra_fig16_overshoot_0p35s", "prehydra_fig16_min_pressure_0p35s")
#: The targets the linear analyses give (the joint fit's, cheap to evaluate).
LINEAR_TARGETS = READING_TARGETS[1:9]


def _keys(values: dict):
    """(key of the linear analyses, key of the nonlinear runs) for ``values`` (name -> value):
    the values that differ from the documented ones, None where none does."""
    diff = tuple((n, float(values[n])) for n in UNSTATED
                 if n in values and float(values[n]) != UNSTATED[n]["documented"])
    lin = tuple(x for x in diff if x[0] not in NONLINEAR_ONLY)
    return lin or None, diff or None


def reading_output(ws, target_id: str, values: dict) -> float:
    """The model value of the row ``target_id`` (:data:`READING_TARGETS`) with the unstated
    ``values`` (name -> value; the others documented), by the row's own computation (the runs
    cached in the Workspace)."""
    lin, full = _keys(values)
    r0 = _design_arm()
    if target_id == "prehydra_fig3_return_force":
        P = variant(case.PREHYDRA, full)
        return float(return_force(P.return_element, KNEE_STROKE))
    if target_id == "prehydra_fig8_antiresonance":
        a = fr.antiresonances(ws.plant(AVERAGE_ARM, "pendulum", lin), 0.2, 3.0)
        return a[0][0] if a else float("nan")
    if target_id in ("prehydra_fig8_resonance_60mm", "prehydra_fig8_resonance_185mm"):
        arm = PROTOCOL["moment_arms"][0 if target_id.endswith("60mm") else -1]
        return fr.resonances(ws.plant(arm, "pendulum", lin), 1.0, 30.0)[0][0]
    if target_id == "prehydra_fig10_fixed_load_band":
        f, q = _band_ratio(ws, lin)
        return _band_edge(f, np.abs(20 * np.log10(np.abs(q))), 3.0)
    if target_id in ("prehydra_force_crossover", "prehydra_force_phase_margin"):
        fc, pm = ws.force_loop(r0) if lin is None else ws.force_loop(r0, lin)
        return fc if target_id == "prehydra_force_crossover" else pm
    if target_id in ("prehydra_motion_crossover", "prehydra_motion_phase_margin"):
        fc, pm = ws.motion_loop(r0) if lin is None else ws.motion_loop(r0, lin)
        return fc if target_id == "prehydra_motion_crossover" else pm
    if target_id == "prehydra_fig14_mae_5p5hz":
        f_hz = PROTOCOL["excitation_frequencies"][-1]
        return (ws.tracking_run(f_hz) if full is None else ws.tracking_run(f_hz, values=full))["mae"]
    if target_id in ("prehydra_fig16_overshoot_0p35s", "prehydra_fig16_min_pressure_0p35s"):
        run = ws.motion_run(FASTEST_STEP) if full is None else ws.motion_run(FASTEST_STEP,
                                                                            values=full)
        return (run["overshoot_deg"] if target_id == "prehydra_fig16_overshoot_0p35s"
                else run["min_pressure"] / 1e5)
    raise KeyError(f"reading_output(): no computation for {target_id!r}: must be one of "
                   f"{READING_TARGETS}")


def _targets(ids=READING_TARGETS):
    from analysis.calibrate import Target
    return [Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
            for c in map(claim, ids)]


def _fmt_value(name, v):
    u = UNSTATED[name]
    return f"{u['symbol']} = {v * u['scale']:.3g} {u['unit']}"


#: The rows whose conflict the joint fit resolves as far as the bounds allow (cheap: one force
#: loop per evaluation); every reading is then evaluated on all of :data:`READING_TARGETS`.
FIT_TARGETS = ("prehydra_force_crossover", "prehydra_force_phase_margin")


def _needed_names(target_id):
    """The unstated values whose one value :func:`joint_readings` seeks for ``target_id``."""
    if target_id == "prehydra_fig16_min_pressure_0p35s":
        return ("return_pretension",)
    if target_id in LINEAR_TARGETS:
        return tuple(n for n in UNSTATED if n not in NONLINEAR_ONLY)
    return ("fluid_bulk_modulus",)


@functools.lru_cache(maxsize=None)
def _joint_readings_cached(ws):
    from analysis.calibrate import compare_readings, fit, value_needed
    targets = _targets()
    by_id = {t.id: t for t in targets}
    doc = {n: u["documented"] for n, u in UNSTATED.items()}

    def evaluate(v):
        return {t.id: reading_output(ws, t.id, v) for t in targets}
    base = compare_readings(evaluate, targets, {"documented set": doc})[0]
    # the one value of one unstated value that reproduces each row the documented set misses
    needed = {}
    for t in targets:
        if base.within[t.id]:
            continue
        for n in _needed_names(t.id):
            if n == "return_pretension":
                # the row's own reading: the pressure falls by 1/A per N of pretension less
                d = _min_pressure(ws).details
                x = d["pretension_needed"]
                seen = {doc[n]: base.outputs[t.id],
                        d["pretension_tried"]: d["min_pressure_at_pretension_tried"]}
            else:
                x, seen = value_needed(lambda v, t=t: {t.id: reading_output(ws, t.id, v)}, t, n,
                                       unstated_bounds(n), base=doc, rtol=0.02, max_evals=8)
            needed[(t.id, n)] = (x, seen)
    # the force loop's two numbers jointly over both linear values (one loop per evaluation)
    fit_t = [by_id[i] for i in FIT_TARGETS]
    lin_names = [n for n in UNSTATED if n not in NONLINEAR_ONLY]
    jf = fit(lambda v: {t.id: reading_output(ws, t.id, v) for t in fit_t}, fit_t,
             {n: unstated_bounds(n) for n in lin_names}, {n: doc[n] for n in lin_names},
             fixed={n: doc[n] for n in NONLINEAR_ONLY}, max_nfev=20, diff_step=0.02)
    readings = {"documented set": doc}
    for (tid, n), (x, _) in needed.items():
        if x is not None:
            readings[f"{_fmt_value(n, x)} ({tid} alone)"] = dict(doc, **{n: x})
    # the fitted set, with the pretension the pressure dip needs there (the row's 1/A slope)
    fitted = dict(jf.values)
    dip = by_id["prehydra_fig16_min_pressure_0p35s"]
    slope = _min_pressure(ws).details["bar_per_newton"]
    p_fit = reading_output(ws, dip.id, fitted)
    f0 = fitted["return_pretension"] - (p_fit - dip.published) / slope
    lo, hi = unstated_bounds("return_pretension")
    fitted["return_pretension"] = float(min(max(f0, lo), hi))
    readings["joint fit of the force loop, F_0 for the dip there"] = fitted
    rows = compare_readings(evaluate, targets, readings)
    return dict(targets=targets, rows=rows, needed=needed, fit=jf, fitted=fitted,
                dip_at_fit_before=p_fit, pretension_for_dip_at_fit=f0)


def joint_readings(ws) -> dict:
    """The unstated values of :data:`UNSTATED` (effective fluid bulk modulus, drive velocity-loop
    crossover, return pretension) read jointly against the rows they move
    (:data:`READING_TARGETS`): the documented set, each value one row needs alone
    (:func:`analysis.calibrate.value_needed`), and a joint fit of the linear rows
    (:func:`analysis.calibrate.fit`, a front of :func:`analysis.identify.identify` with the rows
    as a ``TargetRecord``; ``fit.identification`` holds identify's result) with the pretension the pressure dip needs at it. The main
    verdicts stay on the documented set (``diagrams.cases.prehydra.ASSUMPTIONS``)."""
    return _joint_readings_cached(ws)


def _num(x):
    """A model or published number as the rows print it (4 significant digits)."""
    return f"{x:.4g}"


def _breaks(row, base):
    """The targets ``base`` (the documented reading) reproduces and ``row`` does not."""
    return [t for t, ok in base.within.items() if ok and not row.within[t]]


def _readings_section(ws):
    """The report section "Joint readings of the unstated values" (:func:`joint_readings`)."""
    from analysis.calibrate import within
    d = joint_readings(ws)
    ts, rows, jf = d["targets"], d["rows"], d["fit"]
    base = rows[0]
    sign = {"less": "< ", "greater": "> ", "approx": ""}
    f_pub = published("prehydra_force_crossover")
    rule = CASCADE_FACTOR * f_pub

    def values_text(v):
        return ", ".join(_fmt_value(n, v[n]) for n in UNSTATED)
    legend = [f"- **R{k}** {r.name}: {values_text(r.values)}" for k, r in enumerate(rows)]
    head = "| row (published) | " + " | ".join(f"R{k}" for k in range(len(rows))) + " |"
    tab = [head, "|" + "---|" * (len(rows) + 1)]
    for t in ts:
        tab.append(f"| {t.id} ({sign[t.check]}{t.published:g}) | " + " | ".join(
            _num(r.outputs[t.id]) + (" ok" if r.within[t.id] else "") for r in rows) + " |")
    tab.append("| reproduced | " + " | ".join(f"{r.n_within}/{len(ts)}" for r in rows) + " |")
    tab.append(f"| {UNSTATED['velocity_bandwidth']['symbol']} >= {CASCADE_FACTOR:g} x "
               f"{f_pub:g} Hz (cascade rule) | " + " | ".join(
                   "yes" if r.values["velocity_bandwidth"] >= rule else "no" for r in rows) + " |")
    # the value of each unstated value that one row needs alone
    need = ["| row (published) | documented | " + " | ".join(
        f"{u['symbol']} needed alone" for u in UNSTATED.values()) + " |",
        "|" + "---|" * (len(UNSTATED) + 2)]
    for t in ts:
        if base.within[t.id]:
            continue
        cells = []
        for n, u in UNSTATED.items():
            if (t.id, n) not in d["needed"]:
                cells.append("-")
                continue
            x, seen = d["needed"][(t.id, n)]
            if x is not None:
                cells.append(_fmt_value(n, x).split(" = ")[1])
                continue
            lo, hi = unstated_bounds(n)
            near = min(seen, key=lambda v: abs(np.log(seen[v] / t.published)))
            cells.append(f"none in {lo * u['scale']:.3g}-{hi * u['scale']:.3g} {u['unit']} "
                         f"(model {_num(min(seen.values()))}-{_num(max(seen.values()))}; "
                         f"nearest {_num(seen[near])} at {near * u['scale']:.3g} {u['unit']}"
                         + (", within tolerance" if within(seen[near], t) else "") + ")")
        need.append(f"| {t.id} ({sign[t.check]}{t.published:g}) | {_num(base.outputs[t.id])} | "
                    + " | ".join(cells) + " |")
    # which reading reproduces what, and what each alternative breaks
    n_best = max(r.n_within for r in rows)
    best = [f"R{k}" for k, r in enumerate(rows) if r.n_within == n_best]
    never = [t.id for t in ts if not any(r.within[t.id] for r in rows)]
    spans = {t: (min(r.outputs[t] for r in rows), max(r.outputs[t] for r in rows))
             for t in never}
    floor = case.ASSUMPTIONS["vapour_pressure_pa"]["value"] / 1e5
    dip_id = "prehydra_fig16_min_pressure_0p35s"
    on_floor = []
    for k, r in enumerate(rows):
        if r.outputs[dip_id] <= 1.01 * floor:
            full = _keys(r.values)[1]
            run = ws.motion_run(FASTEST_STEP) if full is None else ws.motion_run(FASTEST_STEP,
                                                                                values=full)
            on_floor.append(f"R{k} (largest cavity {run['cavity'] * 1e6:.2f} cm^3)")
    broken = []
    for k, r in enumerate(rows[1:], 1):
        b = _breaks(r, base)
        cascade = r.values["velocity_bandwidth"] < rule
        if b or cascade:
            broken.append(f"R{k} breaks " + ", ".join(
                [f"{t} ({_num(r.outputs[t])})" for t in b]
                + ([f"the cascade rule ({_fmt_value('velocity_bandwidth', r.values['velocity_bandwidth'])}"
                    f" < {rule:g} Hz)"] if cascade else [])))
    fit_txt = (f"The joint fit of {' and '.join(FIT_TARGETS)} over "
               + " and ".join(f"{UNSTATED[n]['symbol']} in {unstated_bounds(n)[0] * UNSTATED[n]['scale']:.3g}-"
                              f"{unstated_bounds(n)[1] * UNSTATED[n]['scale']:.3g} {UNSTATED[n]['unit']}"
                              for n in jf.pulls)
               + f" ({jf.nfev} evaluations) ends at "
               + ", ".join(_fmt_value(n, jf.values[n]) + (
                   " (at its bound)" if min(abs(np.log(jf.values[n] / b))
                                            for b in unstated_bounds(n)) < 1e-3 else "")
                   for n in jf.pulls)
               + ": " + ", ".join(f"{t} {_num(jf.outputs[t])} ({jf.residuals[t]:+.3f} log-ratio"
                                 + (", ok" if jf.within[t] else "") + ")" for t in FIT_TARGETS)
               + "; at it " + "; ".join(
                   f"{UNSTATED[n]['symbol']} up would help {', '.join(p['up']) or 'none'} and "
                   f"down {', '.join(p['down']) or 'none'}" for n, p in jf.pulls.items())
               + (". Conflicts left: " + "; ".join(f"{a} vs {b} on {n}" for n, a, b in jf.conflicts)
                  if jf.conflicts else ", none left unresolved") + ". There the dip is "
               f"{d['dip_at_fit_before']:.3f} bar with the documented pretension, and the < "
               f"{published('prehydra_fig16_min_pressure_0p35s'):g} bar needs "
               f"F_0 = {d['pretension_for_dip_at_fit']:.1f} N (the row's 1/A slope), which R"
               f"{len(rows) - 1} uses.")
    txt = (f"The values the paper leaves out that move these rows are the coolant's effective bulk "
           f"modulus ({UNSTATED['fluid_bulk_modulus']['reason']}), the drive's velocity-loop "
           f"crossover ({UNSTATED['velocity_bandwidth']['reason']}) and the return pretension "
           f"({UNSTATED['return_pretension']['reason']}); the pretension, a constant force, enters "
           "only the nonlinear runs. Every row is computed by its own computation with the "
           f"reading's values. The documented set R0 reproduces {base.n_within} of {len(ts)}. "
           + ("One reading reproduces all: " if n_best == len(ts) else
              "No reading reproduces all; the best reproduce ") + f"{n_best} ({', '.join(best)}). "
           + ("Never reproduced: " + "; ".join(
               f"{t} ({_num(lo)}-{_num(hi)} over the readings)" for t, (lo, hi) in spans.items())
              + (" (the anti-resonance is set by the stated m, l, J alone)"
                 if "prehydra_fig8_antiresonance" in never else "") + ". " if never else "")
           + "What pulls against what: " + "; ".join(broken) + " (the cascade rule: the paper's "
           "rule of thumb the documented velocity loop follows, "
           "`diagrams.cases.prehydra.ASSUMPTIONS['velocity_loop']`)"
           + (f"; in {', '.join(on_floor)} the pressure dip meets its bound by sitting on the "
              f"vapour floor ({floor:.3f} bar)" if on_floor else "")
           + ". " + fit_txt
           + " The main verdicts stay on the documented set.")
    return ("### Joint readings of the unstated values\n\n" + txt + "\n\n" + "\n".join(legend)
            + "\n\n" + "\n".join(tab) + "\n\nThe value one row needs alone (the others "
            "documented; `analysis.calibrate.value_needed`, bisection within the bounds; F_0 by "
            "the min-pressure row's own 1/A slope):\n\n" + "\n".join(need))


# ------------------------------------------------------------------------ figures
def write_figures_and_tables(ws, out_dir):
    figs = draw_figures(ws, out_dir, fast=FAST)
    anti = _antires_all(ws)[AVERAGE_ARM]
    res = [fr.resonances(ws.plant(r0), 1.0, 30.0)[0][0]
           for r0 in (PROTOCOL["moment_arms"][0], PROTOCOL["moment_arms"][-1])]
    return dict(intro=("PREHydrA knee actuator on the pendulum set-up. Model values the paper leaves "
                       "out: `diagrams.cases.prehydra.ASSUMPTIONS`; protocols: "
                       "`diagrams.cases.prehydra.PROTOCOL`. The anti-resonance is the pendulum "
                       f"on gravity ({anti:.2f} Hz, any moment arm); the resonance is the pendulum "
                       f"inertia on the series spring through r ({res[0]:.1f}-{res[1]:.1f} Hz over "
                       f"{_ARMS_MM})."),
                sections=["#### Constant-force experiments (Fig. 14, 0 Hz)\n\n| F_ref [N] | "
                          "equilibrium angle [deg] |\n|---|---|\n" + "\n".join(
                              f"| {F:g} | {np.degrees(q):.1f} |"
                              for F, q in constant_force_angles().items()),
                          "#### Figures\n\n" + "\n".join(f"![{n}]({n})" for n in figs),
                          _readings_section(ws),
                          assumptions_section(case)],
                json=dict(figures=figs))
