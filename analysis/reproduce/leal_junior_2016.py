"""Claims of Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and
Comparison" (2016, DOI 10.5772/63573), and how we compute each.

Set-ups (keys of :data:`SETUPS`):

``esea_s2`` / ``hsea_s3``
    Sections 2.3 and 3.3: Tables 1 and 3 with the load interface. The ESEA runs the Table 2
    gains. The HSEA runs the gains of the paper's own tuning method (Sec. 2.3, same
    specification) on the Table 3 plant: with the Table 4 gains its loop is unstable for every
    valve flow gain that gives more than ~10 Hz (:func:`hsea_flow_gain_inference`, which infers
    the flow gain from the Sec. 3.3 claims with the Table 4 gains and shows that none fits).
``esea_s4`` / ``hsea_s4``
    Section 4: spring 3.336e3 kN/m in both, load stiffness and damping left out (output locked,
    Fig. 23; the impedance variant imposes the load motion, Fig. 24). Section 4 gives no gains:
    the paper's own tuning method (same specifications) is applied to the Section 4 plant, and
    the Table 2/4 gains are kept only when it has no admissible solution (the report says which).

Frequency-domain rows use the continuous diagrams linearized at the centred equilibrium
(``analysis.linearize`` on the AutoDiffXd conversion of the diagrams that are simulated). Step rows
simulate the *sampled* nonlinear diagram (10 kHz ZOH, discretized PID, voltage or valve-command
saturation) with a 1 N step. Definitions:

* bandwidth: the -3 dB frequency of ``|F/F_ref|`` re its DC gain; phase: the lag there;
* resonance: the highest-frequency peak of ``|F/F_ref|`` with >= 1 dB prominence between 1 Hz and
  10 kHz, or, without one, the natural frequency of the least-damped closed-loop pole pair if its
  damping ratio is below 0.3 (``nan``: no resonance);
* overshoot and 2 % settling time: python-control's ``step_info`` definitions;
* an unstable closed loop has no bandwidth, phase, resonance or step metrics (``nan``).
"""

from __future__ import annotations

import copy
import dataclasses
import functools

import control
import numpy as np

from analysis.frequency import (bandwidth, frequency_response, margins, minimal_poles,
                                output_impedance, phase_at, resonances)
from analysis.linearize import linearize
from analysis.metrics import dynamic_range, min_resolvable_force, power_density
from analysis.reproduce.registry import Claim, Outcome, claim, published, register
from simulation.simulator import SimulationError, simulate
from analysis.time_response import step_metrics
from diagrams import esea as esea_mod
from diagrams import hsea as hsea_mod
from drake_actuators.control.pid import PidGains, pid_transfer_function
from drake_actuators.control.tuning import tune_pid_pole_placement_phase_margin
from drake_actuators.electrical.dc_motor import DCMotor
from drake_actuators.mechanical.mass import MassParams
from drake_actuators.mechanical.spring_damper import SpringDamperParams
from drake_actuators.mechanical.transmission import RotaryToLinearParams

PAPER = "leal_junior_2016"

#: key -> (diagram kind, parameters with the published gains, retune with the paper's method?)
SETUPS = {
    "esea_s2": ("esea", esea_mod.LEAL_JUNIOR_2016_ESEA, False),
    "hsea_s3": ("hsea", hsea_mod.LEAL_JUNIOR_2016_HSEA, True),
    "esea_s4": ("esea", esea_mod.LEAL_JUNIOR_2016_ESEA_SEC4, True),
    "hsea_s4": ("hsea", hsea_mod.LEAL_JUNIOR_2016_HSEA_SEC4, True),
}

#: Integration scheme of the sampled 1 N step (Figs. 16, 20, 26), per actuator, at simulate()'s
#: accuracy 1e-6. The HSEA's error control is held by its 10 kHz servo-valve lag and ~900 Hz oil
#: column, re-excited at every 10 kHz controller sample: runge_kutta3 needs 62,710 (Sec. 3) and
#: 200,732 (Sec. 4) steps, runge_kutta5 8,077 and 11,089 at the same accuracy (3.4x and 12x less
#: CPU; overshoot, rise and settling agree to 3e-8 relative, settling and rise identical at the
#: 20 us log). The ESEA's steps are set by max_step (1e-4 s), not by accuracy: runge_kutta5's
#: 7 evaluations per step would cost it 2x, so it keeps runge_kutta3.
STEP_INTEGRATOR = {"esea": "runge_kutta3", "hsea": "runge_kutta5"}

#: Stated design data used by the Section 4.2.4-4.2.5 rows (not model outputs).
STATED = dict(
    esea_max_force=450.0,         # N, "450 N maximum load capacity" (2.1.4)
    esea_continuous_speed=0.134,  # m/s, "13.4 cm/s continuous speed" (2.1.4)
    esea_mass=3.7,                # kg (2.1.4)
    hsea_speed=0.5,               # m/s, maximum speed (3.1.1, 4.2.4)
    hsea_mass=1.5,                # kg, estimated weight (3.1.2)
    min_force=3.0,                # N, minimum resolvable force (4.2.5)
    hsea_max_force=4.9e3,         # N, "The output force of the HSEA is 4.9kN" (4.2.4)
)

#: Tuning specification of Sections 2.3 and 3.3: 10 % overshoot, 0.02 s settling, 60 deg.
TUNING_SPEC = dict(overshoot=10.0, settling_time=0.02, phase_margin_deg=60.0)

#: Valve flow-gain factors tried for the HSEA (K_vp is missing from Table 3).
KQ_FACTORS = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)

#: Settling times [s] tried, in order, when the specification's 0.02 s has no admissible
#: solution on a set-up's plant (the overshoot and the phase margin are kept).
SETTLING_FALLBACK = tuple(np.round(0.02 * 1.1 ** np.arange(1, 25), 5))


def _build(kind, params, **kw):
    return (esea_mod.build_esea if kind == "esea" else hsea_mod.build_hsea)(params, **kw)


def drop_pressure_sum_mode(sys):
    """The HSEA linearization without its neutral mean-pressure mode, in balanced coordinates.

    At the centred point of a zero-lapped valve the sum p_a + p_b of the chamber pressures is
    neither driven (the valve's Q_a + Q_b, the piston's displacement flows and the leakage
    cancel) nor seen (the force is A (p_a - p_b)): an exact eigenvalue at 0 that says nothing
    about the loop, but makes DC gains 0/0 and the tuning's stability check read a marginal pole.
    The state is changed to (p_a - p_b)/sqrt 2, (p_a + p_b)/sqrt 2, the decoupling checked and
    the sum dropped; the rest is balanced by a diagonal similarity
    (``scipy.linalg.matrix_balance``): pressures in Pa next to positions in m make the matrix
    span 14 decades, which ruins matrix exponentials (step responses). The input-output map is
    unchanged. A system without the two cylinder states is returned as it is.
    """
    import scipy.linalg
    labels = list(getattr(sys, "state_labels", []) or [])
    if "cylinder[0]" not in labels or "cylinder[1]" not in labels:
        return sys
    ia, ib = labels.index("cylinder[0]"), labels.index("cylinder[1]")
    n = sys.nstates
    others = [i for i in range(n) if i not in (ia, ib)]
    T = np.zeros((n, n))
    for row, i in enumerate(others):
        T[row, i] = 1.0
    T[n - 2, ia], T[n - 2, ib] = 1 / np.sqrt(2), -1 / np.sqrt(2)
    T[n - 1, ia], T[n - 1, ib] = 1 / np.sqrt(2), 1 / np.sqrt(2)
    A, B, C = T @ np.asarray(sys.A) @ T.T, T @ np.asarray(sys.B), np.asarray(sys.C) @ T.T
    scale = np.max(np.abs(A))
    if not (np.max(np.abs(A[:, -1])) <= 1e-12 * scale and np.max(np.abs(A[-1, :])) <= 1e-12 * scale
            and np.max(np.abs(B[-1])) == 0 and np.max(np.abs(C[:, -1])) == 0):
        return sys      # not at the centred point: the sum mode is coupled, keep everything
    A, B, C = A[:-1, :-1], B[:-1], C[:, :-1]
    Ab, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return control.ss(Ab, B / s[:, None], C * s[None, :], np.asarray(sys.D))


def _lin(kind, params, input, output, **kw):
    """linearize() of the built diagram; the HSEA's without its neutral mode."""
    at = kw.pop("at", None)
    G = linearize(_build(kind, params, **kw), input, output, **({"at": at} if at else {}))
    return drop_pressure_sum_mode(G) if kind == "hsea" else G


def _fmt(x, digits=3):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _stable_poles(T):
    """Poles of the minimal realization (drops uncontrollable/unobservable neutral modes such as
    the mean chamber pressure of a zero-lapped valve); see ``analysis.frequency.minimal_poles``."""
    return minimal_poles(T)


def loop_metrics(T, step: str = "simulate") -> dict:
    """Stability, bandwidth, phase lag at the bandwidth, resonance and linear step metrics.

    ``step="modal"`` computes the linear step from the eigendecomposition (exact for distinct
    poles, fast: used by the many evaluations of :func:`hsea_flow_gain_inference`); the default
    simulates it with python-control."""
    nan = float("nan")
    poles = _stable_poles(T)
    stable = bool(poles.size == 0 or np.all(poles.real < 0))
    out = dict(stable=stable, max_real_pole=float(poles.real.max()) if poles.size else nan,
               bandwidth_hz=nan, phase_lag_deg=nan, resonance_hz=nan,
               linear_overshoot=nan, linear_settling=nan)
    osc = poles[poles.imag > 0]
    if osc.size:
        k = int(np.argmin(-osc.real / np.abs(osc)))
        out["least_damped_hz"] = float(abs(osc[k]) / (2 * np.pi))
        out["least_damped_zeta"] = float(-osc[k].real / abs(osc[k]))
    if not stable:
        return out
    try:
        bw = bandwidth(T, f_min=0.01, f_max=2e4, n=4000)
        out.update(bandwidth_hz=bw, phase_lag_deg=float(-phase_at(T, bw, f_start=1e-3)))
    except ValueError:
        pass
    peaks = resonances(T, 1.0, 1e4, min_prominence_db=1.0)
    out["peaks"] = [(float(f), float(d)) for f, d in peaks]
    if peaks:
        out["resonance_hz"] = float(peaks[-1][0])
    elif out.get("least_damped_zeta", 1.0) < 0.3:
        out["resonance_hz"] = out["least_damped_hz"]
    try:
        t, y = _linear_step(T, poles, modal=(step == "modal"))
        # the final value is the loop's DC gain, not the last sample (0.1 % short after 7
        # time constants)
        si = step_metrics(t, y, final_value=float(np.real(control.dcgain(T))))
        out.update(linear_overshoot=si["Overshoot"], linear_settling=si["SettlingTime"],
                   linear_step_window_s=float(t[-1]))
    except Exception:
        pass
    return out


#: Time constants of the slowest pole the linear step is simulated for (7: within 0.1 % of
#: the final value, well inside the 2 % settling band), and the longest window [s].
STEP_WINDOW_TIME_CONSTANTS, STEP_WINDOW_MAX = 7.0, 1e5


def _modal_step(T, t):
    """Unit step of the stable SISO ``T`` at the times ``t``: with A = V diag(l) V^-1,
    y(t) = D + C V diag((exp(l t) - 1) / l) V^-1 B (a pole at l = 0 contributes t)."""
    ss = control.ss(T)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ss.A, ss.B, ss.C, ss.D))
    lam, V = np.linalg.eig(A)
    b = np.linalg.solve(V, B[:, 0])
    c = C[0] @ V
    t = np.asarray(t, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(np.abs(lam)[:, None] > 0, np.expm1(np.outer(lam, t)) / lam[:, None],
                       t[None, :])
    return np.real((c * b) @ phi) + D[0, 0]


def _linear_step(T, poles, modal=False):
    """The unit step of the stable loop ``T`` over a window sized from its dynamics: at least
    0.5 s (the loops' fast part, sampled at 10 us), and 7 time constants of its slowest pole. A
    fixed 0.5 s window called a response tens of seconds long settled (0 % overshoot, 0.49 s)."""
    sigma = -poles.real[poles.real < 0]
    slow = float(np.min(sigma)) if sigma.size else np.inf
    t_end = min(max(0.5, STEP_WINDOW_TIME_CONSTANTS / slow), STEP_WINDOW_MAX)
    if modal:
        t = np.linspace(0, 0.5, 50001)
        if t_end > 0.5:
            c = np.linspace(0, t_end, 100001)
            t = np.concatenate([t, c[c > 0.5]])
        return t, _modal_step(T, t)
    fine = control.step_response(T, T=np.linspace(0, 0.5, 50001))
    t, y = fine.time, np.squeeze(fine.outputs)
    if t_end > 0.5:
        coarse = control.step_response(T, T=np.linspace(0, t_end, 100001))
        keep = coarse.time > 0.5
        t = np.concatenate([t, coarse.time[keep]])
        y = np.concatenate([y, np.squeeze(coarse.outputs)[keep]])
    return t, y


def _first_admissible(result):
    """Lowest-crossover candidate with kp, kd > 0 and ki >= 0 that is stable with the margin."""
    cands = [c for c in result.candidates if c.valid and c.kp > 0 and c.kd > 0 and c.ki >= 0]
    return min(cands, key=lambda c: c.crossover_frequency) if cands else None


class Workspace:
    """Caches the linearizations and simulations the rows share; holds the output folder."""

    def __init__(self, out_dir=None, full=False):
        self.out_dir = out_dir
        self.full = full

    @functools.lru_cache(maxsize=None)
    def plant(self, key):
        kind, p, _ = SETUPS[key]
        return _lin(kind, p, "voltage", "force", controller="open_loop")

    @functools.lru_cache(maxsize=None)
    def tuning(self, key, settling_time=TUNING_SPEC["settling_time"]):
        """Our pole-placement/phase-margin tuning on this set-up's plant (result or message)."""
        spec = dict(TUNING_SPEC, settling_time=settling_time)
        try:
            return tune_pid_pole_placement_phase_margin(self.plant(key), **spec), ""
        except ValueError as e:
            return None, str(e)

    @functools.lru_cache(maxsize=None)
    def admissible_tuning(self, key):
        """(candidate, settling time used): the specification's, else the first of
        :data:`SETTLING_FALLBACK` with an admissible solution; (None, None) without one."""
        for ts in (TUNING_SPEC["settling_time"],) + SETTLING_FALLBACK:
            r, _ = self.tuning(key, ts)
            c = _first_admissible(r) if r is not None else None
            if c is not None:
                return c, ts
        return None, None

    @functools.lru_cache(maxsize=None)
    def setup(self, key):
        """(kind, params, gains source) with the gains actually used for ``key``."""
        kind, p, retune = SETUPS[key]
        table = "Table 2" if kind == "esea" else "Table 4"
        if not retune:
            return kind, p, table
        c, ts = self.admissible_tuning(key)
        if c is None:
            return kind, p, f"{table} (the paper's method has no admissible solution here)"
        g = PidGains(c.kp, c.ki, c.kd, p.gains.derivative_filter_frequency)
        relaxed = ("" if ts == TUNING_SPEC["settling_time"] else
                   f"; the specified {TUNING_SPEC['settling_time']:g} s settling has no admissible "
                   f"solution on this plant, the first that has is {ts:g} s")
        return kind, p.replace(gains=g), (f"retuned by the paper's method (kp {c.kp:.4g}, ki "
                                          f"{c.ki:.4g}, kd {c.kd:.4g}, crossover "
                                          f"{c.crossover_frequency / (2 * np.pi):.1f} Hz{relaxed})")

    @functools.lru_cache(maxsize=None)
    def closed_loop(self, key):
        kind, p, _ = self.setup(key)
        return _lin(kind, p, "force_reference", "force")

    @functools.lru_cache(maxsize=None)
    def metrics(self, key):
        kind, p, _ = self.setup(key)
        hit = self._loop_metrics_cache().get(self._variant_key(kind, p))
        if hit is not None:
            return hit
        m = loop_metrics(self.closed_loop(key))
        self._remember(kind, p, m)
        return m

    @functools.lru_cache(maxsize=None)
    def step(self, key, t_final=0.15):
        """1 N step on the sampled nonlinear diagram: (metrics dict or None, result, message)."""
        kind, p, _ = self.setup(key)
        m = self.metrics(key)
        if not m["stable"]:
            # Unstable in the small, the loop runs into the voltage/valve saturation and chatters
            # there (a stiff limit cycle): not simulated.
            return None, None, (f"not simulated: the linearized closed loop is unstable (largest "
                                f"pole real part {m['max_real_pole']:.3g} 1/s)")
        d = _build(kind, p, controller="sampled")
        try:
            res = simulate(d, t_final, inputs={"force_reference": 1.0}, log=["force"],
                           log_period=2e-5, max_step=1e-4, divergence_limit=1e9, compiled=True,
                           integrator=STEP_INTEGRATOR[kind])
        except SimulationError as e:
            return None, None, str(e).splitlines()[0]
        return step_metrics(res.time, res["force"], final_value=1.0), res, ""

    @functools.lru_cache(maxsize=None)
    def impedance(self, key):
        kind, p, _ = self.setup(key)
        G = _lin(kind, p, "load_velocity", "force", load_mode="imposed",
                 at={"inputs": {"force_reference": 0.0, "load_velocity": 0.0}})
        return output_impedance(G, motion="position", force_sign=-1.0)

    def variant_metrics(self, kind, params):
        """:func:`loop_metrics` of the closed loop of ``params`` (a fresh copy). A variant whose
        parameters equal a set-up's (the alternatives tables' "as interpreted" rows are the
        Sec. 2 and Sec. 3 set-ups) is the same linearization and the same metrics: computed
        once per workspace."""
        k = self._variant_key(kind, params)
        m = self._loop_metrics_cache().get(k)
        if m is None:
            m = loop_metrics(_lin(kind, params, "force_reference", "force"))
            self._remember(kind, params, m)
        return copy.deepcopy(m)

    def _loop_metrics_cache(self):
        return self.__dict__.setdefault("_loop_metrics", {})

    @staticmethod
    def _variant_key(kind, params):
        try:
            hash(params)
        except TypeError:
            return None
        return kind, params

    def _remember(self, kind, params, m):
        k = self._variant_key(kind, params)
        if k is not None:
            self._loop_metrics_cache()[k] = m

    @functools.lru_cache(maxsize=None)
    def hsea_kq_scan(self, key):
        """Closed-loop metrics of the HSEA set-up ``key`` for each factor in KQ_FACTORS."""
        kind, p, _ = self.setup(key)
        kq = hsea_mod.ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
        return [(f, self.variant_metrics("hsea", p.replace(valve=hsea_mod.hsea_valve_params(kq * f))))
                for f in KQ_FACTORS]

    @functools.lru_cache(maxsize=None)
    def hsea_diagnosis(self, key):
        """Why the HSEA loop with the published gains fails, in numbers."""
        kind, p, source = self.setup(key)
        L = control.series(pid_transfer_function(p.gains), self.plant(key))
        T = self.closed_loop(key)
        cl = _stable_poles(T)
        bad = cl[(cl.real > 0) & (cl.imag >= 0)]
        ol = _stable_poles(self.plant(key))
        osc = ol[ol.imag > 0]
        modes = []
        for z in osc:
            wn, zeta = abs(z), -z.real / abs(z)
            if zeta < 0.05:
                modes.append((wn / (2 * np.pi), zeta, float(abs(L(1j * wn)))))
        scan = self.hsea_kq_scan(key)
        stable = [(f, m) for f, m in scan if m["stable"]]
        pi = p.replace(gains=dataclasses.replace(p.gains, kd=0.0))
        pi_stable = self.variant_metrics("hsea", pi)["stable"]

        def bw_text(m):
            return _fmt(m["bandwidth_hz"]) + " Hz" if np.isfinite(m["bandwidth_hz"]) else "< 0.01 Hz"
        text = (f"gains: {source}. The closed loop has unstable poles at "
                + ", ".join(f"{abs(z) / (2 * np.pi):.4g} Hz (Re {z.real:.3g} 1/s)" for z in bad)
                + ". The plant's lightly damped modes and the open-loop gain |C G| there: "
                + ", ".join(f"{f:.4g} Hz (zeta {zt:.2g}, |CG| {lg:.3g})" for f, zt, lg in modes)
                + ". |C G| is far above 1 at these barely damped modes (without the derivative "
                f"term the loop is {'stable' if pi_stable else 'still unstable'}), and the loop is "
                "stable only for the valve flow gains "
                + (", ".join(f"x{f:g} (bandwidth {bw_text(m)})" for f, m in stable) or "none")
                + f" of the {len(scan)} tried (x{KQ_FACTORS[-1]:g} to x{KQ_FACTORS[0]:g} of the "
                "valve sized for 0.5 m/s): no valve gain reconciles the Table 3 plant with the "
                "published gains and bandwidth (Table 3 omits the pilot gain K_vp)")
        return text, dict(unstable_poles_hz=[abs(z) / (2 * np.pi) for z in bad],
                          lightly_damped_modes=modes, stable_kq_factors=[f for f, _ in stable])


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
    """The ambiguous Table 1 values and how each moves the Section 2 results."""
    base = esea_mod.LEAL_JUNIOR_2016_ESEA
    rows = [("as interpreted (n = 1, K = 3.27e4 N/m, Table 2 gains)", base),
            ("gear ratio n = 0.001 literally", base.replace(
                transmission=RotaryToLinearParams(gear_ratio=0.001, lead=0.003))),
            ("spring K = K_H = 3.336e6 N/m", base.replace(
                spring=SpringDamperParams(stiffness=3.336e6, damping=0.8))),
            ("ideal derivative (filter at 1 MHz)", base.replace(
                gains=dataclasses.replace(base.gains, derivative_filter_frequency=1e6))),
            ("gains per kN: Kp, Ki, Kd / 1000", base.replace(
                gains=PidGains(base.gains.kp / 1e3, base.gains.ki / 1e3, base.gains.kd / 1e3,
                               base.gains.derivative_filter_frequency))),
            ("Section 4 spring, output locked, Table 2 gains (not retuned)",
             esea_mod.LEAL_JUNIOR_2016_ESEA_SEC4)]
    return [(name, ws.variant_metrics("esea", p)) for name, p in rows]


@_memo
def hsea_alternatives(ws):
    """The missing/ambiguous Table 3 values and how each moves the Section 3 results (each
    with the Sec. 3 set-up's gains, i.e. the paper's method on the documented plant)."""
    base = ws.setup("hsea_s3")[1]
    rows = [("as interpreted (K_Q = 2.455e-5 m^3/s/V, C_l = 2e-12, K_L = 3.3e9), retuned", base),
            ("leakage C_l = 2e-9 m^3/(s Pa) (per kPa)", base.replace(
                cylinder=hsea_mod.hsea_cylinder_params(2e-9))),
            ("load stiffness K_L = 3.3e6 N/m (Sec. 4.2.2 text)", base.replace(
                arm=MassParams(mass=1.5, ground_stiffness=3.3e6, ground_damping=8.08))),
            ("derivative filter at 1 kHz", base.replace(
                gains=dataclasses.replace(base.gains, derivative_filter_frequency=1e3))),
            ("PI only (Kd = 0)", base.replace(gains=dataclasses.replace(base.gains, kd=0.0))),
            ("Table 4 gains (not retuned)", hsea_mod.LEAL_JUNIOR_2016_HSEA)]
    return [(name, ws.variant_metrics("hsea", p)) for name, p in rows]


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
    model over the stable K_Q)), ``fit`` (analysis.calibrate.FitResult over the stable range),
    ``kq_for_gain`` (the K_Q at which the paper's method on our plant returns each published
    gain) and ``text``.
    """
    import scipy.linalg
    from analysis.calibrate import fit, value_needed
    G = ws.plant("hsea_s3")
    kq0 = hsea_mod.ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
    C = pid_transfer_function(hsea_mod.LEAL_JUNIOR_2016_HSEA_GAINS)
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
    c = _first_admissible(r) if r is not None else None
    table = hsea_mod.LEAL_JUNIOR_2016_HSEA_GAINS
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


def _kq_table(inf):
    lines = ["#### The valve flow gain the Sec. 3.3 claims need with the Table 4 gains "
             "(`hsea_flow_gain_inference`)", "",
             inf["text"], "",
             "| K_Q [m^3/s/V] | x rated | Bandwidth [Hz] | Lag at bandwidth [deg] | Largest peak "
             "[Hz] | Overshoot (linear) [%] | Settling (linear) [s] |",
             "|---|---|---|---|---|---|---|"]
    for kq, m in inf["grid"]:
        lines.append(f"| {kq:.3g} | {kq / inf['kq_doc']:.2g} | {_fmt(m['bandwidth_hz'])} | "
                     f"{_fmt(m['phase_lag_deg'])} | {_fmt(m['peak_hz'])} | "
                     f"{_fmt(m['linear_overshoot'])} | {_fmt(m['linear_settling'], 2)} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- ESEA inverse problems
#: The Table 1 entries the ESEA inverse problems vary (keys of :func:`_esea_values`); "np" is the
#: transmission ratio n p / 2 pi (at p1 the spring K acts almost only through K n p, like n p).
ESEA_ENTRIES = ("La", "Ra", "Kb", "Kt", "J_T", "np", "K_L")
_ENTRY_LABEL = dict(La="L_a", Ra="R_a", Kb="K_b", Kt="K_T", J_T="J_T", np="n p", K_L="K_L")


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
    p = SETUPS["esea_s2"][1]
    t2 = esea_mod.LEAL_JUNIOR_2016_ESEA_GAINS
    spec = TUNING_SPEC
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
            y = _modal_step(Tx, t_step)
            si = step_metrics(t_step, y, final_value=float(np.real(control.dcgain(Tx))))
            pairs.append(dict(factors=fac, pm=m2["phase_margin_deg"],
                              fc_hz=m2["gain_crossover_hz"], overshoot=si["Overshoot"],
                              settling=si["SettlingTime"]))
    best_pair = min(pairs, key=lambda q: abs(q["pm"] - spec["phase_margin_deg"])) if pairs else None

    def fac_text(fac):
        return " and ".join(f"{_ENTRY_LABEL[k]} x{v:.3g}" for k, v in fac.items())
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
        + "; ".join(f"{_ENTRY_LABEL[k]} x{v['factor']:.3g}"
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
    p = SETUPS["esea_s2"][1]
    t2 = esea_mod.LEAL_JUNIOR_2016_ESEA_GAINS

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
        y = _modal_step(T, t_os)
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
            parts.append(f"{_ENTRY_LABEL[e]}: no value gives 8 %")
            continue
        parts.append(f"{_ENTRY_LABEL[e]} = {v[e] * d['factor']:.3g} (x{d['factor']:.3g}): "
                     f"settling {d['settling']:.3g} s, crossover {d['fc_hz']:.3g} Hz, -3 dB "
                     f"{_fmt(d['bandwidth_hz'])} Hz, resonance {_fmt(d['resonance_hz'])} Hz")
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
    p = SETUPS["esea_s4"][1]
    v = _esea_values(p)
    m_ref = v["J_T"] / v["np"] ** 2                       # J_T reflected to the nut [kg]
    f_mode = float(np.sqrt(v["K"] / m_ref) / (2 * np.pi))
    c_emf = v["Kt"] * v["Kb"] / v["Ra"] / v["np"] ** 2   # back-EMF damping at the nut [N s/m]
    zeta = float((c_emf + v["C_T"] / v["np"] ** 2 + v["C"]) / (2 * np.sqrt(v["K"] * m_ref)))
    ol = np.sort(np.asarray(minimal_poles(ws.plant("esea_s4"))).real)
    m_max = float(v["K"] / (2 * np.pi * 100.0) ** 2)
    arm = esea_mod.LEAL_JUNIOR_2016_ESEA.arm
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


# --------------------------------------------------------------------------- row computations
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
                    f"{_fmt(value)} Hz (overdamped). " + expl)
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
        return (f"gains: {source}. Our -3 dB frequency of |F/F_ref| is {_fmt(value)} Hz; the open-loop "
                f"gain crossover is {_fmt(wc)} Hz" + (
                    f", within 10 % of the paper's {paper_bw:g} Hz: the paper's 'frequency band' is the "
                    "crossover the tuning places, not the closed loop's -3 dB point (|F/F_ref| stays "
                    "near 0 dB well past the crossover when the phase margin is 60 deg)" if close else
                    f", also not the paper's {paper_bw:g} Hz" + extra)), close
    if field == "phase_lag_deg":
        lag_paper_f = float(-phase_at(ws.closed_loop(key), paper_bw, f_start=1e-3))
        mg = margins(control.series(pid_transfer_function(p.gains), ws.plant(key)))
        lag_open = 180.0 - mg["phase_margin_deg"]
        text = (f"gains: {source}. Lag {_fmt(value)} deg at our {_fmt(m['bandwidth_hz'])} Hz "
                f"bandwidth, {_fmt(lag_paper_f)} deg at the paper's {paper_bw:g} Hz")
        if key != "esea_s2":
            return text, False
        # the reading that explains the bandwidth row: Fig. 15's "frequency band" is the
        # crossover of the loop C G, and its phase there is the loop's
        explained = abs(wc - paper_bw) <= 0.1 * paper_bw and lag_open > 90.0
        return (text + f". Read as the bandwidth row reads Fig. 15 (its 40 Hz 'frequency band' is "
                f"the crossover of the loop C G, {_fmt(wc)} Hz), the phase 'greater than 90 deg at "
                f"40 Hz' is the loop's: C G lags {lag_open:.1f} deg at its {_fmt(wc)} Hz crossover "
                f"(phase margin {mg['phase_margin_deg']:.1f} deg; the method's 60 deg margin means "
                "a 120 deg lag at the crossover by construction), greater than 90 deg as published"
                ), explained
    text = (f"gains: {source}. |F/F_ref| peaks (>= 1 dB): "
            f"{', '.join(f'{f:.3g} Hz' for f, _ in m.get('peaks', [])) or 'none'}; least-damped "
            f"closed-loop pole at {_fmt(m.get('least_damped_hz'))} Hz (zeta "
            f"{_fmt(m.get('least_damped_zeta'), 2)})")
    if key == "esea_s4" and not m.get("peaks"):
        modes = esea_s4_modes(ws)
        return (text + f" (the pair the method places, |p1| = "
                f"{abs(complex(*_placed_pair(TUNING_SPEC['settling_time']))) / (2 * np.pi):.1f} Hz). "
                + modes["text"] + ": the Sec. 4 ESEA as the paper sets it up has no resonance, "
                "and the paper's 'above 100 Hz' needs the arm (Sec. 2's 259 Hz mode)"), True
    return text, False


#: The Sec. 4 HSEA time response (12 %, 0.07 s, Sec. 4.2.2) is word for word the reference
#: work's HSEA (Leal Junior et al. 2015) that Sec. 2.3 quotes; the method with that
#: specification on the Sec. 4 plant is shown beside our Sec. 4 set-up.
REFERENCE_WORK_SPEC = dict(overshoot=12.0, settling_time=0.07,
                           phase_margin_deg=TUNING_SPEC["phase_margin_deg"])


@_memo
def hsea_s4_reference_spec(ws):
    """The paper's method on the Sec. 4 HSEA plant with the reference work's 12 % / 0.07 s:
    (candidate, loop metrics) or (None, message)."""
    try:
        r = tune_pid_pole_placement_phase_margin(ws.plant("hsea_s4"), **REFERENCE_WORK_SPEC)
    except ValueError as e:
        return None, str(e)
    c = _first_admissible(r)
    if c is None:
        return None, "no admissible solution"
    p = SETUPS["hsea_s4"][1]
    g = PidGains(c.kp, c.ki, c.kd, p.gains.derivative_filter_frequency)
    return c, loop_metrics(drop_pressure_sum_mode(
        control.feedback(pid_transfer_function(g) * ws.plant("hsea_s4"), 1)))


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
                    f" Hz) gives bandwidth {_fmt(ref['bandwidth_hz'])} Hz, lag "
                    f"{_fmt(ref['phase_lag_deg'])} deg, overshoot {_fmt(ref['linear_overshoot'])} % "
                    f"and settling {_fmt(ref['linear_settling'])} s (linear)")
    if field == "bandwidth_hz":
        return (head + f"Our -3 dB frequency of |F/F_ref| is {_fmt(value)} Hz ({value / paper_bw:.2f} "
                f"x the paper's {paper_bw:g} Hz); the open-loop gain crossover the method places is "
                f"{_fmt(wc)} Hz" + tail), True
    if field == "phase_lag_deg":
        lag_paper_f = float(-phase_at(ws.closed_loop(key), paper_bw, f_start=1e-3))
        lag_wc = float(-phase_at(ws.closed_loop(key), wc, f_start=1e-3))
        return (head + f"Lag {_fmt(value)} deg at our {_fmt(m['bandwidth_hz'])} Hz bandwidth, "
                f"{_fmt(lag_wc)} deg at the {_fmt(wc)} Hz crossover, {_fmt(lag_paper_f)} deg at the "
                f"paper's {paper_bw:g} Hz" + tail), True
    # resonance
    pa = hsea_mod.ASSUMPTIONS
    kh = 4 * hsea_mod.BULK_MODULUS * hsea_mod.AREA ** 2 / hsea_mod.FLUID_VOLUME
    k1 = p.spring.stiffness
    mp = pa["piston_side_mass_kg"]["value"]
    f_piston = np.sqrt((k1 + kh) / mp) / (2 * np.pi)
    f_spring = np.sqrt(k1 / mp) / (2 * np.pi)
    text = (head + "|F/F_ref| peaks (>= 1 dB): "
            + (", ".join(f"{f:.4g} Hz ({d:+.1f} dB)" for f, d in peaks) or "none")
            + f" (least-damped closed-loop pair {_fmt(m.get('least_damped_hz'))} Hz, zeta "
            f"{_fmt(m.get('least_damped_zeta'), 2)}); the row takes the highest-frequency one, "
            f"{_fmt(value)} Hz")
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
                f"{_fmt(m['linear_overshoot'])} % and {_fmt(m['linear_settling'])} s, so sampling "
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


#: Sec. 2.3 (Fig. 16) and Sec. 4.2.2 (Fig. 26) state the ESEA step in the same sentence.
ESEA_STEP_SENTENCES = (
    "The electric SEA shows an 8% overshoot and it settling time is 0.03 s which is very fast.",
    "ESEA shows an 8% overshoot and settling time of 0.03 s which is very fast.")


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
    text = (f"Sec. 4.2.2's ESEA sentence ('{ESEA_STEP_SENTENCES[1]}') is Sec. 2.3's ('"
            f"{ESEA_STEP_SENTENCES[0]}'), and the whole paragraph with its HSEA 12 % / 0.07 s is "
            "Sec. 2.3's (the same copy the HSEA Sec. 4 rows note): the 0.03 s is the Sec. 2 "
            "set-up's claim (row esea_s2_settling), not a result of the Sec. 4 plant. On the Sec. 4 "
            f"plant the method's gains put the PI zero at ki/kp = {zero:.2f} 1/s and a closed-loop "
            f"pole beside it at {pole:.2f} 1/s whose step term is {100 * rel:.2f} % of the final "
            f"value: it stays outside the 2 % band until ln({rel:.4f}/0.02)/{-pole:.2f} = "
            f"{t_2pc:.4f} s, which is our settling time (sampled {info['SettlingTime']:.4f} s)"
            if info is not None else "")
    return dict(pi_zero=zero, slow_pole=pole, slow_fraction=rel, t_2pc=t_2pc, text=text)


def _hsea_step_outcome(ws, key, field, info, m, source):
    """HSEA step rows: the placed pair's 10 % against the loop's, and why the gains differ."""
    from analysis.time_response import step_metrics as _sm
    c, ts = ws.admissible_tuning(key)
    text = (f"gains: {source}. Sampled nonlinear step: overshoot {info['Overshoot']:.3g} %, "
            f"settling {info['SettlingTime']:.3g} s; the continuous linear loop gives "
            f"{_fmt(m['linear_overshoot'])} % and {_fmt(m['linear_settling'])} s")
    if c is not None:
        # the placed pair alone: a second-order step with the specified overshoot
        a, b = _placed_pair(ts)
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
                     f"{_fmt(ref['linear_overshoot'])} % and {_fmt(ref['linear_settling'])} s (linear)")
    return Outcome(value=info[field], explanation=text, explained=True,
                   details=dict(info, **_details(m)))


def _placed_pair(settling_time):
    from drake_actuators.control.tuning import dominant_poles
    return dominant_poles(TUNING_SPEC["overshoot"], settling_time)


def _alternatives_step_note(ws, kind):
    if kind != "esea":
        return ""
    hits = [n for n, m in esea_alternatives(ws)
            if abs(m["linear_overshoot"] - 8.0) <= 2.0 and abs(m["linear_settling"] - 0.03) <= 0.0075]
    return ("Alternative readings of Table 1 that give 8 +- 2 % and 0.03 +- 0.0075 s together: "
            + (", ".join(hits) if hits else "none") + " (alternatives table)")


def _reg(id, where, quantity, published, unit, compute, tolerance=0.10, check="approx", how=""):
    register(Claim(id=id, paper=PAPER, where=where, quantity=quantity, published=published,
                   unit=unit, compute=compute, tolerance=tolerance, check=check, how=how))


HOW_BW = "-3 dB of |F/F_ref| re DC, linearized continuous diagram"
HOW_PH = "phase lag of F/F_ref at our -3 dB frequency"
HOW_RES = "highest |F/F_ref| peak (>= 1 dB) in 1 Hz-10 kHz, else least-damped closed-loop pole with zeta < 0.3"
HOW_RES_S4 = (HOW_RES + ", else the undamped natural frequency sqrt(K/m) of the plant's mechanical "
              "mode (J_T reflected to the nut on the spring, output locked)")
HOW_STEP = "1 N step, sampled (10 kHz) nonlinear diagram, python-control step_info"

for _key, _sec, _fig, _who, _vals in (
        ("esea_s2", "Sec. 2.3", ("Fig. 15", "Fig. 16"), "ESEA", dict(bw=(40.0, 0.25, "approx"),
                                                                     ph=(90.0, 0.0, "greater"),
                                                                     res=(200.0, 0.0, "greater"),
                                                                     os=(8.0, 0.25), ts=(0.03, 0.25))),
        ("hsea_s3", "Sec. 3.3", ("Fig. 21", "Fig. 22"), "HSEA", dict(bw=(100.0, 0.25, "approx"),
                                                                     ph=(45.0, 0.25, "approx"),
                                                                     res=(1100.0, 0.10, "approx"),
                                                                     os=(11.0, 0.25), ts=(0.02, 0.25))),
        ("esea_s4", "Sec. 4.2.1-4.2.2", ("Fig. 25", "Fig. 26"), "ESEA (common spring)",
         dict(bw=(40.0, 0.25, "approx"), ph=(90.0, 0.25, "approx"), res=(100.0, 0.0, "greater"),
              os=(8.0, 0.25), ts=(0.03, 0.25))),
        ("hsea_s4", "Sec. 4.2.1-4.2.2", ("Fig. 25", "Fig. 26"), "HSEA (common spring)",
         dict(bw=(30.0, 0.25, "approx"), ph=(55.0, 0.25, "approx"), res=(100.0, 0.0, "greater"),
              os=(12.0, 0.25), ts=(0.07, 0.25)))):
    _reg(f"{_key}_bandwidth", f"{_sec}, {_fig[0]}", f"{_who} closed-loop force bandwidth",
         _vals["bw"][0], "Hz", _freq_row(_key, "bandwidth_hz"), tolerance=_vals["bw"][1],
         check=_vals["bw"][2], how=HOW_BW)
    _reg(f"{_key}_phase", f"{_sec}, {_fig[0]}", f"{_who} phase lag at the bandwidth",
         _vals["ph"][0], "deg", _freq_row(_key, "phase_lag_deg"), tolerance=_vals["ph"][1],
         check=_vals["ph"][2], how=HOW_PH)
    _reg(f"{_key}_resonance", f"{_sec}, {_fig[0]}", f"{_who} resonance frequency",
         _vals["res"][0], "Hz", _freq_row(_key, "resonance_hz"), tolerance=_vals["res"][1],
         check=_vals["res"][2], how=HOW_RES_S4 if _key == "esea_s4" else HOW_RES)
    _reg(f"{_key}_overshoot", f"{_sec}, {_fig[1]}", f"{_who} 1 N step overshoot",
         _vals["os"][0], "%", _step_row(_key, "Overshoot"), tolerance=_vals["os"][1], how=HOW_STEP)
    _reg(f"{_key}_settling", f"{_sec}, {_fig[1]}", f"{_who} 1 N step settling time (2 %)",
         _vals["ts"][0], "s", _step_row(_key, "SettlingTime"), tolerance=_vals["ts"][1],
         how=HOW_STEP)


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
_reg("esea_s4_impedance_hf", "Sec. 4.2.3, Fig. 27", "ESEA |Z| high-frequency limit (spring)",
     130.46, "dB re 1 N/m", _z_hf("esea_s4"), tolerance=0.01, how=_HOW_Z + ", at 30 kHz")
_reg("hsea_s4_impedance_hf", "Sec. 4.2.3, Fig. 27", "HSEA |Z| high-frequency limit (spring)",
     130.46, "dB re 1 N/m", _z_hf("hsea_s4"), tolerance=0.01, how=_HOW_Z + ", at 30 kHz")
_reg("esea_s4_impedance_peaks", "Sec. 4.2.3, Fig. 27", "ESEA number of |Z| peaks", 2.0, "-",
     _z_peaks("esea_s4"), tolerance=0.0, how=_HOW_Z + "; peaks >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("hsea_s4_impedance_peaks", "Sec. 4.2.3, Fig. 27", "HSEA number of |Z| peaks", 2.0, "-",
     _z_peaks("hsea_s4"), tolerance=0.0, how=_HOW_Z + "; peaks >= 1 dB prominence, 0.1 Hz-5 kHz")
_reg("impedance_hsea_lower", "Sec. 4.2.3, Fig. 27", "HSEA impedance below ESEA (1-100 Hz)",
     0.0, "dB", _z_ratio, check="less", how="mean dB ratio |Z_HSEA|/|Z_ESEA|")


# --- power density and dynamic range --------------------------------------------------------
def _hsea_max_force():
    a = hsea_mod.ASSUMPTIONS
    return (a["supply_pressure_pa"]["value"] - a["tank_pressure_pa"]["value"]) * hsea_mod.AREA


def _pd_hsea(ws):
    f = _hsea_max_force()
    return Outcome(value=power_density(f, STATED["hsea_speed"], STATED["hsea_mass"]),
                   details=dict(max_force=f))


def _pd_esea(ws):
    p = esea_mod.LEAL_JUNIOR_2016_ESEA
    r = p.transmission.ratio
    w, i = DCMotor(p.motor).steady_state(p.supply_voltage, -STATED["esea_max_force"] * r)
    v_model = w * r
    pd_model = power_density(STATED["esea_max_force"], v_model, STATED["esea_mass"])
    pd_stated = power_density(STATED["esea_max_force"], STATED["esea_continuous_speed"],
                              STATED["esea_mass"])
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
        k = SETUPS[f"{kind}_s4"][1].spring.stiffness
        res = STATED["min_force"] / k
        fmin = min_resolvable_force(k, res)
        fmax = _hsea_max_force() if kind == "hsea" else STATED["esea_max_force"]
        dr = dynamic_range(fmax, fmin)
        note = ""
        if kind == "hsea":
            # the paper's own numbers: 4.9 kN output force (Sec. 4.2.4) over 3 N (Sec. 4.2.5)
            own = STATED["hsea_max_force"] / STATED["min_force"]
            note = (f"; the paper's own stated {STATED['hsea_max_force'] / 1e3:g} kN and "
                    f"{STATED['min_force']:g} N give {own:.0f}, not its 1500 (which would need "
                    f"{1500 * STATED['min_force'] / 1e3:g} kN or "
                    f"{STATED['hsea_max_force'] / 1500:.2f} N)")
        return Outcome(value=dr, explanation=(
            f"max force {fmax:.0f} N ({'(P_s - P_t) A from the model' if kind == 'hsea' else 'stated'}) "
            f"over 3 N (deflection resolution {res * 1e6:.2f} um x {k:.4g} N/m) = {dr:.0f}" + note),
            details=dict(max_force=fmax, resolution_m=res))
    return compute


_reg("hsea_power_density", "Sec. 4.2.4", "HSEA power density", 1600.0, "W/kg", _pd_hsea,
     tolerance=0.10, how="(P_s - P_t) A x 0.5 m/s / 1.5 kg")
_reg("esea_power_density", "Sec. 4.2.4", "ESEA power density", 16.0, "W/kg", _pd_esea,
     tolerance=0.10, how="450 N x the stated 13.4 cm/s continuous speed / 3.7 kg (the paper's "
     "definition); the 48 V motor-model speed at 450 N beside it")
_reg("hsea_dynamic_range", "Sec. 4.2.5", "HSEA dynamic range", 1500.0, "-", _dr("hsea"),
     tolerance=0.10, how="max force / (spring stiffness x deflection resolution)")
_reg("esea_dynamic_range", "Sec. 4.2.5", "ESEA dynamic range", 150.0, "-", _dr("esea"),
     tolerance=0.10, how="450 N / 3 N")


# --- tuning ------------------------------------------------------------------------------
def _tune_row(key, gain):
    def compute(ws):
        r, err = ws.tuning(key)
        kind = SETUPS[key][0]
        cands = [] if r is None else [c for c in r.candidates if c.kp > 0 and c.kd > 0]
        if not cands:
            text = f"the method has no solution with kp, kd > 0 on our plant ({err[:240]})"
            if kind == "hsea":
                diag, det = ws.hsea_diagnosis(key)
                return Outcome(value=float("nan"), explanation=text + "; " + diag, explained=True,
                               details=det)
            return Outcome(value=float("nan"), explanation=text)
        c = min(cands, key=lambda c: c.crossover_frequency)
        table = SETUPS[key][1].gains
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
            and not any(abs(q["pm"] - TUNING_SPEC["phase_margin_deg"]) < 1.0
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


for _key, _tab, _g in (("esea_s2", "Table 2", esea_mod.LEAL_JUNIOR_2016_ESEA_GAINS),
                       ("hsea_s3", "Table 4", hsea_mod.LEAL_JUNIOR_2016_HSEA_GAINS)):
    _who = _key[:4].upper()
    _sec = "Sec. 2.3" if _key == "esea_s2" else "Sec. 3.3"
    _how = "pole placement + 60 deg phase margin, 10 % / 0.02 s, on our linearized plant"
    _reg(f"{_key[:4]}_tuning_kp", f"{_sec}, {_tab}", f"{_who} tuned Kp", _g.kp, "V/N",
         _tune_row(_key, "kp"), tolerance=0.10, how=_how)
    _reg(f"{_key[:4]}_tuning_ki", f"{_sec}, {_tab}", f"{_who} tuned Ki", _g.ki, "V/(N s)",
         _tune_row(_key, "ki"), tolerance=0.10, how=_how)
    _reg(f"{_key[:4]}_tuning_kd", f"{_sec}, {_tab}", f"{_who} tuned Kd", _g.kd, "V s/N",
         _tune_row(_key, "kd"), tolerance=0.10, how=_how)


# --------------------------------------------------------------------------- figures, tables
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
        cells = [_fmt(m[k], 2 if k == "linear_settling" else 3) + (" ok" if o.get(k) else "")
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
    for dname, mod in (("esea", esea_mod), ("hsea", hsea_mod)):
        for k, a in mod.ASSUMPTIONS.items():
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
        fac = ", ".join(f"{_ENTRY_LABEL[k]} x{v:.3g}" for k, v in q["factors"].items())
        lines.append(f"| {fac} | {q['pm']:.2f} | {q['fc_hz']:.2f} | {_fmt(q['overshoot'])} | "
                     f"{_fmt(q['settling'], 3)} |")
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
