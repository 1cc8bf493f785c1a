"""Claims of Calanca et al., "Introducing Series Elastic Links for Affordable Torque-Controlled
Robots" (IEEE Robotics and Automation Letters), and how we compute each.

Models: :mod:`diagrams.sel` built on :mod:`diagrams.cases.calanca_sel` (SEL: motor on a massless elastic link; SEA: motor, 78 N m/rad spring,
rigid link J_RLFS), Table I, eq. (10) PD torque control and eq. (11) impedance control sampled at
3 kHz with one sample of delay. The paper gives the experiments' protocols only qualitatively;
the protocols used here (step size, impedance trajectory, perturbation) are in
:data:`diagrams.cases.calanca_sel.PROTOCOL` (one place, with Table I, the presets and the
assumptions) and none was tuned to a published number. The figures are drawn by
:mod:`analysis.reproduce.calanca_sel_figures`.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from analysis.reproduce.calanca_sel_figures import write_figures
from analysis.reproduce.registry import (Claim, Outcome, assumptions_section, claim, published,
                                         register)
from simulation.simulator import simulate
from analysis.stability import (max_stable_gain, proposition3_bound,
                                stability_grid)
from analysis.time_response import step_metrics
from diagrams.cases import calanca_sel as cal
from diagrams.cases.calanca_sel import CALANCA_SEL_TUBE, PROTOCOL
from diagrams.sel import build_sel

PAPER = cal.PAPER

T1 = cal.CALANCA_SEL_TABLE_I


class Workspace:
    def __init__(self, out_dir=None, full=False):
        self.out_dir, self.full = out_dir, full

    @functools.lru_cache(maxsize=None)
    def exp1(self, config, feedforward=False):
        d = build_sel(cal.preset(config), "force", "sampled", feedforward=feedforward)
        step, ts = PROTOCOL["exp1_step"], PROTOCOL["exp1_t_step"]
        r = simulate(d, PROTOCOL["exp1_t_final"],
                     inputs={"torque_reference": lambda t: np.array([step if t >= ts else 0.0]),
                             "surface_angle": 0.0, "perturbation_torque": 0.0},
                     log=["link_torque", "environment_torque"], log_period=1e-4, max_step=1e-4,
                     compiled=True)
        k = r.time >= ts
        info = step_metrics(r.time[k] - ts, r["link_torque"][k])
        static = float(np.mean(r["link_torque"][r.time > PROTOCOL["exp1_t_final"] - 0.1]))
        return dict(result=r, info=info, static=static,
                    static_error=abs(step - static) / step)

    @functools.lru_cache(maxsize=None)
    def exp1_rise(self, config, stiffness=None, delay_steps=None, surface_stiffness=None,
                  link_inertia=None, motor_damping=None):
        """10-90 % rise [s] of the Experiment 1 step with one or more of Table I's / the
        assumptions' values changed: the series stiffness (k_eq of the SEL, k of the SEA)
        ``stiffness`` [N m/rad], the samples of delay ``delay_steps``, the surface's contact
        stiffness ``surface_stiffness`` [N m/rad], the SEA's rigid link inertia ``link_inertia``
        [kg m^2], the motor-side viscous damping d_m ``motor_damping`` [N m s/rad] (None:
        unchanged). A short run (PROTOCOL["exp1_rise_window"]), the levels taken
        from the static value P/(P+1) of eq. (10) that the full run settles to (none of these
        values enters it)."""
        p = cal.variant(config, stiffness, delay_steps, surface_stiffness, link_inertia,
                        motor_damping)
        d = build_sel(p, "force", "sampled")
        step, ts = PROTOCOL["exp1_step"], PROTOCOL["exp1_t_step"]
        r = simulate(d, ts + PROTOCOL["exp1_rise_window"],
                     inputs={"torque_reference": lambda t: np.array([step if t >= ts else 0.0]),
                             "surface_angle": 0.0, "perturbation_torque": 0.0},
                     log=["link_torque"], log_period=1e-4, max_step=1e-4, compiled=True)
        k = r.time >= ts
        P = p.gains.p
        return float(step_metrics(r.time[k] - ts, r["link_torque"][k],
                                  final_value=step * P / (P + 1))["RiseTime"])

    @functools.lru_cache(maxsize=None)
    def exp1_stiffness_for(self, config, rise):
        """The series stiffness [N m/rad] at which :meth:`exp1_rise` is ``rise`` [s]."""
        import scipy.optimize
        return float(scipy.optimize.brentq(lambda k: self.exp1_rise(config, k) - rise,
                                           30.0, 110.0, xtol=1.0))

    @functools.lru_cache(maxsize=None)
    def exp2(self, config):
        d = build_sel(cal.preset(config), "impedance", "sampled")
        a, f = PROTOCOL["exp2_amplitude"], PROTOCOL["exp2_frequency"]
        r = simulate(d, PROTOCOL["exp2_t_final"],
                     inputs={"equilibrium_angle": lambda t: np.array([a * np.sin(2 * np.pi * f * t)]),
                             "surface_angle": PROTOCOL["exp2_surface"], "perturbation_torque": 0.0},
                     log=["link_torque", "environment_torque", "link_angle", "in_contact"],
                     log_period=1e-4, max_step=1e-4, compiled=True)
        te, ts = r["environment_torque"], r["link_torque"]
        peak = float(te.max())
        disc = float(np.max(np.abs(ts - te)) / peak) if peak > 0 else float("nan")
        return dict(result=r, peak=peak, discrepancy=disc)

    @functools.lru_cache(maxsize=None)
    def exp3(self, config):
        d = build_sel(cal.preset(config), "force", "sampled")
        amp, fr = PROTOCOL["exp3_amplitude"], PROTOCOL["exp3_frequencies"]

        def tau_p(t):
            ramp = min(1.0, t / 0.5)                      # smooth start
            return np.array([ramp * amp * sum(np.sin(2 * np.pi * f * t + i) for i, f in enumerate(fr))])
        r = simulate(d, PROTOCOL["exp3_t_final"],
                     inputs={"torque_reference": 0.0, "surface_angle":
                             cal.ASSUMPTIONS["free_surface_angle"]["value"],
                             "perturbation_torque": tau_p},
                     log=["link_angle", "link_angular_velocity", "environment_torque"],
                     log_period=1e-4, max_step=1e-4, compiled=True)
        t = r.time
        tp = np.array([tau_p(x)[0] for x in t])
        qd = r["link_angular_velocity"]
        qdd = np.gradient(qd, t)
        k = t > 0.6
        # tau_p = J_a q'' + b q' (the viscous term is the motor's d_m masked by P + 1)
        A = np.column_stack([qdd[k], qd[k]])
        (ja, b), *_ = np.linalg.lstsq(A, tp[k], rcond=None)
        pure = float(np.dot(qdd[k], tp[k]) / np.dot(qdd[k], qdd[k]))
        return dict(result=r, J_a=float(ja), b=float(b), J_a_pure=pure, tau_p=tp, qdd=qdd)

    @functools.lru_cache(maxsize=None)
    def grid(self):
        a = cal.ASSUMPTIONS
        return stability_grid(np.array(PROTOCOL["grid_P"]), np.array(PROTOCOL["grid_T"]),
                              np.array(PROTOCOL["grid_h"]), T1["J_m"] + T1["J_DT"],
                              a["motor_viscous_damping"]["value"], k=None, delay_steps=1)

    @functools.lru_cache(maxsize=None)
    def prop3(self, delay_steps):
        a = cal.ASSUMPTIONS
        T, dm = a["control_period"]["value"], a["motor_viscous_damping"]["value"]
        k = T1["k_eq"]
        pstar = max_stable_gain(T, 1e9, T1["J_m"] + T1["J_DT"], dm, k=k, delay_steps=delay_steps)
        return pstar, proposition3_bound(T, k, dm)


# --------------------------------------------------------------------------- rows
def _reg(id, where, quantity, published, unit, compute, tolerance=0.10, check="approx", how=""):
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=published,
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


def _stiffness(ws):
    tube = CALANCA_SEL_TUBE
    k = tube.equivalent_torsional_stiffness
    radii = dataclasses.replace(tube, outer_diameter=2 * tube.outer_diameter,
                                inner_diameter=2 * tube.inner_diameter).equivalent_torsional_stiffness
    e_needed = tube.youngs_modulus * T1["k_eq"] / k
    l_needed = tube.length * k / T1["k_eq"]
    return Outcome(value=k, explained=True, explanation=(
        f"eq. (6) k = 3 E I / L with I = pi (R^4 - r^4)/4, R = 10 mm, r = 9.5 mm, E = 3 GPa, L = 0.35 m "
        f"gives {k:.1f} N m/rad ({k / T1['k_eq']:.2f} x the identified {T1['k_eq']:g}); reading D, d "
        f"as radii gives {radii:.0f}. Matching {T1['k_eq']:g} would need E = {e_needed / 1e9:.1f} "
        "GPa (PVC: about 3) or "
        f"L = {1000 * l_needed:.0f} mm: the stated tube and eq. (6) do not give the stated stiffness. "
        "Compliance outside the tube (the clamp, the strain-gauge section, the mounting) would act "
        "in series and lower the identified stiffness below eq. (6)'s, so it cannot raise "
        f"{k:.1f} to {T1['k_eq']:g}; a stiffer or shorter bending section than stated (E or L "
        "above) can"),
        details=dict(radii_reading=radii, E_needed=e_needed, L_needed=l_needed))


_reg("sel_stiffness_range", "Sec. IV, eq. (6)", "SEL equivalent stiffness 'in the range of 100'",
     cal.STATED["k_eq_range"], "N m/rad", _stiffness, tolerance=0.10, how="eq. (6), hollow PVC tube of Sec. IV")
_reg("sel_stiffness_identified", "Table I", "SEL identified stiffness k_eq", T1["k_eq"], "N m/rad",
     _stiffness, tolerance=0.10, how="eq. (6), hollow PVC tube of Sec. IV")


def _rise(config):
    def compute(ws):
        e = ws.exp1(config)
        v = e["info"]["RiseTime"]
        other = "sea" if config == "sel" else "sel"
        k_sel, k_sea = T1["k_eq"], T1["k_sea"]
        pub = {c: published(f"exp1_{c}_rise_time") for c in ("sel", "sea")}
        ours = {config: v, other: ws.exp1(other)["info"]["RiseTime"]}
        # the configurations differ in the series stiffness only (the link is held by the
        # surface): each run at the other's stiffness, and the stiffness each published rise needs
        swapped = {"sel": ws.exp1_rise("sel", k_sea), "sea": ws.exp1_rise("sea", k_sel)}
        need = {c: ws.exp1_stiffness_for(c, pub[c]) for c in ("sel", "sea")}
        alt = {"ref": {}, "full": {}, "tau_e": {}}
        for c in ("sel", "sea"):
            r = ws.exp1(c)["result"]
            k = r.time >= PROTOCOL["exp1_t_step"]
            t, y = r.time[k] - PROTOCOL["exp1_t_step"], r["link_torque"][k]
            alt["ref"][c] = step_metrics(t, y, final_value=PROTOCOL["exp1_step"])["RiseTime"]
            alt["full"][c] = step_metrics(t, y, rise_limits=(0.0, 1.0))["RiseTime"]
            alt["tau_e"][c] = step_metrics(t, r["environment_torque"][k])["RiseTime"]
        k6 = CALANCA_SEL_TUBE.equivalent_torsional_stiffness
        r6 = ws.exp1_rise("sel", k6)
        text = (
            f"10-90 % rise of tau_s after a {PROTOCOL['exp1_step']} N m step against the surface "
            f"(sampled 3 kHz, 1-sample delay, D read in ms, d_m = "
            f"{cal.ASSUMPTIONS['motor_viscous_damping']['value']} assumed): {1000 * v:.1f} ms, "
            f"overshoot {e['info']['Overshoot']:.0f} %. With the link held by the surface both "
            f"set-ups are the locked loop J theta'' + (d_m + D k) theta' + (P + 1) k theta = P "
            "tau_ref with the same motor and tuning (Table I), and differ in the series stiffness "
            f"k alone: the SEL at the SEA's {k_sea:g} N m/rad rises in "
            f"{1000 * swapped['sel']:.1f} ms and the SEA at the SEL's {k_sel:g} in "
            f"{1000 * swapped['sea']:.1f} ms (at their own: SEL {1000 * ours['sel']:.1f}, SEA "
            f"{1000 * ours['sea']:.1f} ms). Table I's k_eq = {k_sel:g} > k = {k_sea:g} therefore makes the SEL "
            f"the faster (ours SEL/SEA = {ours['sel'] / ours['sea']:.2f}; sqrt(k/k_eq) = "
            f"{np.sqrt(k_sea / k_sel):.2f}); the paper's {1000 * pub['sel']:g} / "
            f"{1000 * pub['sea']:g} ms = {pub['sel'] / pub['sea']:.2f} needs k_eq below k: in "
            f"this loop {1000 * pub['sel']:g} ms needs k_eq = {need['sel']:.0f} N m/rad and "
            f"{1000 * pub['sea']:g} ms needs k = {need['sea']:.0f} N m/rad. What both set-ups "
            "share moves both rises together and keeps the order: the rise measured on 10-90 % "
            f"of tau_ref instead of the settled value gives SEL / SEA {1000 * alt['ref']['sel']:.1f} "
            f"/ {1000 * alt['ref']['sea']:.1f} ms, 0-100 % {1000 * alt['full']['sel']:.1f} / "
            f"{1000 * alt['full']['sea']:.1f} ms, on tau_e {1000 * alt['tau_e']['sel']:.1f} / "
            f"{1000 * alt['tau_e']['sea']:.1f} ms; 0, 2 or 3 samples of delay "
            + ", ".join(f"{1000 * ws.exp1_rise('sel', delay_steps=n):.1f} / "
                        f"{1000 * ws.exp1_rise('sea', delay_steps=n):.1f}"
                        for n in PROTOCOL["exp1_delays"])
            + " ms")
        if config == "sel":
            explained = min(k6, k_sel) < need["sel"] < max(k6, k_sel)
            text += (
                f". The paper's two values for this link bracket its rise: eq. (6) for the "
                f"stated tube gives k_eq = {k6:.1f} N m/rad and a rise of {1000 * r6:.1f} ms, "
                f"Table I's {k_sel:g} gives {1000 * v:.1f} ms; the measured {1000 * pub['sel']:g} "
                f"ms lies between (k_eq = {need['sel']:.0f}), so the difference is the paper's "
                "inconsistent link stiffness (rows sel_stiffness_*)")
        else:
            explained = False
            text += (
                f". Cause not found for the SEA: {1000 * pub['sea']:g} ms would need "
                f"{need['sea']:.0f} N m/rad, i.e. a further {1 / (1 / need['sea'] - 1 / k_sea):.0f} "
                f"N m/rad in series with the stated {k_sea:g} N m/rad spring (mount, DIN-bar link, "
                "encoder coupling), which the paper does not give; 10-90 % of tau_ref gives "
                f"{1000 * alt['ref']['sea']:.1f} ms, inside the tolerance, but is not a reading "
                f"of the paper's responses, which settle within {published('exp1_sea_static_error'):g} "
                "% of tau_ref, and makes the SEL "
                f"{1000 * alt['ref']['sel']:.1f} ms; a softer surface ("
                + ", ".join(f"{h:g} N m/rad: {1000 * ws.exp1_rise('sea', surface_stiffness=h):.1f} ms"
                            for h in PROTOCOL["exp1_surfaces"])
                + f") or the link without the sensor support (J_RL: "
                f"{1000 * ws.exp1_rise('sea', link_inertia=T1.J_RL):.1f} ms) leaves it at "
                f"about {1000 * v:.0f} ms")
            # the shared unstated values at the ends of their ranges (joint readings section)
            hi = PROTOCOL["reading_motor_damping"][1]
            d0, dm_hi = ws.exp1_rise("sea", delay_steps=0), ws.exp1_rise("sea", motor_damping=hi)
            text += (f"; no delay ({1000 * d0:.1f} ms) or d_m = {hi:g} N m s/rad, "
                     f"{hi / cal.ASSUMPTIONS['motor_viscous_damping']['value']:g} x the "
                     f"assumed ({1000 * dm_hi:.1f} ms), come inside the tolerance but not to "
                     f"{1000 * pub['sea']:g} ms, and keep the SEL at "
                     f"{1000 * ws.exp1_rise('sel', delay_steps=0):.1f} / "
                     f"{1000 * ws.exp1_rise('sel', motor_damping=hi):.1f} ms (joint readings "
                     "section)")
        return Outcome(value=v, explained=explained, explanation=text,
                       details=dict(e["info"], swapped_stiffness_rise=swapped, readings=alt,
                                    stiffness_needed=need, eq6_stiffness=k6, eq6_rise=r6))
    return compute


def _static(config):
    def compute(ws):
        pub = published(f"exp1_{config}_static_error")
        e = ws.exp1(config)
        ff = ws.exp1(config, feedforward=True)
        P = cal.preset(config).gains.p
        return Outcome(value=100 * e["static_error"], explained=True, explanation=(
            f"with eq. (10) as printed, tau_m = -P (tau_s - tau_ref) - D tau_s', the motor at rest "
            f"balances tau_m = tau_s, so tau_s = P/(P+1) tau_ref: a static error of 1/(P+1) = "
            f"{100 / (P + 1):.0f} % for P = {P:g} (simulated {100 * e['static_error']:.1f} %). The "
            f"paper's {pub} % needs a feedforward of tau_ref (or an integrator) that eq. (10) "
            f"does not show: with tau_m = tau_ref - P(...) our frictionless model gives "
            f"{100 * ff['static_error']:.2f} %; the residual few % would then be friction or "
            "calibration, not modelled here"), details=dict(static=e["static"],
                                                           feedforward_error=ff["static_error"]))
    return compute


for _c in ("sel", "sea"):
    _reg(f"exp1_{_c}_rise_time", "Sec. V-A, Fig. 5", f"{_c.upper()} torque-step rise time",
         cal.STATED["exp1_rise_time"][_c], "s", _rise(_c), tolerance=0.10,
         how="simulated torque step against the stiff surface")
for _c in ("sel", "sea"):
    _reg(f"exp1_{_c}_static_error", "Sec. V-A, Fig. 5", f"{_c.upper()} static torque error",
         cal.STATED["exp1_static_error"][_c], "%", _static(_c), tolerance=0.10,
         how="|tau_ref - tau_s| / tau_ref after settling")


_IMP = cal.CALANCA_SEL        # its impedance control (Sec. V-B): k_des and the inner PD


def _peak_ratio(ws):
    s, a = ws.exp2("sel"), ws.exp2("sea")
    r = s["peak"] / a["peak"]
    return Outcome(value=r, explanation=(
        f"peak tau_e SEL {s['peak']:.2f} N m vs SEA {a['peak']:.2f} N m (ratio {r:.2f}) hitting a "
        f"1.2e5 N m/rad surface under impedance control (k_des {_IMP.impedance_stiffness:g} "
        f"N m/rad, P {_IMP.impedance_inner_gains.p:g}, D {_IMP.impedance_inner_gains.d:g})"),
        details=dict(sel_peak=s["peak"], sea_peak=a["peak"]))


def _disc(config):
    def compute(ws):
        e = ws.exp2(config)
        return Outcome(value=e["discrepancy"], explanation=(
            f"max |tau_s - tau_e| / peak tau_e = {e['discrepancy']:.3f} over the impacts"),
            details=dict(peak=e["peak"]))
    return compute


_reg("exp2_peak_ratio", "Sec. V-B, Fig. 6, Prop. 2", "SEL / SEA peak impact torque", 1.0, "-",
     _peak_ratio, check="less", how="impedance control, sinusoidal q_ref into the surface")
_reg("exp2_sel_tau_match", "Sec. V-B, Fig. 6, Prop. 1", "SEL max |tau_s - tau_e| / peak", 0.1, "-",
     _disc("sel"), check="less", how="same runs (equal by construction of the massless-link model, eq. (1)-(2))")
_reg("exp2_sea_tau_mismatch", "Sec. V-B, Fig. 6, Prop. 1", "SEA max |tau_s - tau_e| / peak", 0.1, "-",
     _disc("sea"), check="greater", how="same runs")


def _ja(config):
    def compute(ws):
        e = ws.exp3(config)
        formula = (T1["J_m"] + T1["J_DT"]) / (T1["P"] + 1) + (T1["J_RLFS"] if config == "sea" else 0)
        return Outcome(value=e["J_a"], explanation=(
            f"least squares tau_p = J_a q'' + b q': J_a = {e['J_a'] * 1e3:.2f}e-3 (b = {e['b']:.3g}); "
            f"pure-inertia fit {e['J_a_pure'] * 1e3:.2f}e-3; (J_m + J_DT)/(P+1)"
            f"{' + J_RLFS' if config == 'sea' else ''} = {formula * 1e3:.2f}e-3"),
            details=dict(J_a=e["J_a"], b=e["b"], J_a_pure=e["J_a_pure"], formula=formula))
    return compute


def _ja_linear(config):
    def compute(ws):
        from analysis.linearization import linearize
        d = build_sel(cal.preset(config), "force", "continuous")
        Y = linearize(d, "perturbation_torque", "link_angle", at={"inputs": {
            "torque_reference": 0.0, "surface_angle":
            cal.ASSUMPTIONS["free_surface_angle"]["value"]}})
        f = np.array([1.0, 2.0, 5.0])
        w = 2 * np.pi * f
        Z = 1.0 / np.array([complex(Y(1j * x)) for x in w])
        ja = -Z.real / w ** 2                   # Z = J_a s^2 + b s + ...: Re Z = -J_a w^2
        formula = (T1["J_m"] + T1["J_DT"]) / (T1["P"] + 1) + (T1["J_RLFS"] if config == "sea" else 0)
        return Outcome(value=float(ja[1]), explanation=(
            "from the linearized zero-force-mode impedance Z = tau_p/q: -Re Z / w^2 at "
            + ", ".join(f"{a:g} Hz = {b * 1e3:.3f}e-3" for a, b in zip(f, ja))
            + f" (formula {formula * 1e3:.2f}e-3)"), details=dict(J_a=list(map(float, ja))))
    return compute


_reg("exp3_sel_inertia_linear", "Sec. III eq. (8), Sec. V-C", "SEL apparent inertia, linearized",
     cal.STATED["exp3_apparent_inertia_model"]["sel"], "kg m^2", _ja_linear("sel"), tolerance=0.05,
     how="-Re Z(j w)/w^2 at 2 Hz, Z = perturbation torque / link angle, continuous loop")
_reg("exp3_sea_inertia_linear", "Sec. III eqs. (8)-(9), Sec. V-C", "SEA apparent inertia, linearized",
     cal.STATED["exp3_apparent_inertia_model"]["sea"], "kg m^2", _ja_linear("sea"), tolerance=0.05,
     how="-Re Z(j w)/w^2 at 2 Hz, Z = perturbation torque / link angle, continuous loop")
_reg("exp3_sel_apparent_inertia", "Sec. V-C, Fig. 7", "SEL apparent inertia (zero-force mode)",
     cal.STATED["exp3_apparent_inertia"]["sel"], "kg m^2", _ja("sel"), tolerance=0.10, how="simulated perturbation, fit of eq. (12)")
_reg("exp3_sea_apparent_inertia", "Sec. V-C, Fig. 7", "SEA apparent inertia (zero-force mode)",
     cal.STATED["exp3_apparent_inertia"]["sea"], "kg m^2", _ja("sea"), tolerance=0.10, how="simulated perturbation, fit of eq. (12)")


def _agreement(ws):
    g = ws.grid()
    ag = g["agreement"]
    v = float(ag["electromagnetic"])
    return Outcome(value=v, explained=True, explanation=(
        f"on P x T x h = {len(PROTOCOL['grid_P'])} x {len(PROTOCOL['grid_T'])} x "
        f"{len(PROTOCOL['grid_h'])} points (T = "
        + ", ".join(f"{1000 * T:.2g}" for T in PROTOCOL["grid_T"]) + " ms, "
        f"one-sample delay, rigid robot), eq. (18) agrees with the exact sampled-data eigenvalues at "
        f"{100 * v:.1f} % of points (printed eq. (17): {100 * ag['forward_euler_paper']:.1f} %, "
        f"Whitney's (14): {100 * ag['whitney']:.1f} %). (18) is the forward-Euler stability region of "
        "(16) (exact for the corrected polynomial; the printed (17) is not dimensionless), not the "
        "sampled loop with delay, whose boundary is P h (N + 1/2) T = d_m rather than (P+1) h T = d_m"),
        details={k: float(x) for k, x in ag.items()})


_reg("appendix_eq18_agreement", "Appendix, eqs. (17)-(18)", "fraction of (P, T, h) where (18) = exact",
     1.0, "-", _agreement, tolerance=0.02, how="analysis.stability.stability_grid")


def _prop3(delay):
    def compute(ws):
        pstar, bound = ws.prop3(delay)
        r = pstar / bound
        others = {n: ws.prop3(n)[0] / bound for n in (0, 1, 2)}
        return Outcome(value=r, explained=True, explanation=(
            f"largest stable P with h = 1e9 (exact sampled loop, {delay}-sample delay) = {pstar:.3f} "
            f"vs d_m/(k T) = {bound:.3f}: ratio {r:.2f} (delays 0, 1, 2: "
            + ", ".join(f"{v:.2f}" for v in others.values())
            + "); the exact bound is about d_m/((N + 1/2) k T): without delay (20) is conservative, "
            "with one or more samples of delay it is not sufficient. The qualitative claim (a bound "
            "independent of h, worst case h -> inf) holds"), details=dict(p_star=pstar, bound=bound))
    return compute


_reg("appendix_prop3_delay1", "Appendix, Prop. 3, eq. (20)",
     "exact max stable P / d_m/(kT), 1-sample delay (Prop. 3 needs >= 1)", 1.0, "-", _prop3(1),
     check="greater", how="bisection on the exact sampled loop, analysis.stability.max_stable_gain")


# --------------------------------------------------------------------------- joint readings
#: The claims the joint readings of Experiment 1 are checked against: the two rise times, and
#: Table I's identified link stiffness (the k_eq a reading uses is its model value).
READING_TARGETS = ("exp1_sel_rise_time", "exp1_sea_rise_time", "sel_stiffness_identified")


@functools.lru_cache(maxsize=None)
def _joint_readings(ws):
    from analysis.calibrate import Target, compare_readings
    targets = [Target(c.id, c.published, tolerance=c.tolerance, check=c.check)
               for c in map(claim, READING_TARGETS)]
    a = cal.ASSUMPTIONS
    doc = dict(k_eq=float(T1["k_eq"]), k=float(T1["k_sea"]),
               d_m=float(a["motor_viscous_damping"]["value"]), delay=int(a["delay_steps"]["value"]))
    need = {c: ws.exp1_stiffness_for(c, published(f"exp1_{c}_rise_time")) for c in ("sel", "sea")}
    k6 = float(CALANCA_SEL_TUBE.equivalent_torsional_stiffness)
    lo_dm, hi_dm = PROTOCOL["reading_motor_damping"]
    changes = {
        "documented set": {},
        f"k_eq of eq. (6) for the stated tube ({k6:.1f})": dict(k_eq=k6),
        f"k_eq the SEL's {1000 * published('exp1_sel_rise_time'):g} ms needs ({need['sel']:.1f})":
            dict(k_eq=need["sel"]),
        f"k the SEA's {1000 * published('exp1_sea_rise_time'):g} ms needs ({need['sea']:.1f})":
            dict(k=need["sea"]),
        "both stiffnesses the rises need": dict(k_eq=need["sel"], k=need["sea"]),
    }
    changes.update({f"{n} samples of delay": dict(delay=n) for n in PROTOCOL["exp1_delays"]})
    changes.update({f"d_m = {x:g} N m s/rad": dict(d_m=x) for x in (lo_dm, hi_dm)})
    readings = {name: dict(doc, **c) for name, c in changes.items()}

    def evaluate(v):
        kw = dict(delay_steps=v["delay"], motor_damping=v["d_m"])
        return {"exp1_sel_rise_time": ws.exp1_rise("sel", v["k_eq"], **kw),
                "exp1_sea_rise_time": ws.exp1_rise("sea", v["k"], **kw),
                "sel_stiffness_identified": v["k_eq"]}
    rows = compare_readings(evaluate, targets, readings)
    return dict(targets=targets, rows=rows, documented=doc, stiffness_needed=need,
                eq6_stiffness=k6)


def joint_readings(ws) -> dict:
    """The values Experiment 1's rise times depend on, read jointly: the series stiffnesses
    (Table I's k_eq against eq. (6)'s for the stated tube, and the k_eq and k each published rise
    needs, :meth:`Workspace.exp1_stiffness_for`), the assumed delay and motor damping d_m
    (``diagrams.cases.calanca_sel.ASSUMPTIONS``), against :data:`READING_TARGETS`
    (:func:`analysis.calibrate.compare_readings`). Returns ``targets``, ``rows`` (one
    ReadingResult per reading, its ``values`` k_eq, k, d_m, delay), ``documented`` and
    ``stiffness_needed``. The main verdicts stay on the documented set."""
    return _joint_readings(ws)


def _readings_section(ws):
    d = joint_readings(ws)
    ts, rows, need = d["targets"], d["rows"], d["stiffness_needed"]
    sel_t, sea_t, k_t = ts
    head = ("| reading | k_eq [N m/rad] | k [N m/rad] | d_m [N m s/rad] | delay | "
            f"SEL rise [ms] ({1000 * sel_t.published:g}) | SEA rise [ms] ({1000 * sea_t.published:g}) | "
            f"k_eq against Table I's {k_t.published:g} | reproduced |")
    tab = [head, "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        v, o, ok = r.values, r.outputs, r.within
        tab.append(f"| {r.name} | {v['k_eq']:.1f} | {v['k']:.1f} | {v['d_m']:g} | {v['delay']} | "
                   f"{1000 * o[sel_t.id]:.1f}{' ok' if ok[sel_t.id] else ''} | "
                   f"{1000 * o[sea_t.id]:.1f}{' ok' if ok[sea_t.id] else ''} | "
                   f"{o[k_t.id] / k_t.published:.2f}{' ok' if ok[k_t.id] else ''} | "
                   f"{r.n_within}/{len(ts)} |")
    best = max(rows, key=lambda r: (r.n_within, -r.rms))
    shared = [r for r in rows if r.values["k_eq"] == d["documented"]["k_eq"]
              and r.values["k"] == d["documented"]["k"]]
    sel_range = [1000 * r.outputs[sel_t.id] for r in shared]
    sea_range = [1000 * r.outputs[sea_t.id] for r in shared]
    all_ok = [r.name for r in rows if r.n_within == len(ts)]
    faster = all(r.outputs[sel_t.id] < r.outputs[sea_t.id] for r in shared)

    def shared_hits(t):
        hits = [f"{r.name} ({1000 * r.outputs[t.id]:.1f} ms)" for r in shared if r.within[t.id]]
        return ", ".join(hits) if hits else "none"
    text = (
        "Experiment 1's rise times depend on the series stiffness of each set-up (the paper "
        f"states the SEL's twice: Table I's identified k_eq = {k_t.published:g} N m/rad and eq. "
        f"(6) for the stated tube, {d['eq6_stiffness']:.1f}) and on values it leaves out: the "
        "delay and the motor damping d_m (assumed, `diagrams.cases.calanca_sel.ASSUMPTIONS`). Read "
        "jointly "
        "(`analysis.calibrate.compare_readings`): the values the SEL and SEA share (the delay, "
        f"d_m over {PROTOCOL['reading_motor_damping'][0]:g}-{PROTOCOL['reading_motor_damping'][1]:g}"
        f" N m s/rad) move both rises together, SEL {min(sel_range):.1f}-{max(sel_range):.1f} ms "
        f"and SEA {min(sea_range):.1f}-{max(sea_range):.1f} ms"
        + (", and keep the SEL the faster" if faster else "") + "; inside the tolerance they "
        f"bring the SEL's rise with {shared_hits(sel_t)} and the SEA's with "
        f"{shared_hits(sea_t)}"
        + ("" if any(r.within[sel_t.id] and r.within[sea_t.id] for r in shared)
           else ", never both") + ". Each rise alone is reproduced by its own series stiffness, "
        f"the SEL's {1000 * sel_t.published:g} ms by k_eq = {need['sel']:.1f} and the SEA's "
        f"{1000 * sea_t.published:g} ms by k = {need['sea']:.1f} N m/rad (Table I: "
        f"{d['documented']['k']:g}, i.e. a further "
        f"{1 / (1 / need['sea'] - 1 / d['documented']['k']):.0f} N m/rad in series that the "
        "paper does not give). The claims pull against each other on k_eq: the SEL's rise "
        f"needs {need['sel']:.1f}, {need['sel'] / k_t.published:.2f} x Table I's identified "
        f"{k_t.published:g} (which the stiffness rows read, 'in the range of 100'), and "
        f"{need['sel'] / d['eq6_stiffness']:.2f} x eq. (6)'s {d['eq6_stiffness']:.1f} for the "
        "stated tube: no k_eq gives the rise and the identified stiffness together. "
        + (f"The reading(s) {', '.join(all_ok)} reproduce all {len(ts)}." if all_ok else
           f"No reading reproduces all {len(ts)}; the one closest, '{best.name}', reproduces "
           f"{best.n_within} (log-ratio RMS {best.rms:.3f}, documented set {rows[0].rms:.3f}).")
        + " The static errors (rows exp1_*_static_error) depend on none of these values: eq. "
        "(10)'s static balance gives 1/(P + 1) for any stiffness, delay or d_m; they need the "
        "feedforward reading of eq. (10) that their rows show. The main verdicts stay on the "
        "documented set.")
    return ("### Joint readings of the unstated values (Experiment 1)\n\n" + text + "\n\n"
            + "\n".join(tab))


# --------------------------------------------------------------------------- figures
def write_figures_and_tables(ws, out_dir):
    figs = write_figures(ws, out_dir)
    return dict(intro=("Experiment protocols (the paper gives them qualitatively) are in "
                       "`diagrams.cases.calanca_sel.PROTOCOL`; model assumptions in "
                       "`diagrams.cases.calanca_sel.ASSUMPTIONS`."),
                sections=["#### Figures\n\n" + "\n".join(f"![{n}]({n})" for n in figs),
                          _readings_section(ws), assumptions_section(cal)],
                json=dict(figures=list(figs)))
