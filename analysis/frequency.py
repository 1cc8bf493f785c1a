"""Frequency-domain computations on python-control systems (no plotting: see :mod:`analysis.plots`).

Frequencies are in Hz at the interface, ``w = 2 pi f`` inside. Every function accepts a SISO
python-control LTI system (``StateSpace``/``TransferFunction``, continuous or discrete) or a
pydrake ``LinearSystem``; for a MIMO system pick the channel with ``input=``/``output=``
(index or label).

Output impedance convention (see :func:`output_impedance`): the actuator is linearized from an
imposed load **velocity** input to its force output. The impedance is the force with which the
actuator resists an imposed motion, i.e. the force the load (environment) must apply to impose
it, per unit displacement: ``Z(s) = F(s) / X(s)``. A spring of stiffness k has ``Z = k`` (positive
real), a damper ``Z = c s``, a mass ``Z = m s^2`` (``|Z| = m w^2``).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.optimize
import scipy.signal

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pydrake.systems.primitives import AffineSystem

__all__ = ["FrequencyData", "as_lti", "frequency_response", "bandwidth", "phase_at",
           "resonances", "antiresonances", "margins", "output_impedance", "impedance_db",
           "apparent_inertia", "default_frequency_range", "minimal_poles"]


class FrequencyData(control.FrequencyResponseData):
    """Frequency response samples of a SISO system: a python-control ``FrequencyResponseData``.

    Everything python-control does with an FRD works on it (``control.bode_plot``,
    ``control.nyquist_plot``, ``control.stability_margins``, :func:`margins`, ``*``/``feedback``
    with other systems, ``to_pandas``); ``omega`` [rad/s] holds ``2 pi f_hz``. The attributes this
    project's callers use are kept, computed from the stored response:

    Attributes
    ----------
    f_hz : ndarray
        Frequencies [Hz] (exactly the ones asked for).
    mag : ndarray
        ``|G|`` (in the system's units, e.g. N/N, N/m).
    mag_db : ndarray
        20 log10 ``|G|`` [dB re 1 unit].
    phase_deg : ndarray
        Phase [deg], unwrapped along increasing frequency.
    complex : ndarray
        G(j w) (continuous) or G(exp(j w dt)) (discrete), a plain 1-D array.

    ``len()`` and iteration are python-control's (``omega, response = fr``), not the number of
    frequencies: use ``fr.f_hz.size``.
    """

    @classmethod
    def from_samples(cls, f_hz, response, dt=None, name=None) -> "FrequencyData":
        """An FRD holding ``response`` (complex, 1-D) at ``f_hz`` [Hz] (not re-sorted)."""
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        g = np.asarray(response, dtype=complex).reshape(f.shape)
        kw = {} if name is None else {"name": name}
        fr = cls(g, 2 * np.pi * f, **kw) if dt is None else cls(g, 2 * np.pi * f, dt, **kw)
        fr._f_hz = f
        if fr.sysname is None:       # python-control's plots title and label the curve with it
            fr.sysname = fr.name
        return fr

    def _siso(self) -> np.ndarray:
        if self.frdata.shape[:2] != (1, 1):
            raise ValueError(f"FrequencyData attribute needs a SISO response, this one has "
                             f"{self.noutputs} outputs and {self.ninputs} inputs")
        return np.asarray(self.frdata[0, 0, :])

    @property
    def f_hz(self) -> np.ndarray:
        f = getattr(self, "_f_hz", None)
        if f is None or f.shape != self.omega.shape:
            f = self.omega / (2 * np.pi)
        return f

    @property
    def complex(self) -> np.ndarray:
        return self._siso() if self.frdata.shape[:2] == (1, 1) else super().complex

    @property
    def mag(self) -> np.ndarray:
        return np.abs(self._siso())

    @property
    def mag_db(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20 * np.log10(self.mag)

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self._siso())))


def as_lti(sys: control.LTI | AffineSystem, input: int | str | None = None,
           output: int | str | None = None) -> control.LTI:
    """A SISO python-control system from ``sys`` (control LTI or pydrake LinearSystem).

    ``input``/``output`` select a channel of a MIMO system by index or label (required for a
    MIMO system, so a channel is never picked silently).
    """
    if not isinstance(sys, control.LTI):
        if hasattr(sys, "A") and callable(sys.A):  # pydrake LinearSystem / AffineSystem
            dt = sys.time_period() if hasattr(sys, "time_period") else 0
            sys = control.ss(sys.A(), sys.B(), sys.C(), sys.D(), dt)
        else:
            raise TypeError(f"expected a python-control LTI system or a pydrake LinearSystem, got "
                            f"{type(sys).__name__}")
    if sys.ninputs == 1 and sys.noutputs == 1:
        return sys
    if (input is None and sys.ninputs > 1) or (output is None and sys.noutputs > 1):
        raise ValueError(f"system has {sys.ninputs} inputs {sys.input_labels} and {sys.noutputs} "
                         f"outputs {sys.output_labels}; choose a channel with input=, output=")
    input = 0 if input is None else input
    output = 0 if output is None else output
    if isinstance(input, str):
        input = sys.input_labels.index(input)
    if isinstance(output, str):
        output = sys.output_labels.index(output)
    return sys[output, input]


def _eval(sys, f_hz):
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    w = 2 * np.pi * f
    if sys.isdtime(strict=True):
        s = np.exp(1j * w * sys.dt)
    else:
        s = 1j * w
    return np.asarray(sys(s), dtype=complex).reshape(f.shape)


def frequency_response(sys: control.LTI | AffineSystem, f_hz: ArrayLike,
                       input: int | str | None = None,
                       output: int | str | None = None) -> FrequencyData:
    """Frequency response of ``sys`` at frequencies ``f_hz`` [Hz], as a python-control FRD.

    Returns a :class:`FrequencyData` (a ``control.FrequencyResponseData``): pass it to
    ``control.bode_plot``, ``control.nyquist_plot`` or :func:`margins` as it is, or read
    ``f_hz``, ``mag``, ``mag_db``, ``phase_deg`` and ``complex``. The phase is unwrapped along
    ``f_hz`` (sort it increasing for a meaningful unwrap).

    Parameters
    ----------
    sys : LTI system
        python-control system (continuous or discrete) or pydrake ``LinearSystem``.
    f_hz : array_like
        Frequencies [Hz], >= 0.
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.

    Examples
    --------
    >>> import control
    >>> fr = frequency_response(control.tf([1], [1, 1]), [1e-3, 1e3])
    >>> round(float(fr.mag[0]), 3), round(float(fr.phase_deg[-1]), 1)
    (1.0, -90.0)
    """
    sys = as_lti(sys, input, output)
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if np.any(f < 0) or not np.all(np.isfinite(f)):
        raise ValueError("f_hz must be finite and >= 0")
    g = _eval(sys, f)
    dt = sys.dt if sys.isdtime(strict=True) else None
    return FrequencyData.from_samples(f, g, dt=dt, name=sys.name)


def default_frequency_range(sys: control.LTI | AffineSystem, decades: float = 2.0
                            ) -> tuple[float, float]:
    """(f_min, f_max) [Hz] spanning the pole/zero natural frequencies of ``sys`` +- ``decades``."""
    sys = as_lti(sys)
    roots = np.concatenate([np.atleast_1d(sys.poles()), np.atleast_1d(sys.zeros())])
    if sys.isdtime(strict=True):
        roots = np.log(roots[np.abs(roots) > 0].astype(complex)) / sys.dt
    wn = np.abs(roots[np.isfinite(roots)])
    wn = wn[wn > 1e-12]
    if wn.size == 0:
        lo, hi = 1e-3, 1e3
    else:
        lo, hi = wn.min() / (2 * np.pi), wn.max() / (2 * np.pi)
    lo, hi = lo / 10 ** decades, hi * 10 ** decades
    if sys.isdtime(strict=True):
        hi = min(hi, 0.5 / sys.dt * 0.999)
    return lo, hi


def _grid(sys, f_min, f_max, n):
    lo, hi = default_frequency_range(sys)
    f_min = lo if f_min is None else f_min
    f_max = hi if f_max is None else f_max
    if not (0 < f_min < f_max):
        raise ValueError(f"need 0 < f_min < f_max, got f_min={f_min}, f_max={f_max}")
    return np.logspace(np.log10(f_min), np.log10(f_max), int(n))


def _mag_db_at(sys, f):
    return 20 * np.log10(np.abs(_eval(sys, f))[0])


def _require_stable(sys, what: str, rtol: float = 1e-9) -> None:
    """Raise ValueError if ``sys`` has a pole in the open right half plane (continuous) or
    outside the unit circle (discrete)."""
    poles = np.atleast_1d(np.asarray(sys.poles(), dtype=complex))
    if not poles.size:
        return
    scale = max(1.0, float(np.max(np.abs(poles))))
    if sys.isdtime(strict=True):
        bad = poles[np.abs(poles) > 1.0 + rtol]
    else:
        bad = poles[poles.real > rtol * scale]
    if bad.size:
        p = bad[np.argmax(bad.real if not sys.isdtime(strict=True) else np.abs(bad))]
        raise ValueError(f"{what}: the system is unstable (pole at {p:.4g}"
                         f"{' 1/s' if not sys.isdtime(strict=True) else ''}); the frequency "
                         "response of an unstable system is not its behaviour")


def bandwidth(sys: control.LTI | AffineSystem, drop_db: float = 3.0, reference: str = "dc",
              f_min: float | None = None, f_max: float | None = None, n: int = 2000,
              input: int | str | None = None, output: int | str | None = None) -> float:
    """First frequency [Hz] where ``|G|`` falls ``drop_db`` below the reference gain.

    Parameters
    ----------
    sys : LTI system
    drop_db : float
        Drop [dB] > 0. ``3.0`` is the usual "-3 dB" bandwidth; the half-power point is
        ``10 log10 2 = 3.0103`` dB.
    reference : {'dc', 'peak'}
        ``'dc'``: the DC gain (raises if it is zero or infinite, e.g. with an integrator).
        ``'peak'``: the largest ``|G|`` in the range; the bandwidth is then the first frequency
        above the peak where ``|G|`` is ``drop_db`` below it.
    f_min, f_max : float, optional
        Search range [Hz]; default from the poles and zeros (+- 2 decades).
    n : int
        Log-grid size before the crossing is refined with Brent's method.
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.

    Raises
    ------
    ValueError
        If ``|G|`` never falls below the threshold in the range, or the system is unstable (its
        frequency response is not what it does: a bandwidth would be a silent wrong answer;
        poles on the stability boundary, e.g. an integrator, are allowed).
    """
    sys = as_lti(sys, input, output)
    if not drop_db > 0:
        raise ValueError(f"drop_db must be > 0, got {drop_db}")
    _require_stable(sys, "bandwidth()")
    f = _grid(sys, f_min, f_max, n)
    mdb = 20 * np.log10(np.abs(_eval(sys, f)))
    if reference == "dc":
        g0 = np.abs(np.asarray(sys.dcgain(), dtype=complex)).item()
        if not np.isfinite(g0) or g0 == 0:
            raise ValueError(f"DC gain is {g0}; use reference='peak' for this system")
        ref = 20 * np.log10(g0)
        start = 0
    elif reference == "peak":
        start = int(np.argmax(mdb))
        ref = -_refine_peak(lambda x: -_mag_db_at(sys, x), f, start)[1]
    else:
        raise ValueError(f"reference must be 'dc' or 'peak', got {reference!r}")
    thr = ref - drop_db
    below = np.nonzero(mdb[start:] < thr)[0]
    if below.size == 0:
        raise ValueError(f"|G| never drops {drop_db} dB below the {reference} gain "
                         f"({ref:.3f} dB) between {f[0]:.4g} and {f[-1]:.4g} Hz")
    k = start + below[0]
    if k == 0:
        raise ValueError(f"|G| is already {drop_db} dB below the {reference} gain at "
                         f"f_min = {f[0]:.4g} Hz; lower f_min")
    g = lambda lf: _mag_db_at(sys, 10 ** lf) - thr
    return float(10 ** scipy.optimize.brentq(g, np.log10(f[k - 1]), np.log10(f[k]), xtol=1e-13))


def phase_at(sys: control.LTI | AffineSystem, f_hz: float | ArrayLike,
             input: int | str | None = None, output: int | str | None = None,
             f_start: float | None = None) -> float | np.ndarray:
    """Phase [deg] at ``f_hz``, unwrapped continuously from low frequency.

    The phase is tracked on a log grid from ``f_start`` (default: 2 decades below the slowest
    pole/zero) so that, e.g., a third-order lag reads -270 deg, not +90 deg. Returns a float for a
    scalar ``f_hz``, else an array.

    Parameters
    ----------
    sys : LTI system
    f_hz : float or array_like
        Frequencies [Hz].
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.
    f_start : float, optional
        Frequency [Hz] the unwrapping starts from.
    """
    sys = as_lti(sys, input, output)
    fq = np.atleast_1d(np.asarray(f_hz, dtype=float))
    lo = default_frequency_range(sys)[0] if f_start is None else f_start
    lo = min(lo, fq.min() / 10)
    grid = np.unique(np.concatenate([np.logspace(np.log10(lo), np.log10(fq.max()), 2000), fq]))
    fr = frequency_response(sys, grid)
    out = np.interp(fq, grid, fr.phase_deg)
    return float(out[0]) if np.ndim(f_hz) == 0 else out


def _refine_peak(neg, f, k):
    """Minimise ``neg(f)`` on log f between the grid neighbours of sample k -> (f, neg(f))."""
    lo, hi = np.log10(f[max(k - 1, 0)]), np.log10(f[min(k + 1, f.size - 1)])
    if hi <= lo:
        return f[k], neg(f[k])
    res = scipy.optimize.minimize_scalar(lambda lf: neg(10 ** lf), bounds=(lo, hi),
                                         method="bounded", options={"xatol": 1e-12})
    best = (10 ** res.x, res.fun)
    return best if best[1] <= neg(f[k]) else (f[k], neg(f[k]))


def _extrema(sys, f_min, f_max, n, min_prominence_db, sign):
    f = np.logspace(np.log10(f_min), np.log10(f_max), int(n))
    mdb = 20 * np.log10(np.abs(_eval(sys, f)))
    idx, _ = scipy.signal.find_peaks(sign * mdb, prominence=min_prominence_db)
    out = []
    for k in idx:
        fk, v = _refine_peak(lambda x: -sign * _mag_db_at(sys, x), f, k)
        out.append((float(fk), float(-sign * v)))
    return out


def resonances(sys: control.LTI | AffineSystem, f_min: float, f_max: float, n: int = 4000,
               min_prominence_db: float = 1.0, input: int | str | None = None,
               output: int | str | None = None) -> list[tuple[float, float]]:
    """Peaks of ``|G|`` between ``f_min`` and ``f_max`` [Hz]: list of ``(f_hz, mag_db)``.

    Local maxima of 20 log10 ``|G|`` on an ``n``-point log grid with a prominence of at least
    ``min_prominence_db``, each refined with a bounded scalar minimisation between its grid
    neighbours. A peak at a range end is not reported.

    Parameters
    ----------
    sys : LTI system
    f_min, f_max : float
        Search range [Hz].
    n : int
        Log-grid size.
    min_prominence_db : float
        Minimum prominence [dB] of a reported peak (``scipy.signal.find_peaks``).
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.
    """
    return _extrema(as_lti(sys, input, output), f_min, f_max, n, min_prominence_db, +1)


def antiresonances(sys: control.LTI | AffineSystem, f_min: float, f_max: float, n: int = 4000,
                   min_prominence_db: float = 1.0, input: int | str | None = None,
                   output: int | str | None = None) -> list[tuple[float, float]]:
    """Dips (anti-resonances) of ``|G|``: list of ``(f_hz, mag_db)``.

    Parameters ``sys``, ``f_min``, ``f_max`` [Hz], ``n``, ``min_prominence_db`` [dB], ``input``
    and ``output`` are as in :func:`resonances` (minima of 20 log10 ``|G|`` instead of maxima).
    """
    return _extrema(as_lti(sys, input, output), f_min, f_max, n, min_prominence_db, -1)


def margins(loop_sys: control.LTI | AffineSystem | control.FrequencyResponseData,
            input: int | str | None = None, output: int | str | None = None) -> dict:
    """Gain and phase margins of the loop transfer function ``L`` (negative feedback).

    Wraps ``control.stability_margins``. Returns a dict: ``gain_margin_db`` [dB] (inf if the
    phase never crosses -180 deg), ``phase_margin_deg`` [deg], ``gain_crossover_hz`` [Hz] (where
    ``|L| = 1``, the phase margin's frequency), ``phase_crossover_hz`` [Hz] (where the phase is
    -180 deg, the gain margin's frequency) and ``stability_margin`` (min ``|1 + L|``).

    Parameters
    ----------
    loop_sys : LTI system or FrequencyResponseData
        Loop transfer function L (e.g. controller * plant, or
        :func:`analysis.loop.loop_transfer` of a diagram), or its samples
        (:func:`frequency_response`; python-control interpolates between them).
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.
    """
    L = as_lti(loop_sys, input, output)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    gm_db = np.inf if not np.isfinite(gm) else (20 * np.log10(gm) if gm > 0 else -np.inf)
    nan_or = lambda w: float(w) / (2 * np.pi) if w is not None and np.isfinite(w) else np.nan
    return {"gain_margin_db": float(gm_db), "phase_margin_deg": float(pm),
            "gain_crossover_hz": nan_or(wgc), "phase_crossover_hz": nan_or(wpc),
            "stability_margin": float(sm)}


def output_impedance(sys_velocity_to_force: control.LTI | AffineSystem, motion: str = "position",
                     force_sign: float = 1.0, input: int | str | None = None,
                     output: int | str | None = None) -> control.LTI:
    """Output impedance from the linearization imposed load velocity -> actuator force.

    Convention: ``Z`` relates the force with which the actuator **resists** an imposed motion
    (the force the load/environment must apply to impose it) to that motion,

    - ``motion='position'``: ``Z(s) = F(s)/X(s) = s G(s)`` [N/m] (``V = s X``),
    - ``motion='velocity'``: ``Z(s) = F(s)/V(s) = G(s)`` [N s/m] (mechanical impedance).

    so a spring of stiffness k gives ``Z = +k`` (flat ``|Z|`` at high frequency for a SEA whose
    motor can no longer follow), a mass gives ``|Z| = m w^2``. ``G`` must be the linearization
    whose output is that resisting force -- e.g. a spring's sensed tension
    ``k (x_load - x_motor)``. If the diagram's force output is instead the force acting on the load
    in the load's positive direction (the project's port sign convention, ``-k x`` for a spring),
    pass ``force_sign=-1``.

    Parameters
    ----------
    sys_velocity_to_force : LTI system
        Linearization imposed load velocity [m/s] -> resisting force [N] (see above).
    motion : {'position', 'velocity'}
        Impedance per displacement (N/m) or per velocity (N s/m).
    force_sign : float
        +1 (default) or -1 to flip a force-on-load output into the resisting force.
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.

    Returns
    -------
    LTI system
        ``TransferFunction`` for ``motion='position'``, ``G`` scaled by ``force_sign`` otherwise.
    """
    if isinstance(force_sign, (bool, np.bool_)) or not isinstance(force_sign, (int, float,
                                                                              np.number)) \
            or force_sign not in (1, -1):
        raise ValueError(f"output_impedance(): force_sign = {force_sign!r} is not allowed: must "
                         "be +1 (the output is the force resisting the imposed motion) or -1 (it "
                         "is the force on the load)")
    G = as_lti(sys_velocity_to_force, input, output)
    if motion == "position":
        s = control.tf("s") if not G.isdtime(strict=True) else None
        if s is None:
            raise ValueError("output_impedance(motion='position') needs a continuous-time system")
        Z = force_sign * s * control.tf(G)
        try:  # cancel s against a pole at the origin (a free position state)
            return control.minreal(Z, verbose=False)
        except Exception:
            return Z
    if motion == "velocity":
        return force_sign * G
    raise ValueError(f"motion must be 'position' or 'velocity', got {motion!r}")


def impedance_db(sys: control.LTI | AffineSystem, f_hz: ArrayLike, input: int | str | None = None,
                 output: int | str | None = None) -> np.ndarray:
    """``20 log10 |Z(j 2 pi f)|`` [dB re 1 N/m] (re 1 N m/rad for a rotary impedance).

    Parameters
    ----------
    sys : LTI system
        Impedance ``Z = F/X`` (from :func:`output_impedance`).
    f_hz : array_like
        Frequencies [Hz].
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.
    """
    return frequency_response(sys, f_hz, input, output).mag_db


def apparent_inertia(sys: control.LTI | AffineSystem, f_hz: float | ArrayLike,
                     kind: str = "impedance", input: int | str | None = None,
                     output: int | str | None = None) -> float:
    """Apparent inertia [kg] (rotary: [kg m^2]) felt at the load, from a low-frequency fit.

    ``kind='impedance'``: ``sys`` is ``Z = F/X`` and the least-squares fit of ``|Z| = m w^2``
    over ``f_hz`` gives ``m = sum(|Z| w^2) / sum(w^4)``. ``kind='force_per_accel'``: ``sys`` is
    ``F/A`` and ``m = mean |G|`` over ``f_hz``. Choose ``f_hz`` where the inertia dominates
    (above any stiffness-dominated band, below the first resonance).

    Parameters
    ----------
    sys : LTI system
        ``Z = F/X`` or ``F/A``, as given by ``kind``.
    f_hz : float or array_like
        Fit frequencies [Hz], > 0.
    kind : {'impedance', 'force_per_accel'}
    input, output : int or str, optional
        Channel of a MIMO system (index or label); not needed for SISO.
    """
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if np.any(f <= 0):
        raise ValueError("apparent_inertia: f_hz must be > 0")
    mag = frequency_response(sys, f, input, output).mag
    if kind == "impedance":
        w2 = (2 * np.pi * f) ** 2
        return float(np.sum(mag * w2) / np.sum(w2 * w2))
    if kind == "force_per_accel":
        return float(np.mean(mag))
    raise ValueError(f"kind must be 'impedance' or 'force_per_accel', got {kind!r}")


def minimal_poles(sys: control.LTI | AffineSystem, rtol: float = 1e-6,
                  atol: float = 1e-6) -> np.ndarray:
    """Poles of a SISO system after pole-zero cancellation (the minimal realization's poles).

    A pole ``p`` is dropped when a transmission zero ``z`` (each zero used once) lies within
    ``atol + rtol |p|`` of it: the mode is uncontrollable or unobservable and the input-output map
    never sees it. Works without slycot (``control.minreal`` on a StateSpace needs it). Typical use:
    the neutral mean-pressure mode of a zero-lapped valve, an eigenvalue at 0 that the force never
    sees, which would otherwise make a stable loop look marginal.
    """
    from drake_actuators.params import check_number
    for name, tol in (("rtol", rtol), ("atol", atol)):
        check_number("minimal_poles()", name, tol, positive=True)
    ss = control.ss(as_lti(sys))
    poles = list(np.linalg.eigvals(np.asarray(ss.A))) if ss.nstates else []
    try:
        zeros = list(np.asarray(control.zeros(ss)))
    except Exception:
        zeros = []
    keep = []
    for p in poles:
        d = [abs(p - z) for z in zeros]
        k = int(np.argmin(d)) if d else -1
        if k >= 0 and d[k] <= atol + rtol * abs(p):
            zeros.pop(k)
        else:
            keep.append(p)
    return np.asarray(keep, dtype=complex)
