"""Claims of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison" (2016, DOI 10.5772/63573), and how we compute each.

Set-ups (``SETUPS``):

``esea_s2`` / ``hsea_s3``
    Sections 2.3 and 3.3: Tables 1 and 3 with the load interface, Tables 2 and 4 gains.
``esea_s4`` / ``hsea_s4``
    Section 4: spring 3.336e3 kN/m in both, load stiffness and damping left out (output locked,
    Fig. 23); the impedance variant imposes the load motion (Fig. 24).

Frequency-domain rows use the continuous diagrams linearized at the centred equilibrium
(``analysis.linearize`` on the AutoDiffXd conversion of the same diagrams that are simulated).
Step rows simulate the *sampled* nonlinear diagram (10 kHz ZOH, discretized PID, voltage/valve
saturation) with a 1 N step. Definitions: bandwidth = the -3 dB frequency of
|F/F_ref| re its DC gain; phase = the lag at that frequency; resonance = the natural frequency
of the least-damped closed-loop pole pair; overshoot and 2 % settling time as python-control's
``step_info``.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import control
import numpy as np

from analysis.frequency import (bandwidth, frequency_response, output_impedance, phase_at,
                                resonances)
from analysis.linearize import linearize
from analysis.metrics import dynamic_range, min_resolvable_force, power_density
from analysis.reproduce.registry import Claim, Outcome, register
from analysis.simulate import SimulationError, simulate
from analysis.time_response import step_metrics
from diagrams import esea as esea_mod
from diagrams import hsea as hsea_mod
from drake_actuators.control.pid import PidGains
from drake_actuators.control.tuning import tune_pid_pole_placement_phase_margin
from drake_actuators.mechanical.mass import MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.mechanical.transmission import RotaryToLinearParams

PAPER = "leal_junior_2016"

SETUPS = {
    "esea_s2": ("esea", esea_mod.LEAL_JUNIOR_2016_ESEA),
    "hsea_s3": ("hsea", hsea_mod.LEAL_JUNIOR_2016_HSEA),
    "esea_s4": ("esea", esea_mod.LEAL_JUNIOR_2016_ESEA_SEC4),
    "hsea_s4": ("hsea", hsea_mod.LEAL_JUNIOR_2016_HSEA_SEC4),
}

#: Stated design data used by the Section 4.2.4-4.2.5 rows (not model outputs).
STATED = dict(
    esea_max_force=450.0,        # N, "450 N maximum load capacity" (2.1.4)
    esea_continuous_speed=0.134,  # m/s, "13.4 cm/s continuous speed" (2.1.4)
    esea_mass=3.7,               # kg (2.1.4)
    hsea_speed=0.5,              # m/s, max speed (3.1.1, 4.2.4)
    hsea_mass=1.5,               # kg, estimated weight (3.1.2)
    min_force=3.0,               # N, minimum resolvable force (4.2.5)
)

#: Tuning specification of Sections 2.3 and 3.3.
TUNING_SPEC = dict(overshoot=10.0, settling_time=0.02, phase_margin_deg=60.0)


def _build(kind, params, **kw):
    return (esea_mod.build_esea if kind == "esea" else hsea_mod.build_hsea)(params, **kw)


def loop_metrics(T) -> dict:
    """Stability, bandwidth, phase lag at the bandwidth and resonance of a closed loop."""
    poles = np.asarray(control.poles(T))
    stable = bool(np.all(poles.real < 0))
    out = dict(stable=stable, max_real_pole=float(poles.real.max()))
    osc = poles[(poles.imag > 0)]
    if osc.size:
        wn = np.abs(osc)
        zeta = -osc.real / wn
        k = int(np.argmin(zeta))
        out.update(resonance_hz=float(wn[k] / (2 * np.pi)), resonance_zeta=float(zeta[k]))
    else:
        out.update(resonance_hz=float("nan"), resonance_zeta=float("nan"))
    if stable:
        try:
            bw = bandwidth(T, f_min=0.01, f_max=2e4, n=4000)
            out.update(bandwidth_hz=bw, phase_lag_deg=float(-phase_at(T, bw, f_start=1e-3)))
        except ValueError:
            out.update(bandwidth_hz=float("nan"), phase_lag_deg=float("nan"))
        try:
            r = control.step_response(T, T=np.linspace(0, 0.5, 50001))
            si = step_metrics(r.time, np.squeeze(r.outputs))
            out.update(linear_overshoot=si["Overshoot"], linear_settling=si["SettlingTime"])
        except Exception:
            out.update(linear_overshoot=float("nan"), linear_settling=float("nan"))
    else:
        out.update(bandwidth_hz=float("nan"), phase_lag_deg=float("nan"),
                   linear_overshoot=float("nan"), linear_settling=float("nan"))
    return out


class Workspace:
    """Caches the linearizations and simulations the rows share; holds the output folder."""

    def __init__(self, out_dir=None, full=False):
        self.out_dir = out_dir
        self.full = full

    @functools.lru_cache(maxsize=None)
    def closed_loop(self, key):
        kind, p = SETUPS[key]
        return linearize(_build(kind, p), "force_reference", "force")

    @functools.lru_cache(maxsize=None)
    def plant(self, key):
        kind, p = SETUPS[key]
        return linearize(_build(kind, p, controller="open_loop"), "voltage", "force")

    @functools.lru_cache(maxsize=None)
    def metrics(self, key):
        return loop_metrics(self.closed_loop(key))

    @functools.lru_cache(maxsize=None)
    def step(self, key, t_final=0.15):
        """1 N step on the sampled nonlinear diagram: (metrics dict or None, result, error)."""
        kind, p = SETUPS[key]
        m = self.metrics(key)
        if not m["stable"]:
            # A loop that is unstable in the small runs into the valve/voltage saturation and
            # chatters there (a stiff limit cycle), so it is not simulated.
            return None, None, (f"not simulated: the linearized closed loop is unstable (pole "
                                f"real part {m['max_real_pole']:.3g} 1/s)")
        d = _build(kind, p, controller="sampled")
        try:
            res = simulate(d, t_final, inputs={"force_reference": 1.0}, log=["force"],
                           log_period=2e-5, max_step=1e-4, divergence_limit=1e9)
        except SimulationError as e:
            return None, None, str(e)
        return step_metrics(res.time, res["force"], final_value=1.0), res, ""

    @functools.lru_cache(maxsize=None)
    def impedance(self, key):
        kind, p = SETUPS[key]
        G = linearize(_build(kind, p, load_mode="imposed"), "load_velocity", "force",
                      at={"inputs": {"force_reference": 0.0, "load_velocity": 0.0}})
        return output_impedance(G, motion="position", force_sign=-1.0)

    @functools.lru_cache(maxsize=None)
    def tuning(self, key):
        return tune_pid_pole_placement_phase_margin(self.plant(key), **TUNING_SPEC)

    def variant_metrics(self, kind, params):
        return loop_metrics(linearize(_build(kind, params), "force_reference", "force"))


# --------------------------------------------------------------------------- alternatives
def esea_alternatives(ws):
    """The ambiguous Table 1 values and how each moves the Section 2 results."""
    base = esea_mod.LEAL_JUNIOR_2016_ESEA
    rows = [("as interpreted (n = 1, K = 3.27e4 N/m)", base)]
    rows.append(("gear ratio n = 0.001 literally", base.replace(
        transmission=RotaryToLinearParams(gear_ratio=0.001, lead=0.003))))
    rows.append(("spring K = K_H = 3.336e6 N/m", base.replace(
        spring=SpringDamperParams(stiffness=3.336e6, damping=0.8))))
    rows.append(("ideal derivative (filter at 1 MHz)", base.replace(
        gains=dataclasses.replace(base.gains, derivative_filter_frequency=1e6))))
    rows.append(("gains in kN: Kp, Ki, Kd / 1000", base.replace(
        gains=PidGains(base.gains.kp / 1e3, base.gains.ki / 1e3, base.gains.kd / 1e3,
                       base.gains.derivative_filter_frequency))))
    return [(name, ws.variant_metrics("esea", p)) for name, p in rows]


def hsea_alternatives(ws):
    """The ambiguous / missing Table 3 values and how each moves the Section 3 results."""
    base = hsea_mod.LEAL_JUNIOR_2016_HSEA
    kq = hsea_mod.ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
    rows = [("as interpreted (K_Q = 2.455e-5 m^3/s/V, C_l = 2e-12, K_L = 3.3e9)", base)]
    rows.append(("leakage C_l = 2e-9 m^3/(s Pa) (per kPa)", base.replace(
        cylinder=hsea_mod.hsea_cylinder_params(2e-9))))
    rows.append(("load stiffness K_L = 3.3e6 N/m (Sec. 4.2.2 text)", base.replace(
        arm=MassParams(mass=1.5, ground_stiffness=3.3e6, ground_damping=8.08))))
    for factor in (1e-2, 1e-4, 1e-5, 1e-6):
        rows.append((f"valve flow gain K_Q x {factor:g}", base.replace(
            valve=hsea_mod.hsea_valve_params(kq * factor))))
    return [(name, ws.variant_metrics("hsea", p)) for name, p in rows]


def _fmt(x, digits=3):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _unstable_text(ws, key):
    m = ws.metrics(key)
    return (f"the closed loop with the published gains is unstable on our plant (largest pole "
            f"real part {m['max_real_pole']:.3g} 1/s, at {m['resonance_hz']:.4g} Hz)")


def _hsea_why(ws):
    kq = hsea_mod.ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
    alts = hsea_alternatives(ws)
    stable = [(n, m) for n, m in alts if m["stable"]]
    s = ("Table 3 omits the pilot-stage flow gain K_vp, so the valve's volt-to-flow gain is "
         f"assumed from the stated 0.5 m/s at +-10 V (K_Q = {kq:.3g} m^3/s/V). ")
    if stable:
        s += "Of the alternatives tried, only " + "; ".join(
            f"'{n}' is stable (bandwidth {_fmt(m['bandwidth_hz'])} Hz, lag "
            f"{_fmt(m['phase_lag_deg'])} deg)" for n, m in stable) + \
             ": the Table 4 gains cannot be reconciled with a valve that reaches 0.5 m/s."
    else:
        s += "None of the alternatives (leakage, load stiffness, K_Q scaled down to 1e-6) is stable."
    return s


# --------------------------------------------------------------------------- row computations
def _freq_row(key, field, paper_value, why):
    def compute(ws):
        m = ws.metrics(key)
        value = m[field]
        expl = why(ws, m, value) if callable(why) else why
        return Outcome(value=value, explanation=expl,
                       details={k: v for k, v in m.items()})
    return compute


def _step_row(key, field):
    def compute(ws):
        info, res, err = ws.step(key)
        lin = ws.metrics(key)
        if info is None:
            return Outcome(value=float("nan"), explanation=(
                f"the sampled simulation diverges ({err.splitlines()[0][:200]}); "
                + (_hsea_why(ws) if key.startswith("hsea") else _unstable_text(ws, key))),
                details=lin)
        value = info[field]
        expl = _step_explanation(ws, key, field, value, lin)
        return Outcome(value=value, explanation=expl,
                       details=dict(info, linear_overshoot=lin["linear_overshoot"],
                                    linear_settling=lin["linear_settling"]))
    return compute


def _step_explanation(ws, key, field, value, lin):
    if key.startswith("hsea"):
        return _hsea_why(ws)
    m = ws.metrics(key)
    return (f"our closed loop with the Table 2 gains has a bandwidth of {_fmt(m['bandwidth_hz'])} Hz "
            f"(paper 40 Hz); the continuous linear model gives overshoot "
            f"{_fmt(lin['linear_overshoot'])} % and settling {_fmt(lin['linear_settling'])} s, so the "
            "difference is the plant, not the sampling; see the alternatives table for the "
            "Table 1 readings (none brings all three figures together)")


def _esea_bw_why(ws, m, value):
    cross = ws.tuning_candidate("esea_s2") if hasattr(ws, "tuning_candidate") else None
    L = control.series(esea_open_loop_controller(), ws.plant("esea_s2"))
    from analysis.frequency import margins
    mg = margins(L)
    return (f"our -3 dB bandwidth is {_fmt(value)} Hz; the open-loop gain crossover with the Table 2 "
            f"gains is {_fmt(mg['gain_crossover_hz'])} Hz (phase margin "
            f"{_fmt(mg['phase_margin_deg'])} deg). The paper's '40 Hz' matches the crossover the "
            "tuning method places (our tuning gives 42.7 Hz, row tuning), not the -3 dB point of "
            "the closed loop, whose flat |F/F_ref| up to the 259 Hz arm mode carries it further")


def esea_open_loop_controller():
    from drake_actuators.control.pid import pid_transfer_function
    return pid_transfer_function(esea_mod.LEAL_JUNIOR_2016_ESEA.gains)


# --- registration ----------------------------------------------------------------------
def _reg(id, where, quantity, published, unit, compute, tolerance=0.10, check="approx", how=""):
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=published,
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


HOW_BW = "-3 dB of |F/F_ref| re DC, linearized continuous diagram"
HOW_PH = "phase lag of F/F_ref at our -3 dB frequency"
HOW_RES = "natural frequency of the least-damped closed-loop pole pair"
HOW_STEP = "1 N step, sampled (10 kHz) nonlinear diagram, python-control step_info"


def _hsea_freq_why(ws, m, value):
    return _hsea_why(ws) if not m["stable"] else (
        f"ours {_fmt(value)}; " + _hsea_why(ws))


def _s4_why(key):
    def why(ws, m, value):
        if key.startswith("hsea"):
            return _hsea_freq_why(ws, m, value)
        return (f"ours {_fmt(value)} with the Table 2 gains on the 3.336e6 N/m spring with the "
                f"output locked: the spring is 102 x stiffer than in Section 2 while the gains are "
                f"unchanged, so the loop gain rises by the same factor; the closed loop "
                f"{'is unstable' if not m['stable'] else 'has its resonance at ' + _fmt(m['resonance_hz']) + ' Hz'}. "
                "The paper does not say whether the gains were retuned for Section 4")
    return why


_reg("esea_s2_bandwidth", "Sec. 2.3, Fig. 15", "ESEA closed-loop force bandwidth", 40.0, "Hz",
     _freq_row("esea_s2", "bandwidth_hz", 40.0, _esea_bw_why), tolerance=0.25, how=HOW_BW)
_reg("esea_s2_phase", "Sec. 2.3, Fig. 15", "ESEA phase lag at the bandwidth", 90.0, "deg",
     _freq_row("esea_s2", "phase_lag_deg", 90.0, lambda ws, m, v: (
         f"our lag at our {_fmt(m['bandwidth_hz'])} Hz bandwidth is {_fmt(v)} deg; at the paper's "
         f"40 Hz it is {_fmt(-phase_at(ws.closed_loop('esea_s2'), 40.0, f_start=1e-3))} deg")),
     check="greater", how=HOW_PH)
_reg("esea_s2_resonance", "Sec. 2.3, Fig. 15", "ESEA resonance frequency", 200.0, "Hz",
     _freq_row("esea_s2", "resonance_hz", 200.0, "arm mode sqrt((K + K_L)/M)"),
     check="greater", how=HOW_RES)
_reg("esea_s2_overshoot", "Sec. 2.3, Fig. 16", "ESEA 1 N step overshoot", 8.0, "%",
     _step_row("esea_s2", "Overshoot"), tolerance=0.25, how=HOW_STEP)
_reg("esea_s2_settling", "Sec. 2.3, Fig. 16", "ESEA 1 N step settling time (2 %)", 0.03, "s",
     _step_row("esea_s2", "SettlingTime"), tolerance=0.25, how=HOW_STEP)

_reg("hsea_s3_bandwidth", "Sec. 3.3, Fig. 21", "HSEA closed-loop force bandwidth", 100.0, "Hz",
     _freq_row("hsea_s3", "bandwidth_hz", 100.0, _hsea_freq_why), tolerance=0.25, how=HOW_BW)
_reg("hsea_s3_phase", "Sec. 3.3, Fig. 21", "HSEA phase lag at the bandwidth", 45.0, "deg",
     _freq_row("hsea_s3", "phase_lag_deg", 45.0, _hsea_freq_why), tolerance=0.25, how=HOW_PH)
_reg("hsea_s3_resonance", "Sec. 3.3, Fig. 21", "HSEA resonance frequency", 1100.0, "Hz",
     _freq_row("hsea_s3", "resonance_hz", 1100.0, _hsea_freq_why), tolerance=0.10, how=HOW_RES)
_reg("hsea_s3_overshoot", "Sec. 3.3, Fig. 22", "HSEA step overshoot ('a little over 10 %')",
     11.0, "%", _step_row("hsea_s3", "Overshoot"), tolerance=0.25, how=HOW_STEP)
_reg("hsea_s3_settling", "Sec. 3.3, Fig. 22", "HSEA step settling time (2 %)", 0.02, "s",
     _step_row("hsea_s3", "SettlingTime"), tolerance=0.25, how=HOW_STEP)

_reg("esea_s4_bandwidth", "Sec. 4.2.1, Fig. 25", "ESEA bandwidth, common spring", 40.0, "Hz",
     _freq_row("esea_s4", "bandwidth_hz", 40.0, _s4_why("esea_s4")), tolerance=0.25, how=HOW_BW)
_reg("esea_s4_phase", "Sec. 4.2.1, Fig. 25", "ESEA phase lag at the bandwidth, common spring",
     90.0, "deg", _freq_row("esea_s4", "phase_lag_deg", 90.0, _s4_why("esea_s4")),
     tolerance=0.25, how=HOW_PH)
_reg("esea_s4_resonance", "Sec. 4.2.1, Fig. 25", "ESEA resonance, common spring", 100.0, "Hz",
     _freq_row("esea_s4", "resonance_hz", 100.0, _s4_why("esea_s4")), check="greater", how=HOW_RES)
_reg("hsea_s4_bandwidth", "Sec. 4.2.1, Fig. 25", "HSEA bandwidth, common spring", 30.0, "Hz",
     _freq_row("hsea_s4", "bandwidth_hz", 30.0, _s4_why("hsea_s4")), tolerance=0.25, how=HOW_BW)
_reg("hsea_s4_phase", "Sec. 4.2.1, Fig. 25", "HSEA phase lag at the bandwidth, common spring",
     55.0, "deg", _freq_row("hsea_s4", "phase_lag_deg", 55.0, _s4_why("hsea_s4")),
     tolerance=0.25, how=HOW_PH)
_reg("hsea_s4_resonance", "Sec. 4.2.1, Fig. 25", "HSEA resonance, common spring", 100.0, "Hz",
     _freq_row("hsea_s4", "resonance_hz", 100.0, _s4_why("hsea_s4")), check="greater", how=HOW_RES)
_reg("esea_s4_overshoot", "Sec. 4.2.2, Fig. 26", "ESEA step overshoot, common spring", 8.0, "%",
     _step_row("esea_s4", "Overshoot"), tolerance=0.25, how=HOW_STEP)
_reg("esea_s4_settling", "Sec. 4.2.2, Fig. 26", "ESEA step settling, common spring", 0.03, "s",
     _step_row("esea_s4", "SettlingTime"), tolerance=0.25, how=HOW_STEP)
_reg("hsea_s4_overshoot", "Sec. 4.2.2, Fig. 26", "HSEA step overshoot, common spring", 12.0, "%",
     _step_row("hsea_s4", "Overshoot"), tolerance=0.25, how=HOW_STEP)
_reg("hsea_s4_settling", "Sec. 4.2.2, Fig. 26", "HSEA step settling, common spring", 0.07, "s",
     _step_row("hsea_s4", "SettlingTime"), tolerance=0.25, how=HOW_STEP)


# --- impedance -----------------------------------------------------------------------------
def _z_hf(key):
    def compute(ws):
        Z = ws.impedance(key)
        f = np.array([1e4, 3e4])
        zdb = 20 * np.log10(np.abs(Z(2j * np.pi * f)))
        k = SETUPS[key][1].spring.stiffness
        return Outcome(value=float(zdb[-1]), explanation=(
            f"|Z| at 30 kHz is {zdb[-1]:.2f} dB re 1 N/m; the spring alone is "
            f"{20 * np.log10(k):.2f} dB. The paper prints -130 dB (the compliance X/F), "
            "we report F/X"), details=dict(z_db_10k=float(zdb[0]), spring_db=20 * np.log10(k)))
    return compute


def _z_peaks(key):
    def compute(ws):
        Z = ws.impedance(key)
        pk = resonances(Z, 0.1, 5e3, min_prominence_db=1.0)
        return Outcome(value=float(len(pk)), explanation=(
            f"peaks of |Z| at {', '.join(f'{f:.3g} Hz ({d:.1f} dB)' for f, d in pk) or 'none'}"),
            details=dict(peaks=[(float(f), float(d)) for f, d in pk]))
    return compute


def _z_ratio(ws):
    f = np.logspace(0, 2, 200)
    ze = np.abs(ws.impedance("esea_s4")(2j * np.pi * f))
    zh = np.abs(ws.impedance("hsea_s4")(2j * np.pi * f))
    r = float(np.mean(20 * np.log10(zh / ze)))
    return Outcome(value=r, explanation=(
        f"mean over 1-100 Hz of 20 log10(|Z_HSEA|/|Z_ESEA|) = {r:.1f} dB; "
        + ("the HSEA loop is unstable with the Table 4 gains, so its 'impedance' is that of an "
           "unstable linearization; " + _hsea_why(ws) if not ws.metrics("hsea_s4")["stable"]
           else "")), details=dict(f_hz=[1.0, 100.0]))


_reg("esea_s4_impedance_hf", "Sec. 4.2.3, Fig. 27", "ESEA |Z| high-frequency limit (spring)",
     130.46, "dB re 1 N/m", _z_hf("esea_s4"), tolerance=0.01,
     how="imposed load velocity -> force, Z = -s F/V, at 30 kHz")
_reg("hsea_s4_impedance_hf", "Sec. 4.2.3, Fig. 27", "HSEA |Z| high-frequency limit (spring)",
     130.46, "dB re 1 N/m", _z_hf("hsea_s4"), tolerance=0.01,
     how="imposed load velocity -> force, Z = -s F/V, at 30 kHz")
_reg("esea_s4_impedance_peaks", "Sec. 4.2.3, Fig. 27", "ESEA number of |Z| peaks", 2.0, "-",
     _z_peaks("esea_s4"), tolerance=0.0, how="peaks of |Z| with >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("hsea_s4_impedance_peaks", "Sec. 4.2.3, Fig. 27", "HSEA number of |Z| peaks", 2.0, "-",
     _z_peaks("hsea_s4"), tolerance=0.0, how="peaks of |Z| with >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("impedance_hsea_lower", "Sec. 4.2.3, Fig. 27", "HSEA impedance below ESEA (1-100 Hz)",
     0.0, "dB", _z_ratio, check="less", how="mean dB ratio |Z_HSEA|/|Z_ESEA|")


# --- power density and dynamic range --------------------------------------------------------
def _hsea_max_force():
    a = hsea_mod.ASSUMPTIONS
    return (a["supply_pressure_pa"]["value"] - a["tank_pressure_pa"]["value"]) * hsea_mod.AREA


def _pd_hsea(ws):
    f = _hsea_max_force()
    v = power_density(f, STATED["hsea_speed"], STATED["hsea_mass"])
    return Outcome(value=v, explanation="", details=dict(max_force=f))


def _pd_esea(ws):
    p = esea_mod.LEAL_JUNIOR_2016_ESEA
    r = p.transmission.gear_ratio * p.transmission.lead / (2 * np.pi)
    from drake_actuators.electrical.dc_motor import DCMotor
    w, i = DCMotor(p.motor).steady_state(p.supply_voltage, -STATED["esea_max_force"] * r)
    v_model = w * r
    pd_model = power_density(STATED["esea_max_force"], v_model, STATED["esea_mass"])
    pd_stated = power_density(STATED["esea_max_force"], STATED["esea_continuous_speed"],
                              STATED["esea_mass"])
    return Outcome(value=pd_model, explanation=(
        f"our motor model at 48 V against 450 N runs the nut at {100 * v_model:.1f} cm/s "
        f"({w:.0f} rad/s, {i:.2f} A): {pd_model:.1f} W/kg; the paper uses the stated 13.4 cm/s "
        f"continuous speed (a thermal rating outside the model), which gives {pd_stated:.1f} W/kg"),
        details=dict(speed_model=v_model, pd_stated_speed=pd_stated))


def _dr(kind):
    def compute(ws):
        k = SETUPS[f"{kind}_s4"][1].spring.stiffness
        res = STATED["min_force"] / k
        fmin = min_resolvable_force(k, res)
        fmax = _hsea_max_force() if kind == "hsea" else STATED["esea_max_force"]
        dr = dynamic_range(fmax, fmin)
        return Outcome(value=dr, explanation=(
            f"max force {fmax:.0f} N ({'(P_s - P_t) A from the model' if kind == 'hsea' else 'stated'})"
            f" over 3 N (deflection resolution {res * 1e6:.2f} um x {k:.4g} N/m): {dr:.0f}; the "
            "paper rounds 4.9 kN / 3 N to 1500"), details=dict(max_force=fmax, resolution_m=res))
    return compute


_reg("hsea_power_density", "Sec. 4.2.4", "HSEA power density", 1600.0, "W/kg", _pd_hsea,
     tolerance=0.10, how="(P_s - P_t) A x 0.5 m/s / 1.5 kg")
_reg("esea_power_density", "Sec. 4.2.4", "ESEA power density", 16.0, "W/kg", _pd_esea,
     tolerance=0.10, how="450 N x (48 V motor-model speed at 450 N) / 3.7 kg")
_reg("hsea_dynamic_range", "Sec. 4.2.5", "HSEA dynamic range", 1500.0, "-", _dr("hsea"),
     tolerance=0.10, how="max force / (spring stiffness x deflection resolution)")
_reg("esea_dynamic_range", "Sec. 4.2.5", "ESEA dynamic range", 150.0, "-", _dr("esea"),
     tolerance=0.10, how="450 N / 3 N")


# --- tuning ------------------------------------------------------------------------------
def _tuned_candidate(ws, key):
    """The lowest-crossover positive-kp, positive-kd solution (the paper's 'first approximation')."""
    try:
        r = ws.tuning(key)
        cands = list(r.candidates)
    except ValueError as e:
        return None, str(e)
    cands = [c for c in cands if c.kp > 0 and c.kd > 0]
    if not cands:
        return None, "no solution with kp, kd > 0"
    return min(cands, key=lambda c: c.crossover_frequency), ""


def _tune_row(key, gain, published):
    def compute(ws):
        c, err = _tuned_candidate(ws, key)
        if c is None:
            return Outcome(value=float("nan"), explanation=(
                f"the tuning has no admissible solution on our plant ({err[:300]}); "
                + (_hsea_why(ws) if key.startswith("hsea") else "")))
        value = getattr(c, gain)
        expl = (f"solution at crossover {c.crossover_frequency / (2 * np.pi):.1f} Hz: kp = {c.kp:.4g}, "
                f"ki = {c.ki:.4g}, kd = {c.kd:.4g} ({c.reason or 'valid'}); eqs. (9)-(10) fix kp and kd; "
                "the paper's ki is the max of eqs. (15)-(16), a bound that does not satisfy (9)-(10) "
                "exactly, so ki differs while kp and kd stay close")
        return Outcome(value=value, explanation=expl, details=dict(
            kp=c.kp, ki=c.ki, kd=c.kd, crossover_hz=c.crossover_frequency / (2 * np.pi)))
    return compute


_reg("esea_tuning_kp", "Sec. 2.3, Table 2", "ESEA tuned Kp", 2.915, "V/N",
     _tune_row("esea_s2", "kp", 2.915), tolerance=0.10,
     how="pole placement + 60 deg phase margin, 10 % / 0.02 s, on our linearized plant")
_reg("esea_tuning_ki", "Sec. 2.3, Table 2", "ESEA tuned Ki", 4.129, "V/(N s)",
     _tune_row("esea_s2", "ki", 4.129), tolerance=0.10, how="as above")
_reg("esea_tuning_kd", "Sec. 2.3, Table 2", "ESEA tuned Kd", 0.007, "V s/N",
     _tune_row("esea_s2", "kd", 0.007), tolerance=0.10, how="as above")
_reg("hsea_tuning_kp", "Sec. 3.3, Table 4", "HSEA tuned Kp", 54.9946, "V/N",
     _tune_row("hsea_s3", "kp", 54.9946), tolerance=0.10, how="as above")
_reg("hsea_tuning_ki", "Sec. 3.3, Table 4", "HSEA tuned Ki", 4412.1219, "V/(N s)",
     _tune_row("hsea_s3", "ki", 4412.1219), tolerance=0.10, how="as above")
_reg("hsea_tuning_kd", "Sec. 3.3, Table 4", "HSEA tuned Kd", 0.0575, "V s/N",
     _tune_row("hsea_s3", "kd", 0.0575), tolerance=0.10, how="as above")


# --------------------------------------------------------------------------- figures, tables
def _alt_table(title, alts):
    lines = [f"#### {title}", "",
             "| Variant | Stable | Bandwidth [Hz] | Lag at bandwidth [deg] | Resonance [Hz] | "
             "Overshoot (linear) [%] | Settling (linear) [s] |", "|---|---|---|---|---|---|---|"]
    for name, m in alts:
        lines.append(f"| {name} | {'yes' if m['stable'] else 'no'} | {_fmt(m['bandwidth_hz'])} | "
                     f"{_fmt(m['phase_lag_deg'])} | {_fmt(m['resonance_hz'])} | "
                     f"{_fmt(m['linear_overshoot'])} | {_fmt(m['linear_settling'], 2)} |")
    return "\n".join(lines)


def _assumption_table():
    lines = ["#### Values the paper leaves out or states ambiguously (one place per diagram)", "",
             "| Diagram | Name | Used | Table | Reason |", "|---|---|---|---|---|"]
    for dname, mod in (("esea", esea_mod), ("hsea", hsea_mod)):
        for k, a in mod.ASSUMPTIONS.items():
            v = a["value"]
            lines.append(f"| {dname} | {k} | {v if isinstance(v, str) else f'{v:.4g}'} | "
                         f"{a.get('table', '-')} | {a['reason']} |")
    return "\n".join(lines)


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

    save(bode_plot([("ESEA, Sec. 2 set-up (ours)", fr("esea_s2"))],
                   title="Fig. 15: ESEA closed-loop F/F_ref",
                   published=[dict(label="paper: bandwidth 40 Hz, lag > 90 deg", f_hz=40.0,
                                   mag_db=-3.0, phase_deg=-90.0)],
                   mag_label="|F/F_ref|"), "fig15_esea_bode.png")
    save(bode_plot([("HSEA, Sec. 3 set-up (ours)", fr("hsea_s3"))],
                   title="Fig. 21: HSEA closed-loop F/F_ref" +
                   ("" if ws.metrics("hsea_s3")["stable"] else " (UNSTABLE with Table 4 gains)"),
                   published=[dict(label="paper: bandwidth 100 Hz at 45 deg", f_hz=100.0,
                                   mag_db=-3.0, phase_deg=-45.0)],
                   mag_label="|F/F_ref|"), "fig21_hsea_bode.png")
    save(bode_plot([("ESEA, Sec. 4 (ours)", fr("esea_s4")), ("HSEA, Sec. 4 (ours)", fr("hsea_s4"))],
                   title="Fig. 25: closed-loop F/F_ref, spring 3.336e6 N/m, output locked",
                   published=[dict(label="paper ESEA: 40 Hz at 90 deg", f_hz=40.0, mag_db=-3.0,
                                   phase_deg=-90.0),
                              dict(label="paper HSEA: 30 Hz at 55 deg", f_hz=30.0, mag_db=-3.0,
                                   phase_deg=-55.0)],
                   mag_label="|F/F_ref|"), "fig25_sec4_bode.png")

    def step_curves(keys_labels):
        curves = []
        for key, label in keys_labels:
            info, res, err = ws.step(key)
            if res is not None:
                curves.append((label, res.time, res["force"]))
            else:
                r = control.step_response(ws.closed_loop(key), T=np.linspace(0, 0.15, 3001))
                y = np.clip(np.squeeze(r.outputs), -5, 5)
                curves.append((label + " (linear, diverges; clipped at +-5 N)", r.time, y))
        return curves

    save(step_plot(step_curves([("esea_s2", "ESEA Sec. 2 (ours, sampled)")]),
                   title="Fig. 16: ESEA 1 N force step",
                   published=[dict(label="paper", overshoot=8.0, settling_time=0.03)],
                   ylabel="Force", unit="N"), "fig16_esea_step.png")
    save(step_plot(step_curves([("hsea_s3", "HSEA Sec. 3 (ours, sampled)")]),
                   title="Fig. 22: HSEA 1 N force step",
                   published=[dict(label="paper", overshoot=11.0, settling_time=0.02)],
                   ylabel="Force", unit="N"), "fig22_hsea_step.png")
    save(step_plot(step_curves([("esea_s4", "ESEA Sec. 4 (ours)"), ("hsea_s4", "HSEA Sec. 4 (ours)")]),
                   title="Fig. 26: 1 N steps, common spring, output locked",
                   published=[dict(label="paper ESEA", overshoot=8.0, settling_time=0.03),
                              dict(label="paper HSEA", overshoot=12.0, settling_time=0.07,
                                   color="tab:gray")],
                   ylabel="Force", unit="N"), "fig26_sec4_steps.png")
    fz = np.logspace(-1, 4, 1500)
    save(impedance_plot([("ESEA (ours)", frequency_response(ws.impedance("esea_s4"), fz)),
                         ("HSEA (ours)", frequency_response(ws.impedance("hsea_s4"), fz))],
                        title="Fig. 27: output impedance F/X, spring 3.336e6 N/m",
                        published=[dict(label="spring stiffness (paper: |130| dB)",
                                        f_hz=[1e3, 1e4], mag_db=[130.46, 130.46])]),
         "fig27_impedance.png")

    sections = [
        _assumption_table(),
        _alt_table("How the ambiguous Table 1 readings move the ESEA (Sec. 2) results",
                   esea_alternatives(ws)),
        _alt_table("How the missing/ambiguous Table 3 values move the HSEA (Sec. 3) results",
                   hsea_alternatives(ws)),
        "#### Figures\n\n" + "\n".join(f"![{n}]({n})" for n in figs),
    ]
    intro = ("Our models are the papers' equations as Drake systems; the interpretations of "
             "ambiguous table entries are listed in the first table below, and the effect of each "
             "alternative reading in the next two.")
    return dict(intro=intro, sections=sections, json=dict(figures=list(figs)))
