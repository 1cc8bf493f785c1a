"""Claims of "Actuators for Improving Robotic Arm Safety While Maintaining Performance: A
Comparison Study" (Secs. 6.3, 7), and how we compute each.

Model: :mod:`diagrams.arm_safety` (joint 1 of a UR5-like arm with a 3 kg payload, the CEA/SEA of
this module's diagram, the PA/HPEA of ``diagrams.arm_pneumatic`` when present), the Sec. 6.1
parameters, the Sec. 6.2 encoder quantization and 25 % low friction estimates. Values the paper
omits are in ``diagrams.arm_safety.ASSUMPTIONS``; protocol choices in :data:`PROTOCOL`. Nothing
was tuned to a published number; the report's last section gives the headline MIFs'
sensitivity to each assumed value.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import os

import numpy as np

from analysis.arm_collision import ISO_HEAD_LIMIT, simulate_arm_collision
from analysis.protocols import ARM_COLLISION_RUN
from analysis.reproduce.registry import (Claim, Outcome, assumptions_section, claim, published,
                                         register)
from diagrams import arm_safety as arm
from drake_actuators.control.joint_control import cea_gains, sea_gains

PAPER = "arm_safety"

#: Protocol choices the paper leaves open (assumed, fixed before computing).
PROTOCOL = dict(
    t_final=ARM_COLLISION_RUN["t_final"],     # s: the figures show 0-3 s (impact after 2 s)
    t_final_limit_cycle=6.0,     # s: SEA + covering, constrained ("not shown" limit cycle)
    rmse_window=2.0,             # s: Sec. 6.3.1 "only the first 2 s"
    # the runs' integration, shared with the benchmark (analysis.protocols)
    integrator=ARM_COLLISION_RUN["integrator"], accuracy=ARM_COLLISION_RUN["accuracy"],
    sensitivity_factors=(0.5, 2.0),    # each assumed numeric value x0.5 and x2
    # Figs. 15-16 sweeps (constrained head, 1 cm covering of varying stiffness); reduced
    # resolution by default, the full one with Workspace(full=True)
    sweep_stiffness=(0.0, 2.5e3, 7.5e3, 15e3, 25e3, 50e3),       # N/m
    sweep_stiffness_full=(0.0, 1e3, 2.5e3, 5e3, 7.5e3, 10e3, 12.5e3, 15e3, 17.5e3, 20e3,
                          25e3, 30e3, 40e3, 50e3, 75e3, 100e3),
    sweep_actuators=("cea", "sea", "pa", "hpea"),   # PA/HPEA WTA runs: ~17k RK3 steps, ~10 s
                                                    # CPU each since their chambers stop at the
                                                    # end of the stroke (430k steps before)
    drd_fig15=0.025,                           # s
    drd_fig16=(0.005, 0.025, 0.05),            # s (+ 0.1 with full=True)
    little_reduction_ratio=0.8,   # "little or no reduction" (Fig. 16, DRD >= 50 ms): >= this
    zero_force=1.0,               # N: "reduced to zero" (Fig. 16, CEA, 5 ms, zero stiffness)
    near_zero_force=ISO_HEAD_LIMIT / 10,   # N: "near zero" (Fig. 16, 5 ms): a tenth of the limit
)

#: The largest end-effector speed [m/s] of the Sec. 6.1 trajectory (``trajectory_sec61``: -1.8,
#: then 1.8 m/s), at which the friction rows evaluate the friction left uncompensated.
PEAK_EE_SPEED = 1.8
#: The DRDs [s] the rows name: Fig. 15's, and Fig. 16's shortest and longest.
DRD = PROTOCOL["drd_fig15"]
DRD_SHORT, DRD_LONG = PROTOCOL["drd_fig16"][0], PROTOCOL["drd_fig16"][-1]
#: The Figs. 13-14 covering as the texts name it ("1 cm 15 kN/m").
_COV = arm.ARM_SAFETY.covering
_COVERING = f"{100 * _COV.thickness:g} cm {_COV.stiffness / 1e3:g} kN/m"
#: The ISO/TS 15066 head limit as the texts name it ("130 N"), from analysis.iso15066.
_LIMIT = f"{ISO_HEAD_LIMIT:g} N"

_PNEUMATIC = importlib.util.find_spec("diagrams.arm_pneumatic") is not None


class Workspace:
    """Caches the simulations of the claims and figures."""

    def __init__(self, out_dir=None, full=False):
        self.out_dir, self.full = out_dir, full

    def run(self, actuator, head="constrained", covering=False, t_final=None,
            params: arm.ArmSafetyParams = arm.ARM_SAFETY):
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
    def fig15_reading(self, actuator, reaction, drd, side, motor_inertia):
        """``(stiffness, MIF)`` arrays of one Fig. 15/16 curve on the report's grid with the
        motor values read as in :func:`joint_readings` (the friction's side, J_1)."""
        ks = PROTOCOL["sweep_stiffness_full" if self.full else "sweep_stiffness"]
        p = _reading_params(side, motor_inertia)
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


def _fig15_reading(ws, actuator, reaction, drd, side, motor_inertia):
    """``(stiffness, MIF)`` arrays of one Fig. 15/16 curve on the report's grid with the motor
    values read as in :func:`joint_readings` (the friction's side, J_1)."""
    return ws.fig15_reading(actuator, reaction, drd, side, float(motor_inertia))


def mif_point(point, params: arm.ArmSafetyParams = arm.ARM_SAFETY):
    """One Fig. 15/16 point (top level, so a process pool can run it): MIF [N]."""
    cov = dataclasses.replace(params.covering, stiffness=float(point["stiffness"]))
    r = simulate_arm_collision(point["actuator"], head="constrained", covering=cov,
                               params=params,
                               reaction=point["reaction"], drd=float(point["drd"] or DRD),
                               t_final=PROTOCOL["t_final"],
                               integrator=PROTOCOL["integrator"],
                               accuracy=PROTOCOL["accuracy"],
                               log=("contact_force", "angle", "desired"))
    return r.mif


#: (figure, actuator) -> the claim of the MIF the paper states for that panel (Figs. 11-14).
_FIG_MIF_CLAIM = {(11, "cea"): "mif_constrained_cea", (11, "pa"): "mif_constrained_pa",
                  (13, "sea"): "mif_sea_limit_cycle", (14, "pa"): "mif_covering_unconstrained_pa",
                  (14, "hpea"): "mif_covering_unconstrained_hpea"}

#: (reaction, DRD) of a Fig. 15 curve -> the key of its optimum claim (fig15_<act>_<key>_opt).
_OPT_KEY = {("none", 0.0): "nr", ("tao", DRD): "tao", ("wta", DRD): "wta"}


def _curve(ws, a, reaction, drd):
    d = ws.fig15_16()
    ks = sorted(k for (aa, rr, dd, k) in d if aa == a and rr == reaction and dd == drd)
    return np.array(ks), np.array([d[(a, reaction, drd, k)] for k in ks])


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
                       arm.ARM_SAFETY.replace(friction_factor=1.0))
        m = arm.ARM_SAFETY.motor
        v_peak = PEAK_EE_SPEED / arm.ARM_SAFETY.length
        dtau = (1 - arm.ARM_SAFETY.friction_factor) * (m.coulomb + m.viscous * m.gear_ratio
                                                       * v_peak) * m.gear_ratio
        I = arm.ARM_SAFETY.arm_inertia + (m.reflected_inertia if actuator == "cea" else 0.0)
        e_qs = dtau / (I * cea_gains().kp) * 1e3
        details.update(rmse_exact_friction_mrad=exact.rmse * 1e3,
                       joint_friction_mismatch_Nm=dtau, quasi_static_error_mrad=e_qs)
        explained = exact.rmse * 1e3 <= 1.5 * published
        extra = ""
        if actuator == "sea":
            g = sea_gains(arm.ARM_SAFETY.arm_inertia, m.motor_inertia, m.gear_ratio,
                          m.spring_stiffness)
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
            f"I_r1 K_p1 = {I * cea_gains().kp:.0f} N m/rad that is a quasi-static error of "
            f"{e_qs:.1f} mrad. With exact friction estimates the RMSE is "
            f"{exact.rmse * 1e3:.2f} mrad" + ("" if explained else
                                              " (still not the published value)") + "." + extra
            + note))
    return compute


def _pneumatic_tracking(ws, actuator, r, rmse, details):
    """The PA/HPEA tracking rows: the cause the paper names (seal friction mismatch, not enough
    torque), checked against the model with numbers; the cause of the difference is not found."""
    from diagrams import arm_pneumatic as pn
    p = (pn.HPEA_PARAMS if actuator == "hpea" else pn.PA_PARAMS).actuator
    v = p.valve
    cap = (v.supply_pressure - v.atmospheric_pressure) * p.piston_area * p.pinion_radius
    f = _pneumatic_friction_run(actuator)
    m = r.time <= PROTOCOL["rmse_window"]
    need = float(np.max(np.abs(r["actuator_torque"][m])))
    details.update(friction_mismatch_peak_Nm=f["mismatch"], friction_peak_Nm=f["peak"],
                   torque_capacity_Nm=cap, torque_peak_Nm=need)
    common = (f"Here the estimated and actual seal friction differ by up to {f['mismatch']:.1f} "
              f"N m (friction up to {f['peak']:.1f} N m), as the paper's 'about 7 N m', and the "
              f"actuator needs at most {need:.0f} N m of the {cap:.0f} N m that (P_s - P_atm) A_g "
              "r_p gives")
    pub = published(f"rmse_{actuator}")
    if actuator == "pa":
        text = ("cause not found. The paper blames the seals' friction and too little torque. "
                + common + ": it never runs out of torque, so of the two named causes one is as "
                "large here as in the paper and the other absent; what makes the paper's PA "
                f"track {pub / rmse:.0f}x worse is not in this model")
    else:
        text = (f"cause not found. The paper's HPEA has the PA's seal friction and adds the "
                f"motor's {p.motor_torque_limit:g} N m. " + common + f" plus the motor's: our "
                f"HPEA tracks better than the paper's ({rmse:.2f} against {pub:g} mrad) by a margin "
                "the named causes do not explain")
    return Outcome(rmse, details=details, explanation=text + (
        "; the unstated values (dead volume, velocity filter, stick band) are in the PA and "
        "HPEA assumptions"))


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


def _max_err(r):
    t = r.time
    m = t <= PROTOCOL["rmse_window"]
    return float(np.max(np.abs(r["desired"][0][m] - r["angle"][m])))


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
    return float(arm.ARM_SAFETY.length * np.gradient(q, t)[i])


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
    from diagrams import arm_pneumatic as pn
    tm, tmax = _at_peak(hp, "motor_torque"), pn.HPEA_PARAMS.actuator.motor_torque_limit
    static = tmax / arm.ARM_SAFETY.length
    p_hp = published("mif_covering_unconstrained_hpea")
    p_pa = published("mif_covering_unconstrained_pa")
    return (f"cause not found. The paper's HPEA is less safe than its PA 'due to the torque "
            f"added by its electric motor' (Fig. 14: {p_hp:g} against {p_pa:g} N, "
            f"{p_hp - p_pa:+g} N). Here the PA "
            f"gives {pa.mif:.1f} N (reproduced) and the HPEA {hp.mif:.1f} N: its motor is at "
            f"{tm:.1f} N m at the peak (tau_M,HPEA,max = {tmax:g} N m) and adds "
            f"{hp.mif - pa.mif:+.1f} N; the full {tmax:g} N m at L_1 is {static:.1f} N quasi-"
            f"statically, less than the paper's {p_hp - p_pa:+g} N, so the motor torque alone does "
            "not give "
            "the paper's HPEA")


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
    base = arm.ARM_SAFETY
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
                        _reading_params(side, info["motor_inertia"]))
            parts.append(f"{rr.mif:.0f} N (friction on the {side} side, J_1 = "
                         f"{info['motor_inertia']:.3g})")
    return Outcome(r.mif, details=dict(mif_N=r.mif, peak_last_2s_N=late), explanation=(
        f"cause not found. The oscillation is sustained here too (peak {late:.0f} N in the "
        f"last 2 s of {T:g} s against {r.mif:.0f} N overall), at a lower force. The SEA's "
        f"unstated J_1 moves it away from {published('mif_sea_limit_cycle'):g} N: at the J_1 the "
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
        c_kn = arm.ARM_SAFETY.head.neck_damping / 1e3      # eq. (27)'s C_neck, kN read as N
        soft = ws.run(actuator, "unconstrained", False, None,
                      arm.ARM_SAFETY.replace(head=dataclasses.replace(
                          arm.ARM_SAFETY.head, neck_damping=c_kn)))
        ratio = u.mif / c.mif
        h = arm.ARM_SAFETY.head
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
                "HPEA motor's torque; the paper does not give its impact speeds."))
        v = m["cea"] / max(x for a, x in m.items() if a != "cea")
        # the CEA-SEA order within a few N: is it a numerical setting's? The plant's stick band
        # (a numerical regularisation of eq. 5) x0.5 and x2, as in the sensitivity table
        base = arm.ARM_SAFETY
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
        return Outcome(float(m[i]), details=details, explained=explained, explanation=text)
    return compute


#: The Fig. 15 optimum claims of the actuators whose motor values (J_1, friction) the joint
#: readings vary: claim id -> (actuator, reaction, DRD).
_FIG15_MOTOR_OPTIMA = {"fig15_cea_nr_opt": ("cea", "none", 0.0),
                       "fig15_cea_tao_opt": ("cea", "tao", DRD),
                       "fig15_cea_wta_opt": ("cea", "wta", DRD),
                       "fig15_sea_tao_below_limit": ("sea", "tao", DRD)}


def _within_claim(claim_id, value):
    from analysis.calibrate import Target, within
    c = claim(claim_id)
    return within(value, Target(c.id, c.published, tolerance=c.tolerance, check=c.check))


def _wta5_note(a, k, mif):
    """What stops the arm after a 5 ms WTA detection, at the curve's optimal stiffness."""
    cov = dataclasses.replace(arm.ARM_SAFETY.covering, stiffness=k)
    r = simulate_arm_collision(a, head="constrained", covering=cov, reaction="wta",
                               drd=DRD_SHORT, t_final=PROTOCOL["t_final"],
                               integrator=PROTOCOL["integrator"],
                               accuracy=PROTOCOL["accuracy"],
                               log=("contact_force", "angle", "desired", "actuator_torque"))
    t, f, tau = r.time, np.ravel(r["contact_force"]), np.ravel(r["actuator_torque"])
    i0, ip = int(np.argmax(f > 0)), int(np.argmax(f))
    after = t > t[i0] + 0.005
    i_neg = int(np.argmax(after & (tau < 0)))
    c = arm.ARM_SAFETY.covering
    return (f"cause not found. At the optimum ({k / 1e3:g} kN/m) the EE meets the covering at "
            f"{_contact_speed(r):.3f} m/s; the {a.upper()}'s torque turns negative "
            f"{1e3 * (t[i_neg] - t[i0]):.1f} ms after first contact (the 5 ms delay, then the "
            f"reaction) and reaches {tau[after].min():.0f} N m, but the force peaks "
            f"{1e3 * (t[ip] - t[i0]):.0f} ms after contact at {mif:.0f} N, a compression of "
            f"{1e3 * mif / k:.1f} mm of the {1e3 * (c.thickness - c.min_thickness):.1f} mm "
            f"available: 'near zero' (< {PROTOCOL['near_zero_force']:g} N) needs the arm "
            f"stopped within {1e3 * PROTOCOL['near_zero_force'] / k:.1f} mm at this stiffness")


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
            f"{arm.ARM_SAFETY.motor.motor_inertia:g}: {value:.0f} N). ")
    if hits:
        text += ("The unstated J_1 accounts for the difference. See the joint readings "
                 "section for which claims each reading reproduces.")
    else:
        text += (f"Cause not found: J_1 read from the {published('mif_constrained_cea'):g} N "
                 "does not reproduce it.")
    return bool(hits), text, at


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
for _a in ("cea", "sea"):
    _reg(f"fig15_{_a}_optimum_interior", "Fig. 15", f"{_a.upper()}, NR: optimal stiffness "
         "inside the swept range (1 = yes)", 1.0, "-", _interior(_a), tolerance=0.0,
         how=_HOW15)
    _reg(f"fig16_{_a}_wta50_little_reduction", "Fig. 16", f"{_a.upper()}: min MIF with WTA at "
         "DRD 50 ms / min MIF with NR (little or no reduction)",
         PROTOCOL["little_reduction_ratio"], "-", _drd_ratio(_a, DRD_LONG), check="greater",
         how=_HOW15)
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
    _reg(f"fig15_{_a}_optimum_interior", "Fig. 15", f"{_a.upper()}, NR: optimal stiffness "
         "inside the swept range (1 = yes)", 1.0, "-", _interior(_a), tolerance=0.0,
         how=_HOW15)
    _reg(f"fig16_{_a}_wta50_little_reduction", "Fig. 16", f"{_a.upper()}: min MIF with WTA at "
         "DRD 50 ms / min MIF with NR (little or no reduction)",
         PROTOCOL["little_reduction_ratio"], "-", _drd_ratio(_a, DRD_LONG), check="greater",
         how=_HOW15)
for _a in ("sea", "pa", "hpea"):
    _reg(f"fig16_{_a}_wta5_near_zero", "Fig. 16, Sec. 6.3.2", f"{_a.upper()}, WTA, DRD 5 ms: MIF "
         "at the optimal stiffness (near zero)", PROTOCOL["near_zero_force"], "N",
         _opt(_a, "wta", DRD_SHORT, f"fig16_{_a}_wta5_near_zero"), check="less",
         how=_HOW15 + f"; near zero = below a tenth of {_LIMIT}")
_reg("fig16_cea_wta5_zero_stiffness", "Fig. 16a, Sec. 6.3.2", "CEA, WTA, DRD 5 ms, zero "
     "stiffness: MIF (reduced to zero)", PROTOCOL["zero_force"], "N",
     _zero_stiffness("cea", DRD_SHORT), check="less", how=_HOW15)


# --------------------------------------------------------------------------- sensitivity
def sensitivity(ws, actuators=("cea", "sea"), factors=None):
    """MIF (constrained, no covering) and CEA RMSE for each assumed numeric value x factors."""
    factors = factors or PROTOCOL["sensitivity_factors"]
    base = arm.ARM_SAFETY
    rows = []
    variants = {
        "motor_inertia": lambda f: base.replace(motor=dataclasses.replace(
            base.motor, motor_inertia=base.motor.motor_inertia * f)),
        "velocity_cutoff_hz": lambda f: base.replace(velocity_cutoff_hz=base.velocity_cutoff_hz * f),
        "contact_time": lambda f: base.replace(contact_time=2.0 + (base.contact_time - 2.0) * f),
        "plant_stick_velocity": lambda f: base.replace(motor=dataclasses.replace(
            base.motor, stick_velocity=base.motor.stick_velocity * f)),
    }
    for a in actuators:
        m0 = ws.run(a).mif
        for name, make in variants.items():
            for f in tuple(factors) + ((10.0,) if name == "motor_inertia" else ()):
                r = ws.run(a, "constrained", False, None, make(f))
                rows.append(dict(actuator=a, assumption=name, factor=f, mif=r.mif,
                                 mif_base=m0, change_pct=100 * (r.mif / m0 - 1)))
    return rows


# --------------------------------------------------------------------------- joint readings
def _k_tau_p_zero_inertia(p=None) -> float:
    """The smallest J_1 for which eq. (48) gives K_tau_p1 >= 0: K_s1 / (R_g1^2 w_in^2)."""
    p = p or arm.ARM_SAFETY
    m = p.motor
    g = sea_gains(p.arm_inertia, m.motor_inertia, m.gear_ratio, m.spring_stiffness,
                  p.bandwidth_hz, p.zeta, p.zeta)
    return m.spring_stiffness / (m.gear_ratio ** 2 * g.wn_in ** 2)


def _reading_params(friction_side: str, motor_inertia: float):
    """ARM_SAFETY with the joint-1 friction of Sec. 6.1 item 2 read on the ``"motor"`` side (eq. 5
    as printed: tau_C1, C_v1 act on theta_M1) or the ``"joint"`` side (the same numbers acting
    on theta_1, i.e. tau_C1 / R_g1 and C_v1 / R_g1^2 on the motor), and the given J_1."""
    base = arm.ARM_SAFETY
    m = base.motor.replace(motor_inertia=motor_inertia)
    if friction_side == "joint":
        m = m.replace(coulomb=m.coulomb / m.gear_ratio, viscous=m.viscous / m.gear_ratio ** 2)
    elif friction_side != "motor":
        raise ValueError(f"friction_side = {friction_side!r} is not allowed: must be 'motor' or "
                         "'joint'")
    return base.replace(motor=m)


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
               for c in map(claim, READING_TARGETS + (("fig11_pa_smallest",) if _PNEUMATIC
                                                      else ()))]
    j0, j_k = arm.ARM_SAFETY.motor.motor_inertia, _k_tau_p_zero_inertia()
    readings = {
        f"motor side, J_1 = {j0:.2g} (documented set)": ("motor", j0),
        f"motor side, J_1 = {j_k:.2g} (K_tau_p1 = 0)": ("motor", j_k),
        f"joint side, J_1 = {j0:.2g}": ("joint", j0),
        f"joint side, J_1 = {j_k:.2g} (K_tau_p1 = 0)": ("joint", j_k),
    }
    extra = {}

    def evaluate(v):
        o = _reading_outputs(ws, _reading_params(v["side"], v["J"]))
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
                                     _reading_params(side, v["J"])).mif}
        j, seen = value_needed(cea_mif, mif_t, "J", (j0, 3 * j_k), rtol=0.02)
        info = dict(motor_inertia=j, evaluated={float(k): float(x) for k, x in seen.items()})
        if j is not None:
            r = ws.run("cea", "none", False, PROTOCOL["rmse_window"], _reading_params(side, j))
            tm = np.abs(r["motor_torque"][r.time <= PROTOCOL["rmse_window"]])
            info.update(rmse_mrad=r.rmse * 1e3, max_error_mrad=_max_err(r) * 1e3,
                        saturated_fraction=float(np.mean(
                            tm >= arm.ARM_SAFETY.motor.torque_limit * (1 - 1e-9))))
        need[side] = info
    return dict(targets=targets, rows=rows, outputs=extra, j_k=j_k, j_474=need)


def joint_readings(ws) -> dict:
    """The motor values of Sec. 6.1 item 2 read jointly: each combination of the friction's side
    (eq. 5 as printed: on the motor; or on the joint) and J_1 (the documented 1e-4 kg m^2, or the
    smallest J_1 for which eq. (48) gives K_tau_p1 >= 0) against the tracking and CEA-MIF
    numbers (:data:`READING_TARGETS`), plus the J_1 the 474 N needs with the friction at the
    joint. The main verdicts stay on the documented set (``diagrams.arm_safety.ASSUMPTIONS``)."""
    return _readings_cached(ws)


def _friction_mismatch(side: str) -> float:
    """Joint-side friction left uncompensated [N m] by the 25 % low estimate at the peak
    trajectory speed 1.8/L_1 (:data:`PEAK_EE_SPEED`), with the friction read on ``side``."""
    p = _reading_params(side, arm.ARM_SAFETY.motor.motor_inertia)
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
    m = arm.ARM_SAFETY.motor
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


# --------------------------------------------------------------------------- figures
def _animation_section(ws, out_dir, figs):
    """The CEA's constrained collision with the covering drawn by Meshcat on the arm's
    MultibodyPlant, as a static HTML page in the report folder (:mod:`analysis.animation`)."""
    from analysis.animation import collision_animation
    name = "arm_safety_collision_cea_covering.html"
    head = "### See the collision\n\n"
    try:
        r = ws.run("cea", "constrained", True)
        collision_animation(r, os.path.join(out_dir, name), covering=arm.ARM_SAFETY.covering)
    except Exception as err:           # no free port for Meshcat's server, say: not a row
        return head + f"The animation could not be drawn ({type(err).__name__}: {err})."
    figs.append(name)
    return (head + f"[{name}]({name}): the CEA meeting the constrained head through the "
            f"{100 * _COV.thickness:g} cm, {_COV.stiffness / 1e3:g} kN/m covering (MIF "
            f"{r.mif:.0f} N), drawn by Drake's Meshcat on the arm's "
            "MultibodyPlant from the simulated joint angle, four times slower than real time "
            "(open the file in a browser; it needs no server).")


def write_figures_and_tables(ws, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    figs = []
    # Figs. 7-8 (and 9-10): motion control
    for a, fig_no in (("cea", 7), ("sea", 8)) + ((("pa", 9), ("hpea", 10)) if _PNEUMATIC else ()):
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
            R = arm.ARM_SAFETY.motor.gear_ratio if a in ("cea", "sea") else 1.0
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
                k, m = _curve(ws, a, reaction, drd)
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
    rows = sensitivity(ws)
    tab = ["| actuator | assumed value | factor | MIF [N] | change |", "|---|---|---|---|---|"]
    for r in rows:
        tab.append(f"| {r['actuator'].upper()} | {r['assumption']} | x{r['factor']:g} | "
                   f"{r['mif']:.1f} | {r['change_pct']:+.1f} % |")
    assumed = "\n".join(f"- `{k}` = {v['value']} {v['unit']}: {v['reason']}"
                        for k, v in arm.ASSUMPTIONS.items())
    intro = ("Robot-arm collision safety (CEA, SEA" + (", PA, HPEA" if _PNEUMATIC else "") +
             "): motion-control RMSE and maximum impact forces (MIF) against a human head, "
             "computed with `diagrams.arm_safety` on the Sec. 6.1 parameters." +
             ("" if _PNEUMATIC else " PA/HPEA rows are absent: `diagrams.arm_pneumatic` is not "
              "installed.") + " Figs. 15-16 (MIF vs covering stiffness) are swept for "
             + ", ".join(a.upper() for a in _swept(ws))
             + " at the stiffnesses of PROTOCOL (" + ("full" if ws.full else "reduced")
             + " resolution).")
    sections = ["### Assumed values\n\n" + assumed,
                _animation_section(ws, out_dir, figs),
                "### Sensitivity of the constrained, uncovered MIF to each assumed value\n\n"
                + "\n".join(tab), _readings_section(ws)]
    if _PNEUMATIC:
        from diagrams import arm_pneumatic
        sections.insert(1, assumptions_section(arm_pneumatic,
                                               title="Assumed values of the PA and HPEA"))
    jr = joint_readings(ws)
    readings_json = [dict(name=r.name, side=r.values["side"], motor_inertia=r.values["J"],
                          outputs=jr["outputs"][(r.values["side"], r.values["J"])],
                          within=r.within, n_within=r.n_within) for r in jr["rows"]]
    return dict(intro=intro, sections=sections,
                json=dict(figures=figs, sensitivity=rows, joint_readings=readings_json,
                          motor_inertia_for_474N=jr["j_474"]))
