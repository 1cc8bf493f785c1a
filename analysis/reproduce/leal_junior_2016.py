"""Claims of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison" (2016, DOI 10.5772/63573), and how we compare each.

The paper's numbers, our readings of its ambiguous values and the set-ups are the case
:mod:`diagrams.cases.leal_junior_2016` (keys of its ``SETUPS``):

``esea_s2`` / ``hsea_s3``
    Sections 2.3 and 3.3: Tables 1 and 3 with the load interface. The ESEA runs the Table 2
    gains. The HSEA runs the gains of the paper's own tuning method (Sec. 2.3, same
    specification) on the Table 3 plant: with the Table 4 gains its loop is unstable for every
    valve flow gain that gives more than ~10 Hz (``hsea_flow_gain_inference``, which infers
    the flow gain from the Sec. 3.3 claims with the Table 4 gains and shows that none fits).
``esea_s4`` / ``hsea_s4``
    Section 4: spring 3.336e3 kN/m in both, load stiffness and damping left out (output locked,
    Fig. 23; the impedance variant imposes the load motion, Fig. 24). Section 4 gives no gains:
    the paper's own tuning method (same specifications) is applied to the Section 4 plant, and
    the Table 2/4 gains are kept only when it has no admissible solution (the report says which).

This module registers the claims (published values from the case's ``PUBLISHED``) and compares:
our values come from the shared computations of
:class:`analysis.workspaces.leal_junior_2016.Workspace` (where the metrics are defined) and the
readings of :mod:`analysis.reproduce.leal_junior_2016_readings`; the figures and tables are drawn
by :mod:`analysis.reproduce.leal_junior_2016_figures`.
"""

from __future__ import annotations

import control
import numpy as np

from analysis.frequency import margins, phase_at, resonances
from analysis.metrics import dynamic_range, min_resolvable_force, power_density
from analysis.reproduce.leal_junior_2016_figures import write_figures_and_tables
from analysis.reproduce.leal_junior_2016_readings import (esea_alternatives, esea_s4_modes,
                                                          esea_s4_slow_tail, esea_step_inverse,
                                                          esea_tuning_inverse,
                                                          hsea_flow_gain_inference,
                                                          hsea_s4_reference_spec, placed_pair)
from analysis.reproduce.registry import Claim, Outcome, register
from analysis.workspaces.leal_junior_2016 import Workspace, fmt
from diagrams.cases import leal_junior_2016 as leal
from drake_actuators.control.pid import pid_transfer_function
from drake_actuators.electrical.dc_motor import DCMotor

__all__ = ["PAPER", "Workspace", "write_figures_and_tables"]

PAPER = leal.PAPER


def _details(m):
    return {k: v for k, v in m.items()}


def _crossover_hz(ws, key):
    kind, p, _ = ws.setup(key)
    return margins(control.series(pid_transfer_function(p.gains), ws.plant(key)))["gain_crossover_hz"]


def _freq_row(key, field):
    def compute(ws):
        m = ws.metrics(key)
        value = m[field]
        kind, p, source = ws.setup(key)
        if kind == "hsea" and not m["stable"]:
            text, det = ws.hsea_diagnosis(key)
            return Outcome(value=value, explanation=text, explained=True, details=dict(m, **det))
        if not m["stable"]:
            return Outcome(value=value, explanation=(
                f"the closed loop with the {source} gains is unstable (largest pole real part "
                f"{m['max_real_pole']:.3g} 1/s)"), details=_details(m))
        expl, explained = _freq_explanation(ws, key, field, m, value)
        if field == "resonance_hz" and key == "esea_s4" and not np.isfinite(value):
            # no peak and no lightly damped pole: the row's number is the undamped natural
            # frequency of the plant's one mechanical mode (HOW_RES_S4), the frequency at which
            # a resonance of this set-up would sit if it were not overdamped
            value = esea_s4_modes(ws)["mode_hz"]
            expl = (f"no |F/F_ref| peak and no closed-loop pole with zeta < 0.3: the value is the "
                    f"undamped natural frequency of the plant's one mechanical mode, "
                    f"{fmt(value)} Hz (overdamped). " + expl)
        return Outcome(value=value, explanation=expl, explained=explained, details=_details(m))
    return compute


def _freq_explanation(ws, key, field, m, value):
    kind, p, source = ws.setup(key)
    if kind == "hsea":
        return _hsea_freq_explanation(ws, key, field, m, value)
    wc = _crossover_hz(ws, key)
    paper_bw = {"esea_s2": 40.0, "esea_s4": 40.0, "hsea_s3": 100.0, "hsea_s4": 30.0}[key]
    if field == "bandwidth_hz":
        close = abs(wc - paper_bw) <= 0.1 * paper_bw
        extra = ""
        if key == "esea_s4" and not close:
            extra = (f" ({100 * (wc / paper_bw - 1):+.1f} %): the method places the crossover where "
                     "eqs. (9)-(10) meet on the Sec. 4 plant, and Sec. 4 gives no gains to compare; "
                     "cause of the difference not found")
        return (f"gains: {source}. Our -3 dB frequency of |F/F_ref| is {fmt(value)} Hz; the open-loop "
                f"gain crossover is {fmt(wc)} Hz" + (
                    f", within 10 % of the paper's {paper_bw:g} Hz: the paper's 'frequency band' is the "
                    "crossover the tuning places, not the closed loop's -3 dB point (|F/F_ref| stays "
                    "near 0 dB well past the crossover when the phase margin is 60 deg)" if close else
                    f", also not the paper's {paper_bw:g} Hz" + extra)), close
    if field == "phase_lag_deg":
        lag_paper_f = float(-phase_at(ws.closed_loop(key), paper_bw, f_start=1e-3))
        mg = margins(control.series(pid_transfer_function(p.gains), ws.plant(key)))
        lag_open = 180.0 - mg["phase_margin_deg"]
        text = (f"gains: {source}. Lag {fmt(value)} deg at our {fmt(m['bandwidth_hz'])} Hz "
                f"bandwidth, {fmt(lag_paper_f)} deg at the paper's {paper_bw:g} Hz")
        if key != "esea_s2":
            return text, False
        # the reading that explains the bandwidth row: Fig. 15's "frequency band" is the
        # crossover of the loop C G, and its phase there is the loop's
        explained = abs(wc - paper_bw) <= 0.1 * paper_bw and lag_open > 90.0
        return (text + f". Read as the bandwidth row reads Fig. 15 (its 40 Hz 'frequency band' is "
                f"the crossover of the loop C G, {fmt(wc)} Hz), the phase 'greater than 90 deg at "
                f"40 Hz' is the loop's: C G lags {lag_open:.1f} deg at its {fmt(wc)} Hz crossover "
                f"(phase margin {mg['phase_margin_deg']:.1f} deg; the method's 60 deg margin means "
                "a 120 deg lag at the crossover by construction), greater than 90 deg as published"
                ), explained
    text = (f"gains: {source}. |F/F_ref| peaks (>= 1 dB): "
            f"{', '.join(f'{f:.3g} Hz' for f, _ in m.get('peaks', [])) or 'none'}; least-damped "
            f"closed-loop pole at {fmt(m.get('least_damped_hz'))} Hz (zeta "
            f"{fmt(m.get('least_damped_zeta'), 2)})")
    if key == "esea_s4" and not m.get("peaks"):
        modes = esea_s4_modes(ws)
        return (text + f" (the pair the method places, |p1| = "
                f"{abs(complex(*placed_pair(leal.TUNING_SPEC['settling_time']))) / (2 * np.pi):.1f} Hz). "
                + modes["text"] + ": the Sec. 4 ESEA as the paper sets it up has no resonance, "
                "and the paper's 'above 100 Hz' needs the arm (Sec. 2's 259 Hz mode)"), True
    return text, False





def _hsea_common(ws, key):
    """The sentence every HSEA row shares: why the gains are not Table 4's."""
    inf = hsea_flow_gain_inference(ws)
    return (f"Table 4's gains are stable on the Table 3 plant only for a valve flow gain K_Q < "
            f"{inf['kq_stable_max']:.3g} m^3/s/V, where the bandwidth is at most "
            f"{max(m['bandwidth_hz'] for _, m in inf['grid']):.3g} Hz and no Sec. 3.3 claim is met "
            "(valve flow gain table); the gains of the paper's method on our plant scale as 1/K_Q, "
            "so this loop does not depend on the unstated K_Q")


def _hsea_freq_explanation(ws, key, field, m, value):
    kind, p, source = ws.setup(key)
    wc = _crossover_hz(ws, key)
    paper_bw = {"hsea_s3": 100.0, "hsea_s4": 30.0}[key]
    peaks = m.get("peaks", [])
    big = max(peaks, key=lambda q: q[1]) if peaks else None
    s3 = key == "hsea_s3"
    head = f"gains: {source}. "
    tail = (". " + _hsea_common(ws, key)) if s3 else ""
    if not s3 and field != "resonance_hz":
        c, ref = hsea_s4_reference_spec(ws)
        if c is not None:
            tail = (". Sec. 4 gives no gains and its HSEA time response (12 %, 0.07 s) is the "
                    "reference work's HSEA that Sec. 2.3 quotes; the method with that "
                    f"specification on this plant (crossover {c.crossover_frequency / (2 * np.pi):.3g}"
                    f" Hz) gives bandwidth {fmt(ref['bandwidth_hz'])} Hz, lag "
                    f"{fmt(ref['phase_lag_deg'])} deg, overshoot {fmt(ref['linear_overshoot'])} % "
                    f"and settling {fmt(ref['linear_settling'])} s (linear)")
    if field == "bandwidth_hz":
        return (head + f"Our -3 dB frequency of |F/F_ref| is {fmt(value)} Hz ({value / paper_bw:.2f} "
                f"x the paper's {paper_bw:g} Hz); the open-loop gain crossover the method places is "
                f"{fmt(wc)} Hz" + tail), True
    if field == "phase_lag_deg":
        lag_paper_f = float(-phase_at(ws.closed_loop(key), paper_bw, f_start=1e-3))
        lag_wc = float(-phase_at(ws.closed_loop(key), wc, f_start=1e-3))
        return (head + f"Lag {fmt(value)} deg at our {fmt(m['bandwidth_hz'])} Hz bandwidth, "
                f"{fmt(lag_wc)} deg at the {fmt(wc)} Hz crossover, {fmt(lag_paper_f)} deg at the "
                f"paper's {paper_bw:g} Hz" + tail), True
    # resonance
    pa = leal.HSEA_ASSUMPTIONS
    kh = (4 * leal.LEAL_JUNIOR_2016_HSEA_BULK_MODULUS * leal.LEAL_JUNIOR_2016_HSEA_AREA ** 2
          / leal.LEAL_JUNIOR_2016_HSEA_FLUID_VOLUME)
    k1 = p.spring.stiffness
    mp = pa["piston_side_mass_kg"]["value"]
    f_piston = np.sqrt((k1 + kh) / mp) / (2 * np.pi)
    f_spring = np.sqrt(k1 / mp) / (2 * np.pi)
    text = (head + "|F/F_ref| peaks (>= 1 dB): "
            + (", ".join(f"{f:.4g} Hz ({d:+.1f} dB)" for f, d in peaks) or "none")
            + f" (least-damped closed-loop pair {fmt(m.get('least_damped_hz'))} Hz, zeta "
            f"{fmt(m.get('least_damped_zeta'), 2)}); the row takes the highest-frequency one, "
            f"{fmt(value)} Hz")
    if s3:
        f_arm = np.sqrt((pa["load_stiffness_n_per_m"]["value"] + k1) / pa["arm_mass_kg"]["value"]) / (2 * np.pi)
        m_needed = (k1 + kh) / (2 * np.pi * 1100.0) ** 2
        text += (f": the arm M on K_L + K_1, sqrt((K_L + K_1)/M) = {f_arm:.4g} Hz, 45 dB down. The "
                 f"largest peak, {big[0]:.4g} Hz ({big[1]:+.1f} dB), is the piston mode sqrt((K_1 + "
                 f"4 beta A^2/V_t)/m) = {f_piston:.4g} Hz (oil column 4 beta A^2/V_t = {kh:.3g} N/m); "
                 f"the paper's 1100 Hz is sqrt(K_1/m) = {f_spring:.4g} Hz, the spring without the oil "
                 f"column, or the piston mode with m = {m_needed:.2g} kg instead of Table 3's 1.5 kg "
                 "(more than the whole 1.5 kg actuator). Neither peak depends on K_Q or the gains")
        return text, True
    text += (f": the piston mode sqrt((K + 4 beta A^2/V_t)/m) = {f_piston:.4g} Hz with the Sec. 4 "
             f"spring K = {k1:.4g} N/m (output locked). The method's first admissible "
             "specification leaves this mode barely damped: the loop is at the edge of stability "
             "there (the specified 0.02 s is not admissible because it is unstable there)")
    return text, True


def _step_row(key, field):
    def compute(ws):
        kind, p, source = ws.setup(key)
        info, res, msg = ws.step(key)
        m = ws.metrics(key)
        if info is None:
            if kind == "hsea":
                text, det = ws.hsea_diagnosis(key)
                return Outcome(value=float("nan"), explanation=f"{msg}; {text}", explained=True,
                               details=dict(m, **det))
            return Outcome(value=float("nan"), explanation=msg, details=_details(m))
        value = info[field]
        if kind == "hsea":
            return _hsea_step_outcome(ws, key, field, info, m, source)
        text = (f"gains: {source}. Sampled nonlinear step: overshoot {info['Overshoot']:.3g} %, "
                f"settling {info['SettlingTime']:.3g} s; the continuous linear loop gives "
                f"{fmt(m['linear_overshoot'])} % and {fmt(m['linear_settling'])} s, so sampling "
                "and saturation do not account for the difference. "
                + _alternatives_step_note(ws, kind))
        details = dict(info, **_details(m))
        if key == "esea_s2":
            inv = esea_step_inverse(ws)
            return Outcome(value=value, explanation=text + ". " + inv["text"],
                           details=dict(details, step_inverse=inv["entries"]))
        if key == "esea_s4":
            tail = esea_s4_slow_tail(ws)
            return Outcome(value=value, explanation=text + ". " + tail["text"], explained=True,
                           details=dict(details, slow_tail=tail))
        return Outcome(value=value, explanation=text, details=details)
    return compute





def _hsea_step_outcome(ws, key, field, info, m, source):
    """HSEA step rows: the placed pair's 10 % against the loop's, and why the gains differ."""
    from analysis.time_response import step_metrics as _sm
    c, ts = ws.admissible_tuning(key)
    text = (f"gains: {source}. Sampled nonlinear step: overshoot {info['Overshoot']:.3g} %, "
            f"settling {info['SettlingTime']:.3g} s; the continuous linear loop gives "
            f"{fmt(m['linear_overshoot'])} % and {fmt(m['linear_settling'])} s")
    if c is not None:
        # the placed pair alone: a second-order step with the specified overshoot
        a, b = placed_pair(ts)
        wn = abs(complex(a, b))
        zeta = -a / wn
        pair = control.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2])
        t = np.linspace(0, 10 * ts, 20001)
        si = _sm(t, np.squeeze(control.step_response(pair, T=t).outputs), final_value=1.0)
        text += (f". The placed pair alone ({a:.0f} +- {b:.0f}j 1/s, zeta {zeta:.2f}) gives "
                 f"{si['Overshoot']:.3g} % and {si['SettlingTime']:.3g} s; the PID's zeros and the "
                 "other closed-loop poles add the rest")
    if key == "hsea_s3":
        text += ". " + _hsea_common(ws, key)
    else:
        cr, ref = hsea_s4_reference_spec(ws)
        text += (". Sec. 4 gives no gains; its HSEA time response (12 %, 0.07 s) is word for word "
                 "the reference work's HSEA (Leal Junior et al. 2015) that Sec. 2.3 quotes, not a "
                 "result of Table 3's plant")
        if cr is not None:
            text += (f"; the method with that 12 % / 0.07 s on this plant gives "
                     f"{fmt(ref['linear_overshoot'])} % and {fmt(ref['linear_settling'])} s (linear)")
    return Outcome(value=info[field], explanation=text, explained=True,
                   details=dict(info, **_details(m)))





def _alternatives_step_note(ws, kind):
    if kind != "esea":
        return ""
    hits = [n for n, m in esea_alternatives(ws)
            if abs(m["linear_overshoot"] - 8.0) <= 2.0 and abs(m["linear_settling"] - 0.03) <= 0.0075]
    return ("Alternative readings of Table 1 that give 8 +- 2 % and 0.03 +- 0.0075 s together: "
            + (", ".join(hits) if hits else "none") + " (alternatives table)")


def _reg(id, compute, tolerance=0.10, how=""):
    """Register the claim ``id``: where, quantity, published value, unit and relation from the
    case's :data:`~diagrams.cases.leal_junior_2016.PUBLISHED`; ours computed by ``compute``."""
    p = leal.PUBLISHED[id]
    register(Claim(id=id, paper=PAPER, where=p["where"], quantity=p["quantity"],
                   published=p["value"], unit=p["unit"], compute=compute, tolerance=tolerance,
                   check=p["relation"], how=how))


HOW_BW = "-3 dB of |F/F_ref| re DC, linearized continuous diagram"
HOW_PH = "phase lag of F/F_ref at our -3 dB frequency"
HOW_RES = "highest |F/F_ref| peak (>= 1 dB) in 1 Hz-10 kHz, else least-damped closed-loop pole with zeta < 0.3"
HOW_RES_S4 = (HOW_RES + ", else the undamped natural frequency sqrt(K/m) of the plant's mechanical "
              "mode (J_T reflected to the nut on the spring, output locked)")
HOW_STEP = "1 N step, sampled (10 kHz) nonlinear diagram, python-control step_info"

#: Our tolerances of the Sec. 2.3, 3.3 and 4.2.1-4.2.2 rows (bandwidth, phase, resonance,
#: overshoot, settling; 0 for a bound).
_TOLERANCES = {"esea_s2": (0.25, 0.0, 0.0, 0.25, 0.25), "hsea_s3": (0.25, 0.25, 0.10, 0.25, 0.25),
               "esea_s4": (0.25, 0.25, 0.0, 0.25, 0.25), "hsea_s4": (0.25, 0.25, 0.0, 0.25, 0.25)}

for _key, (_bw, _ph, _res, _os, _ts) in _TOLERANCES.items():
    _reg(f"{_key}_bandwidth", _freq_row(_key, "bandwidth_hz"), tolerance=_bw, how=HOW_BW)
    _reg(f"{_key}_phase", _freq_row(_key, "phase_lag_deg"), tolerance=_ph, how=HOW_PH)
    _reg(f"{_key}_resonance", _freq_row(_key, "resonance_hz"), tolerance=_res,
         how=HOW_RES_S4 if _key == "esea_s4" else HOW_RES)
    _reg(f"{_key}_overshoot", _step_row(_key, "Overshoot"), tolerance=_os, how=HOW_STEP)
    _reg(f"{_key}_settling", _step_row(_key, "SettlingTime"), tolerance=_ts, how=HOW_STEP)


# --- impedance -----------------------------------------------------------------------------
def _unstable_impedance(ws, key):
    m = ws.metrics(key)
    if m["stable"]:
        return None
    kind = ws.setup(key)[0]
    if kind == "hsea":
        text, det = ws.hsea_diagnosis(key)
        return Outcome(value=float("nan"), explanation="no impedance of an unstable loop; " + text,
                       explained=True, details=det)
    return Outcome(value=float("nan"), explanation="the closed loop is unstable")


def _z_hf(key):
    def compute(ws):
        bad = _unstable_impedance(ws, key)
        if bad is not None:
            return bad
        Z = ws.impedance(key)
        zdb = float(20 * np.log10(abs(Z(2j * np.pi * 3e4))))
        sp = ws.setup(key)[1].spring
        k = sp.stiffness
        text = (f"|Z| at 30 kHz is {zdb:.2f} dB re 1 N/m; the spring alone is {20 * np.log10(k):.2f} dB "
                "(the paper prints -130 dB, the compliance X/F; we report F/X)")
        corner = k / sp.damping / (2 * np.pi)
        explained = False
        if corner < 3e5:
            # the spring's own damper: |K + j C w| rises above K past the corner K / C
            kc = 20 * np.log10(abs(complex(k, sp.damping * 2 * np.pi * 3e4)))
            f = np.logspace(np.log10(2e3), np.log10(2e4), 200)
            z = 20 * np.log10(np.abs(Z(2j * np.pi * f)))
            i = int(np.argmin(np.abs(np.gradient(z, np.log(f)))))
            text += (f"; at 30 kHz the series element's damper C = {sp.damping:g} N s/m is no longer "
                     f"small: |K + j C w| = {kc:.2f} dB, its corner K/C is at {corner / 1e3:.3g} kHz. "
                     f"The plateau between the piston mode and that corner (flattest point of |Z| "
                     f"in 2-20 kHz, {f[i] / 1e3:.3g} kHz) is {z[i]:.2f} dB")
            explained = True
        return Outcome(value=zdb, explanation=text, explained=explained,
                       details=dict(spring_db=20 * np.log10(k)))
    return compute


def _z_peaks(key):
    def compute(ws):
        bad = _unstable_impedance(ws, key)
        if bad is not None:
            return bad
        pk = resonances(ws.impedance(key), 0.1, 5e3, min_prominence_db=1.0)
        text = f"peaks of |Z| at {', '.join(f'{f:.3g} Hz ({d:.1f} dB)' for f, d in pk) or 'none'}"
        details = dict(peaks=[(float(f), float(d)) for f, d in pk])
        if key == "esea_s4" and len(pk) == 1:
            modes = esea_s4_modes(ws)
            wc = _crossover_hz(ws, key)
            return Outcome(value=1.0, explanation=(
                text + f": the paper's first peak ('due to controller gains'; our loop crosses over "
                f"at {wc:.1f} Hz). Its second is at 'the system's resonance frequency', which the "
                "Sec. 4 ESEA does not have: " + modes["text"]), explained=True,
                details=dict(details, **modes))
        return Outcome(value=float(len(pk)), explanation=text, details=details)
    return compute


def _z_ratio(ws):
    for key in ("esea_s4", "hsea_s4"):
        bad = _unstable_impedance(ws, key)
        if bad is not None:
            return bad
    f = np.logspace(0, 2, 200)
    ze = np.abs(ws.impedance("esea_s4")(2j * np.pi * f))
    zh = np.abs(ws.impedance("hsea_s4")(2j * np.pi * f))
    r = float(np.mean(20 * np.log10(zh / ze)))
    return Outcome(value=r, explanation=f"mean over 1-100 Hz of 20 log10(|Z_HSEA|/|Z_ESEA|) = {r:.1f} dB")


_HOW_Z = "imposed load velocity -> force, Z = -s F/V, linearized"
_reg("esea_s4_impedance_hf", _z_hf("esea_s4"), tolerance=0.01, how=_HOW_Z + ", at 30 kHz")
_reg("hsea_s4_impedance_hf", _z_hf("hsea_s4"), tolerance=0.01, how=_HOW_Z + ", at 30 kHz")
_reg("esea_s4_impedance_peaks", _z_peaks("esea_s4"), tolerance=0.0,
     how=_HOW_Z + "; peaks >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("hsea_s4_impedance_peaks", _z_peaks("hsea_s4"), tolerance=0.0,
     how=_HOW_Z + "; peaks >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("impedance_hsea_lower", _z_ratio, how="mean dB ratio |Z_HSEA|/|Z_ESEA|")


# --- power density and dynamic range --------------------------------------------------------
def _pd_hsea(ws):
    f = leal.hsea_max_force()
    return Outcome(value=power_density(f, leal.STATED["hsea_speed"], leal.STATED["hsea_mass"]),
                   details=dict(max_force=f))


def _pd_esea(ws):
    p = leal.LEAL_JUNIOR_2016_ESEA
    r = p.transmission.ratio
    w, i = DCMotor(p.motor).steady_state(p.supply_voltage, -leal.STATED["esea_max_force"] * r)
    v_model = w * r
    pd_model = power_density(leal.STATED["esea_max_force"], v_model, leal.STATED["esea_mass"])
    pd_stated = power_density(leal.STATED["esea_max_force"], leal.STATED["esea_continuous_speed"],
                              leal.STATED["esea_mass"])
    # like with like: the paper's power density is its stated force x its stated continuous
    # speed (a thermal rating, which the model does not have) / mass; the model's own speed at
    # that force is the peak, shown beside it
    return Outcome(value=pd_stated, explanation=(
        f"450 N x the stated 13.4 cm/s continuous speed / 3.7 kg = {pd_stated:.1f} W/kg (the "
        "paper's definition; the continuous speed is a thermal rating outside our model). Our "
        f"motor model at 48 V against 450 N runs the nut at {100 * v_model:.1f} cm/s ({w:.0f} "
        f"rad/s, {i:.2f} A), the peak rather than the continuous speed: {pd_model:.1f} W/kg"),
        details=dict(speed_model=v_model, pd_model_speed=pd_model, pd_stated_speed=pd_stated))


def _dr(kind):
    def compute(ws):
        k = leal.SETUPS[f"{kind}_s4"][1].spring.stiffness
        res = leal.STATED["min_force"] / k
        fmin = min_resolvable_force(k, res)
        fmax = leal.hsea_max_force() if kind == "hsea" else leal.STATED["esea_max_force"]
        dr = dynamic_range(fmax, fmin)
        note = ""
        if kind == "hsea":
            # the paper's own numbers: 4.9 kN output force (Sec. 4.2.4) over 3 N (Sec. 4.2.5)
            own = leal.STATED["hsea_max_force"] / leal.STATED["min_force"]
            note = (f"; the paper's own stated {leal.STATED['hsea_max_force'] / 1e3:g} kN and "
                    f"{leal.STATED['min_force']:g} N give {own:.0f}, not its 1500 (which would need "
                    f"{1500 * leal.STATED['min_force'] / 1e3:g} kN or "
                    f"{leal.STATED['hsea_max_force'] / 1500:.2f} N)")
        return Outcome(value=dr, explanation=(
            f"max force {fmax:.0f} N ({'(P_s - P_t) A from the model' if kind == 'hsea' else 'stated'}) "
            f"over 3 N (deflection resolution {res * 1e6:.2f} um x {k:.4g} N/m) = {dr:.0f}" + note),
            details=dict(max_force=fmax, resolution_m=res))
    return compute


_reg("hsea_power_density", _pd_hsea, tolerance=0.10, how="(P_s - P_t) A x 0.5 m/s / 1.5 kg")
_reg("esea_power_density", _pd_esea, tolerance=0.10,
     how="450 N x the stated 13.4 cm/s continuous speed / 3.7 kg (the paper's definition); the "
     "48 V motor-model speed at 450 N beside it")
_reg("hsea_dynamic_range", _dr("hsea"), tolerance=0.10,
     how="max force / (spring stiffness x deflection resolution)")
_reg("esea_dynamic_range", _dr("esea"), tolerance=0.10, how="450 N / 3 N")


# --- tuning ------------------------------------------------------------------------------
def _tune_row(key, gain):
    def compute(ws):
        r, err = ws.tuning(key)
        kind = leal.SETUPS[key][0]
        cands = [] if r is None else [c for c in r.candidates if c.kp > 0 and c.kd > 0]
        if not cands:
            text = f"the method has no solution with kp, kd > 0 on our plant ({err[:240]})"
            if kind == "hsea":
                diag, det = ws.hsea_diagnosis(key)
                return Outcome(value=float("nan"), explanation=text + "; " + diag, explained=True,
                               details=det)
            return Outcome(value=float("nan"), explanation=text)
        c = min(cands, key=lambda c: c.crossover_frequency)
        table = leal.SETUPS[key][1].gains
        if kind == "hsea":
            inf = hsea_flow_gain_inference(ws)
            kq = inf["kq_for_gain"]
            return Outcome(value=getattr(c, gain), explanation=(
                f"lowest-crossover solution of eqs. (9)-(10) with kp, kd > 0: crossover "
                f"{c.crossover_frequency / (2 * np.pi):.1f} Hz, kp = {c.kp:.4g}, ki = {c.ki:.4g}, "
                f"kd = {c.kd:.4g} ({c.reason or 'valid'}) with the valve rated at 0.5 m/s for 10 V "
                f"(K_Q = {inf['kq_doc']:.4g} m^3/s/V); published kp {table.kp:g}, ki {table.ki:g}, "
                f"kd {table.kd:g}. The method's gains scale as 1/K_Q: the published {gain} is its "
                f"output for K_Q = {kq[gain]:.3g} m^3/s/V ({kq[gain] / inf['kq_doc']:.2g} x rated), "
                f"kp for {kq['kp']:.3g}, ki for {kq['ki']:.3g}, kd for {kq['kd']:.3g}: no single "
                "K_Q makes Table 4 the method's result on the Table 3 plant (the ratios ki/kp and "
                f"kd/kp, {table.ki / table.kp:.3g} 1/s and {table.kd / table.kp:.3g} s in Table 4, "
                f"are {c.ki / c.kp:.3g} and {c.kd / c.kp:.3g} for every K_Q)"),
                explained=True,
                details=dict(kp=c.kp, ki=c.ki, kd=c.kd,
                             crossover_hz=c.crossover_frequency / (2 * np.pi),
                             ki_lower_bound=r.ki_lower_bound, kq_for_published=kq[gain]))
        inv = esea_tuning_inverse(ws)
        # the cause, when the inverse problem shows it: Table 2 is not the method's output on
        # the Table 1 plant at the stated specification (eq. (9) with Table 2 needs another
        # plant value at the stated pole, and no reading of one or two Table 1 entries gives
        # it together with the 60 deg of eq. (10)) -- an inconsistency of the paper's tables
        # under its own method, as for the HSEA's Table 4
        gap = inv["ratio"]
        inconsistent = (abs(abs(gap) - 1) > 0.05 or abs(np.degrees(np.angle(gap))) > 5.0) \
            and not any(abs(q["pm"] - leal.TUNING_SPEC["phase_margin_deg"]) < 1.0
                        for q in inv["pairs"])
        cause = (f" The cause: under eq. (9) Tables 1 and 2 disagree by "
                 f"{100 * (abs(gap) - 1):+.1f} % and {np.degrees(np.angle(gap)):+.1f} deg at the "
                 f"stated pole, so the method on the Table 1 plant cannot return Table 2; ki, set "
                 f"by eq. (10) at {inv['ki_per_deg']:.1f} V/(N s) per degree of margin, turns that "
                 f"gap into ki = {c.ki:.4g} against {table.ki:g}, and kd = {c.kd:.4g} against "
                 f"{table.kd:g}." if inconsistent and gain in ("ki", "kd") else "")
        return Outcome(value=getattr(c, gain), explained=bool(cause), explanation=(
            f"lowest-crossover solution of eqs. (9)-(10) with kp, kd > 0: crossover "
            f"{c.crossover_frequency / (2 * np.pi):.1f} Hz, kp = {c.kp:.4g}, ki = {c.ki:.4g}, kd = "
            f"{c.kd:.4g} ({c.reason or 'valid'}); published kp {table.kp:g}, ki {table.ki:g}, kd "
            f"{table.kd:g}. eqs. (15)-(16) give the bound ki >= {r.ki_lower_bound:.4g}; the published "
            "ki satisfies it but not eqs. (9)-(10) with the published kp and kd on our plant. "
            + inv["text"] + "." + cause),
            details=dict(kp=c.kp, ki=c.ki, kd=c.kd, crossover_hz=c.crossover_frequency / (2 * np.pi),
                         ki_lower_bound=r.ki_lower_bound,
                         inverse={k: ([v.real, v.imag] if isinstance(v, complex) else v)
                                  for k, v in inv.items() if k not in ("text", "pairs")}))
    return compute


for _key in ("esea_s2", "hsea_s3"):
    for _gain in ("kp", "ki", "kd"):
        _reg(f"{_key[:4]}_tuning_{_gain}", _tune_row(_key, _gain), tolerance=0.10,
             how="pole placement + 60 deg phase margin, 10 % / 0.02 s, on our linearized plant")
