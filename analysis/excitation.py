"""Frequency response of a *simulated* diagram, measured by stepped-sine excitation.

:func:`analysis.linearization.linearize` needs a diagram that Drake can linearize: continuous state
only, every leaf convertible to ``AutoDiffXd``, an operating point. A sampled-data loop (a 1 kHz
controller on a continuous plant), a float-only controller, or the small-signal behaviour of a
model with friction, contact or saturation is measured here instead, the way a test bench does
it: :func:`simulated_frequency_response` drives one exported input with

    u(t) = u0 + A sin(2 pi f t)          (one run per frequency f, from the operating point)

(or, with ``runs="one"``, every frequency in turn in one run, as a stepped-sine analyser
dwells on each), simulates the diagram with :func:`simulation.simulator.simulate` (the compiled
C++ path by default), discards ``settle_time + settle_periods / f`` seconds of transient, and
fits the next
``periods`` whole periods of the output by least squares with

    y(t) ~ c + p cos(2 pi f t) + q sin(2 pi f t)

(a per-frequency single-bin DFT, exact for a linear system in steady state on whole periods).
The response at f is ``G = (q + j p) / A``: ``G = 1`` when ``y = u - u0``. What the fit leaves
over -- harmonics from friction, saturation or contact, sub-harmonics, quantization, an
unsettled transient -- is reported per frequency as ``fit_residual`` (RMS of the residual over
the RMS of the fitted sinusoid) and ``coherence`` (the fraction of the output's variance about
its mean that the sinusoid at f explains, the single-frequency analogue of scipy.signal's
coherence; 1 for a linear system). The amplitude is part of the result: a nonlinear system's
response is a describing function of the amplitude, not a transfer function.

A vector input whose entries are the excited signal and its successive time derivatives (the
arm-safety reference ``desired`` = [theta_d, dtheta_d, ddtheta_d, dddtheta_d]) is driven with
``derivatives=True``: entry k gets ``A w^k sin(w t + k pi/2)``, the exact k-th derivative.

The result (:class:`ExcitationResponse`) keeps the complex samples, the amplitude and the fit
quality, and converts to python-control (``result.frd``: a ``FrequencyResponseData``, so
``control.bode_plot(result.frd)`` and the FRD algebra work) and to
:class:`analysis.frequency.FrequencyData` (``result.as_frequency_data()``).
:func:`sampled_bandwidth` finds the -3 dB frequency between the measured points.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Mapping

import control
import numpy as np

from drake_actuators.params import check_number

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import ArrayLike
    from pydrake.systems.framework import Diagram

__all__ = ["ExcitationResponse", "simulated_frequency_response", "sampled_bandwidth",
           "fit_sinusoid"]


@dataclass
class ExcitationResponse:
    """Stepped-sine frequency response of a simulated diagram (see the module docstring).

    Attributes
    ----------
    f_hz : ndarray (n,)
        Excitation frequencies [Hz], as given (sorted increasing).
    response : ndarray (n,), complex
        ``G(j w)`` = output phasor / input phasor at each frequency (output units per input unit).
    amplitude : float
        A, the excitation's amplitude [input units] (entry 0 of a ``derivatives`` port).
    input, output : str
        The exported port names; ``input_index``/``output_index`` the entries used.
    operating_point : dict
        ``{"inputs": {...}, "state": ...}``: the constant inputs (the excited one's offset u0
        among them) and the initial state every run starts from.
    coherence : ndarray (n,)
        Fitted sinusoid's power / the output's variance about its mean over the fit window
        (0 ... 1; 1 = all of the output's variation is the linear response at f).
    fit_residual : ndarray (n,)
        RMS of the fit residual / RMS of the fitted sinusoid (``sqrt(1/coherence - 1)``).
    output_mean : ndarray (n,)
        The fitted constant c [output units] (the operating point's output plus any rectified
        offset).
    periods, settle_periods : int
        Whole periods fitted, and discarded before them (after ``settle_time`` [s]).
    steps : ndarray, int
        Integrator steps of each run (one per frequency, or one in all with ``runs="one"``);
        ``wall_time`` [s] the total of the runs.
    derivatives : bool
        Whether the input port carried the excitation's time derivatives.
    runs : {"each", "one"}
        One run per frequency, or all frequencies in one run (see
        :func:`simulated_frequency_response`).
    """

    f_hz: np.ndarray
    response: np.ndarray
    amplitude: float
    input: str
    output: str
    input_index: int = 0
    output_index: int = 0
    operating_point: dict = field(default_factory=dict)
    coherence: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fit_residual: np.ndarray = field(default_factory=lambda: np.zeros(0))
    output_mean: np.ndarray = field(default_factory=lambda: np.zeros(0))
    periods: int = 0
    settle_periods: int = 0
    settle_time: float = 0.0
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    wall_time: float = 0.0
    derivatives: bool = False
    runs: str = "each"

    def __len__(self):
        return self.f_hz.size

    @property
    def omega(self) -> np.ndarray:
        """Excitation frequencies [rad/s]."""
        return 2.0 * np.pi * self.f_hz

    @property
    def mag(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def mag_db(self) -> np.ndarray:
        return 20.0 * np.log10(np.maximum(self.mag, 1e-300))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase [deg], unwrapped along increasing frequency from the first point's principal
        value (a sparse grid can hide a 360 deg turn between two points: space them)."""
        return np.rad2deg(np.unwrap(np.angle(self.response)))

    @property
    def frd(self) -> control.FrequencyResponseData:
        """The samples as a python-control ``FrequencyResponseData`` (omega in rad/s)."""
        return control.FrequencyResponseData(self.response, self.omega,
                                             inputs=[self.input], outputs=[self.output])

    def as_frequency_data(self):
        """The samples as :class:`analysis.frequency.FrequencyData` (what
        :func:`analysis.frequency.frequency_response` returns for a model; itself a
        python-control FRD)."""
        from analysis.frequency import FrequencyData
        return FrequencyData.from_samples(self.f_hz.copy(), self.response.copy(),
                                          name=f"{self.output}/{self.input}")

    def to_dict(self) -> dict:
        """JSON-friendly form (the complex response as ``re``/``im``, plus ``mag_db`` and
        ``phase_deg`` to read); :meth:`from_dict` restores it."""
        return dict(input=self.input, output=self.output, amplitude=self.amplitude,
                    input_index=self.input_index, output_index=self.output_index,
                    derivatives=self.derivatives, f_hz=self.f_hz.tolist(),
                    re=self.response.real.tolist(), im=self.response.imag.tolist(),
                    mag_db=self.mag_db.tolist(), phase_deg=self.phase_deg.tolist(),
                    coherence=self.coherence.tolist(), fit_residual=self.fit_residual.tolist(),
                    output_mean=self.output_mean.tolist(), periods=self.periods,
                    settle_periods=self.settle_periods, settle_time=self.settle_time,
                    steps=[int(s) for s in self.steps], wall_time=self.wall_time,
                    runs=self.runs)

    @classmethod
    def from_dict(cls, d: Mapping) -> "ExcitationResponse":
        """The inverse of :meth:`to_dict` (``operating_point`` is not kept)."""
        return cls(f_hz=np.asarray(d["f_hz"], dtype=float),
                   response=np.asarray(d["re"], dtype=float) + 1j * np.asarray(d["im"],
                                                                                dtype=float),
                   amplitude=float(d["amplitude"]), input=d["input"], output=d["output"],
                   input_index=int(d.get("input_index", 0)),
                   output_index=int(d.get("output_index", 0)),
                   coherence=np.asarray(d.get("coherence", []), dtype=float),
                   fit_residual=np.asarray(d.get("fit_residual", []), dtype=float),
                   output_mean=np.asarray(d.get("output_mean", []), dtype=float),
                   periods=int(d.get("periods", 0)),
                   settle_periods=int(d.get("settle_periods", 0)),
                   settle_time=float(d.get("settle_time", 0.0)),
                   steps=np.asarray(d.get("steps", []), dtype=int),
                   wall_time=float(d.get("wall_time", 0.0)),
                   derivatives=bool(d.get("derivatives", False)),
                   runs=d.get("runs", "each"))


def fit_sinusoid(t: ArrayLike, y: ArrayLike, f_hz: float,
                 weights: ArrayLike | None = None) -> tuple[float, complex, float]:
    """Least-squares fit ``y ~ c + p cos(w t) + q sin(w t)`` (w = 2 pi f_hz).

    Returns ``(c, phasor, residual_rms)`` where ``phasor = p - j q`` is the complex amplitude
    of ``Re(phasor e^{j w t})``. ``t`` [s] and ``y`` are 1-D arrays of the same length (>= 4);
    ``weights`` (> 0, e.g. the time each sample stands for, for non-uniform samples) weight the
    squared residuals and the residual's RMS.
    """
    t = np.asarray(t, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if t.size != y.size or t.size < 4:
        raise ValueError(f"fit_sinusoid: t and y need the same length >= 4, got {t.size} and "
                         f"{y.size}")
    wt = np.ones_like(t) if weights is None else np.asarray(weights, dtype=float).ravel()
    if wt.size != t.size or not np.all(wt > 0):
        raise ValueError("fit_sinusoid: weights must be > 0, one per sample")
    w = 2.0 * np.pi * float(f_hz)
    basis = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    sw = np.sqrt(wt)
    coef, *_ = np.linalg.lstsq(basis * sw[:, None], y * sw, rcond=None)
    r = y - basis @ coef
    return (float(coef[0]), complex(coef[1], -coef[2]),
            float(np.sqrt(np.sum(wt * r ** 2) / np.sum(wt))))


def _whole_int(where, name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{where}: {name} = {value!r} is not allowed: must be an integer >= "
                         f"{minimum}")
    return int(value)


def _port_index(where, what, name, size, index):
    if index is None:
        if size != 1:
            raise ValueError(f"{where}: {what} port {name!r} has {size} entries; choose one with "
                             f"{what}_index=")
        return 0
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < size:
        raise ValueError(f"{where}: {what}_index = {index!r} is not allowed: port {name!r} has "
                         f"entries 0 ... {size - 1}")
    return int(index)


def simulated_frequency_response(diagram: Diagram, input: str, output: str,
                                 f_hz: float | Sequence[float], amplitude: float,
                                 at: Mapping | None = None, *, periods: int = 4,
                                 settle_periods: int = 2, settle_time: float = 0.0,
                                 input_index: int | None = None,
                                 output_index: int | None = None, derivatives: bool = False,
                                 samples_per_period: int = 64, compiled: bool = True,
                                 integrator: str = "runge_kutta3", accuracy: float = 1e-6,
                                 max_step: float | None = None,
                                 divergence_limit: float = 1e12,
                                 runs: str = "each") -> ExcitationResponse:
    """Measure ``output / input`` of the simulated ``diagram`` by stepped sines.

    Parameters
    ----------
    diagram : pydrake Diagram
        With named exported ports (any diagram :func:`simulation.simulator.simulate` runs:
        sampled controllers, float-only leaves, non-smooth laws). Each frequency is one
        ``simulate`` run from the operating point (the diagram is not modified).
    input : str
        Exported vector input to excite.
    output : str
        Exported vector output to measure.
    f_hz : float or sequence of float
        Excitation frequencies [Hz], each > 0 (sorted in the result).
    amplitude : float
        A > 0 [input units]: the sinusoid's amplitude about the operating value of ``input``.
    at : dict, optional
        The operating point, as for :func:`analysis.linearization.linearize`: ``{"inputs": {name:
        constant}, "state": full vector or {subsystem: vector}, "time": t0}``. Inputs not given
        are 0; the excited input oscillates about its value there.
    periods : int
        Whole periods fitted per frequency (>= 1).
    settle_periods : int
        Whole periods discarded first (>= 0), after ``settle_time`` [s] (>= 0): choose them so
        that the slowest closed-loop mode has decayed (the ``coherence`` shows it if not).
    input_index, output_index : int, optional
        Entry of a vector port (required when the port has more than one entry, except
        ``input`` with ``derivatives``).
    derivatives : bool
        The input port holds the excited signal and its successive time derivatives: entry k is
        driven with ``A w^k sin(w t + k pi/2)`` (offset from ``at`` added to each entry).
    samples_per_period : int
        Output samples per period used by the fit (>= 8; the log period is 1/(f x this)).
    compiled : bool
        ``simulate(..., compiled=True)``: the diagram's compilable leaves fused into C++.
    integrator, accuracy, max_step, divergence_limit
        Passed to :func:`simulation.simulator.simulate`; ``max_step`` defaults to 1/20 of the
        (shortest) period.
    runs : {"each", "one"}
        ``"each"``: one run per frequency, each from the operating point, the output logged
        ``samples_per_period`` times per period (the fit is a DFT bin on whole periods).
        ``"one"``: the frequencies one after another in one run (increasing; each segment
        starts at phase 0 where the last one ended and has its own settling), the output logged
        at every integrator step and each sample weighted by the time it stands for: one
        compilation and one simulator set-up instead of one per frequency (what dominates a
        diagram with a large sampled controller), at the price of each segment starting from
        the previous one's motion rather than from rest.

    Returns
    -------
    ExcitationResponse
        Complex response, amplitude, coherence and fit residual per frequency; ``.frd`` for
        python-control.

    Raises
    ------
    ValueError
        Unknown port names, a bad index, a non-positive frequency or amplitude, bad counts or
        operating point keys. ``simulation.simulator.SimulationError`` if a run diverges.
    """
    from pydrake.systems.framework import Diagram

    from simulation.simulator import simulate, vector_input_names, vector_output_names
    where = "simulated_frequency_response()"
    if not isinstance(diagram, Diagram):
        raise TypeError(f"{where} needs a pydrake Diagram, got {type(diagram).__name__}")
    ins, outs = vector_input_names(diagram), vector_output_names(diagram)
    if input not in ins:
        raise ValueError(f"{where}: input = {input!r} is not an exported vector input; the "
                         f"diagram's are {ins}")
    if output not in outs:
        raise ValueError(f"{where}: output = {output!r} is not an exported vector output; the "
                         f"diagram's are {outs}")
    f = np.atleast_1d(np.asarray(f_hz, dtype=object)).ravel()
    if f.size == 0:
        raise ValueError(f"{where}: f_hz is empty: give at least one frequency [Hz]")
    f = np.array(sorted(check_number(where, "f_hz", v, "Hz", positive=True) for v in f))
    amplitude = check_number(where, "amplitude", amplitude, "input units", positive=True)
    periods = _whole_int(where, "periods", periods, 1)
    settle_periods = _whole_int(where, "settle_periods", settle_periods, 0)
    samples_per_period = _whole_int(where, "samples_per_period", samples_per_period, 8)
    settle_time = check_number(where, "settle_time", settle_time, "s")
    if settle_time < 0:
        raise ValueError(f"{where}: settle_time = {settle_time!r} [s] is not allowed: must be "
                         ">= 0")
    accuracy = check_number(where, "accuracy", accuracy, positive=True)
    if max_step is not None:
        max_step = check_number(where, "max_step", max_step, "s", positive=True)
    if runs not in ("each", "one"):
        raise ValueError(f"{where}: runs = {runs!r} is not allowed: must be 'each' or 'one'")
    if derivatives not in (True, False):
        raise ValueError(f"{where}: derivatives = {derivatives!r} must be True or False")
    at = dict(at or {})
    extra = set(at) - {"inputs", "state", "time"}
    if extra:
        raise ValueError(f"{where}: operating point keys must be 'inputs', 'state', 'time'; got "
                         f"{sorted(extra)}")
    u_at = dict(at.get("inputs") or {})
    unknown = [n for n in u_at if n not in ins]
    if unknown:
        raise ValueError(f"{where}: unknown input port(s) {unknown} in at['inputs']; the "
                         f"diagram's exported vector inputs are {ins}")
    t0 = check_number(where, "at['time']", at.get("time", 0.0), "s")
    n_in = diagram.GetInputPort(input).size()
    n_out = diagram.GetOutputPort(output).size()
    if derivatives:
        if input_index not in (None, 0):
            raise ValueError(f"{where}: input_index = {input_index!r} is not allowed with "
                             "derivatives=True (entry k is the k-th derivative)")
        i_in = 0
    else:
        i_in = _port_index(where, "input", input, n_in, input_index)
    i_out = _port_index(where, "output", output, n_out, output_index)
    offset = np.atleast_1d(np.asarray(u_at.get(input, 0.0), dtype=float)).ravel()
    if offset.size == 1:
        offset = np.full(n_in, offset[0])
    if offset.size != n_in or not np.all(np.isfinite(offset)):
        raise ValueError(f"{where}: at['inputs'][{input!r}] must be finite with 1 or {n_in} "
                         f"entries, got {u_at.get(input)!r}")
    constant = {n: u_at.get(n, 0.0) for n in ins if n != input}

    def signal(w):
        if derivatives:
            gains = amplitude * w ** np.arange(n_in)
            phases = np.arange(n_in) * (np.pi / 2.0)
            return lambda tau: gains * np.sin(w * tau + phases)
        e = np.zeros(n_in)
        e[i_in] = amplitude
        return lambda tau: e * math.sin(w * tau)

    # segments: (start, fit from, end) per frequency; "one" chains them in one run
    seg, t_start = [], t0
    for fk in f:
        period = 1.0 / fk
        t_fit = t_start + settle_time + settle_periods * period
        t_end = t_fit + periods * period
        seg.append((t_start, t_fit, t_end))
        if runs == "one":
            t_start = t_end
    sim = dict(integrator=integrator, accuracy=accuracy, divergence_limit=divergence_limit,
               t_start=t0, compiled=compiled, initial_state=at.get("state"))
    wall, steps, fits = 0.0, [], []
    if runs == "each":
        for fk, (ts, tf, te) in zip(f, seg):
            g = signal(2.0 * np.pi * fk)
            c0 = _time.perf_counter()
            res = simulate(diagram, te, inputs={input: lambda t, g=g: offset + g(t - t0),
                                                **constant},
                           log=[output], max_step=max_step if max_step is not None
                           else 1.0 / (20.0 * fk), log_period=1.0 / (fk * samples_per_period),
                           **sim)
            wall += _time.perf_counter() - c0
            steps.append(res.stats.steps if res.stats is not None else -1)
            fits.append((res.time, res.signals[output][:, i_out]))
    else:
        starts = np.array([s_[0] for s_ in seg])
        gs = [signal(2.0 * np.pi * fk) for fk in f]

        def u(t):
            k = max(0, int(np.searchsorted(starts, t, side="right")) - 1)
            return offset + gs[k](t - starts[k])
        c0 = _time.perf_counter()
        res = simulate(diagram, seg[-1][2], inputs={input: u, **constant}, log=[output],
                       max_step=max_step if max_step is not None else 1.0 / (20.0 * f[-1]),
                       log_period=None, **sim)
        wall = _time.perf_counter() - c0
        steps.append(res.stats.steps if res.stats is not None else -1)
        fits = [(res.time, res.signals[output][:, i_out])] * f.size

    resp, coh, res_rel, means = [], [], [], []
    for fk, (ts, tf, te), (t, y) in zip(f, seg, fits):
        period = 1.0 / fk
        keep = (t >= tf - 1e-9 * period) & (t < te - 1e-9 * period)
        if keep.sum() < 4:
            raise RuntimeError(f"{where}: only {int(keep.sum())} samples in the fit window at "
                               f"{fk:g} Hz")
        tk = t[keep]
        if runs == "one":
            # samples at the integrator's steps: each weighted by the time it stands for
            edges = np.concatenate([[tf], 0.5 * (tk[1:] + tk[:-1]), [te]])
            weights = np.diff(edges)
        else:
            weights = None
        c, phasor, r = fit_sinusoid(tk - ts, y[keep], fk, weights=weights)
        # the input is u0 + A sin(w t) = u0 + Re(-j A e^{j w t}): G = phasor / (-j A)
        resp.append(phasor / (-1j * amplitude))
        a_rms = abs(phasor) / math.sqrt(2.0)
        coh.append(a_rms ** 2 / (a_rms ** 2 + r ** 2) if a_rms + r > 0 else 0.0)
        res_rel.append(r / a_rms if a_rms > 0 else math.inf)
        means.append(c)
    op = {"inputs": {input: offset.tolist() if n_in > 1 else float(offset[0]), **constant},
          "state": at.get("state")}
    return ExcitationResponse(f_hz=f, response=np.array(resp, dtype=complex),
                              amplitude=amplitude, input=input, output=output, input_index=i_in,
                              output_index=i_out, operating_point=op, coherence=np.array(coh),
                              fit_residual=np.array(res_rel), output_mean=np.array(means),
                              periods=periods, settle_periods=settle_periods,
                              settle_time=settle_time, steps=np.array(steps, dtype=int),
                              wall_time=wall, derivatives=bool(derivatives), runs=runs)


def sampled_bandwidth(resp: ExcitationResponse, drop_db: float = 3.0,
                      reference: float | None = None) -> float | None:
    """The first frequency [Hz] where ``|G|`` falls ``drop_db`` below ``reference`` (default:
    ``|G|`` at the lowest measured frequency), interpolated linearly in (log f, dB) between the
    two measured points that bracket it; ``None`` if ``|G|`` stays above it up to the highest
    measured frequency (the bandwidth is then above it). ``resp``: an
    :class:`ExcitationResponse`."""
    drop_db = check_number("sampled_bandwidth()", "drop_db", drop_db, "dB", positive=True)
    db = resp.mag_db
    ref = db[0] if reference is None else 20.0 * math.log10(
        check_number("sampled_bandwidth()", "reference", reference, positive=True))
    target = ref - drop_db
    below = np.nonzero(db < target)[0]
    if below.size == 0:
        return None
    k = int(below[0])
    if k == 0:
        raise ValueError(f"sampled_bandwidth(): |G| is already {ref - db[0]:.3g} dB below the "
                         f"reference at the lowest measured frequency {resp.f_hz[0]:g} Hz")
    lf = np.log10(resp.f_hz[k - 1:k + 1])
    x = (target - db[k - 1]) / (db[k] - db[k - 1])
    return float(10.0 ** (lf[0] + x * (lf[1] - lf[0])))
