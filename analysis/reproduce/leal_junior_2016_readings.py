"""The joint readings and inverse problems of the Leal Junior et al. reproduction: which readings of
the paper's ambiguous or missing values its results need, and what the model then gives.

Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and Comparison"
(2016, DOI 10.5772/63573); the set-ups and the readings are the case
:mod:`diagrams.cases.leal_junior_2016`, the shared computations
:class:`analysis.workspaces.leal_junior_2016.Workspace`. Each function takes the workspace and
caches its result on it (:func:`_memo`); the report's rows
(:mod:`analysis.reproduce.leal_junior_2016`) and tables
(:mod:`analysis.reproduce.leal_junior_2016_figures`) quote them.

* :func:`esea_alternatives`, :func:`hsea_alternatives`: the loop metrics of each alternative
  reading of Tables 1 and 3;
* :func:`hsea_flow_gain_inference`: the valve flow gain the Sec. 3.3 claims need with the Table 4
  gains (none fits);
* :func:`esea_tuning_inverse`, :func:`esea_step_inverse`: which reading of Table 1 or of the
  specification makes Table 2 the method's output, and the Sec. 2.3 step;
* :func:`esea_s4_modes`, :func:`esea_s4_slow_tail`, :func:`hsea_s4_reference_spec`: the Sec. 4
  set-ups' modes and the reference work's specification.
"""

from __future__ import annotations

import functools

import control
import numpy as np

from analysis.frequency import margins, minimal_poles
from analysis.time_response import step_metrics
from analysis.workspaces.leal_junior_2016 import (drop_pressure_sum_mode, first_admissible, fmt,
                                                  loop_metrics, modal_step)
from diagrams.cases import leal_junior_2016 as leal
from drake_actuators.control.pid import PidGains, pid_transfer_function
from drake_actuators.control.tuning import tune_pid_pole_placement_phase_margin


# --------------------------------------------------------------------------- alternatives
def _memo(fn):
    """Cache a function of the workspace on the workspace itself."""
    @functools.wraps(fn)
    def wrapper(ws):
        cache = ws.__dict__.setdefault("_memo", {})
        if fn.__name__ not in cache:
            cache[fn.__name__] = fn(ws)
        return cache[fn.__name__]
    return wrapper


@_memo
def esea_alternatives(ws):
    """The ambiguous Table 1 values and how each moves the Section 2 results:
    [(name, loop metrics)] of :func:`diagrams.cases.leal_junior_2016.esea_alternative_setups`."""
    return [(name, ws.variant_metrics("esea", p)) for name, p in leal.esea_alternative_setups()]


@_memo
def hsea_alternatives(ws):
    """The missing/ambiguous Table 3 values and how each moves the Section 3 results (each
    with the Sec. 3 set-up's gains, i.e. the paper's method on the documented plant):
    [(name, loop metrics)] of :func:`diagrams.cases.leal_junior_2016.hsea_alternative_setups`."""
    base = ws.setup("hsea_s3")[1]
    return [(name, ws.variant_metrics("hsea", p))
            for name, p in leal.hsea_alternative_setups(base)]


def _hsea_targets():
    """Sec. 3.3's claims as calibration targets (tolerances of the rows); ``peak_hz`` is the
    largest peak of ``|F/F_ref|`` (the resonance one sees on a Bode plot)."""
    from analysis.calibrate import Target
    return (Target("bandwidth_hz", 100.0, 0.25), Target("phase_lag_deg", 45.0, 0.25),
            Target("peak_hz", 1100.0, 0.10), Target("linear_overshoot", 11.0, 0.25),
            Target("linear_settling", 0.02, 0.25))


def _peak_hz(m):
    pk = m.get("peaks") or []
    return float(max(pk, key=lambda p: p[1])[0]) if pk else float("nan")


@_memo
def hsea_flow_gain_inference(ws):
    """The valve flow gain K_Q that the Sec. 3.3 claims need with the Table 4 gains.

    The plant F/u of the centred valve is exactly proportional to K_Q (dQ/dp = 0 at null), so
    the Table 4 loop at any K_Q is ``feedback(C G_doc K_Q / K_Q,doc)``: no re-linearization.
    Returns a dict: ``kq_doc``, ``kq_stable_max`` (the largest K_Q with a stable loop, by
    bisection), ``grid`` [(K_Q, metrics)], ``needed`` (target -> (value or None, range of the
    model over the stable K_Q)), ``fit`` (analysis.calibrate.FitResult over the stable range, fitted through
    analysis.identify with the claims as a TargetRecord: ``fit.identification``),
    ``kq_for_gain`` (the K_Q at which the paper's method on our plant returns each published
    gain) and ``text``.
    """
    import scipy.linalg
    from analysis.calibrate import fit, value_needed
    G = ws.plant("hsea_s3")
    kq0 = leal.HSEA_ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
    C = pid_transfer_function(leal.LEAL_JUNIOR_2016_HSEA_GAINS)
    cache = {}

    def loop(kq):
        T = control.ss(control.feedback(C * G * (kq / kq0), 1))
        Ab, (sc, _) = scipy.linalg.matrix_balance(np.asarray(T.A), permute=False, separate=True)
        return control.ss(Ab, np.asarray(T.B) / sc[:, None], np.asarray(T.C) * sc[None, :],
                          np.asarray(T.D))

    def metrics(kq):
        key = float(f"{kq:.6e}")
        if key not in cache:
            m = loop_metrics(loop(key), step="modal")
            m["peak_hz"] = _peak_hz(m) if m["stable"] else float("nan")
            cache[key] = m
        return cache[key]

    lo, hi = 1e-14, kq0
    assert metrics(lo)["stable"] and not metrics(hi)["stable"]
    for _ in range(30):   # bisection in log K_Q on stability, to 0.1 %
        if hi / lo < 1.001:
            break
        mid = float(np.sqrt(lo * hi))
        lo, hi = (mid, hi) if bool(np.all(minimal_poles(loop(mid)).real < 0)) else (lo, mid)
    kq_max = lo
    bounds = (1e-13, 0.99 * kq_max)
    grid = [(float(k), metrics(k)) for k in np.geomspace(bounds[0], bounds[1], 7)]
    targets = _hsea_targets()

    def evaluate(v):
        m = metrics(v["kq"])
        return {t.id: m[t.id] for t in targets}

    needed = {}
    for t in targets:
        try:
            val, _ = value_needed(evaluate, t, "kq", bounds, rtol=0.02, max_evals=10)
        except ValueError:
            val = None
        vals = [m[t.id] for _, m in grid if np.isfinite(m[t.id])]
        needed[t.id] = (val, (min(vals), max(vals)) if vals else (np.nan, np.nan))
    fit_targets = [t for t in targets if all(m[t.id] > 0 and np.isfinite(m[t.id]) for _, m in grid)]
    fr = fit(evaluate, fit_targets, {"kq": bounds}, {"kq": float(np.sqrt(bounds[0] * bounds[1]))},
             max_nfev=8)
    # the paper's method on our plant returns gains proportional to 1 / K_Q
    r, _ = ws.tuning("hsea_s3")
    c = first_admissible(r) if r is not None else None
    table = leal.LEAL_JUNIOR_2016_HSEA_GAINS
    kq_for_gain = ({g: kq0 * getattr(c, g) / getattr(table, g) for g in ("kp", "ki", "kd")}
                   if c is not None else {})
    names = dict(bandwidth_hz="bandwidth 100 Hz", phase_lag_deg="lag 45 deg",
                 peak_hz="resonance 1100 Hz", linear_overshoot="overshoot 11 %",
                 linear_settling="settling 0.02 s")
    units = dict(bandwidth_hz="Hz", phase_lag_deg="deg", peak_hz="Hz", linear_overshoot="%",
                 linear_settling="s")
    parts = []
    for t in targets:
        val, (a, b) = needed[t.id]
        parts.append(f"{names[t.id]}: " + (f"K_Q = {val:.3g}" if val is not None else "no K_Q")
                     + f" (the loop gives {a:.3g}-{b:.3g} {units[t.id]})")
    pulls = "; ".join(f"{', '.join(fr.pulls['kq']['up']) or 'none'} pull K_Q up, "
                      f"{', '.join(fr.pulls['kq']['down']) or 'none'} pull it down" for _ in [0])
    text = (f"With the Table 4 gains the loop is stable only for K_Q < {kq_max:.3g} m^3/s/V "
            f"({kq_max / kq0:.2g} x the valve rated at 0.5 m/s for 10 V); over 1e-13 to that "
            "limit the value each Sec. 3.3 claim needs alone (analysis.calibrate.value_needed): "
            + "; ".join(parts) + f". Joint fit of K_Q (analysis.calibrate.fit, "
            f"{', '.join(t.id for t in fit_targets)}): K_Q = {fr.values['kq']:.3g}"
            f"{' (on its bound)' if fr.at_bound else ''}, log residuals "
            + ", ".join(f"{k} {v:+.2f}" for k, v in fr.residuals.items())
            + f", {sum(fr.within.values())} of {len(fit_targets)} within tolerance; {pulls}. "
            "The 1.4 kHz piston mode sqrt((K_1 + 4 beta A^2/V_t)/m) does not depend on K_Q; its "
            "closed-loop peak grows with K_Q until the loop goes unstable there, long before the "
            "crossover reaches 100 Hz. "
            + (f"The paper's method on our plant returns gains proportional to 1/K_Q: Table 4's "
               f"kp would be its output for K_Q = {kq_for_gain['kp']:.3g}, ki for "
               f"{kq_for_gain['ki']:.3g}, kd for {kq_for_gain['kd']:.3g} m^3/s/V; no single K_Q "
               f"makes Table 4 the method's result (its ki/kp = "
               f"{table.ki / table.kp:.3g} 1/s and kd/kp = {table.kd / table.kp:.3g} s against "
               f"the method's {c.ki / c.kp:.3g} and {c.kd / c.kp:.3g}, which no K_Q changes)"
               if kq_for_gain else ""))
    return dict(kq_doc=kq0, kq_stable_max=kq_max, grid=grid, needed=needed, fit=fr,
                kq_for_gain=kq_for_gain, text=text)



# --------------------------------------------------------------------------- ESEA inverse problems
#: The Table 1 entries the ESEA inverse problems vary (keys of :func:`_esea_values`); "np" is the
#: transmission ratio n p / 2 pi (at p1 the spring K acts almost only through K n p, like n p).
ESEA_ENTRIES = ("La", "Ra", "Kb", "Kt", "J_T", "np", "K_L")
ENTRY_LABEL = dict(La="L_a", Ra="R_a", Kb="K_b", Kt="K_T", J_T="J_T", np="n p", K_L="K_L")


def _esea_values(params):
    """The scalar values of eqs. (1)-(6) in a set-up (SI, the readings of ``esea.ASSUMPTIONS``)."""
    m, s, a = params.motor, params.spring, params.arm
    return dict(La=m.armature_inductance, Ra=m.armature_resistance, Kb=m.back_emf_constant,
                Kt=m.torque_constant, J_T=m.rotor_inertia, C_T=m.viscous_friction,
                np=params.transmission.ratio, K=s.stiffness, C=s.damping,
                M=None if a is None else a.mass, K_L=None if a is None else a.ground_stiffness,
                C_L=None if a is None else a.ground_damping,
                locked=(params.load_mode == "fixed" or a is None))


def esea_plant_ss(params, **factors):
    """Eqs. (1)-(6) as a state space, armature voltage -> spring force (the plant G the PID is
    tuned on), built from the values directly so the inverse problems can vary them cheaply.

    States (i, w, theta[, x2, v2]): L_a i' = V - R_a i - K_b w; J_T w' = K_T i - C_T w - r F;
    F = K (r theta - x2) + C (r w - v2); M v2' = F - K_L x2 - C_L v2 (dropped when the output is
    locked, Sec. 4). ``factors`` multiply entries of :data:`ESEA_ENTRIES` (e.g. ``Ra=0.5``).
    Equal to ``Workspace.plant`` (the linearized Drake diagram) to rounding (tests).
    """
    v = _esea_values(params)
    for k, f in factors.items():
        if k not in v or v[k] is None:
            raise ValueError(f"esea_plant_ss: unknown or absent entry {k!r}")
        v[k] = v[k] * f
    La, Ra, Kb, Kt, J, Ct, r, K, C = (v[k] for k in ("La", "Ra", "Kb", "Kt", "J_T", "C_T",
                                                      "np", "K", "C"))
    n = 3 if v["locked"] else 5
    A, B = np.zeros((n, n)), np.zeros((n, 1))
    F = np.zeros(n)
    F[1], F[2] = C * r, K * r
    if not v["locked"]:
        F[3], F[4] = -K, -C
    A[0, 0], A[0, 1], B[0, 0] = -Ra / La, -Kb / La, 1 / La
    A[1, 0], A[1, 1] = Kt / J, -Ct / J
    A[1] -= r / J * F
    A[2, 1] = 1.0
    if not v["locked"]:
        A[3, 4] = 1.0
        A[4] = F / v["M"]
        A[4, 3] -= v["K_L"] / v["M"]
        A[4, 4] -= v["C_L"] / v["M"]
    return control.ss(A, B, F[None, :], 0.0)


def _esea_loop(G, gains):
    """Closed loop F/F_ref of plant ``G`` under ``gains`` (pid_transfer_function: the rows' PID)."""
    return control.ss(control.feedback(pid_transfer_function(gains) * G, 1))


def _ideal_pid_value(gains, s):
    return gains.kp + gains.ki / s + gains.kd * s


@_memo
def esea_tuning_inverse(ws):
    """Which reading of Table 1 or of the specification makes Table 2 the method's output.

    Eqs. (9)-(10) with the ideal PID: eq. (9) is linear in the gains, so Table 2 fixes the
    plant value at the placed pole, ``G(p1) = -1/C(p1)``; eq. (10) then fixes the phase margin.
    Returns a dict (all numbers of the row texts) with ``text``:

    * ``g_ours``, ``g_needed``: G(p1) of Table 1 and the one Table 2 needs; their ratio;
    * ``pair``, ``pair_overshoot``, ``pair_settling``, ``pm_table2``, ``fc_table2_hz``: Table 2's
      own closed loop on our plant (the pole pair it places, the margin it has);
    * ``respec``: the method on our plant with the specification read off Table 2's loop;
    * ``ki_per_deg``, ``pm_for_ki``, ``gains_at_pm_for_ki``: ki against the phase margin;
    * ``single``: per Table 1 entry, the best factor and the G(p1) mismatch it leaves;
    * ``pairs``: two-entry readings that satisfy eq. (9) with Table 2 exactly, with Table 2's
      phase margin and linear step on each.
    """
    from scipy.optimize import brentq, fsolve, minimize_scalar
    from drake_actuators.control.tuning import dominant_poles
    p = leal.SETUPS["esea_s2"][1]
    t2 = leal.LEAL_JUNIOR_2016_ESEA_GAINS
    spec = leal.TUNING_SPEC
    a, b = dominant_poles(spec["overshoot"], spec["settling_time"])
    p1 = complex(a, b)
    G = esea_plant_ss(p)
    g_ours = complex(G(p1))
    g_need = -1.0 / _ideal_pid_value(t2, p1)
    ratio = g_need / g_ours

    ideal = PidGains(t2.kp, t2.ki, t2.kd, None)
    T2 = control.feedback(pid_transfer_function(ideal) * G, 1)
    poles = np.asarray(control.poles(T2))
    cplx = poles[poles.imag > 0]
    pair = complex(cplx[np.argmin(np.abs(cplx - p1))])
    zeta = -pair.real / abs(pair)
    pair_os = 100 * float(np.exp(-np.pi * zeta / np.sqrt(1 - zeta ** 2)))
    pair_ts = -4.0 / pair.real
    mg = margins(pid_transfer_function(ideal) * G)
    pm2, fc2 = mg["phase_margin_deg"], mg["gain_crossover_hz"]
    r = tune_pid_pole_placement_phase_margin(G, pair_os, pair_ts, pm2)
    respec = min(r.candidates, key=lambda c: abs(c.ki - t2.ki) + abs(c.kp - t2.kp))

    def lowest(pm):
        try:
            rr = tune_pid_pole_placement_phase_margin(G, spec["overshoot"], spec["settling_time"], pm)
        except ValueError:
            return None
        return min(rr.candidates, key=lambda c: c.crossover_frequency)
    ki_per_deg = (lowest(60.5).ki - lowest(59.5).ki) / 1.0
    pm_ki = brentq(lambda pm: lowest(pm).ki - t2.ki, 55.0, 60.0, xtol=1e-4)
    at_ki = lowest(pm_ki)

    target = np.log(g_need)
    single = {}
    for e in ESEA_ENTRIES:
        def err(lf, e=e):
            return abs(np.log(complex(esea_plant_ss(p, **{e: np.exp(lf)})(p1))) - target)
        res = minimize_scalar(err, bounds=(-np.log(10), np.log(10)), method="bounded",
                              options=dict(xatol=1e-6))
        d = np.log(complex(esea_plant_ss(p, **{e: np.exp(res.x)})(p1))) - target
        single[e] = dict(factor=float(np.exp(res.x)), mag_pct=100 * float(np.expm1(-d.real)),
                         phase_deg=float(-np.degrees(d.imag)))

    pairs = []
    t_step = np.linspace(0.0, 0.5, 50001)
    names = [e for e in ESEA_ENTRIES if e != "K_L"]
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            e1, e2 = names[i], names[j]

            def f(x, e1=e1, e2=e2):
                d = np.log(complex(esea_plant_ss(p, **{e1: np.exp(x[0]), e2: np.exp(x[1])})(p1))) \
                    - target
                return [d.real, d.imag]
            x, info, ier, _ = fsolve(f, [0.0, 0.0], full_output=True)
            if ier != 1 or max(abs(np.array(f(x)))) > 1e-8 or max(abs(x)) > np.log(10):
                continue
            fac = {e1: float(np.exp(x[0])), e2: float(np.exp(x[1]))}
            Gx = esea_plant_ss(p, **fac)
            m2 = margins(pid_transfer_function(ideal) * Gx)
            Tx = _esea_loop(Gx, t2)
            y = modal_step(Tx, t_step)
            si = step_metrics(t_step, y, final_value=float(np.real(control.dcgain(Tx))))
            pairs.append(dict(factors=fac, pm=m2["phase_margin_deg"],
                              fc_hz=m2["gain_crossover_hz"], overshoot=si["Overshoot"],
                              settling=si["SettlingTime"]))
    best_pair = min(pairs, key=lambda q: abs(q["pm"] - spec["phase_margin_deg"])) if pairs else None

    def fac_text(fac):
        return " and ".join(f"{ENTRY_LABEL[k]} x{v:.3g}" for k, v in fac.items())
    bs = sorted(single.items(), key=lambda kv: abs(kv[1]["mag_pct"]) + abs(kv[1]["phase_deg"]))
    text = (
        f"Eq. (9) is linear in the gains: Table 2 (kp {t2.kp:g}, ki {t2.ki:g}, kd {t2.kd:g}) "
        f"places the pole p1 = {a:.0f} +- {b:.1f}j 1/s (10 %, 0.02 s) only on a plant with G(p1) "
        f"= {abs(g_need):.4f} at {np.degrees(np.angle(g_need)):.1f} deg; Table 1 (our eqs. "
        f"(1)-(6)) gives {abs(g_ours):.4f} at {np.degrees(np.angle(g_ours)):.1f} deg, "
        f"{100 * (abs(ratio) - 1):+.1f} % and {np.degrees(np.angle(ratio)):+.1f} deg away. On our "
        f"plant Table 2 places {pair.real:.1f} +- {pair.imag:.1f}j (zeta {zeta:.3f}: "
        f"{pair_os:.2f} %, 4/sigma = {pair_ts:.4f} s) with a phase margin of {pm2:.2f} deg at "
        f"{fc2:.2f} Hz; the method with that specification ({pair_os:.2f} %, {pair_ts:.4f} s, "
        f"{pm2:.2f} deg) returns kp {respec.kp:.4g}, ki {respec.ki:.4g}, kd {respec.kd:.4g}, i.e. "
        "Table 2 is the method's output on the Table 1 plant for that specification, not the "
        f"stated one. ki is set by eq. (10) and moves {ki_per_deg:.1f} V/(N s) per degree of "
        f"margin (the 10 % tolerance on ki is {abs(0.1 * t2.ki / ki_per_deg):.3f} deg); ki = "
        f"{t2.ki:g} needs {pm_ki:.2f} deg on our plant (kp {at_ki.kp:.4g}, kd {at_ki.kd:.4g}). "
        "No single Table 1 entry closes the G(p1) gap (best factor, mismatch left): "
        + "; ".join(f"{ENTRY_LABEL[k]} x{v['factor']:.3g}"
                    + (" (bound)" if abs(np.log(v['factor'])) > 0.999 * np.log(10) else "")
                    + f": {v['mag_pct']:+.1f} %, {v['phase_deg']:+.1f} deg" for k, v in bs[:4])
        + f". Two entries changed together satisfy eq. (9) exactly ({len(pairs)} pairs within x0.1-"
          "x10), but none also gives eq. (10)'s 60 deg with Table 2"
        + (f" (closest: {fac_text(best_pair['factors'])}, {best_pair['pm']:.1f} deg at "
           f"{best_pair['fc_hz']:.1f} Hz)" if best_pair else "")
        + ". No reading of one or two Table 1 entries, and no reading of the specification but "
          "one Table 2 itself defines, makes eqs. (9)-(10) return Table 2: under the paper's own "
          "method its Tables 1 and 2 are inconsistent at the stated pole")
    return dict(p1=p1, g_ours=g_ours, g_needed=g_need, ratio=ratio, pair=pair,
                pair_zeta=zeta, pair_overshoot=pair_os, pair_settling=pair_ts, pm_table2=pm2,
                fc_table2_hz=fc2, respec=dict(kp=respec.kp, ki=respec.ki, kd=respec.kd),
                ki_per_deg=ki_per_deg, pm_for_ki=pm_ki,
                gains_at_pm_for_ki=dict(kp=at_ki.kp, ki=at_ki.ki, kd=at_ki.kd),
                single=single, pairs=pairs, text=text)


@_memo
def esea_step_inverse(ws):
    """The Table 1 value each Sec. 2.3 step claim needs alone, with the Table 2 gains.

    For each entry of :data:`ESEA_ENTRIES` the factor (x0.1-x10, nearest 1) at which the linear
    step of the Table 2 loop overshoots 8 %, and what that loop then gives for the settling
    time, the gain crossover, the -3 dB bandwidth and the resonance. Returns
    ``{"entries": {entry: dict or None}, "consistent_pairs": [...], "text": str}``.
    """
    from scipy.optimize import brentq
    p = leal.SETUPS["esea_s2"][1]
    t2 = leal.LEAL_JUNIOR_2016_ESEA_GAINS

    def lm(e, f):
        G = esea_plant_ss(p, **{e: f})
        m = loop_metrics(_esea_loop(G, t2), step="modal")
        m["fc_hz"] = margins(pid_transfer_function(t2) * G)["gain_crossover_hz"]
        return m

    t_os = np.linspace(0.0, 0.2, 20001)

    def overshoot(e, f):
        """Linear overshoot [%] re the DC gain (the peak is within 0.2 s); nan if unstable."""
        T = _esea_loop(esea_plant_ss(p, **{e: f}), t2)
        if np.any(np.asarray(minimal_poles(T)).real >= 0):
            return np.nan
        y = modal_step(T, t_os)
        return 100.0 * (y.max() / float(np.real(control.dcgain(T))) - 1.0)
    grid = np.geomspace(0.1, 10.0, 11)
    out = {}
    for e in ESEA_ENTRIES:
        os_ = [overshoot(e, f) for f in grid]
        brackets = [i for i in range(len(grid) - 1)
                    if np.isfinite(os_[i]) and np.isfinite(os_[i + 1])
                    and (os_[i] - 8.0) * (os_[i + 1] - 8.0) <= 0]
        if not brackets:
            out[e] = None
            continue
        i = min(brackets, key=lambda k: abs(np.log(np.sqrt(grid[k] * grid[k + 1]))))
        f8 = float(np.exp(brentq(lambda lf: overshoot(e, np.exp(lf)) - 8.0,
                                 np.log(grid[i]), np.log(grid[i + 1]), xtol=1e-4)))
        m = lm(e, f8)
        out[e] = dict(factor=f8, overshoot=m["linear_overshoot"], settling=m["linear_settling"],
                      fc_hz=m["fc_hz"], bandwidth_hz=m["bandwidth_hz"],
                      resonance_hz=m["resonance_hz"])
    v = _esea_values(p)
    parts = []
    for e, d in out.items():
        if d is None:
            parts.append(f"{ENTRY_LABEL[e]}: no value gives 8 %")
            continue
        parts.append(f"{ENTRY_LABEL[e]} = {v[e] * d['factor']:.3g} (x{d['factor']:.3g}): "
                     f"settling {d['settling']:.3g} s, crossover {d['fc_hz']:.3g} Hz, -3 dB "
                     f"{fmt(d['bandwidth_hz'])} Hz, resonance {fmt(d['resonance_hz'])} Hz")
    pairs = esea_tuning_inverse(ws)["pairs"]
    text = ("With the Table 2 gains, the Table 1 value that alone gives the 8 % overshoot "
            "(linear step), and what the loop then does: " + "; ".join(parts)
            + ". None gives 0.03 +- 0.0075 s together with a crossover (the paper's 40 Hz band) "
              "within 10 % of 40 Hz and a resonance above 200 Hz.")
    if pairs:
        text += (f" The {len(pairs)} two-entry readings on which Table 2 satisfies eq. (9) (the "
                 "stated pole is placed) give "
                 f"{min(q['overshoot'] for q in pairs):.3g}-{max(q['overshoot'] for q in pairs):.3g}"
                 f" % and {min(q['settling'] for q in pairs):.3g}-"
                 f"{max(q['settling'] for q in pairs):.3g} s: wherever Table 2 places the stated "
                 "pole its 4/200 = 0.02 s settling governs, never 0.03 s. Cause not found")
    return dict(entries=out, text=text)


def esea_s4_modes(ws):
    """Why the Sec. 4 ESEA (output locked, Fig. 23) has one closed-loop ``|F/F_ref|`` feature
    and one ``|Z|`` peak: its only mechanical mode and the slow PI pole, in numbers (dict with ``text``)."""
    p = leal.SETUPS["esea_s4"][1]
    v = _esea_values(p)
    m_ref = v["J_T"] / v["np"] ** 2                       # J_T reflected to the nut [kg]
    f_mode = float(np.sqrt(v["K"] / m_ref) / (2 * np.pi))
    c_emf = v["Kt"] * v["Kb"] / v["Ra"] / v["np"] ** 2   # back-EMF damping at the nut [N s/m]
    zeta = float((c_emf + v["C_T"] / v["np"] ** 2 + v["C"]) / (2 * np.sqrt(v["K"] * m_ref)))
    ol = np.sort(np.asarray(minimal_poles(ws.plant("esea_s4"))).real)
    m_max = float(v["K"] / (2 * np.pi * 100.0) ** 2)
    arm = leal.LEAL_JUNIOR_2016_ESEA.arm
    f_arm = float(np.sqrt(v["K"] / arm.mass) / (2 * np.pi))
    text = (f"The Sec. 4 ESEA has one mechanical mode: J_T reflected through n p/2pi, "
            f"{m_ref:.0f} kg at the nut (eq. (3) lumps the nut sub-assembly into J_T), on the "
            f"{v['K']:.4g} N/m spring with the output locked (Fig. 23): sqrt(K/m) = {f_mode:.1f} Hz, "
            f"damped by the back-EMF (K_T K_b/R_a/(n p/2pi)^2 = {c_emf:.3g} N s/m) to zeta "
            f"{zeta:.2f}, i.e. the plant's poles are real ({', '.join(f'{x:.0f}' for x in ol)} 1/s). "
            f"A resonance above 100 Hz on this spring needs a moving mass below {m_max:.2f} kg; "
            f"Table 1's only one is the arm M = {arm.mass:g} kg, sqrt(K/M) = {f_arm:.0f} Hz, which "
            "the Sec. 4 set-up (load stiffness and damping left out, output locked) removes")
    return dict(reflected_mass_kg=m_ref, mode_hz=f_mode, mode_zeta=zeta, plant_poles=ol.tolist(),
                max_mass_for_100hz_kg=m_max, arm_mode_hz=f_arm, text=text)



@_memo
def hsea_s4_reference_spec(ws):
    """The paper's method on the Sec. 4 HSEA plant with the reference work's 12 % / 0.07 s:
    (candidate, loop metrics) or (None, message)."""
    try:
        r = tune_pid_pole_placement_phase_margin(ws.plant("hsea_s4"), **leal.REFERENCE_WORK_SPEC)
    except ValueError as e:
        return None, str(e)
    c = first_admissible(r)
    if c is None:
        return None, "no admissible solution"
    p = leal.SETUPS["hsea_s4"][1]
    g = PidGains(c.kp, c.ki, c.kd, p.gains.derivative_filter_frequency)
    return c, loop_metrics(drop_pressure_sum_mode(
        control.feedback(pid_transfer_function(g) * ws.plant("hsea_s4"), 1)))

@_memo
def esea_s4_slow_tail(ws):
    """The Sec. 4 ESEA step: the slow closed-loop pole next to the PI zero ki/kp and the tail it
    leaves, which sets our 2 % settling time; and the Sec. 4.2.2 sentence that is Sec. 2.3's."""
    kind, p, _ = ws.setup("esea_s4")
    T = control.ss(ws.closed_loop("esea_s4"))
    A, B, C = (np.asarray(x, dtype=float) for x in (T.A, T.B, T.C))
    lam, V = np.linalg.eig(A)
    amp = (C[0] @ V) * np.linalg.solve(V, B[:, 0]) / lam      # step coefficient of exp(lam t)
    real = np.abs(lam.imag) < 1e-9 * np.abs(lam)
    k = int(np.argmin(np.where(real, -lam.real, np.inf)))
    pole, a_slow = float(lam[k].real), float(np.real(amp[k]))
    dc = float(np.real(control.dcgain(T)))
    rel = abs(a_slow) / dc
    t_2pc = float(np.log(rel / 0.02) / -pole) if rel > 0.02 else 0.0
    zero = p.gains.ki / p.gains.kp
    info, _, _ = ws.step("esea_s4")
    text = (f"Sec. 4.2.2's ESEA sentence ('{leal.ESEA_STEP_SENTENCES[1]}') is Sec. 2.3's ('"
            f"{leal.ESEA_STEP_SENTENCES[0]}'), and the whole paragraph with its HSEA 12 % / 0.07 s is "
            "Sec. 2.3's (the same copy the HSEA Sec. 4 rows note): the 0.03 s is the Sec. 2 "
            "set-up's claim (row esea_s2_settling), not a result of the Sec. 4 plant. On the Sec. 4 "
            f"plant the method's gains put the PI zero at ki/kp = {zero:.2f} 1/s and a closed-loop "
            f"pole beside it at {pole:.2f} 1/s whose step term is {100 * rel:.2f} % of the final "
            f"value: it stays outside the 2 % band until ln({rel:.4f}/0.02)/{-pole:.2f} = "
            f"{t_2pc:.4f} s, which is our settling time (sampled {info['SettlingTime']:.4f} s)"
            if info is not None else "")
    return dict(pi_zero=zero, slow_pole=pole, slow_fraction=rel, t_2pc=t_2pc, text=text)

def placed_pair(settling_time):
    """The pole pair the paper's tuning places for its 10 % overshoot and ``settling_time``."""
    from drake_actuators.control.tuning import dominant_poles
    return dominant_poles(leal.TUNING_SPEC["overshoot"], settling_time)
