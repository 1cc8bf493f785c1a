# Over 800 lines (830): 24 claims with their quantified texts (set-ups: the case; figures: _figures).
"""Claims of Penzlin et al., "Design and Analysis of a Clutched Parallel Elastic Actuator",
Actuators (2019), and how we compute each.

Model: :mod:`diagrams.cpea` (Table 3 parameters, the cascade of Fig. 6 at 10 kHz with gains
designed from the model, the serial ILC of Fig. 7), the hip reference of eq. (12) / Table 4 made
exactly periodic (:func:`~drake_actuators.control.reference.harmonic_fourier_table`, T = 2.107 s).
Values the paper leaves out are in ``diagrams.cases.penzlin_2019.ASSUMPTIONS``; the protocol
choices it leaves open, the set-ups and the stated values are in the same case module
(``PROTOCOL``, ``gait_diagram``..., ``STATED``). Nothing was tuned to a published number. The
figures are drawn by :mod:`analysis.reproduce.penzlin_2019_figures`.

Which power each figure uses: the paper calls Fig. 14 "motor power" and speaks of "power
consumption"; we read it as the **electrical input power** of the drive (``v i``, supply side,
copper losses included) and report the motor's electromagnetic (mechanical) power
``C_tau i w_m`` and the joint power ``tau_out w_l`` beside it.
"""

from __future__ import annotations

import functools
import os

import numpy as np

from analysis.pool import PoolError, run_tasks
from analysis.reproduce.registry import Claim, Outcome, assumptions_section, published, register
from simulation.simulator import simulate
from analysis.time_response import step_metrics
from diagrams.cases import penzlin_2019 as case
from drake_actuators.control.reference import (fit_parallel_spring, fourier_angle,
                                               fourier_derivatives, model_hip_torque)

PAPER = "penzlin_2019"

FAST = bool(os.environ.get("DRAKE_ACTUATORS_FAST"))

_P = case.PENZLIN_2019_CPEA

#: The cascade's assumed crossovers [Hz] (the case's ASSUMPTIONS), as the texts quote them.
_SPEED_HZ = case.ASSUMPTIONS["speed_crossover_hz"]["value"]
_POSITION_HZ = _SPEED_HZ / case.ASSUMPTIONS["position_ratio"]["value"]
_CURRENT_HZ = case.ASSUMPTIONS["current_loop_bandwidth_hz"]["value"]

POWERS = ("electrical_power", "motor_mechanical_power", "joint_power")
LOG = ["angle", "motor_current", "current_command", "electrical_power",
       "motor_mechanical_power", "joint_power", "gear_output_torque", "spring_torque",
       "learned_input"]


def reference(t):
    return fourier_angle(t, case.GAIT_TABLE)


def _ref_vec(t):
    return np.array([fourier_angle(t, case.GAIT_TABLE)])


def run_gait(config: str, cycles: int, learning_scale: float = 1.0, learning=None) -> dict:
    """ILC-controlled gait cycles of ``config`` ("rigid"/"engaged"); per-cycle metrics.
    ``learning_scale`` multiplies the learning function L(q) of :data:`diagrams.cases.penzlin_2019.ASSUMPTIONS`
    (1: the documented L); ``learning = (l0, l1)`` replaces it by L(q) = l0 + l1 q (then
    ``learning_scale`` must be 1)."""
    d = case.gait_diagram(config, learning_scale, learning)
    t_end = cycles * case.T_GAIT + 2e-3
    traj = case.gait_reference(t_end)
    r = simulate(d, t_end, inputs={"angle_reference": traj},
                 initial_state=case.gait_initial_state(), log=LOG,
                 log_period=case.PROTOCOL["log_period"], integrator="runge_kutta2", max_step=1e-4)
    t = r.time
    ref = reference(t)
    sig = {k: np.asarray(r[k]) for k in LOG}
    per = []
    for j in range(cycles):
        k = (t >= j * case.T_GAIT - 1e-9) & (t < (j + 1) * case.T_GAIT - 1e-9)
        row = dict(rmse_deg=float(np.degrees(np.sqrt(np.mean((ref[k] - sig["angle"][k]) ** 2)))),
                   peak_current=float(np.max(np.abs(sig["motor_current"][k]))))
        for p in POWERS:
            x, tk = sig[p][k], t[k]
            row[p] = dict(peak=float(np.max(x)), rms=float(np.sqrt(np.mean(x ** 2))),
                          energy=float(np.trapezoid(np.maximum(x, 0.0), tk)),
                          net_energy=float(np.trapezoid(x, tk)))
        per.append(row)
    lo, hi = case.ASSUMPTIONS["end_stops_rad"]["value"]
    angle_range = (float(np.min(sig["angle"])), float(np.max(sig["angle"])))
    if not (lo < angle_range[0] and angle_range[1] < hi):
        raise RuntimeError(f"the gait run reached the end stops ({np.degrees(angle_range)} deg); "
                           "they were left out of it for speed (PROTOCOL['end_stops'] of "
                           "diagrams.cases.penzlin_2019)")
    return dict(time=t, reference=ref, signals=sig, cycles=per, wall_time=r.wall_time,
                angle_range=angle_range)


def _run_gait_args(args):
    return run_gait(*args)


def _run_gaits(args, parallel, workers):
    """:func:`run_gait` for each argument tuple of ``args``: on :mod:`analysis.pool` (``workers``
    processes) if ``parallel``, else (or when no pool can be started) one after the other."""
    if parallel:
        try:  # in the order of args; a failed run raises its error
            done = sorted(run_tasks(_run_gait_args, args, max_workers=workers),
                          key=lambda r: r.index)
            return [r.value() for r in done]
        except (PoolError, OSError):    # no process pool available: run serially
            pass
    return [run_gait(*a) for a in args]


class Workspace:
    """Cached computations. ``cycles`` defaults to 7 (3 with DRAKE_ACTUATORS_FAST=1)."""

    def __init__(self, out_dir=None, full=False, cycles=None, parallel=True):
        self.out_dir, self.full = out_dir, full
        self.cycles = cycles if cycles is not None else (3 if FAST else case.PROTOCOL["cycles"])
        self.parallel = parallel

    @functools.lru_cache(maxsize=None)
    def step(self):
        amp = np.radians(case.PROTOCOL["step_deg"])
        d = case.step_diagram()
        r = simulate(d, case.PROTOCOL["step_t_final"], inputs={"angle_reference": amp},
                     log=["angle", "motor_current", "current_command", "electrical_power"],
                     log_period=1e-3, integrator="runge_kutta2", max_step=1e-4)
        info = step_metrics(r.time, r["angle"], final_value=amp,
                            settling_threshold=case.PROTOCOL["settle_band"])
        return dict(result=r, info=info, peak_current=float(np.max(np.abs(r["motor_current"]))))

    #: The runs :meth:`gait` starts together: both configurations with the documented
    #: learning function, and the rigid one with L scaled by case.PROTOCOL["ilc_trial_scale"].
    def _gait_keys(self):
        return [("rigid", 1.0), ("engaged", 1.0), ("rigid", case.PROTOCOL["ilc_trial_scale"])]

    def gait(self, config, learning_scale=1.0):
        """The ILC gait run of ``config`` (with the learning function scaled by
        ``learning_scale``); with ``parallel`` the runs of :meth:`_gait_keys` are run at once
        in a process pool on first use."""
        if not hasattr(self, "_gaits"):
            self._gaits = {}
        key = (config, float(learning_scale))
        if key not in self._gaits:
            todo = [k for k in self._gait_keys() if k not in self._gaits] \
                if self.parallel and key in self._gait_keys() else [key]
            res = _run_gaits([(c, self.cycles, s) for c, s in todo], len(todo) > 1, len(todo))
            self._gaits.update(zip(todo, res))
        return self._gaits[key]

    def first_learning_steps(self):
        """Iteration 2's RMSE [deg] (rigid) with each learning function (l0, l1) of
        case.PROTOCOL["ilc_first_step_variants"]: 2-cycle runs (in a process pool with
        ``parallel``); a list of ((l0, l1), rmse)."""
        if not hasattr(self, "_first_steps"):
            todo = [("rigid", 2, 1.0, tuple(v)) for v in case.PROTOCOL["ilc_first_step_variants"]]
            res = _run_gaits(todo, self.parallel, min(len(todo), 2))
            self._first_steps = [(a[3], r["cycles"][1]["rmse_deg"]) for a, r in zip(todo, res)]
        return self._first_steps

    def eval_cycle(self, config):
        j = min(case.PROTOCOL["evaluation_cycle"], self.cycles)
        return self.gait(config)["cycles"][j - 1]

    @functools.lru_cache(maxsize=None)
    def torque_demand(self):
        """Torque the gear must supply on the reference (rigid body J_load + J_g + r^2 J_m
        with efficiency 1), without and with the 30 N m/rad spring; and the eq. (13) fits."""
        P = _P
        t = np.linspace(0.0, case.T_GAIT, 4001)[:-1]
        phi = reference(t)
        acc = fourier_derivatives(t, case.GAIT_TABLE, 2)
        mgl = P.pendulum.gravity_gain
        J_total = P.load_inertia + P.gear.gearbox_inertia + P.gear.ratio ** 2 * P.gear.rotor_inertia
        tau_rigid = J_total * acc + mgl * np.sin(phi)
        spring = P.spring.stiffness * (P.spring.fixed_equilibrium - phi)
        tau_spring = tau_rigid - spring
        pend = model_hip_torque(t, case.GAIT_TABLE, P.load_inertia, P.pendulum.mass, P.pendulum.length,
                                P.pendulum.g)
        out_rigid = P.load_inertia * acc + mgl * np.sin(phi)
        out_spring = out_rigid - spring
        return dict(t=t, phi=phi, tau_rigid=tau_rigid, tau_spring=tau_spring, J_total=J_total,
                    rms_out_rigid=float(np.sqrt(np.mean(out_rigid ** 2))),
                    rms_out_spring=float(np.sqrt(np.mean(out_spring ** 2))),
                    peak_out_rigid=float(np.max(np.abs(out_rigid))),
                    peak_out_spring=float(np.max(np.abs(out_spring))),
                    rms_rigid=float(np.sqrt(np.mean(tau_rigid ** 2))),
                    rms_spring=float(np.sqrt(np.mean(tau_spring ** 2))),
                    fit_pendulum=fit_parallel_spring(phi, pend),
                    fit_geared=fit_parallel_spring(phi, tau_rigid),
                    f_natural_rigid=float(np.sqrt(mgl / J_total) / (2 * np.pi)),
                    f_natural_spring=float(np.sqrt((mgl + P.spring.stiffness) / J_total)
                                           / (2 * np.pi)),
                    f_gait=1.0 / case.T_GAIT)

    @functools.lru_cache(maxsize=None)
    def loops(self):
        from analysis.cpea import loop_transfer_functions
        return {c: loop_transfer_functions(c, params=_P) for c in ("rigid", "engaged")}


#: Relative tolerance of every approx row: the project's default (10 %), fixed before comparing.
TOLERANCE = 0.10


def _reg(id, where, quantity, published, unit, compute, tolerance=TOLERANCE, check="approx", how=""):
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=published,
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


# ---------------------------------------------------------------------------------- Fig. 12


def _band_entry(t, y, target, half_width):
    """First time after which ``|y - target| <= half_width`` for good (nan if never)."""
    out = np.nonzero(np.abs(y - target) > half_width)[0]
    if out.size == 0:
        return float(t[0])
    return float(t[out[-1] + 1]) if out[-1] + 1 < t.size else float("nan")


def _settle(ws):
    s = ws.step()
    ts = float(s["info"]["SettlingTime"])
    rise = float(s["info"]["RiseTime"])
    r = s["result"]
    y = np.degrees(np.asarray(r["angle"]))
    amp = case.PROTOCOL["step_deg"]
    q = case.STATED['angle_resolution_deg']
    one_count = _band_entry(r.time, y, amp, q)          # the encoder reads 20 deg (truncating)
    half_count = _band_entry(r.time, y, amp, q / 2)     # (rounding)
    t_pub = published("fig12_settling_time")
    explained = abs(one_count / t_pub - 1) <= TOLERANCE and abs(half_count / t_pub - 1) <= TOLERANCE
    return Outcome(ts, explanation=(
        f"first entry into and stay inside the +-2 % band at {ts:.3f} s (10-90 % rise "
        f"{rise:.3f} s); the current command sits at the {_P.drive.current_limit:g} A limit "
        "during the acceleration, so "
        f"the response is torque-limited as in the paper; the gains are not published (ours: "
        f"speed {_SPEED_HZ:g} Hz, position {_POSITION_HZ:g} Hz, ASSUMPTIONS). The response creeps "
        f"in without overshoot ({y[np.argmin(np.abs(r.time - t_pub))]:.2f} deg at {t_pub:g} s), "
        "so 'the set point was reached' depends on how close counts: the paper's encoder "
        f"resolves {q:g} deg (Sec. 5), and our angle stays within one count of "
        f"{amp:g} deg from {one_count:.3f} s (within half a count, a rounding read-out, from "
        f"{half_count:.3f} s): "
        + (f"read that way ours is {one_count:.2f}-{half_count:.2f} s against the paper's "
           f"about {t_pub:g} s; the 2 % band is ours, not the paper's"
           if explained else "neither reading gives the paper's value")),
        explained=explained,
        details=dict(settling_time=ts, rise_time=rise, peak_current=s["peak_current"],
                     one_count_time=one_count, half_count_time=half_count))


def _step_current(ws):
    s = ws.step()
    return Outcome(s["peak_current"], explanation=f"peak motor current during the "
                   f"{case.PROTOCOL['step_deg']:g} deg step",
                   details=dict(peak_current=s["peak_current"]))


_reg("fig12_settling_time", "Fig. 12 / Sec. 5", "20 deg step without spring: time to reach the "
     "set point", case.STATED["fig12_settling_time"], "s", _settle, tolerance=TOLERANCE,
     how="sampled cascade, rigid, 20 deg step from 0; settling time into +-2 % (step_metrics)")
_reg("fig12_current_limit", "Fig. 12 / Sec. 5", "20 deg step: peak motor current (limited)",
     case.STATED["fig12_current_limit"], "A", _step_current, tolerance=0.05,
     how=f"max |i| of the drive (its current command is clamped at {_P.drive.current_limit:g} A)")

# ---------------------------------------------------------------------------------- Table 5


def _rmse(j):
    def compute(ws):
        if j > ws.cycles:
            return Outcome(float("nan"), explanation=f"only {ws.cycles} cycles simulated")
        g = ws.gait("rigid")["cycles"]
        v = g[j - 1]["rmse_deg"]
        ge = ws.gait("engaged") if ws.parallel else ws._gaits.get(("engaged", 1.0))
        ve = ge["cycles"][j - 1]["rmse_deg"] if ge is not None else float("nan")
        a = case.ASSUMPTIONS["ilc"]["value"]
        text = (f"eq. (14) over cycle {j}, rigid actuator (with spring: {ve:.3f} deg); "
                f"L(q) = {a['l0']:g} + {a['l1']:g} q, gamma = {a['gamma']:g} assumed (the paper "
                "gives no values)")
        details = dict(rigid=v, engaged=ve)
        pub = case.TABLE5[j - 1]
        if abs(v / pub - 1) <= TOLERANCE:
            return Outcome(v, explanation=text, details=details)
        # the rate of learning is set by the unstated L: the same run with L scaled
        s = case.PROTOCOL["ilc_trial_scale"]
        trial = [c["rmse_deg"] for c in ws.gait("rigid", s)["cycles"]]
        ok = [abs(x / p - 1) <= TOLERANCE for x, p in zip(trial, case.TABLE5)]
        details.update(trial_scale=s, trial_rmse=trial)
        text += (f". The paper's L(q) sets how fast the error falls; with the documented L scaled "
                 f"by {s:g} (L(q) = {s * a['l0']:g} + {s * a['l1']:g} q: of the scales tried, "
                 + ", ".join(f"{x:g}" for x in case.PROTOCOL["ilc_scales_tried"])
                 + ", the one closest to Table 5, a coarse fit) the iterations give "
                 + ", ".join(f"{x:.2f}" for x in trial) + " deg (paper: "
                 + ", ".join(f"{p:g}" for p in case.TABLE5[:len(trial)]) + f"), {sum(ok)} of "
                 f"{len(trial)} within the tolerance, this one {trial[j - 1]:.3f} deg")
        if ok[j - 1]:
            text += ": the unstated learning gain accounts for the difference"
        else:
            text += (": cause not found (none of the scales tried gives both the paper's fast "
                     "first step and its slower later ones)")
            if j == 2:
                tried = ws.first_learning_steps()
                best = min([x for _, x in tried] + [v])
                details.update(first_learning_steps=tried)
                text += (". The first learning step has a floor here: u_2 = L e_1 (the "
                         "forgetting factor does not enter it), and other learning functions "
                         "(l0, l1) give " + ", ".join(f"({a:g}, {b:g}): {x:.2f}"
                                                      for (a, b), x in tried)
                         + f" deg (documented {v:.2f}), none below {best:.2f} deg, "
                         f"{100 * (best / pub - 1):.0f} % above the paper's {pub:g}: L alone "
                         "cannot give it; the cascade under the learned input (its gains are "
                         "not published) is the candidate left, not tested")
        return Outcome(v, explanation=text, explained=ok[j - 1], details=details)
    return compute


for _j, _v in enumerate(case.TABLE5, start=1):
    _reg(f"table5_rmse_iteration_{_j}", "Table 5", f"ILC RMSE, iteration {_j}", _v, "deg",
         _rmse(_j), tolerance=TOLERANCE,
         how="serial ILC + 10 kHz cascade on the Table 4 hip reference, RMSE of eq. (14) per "
             "gait cycle (1 ms samples)")


def _equal_tracking(ws):
    g = ws.gait("rigid")["cycles"]
    e = ws.gait("engaged")["cycles"]
    ratios = [e[j]["rmse_deg"] / g[j]["rmse_deg"] for j in range(1, ws.cycles)]
    worst = float(ratios[int(np.argmax(np.abs(np.log(ratios))))])
    return Outcome(worst, explanation=(
        "RMSE with spring / without, worst of cycles 2..N: "
        + ", ".join(f"{x:.3f}" for x in ratios)), details=dict(ratios=ratios))


_reg("fig13_equal_tracking", "Fig. 13 / Sec. 5", "RMSE with spring / without spring from the 2nd "
     "cycle on (worst cycle)", case.STATED["fig13_equal_tracking"], "-", _equal_tracking, tolerance=TOLERANCE,
     how="ratio of eq. (14) per cycle, engaged vs rigid, cycles 2..7")

# ---------------------------------------------------------------------------- Figs. 13-15

def _spring_adds_load(ws) -> bool:
    """True when the 30 N m/rad spring raises the torque the gear output must supply along the
    reference (RMS): then the spring cannot reduce the drive's current, power or energy here."""
    d = ws.torque_demand()
    return d["rms_out_spring"] > d["rms_out_rigid"]


def _spring_cause(ws):
    d = ws.torque_demand()
    return (f"on this test bench the spring adds load to the gearbox: along the reference the "
            f"torque the gear output must supply (J_load phi'' + m g l sin phi - tau_PE) has RMS "
            f"{d['rms_out_rigid']:.2f} N m without and {d['rms_out_spring']:.2f} N m with the "
            f"{_P.spring.stiffness:g} N m/rad, {np.degrees(_P.spring.fixed_equilibrium):.0f} deg "
            f"spring (peak {d['peak_out_rigid']:.1f} -> "
            f"{d['peak_out_spring']:.1f} N m), and this torque passes the efficiency map; the "
            f"motor-side total incl. the reflected rotor inertia r_g^2 J_m = "
            f"{_P.gear.ratio ** 2 * _P.gear.rotor_inertia:.3f} kg m^2 (more "
            f"than the {_P.load_inertia:g} kg m^2 pendulum) changes little (RMS {d['rms_rigid']:.2f} -> "
            f"{d['rms_spring']:.2f} N m), because the rigid pendulum+rotor already resonates "
            f"near the gait: sqrt(m g l / J_total) = {d['f_natural_rigid']:.3f} Hz vs "
            f"{d['f_gait']:.4f} Hz (with the spring {d['f_natural_spring']:.3f} Hz). The paper "
            f"chose K from human hip torques (eq. (13) on motion-lab data); the eq. (13) fit of "
            f"this pendulum's torque gives K = {d['fit_pendulum'].stiffness:.1f} N m/rad")


def _rigid_effort_note(ws):
    """What the rigid drive's numbers say where peak current, peak power or energy differ."""
    peak, rms, en = (published("fig14_peak_power_rigid"), published("fig14_rms_power_rigid"),
                     published("fig15_energy_rigid"))
    e = ws.eval_cycle("rigid")["electrical_power"]
    cyc = ws.gait("rigid")["cycles"][1:]
    peaks = [c["electrical_power"]["peak"] for c in cyc]
    e_minus = e["energy"] - e["net_energy"]             # regenerated energy of the cycle [Ws]
    share = (e["energy"] - en) / e_minus if e_minus > 0 else float("nan")
    R, C = _P.drive.resistance, _P.drive.torque_constant
    i_pub = published("fig13_peak_current_rigid")
    w_need = (peak - R * i_pub ** 2) / (C * i_pub)
    return (f"Cause not found. Our peak electrical power stays at {min(peaks):.1f}-"
            f"{max(peaks):.1f} W in every learned cycle (2..{len(cyc) + 1}), so no choice of "
            f"cycle gives {peak:g} W; {peak:g} W at the paper's {i_pub:g} A peak current needs "
            f"(P - R i^2)/(C_tau i) = {w_need:.0f} rad/s at the motor at that instant ("
            f"{w_need / _P.gear.ratio:.2f} rad/s at the joint; the reference reaches "
            f"{np.max(np.abs(fourier_derivatives(np.linspace(0, case.T_GAIT, 2001), case.GAIT_TABLE, 1))):.2f}), "
            "within the reference's speeds, so the paper's peak is not inconsistent with its "
            "current, only with our cascade's timing of current and speed. "
            f"The RMS electrical power agrees (ours {e['rms']:.1f} W, paper "
            f"{rms:g} W), so the mean effort of the rigid drive matches; its peaks do not: the "
            f"crest factor peak/RMS is {e['peak'] / e['rms']:.2f} here and {peak / rms:.2f} in "
            f"the paper ({peak:g} / {rms:g} W), i.e. the paper's drive draws its power in "
            "sharper bursts (the gains of its cascade are not published). Its energy per cycle "
            f"({en:g} Ws) lies between our net {e['net_energy']:.1f} Ws (regeneration counted) "
            f"and our positive part {e['energy']:.1f} Ws (PROTOCOL['energy']): the paper does "
            "not say whether its supply takes the regenerated energy back; its value would "
            f"need {100 * share:.0f} % of our regenerated {e_minus:.1f} Ws returned")


def _current_by_cycle(ws, pub):
    """The rigid peak current per learned cycle (2..N): the paper does not say which cycle its
    Fig. 13 peak is from, and the peak falls while the ILC learns."""
    cyc = ws.gait("rigid")["cycles"]
    js = range(2, len(cyc) + 1)
    peaks = {j: cyc[j - 1]["peak_current"] for j in js}
    rms = {j: cyc[j - 1]["electrical_power"]["rms"] for j in js}
    rms_pub = published("fig14_rms_power_rigid")
    fits = [j for j in js if abs(peaks[j] / pub - 1) <= TOLERANCE]
    both = [j for j in fits if abs(rms[j] / rms_pub - 1) <= TOLERANCE]
    explained = bool(both) and min(peaks.values()) <= pub <= max(peaks.values())
    text = ("The peak current falls while the ILC learns, and the paper does not say which "
            "cycle its Fig. 13 peak is from (its Fig. 13 shows the whole run): ours per learned "
            "cycle " + ", ".join(f"{j}: {peaks[j]:.2f} A" for j in js)
            + " (RMS electrical power " + ", ".join(f"{rms[j]:.1f}" for j in js) + " W)")
    if explained:
        text += (f"; the paper's {pub:g} A is inside that range, and cycle"
                 + ("s " if len(both) > 1 else " ") + ", ".join(map(str, both))
                 + f" give both it and the paper's RMS power ({rms_pub:g} W) within the "
                 "tolerance: the difference is the learning state of the cycle compared, not "
                 "the drive (the peak power of the same cycles stays short, see "
                 "fig14_peak_power_rigid)")
    else:
        text += f"; no learned cycle gives both the paper's {pub:g} A and its {rms_pub:g} W RMS"
    return text, explained


def _metric(config, key, power=None, published=None):
    def compute(ws):
        c = ws.eval_cycle(config)
        v = c[key] if power is None else c[power][key]
        other = {p: ws.eval_cycle(config)[p] for p in POWERS} if power else {}
        expl = f"cycle {min(case.PROTOCOL['evaluation_cycle'], ws.cycles)} of the ILC run, {config}"
        if other:
            expl += "; " + "; ".join(f"{p}: peak {o['peak']:.1f} W, RMS {o['rms']:.1f} W, "
                                     f"E+ {o['energy']:.1f} Ws, net {o['net_energy']:.1f} Ws"
                                     for p, o in other.items())
        explained = False
        if config == "engaged" and published is not None and v > published * 1.25:
            rigid = ws.eval_cycle("rigid")
            rv = rigid[key] if power is None else rigid[power][key]
            # the spring adds load on this bench (the torque demand, computed apart from the
            # run): the engaged value is then not below the rigid one beyond the tolerance
            if _spring_adds_load(ws) and v >= (1 - TOLERANCE) * rv:
                expl += ". " + _spring_cause(ws) + f" (rigid: {rv:.2f})"
                explained = True
        if (config == "rigid" and published is not None
                and abs(v / published - 1) > TOLERANCE):
            if key == "peak_current":
                note, explained = _current_by_cycle(ws, published)
                expl += ". " + note
            else:
                expl += ". " + _rigid_effort_note(ws)
        return Outcome(v, explanation=expl, explained=explained, details=dict(other=other))
    return compute


def _reduction(key, power, published_pct):
    def compute(ws):
        r = ws.eval_cycle("rigid")
        e = ws.eval_cycle("engaged")
        rv = r[key] if power is None else r[power][key]
        ev = e[key] if power is None else e[power][key]
        pct = 100.0 * (rv - ev) / rv
        # no reduction beyond the tolerance where the spring adds load on this bench
        explained = _spring_adds_load(ws) and pct < 100 * TOLERANCE < published_pct
        expl = f"rigid {rv:.2f} -> spring {ev:.2f}: {pct:.1f} %"
        if explained:
            expl += ". " + _spring_cause(ws)
        return Outcome(pct, explanation=expl, explained=explained)
    return compute


_HOW = ("ILC-controlled hip reference, last cycle; electrical power = v i of the drive; energy = "
        f"integral of its positive part over one gait cycle (T = {case.T_GAIT:.3f} s)")
for cfg, tag in (("rigid", "rigid"), ("engaged", "spring")):
    pub = case.STATED["fig13_15"][cfg]
    _reg(f"fig13_peak_current_{tag}", "Fig. 13 / Sec. 5", f"peak motor current, {tag}",
         pub["cur"], "A", _metric(cfg, "peak_current", published=pub["cur"]), tolerance=TOLERANCE,
         how=_HOW)
    _reg(f"fig14_peak_power_{tag}", "Fig. 14 / Sec. 5", f"peak electrical power, {tag}",
         pub["peak"], "W", _metric(cfg, "peak", "electrical_power", pub["peak"]), tolerance=TOLERANCE,
         how=_HOW)
    _reg(f"fig14_rms_power_{tag}", "Fig. 14 / Sec. 5", f"RMS electrical power, {tag}",
         pub["rms"], "W", _metric(cfg, "rms", "electrical_power", pub["rms"]), tolerance=TOLERANCE,
         how=_HOW)
    _reg(f"fig15_energy_{tag}", "Fig. 15 / Sec. 5", f"electrical energy per gait cycle, {tag}",
         pub["en"], "Ws", _metric(cfg, "energy", "electrical_power", pub["en"]), tolerance=TOLERANCE,
         how=_HOW)
for key, power, name in (("peak_current", None, "peak current"),
                         ("peak", "electrical_power", "peak power"),
                         ("rms", "electrical_power", "RMS power"),
                         ("energy", "electrical_power", "energy per cycle")):
    pct = case.STATED["fig15_reduction"][key]
    _reg(f"fig15_reduction_{key}", "Fig. 15", f"reduction of the {name} by the spring", pct, "%",
         _reduction(key, power, pct), tolerance=TOLERANCE, how=_HOW)

# ---------------------------------------------------------------------------------- eq. (13)

def _fit_K(ws):
    d = ws.torque_demand()
    f = d["fit_pendulum"]
    return Outcome(f.stiffness, explanation=(
        f"eq. (13) least squares on the pendulum torque J_load phi'' + m g l sin(phi) along the "
        f"Table 4 reference: K = {f.stiffness:.2f} N m/rad, phi_eq = "
        f"{np.degrees(f.equilibrium_angle):.1f} deg, R^2 = {f.r_squared:.3f} (paper: R^2 = "
        f"{case.STATED['eq13_r2']:g} on motion-lab hip torques of a 75 kg subject, not published). The "
        f"inertial torque ({_P.load_inertia:g} kg m^2 x up to {np.max(np.abs(fourier_derivatives(d['t'], case.GAIT_TABLE, 2))):.0f} "
        "rad/s^2) is out of phase with the angle's gravity-like part, so the fit is flat; with "
        f"the geared inertia J_total the fit gives K = {d['fit_geared'].stiffness:.1f} N m/rad"),
        explained=True, details=dict(K=f.stiffness, phi_eq_deg=np.degrees(f.equilibrium_angle),
                                     r2=f.r_squared, K_geared=d["fit_geared"].stiffness))


def _fit_eq(ws):
    f = ws.torque_demand()["fit_pendulum"]
    return Outcome(float(np.degrees(f.equilibrium_angle)), explanation=(
        f"phi_eq of the same fit (K = {f.stiffness:.2f} N m/rad, R^2 = {f.r_squared:.3f}); the "
        "paper's data are human gait torques, not this pendulum"), explained=True)


_reg("eq13_spring_rate", "Eq. (13) / Fig. 8", "fitted spring rate K",
     case.STATED["eq13_spring_rate"], "N m/rad", _fit_K,
     tolerance=TOLERANCE, how="fit_parallel_spring on the model torque of the pendulum along eq. (12)")
_reg("eq13_equilibrium", "Eq. (13) / Fig. 8", "fitted preload angle phi_eq",
     case.STATED["eq13_equilibrium"], "deg", _fit_eq,
     tolerance=TOLERANCE, how="the same fit")


# ---------------------------------------------------------------------------------- joint readings

#: The unstated values the report's runs can be read under without another simulation, each
#: with its alternatives, the documented one first: the scale of the learning function L (the
#: documented one and case.PROTOCOL["ilc_trial_scale"]; the spring run is made with the documented L
#: only), the learned cycle Figs. 13-15 are read on (case.PROTOCOL["evaluation_cycle"], or any other
#: learned cycle), the energy of Fig. 15 (the positive part of the electrical power,
#: case.PROTOCOL["energy"], or the net energy with the regenerated part returned to the supply) and
#: how close "the set point was reached" in Fig. 12 is (the +-2 % band, or one encoder count).
def _reading_choices(ws) -> dict:
    j = min(case.PROTOCOL["evaluation_cycle"], ws.cycles)
    return dict(L=(1.0, float(case.PROTOCOL["ilc_trial_scale"])),
                cycle=(j,) + tuple(k for k in range(ws.cycles, 1, -1) if k != j),
                energy=("positive", "net"), band=("2 %", "one count"))


#: The values each reading target moves with (the others leave it unchanged).
def _reading_depends(cid: str) -> tuple:
    if cid == "fig12_settling_time":
        return ("band",)
    if cid.startswith("table5_"):
        return ("L",)
    return ("L", "cycle") + (("energy",) if "energy" in cid else ())


_READING_METRICS = (("fig13_peak_current", lambda c, e: c["peak_current"]),
                    ("fig14_peak_power", lambda c, e: c["electrical_power"]["peak"]),
                    ("fig14_rms_power", lambda c, e: c["electrical_power"]["rms"]),
                    ("fig15_energy", lambda c, e: c["electrical_power"][
                        "energy" if e == "positive" else "net_energy"]))
_READING_REDUCTIONS = dict(fig15_reduction_peak_current="fig13_peak_current",
                           fig15_reduction_peak="fig14_peak_power",
                           fig15_reduction_rms="fig14_rms_power",
                           fig15_reduction_energy="fig15_energy")


def _reading_targets(ws) -> list:
    """The claims a reading moves, as :class:`analysis.calibrate.Target` s with the claims'
    values and tolerances. A reduction (a percentage the model may make negative) is compared
    as the ratio spring / rigid, ``1 - pct / 100``, with the tolerance that makes the two
    checks the same: ``|ratio / ratio_pub - 1| <= tol pct_pub / (100 - pct_pub)`` is
    ``|pct / pct_pub - 1| <= tol``."""
    from analysis.calibrate import Target
    from analysis.reproduce.registry import claim
    ids = (["fig12_settling_time"]
           + [f"table5_rmse_iteration_{j}" for j in range(1, min(ws.cycles, len(case.TABLE5)) + 1)]
           + [f"{m}_{tag}" for tag in ("rigid", "spring") for m, _ in _READING_METRICS]
           + list(_READING_REDUCTIONS))
    out = []
    for c in map(claim, ids):
        if c.id in _READING_REDUCTIONS:
            out.append(Target(c.id, 1 - c.published / 100, check=c.check,
                              tolerance=c.tolerance * c.published / (100 - c.published)))
        else:
            out.append(Target(c.id, c.published, tolerance=c.tolerance, check=c.check))
    return out


def _reading_outputs(ws, v, settle=None) -> dict:
    """The model's value of each reading target under the reading ``v`` (L, cycle, energy,
    band), read from the runs the report makes; reductions as the ratio spring / rigid. The
    spring rows and the reductions only with the documented L (the one spring run).
    ``settle``: the Fig. 12 row's details (computed when not given)."""
    settle = settle if settle is not None else _settle(ws).details
    out = dict(fig12_settling_time=settle["settling_time"] if v["band"] == "2 %"
               else settle["one_count_time"])
    rigid = ws.gait("rigid", v["L"])["cycles"]
    for j in range(1, min(ws.cycles, len(case.TABLE5)) + 1):
        out[f"table5_rmse_iteration_{j}"] = rigid[j - 1]["rmse_deg"]
    runs = dict(rigid=rigid)
    if v["L"] == 1.0:
        runs["spring"] = ws.gait("engaged")["cycles"]
    for tag, cyc in runs.items():
        for m, f in _READING_METRICS:
            out[f"{m}_{tag}"] = f(cyc[v["cycle"] - 1], v["energy"])
    if "spring" in runs:
        for red, m in _READING_REDUCTIONS.items():
            out[red] = out[f"{m}_spring"] / out[f"{m}_rigid"]
    return out


def _reading_name(v) -> str:
    return f"L x {v['L']:g}, cycle {v['cycle']}, {v['energy']} energy, {v['band']} band"


@functools.lru_cache(maxsize=None)
def _readings_cached(ws):
    import itertools

    from analysis.calibrate import compare_readings
    choices = _reading_choices(ws)
    targets = _reading_targets(ws)
    readings = [dict(zip(choices, vs)) for vs in itertools.product(*choices.values())]
    settle = _settle(ws).details
    outputs = {_reading_name(v): _reading_outputs(ws, v, settle) for v in readings}
    rows = []
    for v in readings:                  # per reading: the targets its runs give a value for
        name = _reading_name(v)
        ts = [t for t in targets if t.id in outputs[name]]
        rows += compare_readings(lambda _v, o=outputs[name]: o, ts, {name: v})
    return dict(choices=choices, targets=targets, rows=rows)


def joint_readings(ws) -> dict:
    """The unstated values of the paper read jointly (:func:`_reading_choices`: the learning
    function's scale, the learned cycle of Figs. 13-15, the energy with or without regeneration,
    the Fig. 12 settling band), every combination against every claim they move
    (:func:`_reading_targets`), from the runs the report makes (no other simulation). Returns
    ``choices``, ``targets``, ``rows`` (:class:`analysis.calibrate.ReadingResult` s, the
    documented set first; under L scaled the spring rows and reductions have no value),
    ``needs`` (claim -> the readings of the values it moves that reproduce it), ``pulls``
    (pairs of claim groups each reproduced by some reading evaluating both but never by the
    same one), ``apart`` (pairs never reproduced together where one is reproduced only under
    readings that give the other no value), ``best`` (of the readings that give every claim a
    value, the one that reproduces most) and ``best_part`` (the same among the others). The main
    verdicts stay on the documented set (``ASSUMPTIONS``, ``PROTOCOL`` of the case)."""
    import itertools
    d = dict(_readings_cached(ws))
    rows, targets = d["rows"], d["targets"]
    ok = {t.id: {r.name for r in rows if r.within.get(t.id)} for t in targets}
    seen = {t.id: {r.name for r in rows if t.id in r.within} for t in targets}
    order = {k: {v: i for i, v in enumerate(vs)} for k, vs in d["choices"].items()}
    needs = {}
    for t in targets:
        dims = _reading_depends(t.id)
        needs[t.id] = sorted({tuple((k, r.values[k]) for k in dims) for r in rows
                              if r.within.get(t.id)},
                             key=lambda x: [order[k][v] for k, v in x])
    # claims reproduced by the same readings form a group; two groups pull against each other
    # when each is reproduced by some reading that evaluates both, and no reading does both
    groups = {}
    for t in targets:
        if ok[t.id]:
            groups.setdefault(frozenset(ok[t.id]), []).append(t.id)
    pulls, apart = [], []
    for a, b in itertools.combinations(list(groups), 2):
        if a & b:
            continue
        common = set.intersection(*(seen[c] for c in groups[a] + groups[b]))
        (pulls if a & common and b & common else apart).append((groups[a], groups[b]))
    full = [r for r in rows if len(r.within) == len(targets)]
    best = max(full, key=lambda r: (r.n_within, -r.rms))
    part = [r for r in rows if len(r.within) < len(targets)]
    d.update(needs=needs, pulls=pulls, apart=apart, best=best, documented=rows[0],
             best_part=max(part, key=lambda r: (r.n_within, -r.rms)) if part else None,
             any_all=[r.name for r in full if r.n_within == len(targets)])
    return d


def _reading_label(k, v) -> str:
    if k == "L":
        return f"L x {v:g}"
    return f"cycle {v}" if k == "cycle" else f"{v} {k}"


def _needs_text(cid, needs, rows) -> str:
    """The readings of the values claim ``cid`` moves with that reproduce it, the learned
    cycles gathered (or 'none', with the range the readings give)."""
    if not needs:
        vals = [r.outputs[cid] for r in rows if cid in r.outputs]
        if cid in _READING_REDUCTIONS:
            vals = [100 * (1 - x) for x in vals]
        return f"none (the readings give {min(vals):.2f} to {max(vals):.2f})"
    by = {}
    for combo in needs:
        rest = tuple(_reading_label(k, v) for k, v in combo if k != "cycle")
        by.setdefault(rest, []).extend(v for k, v in combo if k == "cycle")
    parts = []
    for rest, cycles in by.items():
        c = (("cycle" + ("s " if len(cycles) > 1 else " ")
              + ", ".join(map(str, sorted(cycles)))) if cycles else "")
        parts.append(", ".join(rest) + (": " + c if rest and c else c))
    return "; ".join(parts)


def _reading_cell(cid, r) -> str:
    if cid not in r.outputs:
        return "--"
    x = r.outputs[cid]
    txt = f"{100 * (1 - x):.1f}" if cid in _READING_REDUCTIONS else f"{x:.2f}"
    return txt + (" ok" if r.within[cid] else "")


def _readings_section(ws):
    d = joint_readings(ws)
    ts, rows, choices = d["targets"], d["rows"], d["choices"]
    doc = d["documented"]
    by_name = {r.name: r for r in rows}
    # the documented set, each value changed alone, and the best joint reading
    cols = [("documented", doc)]
    for k, alts in choices.items():
        for a in alts[1:]:
            cols.append((_reading_label(k, a), by_name[_reading_name(dict(doc.values, **{k: a}))]))
    best, part = d["best"], d["best_part"]
    for r in (best, part):
        if r is not None and all(r is not c for _, c in cols):
            cols.append((f"best: {r.name}", r))
    head = ("| claim (paper) | " + " | ".join(n for n, _ in cols)
            + " | reproduced by (the values it moves) |")
    tab = [head, "|---|" + "---|" * (len(cols) + 1)]
    for t in ts:
        pub = 100 * (1 - t.published) if t.id in _READING_REDUCTIONS else t.published
        tab.append(f"| {t.id} ({pub:g}) | " + " | ".join(_reading_cell(t.id, r) for _, r in cols)
                   + f" | {_needs_text(t.id, d['needs'][t.id], rows)} |")
    tab.append("| reproduced | " + " | ".join(f"{r.n_within}/{len(r.within)}" for _, r in cols)
               + " | |")
    n_read = len(rows)
    never = [t.id for t in ts if not d["needs"][t.id]]
    L_alt = choices["L"][1]
    txt = (f"The values the paper leaves open that the report's runs can be read under, without "
           f"another simulation: the learning function L (documented, or scaled by {L_alt:g}, "
           "the scale closest to Table 5 of those tried), the learned cycle Figs. 13-15 are "
           f"read on (cycle {choices['cycle'][0]}, PROTOCOL['evaluation_cycle'], or any of "
           + ", ".join(map(str, sorted(choices["cycle"][1:])))
           + "), the energy of Fig. 15 (the positive part of the electrical power, "
           "PROTOCOL['energy'], or the net energy with the regenerated part returned) and the "
           f"Fig. 12 settling band (+-2 %, or one {case.STATED['angle_resolution_deg']:g} deg encoder count): "
           + " x ".join(str(len(v)) for v in choices.values()) + f" = {n_read} readings. "
           f"The spring run is made with the documented L only, so under L x {L_alt:g} the "
           "spring rows and the reductions have no value (--); a continuous fit of L, or of "
           "the cascade's unpublished gains, needs new gait runs and is not made here. "
           f"The documented set reproduces {doc.n_within} of {len(ts)} of these claims; the "
           f"best reading, '{best.name}', reproduces {best.n_within} (log-ratio RMS "
           f"{best.rms:.3f} against {doc.rms:.3f})"
           + (f"; of the readings under L x {L_alt:g} (which give {len(part.within)} of the "
              f"claims a value), '{part.name}' reproduces {part.n_within}" if part is not None
              else "")
           + ". ")
    if d["any_all"]:
        txt += "One reading reproduces all of them: " + "; ".join(d["any_all"]) + ". "
    else:
        txt += (f"No reading reproduces all {len(ts)}: no reading at all reproduces "
                + ", ".join(never) + ". " if never else
                f"No reading reproduces all {len(ts)}, though each is reproduced by some. ")
    def pairs(groups, word):
        def one(ids):
            return f"{', '.join(ids)} ({_needs_text(ids[0], d['needs'][ids[0]], rows)})"
        return "; ".join(f"{one(a)} {word} {one(b)}" for a, b in groups) + ". "
    if d["pulls"]:
        txt += ("Claims that pull against each other (each reproduced by some reading, never "
                "by the same one): " + pairs(d["pulls"], "against"))
    else:
        txt += ("No two claims pull against each other among the readings that give both a "
                "value. ")
    if d["apart"]:
        txt += ("Never reproduced together, but only because one is reproduced where the other "
                "has no value (not computed, not a pull): " + pairs(d["apart"], "and"))
    txt += "The main verdicts stay on the documented set."
    return ("### Joint readings of the unstated values\n\n" + txt + "\n\n" + "\n".join(tab),
            dict(documented=doc.name, best=best.name, n_targets=len(ts),
                 readings={r.name: dict(values=r.values, outputs=r.outputs, within=r.within)
                           for r in rows},
                 pulls=[list(p) for p in d["pulls"]], apart=[list(p) for p in d["apart"]],
                 never=never))


# ---------------------------------------------------------------------------------- figures

def write_figures_and_tables(ws, out_dir):
    from analysis.reproduce.penzlin_2019_figures import draw_figures
    figs = draw_figures(ws, out_dir, POWERS)
    n = ws.cycles
    g, e = ws.gait("rigid"), ws.gait("engaged")
    j = min(case.PROTOCOL["evaluation_cycle"], n)
    L = ws.loops()
    _ILC = case.ASSUMPTIONS["ilc"]["value"]
    d = ws.torque_demand()
    ms = {c: (L[c]["margins_speed"], L[c]["margins_position"]) for c in L}
    rows = "\n".join(
        f"| {j + 1} | {case.TABLE5[j] if j < 7 else ''} | {g['cycles'][j]['rmse_deg']:.3f} | "
        f"{e['cycles'][j]['rmse_deg']:.3f} |" for j in range(n))
    pw = "\n".join(
        f"| {p} | " + " | ".join(
            f"{ws.eval_cycle(c)[p]['peak']:.1f} / {ws.eval_cycle(c)[p]['rms']:.1f} / "
            f"{ws.eval_cycle(c)[p]['energy']:.1f}" for c in ("rigid", "engaged")) + " |"
        for p in POWERS)
    intro = (
        f"Penzlin et al. (2019), CPEA hip actuator on a {_P.pendulum.mass:g} kg / "
        f"{_P.pendulum.length:g} m pendulum: Table 3 model, "
        f"cascade (PI current {_CURRENT_HZ / 1e3:g} kHz, PI speed {_SPEED_HZ:g} Hz, P position "
        f"{_POSITION_HZ:g} Hz, gains from the model, "
        f"the same with and without spring) at {1e-3 / _P.sample_period:g} kHz, serial ILC L(q) = "
        f"{_ILC['l0']:g} + {_ILC['l1']:g} q. "
        f"The gait runs took {g['wall_time']:.0f} s (rigid) and {e['wall_time']:.0f} s (spring) "
        f"for {n} cycles each. Power in Figs. 14-15 is read as the electrical input v i.")
    sections = [
        "### Table 5: ILC RMSE per iteration [deg]\n\n| iteration | paper | rigid | spring |\n"
        "|---|---|---|---|\n" + rows,
        f"### Figs. 13-15, cycle {j}: peak / RMS [W] / energy [Ws] (positive part)\n\n"
        "| power | rigid | spring |\n|---|---|---|\n" + pw,
        "### Loops\n\n" + "\n".join(
            f"- {c}: speed loop crossover {a['gain_crossover_hz']:.2f} Hz, PM "
            f"{a['phase_margin_deg']:.1f} deg; position loop crossover "
            f"{b['gain_crossover_hz']:.2f} Hz, PM {b['phase_margin_deg']:.1f} deg"
            for c, (a, b) in ms.items()),
        "### Eq. (13) spring fit\n\n"
        f"Pendulum torque along the reference: K = {d['fit_pendulum'].stiffness:.2f} N m/rad, "
        f"phi_eq = {np.degrees(d['fit_pendulum'].equilibrium_angle):.1f} deg, R^2 = "
        f"{d['fit_pendulum'].r_squared:.3f} (paper: {published('eq13_spring_rate'):g} N m/rad, "
        f"{published('eq13_equilibrium'):g} deg, R^2 = {case.STATED['eq13_r2']:g} on human "
        "gait data). " + _spring_cause(ws) + ".",
    ]
    readings, readings_json = _readings_section(ws)
    sections.append(readings)
    sections.append(assumptions_section(case))
    return dict(intro=intro, sections=sections,
                json=dict(figures=figs, joint_readings=readings_json))
