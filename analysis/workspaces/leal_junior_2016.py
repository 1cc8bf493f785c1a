"""The computations on the set-ups of the Leal Junior et al. case that the reproduction report,
the benchmark (:mod:`analysis.benchmark`) and the design studies (:mod:`analysis.design`) share.

Leal Junior, de Andrade, Bento Filho, "Series Elastic Actuator: Design, Analysis and Comparison"
(2016, DOI 10.5772/63573); the set-ups and the paper's numbers are the case
:mod:`diagrams.cases.leal_junior_2016`. :class:`Workspace` caches, per set-up key of its
``SETUPS``: the open-loop plant, the paper's tuning method on it, the gains used, the closed loop,
its metrics (:func:`loop_metrics`), the sampled 1 N step and the output impedance.

Frequency-domain metrics use the continuous diagrams linearized at the centred equilibrium
(``analysis.linearize`` on the AutoDiffXd conversion of the diagrams that are simulated); the
step simulates the *sampled* nonlinear diagram (10 kHz ZOH, discretized PID, voltage or
valve-command saturation) with a 1 N step. Definitions:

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

from analysis.frequency import bandwidth, minimal_poles, output_impedance, phase_at, resonances
from analysis.linearization import linearize
from simulation.simulator import SimulationError, simulate
from analysis.time_response import step_metrics
from diagrams.cases import leal_junior_2016 as leal
from drake_actuators.control.pid import PidGains, pid_transfer_function
from drake_actuators.control.tuning import tune_pid_pole_placement_phase_margin

__all__ = ["Workspace", "loop_metrics", "linearize_setup", "drop_pressure_sum_mode",
           "modal_step", "first_admissible", "fmt"]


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


def linearize_setup(kind, params, input, output, **kw):
    """linearize() of the built diagram; the HSEA's without its neutral mode."""
    at = kw.pop("at", None)
    G = linearize(leal.build(kind, params, **kw), input, output, **({"at": at} if at else {}))
    return drop_pressure_sum_mode(G) if kind == "hsea" else G


def fmt(x, digits=3):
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


def modal_step(T, t):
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
        return t, modal_step(T, t)
    fine = control.step_response(T, T=np.linspace(0, 0.5, 50001))
    t, y = fine.time, np.squeeze(fine.outputs)
    if t_end > 0.5:
        coarse = control.step_response(T, T=np.linspace(0, t_end, 100001))
        keep = coarse.time > 0.5
        t = np.concatenate([t, coarse.time[keep]])
        y = np.concatenate([y, np.squeeze(coarse.outputs)[keep]])
    return t, y


def first_admissible(result):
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
        kind, p, _ = leal.SETUPS[key]
        return linearize_setup(kind, p, "voltage", "force", controller="open_loop")

    @functools.lru_cache(maxsize=None)
    def tuning(self, key, settling_time=leal.TUNING_SPEC["settling_time"]):
        """Our pole-placement/phase-margin tuning on this set-up's plant (result or message)."""
        spec = dict(leal.TUNING_SPEC, settling_time=settling_time)
        try:
            return tune_pid_pole_placement_phase_margin(self.plant(key), **spec), ""
        except ValueError as e:
            return None, str(e)

    @functools.lru_cache(maxsize=None)
    def admissible_tuning(self, key):
        """(candidate, settling time used): the specification's, else the first of
        :data:`leal.SETTLING_FALLBACK` with an admissible solution; (None, None) without one."""
        for ts in (leal.TUNING_SPEC["settling_time"],) + leal.SETTLING_FALLBACK:
            r, _ = self.tuning(key, ts)
            c = first_admissible(r) if r is not None else None
            if c is not None:
                return c, ts
        return None, None

    @functools.lru_cache(maxsize=None)
    def setup(self, key):
        """(kind, params, gains source) with the gains actually used for ``key``."""
        kind, p, retune = leal.SETUPS[key]
        table = "Table 2" if kind == "esea" else "Table 4"
        if not retune:
            return kind, p, table
        c, ts = self.admissible_tuning(key)
        if c is None:
            return kind, p, f"{table} (the paper's method has no admissible solution here)"
        g = PidGains(c.kp, c.ki, c.kd, p.gains.derivative_filter_frequency)
        relaxed = ("" if ts == leal.TUNING_SPEC["settling_time"] else
                   f"; the specified {leal.TUNING_SPEC['settling_time']:g} s settling has no admissible "
                   f"solution on this plant, the first that has is {ts:g} s")
        return kind, p.replace(gains=g), (f"retuned by the paper's method (kp {c.kp:.4g}, ki "
                                          f"{c.ki:.4g}, kd {c.kd:.4g}, crossover "
                                          f"{c.crossover_frequency / (2 * np.pi):.1f} Hz{relaxed})")

    @functools.lru_cache(maxsize=None)
    def closed_loop(self, key):
        kind, p, _ = self.setup(key)
        return linearize_setup(kind, p, "force_reference", "force")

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
        d = leal.build(kind, p, controller="sampled")
        try:
            res = simulate(d, t_final, inputs={"force_reference": 1.0}, log=["force"],
                           log_period=2e-5, max_step=1e-4, divergence_limit=1e9, compiled=True,
                           integrator=leal.STEP_INTEGRATOR[kind])
        except SimulationError as e:
            return None, None, str(e).splitlines()[0]
        return step_metrics(res.time, res["force"], final_value=1.0), res, ""

    @functools.lru_cache(maxsize=None)
    def impedance(self, key):
        kind, p, _ = self.setup(key)
        G = linearize_setup(kind, p, "load_velocity", "force", load_mode="imposed",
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
            m = loop_metrics(linearize_setup(kind, params, "force_reference", "force"))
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
        """Closed-loop metrics of the HSEA set-up ``key`` for each factor in leal.KQ_FACTORS."""
        kind, p, _ = self.setup(key)
        kq = leal.HSEA_ASSUMPTIONS["valve_flow_gain_m3_per_s_per_v"]["value"]
        return [(f, self.variant_metrics("hsea", p.replace(valve=leal.hsea_valve_params(kq * f))))
                for f in leal.KQ_FACTORS]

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
            return fmt(m["bandwidth_hz"]) + " Hz" if np.isfinite(m["bandwidth_hz"]) else "< 0.01 Hz"
        text = (f"gains: {source}. The closed loop has unstable poles at "
                + ", ".join(f"{abs(z) / (2 * np.pi):.4g} Hz (Re {z.real:.3g} 1/s)" for z in bad)
                + ". The plant's lightly damped modes and the open-loop gain |C G| there: "
                + ", ".join(f"{f:.4g} Hz (zeta {zt:.2g}, |CG| {lg:.3g})" for f, zt, lg in modes)
                + ". |C G| is far above 1 at these barely damped modes (without the derivative "
                f"term the loop is {'stable' if pi_stable else 'still unstable'}), and the loop is "
                "stable only for the valve flow gains "
                + (", ".join(f"x{f:g} (bandwidth {bw_text(m)})" for f, m in stable) or "none")
                + f" of the {len(scan)} tried (x{leal.KQ_FACTORS[-1]:g} to x{leal.KQ_FACTORS[0]:g} of the "
                "valve sized for 0.5 m/s): no valve gain reconciles the Table 3 plant with the "
                "published gains and bandwidth (Table 3 omits the pilot gain K_vp)")
        return text, dict(unstable_poles_hz=[abs(z) / (2 * np.pi) for z in bad],
                          lightly_damped_modes=modes, stable_kq_factors=[f for f, _ in stable])
