"""The joint readings of "Actuators for Improving Robotic Arm Safety While Maintaining
Performance: A Comparison Study": the computations of :mod:`analysis.reproduce.arm_safety`'s
explanations that run the case's set-ups again with other readings of its unstated values
(the motor values J_1 and the friction's side, the PA/HPEA's viscous term and velocity filter,
the supply pressure as gauge) and the sensitivity to each assumed value; the Figs. 15-16 point
(:func:`mif_point`). The set-ups themselves are in :mod:`diagrams.cases.arm_safety`.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from analysis.arm_collision import simulate_arm_collision
from analysis.reproduce.arm_safety_figures import curve as _curve
from analysis.reproduce.registry import claim, published
from diagrams.arm_safety import ArmSafetyParams
from diagrams.cases import arm_safety as case
from diagrams.cases.arm_safety import DRD, DRD_SHORT, PEAK_EE_SPEED, PROTOCOL
from drake_actuators.control.joint_control import quintic_reference, sea_gains

#: The actuators of the comparison (the PA/HPEA use none of the motor values).
_ACTS = list(case.ACTUATORS)


def mif_point(point, params: ArmSafetyParams = case.ARM_SAFETY):
    """One Fig. 15/16 point (top level, so a process pool can run it): MIF [N] of the case's
    set-up :func:`diagrams.cases.arm_safety.fig15_run`."""
    return simulate_arm_collision(**case.fig15_run(point, params)).mif


def _max_err(r):
    t = r.time
    m = t <= PROTOCOL["rmse_window"]
    return float(np.max(np.abs(r["desired"][0][m] - r["angle"][m])))


def _within_claim(claim_id, value):
    from analysis.calibrate import Target, within
    c = claim(claim_id)
    return within(value, Target(c.id, c.published, tolerance=c.tolerance, check=c.check))


def _fig15_reading(ws, actuator, reaction, drd, side, motor_inertia):
    """``(stiffness, MIF)`` arrays of one Fig. 15/16 curve on the report's grid with the motor
    values read as in :func:`joint_readings` (the friction's side, J_1)."""
    return ws.fig15_reading(actuator, reaction, drd, side, float(motor_inertia))


#: The Fig. 15 optimum claims of the actuators whose motor values (J_1, friction) the joint
#: readings vary: claim id -> (actuator, reaction, DRD).
_FIG15_MOTOR_OPTIMA = {"fig15_cea_nr_opt": ("cea", "none", 0.0),
                       "fig15_cea_tao_opt": ("cea", "tao", DRD),
                       "fig15_cea_wta_opt": ("cea", "wta", DRD),
                       "fig15_sea_tao_below_limit": ("sea", "tao", DRD)}


def _opt_at_j474(ws, a, reaction, drd, claim_id, value):
    """``(explained, text, values)`` for a CEA/SEA Fig. 15 optimum: the optimum again at the
    J_1 the CEA's published 474 N needs with the friction on either side (the
    :func:`joint_readings`' inference). Only where the documented set misses the claim."""
    c = claim(claim_id)
    need = joint_readings(ws)["j_474"]
    at, parts, hits = {}, [], []
    for side, info in need.items():
        j = info["motor_inertia"]
        if j is None:
            continue
        k, m = _fig15_reading(ws, a, reaction, drd, side, j)
        i = int(np.argmin(m))
        at[side] = dict(motor_inertia=j, mif=float(m[i]), optimal_stiffness=float(k[i]))
        ok = _within_claim(claim_id, float(m[i]))
        hits += [side] if ok else []
        parts.append(f"friction on the {side} side, J_1 = {j:.3g} kg m^2: {m[i]:.0f} N at "
                     f"{k[i] / 1e3:g} kN/m" + (" (within the tolerance)" if ok else ""))
    sign = {"less": "below ", "greater": "above ", "approx": ""}[c.check]
    text = (f"the paper omits J_1, which sets the {a.upper()}'s reflected inertia J_1 R_g1^2 "
            "(eq. 4) and so the energy the covering must absorb; at the J_1 that the paper's "
            f"own {published('mif_constrained_cea'):g} N (Fig. 11, CEA) needs -- inferred from "
            "that claim, not fitted to this one "
            "-- this optimum on the same grid is: " + "; ".join(parts)
            + f" (paper: {sign}{c.published:g} N; documented J_1 = "
            f"{case.ARM_SAFETY.motor.motor_inertia:g}: {value:.0f} N). ")
    if hits:
        text += ("The unstated J_1 accounts for the difference. See the joint readings "
                 "section for which claims each reading reproduces.")
    else:
        text += (f"Cause not found: J_1 read from the {published('mif_constrained_cea'):g} N "
                 "does not reproduce it.")
    return bool(hits), text, at


def pneumatic_torque_need(viscous="rack"):
    """``(peak need, capacity PA, capacity HPEA, fraction of 0-2 s above the PA's capacity,
    peak friction)`` [N m, -]: the torque the Sec. 6.1 trajectory needs, I_r1 theta_d'' + the
    seal friction of eq. (21) at theta_d' (``viscous`` as in
    :func:`diagrams.cases.arm_safety.pneumatic_actuator`), against (P_s - P_atm) A_g r_p
    (+ tau_M,HPEA,max)."""
    a = case.PA_PARAMS.actuator
    rp, v = a.pinion_radius, a.valve
    c = a.viscous_friction * rp * (rp if viscous == "rack" else 1.0)
    t = np.arange(0.0, PROTOCOL["rmse_window"] + 5e-5, 1e-4)
    q = np.array([quintic_reference(float(x), case.TRAJECTORY) for x in t])
    fr = rp * a.coulomb_friction * np.sign(q[:, 1]) + c * q[:, 1]
    need = np.abs(case.ARM_SAFETY.arm_inertia * q[:, 2] + fr)
    cap = (v.supply_pressure - v.atmospheric_pressure) * a.piston_area * rp
    cap_h = cap + case.HPEA_PARAMS.actuator.motor_torque_limit
    return (float(need.max()), float(cap), float(cap_h), float(np.mean(need > cap)),
            float(np.abs(fr).max()))


def _ptrack(ws, actuator, cutoff_hz=None, viscous="rack"):
    """``(RMSE, largest error)`` [mrad] of a PA/HPEA tracking run (see Workspace.pneumatic)."""
    r = ws.pneumatic(actuator, "none", False, PROTOCOL["rmse_window"],
                     None if cutoff_hz is None else float(cutoff_hz), viscous)
    return r.rmse * 1e3, _max_err(r) * 1e3


def pneumatic_readings(ws) -> dict:
    """The PA/HPEA tracking rows against the two unstated readings that move them: eq. (21)'s
    viscous term (rack / joint, :func:`diagrams.cases.arm_safety.pneumatic_actuator`) and the
    velocity-filter cutoff (assumed 50 Hz): the cutoff each published RMSE needs (bisection), the
    sibling numbers there, and the torque the trajectory needs against the capacity."""
    return _pneumatic_readings_cached(ws)


@functools.lru_cache(maxsize=None)
def _pneumatic_readings_cached(ws):
    from analysis.calibrate import Target, value_needed
    out = dict(torque={}, tracking={}, needed={})
    for visc in ("rack", "joint"):
        need, cap, cap_h, frac, fr = pneumatic_torque_need(visc)
        out["torque"][visc] = dict(peak_need_Nm=need, capacity_pa_Nm=cap, capacity_hpea_Nm=cap_h,
                                   fraction_above_pa=frac, peak_friction_Nm=fr)
        for a in ("pa", "hpea"):
            out["tracking"][(a, visc)] = _ptrack(ws, a, None, visc)
    lo, hi = PROTOCOL["pneumatic_cutoff_bounds"]
    for a in ("pa", "hpea"):
        c = claim(f"rmse_{a}")
        t = Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
        for visc in ("rack", "joint"):
            def ev(v, a=a, visc=visc):
                return {t.id: _ptrack(ws, a, v["fc"], visc)[0]}
            fc, seen = value_needed(ev, t, "fc", (lo, hi), rtol=0.02)
            info = dict(cutoff_hz=fc, evaluated={float(k): float(v) for k, v in seen.items()})
            if fc is not None:
                other = "hpea" if a == "pa" else "pa"
                own, oth = _ptrack(ws, a, fc, visc), _ptrack(ws, other, fc, visc)
                info.update(rmse=own[0], max_error=own[1], other_rmse=oth[0],
                            other_max_error=oth[1],
                            mif_constrained_pa=ws.pneumatic("pa", "constrained", False, None, fc,
                                                            visc).mif,
                            mif_constrained_hpea=ws.pneumatic("hpea", "constrained", False, None,
                                                              fc, visc).mif)
            out["needed"][(a, visc)] = info
    # the PA's largest error over its RMSE, over every run made (the paper: 40 / 15.2)
    ratios = [m / r for (a, _), (r, m) in out["tracking"].items() if a == "pa"]
    for (a, visc), info in out["needed"].items():
        ratios += [m / r for r, m in (_ptrack(ws, "pa", f, visc) for f in info["evaluated"])]
    out["pa_max_over_rmse"] = (min(ratios), max(ratios))
    return out


def _pa_wta5_point(k, supply_pressure=None):
    """MIF [N] of the PA's 5 ms WTA at covering stiffness ``k`` (P_s absolute, or the given)."""
    act = case.pneumatic_actuator("pa", supply_pressure=supply_pressure)
    cov = dataclasses.replace(case.ARM_SAFETY.covering, stiffness=float(k))
    return simulate_arm_collision(act, head="constrained", covering=cov, reaction="wta",
                                  drd=DRD_SHORT, t_final=PROTOCOL["t_final"],
                                  integrator=PROTOCOL["integrator"],
                                  accuracy=PROTOCOL["accuracy"],
                                  log=("contact_force", "angle", "desired")).mif


def _travel_after_contact(a):
    """``(travel [mm], time [ms] to 90 % of the reversed torque)`` of the EE after first contact
    with a zero-stiffness covering, 5 ms WTA: how far the arm goes before it withdraws."""
    cov = dataclasses.replace(case.ARM_SAFETY.covering, stiffness=0.0)
    r = simulate_arm_collision(a, head="constrained", covering=cov, reaction="wta",
                               drd=DRD_SHORT, t_final=PROTOCOL["t_final"],
                               integrator=PROTOCOL["integrator"],
                               accuracy=PROTOCOL["accuracy"],
                               log=("angle", "desired", "contact_force", "reaction",
                                    "actuator_torque"))
    t, q = r.time, np.ravel(r["angle"])
    t_c = t[int(np.argmax(np.ravel(r["reaction"]) != 0))] - DRD_SHORT
    after = (t >= t_c) & (t <= t_c + 0.1)     # the stop and the reversal, before the withdrawal
    x = case.ARM_SAFETY.length * (np.cos(np.interp(t_c, t, q)) - np.cos(q[after]))
    tau = np.ravel(r["actuator_torque"])[after]
    return 1e3 * float(x.max()), 1e3 * float(t[after][np.argmax(tau < 0.9 * tau.min())] - t_c)


@functools.lru_cache(maxsize=None)
def pa_wta5_readings() -> dict:
    """The PA's 5 ms WTA optimum on a finer grid, with P_s = 6 bar read as gauge, and the EE's
    travel after contact (PA, HPEA) with a zero-stiffness covering."""
    v = case.PA_PARAMS.actuator.valve
    gauge = v.supply_pressure + v.atmospheric_pressure
    fine = [_pa_wta5_point(k) for k in case.PA_WTA5_FINE]
    g = [_pa_wta5_point(k, gauge) for k in case.PA_WTA5_FINE]
    i, j = int(np.argmin(fine)), int(np.argmin(g))
    return dict(fine=(fine[i], case.PA_WTA5_FINE[i]), gauge=(g[j], case.PA_WTA5_FINE[j]),
                travel={a: _travel_after_contact(a) for a in ("pa", "hpea")},
                available_mm=1e3 * (case.ARM_SAFETY.covering.thickness
                                    - case.ARM_SAFETY.covering.min_thickness))


def _pa_wta5_text():
    d = pa_wta5_readings()
    (fm, fk), (gm, gk) = d["fine"], d["gauge"]
    (tp, rp), (th, _) = d["travel"]["pa"], d["travel"]["hpea"]
    return (f". On a finer grid ({len(case.PA_WTA5_FINE)} stiffnesses to 7 kN/m) the optimum is "
            f"{fm:.1f} N at {fk / 1e3:g} kN/m; with P_s = 6 bar read as gauge {gm:.1f} N at "
            f"{gk / 1e3:g} kN/m. With a zero-stiffness covering the PA's EE travels {tp:.2f} mm "
            f"after contact, more than the {d['available_mm']:.1f} mm the covering allows, its "
            f"torque reaching 90 % of the reversed value {rp:.0f} ms after contact (the chamber "
            f"pressures reverse through the valves); the HPEA, whose motor reverses at once, "
            f"travels {th:.2f} mm and stays inside it. The paper's 'almost zero' needs a PA that "
            "stops inside the covering, which no reading tried here gives")


def _cea_fine_optimum(p, reaction, drd):
    """``(MIF, stiffness)`` of the CEA's Fig. 15 optimum on PROTOCOL's fine grid, params ``p``."""
    ks = PROTOCOL["sweep_stiffness_fine_cea"]
    v = [mif_point(dict(actuator="cea", stiffness=k, reaction=reaction, drd=drd), p) for k in ks]
    i = int(np.argmin(v))
    return float(v[i]), float(ks[i])


def cea_wta_inertia(ws) -> dict:
    """The J_1 (friction on the motor, eq. 5 as printed) at which the CEA's WTA optimum (DRD
    25 ms, fine grid) is the published 82 N, and the CEA's other Fig. 11/15 numbers there
    against the documented J_1: ``toward`` is True when each of them moves toward the paper."""
    return _cea_wta_inertia_cached(ws)


@functools.lru_cache(maxsize=None)
def _cea_wta_inertia_cached(ws):
    from analysis.calibrate import Target, value_needed
    c = claim("fig15_cea_wta_opt")
    t = Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
    j, seen = value_needed(
        lambda v: {t.id: _cea_fine_optimum(case.reading_params("motor", v["J"]), "wta", DRD)[0]},
        t, "J", PROTOCOL["cea_wta_inertia_bounds"], rtol=0.05)
    out = dict(motor_inertia=j, evaluated={float(k): float(x) for k, x in seen.items()},
               toward=False)
    if j is None:
        return out
    others = {}
    for name, (reaction, d) in (("fig15_cea_nr_opt", ("none", 0.0)),
                                ("fig15_cea_tao_opt", ("tao", DRD))):
        others[name] = tuple(_cea_fine_optimum(case.reading_params("motor", x), reaction, d)[0]
                             for x in (case.ARM_SAFETY.motor.motor_inertia, j))
    others["mif_constrained_cea"] = tuple(
        ws.run("cea", "constrained", False, None, case.reading_params("motor", x)).mif
        for x in (case.ARM_SAFETY.motor.motor_inertia, j))
    wta_at = _cea_fine_optimum(case.reading_params("motor", j), "wta", DRD)
    zero5 = mif_point(dict(actuator="cea", stiffness=0.0, reaction="wta", drd=DRD_SHORT),
                      case.reading_params("motor", j))
    toward = all(abs(np.log(b / published(k))) <= abs(np.log(a / published(k)))
                 for k, (a, b) in others.items())
    out.update(mif=wta_at[0], optimal_stiffness=wta_at[1], others=others,
               mif_wta5_zero_stiffness=zero5,
               toward=bool(toward and zero5 < PROTOCOL["zero_force"]))
    return out


def _cea_wta_inertia_text(d) -> str:
    if d["motor_inertia"] is None:
        ev = d["evaluated"]
        return (f"On the fine grid no J_1 in {min(ev):.2g}-{max(ev):.2g} kg m^2 gives "
                f"{published('fig15_cea_wta_opt'):g} N (optimum {min(ev.values()):.0f}-"
                f"{max(ev.values()):.0f} N).")
    o = d["others"]
    return (f"On the finer grid of {len(PROTOCOL['sweep_stiffness_fine_cea'])} stiffnesses "
            f"the published {published('fig15_cea_wta_opt'):g} N needs J_1 = "
            f"{d['motor_inertia']:.3g} kg m^2 ({d['mif']:.1f} N at "
            f"{d['optimal_stiffness'] / 1e3:g} kN/m), between the documented "
            f"{case.ARM_SAFETY.motor.motor_inertia:g} and the "
            f"{max(PROTOCOL['cea_wta_inertia_bounds']):.2g} the 474 N needs. There the CEA's "
            "other numbers move " + ("toward" if d["toward"] else "not all toward")
            + " the paper but do not reach it (documented J_1 -> this J_1, paper): "
            + "; ".join(f"{k} {a:.0f} -> {b:.0f} N ({published(k):g})" for k, (a, b) in o.items())
            + f"; the 5 ms WTA at zero stiffness still gives {d['mif_wta5_zero_stiffness']:.1f} "
            "N. No one J_1 gives all four CEA numbers: each needs its own (the 474 N "
            f"{max(PROTOCOL['cea_wta_inertia_bounds']):.2g}). The main verdict stays on the "
            "documented J_1.")


def sensitivity(ws, actuators=("cea", "sea"), factors=None):
    """MIF (constrained, no covering) and CEA RMSE for each assumed numeric value x factors."""
    factors = factors or PROTOCOL["sensitivity_factors"]
    base = case.ARM_SAFETY
    rows = []
    variants = case.sensitivity_variants(base)
    for a in actuators:
        m0 = ws.run(a).mif
        for name, make in variants.items():
            for f in tuple(factors) + ((10.0,) if name == "motor_inertia" else ()):
                r = ws.run(a, "constrained", False, None, make(f))
                rows.append(dict(actuator=a, assumption=name, factor=f, mif=r.mif,
                                 mif_base=m0, change_pct=100 * (r.mif / m0 - 1)))
    return rows


def _k_tau_p_zero_inertia(p=None) -> float:
    """The smallest J_1 for which eq. (48) gives K_tau_p1 >= 0: K_s1 / (R_g1^2 w_in^2)."""
    p = p or case.ARM_SAFETY
    m = p.motor
    g = sea_gains(p.arm_inertia, m.motor_inertia, m.gear_ratio, m.spring_stiffness,
                  p.bandwidth_hz, p.zeta, p.zeta)
    return m.spring_stiffness / (m.gear_ratio ** 2 * g.wn_in ** 2)


#: The claims whose published numbers the motor values (J_1, the friction's side) act on
#: (Sec. 6.3); their values, tolerances and checks are read from the claims.
READING_TARGETS = ("rmse_cea", "max_error_cea", "rmse_sea", "max_error_sea",
                   "mif_constrained_cea", "fig11_cea_largest")


def _reading_outputs(ws, p):
    """The model's value of every READING_TARGETS entry with the parameters ``p``."""
    out = {}
    for a in ("cea", "sea"):
        r = ws.run(a, "none", False, PROTOCOL["rmse_window"], p)
        out[f"rmse_{a}"] = r.rmse * 1e3
        out[f"max_error_{a}"] = _max_err(r) * 1e3
    mifs = {a: ws.run(a, "constrained", False, None, p).mif for a in ("cea", "sea")}
    for a in _ACTS[2:]:                   # the PA/HPEA do not use the motor values
        mifs[a] = ws.run(a).mif
    out["mif_constrained_cea"] = mifs["cea"]
    out["fig11_cea_largest"] = mifs["cea"] / max(v for k, v in mifs.items() if k != "cea")
    out["mif_constrained_sea"] = mifs["sea"]
    if "pa" in mifs:
        out["fig11_pa_smallest"] = mifs["pa"] / min(v for k, v in mifs.items() if k != "pa")
    return out


@functools.lru_cache(maxsize=None)
def _readings_cached(ws):
    from analysis.calibrate import Target, compare_readings, value_needed
    targets = [Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
               for c in map(claim, READING_TARGETS + ("fig11_pa_smallest",))]
    j0, j_k = case.ARM_SAFETY.motor.motor_inertia, _k_tau_p_zero_inertia()
    readings = {
        f"motor side, J_1 = {j0:.2g} (documented set)": ("motor", j0),
        f"motor side, J_1 = {j_k:.2g} (K_tau_p1 = 0)": ("motor", j_k),
        f"joint side, J_1 = {j0:.2g}": ("joint", j0),
        f"joint side, J_1 = {j_k:.2g} (K_tau_p1 = 0)": ("joint", j_k),
    }
    extra = {}

    def evaluate(v):
        o = _reading_outputs(ws, case.reading_params(v["side"], v["J"]))
        extra[(v["side"], v["J"])] = o
        return o
    rows = compare_readings(evaluate, targets,
                            {k: dict(side=s, J=j) for k, (s, j) in readings.items()})
    # the J_1 at which the CEA's MIF is the published 474 N, for either friction side (CEA
    # runs only), and whether the CEA then still follows the Sec. 6.1 trajectory within tau_max1
    mif_t = next(t for t in targets if t.id == "mif_constrained_cea")
    need = {}
    for side in ("motor", "joint"):
        def cea_mif(v, side=side):
            return {mif_t.id: ws.run("cea", "constrained", False, None,
                                     case.reading_params(side, v["J"])).mif}
        j, seen = value_needed(cea_mif, mif_t, "J", (j0, 3 * j_k), rtol=0.02)
        info = dict(motor_inertia=j, evaluated={float(k): float(x) for k, x in seen.items()})
        if j is not None:
            r = ws.run("cea", "none", False, PROTOCOL["rmse_window"], case.reading_params(side, j))
            tm = np.abs(r["motor_torque"][r.time <= PROTOCOL["rmse_window"]])
            info.update(rmse_mrad=r.rmse * 1e3, max_error_mrad=_max_err(r) * 1e3,
                        saturated_fraction=float(np.mean(
                            tm >= case.ARM_SAFETY.motor.torque_limit * (1 - 1e-9))))
        need[side] = info
    return dict(targets=targets, rows=rows, outputs=extra, j_k=j_k, j_474=need)


def joint_readings(ws) -> dict:
    """The motor values of Sec. 6.1 item 2 read jointly: each combination of the friction's side
    (eq. 5 as printed: on the motor; or on the joint) and J_1 (the documented 1e-4 kg m^2, or the
    smallest J_1 for which eq. (48) gives K_tau_p1 >= 0) against the tracking and CEA-MIF
    numbers (:data:`READING_TARGETS`), plus the J_1 the 474 N needs with the friction at the
    joint. The main verdicts stay on the documented set
    (``diagrams.cases.arm_safety.ASSUMPTIONS``)."""
    return _readings_cached(ws)


def _friction_mismatch(side: str) -> float:
    """Joint-side friction left uncompensated [N m] by the 25 % low estimate at the peak
    trajectory speed 1.8/L_1 (:data:`PEAK_EE_SPEED`), with the friction read on ``side``."""
    p = case.reading_params(side, case.ARM_SAFETY.motor.motor_inertia)
    m, v = p.motor, PEAK_EE_SPEED / p.length
    return (1 - p.friction_factor) * (m.coulomb + m.viscous * m.gear_ratio * v) * m.gear_ratio


def _j474_text(need) -> str:
    """What J_1 the CEA's published 474 N needs on each friction side, and what it costs."""
    parts = []
    for side, info in need.items():
        j = info["motor_inertia"]
        if j is None:
            ev = info["evaluated"]
            parts.append(f"with the friction on the {side} side no J_1 between {min(ev):.2g} "
                         f"and {max(ev):.2g} kg m^2 gives it (MIF {min(ev.values()):.0f}-"
                         f"{max(ev.values()):.0f} N)")
        else:
            parts.append(f"with the friction on the {side} side it needs J_1 = {j:.3g} kg m^2, "
                         f"at which the CEA tracks at {info['rmse_mrad']:.2f} mrad RMSE "
                         f"(largest error {info['max_error_mrad']:.2f} mrad) with its motor "
                         f"torque at tau_max1 for {100 * info['saturated_fraction']:.1f} % of "
                         "the first 2 s")
    return f"The CEA's {published('mif_constrained_cea'):g} N: " + "; ".join(parts) + "."


def _readings_section(ws):
    d = joint_readings(ws)
    ts = d["targets"]
    sign = {"less": "<", "greater": ">", "approx": ""}
    head = ("| reading | " + " | ".join(f"{t.id} ({sign[t.check]}{t.published:g})" for t in ts)
            + " | SEA MIF [N] | reproduced |")
    tab = [head, "|" + "---|" * (len(ts) + 3)]
    for r in d["rows"]:
        o = d["outputs"][(r.values["side"], r.values["J"])]
        cells = [f"{r.outputs[t.id]:.{2 if r.outputs[t.id] < 100 else 0}f}"
                 + (" ok" if r.within[t.id] else "") for t in ts]
        tab.append(f"| {r.name} | " + " | ".join(cells)
                   + f" | {o['mif_constrained_sea']:.0f} | {r.n_within}/{len(ts)} |")
    best = max(d["rows"], key=lambda r: (r.n_within, -r.rms))
    first = d["rows"][0]
    dm, dj = _friction_mismatch("motor"), _friction_mismatch("joint")
    m = case.ARM_SAFETY.motor
    txt = (f"The friction values of Sec. 6.1 item 2 (tau_C1 = {m.coulomb} N m, C_v1 = "
           f"{m.viscous} N m s/rad) act on the motor in eq. (5) as printed. Read so, the 25 % low "
           f"estimate of Sec. 6.2 leaves up to {dm:.1f} N m of joint friction uncompensated at "
           f"the peak speed {PEAK_EE_SPEED:g}/L_1, which contradicts Sec. 6.3.1: the PA's "
           "'about 7 N m' "
           "difference between estimated and actual friction is called much larger than the "
           "CEA's and SEA's. Read at the joint (the same numbers acting on theta_1) the "
           f"difference is {dj:.3f} N m. J_1 is not given; {d['j_k']:.2g} kg m^2 is the "
           "smallest value for which the paper's own tuning (eq. 48) gives a non-negative "
           "K_tau_p1. "
           f"The documented set reproduces {first.n_within} of {len(ts)} of these numbers; "
           f"the reading '{best.name}' reproduces {best.n_within} (log-ratio RMS "
           f"{best.rms:.3f} against {first.rms:.3f}). "
           + _j474_text(d["j_474"]) + " "
           + (f"The reading '{best.name}' reproduces all of them." if best.n_within == len(ts)
              else "No reading of these two values reproduces all of them: "
              + "; ".join(f"'{r.name}' misses " + ", ".join(t.id for t in ts if not r.within[t.id])
                          for r in d["rows"]) + ".")
           + " The main verdicts stay on the documented set.")
    # the Fig. 15 optima of the actuators that use the motor values, at the J_1 the 474 N needs
    need = d["j_474"]
    lines = []
    for cid, (a, reaction, drd) in _FIG15_MOTOR_OPTIMA.items():
        cells = []
        for side, info in need.items():
            if info["motor_inertia"] is None:
                continue
            k, m = _fig15_reading(ws, a, reaction, drd, side, info["motor_inertia"])
            ok = _within_claim(cid, float(m.min()))
            cells.append(f"{m.min():.0f} N{' ok' if ok else ''}")
        base = min(_curve(ws, a, reaction, drd)[1])
        lines.append(f"| {cid} ({published(cid):g}) | {base:.0f} N"
                     f"{' ok' if _within_claim(cid, float(base)) else ''} | "
                     + " | ".join(cells) + " |")
    sides = [s for s, i in need.items() if i["motor_inertia"] is not None]
    fig15 = ("\n\nThe Fig. 15 optima of the CEA and SEA (the actuators that use these motor "
             f"values; report grid) at the J_1 the {published('mif_constrained_cea'):g} N needs -- "
             "one value inferred from one "
             "claim, checked against four others:\n\n"
             "| claim (paper) | documented set | " + " | ".join(
                 f"{s} side, J_1 = {need[s]['motor_inertia']:.3g}" for s in sides) + " |\n"
             + "|---|---|" + "---|" * len(sides) + "\n" + "\n".join(lines))
    return "### Joint readings of the motor values (J_1, the friction's side)\n\n" + txt + \
        "\n\n" + "\n".join(tab) + fig15
