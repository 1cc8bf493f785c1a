"""PID tuning by dominant-pole placement with a phase margin.

The tuning of the force controllers of Leal Junior et al., "Series Elastic Actuator: Design,
Analysis and Comparison", 2016, DOI 10.5772/63573, Section 2.3, eqs. (7)-(16), after Tang et al.
(2010). For a plant ``G(s)`` and ``C(s) = kp + ki/s + kd D(s)`` (``D(s) = s``, the paper's eq. (8),
or the filtered ``D(s) = s w_d/(s + w_d)`` of :mod:`drake_actuators.control.pid`) find
``(kp, ki, kd, w_g)`` with

* eq. (7): dominant poles ``p_{1,2} = alpha +/- j beta`` from the percent overshoot and the 2 %
  settling time (:func:`dominant_poles`);
* eq. (9): ``1 + G(p1) C(p1) = 0`` -- ``p1`` is a closed-loop pole (two real equations);
* eq. (10): ``G(j w_g) C(j w_g) = -exp(j phi_m)`` -- ``|GC| = 1`` and ``arg GC = -180 deg + phi_m``
  at the gain crossover ``w_g`` (two real equations).

Method (the paper's elimination, done numerically so that any plant order and the derivative
filter are handled):

1. ``C`` is linear in the gains, so eq. (9) is a real 2x2 linear system for ``(kp, kd)`` given
   ``ki``: ``kp = u_p + v_p ki``, ``kd = u_d + v_d ki`` (eqs. (13)-(14); for the ideal derivative
   ``v_p = -2 alpha/(alpha^2 + beta^2)``, ``v_d = 1/(alpha^2 + beta^2)``).
2. Then ``C(jw) = a(w) + ki b(w)`` and eq. (10) reads ``a + ki b = Q(w) = -exp(j phi_m)/G(jw)``:
   its real part solved for ``ki`` is the paper's ``f1(w)`` (eq. (11)), its imaginary part
   ``f2(w)`` (eq. (12)); their intersections are the solutions (:func:`pole_placement_curves`).
   We find them as the sign changes of ``h(w) = Im(conj(b) (Q - a)) / (|b| |Q - a|)`` (the sine of
   the angle between ``b`` and ``Q - a``; zero where ``f1 = f2``, free of the poles of ``f1`` and
   ``f2``) on a logarithmic grid, refined with ``scipy.optimize.brentq``, and keep the roots whose
   complex residual ``|a + ki b - Q| / |Q|`` is below 1e-6.
3. Every intersection is a candidate; a candidate is *valid* when all gains are >= 0, the closed
   loop is stable (for a python-control plant: roots of ``den_G den_C + num_G num_C``) and the
   phase margin actually achieved (the minimum over all gain crossovers) equals ``phi_m`` within
   0.5 deg (``w_g`` is the worst crossover). Among the valid candidates the one with the lowest
   crossover frequency is returned (the least control effort and noise gain); all are reported.

Eqs. (15)-(16) ("the final integral gain is the maximum value between Eqs. (15) and (16)"): with
the ideal derivative, ``Ki,1 = Re W - (alpha/beta) Im W`` is the ``ki`` at which ``kd = 0`` and
``Ki,2 = Re W - (alpha^2 - beta^2)/(2 alpha beta) Im W`` the one at which ``kp = 0``
(``W = -p1/G(p1)``); since ``v_p, v_d > 0``, ``ki >= max(Ki,1, Ki,2)`` is exactly the condition for
``kp, kd >= 0``. Taking ``ki = max(Ki,1, Ki,2)`` literally would zero one of the gains and, in
general, lose the phase margin; we read the max as the positivity bound of the elimination,
report it as ``TuningResult.ki_lower_bound`` and require ``ki >= ki_lower_bound`` of the chosen
intersection (the same as ``kp, kd >= 0``). With the derivative filter the bounds are computed from
the general ``u, v`` (``ki_interval``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import control
from scipy.optimize import brentq

from drake_actuators.control.pid import PidGains, pid_transfer_function

__all__ = ["dominant_poles", "damping_ratio_from_overshoot", "pole_placement_curves",
           "TuningCandidate", "TuningResult", "tune_pid_pole_placement_phase_margin"]


def damping_ratio_from_overshoot(overshoot: float) -> float:
    """zeta = -ln(OS/100) / sqrt(pi^2 + ln^2(OS/100)), OS the percent overshoot in (0, 100)."""
    _check_open(overshoot, "overshoot", 0.0, 100.0, "%")
    ln = np.log(overshoot / 100.0)
    return float(-ln / np.sqrt(np.pi ** 2 + ln ** 2))


def dominant_poles(overshoot: float, settling_time: float):
    """Dominant closed-loop poles ``alpha +/- j beta`` (eq. (7)) of a second-order specification.

    Parameters
    ----------
    overshoot : float
        Percent overshoot OS [%], 0 < OS < 100 (as ``control.step_info``'s ``Overshoot``).
    settling_time : float
        2 % settling time Ts [s], > 0.

    Returns
    -------
    (alpha, beta) : (float, float)
        ``zeta = -ln(OS/100)/sqrt(pi^2 + ln^2(OS/100))``, ``alpha = -4/Ts`` [1/s] (the 2 %
        criterion ``exp(zeta w_n Ts) = 50``, rounded as usual to 4), ``beta = -alpha
        sqrt(1 - zeta^2)/zeta`` [rad/s] (> 0).

    Examples
    --------
    >>> a, b = dominant_poles(10.0, 0.02)     # the paper's electric SEA specification
    >>> round(a, 6), round(b, 3)
    (-200.0, 272.875)
    """
    zeta = damping_ratio_from_overshoot(overshoot)
    _check_open(settling_time, "settling_time", 0.0, np.inf, "s")
    alpha = -4.0 / settling_time
    beta = -alpha * np.sqrt(1.0 - zeta ** 2) / zeta
    return float(alpha), float(beta)


def _check_open(value, name, lo, hi, unit):
    try:
        ok = np.isfinite(value) and lo < value < hi
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"{name} = {value!r} [{unit}] is not allowed: must be in ({lo}, {hi})")


# ----------------------------------------------------------------------------------------------
# plant handling


def _plant_evaluator(plant):
    """Return (G(s) vectorised, tf or None) for a python-control SISO plant or a callable."""
    if isinstance(plant, (control.TransferFunction, control.StateSpace)):
        if plant.ninputs != 1 or plant.noutputs != 1:
            raise ValueError(f"plant must be SISO, got {plant.noutputs} outputs x {plant.ninputs} inputs")
        if not (plant.dt is None or (plant.dt is not True and plant.dt == 0)):
            raise ValueError(f"plant must be continuous-time, got dt = {plant.dt}")
        tf = plant if isinstance(plant, control.TransferFunction) else control.tf(plant)

        def G(s):
            s = np.asarray(s, complex)
            return np.asarray(plant(s.ravel(), warn_infinite=False), complex).reshape(s.shape)
        return G, tf
    if callable(plant):
        def G(s):
            s = np.asarray(s, complex)
            return np.array([complex(plant(complex(si))) for si in s.ravel()]).reshape(s.shape)
        return G, None
    raise TypeError(f"plant must be a control.TransferFunction, StateSpace or a callable G(s), "
                    f"got {type(plant).__name__}")


def _derivative_basis(wd):
    if wd is None:
        return lambda s: s
    return lambda s: s * wd / (s + wd)


def _linear_gains(G, alpha, beta, wd):
    """Eq. (9) solved for (kp, kd) as affine functions of ki: returns (u_p, v_p, u_d, v_d)."""
    p1 = complex(alpha, beta)
    Gp = complex(G(np.array([p1]))[0])
    if not np.isfinite(Gp) or Gp == 0:
        raise ValueError(f"G(p1) = {Gp} at the dominant pole p1 = {p1}: the plant has a pole or a "
                         f"zero there; change the specification")
    R = -1.0 / Gp
    Dp = _derivative_basis(wd)(p1)
    Ip = 1.0 / p1
    u_d = R.imag / Dp.imag
    v_d = -Ip.imag / Dp.imag
    u_p = R.real - u_d * Dp.real
    v_p = -Ip.real - v_d * Dp.real
    return u_p, v_p, u_d, v_d, Gp


def _a_b(w, u_p, v_p, u_d, v_d, wd):
    s = 1j * np.asarray(w, float)
    D = _derivative_basis(wd)(s)
    a = u_p + u_d * D
    b = v_p + 1.0 / s + v_d * D
    return a, b


def pole_placement_curves(plant, alpha: float, beta: float, phase_margin_deg: float, w,
                          derivative_filter_frequency: float | None = None):
    """The paper's two curves ``f1(w)``, ``f2(w)`` (eqs. (11)-(12)) for ``ki``.

    ``f1`` solves the real part of eq. (10), ``f2`` its imaginary part, after ``kp, kd`` were
    eliminated with eq. (9); ``f1(w_g) = f2(w_g) = ki`` at a solution. ``w`` [rad/s] array.
    Returns ``(f1, f2)`` arrays (``inf``/``nan`` where a denominator vanishes).
    """
    G, _ = _plant_evaluator(plant)
    wd = None if derivative_filter_frequency is None else 2 * np.pi * derivative_filter_frequency
    u_p, v_p, u_d, v_d, _ = _linear_gains(G, alpha, beta, wd)
    w = np.asarray(w, float)
    a, b = _a_b(w, u_p, v_p, u_d, v_d, wd)
    Q = -np.exp(1j * np.deg2rad(phase_margin_deg)) / G(1j * w)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (Q - a).real / b.real, (Q - a).imag / b.imag


# ----------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class TuningCandidate:
    """One intersection of ``f1`` and ``f2`` (a solution of eqs. (9)-(10)).

    ``achieved_phase_margin`` [deg] is the minimum over all gain crossovers found in the scanned
    range; ``closed_loop_poles``/``stable`` are ``None`` for a callable plant; ``reason`` says why
    an invalid candidate was rejected.
    """

    kp: float
    ki: float
    kd: float
    crossover_frequency: float
    achieved_phase_margin: float
    closed_loop_poles: np.ndarray | None
    stable: bool | None
    positive: bool
    valid: bool
    reason: str = ""


@dataclass(frozen=True)
class TuningResult:
    """Result of :func:`tune_pid_pole_placement_phase_margin`.

    Attributes
    ----------
    kp, ki, kd : float
        The chosen gains (C(s) = kp + ki/s + kd D(s)).
    crossover_frequency : float
        Gain crossover w_g [rad/s].
    alpha, beta : float
        Dominant poles alpha +/- j beta [1/s, rad/s].
    achieved_phase_margin : float
        Phase margin of G C [deg], minimum over the gain crossovers.
    closed_loop_poles : ndarray or None
        Roots of the closed-loop characteristic polynomial (``None`` for a callable plant).
    candidates : tuple of TuningCandidate
        All intersections found, valid or not, by increasing crossover frequency.
    ki_lower_bound : float
        max(Ki,1, Ki,2) of eqs. (15)-(16): the smallest ki with kp, kd >= 0 (``-inf`` if none).
    ki_interval : (float, float)
        The ki range giving kp, kd, ki >= 0 under eq. (9).
    derivative_filter_frequency : float or None
        f_d [Hz] used in C during the solve (``None``: ideal derivative, the paper's eq. (8)).
    """

    kp: float
    ki: float
    kd: float
    crossover_frequency: float
    alpha: float
    beta: float
    achieved_phase_margin: float
    closed_loop_poles: np.ndarray | None
    candidates: tuple = field(default_factory=tuple)
    ki_lower_bound: float = -np.inf
    ki_interval: tuple = (0.0, np.inf)
    derivative_filter_frequency: float | None = None

    def gains(self, derivative_filter_frequency=None) -> PidGains:
        """The gains as :class:`PidGains`; the filter defaults to the one used in the solve.

        For a result of the ideal solve pass ``derivative_filter_frequency`` to get a realisable
        controller (its phase margin then differs slightly; re-tune with the filter to avoid it).
        """
        f = self.derivative_filter_frequency if derivative_filter_frequency is None \
            else derivative_filter_frequency
        return PidGains(self.kp, self.ki, self.kd, f)


# ----------------------------------------------------------------------------------------------
# margins and closed-loop poles


def _phase_margins(L, w):
    """All gain crossovers of L(jw) on grid ``w`` -> list of (w_c, pm_deg)."""
    mag = np.log(np.abs(L(w)))
    out = []
    for i in np.nonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0)[0]:
        f = lambda lw: np.log(np.abs(L(np.array([np.exp(lw)]))[0]))
        try:
            lw = brentq(f, np.log(w[i]), np.log(w[i + 1]), xtol=1e-15, rtol=1e-15)
        except ValueError:
            continue
        wc = np.exp(lw)
        ph = np.angle(L(np.array([wc]))[0])
        pm = np.rad2deg(np.mod(ph + np.pi, 2 * np.pi))
        pm = pm - 360.0 if pm > 180.0 else pm
        out.append((wc, pm))
    return out


def _closed_loop_poles(tf, gains: PidGains):
    C = pid_transfer_function(gains)
    nG, dG = np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)
    nC, dC = np.asarray(C.num[0][0], float), np.asarray(C.den[0][0], float)
    char = np.polyadd(np.polymul(dG, dC), np.polymul(nG, nC))
    char = np.trim_zeros(char, "f")
    return np.roots(char)


# ----------------------------------------------------------------------------------------------
# the tuning


def tune_pid_pole_placement_phase_margin(plant, overshoot: float, settling_time: float,
                                         phase_margin_deg: float, w_bounds=None,
                                         derivative_filter_frequency: float | None = None,
                                         num_grid: int = 4000) -> TuningResult:
    """PID gains placing a closed-loop pole at ``alpha + j beta`` with phase margin ``phi_m``.

    Parameters
    ----------
    plant : control.TransferFunction, control.StateSpace or callable
        Continuous SISO plant ``G`` of any order, or a function ``G(s: complex) -> complex`` (e.g.
        with a transport delay). For a callable, closed-loop poles and stability are not checked.
    overshoot : float
        Percent overshoot [%], 0 < OS < 100 (paper: 10 %).
    settling_time : float
        2 % settling time [s] (paper: 0.02 s).
    phase_margin_deg : float
        Phase margin phi_m [deg], 0 < phi_m < 180 (paper: 60 deg).
    w_bounds : (float, float) or None
        Scanned crossover range [rad/s]. Default: ``[1e-3, 1e3] |p1|``, widened to cover the
        plant's poles and zeros (python-control plant) and the derivative filter pole.
    derivative_filter_frequency : float or None
        f_d [Hz] of the derivative filter used in ``C`` during the solve (default ``None``: the
        paper's ideal ``kd s``).
    num_grid : int
        Number of logarithmic grid points of the scan (default 4000).

    Returns
    -------
    TuningResult

    Raises
    ------
    ValueError
        Bad specification, or no solution: the message says whether the curves do not intersect
        (phase margin incompatible with the poles in the scanned range), or every intersection
        needs a negative gain, gives an unstable loop, or another crossover with a smaller margin.

    Examples
    --------
    >>> import control
    >>> r = tune_pid_pole_placement_phase_margin(control.tf([1.0], [1.0, 10.0, 0.0]), 10.0, 1.0, 60.0)
    >>> round(r.achieved_phase_margin, 3)
    60.0
    """
    alpha, beta = dominant_poles(overshoot, settling_time)
    _check_open(phase_margin_deg, "phase_margin_deg", 0.0, 180.0, "deg")
    if derivative_filter_frequency is not None:
        _check_open(derivative_filter_frequency, "derivative_filter_frequency", 0.0, np.inf, "Hz")
    wd = None if derivative_filter_frequency is None else 2 * np.pi * derivative_filter_frequency
    G, tf = _plant_evaluator(plant)
    p1 = complex(alpha, beta)
    spec = (f"dominant poles {alpha:.6g} +/- {beta:.6g}j (overshoot {overshoot} %, settling time "
            f"{settling_time} s) with phase margin {phase_margin_deg} deg")

    if w_bounds is None:
        mags = [abs(p1)]
        if tf is not None:
            roots = np.concatenate([np.roots(tf.num[0][0]), np.roots(tf.den[0][0])])
            mags += [abs(r) for r in roots if abs(r) > 0]
        if wd is not None:
            mags.append(wd)
        w_lo, w_hi = 1e-3 * min(mags), 1e3 * max(mags)
    else:
        w_lo, w_hi = map(float, w_bounds)
        if not (0 < w_lo < w_hi and np.isfinite(w_hi)):
            raise ValueError(f"w_bounds = {w_bounds!r} [rad/s] is not allowed: need 0 < lo < hi < inf")
    w = np.geomspace(w_lo, w_hi, int(num_grid))

    u_p, v_p, u_d, v_d, Gp = _linear_gains(G, alpha, beta, wd)
    phi = np.deg2rad(phase_margin_deg)
    rot = -np.exp(1j * phi)

    def residual(wv):
        wv = np.atleast_1d(wv)
        a, b = _a_b(wv, u_p, v_p, u_d, v_d, wd)
        Q = rot / G(1j * wv)
        d = Q - a
        with np.errstate(divide="ignore", invalid="ignore"):
            h = np.imag(np.conj(b) * d) / (np.abs(b) * np.abs(d))
        return h, a, b, Q

    # eqs. (15)-(16) generalised: ki range giving kp >= 0 and kd >= 0
    lo, hi = 0.0, np.inf
    bounds_lo = []
    for u, v in ((u_d, v_d), (u_p, v_p)):
        if v > 0:
            bounds_lo.append(-u / v)
            lo = max(lo, -u / v)
        elif v < 0:
            hi = min(hi, -u / v)
        elif u < 0:
            hi = -np.inf
    ki_lower_bound = max(bounds_lo) if bounds_lo else -np.inf

    h, _, _, _ = residual(w)
    good = np.isfinite(h)
    roots = []
    for i in range(len(w) - 1):
        if not (good[i] and good[i + 1]) or h[i] * h[i + 1] > 0:
            continue
        if h[i] == 0:
            wg = w[i]
        else:
            try:
                wg = np.exp(brentq(lambda lw: residual(np.exp(lw))[0][0], np.log(w[i]),
                                   np.log(w[i + 1]), xtol=1e-15, rtol=1e-15))
            except ValueError:
                continue
        _, a, b, Q = residual(wg)
        a, b, Q = a[0], b[0], Q[0]
        ki = float(np.real(np.conj(b) * (Q - a)) / abs(b) ** 2)
        if abs(a + ki * b - Q) > 1e-6 * abs(Q):  # jump of the sine through a zero of b or Q - a
            continue
        if roots and abs(wg - roots[-1][0]) < 1e-9 * wg:
            continue
        roots.append((float(wg), ki))

    if not roots:
        raise ValueError(f"tune_pid_pole_placement_phase_margin: {spec} cannot be met: the curves "
                         f"f1(w), f2(w) (eqs. (11)-(12)) do not intersect for w in "
                         f"[{w_lo:.3g}, {w_hi:.3g}] rad/s; relax the phase margin or the settling "
                         f"time, or widen w_bounds")

    cands = []
    for wg, ki in roots:
        kp = u_p + v_p * ki
        kd = u_d + v_d * ki
        scale = max(abs(kp), abs(ki), abs(kd) * abs(p1), 1e-300)
        positive = min(kp, ki, kd * abs(p1)) >= -1e-12 * scale
        kp_, ki_, kd_ = (max(x, 0.0) if positive else x for x in (kp, ki, kd))
        wgrid = np.union1d(w, [wg * (1 - 1e-6), wg * (1 + 1e-6)])
        Dfun = _derivative_basis(wd)
        L = lambda wv, kp=kp, ki=ki, kd=kd: G(1j * wv) * (kp + ki / (1j * wv) + kd * Dfun(1j * wv))
        pms = _phase_margins(L, wgrid)
        pm = min((p for _, p in pms), default=np.nan)
        poles, stable = None, None
        if tf is not None and positive:
            poles = _closed_loop_poles(tf, PidGains(kp_, ki_, kd_, derivative_filter_frequency))
            stable = bool(np.all(poles.real < -1e-9 * abs(p1)))
        reasons = []
        if not positive:
            reasons.append(f"negative gain (kp={kp:.4g}, ki={ki:.4g}, kd={kd:.4g})")
        if stable is False:
            reasons.append(f"unstable closed loop (max Re pole {poles.real.max():.4g})")
        if not (abs(pm - phase_margin_deg) < 0.5):
            reasons.append(f"another gain crossover has phase margin {pm:.4g} deg")
        cands.append(TuningCandidate(kp=float(kp_), ki=float(ki_), kd=float(kd_),
                                     crossover_frequency=wg, achieved_phase_margin=float(pm),
                                     closed_loop_poles=poles, stable=stable, positive=bool(positive),
                                     valid=not reasons, reason="; ".join(reasons)))
    cands.sort(key=lambda c: c.crossover_frequency)
    valid = [c for c in cands if c.valid]
    if not valid:
        detail = "; ".join(f"w={c.crossover_frequency:.4g} rad/s: {c.reason}" for c in cands)
        raise ValueError(f"tune_pid_pole_placement_phase_margin: {spec} cannot be met with a "
                         f"stable positive-gain PID: every solution of eqs. (9)-(10) is rejected "
                         f"({detail})")
    best = valid[0]
    return TuningResult(kp=best.kp, ki=best.ki, kd=best.kd,
                        crossover_frequency=best.crossover_frequency, alpha=alpha, beta=beta,
                        achieved_phase_margin=best.achieved_phase_margin,
                        closed_loop_poles=best.closed_loop_poles, candidates=tuple(cands),
                        ki_lower_bound=float(ki_lower_bound), ki_interval=(float(lo), float(hi)),
                        derivative_filter_frequency=derivative_filter_frequency)
