"""Claims of "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study" (Secs. 6.3, 7), and how we compute each.

Model: :mod:`diagrams.arm_safety` (joint 1 of a UR5-like arm with a 3 kg payload, the CEA/SEA of
that module's diagram, the PA/HPEA of ``diagrams.arm_pneumatic``) with the paper's case,
:mod:`diagrams.cases.arm_safety`: the Sec. 6.1 parameters, the Sec. 6.2 encoder quantization and
25 % low friction estimates, the values the paper omits (``ASSUMPTIONS``,
``PNEUMATIC_ASSUMPTIONS``) and the protocol choices (``PROTOCOL``). Nothing was tuned to a
published number; the report's last section gives the headline MIFs' sensitivity to each assumed
value. The joint readings are computed in :mod:`analysis.reproduce.arm_safety_readings`, the
figures drawn in :mod:`analysis.reproduce.arm_safety_figures`.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import os
import types

import numpy as np

from analysis.arm_collision import ISO_HEAD_LIMIT, simulate_arm_collision
from analysis.reproduce.arm_safety_figures import (_COV, _COVERING, _LIMIT, animation_section,
                                                   curve as _curve, draw_figures)
from analysis.reproduce.arm_safety_readings import (_cea_wta_inertia_text, _j474_text,
                                                    _max_err, _opt_at_j474, _pa_wta5_text,
                                                    _readings_section, _within_claim,
                                                    cea_wta_inertia, joint_readings, mif_point,
                                                    pneumatic_readings, sensitivity)
from analysis.reproduce.registry import (Claim, Outcome, assumptions_section, published,
                                         register)
from diagrams.arm_safety import ArmSafetyParams
from diagrams.cases import arm_safety as case
from diagrams.cases.arm_safety import DRD, DRD_LONG, DRD_SHORT, PEAK_EE_SPEED, PROTOCOL
from drake_actuators.control.joint_control import cea_gains, sea_gains

PAPER = "arm_safety"
#: K_p1 of the CEA's position loop (eqs. 35-37) at the case's tuning.
_KP = cea_gains(case.ARM_SAFETY.bandwidth_hz, case.ARM_SAFETY.zeta).kp


#: "Near zero" (Fig. 16, 5 ms) [N]: a tenth of the ISO/TS 15066 head limit (PROTOCOL).
NEAR_ZERO_FORCE = ISO_HEAD_LIMIT / PROTOCOL["near_zero_divisor"]

_PNEUMATIC = importlib.util.find_spec("diagrams.arm_pneumatic") is not None


class Workspace:
    """Caches the simulations of the claims and figures."""

    def __init__(self, out_dir=None, full=False):
        self.out_dir, self.full = out_dir, full

    def run(self, actuator, head="constrained", covering=False, t_final=None,
            params: ArmSafetyParams = case.ARM_SAFETY):
        # one cache key per simulation, however the arguments are spelled (ws.run("cea") and
        # ws.run("cea", "constrained", False, None, ARM_SAFETY) are the same run)
        return self._run(actuator, head, bool(covering), float(t_final or PROTOCOL["t_final"]),
                         params)

    @functools.lru_cache(maxsize=None)
    def _run(self, actuator, head, covering, t_final, params):
        cov = params.covering if covering else None
        return simulate_arm_collision(
            actuator, head=head, covering=cov, params=params, t_final=t_final,
            integrator=PROTOCOL["integrator"], accuracy=PROTOCOL["accuracy"])


    @functools.lru_cache(maxsize=None)
    def pneumatic(self, actuator, head="none", covering=False, t_final=None, cutoff_hz=None,
                  viscous="rack"):
        """A PA/HPEA run with the velocity-filter cutoff ``cutoff_hz`` (None: the assumed one)
        and eq. (21)'s viscous term read as ``"rack"`` (the documented r_p C_vf r_p theta_dot)
        or ``"joint"`` (r_p C_vf theta_dot: r_p applied to both terms of eq. 21, C_vf per rad/s
        of the joint); see :func:`diagrams.cases.arm_safety.pneumatic_actuator`."""
        cov = case.ARM_SAFETY.covering if covering else None
        t_final = float(t_final or PROTOCOL["t_final"])
        return simulate_arm_collision(
            case.pneumatic_actuator(actuator, cutoff_hz, viscous), head=head, covering=cov,
            t_final=t_final, integrator=PROTOCOL["integrator"], accuracy=PROTOCOL["accuracy"],
            log=("angle", "desired", "contact_force", "actuator_torque"))

    @functools.lru_cache(maxsize=None)
    def fig15_reading(self, actuator, reaction, drd, side, motor_inertia):
        """``(stiffness, MIF)`` arrays of one Fig. 15/16 curve on the report's grid with the
        motor values read as in :func:`joint_readings` (the friction's side, J_1)."""
        ks = PROTOCOL["sweep_stiffness_full" if self.full else "sweep_stiffness"]
        p = case.reading_params(side, motor_inertia)
        return np.array(ks, float), np.array([mif_point(dict(
            actuator=actuator, stiffness=k, reaction=reaction, drd=drd), p) for k in ks])

    @functools.lru_cache(maxsize=None)
    def fig15_16(self):
        """MIF over the covering stiffness for NR/TAO/WTA (DRD 25 ms) and WTA at every DRD.

        Returns ``{(actuator, reaction, drd, stiffness): mif}`` (``drd`` 0.0 for NR).
        """
        import tempfile
        from analysis.sweep import sweep
        acts = _swept(self)
        ks = PROTOCOL["sweep_stiffness_full" if self.full else "sweep_stiffness"]
        grid = []
        for a in acts:
            for k in ks:
                grid.append(dict(actuator=a, stiffness=k, reaction="none", drd=0.0))
                grid.append(dict(actuator=a, stiffness=k, reaction="tao",
                                 drd=PROTOCOL["drd_fig15"]))
                for d in PROTOCOL["drd_fig16"] + ((0.1,) if self.full else ()):
                    grid.append(dict(actuator=a, stiffness=k, reaction="wta", drd=d))
        out = os.path.join(self.out_dir or tempfile.mkdtemp(prefix="arm_safety_"),
                           "arm_safety_fig15_16.jsonl")
        res = sweep(mif_point, grid, out, progress=False)
        return {(g["actuator"], g["reaction"], g["drd"], g["stiffness"]): r
                for g, r in zip(grid, res)}


def _reg(id, where, quantity, published, unit, compute, tolerance=0.10, check="approx", how=""):
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=published,
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


# --------------------------------------------------------------------------- tracking
def _rmse(actuator, published):
    def compute(ws):
        r = ws.run(actuator, "none", False, PROTOCOL["rmse_window"])
        rmse = r.rmse * 1e3
        details = dict(rmse_mrad=rmse, max_error_mrad=_max_err(r) * 1e3)
        if actuator not in ("cea", "sea"):
            return _pneumatic_tracking(ws, actuator, r, rmse, details)
        exact = ws.run(actuator, "none", False, PROTOCOL["rmse_window"],
                       case.ARM_SAFETY.replace(friction_factor=1.0))
        m = case.ARM_SAFETY.motor
        v_peak = PEAK_EE_SPEED / case.ARM_SAFETY.length
        dtau = (1 - case.ARM_SAFETY.friction_factor) * (m.coulomb + m.viscous * m.gear_ratio
                                                       * v_peak) * m.gear_ratio
        I = case.ARM_SAFETY.arm_inertia + (m.reflected_inertia if actuator == "cea" else 0.0)
        e_qs = dtau / (I * _KP) * 1e3
        details.update(rmse_exact_friction_mrad=exact.rmse * 1e3,
                       joint_friction_mismatch_Nm=dtau, quasi_static_error_mrad=e_qs)
        explained = exact.rmse * 1e3 <= 1.5 * published
        extra = ""
        if actuator == "sea":
            a = case.ARM_SAFETY
            g = sea_gains(a.arm_inertia, m.motor_inertia, m.gear_ratio, m.spring_stiffness,
                          a.bandwidth_hz, a.zeta, a.zeta)
            static = 1.0 / m.gear_ratio + g.k_tau_p
            details.update(k_tau_p=g.k_tau_p, torque_loop_static_gain=static)
            extra = (f" For the SEA, eq. (48) with the assumed J_1 = {m.motor_inertia:g} kg m^2 "
                     f"gives K_tau_p1 = {g.k_tau_p:.4f}, so the torque loop's static gain "
                     f"1/R_g1 + K_tau_p1 = {static:.4f} amplifies a motor-side torque error by "
                     f"1/{static * m.gear_ratio:.3f} at the joint (the motor sticks at low "
                     f"commands); see the J_1 sensitivity.")
        by_reading, note = _readings_note(ws, f"rmse_{actuator}")
        explained = explained or by_reading
        return Outcome(rmse, explained=explained, details=details, explanation=(
            f"the 25 % low friction estimate of Sec. 6.2 with the printed motor-side C_v1 = "
            f"{m.viscous} N m s/rad leaves {dtau:.1f} N m of uncompensated joint friction at the "
            f"peak speed {PEAK_EE_SPEED:g}/L_1 rad/s (R_g1 = {m.gear_ratio:g}); against the PD "
            "stiffness "
            f"I_r1 K_p1 = {I * _KP:.0f} N m/rad that is a quasi-static error of "
            f"{e_qs:.1f} mrad. With exact friction estimates the RMSE is "
            f"{exact.rmse * 1e3:.2f} mrad" + ("" if explained else
                                              " (still not the published value)") + "." + extra
            + note))
    return compute


def _pneumatic_tracking(ws, actuator, r, rmse, details):
    """The PA/HPEA tracking rows: the causes the paper names (seal friction mismatch, not enough
    torque) and the two unstated readings that move the numbers (:func:`pneumatic_readings`)."""
    f = _pneumatic_friction_run(actuator)
    m = r.time <= PROTOCOL["rmse_window"]
    d = pneumatic_readings(ws)
    tq_r, tq_j = d["torque"]["rack"], d["torque"]["joint"]
    details.update(friction_mismatch_peak_Nm=f["mismatch"], friction_peak_Nm=f["peak"],
                   torque_capacity_Nm=tq_r["capacity_pa_Nm"],
                   torque_peak_Nm=float(np.max(np.abs(r["actuator_torque"][m]))),
                   torque_need=d["torque"],
                   tracking_by_viscous_reading={f"{a}, {v}": dict(rmse_mrad=x[0],
                                                                  max_error_mrad=x[1])
                                                for (a, v), x in d["tracking"].items()},
                   cutoff_needed={f"{a}, {v}": i for (a, v), i in d["needed"].items()},
                   pa_max_error_over_rmse=d["pa_max_over_rmse"])
    pa_j, hp_j = d["tracking"][("pa", "joint")], d["tracking"][("hpea", "joint")]
    fc0 = case.PA_PARAMS.velocity_cutoff_hz
    c_rp = case.PA_PARAMS.actuator.viscous_friction * case.PA_PARAMS.actuator.pinion_radius
    friction = (
        f"Eq. (21) prints C_vf theta_dot; read on the rack (ours: r_p^2 C_vf = "
        f"{c_rp * case.PA_PARAMS.actuator.pinion_radius:.2f} "
        f"N m s/rad) the seal friction peaks at {tq_r['peak_friction_Nm']:.1f} N m on the "
        f"trajectory, and the trajectory needs at most {tq_r['peak_need_Nm']:.1f} N m of the "
        f"PA's (P_s - P_atm) A_g r_p = {tq_r['capacity_pa_Nm']:.1f} N m, so the paper's second "
        "cause ('not able to produce enough torque') is absent; our 'about 7 N m' friction "
        f"mismatch ({f['mismatch']:.1f} N m) is only a spike at the velocity reversals. Read with "
        f"r_p on both terms (r_p C_vf theta_dot, {c_rp:.1f} "
        f"N m s/rad) the friction peaks at {tq_j['peak_friction_Nm']:.1f} N m, 25 % of which is "
        f"{0.25 * tq_j['peak_friction_Nm']:.1f} N m (the paper's 'about 7 N m' as the Sec. 6.2 "
        f"mismatch), and the need peaks at {tq_j['peak_need_Nm']:.1f} N m, above the PA's "
        f"{tq_j['capacity_pa_Nm']:.1f} N m for {100 * tq_j['fraction_above_pa']:.1f} % of the "
        f"first 2 s and below the HPEA's {tq_j['capacity_hpea_Nm']:.1f} N m (with its motor): both "
        f"of the paper's causes hold. That reading gives PA {pa_j[0]:.2f} mrad RMSE (largest "
        f"error {pa_j[1]:.1f}) and HPEA {hp_j[0]:.2f} mrad ({hp_j[1]:.2f}) at the assumed "
        f"{fc0:g} Hz velocity filter. ")

    def cut(a, visc):
        i = d["needed"][(a, visc)]
        if i["cutoff_hz"] is None:
            ev = i["evaluated"]
            return (f"{a.upper()} ({visc} reading): no cutoff in {min(ev):.3g}-{max(ev):.3g} Hz "
                    f"(RMSE {min(ev.values()):.2f}-{max(ev.values()):.2f} mrad)")
        o = "HPEA" if a == "pa" else "PA"
        return (f"{a.upper()} ({visc} reading): f_c = {i['cutoff_hz']:.1f} Hz (RMSE "
                f"{i['rmse']:.2f}, largest error {i['max_error']:.1f} mrad; there the {o} gives "
                f"{i['other_rmse']:.2f} mrad, largest {i['other_max_error']:.1f}, and the "
                f"constrained MIFs are PA {i['mif_constrained_pa']:.0f} N, HPEA "
                f"{i['mif_constrained_hpea']:.0f} N)")
    cutoff = ("The velocity filter's cutoff (not given; assumed "
              f"{fc0:g} Hz) moves both RMSEs most: the published RMSE needs " + "; ".join(
                  cut(actuator, v) for v in ("rack", "joint")) + ". ")
    lo, hi = d["pa_max_over_rmse"]
    pub_pa = published("rmse_pa"), published("max_error_pa")
    hp = d["needed"][("hpea", "rack")]
    pa = d["needed"][("pa", "rack")]
    if actuator == "hpea":
        ok = (hp["cutoff_hz"] is not None
              and hp["max_error"] < published("max_error_hpea"))
        text = (("the unstated velocity-filter cutoff sets the HPEA's RMSE. " if ok else
                 "cause not found. ") + cutoff + friction
                + (f"At f_c = {hp['cutoff_hz']:.1f} Hz the HPEA's own two numbers hold (RMSE "
                   f"{hp['rmse']:.2f} mrad, largest error {hp['max_error']:.1f} < "
                   f"{published('max_error_hpea'):g} mrad). It conflicts with the PA: the same "
                   f"controller (Sec. 5.3) at that cutoff tracks at {hp['other_rmse']:.2f} mrad "
                   f"(paper {pub_pa[0]:g}), and the PA's constrained MIF becomes "
                   f"{hp['mif_constrained_pa']:.0f} N (paper {published('mif_constrained_pa'):g} "
                   "N); the PA's RMSE needs f_c = "
                   + (f"{pa['cutoff_hz']:.1f} Hz" if pa['cutoff_hz'] else "a cutoff outside "
                      "the bounds") + ", so no one cutoff gives both. The main verdicts stay on "
                   f"{fc0:g} Hz." if ok else ""))
        return Outcome(rmse, explained=bool(ok), details=details, explanation=text)
    text = ("cause not found. The paper blames the seals' friction and too little torque. "
            + friction + cutoff
            + f"No cutoff gives the PA's two numbers together: its largest error over its RMSE "
            f"is {lo:.2f}-{hi:.2f} in every run above, the paper's {pub_pa[1]:g} / {pub_pa[0]:g} "
            f"= {pub_pa[1] / pub_pa[0]:.2f}; and the HPEA's RMSE needs f_c = "
            + (f"{hp['cutoff_hz']:.1f} Hz" if hp["cutoff_hz"] else "another cutoff")
            + " (the same controller). The remaining gap is not in these readings; the other "
            "unstated values (dead volume, stick band) are in the PA and HPEA assumptions")
    return Outcome(rmse, details=details, explanation=text)


@functools.lru_cache(maxsize=None)
def _pneumatic_friction_run(actuator):
    """Peak |actual - estimated| seal friction torque and peak |friction| [N m] over the
    tracking window (the RMSE rows' run, logging the controller's estimate too)."""
    r = simulate_arm_collision(actuator, head="none", covering=None,
                               t_final=PROTOCOL["rmse_window"],
                               integrator=PROTOCOL["integrator"],
                               accuracy=PROTOCOL["accuracy"],
                               log=("friction_torque", "estimated_friction_torque"))
    d = r.signals["friction_torque"] - r.signals["estimated_friction_torque"]
    return dict(mismatch=float(np.max(np.abs(d))),
                peak=float(np.max(np.abs(r.signals["friction_torque"]))))


def _readings_note(ws, target_id):
    """``(explained, text)``: the joint readings' values of one target (see
    :func:`joint_readings`); explained when a reading other than the documented set reproduces
    it within its tolerance."""
    jr = joint_readings(ws)
    rows = jr["rows"]
    hits = [r for r in rows[1:] if r.within[target_id]]
    text = (" Joint readings of J_1 and the friction's side (own section): "
            + "; ".join(f"{r.name}: {r.outputs[target_id]:.2f}" for r in rows) + "."
            + (f" The reading '{hits[0].name}' reproduces it." if hits else
               " No reading reproduces it."))
    return bool(hits), text


for _a, _pub, _fig in (("cea", 1.7, "Fig. 7"), ("sea", 2.5, "Fig. 8"), ("pa", 15.2, "Fig. 9"),
                       ("hpea", 2.2, "Fig. 10")):
    if _a in ("pa", "hpea") and not _PNEUMATIC:
        continue
    _reg(f"rmse_{_a}", f"{_fig}, Sec. 6.3.1", f"tracking RMSE, {_a.upper()}, first 2 s", _pub,
         "mrad", _rmse(_a, _pub), tolerance=0.10,
         how="simulate the Sec. 6.1 trajectory without contact; RMSE of theta_d - theta_1 "
             "over 0-2 s on a 1 kHz grid")


# --------------------------------------------------------------------------- impacts
def _at_peak(r, name):
    """``name``'s logged value at the contact-force peak of run ``r``."""
    return float(np.ravel(r[name])[int(np.argmax(r["contact_force"]))])


def _contact_speed(r):
    """End-effector speed [m/s] at the first logged contact (L_1 times the joint rate)."""
    t, q, f = r.time, np.ravel(r["angle"]), np.ravel(r["contact_force"])
    i = int(np.argmax(f > 0))
    return float(case.ARM_SAFETY.length * np.gradient(q, t)[i])


def _covering_constrained(a):
    """Fig. 13's PA/HPEA: the paper states both sides of the limit (Sec. 6.3.2 against Sec. 7)."""
    def compute(ws):
        r = ws.run(a, "constrained", True)
        text = (
            "the paper contradicts itself: Sec. 6.3.2 says that in Fig. 13 'the MIFs for all "
            f"actuators still exceed the {_LIMIT} limit', while its conclusions (Sec. 7) say that "
            "'the addition of the 1 cm-thick compliant covering reduced the MIF values for the "
            "PA and HPEA below the safety limit, for both impacts' (constrained and "
            f"unconstrained). Ours, {r.mif:.0f} N, is below {_LIMIT} as Sec. 7 says"
            + (", and the paper's own Fig. 15d optimum for the HPEA without reaction is "
               f"{published('fig15_hpea_nr_opt'):g} N, also below {_LIMIT}." if a == "hpea"
               else "."))
        return Outcome(r.mif, explained=r.mif < ISO_HEAD_LIMIT, details=dict(mif_N=r.mif),
                       explanation=text)
    return compute


def _hpea_motor_note(ws):
    """The HPEA against the PA with the covering: what its electric motor adds here."""
    pa, hp = ws.run("pa", "unconstrained", True), ws.run("hpea", "unconstrained", True)
    tm, tmax = _at_peak(hp, "motor_torque"), case.HPEA_PARAMS.actuator.motor_torque_limit
    static = tmax / case.ARM_SAFETY.length
    p_hp = published("mif_covering_unconstrained_hpea")
    p_pa = published("mif_covering_unconstrained_pa")
    return (f"cause not found. The paper's HPEA is less safe than its PA 'due to the torque "
            f"added by its electric motor' (Fig. 14: {p_hp:g} against {p_pa:g} N, "
            f"{p_hp - p_pa:+g} N). Here the PA "
            f"gives {pa.mif:.1f} N (reproduced) and the HPEA {hp.mif:.1f} N: its motor is at "
            f"{tm:.1f} N m at the peak (tau_M,HPEA,max = {tmax:g} N m) and adds "
            f"{hp.mif - pa.mif:+.1f} N; the full {tmax:g} N m at L_1 is {static:.1f} N quasi-"
            f"statically and at most {2 * static:.1f} N applied as a step on the contact spring, so "
            f"the paper's {p_hp - p_pa:+g} N needs the motor's torque to act nearly as a step. "
            + _hpea_readings_text(ws))


def _pa_smallest_readings_text(ws):
    """The constrained, uncovered PA and HPEA MIFs with the readings of the tracking rows."""
    d = pneumatic_readings(ws)["needed"]
    rows = {"viscous term at the joint": (
        ws.pneumatic("pa", "constrained", False, None, None, "joint").mif,
        ws.pneumatic("hpea", "constrained", False, None, None, "joint").mif)}
    for (a, visc), i in d.items():
        if i["cutoff_hz"]:
            rows[f"f_c = {i['cutoff_hz']:.1f} Hz ({a.upper()} RMSE, viscous on the {visc})"] = (
                i["mif_constrained_pa"], i["mif_constrained_hpea"])
    return ("With the readings of the tracking rows (PA / HPEA): " + "; ".join(
        f"{k}: {p:.0f} / {h:.0f} N" for k, (p, h) in rows.items())
        + (": the PA is below the HPEA only in " + ", ".join(
            k for k, (p, h) in rows.items() if p < h) if any(p < h for p, h in rows.values())
           else ": in none is the PA the smallest")
        + f" (the CEA and SEA, which these readings do not change, give "
        f"{ws.run('cea').mif:.0f} and {ws.run('sea').mif:.0f} N).")


def _hpea_readings(ws):
    """``{reading: (PA unconstrained+covering, HPEA unconstrained+covering, HPEA constrained
    + covering)}`` MIFs [N] with the PA/HPEA readings of the tracking rows (eq. 21's viscous
    term at the joint; the cutoff the HPEA's RMSE needs)."""
    d = pneumatic_readings(ws)["needed"]
    fc_r, fc_j = d[("hpea", "rack")]["cutoff_hz"], d[("hpea", "joint")]["cutoff_hz"]
    readings = {"viscous term at the joint": (None, "joint")}
    if fc_r:
        readings[f"f_c = {fc_r:.1f} Hz"] = (fc_r, "rack")
    if fc_j:
        readings[f"viscous at the joint and f_c = {fc_j:.1f} Hz"] = (fc_j, "joint")
    return {k: tuple(ws.pneumatic(a, h, True, None, fc, v).mif
                     for a, h in (("pa", "unconstrained"), ("hpea", "unconstrained"),
                                  ("hpea", "constrained")))
            for k, (fc, v) in readings.items()}


def _hpea_readings_text(ws):
    return ("With the readings of the tracking rows (PA / HPEA unconstrained, HPEA constrained, "
            "covering): " + "; ".join(f"{k}: {a:.1f} / {b:.1f} / {c:.1f} N"
                                      for k, (a, b, c) in _hpea_readings(ws).items())
            + f" (paper {published('mif_covering_unconstrained_pa'):g} / "
            f"{published('mif_covering_unconstrained_hpea'):g} N unconstrained, Fig. 15d optimum "
            f"{published('fig15_hpea_nr_opt'):g} N): none gives the paper's HPEA")


def _mif(actuator, head, covering, t_final=None):
    def compute(ws):
        r = ws.run(actuator, head, covering, t_final)
        return Outcome(r.mif, details=dict(mif_N=r.mif, wall_time_s=r.wall_time))
    return compute


_ACTS = ["cea", "sea"] + (["pa", "hpea"] if _PNEUMATIC else [])
for _a in _ACTS:
    _reg(f"mif_constrained_{_a}_above_limit", "Fig. 11", f"MIF constrained, no covering, "
         f"{_a.upper()} (above the {_LIMIT} ISO/TS 15066 limit)", ISO_HEAD_LIMIT, "N",
         _mif(_a, "constrained", False), check="greater",
         how="MIF = peak contact force of eq. (22), constrained head, no covering, no reaction")
    _reg(f"mif_covering_constrained_{_a}_above_limit", "Fig. 13",
         f"MIF constrained, {_COVERING} covering, {_a.upper()} (above {_LIMIT})", ISO_HEAD_LIMIT,
         "N",
         _covering_constrained(_a) if _a in ("pa", "hpea") else
         _mif(_a, "constrained", True,
              PROTOCOL["t_final_limit_cycle"] if _a == "sea" else None), check="greater",
         how="eqs. (24)-(26) covering, constrained head")
def _mif_cea_j(ws):
    r = ws.run("cea")
    base = case.ARM_SAFETY
    J0 = base.motor.motor_inertia
    hi = ws.run("cea", "constrained", False, None, base.replace(motor=dataclasses.replace(
        base.motor, motor_inertia=10 * J0)))
    lo, up = sorted((r.mif, hi.mif))
    pub = published("mif_constrained_cea")
    explained = lo <= pub <= up
    return Outcome(r.mif, explained=explained, details=dict(mif_N=r.mif, mif_J_x10_N=hi.mif),
                   explanation=(
        f"the CEA's MIF is set by its reflected motor inertia J_1 R_g1^2 (eq. 4), and the paper "
        f"omits J_1: with the assumed J_1 = {J0:g} kg m^2 (I_r1 = "
        f"{base.arm_inertia + base.motor.reflected_inertia:.2f} kg m^2) the MIF is {r.mif:.0f} N, "
        f"with J_1 = {10 * J0:g} kg m^2 (I_r1 = {base.arm_inertia + 10 * base.motor.reflected_inertia:.2f}"
        f" kg m^2) it is {hi.mif:.0f} N" + (f", a range that contains the published {pub:g} N."
                                           if explained else ".") + " "
        + _j474_text(joint_readings(ws)["j_474"])))


_reg("mif_constrained_cea", "Fig. 11, Sec. 6.3.2", "MIF constrained, no covering, CEA", 474.0,
     "N", _mif_cea_j, tolerance=0.10,
     how="peak of the logged contact force (parabolic refinement), 0-3 s")
if _PNEUMATIC:
    _reg("mif_constrained_pa", "Fig. 11, Sec. 6.3.2", "MIF constrained, no covering, PA", 332.0,
         "N", _mif("pa", "constrained", False), tolerance=0.10)
    _reg("mif_covering_unconstrained_pa", "Fig. 14", "MIF unconstrained, covering, PA", 106.0,
         "N", _mif("pa", "unconstrained", True), tolerance=0.10)
    def _mif_uncon_hpea(ws):
        r = ws.run("hpea", "unconstrained", True)
        return Outcome(r.mif, details=dict(mif_N=r.mif), explanation=_hpea_motor_note(ws) + ".")
    _reg("mif_covering_unconstrained_hpea", "Fig. 14", "MIF unconstrained, covering, HPEA",
         129.0, "N", _mif_uncon_hpea, tolerance=0.10)

def _limit_cycle(ws):
    T = PROTOCOL["t_final_limit_cycle"]
    r = ws.run("sea", "constrained", True, T)
    late = float(np.max(r["contact_force"][r.time > T - 2.0]))
    need, parts = joint_readings(ws)["j_474"], []
    for side, info in need.items():
        if info["motor_inertia"] is not None:
            rr = ws.run("sea", "constrained", True, T,
                        case.reading_params(side, info["motor_inertia"]))
            parts.append(f"{rr.mif:.0f} N (friction on the {side} side, J_1 = "
                         f"{info['motor_inertia']:.3g})")
    # what sets the amplitude: the motor torque is at its limit throughout the cycle, so the
    # unstated values that shape the loop around the saturation, each x0.5 and x2
    base, m = case.ARM_SAFETY, case.ARM_SAFETY.motor
    tm = np.abs(np.ravel(r["motor_torque"])[r.time > T - 2.0])
    sat = float(np.mean(tm >= m.torque_limit * (1 - 1e-9)))
    sens = {}
    for f in PROTOCOL["sensitivity_factors"]:
        sens[f"J_1 x{f:g}"] = base.replace(motor=dataclasses.replace(
            m, motor_inertia=m.motor_inertia * f))
        sens[f"velocity cutoff x{f:g}"] = base.replace(
            velocity_cutoff_hz=base.velocity_cutoff_hz * f)
    sens["friction at the joint"] = case.reading_params("joint", m.motor_inertia)
    mifs = {k: ws.run("sea", "constrained", True, T, p).mif for k, p in sens.items()}
    static = m.torque_limit * m.gear_ratio / base.length
    pub = published("mif_sea_limit_cycle")
    return Outcome(r.mif, details=dict(mif_N=r.mif, peak_last_2s_N=late,
                                       saturated_fraction_last_2s=sat, sensitivity_N=mifs),
                   explanation=(
        f"cause not found. The oscillation is sustained here too (peak {late:.0f} N in the "
        f"last 2 s of {T:g} s against {r.mif:.0f} N overall), at a lower force. The motor torque "
        f"is at tau_max1 = {m.torque_limit:g} N m for {100 * sat:.0f} % of the last 2 s: the "
        f"cycle is bang-bang, its peak {r.mif / static:.2f}x the quasi-static "
        f"tau_max1 R_g1 / L_1 = {static:.0f} N (the paper's {pub:g} N would be "
        f"{pub / static:.2f}x). The unstated values around the saturated loop give "
        + ", ".join(f"{k}: {v:.0f} N" for k, v in mifs.items())
        + (", none above ours" if max(mifs.values()) <= r.mif else
           f", at most {max(mifs.values()):.0f} N") + f"; at the J_1 the "
        f"paper's {published('mif_constrained_cea'):g} N needs the limit "
        "cycle's MIF is " + " and ".join(parts) + "."))


_reg("mif_sea_limit_cycle", "Sec. 6.3.2 (Fig. 13b, not shown)",
     "SEA + covering, constrained: MIF of the limit cycle", 316.0, "N",
     _limit_cycle, tolerance=0.10,
     how="constrained head, 1 cm covering, 6 s so that the growing oscillation saturates")


def _uncon_ratio(actuator):
    def compute(ws):
        c = ws.run(actuator, "constrained", False)
        u = ws.run(actuator, "unconstrained", False)
        c_kn = case.ARM_SAFETY.head.neck_damping / 1e3      # eq. (27)'s C_neck, kN read as N
        soft = ws.run(actuator, "unconstrained", False, None,
                      case.ARM_SAFETY.replace(head=dataclasses.replace(
                          case.ARM_SAFETY.head, neck_damping=c_kn)))
        ratio = u.mif / c.mif
        h = case.ARM_SAFETY.head
        return Outcome(ratio, explained=soft.mif < c.mif, details=dict(
            mif_constrained=c.mif, mif_unconstrained=u.mif, mif_unconstrained_c130=soft.mif),
            explanation=(
                f"eq. (27) as printed puts the neck damper C_neck = {h.neck_damping:g} N s/m in "
                f"parallel with the neck spring: the head's velocity relaxes in m/C = "
                f"{h.mass / h.neck_damping * 1e6:.0f} us, so the head is clamped during the impact "
                f"(MIF {u.mif:.0f} N vs {c.mif:.0f} N constrained). The text says spring *in "
                f"series* with the damper; with C_neck = {c_kn:g} N s/m (kN read as N) the MIF is "
                f"{soft.mif:.0f} N, lower as the paper reports."))
    return compute


for _a in ("cea", "sea"):
    _reg(f"mif_unconstrained_lower_{_a}", "Fig. 12", f"MIF unconstrained / constrained, "
         f"{_a.upper()} (lower)", 1.0, "-", _uncon_ratio(_a), check="less",
         how="same run with the eq. (27) head+neck model")
    _reg(f"mif_unconstrained_{_a}_above_limit", "Fig. 12", f"MIF unconstrained, no covering, "
         f"{_a.upper()} (above {_LIMIT})", ISO_HEAD_LIMIT, "N", _mif(_a, "unconstrained", False),
         check="greater")
    _reg(f"mif_covering_unconstrained_{_a}_above_limit", "Fig. 14", f"MIF unconstrained, "
         f"covering, {_a.upper()} (above {_LIMIT})", ISO_HEAD_LIMIT, "N",
         _mif(_a, "unconstrained", True),
         check="greater")


def _order(which):
    def compute(ws):
        m = {a: ws.run(a, "constrained", False).mif for a in ("cea", "sea", "pa", "hpea")}
        if which != "cea_largest":
            v = m["pa"] / min(x for a, x in m.items() if a != "pa")
            speed = {a: _contact_speed(ws.run(a, "constrained", False)) for a in ("pa", "hpea")}
            return Outcome(float(v), details=dict(m, contact_speed=speed), explanation=(
                f"cause not found. The PA's {m['pa']:.1f} N is within the tolerance of the "
                f"paper's {published('mif_constrained_pa'):g} N, but the HPEA gives "
                f"{m['hpea']:.1f} N, "
                f"{100 * (1 - m['hpea'] / m['pa']):.1f} % less. Without a covering the MIF "
                "follows the speed at which the EE meets the head (F ~ v sqrt(K_h m_eff)): "
                f"the HPEA arrives at {speed['hpea']:.3f} m/s, the PA at {speed['pa']:.3f} m/s "
                f"({100 * (speed['hpea'] / speed['pa'] - 1):+.1f} %), which outweighs the "
                "HPEA motor's torque; the paper does not give its impact speeds. "
                + _pa_smallest_readings_text(ws)))
        v = m["cea"] / max(x for a, x in m.items() if a != "cea")
        # the CEA-SEA order within a few N: is it a numerical setting's? The plant's stick band
        # (a numerical regularisation of eq. 5) x0.5 and x2, as in the sensitivity table
        base = case.ARM_SAFETY
        band = {}
        for f in PROTOCOL["sensitivity_factors"]:
            p = base.replace(motor=dataclasses.replace(
                base.motor, stick_velocity=base.motor.stick_velocity * f))
            band[f] = {a: ws.run(a, "constrained", False, None, p).mif for a in ("cea", "sea")}
        ratios = [b["cea"] / max([b["sea"]] + [x for a, x in m.items() if a in ("pa", "hpea")])
                  for b in band.values()]
        lo, hi = min(ratios + [v]), max(ratios + [v])
        flips = lo < 1.0 <= hi
        readings, note = _readings_note(ws, "fig11_cea_largest")
        details = dict(m, stick_band={str(f): b for f, b in band.items()}, ratio_range=[lo, hi])
        expl = (f"the SEA's MIF is {m['sea']:.1f} N against the CEA's {m['cea']:.1f} N; with "
                "the plant's numerical stick band x" + " and x".join(
                    f"{f:g}" for f in band) + " the SEA gives " + " and ".join(
                    f"{b['sea']:.1f} N" for b in band.values()) + " (CEA " + " and ".join(
                    f"{b['cea']:.1f} N" for b in band.values()) + f"), so the ratio is "
                f"{lo:.4f}-{hi:.4f}" + (": the order of the CEA and SEA flips with a numerical "
                                        "setting and is not determined by the model at this "
                                        "resolution." if flips else ".") + note)
        return Outcome(float(v), explained=flips or readings, details=details, explanation=expl)
    return compute


_reg("fig11_cea_largest", "Fig. 11, Sec. 6.3.2", "constrained, no covering: MIF_CEA / largest "
     "other MIF (the CEA gives the largest)", 1.0, "-", _order("cea_largest"), check="greater",
     how="the four constrained runs without covering")
_reg("fig11_pa_smallest", "Fig. 11, Sec. 6.3.2", "constrained, no covering: MIF_PA / smallest "
     "other MIF (the PA gives the smallest)", 1.0, "-", _order("pa_smallest"), check="less",
     how="the four constrained runs without covering")


def _max_error_row(a):
    def compute(ws):
        r = ws.run(a, "none", False, PROTOCOL["rmse_window"])     # the RMSE rows' run
        if a == "pa":      # the paper's 'errors as large as 40 mrad' (Sec. 6.3.1)
            o = _pneumatic_tracking(ws, a, r, r.rmse * 1e3, {})
            return Outcome(1e3 * _max_err(r), explanation=o.explanation, details=o.details)
        if a not in ("cea", "sea"):
            return Outcome(1e3 * _max_err(r))
        explained, note = _readings_note(ws, f"max_error_{a}")
        return Outcome(1e3 * _max_err(r), explained=explained, explanation=(
            "the largest error comes with the uncompensated motor-side friction of the RMSE "
            "row." + note))
    return compute


for _a, _bound, _check in (("cea", 3.5, "less"), ("hpea", 5.5, "less"), ("sea", 5.0, "less"),
                           ("pa", 40.0, "approx")):
    _reg(f"max_error_{_a}", "Figs. 7-10, Sec. 7", f"largest tracking error, {_a.upper()}, first "
         "2 s" + (" (up to)" if _check == "approx" else " (below)"), _bound, "mrad",
         _max_error_row(_a), check=_check,
         how="max |theta_d - theta_1| over 0-2 s of the run without contact")


# --------------------------------------------------------------------------- Figs. 15-16
def _swept(ws):
    return [a for a in PROTOCOL["sweep_actuators"] if _PNEUMATIC or a in ("cea", "sea")]


def _not_swept(a):
    return Outcome(float("nan"), explanation=(
        f"not computed: the {a.upper()} is not in PROTOCOL['sweep_actuators'] of the Figs. 15-16 "
        "sweep" + ("" if _PNEUMATIC else " (diagrams.arm_pneumatic is not installed)")))


def _opt(a, reaction, drd, claim=None):
    def compute(ws):
        if a not in _swept(ws):
            return _not_swept(a)
        k, m = _curve(ws, a, reaction, drd)
        i = int(np.argmin(m))
        details = dict(optimal_stiffness=float(k[i]), stiffness=k.tolist(), mif=m.tolist())
        if claim is not None and _within_claim(claim, float(m[i])):
            return Outcome(float(m[i]), details=details)
        if claim is not None and a == "hpea" and reaction == "none":
            return Outcome(float(m[i]), details=details,
                           explanation=_hpea_motor_note(ws) + f"; the HPEA's optimum here is "
                           f"at {k[i] / 1e3:g} kN/m, the Fig. 13-14 covering.")
        if claim is not None and reaction == "wta" and drd == DRD_SHORT:
            return Outcome(float(m[i]), details=details,
                           explanation=_wta5_note(a, float(k[i]), float(m[i])))
        if claim is None or a not in ("cea", "sea"):
            return Outcome(float(m[i]), details=details)
        explained, text, at = _opt_at_j474(ws, a, reaction, drd, claim, float(m[i]))
        details["at_j474"] = at
        if claim == "fig15_cea_wta_opt" and not explained:
            # the J_1 this one number needs is what was tried, not a cause: at it the CEA's
            # other published numbers (NR and TAO optima, the constrained 474 N) still differ,
            # so no one reading of the unstated J_1 gives the paper's CEA (review, session 5)
            d = cea_wta_inertia(ws)
            details["inertia_needed"] = d
            text += " " + _cea_wta_inertia_text(d)
        return Outcome(float(m[i]), details=details, explained=explained, explanation=text)
    return compute


def _wta5_note(a, k, mif):
    """What stops the arm after a 5 ms WTA detection, at the curve's optimal stiffness."""
    cov = dataclasses.replace(case.ARM_SAFETY.covering, stiffness=k)
    r = simulate_arm_collision(a, head="constrained", covering=cov, reaction="wta",
                               drd=DRD_SHORT, t_final=PROTOCOL["t_final"],
                               integrator=PROTOCOL["integrator"],
                               accuracy=PROTOCOL["accuracy"],
                               log=("contact_force", "angle", "desired", "actuator_torque"))
    t, f, tau = r.time, np.ravel(r["contact_force"]), np.ravel(r["actuator_torque"])
    i0, ip = int(np.argmax(f > 0)), int(np.argmax(f))
    after = t > t[i0] + 0.005
    i_neg = int(np.argmax(after & (tau < 0)))
    c = case.ARM_SAFETY.covering
    return (f"cause not found. At the optimum ({k / 1e3:g} kN/m) the EE meets the covering at "
            f"{_contact_speed(r):.3f} m/s; the {a.upper()}'s torque turns negative "
            f"{1e3 * (t[i_neg] - t[i0]):.1f} ms after first contact (the 5 ms delay, then the "
            f"reaction) and reaches {tau[after].min():.0f} N m, but the force peaks "
            f"{1e3 * (t[ip] - t[i0]):.0f} ms after contact at {mif:.0f} N, a compression of "
            f"{1e3 * mif / k:.1f} mm of the {1e3 * (c.thickness - c.min_thickness):.1f} mm "
            f"available: 'near zero' (< {NEAR_ZERO_FORCE:g} N) needs the arm "
            f"stopped within {1e3 * NEAR_ZERO_FORCE / k:.1f} mm at this stiffness"
            + (_pa_wta5_text() if a == "pa" else ""))


def _interior(a):
    def compute(ws):
        if a not in _swept(ws):
            return _not_swept(a)
        k, m = _curve(ws, a, "none", 0.0)
        i = int(np.argmin(m))
        return Outcome(float(0 < i < len(k) - 1), details=dict(
            optimal_stiffness=float(k[i]), stiffness=k.tolist(), mif=m.tolist()))
    return compute


def _drd_ratio(a, drd):
    def compute(ws):
        if a not in _swept(ws):
            return _not_swept(a)
        _, nr = _curve(ws, a, "none", 0.0)
        _, w = _curve(ws, a, "wta", drd)
        return Outcome(float(w.min() / nr.min()), details=dict(min_wta=float(w.min()),
                                                               min_nr=float(nr.min())))
    return compute


def _zero_stiffness(a, drd):
    def compute(ws):
        k, m = _curve(ws, a, "wta", drd)
        return Outcome(float(m[list(k).index(0.0)]))
    return compute


_HOW15 = (f"sweep of the covering stiffness (PROTOCOL sweep_stiffness, {100 * _COV.thickness:g} "
          f"cm, d_min {1e3 * _COV.min_thickness:g} mm), "
          f"constrained head, {PROTOCOL['t_final']:g} s; minimum over the grid")
_reg("fig15_cea_nr_opt", "Fig. 15a, Sec. 6.3.2", "CEA, NR: MIF at the optimal stiffness", 202.0,
     "N", _opt("cea", "none", 0.0, "fig15_cea_nr_opt"), how=_HOW15)
_reg("fig15_cea_tao_opt", "Fig. 15a, Sec. 6.3.2", "CEA, TAO (DRD 25 ms): MIF at the optimum",
     162.0, "N", _opt("cea", "tao", DRD, "fig15_cea_tao_opt"), how=_HOW15)
_reg("fig15_cea_wta_opt", "Fig. 15a, Sec. 6.3.2", "CEA, WTA (DRD 25 ms): MIF at the optimum",
     82.0, "N", _opt("cea", "wta", DRD, "fig15_cea_wta_opt"), how=_HOW15)


def _reg_interior_and_wta50(a):
    """The two Fig. 15/16 claims every actuator has: its NR optimum inside the swept stiffness
    range, and WTA at DRD 50 ms reducing its minimum MIF little or not at all."""
    _reg(f"fig15_{a}_optimum_interior", "Fig. 15", f"{a.upper()}, NR: optimal stiffness "
         "inside the swept range (1 = yes)", 1.0, "-", _interior(a), tolerance=0.0,
         how=_HOW15)
    _reg(f"fig16_{a}_wta50_little_reduction", "Fig. 16", f"{a.upper()}: min MIF with WTA at "
         "DRD 50 ms / min MIF with NR (little or no reduction)",
         PROTOCOL["little_reduction_ratio"], "-", _drd_ratio(a, DRD_LONG), check="greater",
         how=_HOW15)

for _a in ("cea", "sea"):
    _reg_interior_and_wta50(_a)
_reg("fig15_sea_nr_above_limit", "Fig. 15b", f"SEA, NR: MIF at the optimum (above {_LIMIT})",
     ISO_HEAD_LIMIT, "N", _opt("sea", "none", 0.0), check="greater", how=_HOW15)
_reg("fig15_sea_tao_below_limit", "Fig. 15b", f"SEA, TAO: MIF at the optimum (below {_LIMIT})",
     ISO_HEAD_LIMIT, "N", _opt("sea", "tao", DRD, "fig15_sea_tao_below_limit"), check="less",
     how=_HOW15)
_reg("fig15_hpea_nr_opt", "Fig. 15d, Sec. 6.3.2", "HPEA, NR: MIF at the optimal stiffness",
     121.0, "N", _opt("hpea", "none", 0.0, "fig15_hpea_nr_opt"), how=_HOW15)
_reg("fig15_hpea_tao_opt", "Fig. 15d, Sec. 6.3.2", "HPEA, TAO (DRD 25 ms): MIF at the optimum",
     105.0, "N", _opt("hpea", "tao", DRD), how=_HOW15)
_reg("fig15_hpea_wta_opt", "Fig. 15d, Sec. 6.3.2", "HPEA, WTA (DRD 25 ms): MIF at the optimum",
     88.0, "N", _opt("hpea", "wta", DRD), how=_HOW15)
_reg("fig15_pa_wta_opt", "Fig. 15c, Sec. 6.3.2", "PA, WTA (DRD 25 ms): MIF at the optimum",
     88.0, "N", _opt("pa", "wta", DRD), how=_HOW15)
for _a in ("pa", "hpea"):
    _reg_interior_and_wta50(_a)
for _a in ("sea", "pa", "hpea"):
    _reg(f"fig16_{_a}_wta5_near_zero", "Fig. 16, Sec. 6.3.2", f"{_a.upper()}, WTA, DRD 5 ms: MIF "
         "at the optimal stiffness (near zero)", NEAR_ZERO_FORCE, "N",
         _opt(_a, "wta", DRD_SHORT, f"fig16_{_a}_wta5_near_zero"), check="less",
         how=_HOW15 + f"; near zero = below a tenth of {_LIMIT}")
_reg("fig16_cea_wta5_zero_stiffness", "Fig. 16a, Sec. 6.3.2", "CEA, WTA, DRD 5 ms, zero "
     "stiffness: MIF (reduced to zero)", PROTOCOL["zero_force"], "N",
     _zero_stiffness("cea", DRD_SHORT), check="less", how=_HOW15)


def write_figures_and_tables(ws, out_dir):
    figs = draw_figures(ws, out_dir)
    rows = sensitivity(ws)
    tab = ["| actuator | assumed value | factor | MIF [N] | change |", "|---|---|---|---|---|"]
    for r in rows:
        tab.append(f"| {r['actuator'].upper()} | {r['assumption']} | x{r['factor']:g} | "
                   f"{r['mif']:.1f} | {r['change_pct']:+.1f} % |")
    assumed = "\n".join(f"- `{k}` = {v['value']} {v['unit']}: {v['reason']}"
                        for k, v in case.ASSUMPTIONS.items())
    intro = ("Robot-arm collision safety (CEA, SEA" + (", PA, HPEA" if _PNEUMATIC else "") +
             "): motion-control RMSE and maximum impact forces (MIF) against a human head, "
             "computed with `diagrams.arm_safety` on the Sec. 6.1 parameters." +
             ("" if _PNEUMATIC else " PA/HPEA rows are absent: `diagrams.arm_pneumatic` is not "
              "installed.") + " Figs. 15-16 (MIF vs covering stiffness) are swept for "
             + ", ".join(a.upper() for a in _swept(ws))
             + " at the stiffnesses of PROTOCOL (" + ("full" if ws.full else "reduced")
             + " resolution).")
    sections = ["### Assumed values\n\n" + assumed,
                animation_section(ws, out_dir, figs),
                "### Sensitivity of the constrained, uncovered MIF to each assumed value\n\n"
                + "\n".join(tab), _readings_section(ws)]
    if _PNEUMATIC:
        # the case's second table of assumed values, printed as assumptions_section prints one
        pneumatic = types.SimpleNamespace(__name__=case.__name__,
                                          ASSUMPTIONS=case.PNEUMATIC_ASSUMPTIONS)
        sections.insert(1, assumptions_section(
            pneumatic, title="Assumed values of the PA and HPEA").replace(
                ".ASSUMPTIONS`", ".PNEUMATIC_ASSUMPTIONS`", 1))
    jr = joint_readings(ws)
    readings_json = [dict(name=r.name, side=r.values["side"], motor_inertia=r.values["J"],
                          outputs=jr["outputs"][(r.values["side"], r.values["J"])],
                          within=r.within, n_within=r.n_within) for r in jr["rows"]]
    return dict(intro=intro, sections=sections,
                json=dict(figures=figs, sensitivity=rows, joint_readings=readings_json,
                          motor_inertia_for_474N=jr["j_474"]))
