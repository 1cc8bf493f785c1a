"""Whitney-type stability of digital force control against a stiff environment, checked properly.

Source: Calanca, Dimo, Vicario, Fiorini, Serpelloni and Legnani, "Introducing Series Elastic Links
for Affordable Torque-Controlled Robots", IEEE Robotics and Automation Letters, Appendix,
eqs. (13)-(20) and Proposition 3; after D. E. Whitney,
"Force feedback control of manipulator fine motions", ASME J. Dyn. Syst. Meas. Control (1977).

Model (Fig. 8): a motor inertia ``J_m`` with viscous friction ``d_m`` pushes an environment spring
``h``, directly (rigid robot, Fig. 8(a)) or through a series compliance ``1/k`` (Fig. 8(b); the
massless node gives the series stiffness ``h_e = k h / (k + h)``)::

    J_m theta'' + d_m theta' = tau_m - tau_e,     tau_e = h_e theta                     (15)
    tau_m = -P tau_e        (digital: sampled, computed, held)                          (13)

What the paper's algebra gets right and wrong (numbers for Table I: J_m = 20.6e-3 kg m^2,
k = 102 N m/rad, T = 1/3000 s, and the assumed d_m = 0.05 N m s/rad):

1. **Eq. (17) is dimensionally inconsistent.** Forward Euler ``s -> (z - 1)/T`` in
   ``J s^2 + d s + beta`` (16), ``beta = h (P + 1)``, multiplied by ``T^2 / J`` gives::

       z^2 + (alpha - 2) z + (1 - alpha + T^2 beta / J) = 0,      alpha = d T / J       (17 corrected)

   The paper prints the constant term ``T alpha beta - alpha + 1``; ``T alpha beta = d T^2 beta / J``
   carries an extra factor ``d_m`` [N m s/rad] and is not dimensionless.
   :func:`forward_euler_polynomial` gives both (``form='derived'`` / ``'paper'``).
2. **Eq. (18) follows from the corrected (17), not from the printed one.** Jury for
   ``z^2 + a1 z + a0``: ``|a0| < 1``, ``1 + a1 + a0 = T^2 beta / J > 0`` (i.e. ``P > -1``) and
   ``1 - a1 + a0 = 4 - 2 alpha + T^2 beta / J > 0``. ``a0 < 1`` is ``(P + 1) T h < d_m``, eq. (18),
   exactly; (18) drops ``a0 > -1`` and the third condition, both implied when ``alpha < 2`` (here
   ``alpha = 8e-4``). The printed (17) would instead give ``(P + 1) T h < 1``, not (18).
3. **But forward Euler is not the digital controller.** FE of the *continuous* closed loop (16)
   is a numerical integrator: (18) is just ``T < 2 zeta / w_n``, the condition for FE to integrate
   the damped oscillator (16) stably. The continuous loop (16) is stable for every ``P > -1``;
   what destabilizes a digital force loop is the sample-and-hold plus the computation delay
   (Whitney). :func:`sampled_closed_loop_eigenvalues` discretizes the plant exactly (ZOH on
   ``tau_m``, environment inside the continuous plant) and applies ``u[n] = -P tau_e[n - N]``.
   For small ``w_n T`` the delayed feedback adds the negative damping ``-P h_e (N + 1/2) T``, so the
   exact boundary is ``P h_e (N + 1/2) T ~ d_m`` -- ``P`` instead of ``P + 1`` and a factor 1.5
   for ``N = 1``; at large ``w_n T`` it departs further. :func:`stability_grid` measures where the
   paper's conditions agree with the exact loop.
4. **Proposition 3** substitutes ``h_e = k h/(k + h)`` into (18); that gives
   ``(P + 1) k T < d_m (1 + k/h)``, but (19) prints ``P k T < d_m (1 + k/h)`` (the ``+1`` is
   dropped, i.e. it mixes (18) with Whitney's (14)). The qualitative claim holds in the exact loop:
   with series compliance there is a gain below which the loop is stable for every ``h`` (``h_e < k``
   for all ``h``), and ``h -> infinity`` is the worst case. With the numbers above the exact bound
   (``h = 1e9``, bisection :func:`max_stable_gain`) is ``P* = 0.981`` for ``N = 1`` against
   ``d_m/(k T) = 1.471`` of eq. (20): ratio 0.667 = 1/(N + 1/2) (``N = 0``: 2.94, ratio 2.00;
   ``N = 2``: 0.589, ratio 0.40), i.e. ``P* ~ d_m / ((N + 1/2) k T)``; the corrected (18) would give
   ``d_m/(k T) - 1 = 0.47``. (20) is thus right in scaling, optimistic by 1.5x for one sample of
   delay and pessimistic by 2x without delay. For the rigid robot with ``P = 4`` the exact loop
   loses stability at ``h ~ 25 N m/rad`` (``1.5 P T h = d_m``), (18) predicts 30.
5. Whitney's (14) ``0 < P T h < 1`` is for a velocity-source (hydraulic servo) actuator, where P is
   an admittance gain [rad/(N m s)]; with the dimensionless torque gain of (13) ``P T h`` has units
   [N m s/rad] and (14) only holds in the paper's unstated unit system.

Also note: the paper's own ``P = 4`` is above every such bound at 3 kHz; it is the derivative term
of eq. (10), ``D k`` [N m s/rad] of added damping, that stabilizes the real loop (``D = 8 ms`` gives
``D k = 0.82 >> d_m``; pass ``D`` to :func:`sampled_closed_loop_eigenvalues` with
``control='PD_on_tau_e'``).

Every function takes ``d_m`` as an argument. The paper's values (Table I, the control period) and
the assumed ``d_m`` (not in Table I) are in :mod:`diagrams.cases.calanca_sel`.
"""

from __future__ import annotations

import numpy as np
import control

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import Any

    from numpy.typing import ArrayLike

__all__ = ["series_stiffness",
           "whitney_condition", "electromagnetic_condition", "series_compliance_condition",
           "proposition3_bound", "forward_euler_polynomial", "forward_euler_roots", "jury_stable",
           "continuous_closed_loop_poles", "sampled_closed_loop_matrix",
           "sampled_closed_loop_eigenvalues", "is_stable_sampled", "max_stable_gain",
           "stability_grid"]

_CONTROLS = ("P_on_tau_e", "PD_on_tau_e")


def _scalar_or_array(x):
    x = np.asarray(x)
    return bool(x) if x.ndim == 0 else x


def _check(name, value, lo=None, lo_open=True, allow_inf=False):
    v = np.asarray(value, float)
    if np.any(np.isnan(v)) or (not allow_inf and np.any(~np.isfinite(v))):
        raise ValueError(f"{name} = {value!r} is not allowed: must be finite"
                         + (" (inf allowed)" if allow_inf else ""))
    if lo is not None:
        bad = v <= lo if lo_open else v < lo
        if np.any(bad):
            rel = ">" if lo_open else ">="
            raise ValueError(f"{name} = {value!r} is not allowed: must be {rel} {lo}")
    return value


def series_stiffness(k: ArrayLike | None, h: ArrayLike) -> float | np.ndarray:
    """Series stiffness ``k h / (k + h)`` [N m/rad]; ``k`` for ``h = inf``; ``h`` for ``k = None``."""
    if k is None:
        return np.asarray(h, float) * 1.0
    k = np.asarray(k, float)
    h = np.asarray(h, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(np.isinf(h), k, k * h / (k + h))


# --------------------------------------------------------------------------- paper's conditions

def whitney_condition(P: ArrayLike, T: ArrayLike, h: ArrayLike) -> bool | np.ndarray:
    """Whitney's eq. (14): ``0 < P T h < 1`` (bool, elementwise for arrays).

    P [rad/(N m s)] as an admittance gain of a velocity-source actuator (see the module docstring,
    point 5); T [s] digital delay; h [N m/rad] environment stiffness.
    """
    x = np.asarray(P, float) * np.asarray(T, float) * np.asarray(h, float)
    return _scalar_or_array((x > 0) & (x < 1))


def electromagnetic_condition(P: ArrayLike, T: ArrayLike, h: ArrayLike,
                              d_m: ArrayLike) -> bool | np.ndarray:
    """Eq. (18): ``0 < (P + 1) T h < d_m`` (bool). Exact for the forward-Euler model when
    ``d_m T / J_m < 2`` (module docstring, point 2), approximate for the real sampled loop."""
    x = (np.asarray(P, float) + 1.0) * np.asarray(T, float) * np.asarray(h, float)
    return _scalar_or_array((x > 0) & (x < np.asarray(d_m, float)))


def series_compliance_condition(P: ArrayLike, T: ArrayLike, h: ArrayLike, k: ArrayLike,
                                d_m: ArrayLike) -> bool | np.ndarray:
    """Eq. (19) as printed: ``0 < P k T < d_m (1 + k / h)`` (bool; ``h = inf`` allowed).

    Substituting ``k h/(k + h)`` for ``h`` in (18) would give ``(P + 1) k T`` on the left.
    """
    x = np.asarray(P, float) * np.asarray(k, float) * np.asarray(T, float)
    with np.errstate(divide="ignore"):
        rhs = np.asarray(d_m, float) * (1.0 + np.asarray(k, float) / np.asarray(h, float))
    return _scalar_or_array((x > 0) & (x < rhs))


def proposition3_bound(T: float, k: float, d_m: float) -> float:
    """Eq. (20): the gain bound ``d_m / (k T)`` [-] of Proposition 3."""
    _check("T", T, 0.0)
    _check("k", k, 0.0)
    _check("d_m", d_m, 0.0, lo_open=False)
    return d_m / (k * T)


# --------------------------------------------------------------------------- forward Euler

def forward_euler_polynomial(P: float, T: float, h: float, J_m: float, d_m: float,
                             form: str = "derived") -> np.ndarray:
    """Coefficients ``[1, a1, a0]`` of the forward-Euler discretization of (16).

    ``form='derived'``: ``a1 = alpha - 2``, ``a0 = 1 - alpha + T^2 h (P + 1) / J_m`` (what
    ``s -> (z - 1)/T`` gives); ``form='paper'``: the printed (17), ``a0 = T alpha beta - alpha + 1``
    (dimensionally inconsistent). ``alpha = d_m T / J_m``, ``beta = h (P + 1)``.
    """
    _check("T", T, 0.0)
    _check("J_m", J_m, 0.0)
    _check("d_m", d_m, 0.0, lo_open=False)
    _check("h", h, 0.0)
    _check("P", P)
    alpha = d_m * T / J_m
    beta = h * (P + 1.0)
    if form == "derived":
        a0 = 1.0 - alpha + T * T * beta / J_m
    elif form == "paper":
        a0 = T * alpha * beta - alpha + 1.0
    else:
        raise ValueError(f"form = {form!r} is not allowed: must be 'derived' or 'paper'")
    return np.array([1.0, alpha - 2.0, a0])


def forward_euler_roots(P: float, T: float, h: float, J_m: float, d_m: float,
                        form: str = "derived") -> np.ndarray:
    """Roots z of :func:`forward_euler_polynomial` (closed form of the quadratic), shape (2,)."""
    _, a1, a0 = forward_euler_polynomial(P, T, h, J_m, d_m, form)
    disc = np.sqrt(complex(a1 * a1 - 4.0 * a0))
    return np.array([(-a1 + disc) / 2.0, (-a1 - disc) / 2.0])


def jury_stable(a1: ArrayLike, a0: ArrayLike) -> bool | np.ndarray:
    """Jury test of the monic quadratic ``z^2 + a1 z + a0``: both roots strictly inside ``|z| = 1``
    iff ``|a0| < 1``, ``1 + a1 + a0 > 0`` and ``1 - a1 + a0 > 0``."""
    a1 = np.asarray(a1, float)
    a0 = np.asarray(a0, float)
    return _scalar_or_array((np.abs(a0) < 1) & (1 + a1 + a0 > 0) & (1 - a1 + a0 > 0))


# --------------------------------------------------------------------------- exact sampled loop

def continuous_closed_loop_poles(P: float, h: float, J_m: float, d_m: float,
                                 k: float | None = None, D: float = 0.0) -> np.ndarray:
    """Poles of the continuous loop ``J_m s^2 + (d_m + D h_e) s + (P + 1) h_e`` (eq. (16) with the
    series stiffness ``h_e``; ``D`` the derivative gain of eq. (10) acting on ``tau_e' = h_e theta'``)."""
    he = float(series_stiffness(k, h))
    return np.roots([J_m, d_m + D * he, (P + 1.0) * he])


def _plant_zoh(T, he, J_m, d_m):
    A = np.array([[0.0, 1.0], [-he / J_m, -d_m / J_m]])
    B = np.array([[0.0], [1.0 / J_m]])
    sd = control.c2d(control.ss(A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    return np.asarray(sd.A, float), np.asarray(sd.B, float)


def _check_args(T, h, J_m, d_m, k, delay_steps, control_law, D):
    _check("T", T, 0.0)
    _check("J_m", J_m, 0.0)
    _check("d_m", d_m, 0.0, lo_open=False)
    _check("h", h, 0.0, allow_inf=k is not None)
    if k is not None:
        _check("k", k, 0.0)
    if not (isinstance(delay_steps, (int, np.integer)) and delay_steps >= 0):
        raise ValueError(f"delay_steps = {delay_steps!r} is not allowed: must be an integer >= 0")
    if control_law not in _CONTROLS:
        raise ValueError(f"control = {control_law!r} is not allowed: must be one of {_CONTROLS}")
    _check("D", D, 0.0, lo_open=False)
    if control_law == "P_on_tau_e" and D != 0:
        raise ValueError("D > 0 needs control='PD_on_tau_e'")


def _closed_loop(Ad, Bd, he, P, D, delay_steps, control_law):
    if control_law == "P_on_tau_e":
        C = np.array([[he, 0.0]])                 # tau_e
        K = np.array([[P]])
    else:
        C = np.array([[he, 0.0], [0.0, he]])      # [tau_e, tau_e']
        K = np.array([[P, D]])
    r = C.shape[0]
    N = int(delay_steps)
    if N == 0:
        return Ad - Bd @ K @ C
    n = 2 + N * r
    M = np.zeros((n, n))
    M[:2, :2] = Ad
    M[:2, 2 + (N - 1) * r:] = -Bd @ K            # u[n] = -K m_N[n],  m_i[n] = C x[n - i]
    M[2:2 + r, :2] = C                            # m_1[n+1] = C x[n]
    for i in range(1, N):
        M[2 + i * r:2 + (i + 1) * r, 2 + (i - 1) * r:2 + i * r] = np.eye(r)
    return M


def sampled_closed_loop_matrix(P: float, T: float, h: float, J_m: float, d_m: float,
                               k: float | None = None, delay_steps: int = 1,
                               control: str = "P_on_tau_e", D: float = 0.0) -> np.ndarray:
    """State matrix of the exact sampled-data closed loop (see :func:`sampled_closed_loop_eigenvalues`).

    State ``[theta, theta', m_1, ..., m_N]`` at ``t = n T`` with ``m_i[n] = y[n - i]`` the delayed
    measurements (``y = tau_e`` or ``[tau_e, tau_e']``).
    """
    _check_args(T, h, J_m, d_m, k, delay_steps, control, D)
    _check("P", P)
    he = float(series_stiffness(k, h))
    Ad, Bd = _plant_zoh(T, he, J_m, d_m)
    return _closed_loop(Ad, Bd, he, P, D, delay_steps, control)


def sampled_closed_loop_eigenvalues(P: float, T: float, h: float, J_m: float, d_m: float,
                                    k: float | None = None, delay_steps: int = 1,
                                    control: str = "P_on_tau_e", D: float = 0.0) -> np.ndarray:
    """Eigenvalues of the exact sampled-data loop: plant (15) + ZOH, ``u[n] = -P tau_e[n - N]``.

    The plant ``J_m theta'' + d_m theta' = u - h_e theta`` (``h_e = h``, or ``k h/(k + h)`` with
    series compliance ``k``; ``h = inf`` allowed then) is discretized exactly with
    ``control.c2d(..., 'zoh')`` at period ``T`` (the environment acts continuously; only the motor
    torque is held). Whitney's law (13) with ``N = delay_steps`` samples of computation delay
    (default 1): ``u[n] = -P tau_e[n - N]``; ``control='PD_on_tau_e'`` uses eq. (10) with zero
    reference, ``u[n] = -P tau_e[n - N] - D tau_e'[n - N]`` (``tau_e' = h_e theta'`` measured).

    Parameters
    ----------
    P : float
        Proportional gain [-]. T : float, period [s] > 0. h : float, environment stiffness
        [N m/rad] > 0. J_m : float, [kg m^2] > 0. d_m : float, viscous friction [N m s/rad] >= 0.
        k : float or None, series stiffness [N m/rad] > 0. delay_steps : int >= 0.
        control : {'P_on_tau_e', 'PD_on_tau_e'}. D : float, derivative gain [s] >= 0.

    Returns
    -------
    numpy.ndarray, complex, size ``2 + N r`` (r = 1 for P, 2 for PD).
    """
    return np.linalg.eigvals(sampled_closed_loop_matrix(P, T, h, J_m, d_m, k, delay_steps,
                                                        control, D))


def is_stable_sampled(P: float, T: float, h: float, J_m: float, d_m: float,
                      k: float | None = None, delay_steps: int = 1, control: str = "P_on_tau_e",
                      D: float = 0.0, margin: float = 0.0) -> bool:
    """True if every eigenvalue of the exact sampled loop has ``|z| < 1 - margin``."""
    z = sampled_closed_loop_eigenvalues(P, T, h, J_m, d_m, k, delay_steps, control, D)
    return bool(np.max(np.abs(z)) < 1.0 - margin)


def max_stable_gain(T: float, h: float, J_m: float, d_m: float, k: float | None = None,
                    delay_steps: int = 1, control: str = "P_on_tau_e", D: float = 0.0,
                    P_max: float = 1.0e6, rtol: float = 1e-10) -> float:
    """Largest ``P*`` such that the exact sampled loop is stable for ``P`` just below it (bisection).

    Starts from ``P = 0`` (which must be stable; else ValueError) and bisects between a stable and an
    unstable gain; ``inf`` if ``P_max`` is still stable. The stable set is assumed to be the interval
    ``[0, P*)`` (checked on a grid in the tests).
    """
    _check_args(T, h, J_m, d_m, k, delay_steps, control, D)
    he = float(series_stiffness(k, h))
    Ad, Bd = _plant_zoh(T, he, J_m, d_m)

    def stable(P):
        return np.max(np.abs(np.linalg.eigvals(_closed_loop(Ad, Bd, he, P, D, delay_steps,
                                                            control)))) < 1.0

    if not stable(0.0):
        raise ValueError("max_stable_gain: the loop is not stable at P = 0 (d_m = 0 or a large D?)")
    if stable(P_max):
        return np.inf
    lo, hi = 0.0, 1.0
    while stable(hi):
        lo, hi = hi, 2.0 * hi
    hi = min(hi, P_max)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def stability_grid(P_values: ArrayLike, T_values: ArrayLike, h_values: ArrayLike, J_m: float,
                   d_m: float, k: float | None = None, delay_steps: int = 1) -> dict[str, Any]:
    """Exact and predicted stability on the grid ``P x T x h`` (arrays of shape (nP, nT, nh)).

    Returns
    -------
    dict
        ``'P'``, ``'T'``, ``'h'``, ``'h_e'`` (broadcast grids; ``h_e`` the series stiffness);
        ``'exact'`` (:func:`is_stable_sampled` with ``delay_steps``); ``'continuous'`` (poles of the
        continuous loop in the open left half plane); ``'forward_euler'`` (corrected (17),
        ``|z| < 1``, with ``h_e``); ``'forward_euler_paper'`` (printed (17)); ``'electromagnetic'``
        ((18) with ``h_e``); ``'whitney'`` ((14) with ``h_e``); with ``k``: ``'series_compliance'``
        ((19)) and ``'proposition3'`` (``0 < P < d_m/(k T)``, eq. (20)); and ``'agreement'``: a
        dict mapping each predicted key to the fraction of grid points where it equals
        ``'exact'``.
    """
    P = np.asarray(P_values, float).ravel()
    Tv = np.asarray(T_values, float).ravel()
    hv = np.asarray(h_values, float).ravel()
    Pg, Tg, hg = np.meshgrid(P, Tv, hv, indexing="ij")
    heg = series_stiffness(k, hg)
    exact = np.zeros(Pg.shape, bool)
    cont = np.zeros(Pg.shape, bool)
    fe = np.zeros(Pg.shape, bool)
    fe_p = np.zeros(Pg.shape, bool)
    for j, T in enumerate(Tv):
        for m, h in enumerate(hv):
            _check_args(T, h, J_m, d_m, k, delay_steps, "P_on_tau_e", 0.0)
            he = float(series_stiffness(k, h))
            Ad, Bd = _plant_zoh(T, he, J_m, d_m)
            for i, p in enumerate(P):
                M = _closed_loop(Ad, Bd, he, p, 0.0, delay_steps, "P_on_tau_e")
                exact[i, j, m] = np.max(np.abs(np.linalg.eigvals(M))) < 1.0
                cont[i, j, m] = np.all(np.real(continuous_closed_loop_poles(p, he, J_m, d_m)) < 0)
                _, a1, a0 = forward_euler_polynomial(p, T, he, J_m, d_m, "derived")
                fe[i, j, m] = jury_stable(a1, a0)
                _, a1, a0 = forward_euler_polynomial(p, T, he, J_m, d_m, "paper")
                fe_p[i, j, m] = jury_stable(a1, a0)
    out = {"P": Pg, "T": Tg, "h": hg, "h_e": heg, "exact": exact, "continuous": cont,
           "forward_euler": fe, "forward_euler_paper": fe_p,
           "electromagnetic": np.asarray(electromagnetic_condition(Pg, Tg, heg, d_m), bool),
           "whitney": np.asarray(whitney_condition(Pg, Tg, heg), bool)}
    if k is not None:
        out["series_compliance"] = np.asarray(series_compliance_condition(Pg, Tg, hg, k, d_m), bool)
        out["proposition3"] = (Pg > 0) & (Pg < d_m / (k * Tg))
    keys = [key for key in out if key not in ("P", "T", "h", "h_e", "exact")]
    out["agreement"] = {key: float(np.mean(out[key] == exact)) for key in keys}
    return out
