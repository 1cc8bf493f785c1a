"""Measured records for :func:`analysis.identify.identify`: time records, frequency records and
published numbers, as plain data (arrays, a pandas DataFrame, CSV with a JSON beside it).

A record checks what it can alone when it is made (NaN/inf samples that are not masked,
non-increasing or duplicate times, mismatched lengths, bad noise levels); what needs the diagram
(ports, units, the fit horizon) is checked by :func:`check_against` before any simulation. Every
message names the record and the signal.

Port units follow the library's convention (``docs``: one quantity per port, SI units, the
port named after the quantity): :func:`port_unit` reads the unit from the port name's ending
(``motor_angle`` -> rad, ``force_reference`` -> N); a record's stated unit that differs is an
error, a port whose name says no unit is left unchecked (and the fit says so).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

__all__ = ["TimeRecord", "FrequencyRecord", "TargetRecord", "RecordError", "port_unit",
           "same_unit", "INTERPOLATIONS", "INITIAL_STATES"]

INTERPOLATIONS = ("zoh", "linear")
INITIAL_STATES = ("default", "equilibrium", "fit")

# longest endings first: "angular_velocity" before "velocity"
_QUANTITY_UNITS = (
    ("angular_acceleration", "rad/s^2"), ("angular_velocity", "rad/s"), ("volume_flow", "m^3/s"),
    ("mass_flow", "kg/s"), ("acceleration", "m/s^2"), ("velocity", "m/s"), ("angle", "rad"),
    ("position", "m"), ("deflection", "m"), ("torque", "N m"), ("force", "N"),
    ("pressure", "Pa"), ("voltage", "V"), ("current", "A"), ("power", "W"), ("energy", "J"),
)
_DECORATIONS = ("_reference", "_command", "_measured", "_desired", "_estimate")


class RecordError(ValueError):
    """A bad record (the message names the record, the signal and what is wrong)."""


def port_unit(name: str) -> str | None:
    """The SI unit of an exported port from its name (``"motor_angular_velocity"`` ->
    ``"rad/s"``, ``"force_reference"`` -> ``"N"``), or None when the name says none."""
    base = name
    for suffix in _DECORATIONS:
        if base.endswith(suffix):
            base = base[: -len(suffix)]
    for quantity, unit in _QUANTITY_UNITS:
        if base == quantity or base.endswith("_" + quantity) or base.endswith(quantity):
            return unit
    return None


def _norm_unit(u: str) -> str:
    return "".join(ch for ch in u if ch not in " *·^").replace("Nm", "Nm")


def same_unit(a: str, b: str) -> bool:
    """Whether two unit strings are the same unit up to spacing and ``*``/``^`` signs."""
    return _norm_unit(a) == _norm_unit(b)


def _as_2d(name, signal, values, n):
    a = np.asarray(values, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n:
        raise RecordError(f"record {name!r}: signal {signal!r} has {a.shape[0] if a.ndim else 1} "
                          f"samples, the record's time has {n}: the lengths must match")
    return a


def _check_times(name, what, t):
    if t.ndim != 1 or t.size < 2:
        raise RecordError(f"record {name!r}: {what} must be a 1-D array of at least 2 sample "
                          f"times, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise RecordError(f"record {name!r}: {what}[{bad[0]}] = {t[bad[0]]!r} is not finite")
    step = np.diff(t)
    k = np.flatnonzero(step <= 0)
    if k.size:
        i = int(k[0])
        kind = "duplicate" if step[i] == 0 else "decreasing"
        raise RecordError(f"record {name!r}: {what} must be strictly increasing: {kind} times at "
                          f"samples {i} and {i + 1} ({t[i]!r}, {t[i + 1]!r} s)")


@dataclass
class TimeRecord:
    """A measured time record: inputs applied to exported input ports, outputs measured at
    exported output ports.

    Parameters
    ----------
    name : str
        Named in every message and in the fit's tables.
    time : array (N,)
        Sample times [s], strictly increasing.
    outputs : dict
        Exported output port -> samples (N,) or (N, k).
    inputs : dict
        Exported input port -> samples on ``time`` (N,)/(N, k), ``(t_u, u)`` on its own time
        base, or a constant. Every exported vector input of the diagram must be given.
    noise : dict, optional
        Output -> standard deviation of its measurement noise [signal unit]; the residual is
        divided by it. Default: the RMS of the measured signal (the signals are weighted alike
        relative to their size; the fit states it).
    weights : dict, optional
        Output -> weight (1 / noise); not together with ``noise`` for the same signal.
    mask : dict or array of bool, optional
        ``True`` = sample used; one array (N,) for all outputs or per output. Masked samples
        may hold NaN.
    units : dict, optional
        Signal -> unit as measured; checked against the port's unit.
    interpolation : {"zoh", "linear"}
        How inputs are held between their samples.
    initial_state : {"default", "equilibrium", "fit"} or array
        ``"default"``: the diagram's default state (a builder's rest state); ``"equilibrium"``:
        the continuous state at rest under the first input values
        (:func:`analysis.linearization.find_equilibrium`); ``"fit"``: the continuous state is fitted
        with the parameters (named ``"<record>.x0[k]"``); an array: the full state vector, as
        measured.
    """

    name: str
    time: np.ndarray
    outputs: dict
    inputs: dict = field(default_factory=dict)
    noise: dict | None = None
    weights: dict | None = None
    mask: object = None
    units: dict | None = None
    interpolation: str = "zoh"
    initial_state: object = "default"

    def __post_init__(self):
        n = self.name
        if not isinstance(n, str) or not n:
            raise RecordError(f"record name {n!r} is not allowed: must be a non-empty string")
        self.time = np.asarray(self.time, dtype=float)
        _check_times(n, "time", self.time)
        N = self.time.size
        if not self.outputs:
            raise RecordError(f"record {n!r}: no outputs: give at least one measured signal")
        self.outputs = {k: _as_2d(n, k, v, N) for k, v in self.outputs.items()}
        if self.interpolation not in INTERPOLATIONS:
            raise RecordError(f"record {n!r}: interpolation = {self.interpolation!r} is not "
                              f"allowed: must be one of {INTERPOLATIONS}")
        ins = {}
        for k, v in dict(self.inputs or {}).items():
            if isinstance(v, tuple) and len(v) == 2:
                tu = np.asarray(v[0], dtype=float)
                _check_times(n, f"input {k!r} time", tu)
                u = _as_2d(n, k, v[1], tu.size)
                ins[k] = (tu, u)
            elif np.ndim(v) == 0:
                c = float(v)
                if not math.isfinite(c):
                    raise RecordError(f"record {n!r}: input {k!r} = {v!r} is not finite")
                ins[k] = c
            else:
                ins[k] = (self.time, _as_2d(n, k, v, N))
            if not isinstance(ins[k], float):
                bad = np.argwhere(~np.isfinite(ins[k][1]))
                if bad.size:
                    raise RecordError(f"record {n!r}: input {k!r} sample {int(bad[0][0])} is "
                                      f"{float(ins[k][1][tuple(bad[0])])!r}: inputs must be finite "
                                      "(an input cannot be masked)")
        self.inputs = ins
        self.mask = self._masks()
        for k, y in self.outputs.items():
            bad = np.argwhere(~np.isfinite(y) & self.mask[k][:, None])
            if bad.size:
                i = int(bad[0][0])
                raise RecordError(f"record {n!r}: signal {k!r} sample {i} (t = {self.time[i]:g} "
                                  f"s) is {float(y[tuple(bad[0])])!r}: mask it (mask={{{k!r}: ...}}) "
                                  "or remove it")
            if not self.mask[k].any():
                raise RecordError(f"record {n!r}: signal {k!r} has every sample masked")
        self.noise = self._sigmas()
        if isinstance(self.initial_state, str):
            if self.initial_state not in INITIAL_STATES:
                raise RecordError(f"record {n!r}: initial_state = {self.initial_state!r} is not "
                                  f"allowed: must be one of {INITIAL_STATES} or a state vector")
        else:
            x0 = np.asarray(self.initial_state, dtype=float).ravel()
            if not np.all(np.isfinite(x0)):
                raise RecordError(f"record {n!r}: initial_state has non-finite entries")
            self.initial_state = x0
        self.units = dict(self.units or {})
        self.weights = None

    def _masks(self):
        N = self.time.size
        m = self.mask
        if m is None:
            return {k: np.ones(N, bool) for k in self.outputs}
        if isinstance(m, Mapping):
            unknown = [k for k in m if k not in self.outputs]
            if unknown:
                raise RecordError(f"record {self.name!r}: mask names {unknown}, not among the "
                                  f"record's outputs {list(self.outputs)}")
            out = {}
            for k in self.outputs:
                a = np.asarray(m.get(k, np.ones(N, bool)), dtype=bool).ravel()
                if a.size != N:
                    raise RecordError(f"record {self.name!r}: mask of signal {k!r} has {a.size} "
                                      f"entries, the record has {N} samples")
                out[k] = a
            return out
        a = np.asarray(m, dtype=bool).ravel()
        if a.size != N:
            raise RecordError(f"record {self.name!r}: mask has {a.size} entries, the record has "
                              f"{N} samples")
        return {k: a.copy() for k in self.outputs}

    def _sigmas(self):
        noise, weights = dict(self.noise or {}), dict(self.weights or {})
        for what, d in (("noise", noise), ("weights", weights)):
            unknown = [k for k in d if k not in self.outputs]
            if unknown:
                raise RecordError(f"record {self.name!r}: {what} names {unknown}, not among the "
                                  f"record's outputs {list(self.outputs)}")
            for k, v in d.items():
                if not (np.ndim(v) == 0 and math.isfinite(float(v)) and float(v) > 0):
                    raise RecordError(f"record {self.name!r}: {what}[{k!r}] = {v!r} is not "
                                      "allowed: must be a finite number > 0")
        both = sorted(set(noise) & set(weights))
        if both:
            raise RecordError(f"record {self.name!r}: signals {both} have both a noise level and "
                              "a weight: give one")
        out = {}
        for k, y in self.outputs.items():
            if k in noise:
                out[k] = float(noise[k])
            elif k in weights:
                out[k] = 1.0 / float(weights[k])
            else:
                used = y[self.mask[k]]
                rms = float(np.sqrt(np.mean(used ** 2)))
                out[k] = rms if rms > 0 else 1.0
        self._stated_noise = sorted(set(noise) | set(weights))
        return out

    # -- plain data ------------------------------------------------------------------------

    @property
    def n_samples(self) -> int:
        """Used output samples (all outputs, all entries)."""
        return int(sum(self.mask[k].sum() * y.shape[1] for k, y in self.outputs.items()))

    def horizon(self) -> float:
        """The last time at which an output sample is used [s]."""
        return float(max(self.time[self.mask[k]][-1] for k in self.outputs))

    def to_dict(self) -> dict:
        def arr(a):
            return np.asarray(a).tolist()
        ins = {k: (v if isinstance(v, float) else
                   {"time": arr(v[0]), "values": arr(v[1])}) for k, v in self.inputs.items()}
        x0 = self.initial_state
        return {"kind": "time", "name": self.name, "time": arr(self.time),
                "outputs": {k: arr(v) for k, v in self.outputs.items()}, "inputs": ins,
                "noise": {k: self.noise[k] for k in self._stated_noise},
                "mask": {k: arr(v) for k, v in self.mask.items()}, "units": self.units,
                "interpolation": self.interpolation,
                "initial_state": x0 if isinstance(x0, str) else arr(x0)}

    @classmethod
    def from_dict(cls, d: Mapping) -> "TimeRecord":
        ins = {k: (v if not isinstance(v, Mapping) else (v["time"], v["values"]))
               for k, v in d["inputs"].items()}
        x0 = d.get("initial_state", "default")
        outputs = {k: np.asarray(v, dtype=float) for k, v in d["outputs"].items()}
        return cls(name=d["name"], time=d["time"], outputs=outputs, inputs=ins,
                   noise=d.get("noise") or None, mask=d.get("mask"), units=d.get("units"),
                   interpolation=d.get("interpolation", "zoh"), initial_state=x0)

    @classmethod
    def from_dataframe(cls, df, name: str, inputs: Sequence[str], outputs: Sequence[str] | None
                       = None, time: str = "time", **kwargs) -> "TimeRecord":
        """From a pandas DataFrame whose columns are ``time`` and port names, optionally with
        the unit in brackets (``"force [N]"``, as :meth:`to_csv` writes them)."""
        cols = {}
        units = dict(kwargs.pop("units", None) or {})
        for c in df.columns:
            base, unit = _split_header(str(c))
            cols[base] = df[c].to_numpy(dtype=float)
            if unit is not None:
                units[base] = unit
        if time not in cols:
            raise RecordError(f"record {name!r}: no time column {time!r} among {list(cols)}")
        tu = units.pop(time, "s")
        if not same_unit(tu, "s"):
            raise RecordError(f"record {name!r}: the time column is in {tu!r}: must be s")
        missing = [c for c in list(inputs) + list(outputs or []) if c not in cols]
        if missing:
            raise RecordError(f"record {name!r}: columns {missing} are not in the table (its "
                              f"columns: {list(cols)})")
        outputs = list(outputs) if outputs is not None else [
            c for c in cols if c != time and c not in inputs]
        return cls(name=name, time=cols[time], inputs={k: cols[k] for k in inputs},
                   outputs={k: cols[k] for k in outputs}, units=units, **kwargs)

    @classmethod
    def from_csv(cls, path: str | os.PathLike, name: str | None = None,
                 inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None,
                 **kwargs) -> "TimeRecord":
        """From a CSV file whose header names ``time`` and the ports with their units
        (``time [s],voltage [V],force [N]``). The JSON beside it (same name, ``.json``, as
        :meth:`to_csv` writes) gives the inputs, noise levels, mask, interpolation and initial
        state when present; arguments override it."""
        import pandas as pd
        path = Path(path)
        meta = {}
        side = path.with_suffix(".json")
        if side.exists():
            meta = json.loads(side.read_text())
        df = pd.read_csv(path)
        name = name or meta.get("name") or path.stem
        inputs = inputs if inputs is not None else meta.get("inputs", [])
        outputs = outputs if outputs is not None else meta.get("outputs")
        for k in ("noise", "interpolation", "initial_state", "mask"):
            if k in meta and k not in kwargs and meta[k] is not None:
                kwargs[k] = meta[k]
        return cls.from_dataframe(df, name, inputs, outputs, **kwargs)

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the samples as CSV (``time [s]`` and ``port [unit]`` columns; only inputs
        sampled on the record's time) and the rest of the record as JSON beside it."""
        import pandas as pd
        path = Path(path)
        cols = {"time [s]": self.time}
        for k, v in self.inputs.items():
            if isinstance(v, float) or v[0] is not self.time and not np.array_equal(v[0], self.time):
                raise RecordError(f"record {self.name!r}: input {k!r} is not sampled on the "
                                  "record's time; to_csv writes one table (use to_dict)")
        for k, v in list(self.inputs.items()) + list(self.outputs.items()):
            a = v[1] if isinstance(v, tuple) else v
            unit = self.units.get(k) or port_unit(k)
            if a.shape[1] != 1:
                raise RecordError(f"record {self.name!r}: signal {k!r} has {a.shape[1]} entries; "
                                  "to_csv writes scalar signals only")
            cols[f"{k} [{unit}]" if unit else k] = a[:, 0]
        pd.DataFrame(cols).to_csv(path, index=False)
        meta = {"name": self.name, "inputs": list(self.inputs), "outputs": list(self.outputs),
                "noise": {k: self.noise[k] for k in self._stated_noise} or None,
                "interpolation": self.interpolation,
                "mask": {k: v.tolist() for k, v in self.mask.items() if not v.all()} or None,
                "initial_state": (self.initial_state if isinstance(self.initial_state, str)
                                  else self.initial_state.tolist())}
        path.with_suffix(".json").write_text(json.dumps(meta, indent=1))
        return path


def _split_header(c: str):
    c = c.strip()
    if c.endswith("]") and "[" in c:
        i = c.rindex("[")
        return c[:i].strip(), c[i + 1:-1].strip()
    return c, None


@dataclass
class FrequencyRecord:
    """A measured frequency response ``output / input`` between two exported ports.

    Parameters
    ----------
    name : str
    data : control.FrequencyResponseData
        SISO, the frequencies in rad/s (python-control's convention).
    input, output : str
        Exported ports (an entry of a vector port: ``input_index``/``output_index``).
    noise : float
        Relative standard deviation of the measured response: the residuals are
        ``log(G_model / G_data)`` (real part: log magnitude; imaginary part: phase [rad]),
        divided by ``noise`` (default 1: the residual variance is estimated).
    mask : array of bool, optional
    at : dict, optional
        Operating point (as :func:`analysis.linearization.linearize`).
    method : {"linearization", "simulation"}
        The model response: the linearization at ``at``, or
        :func:`analysis.excitation.simulated_frequency_response` with ``amplitude``.
    amplitude : float, optional
        Excitation amplitude of ``method="simulation"``.
    unit : str, optional
        The response's unit (``"N/V"``), checked against ``output``'s unit over ``input``'s.
    """

    name: str
    data: object
    input: str
    output: str
    noise: float = 1.0
    mask: object = None
    at: dict | None = None
    method: str = "linearization"
    amplitude: float | None = None
    unit: str | None = None
    input_index: int = 0
    output_index: int = 0

    def __post_init__(self):
        n = self.name
        if not isinstance(n, str) or not n:
            raise RecordError(f"record name {n!r} is not allowed: must be a non-empty string")
        omega = np.asarray(getattr(self.data, "omega", None), dtype=float)
        try:
            G = np.asarray(self.data.frdata)
        except AttributeError:
            raise RecordError(f"record {n!r}: data must be a control.FrequencyResponseData, got "
                              f"{type(self.data).__name__}") from None
        if G.ndim != 3 or G.shape[:2] != (1, 1):
            raise RecordError(f"record {n!r}: data must be SISO (one input, one output), got "
                              f"{G.shape[:2]}")
        self.omega = omega
        self.response = G[0, 0, :].astype(complex)
        _check_times(n, "data.omega", omega)
        if omega[0] <= 0:
            raise RecordError(f"record {n!r}: frequencies must be > 0, got {omega[0]!r} rad/s")
        m = np.ones(omega.size, bool) if self.mask is None else np.asarray(self.mask, bool).ravel()
        if m.size != omega.size:
            raise RecordError(f"record {n!r}: mask has {m.size} entries, the response has "
                              f"{omega.size} frequencies")
        self.mask = m
        bad = np.flatnonzero(~np.isfinite(self.response) & m)
        if bad.size:
            raise RecordError(f"record {n!r}: response sample {bad[0]} (at {omega[bad[0]]:g} "
                              f"rad/s) is {complex(self.response[bad[0]])!r}: mask it or remove it")
        bad = np.flatnonzero((self.response == 0) & m)
        if bad.size:
            raise RecordError(f"record {n!r}: response sample {bad[0]} is 0: the residual is a "
                              "log-ratio")
        if not (np.ndim(self.noise) == 0 and math.isfinite(self.noise) and self.noise > 0):
            raise RecordError(f"record {n!r}: noise = {self.noise!r} is not allowed: must be a "
                              "finite number > 0")
        if self.method not in ("linearization", "simulation"):
            raise RecordError(f"record {n!r}: method = {self.method!r} is not allowed: must be "
                              "'linearization' or 'simulation'")
        if self.method == "simulation" and not (self.amplitude and self.amplitude > 0):
            raise RecordError(f"record {n!r}: method='simulation' needs amplitude > 0")

    @property
    def f_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    @property
    def n_samples(self) -> int:
        return int(2 * self.mask.sum())

    def to_dict(self) -> dict:
        return {"kind": "frequency", "name": self.name, "omega": self.omega.tolist(),
                "real": self.response.real.tolist(), "imag": self.response.imag.tolist(),
                "input": self.input, "output": self.output, "noise": self.noise,
                "mask": self.mask.tolist(), "at": self.at, "method": self.method,
                "amplitude": self.amplitude, "unit": self.unit,
                "input_index": self.input_index, "output_index": self.output_index}

    @classmethod
    def from_dict(cls, d: Mapping) -> "FrequencyRecord":
        import control
        G = np.asarray(d["real"]) + 1j * np.asarray(d["imag"])
        kw = {k: d[k] for k in ("input", "output", "noise", "mask", "at", "method", "amplitude",
                                "unit", "input_index", "output_index") if k in d}
        return cls(name=d["name"], data=control.frd(G, np.asarray(d["omega"])), **kw)


@dataclass
class TargetRecord:
    """Published (or otherwise known) numbers as one more kind of record: the
    :class:`analysis.fitting.Target` s and ``evaluate(params) -> {target id: model value}``
    (the fitted parameter object in, e.g. a bandwidth out). The residual is calibrate's
    log-ratio (or its hinge for a bound) times ``weights[id]`` (default 1)."""

    name: str
    targets: Sequence
    evaluate: Callable
    weights: dict | None = None

    def __post_init__(self):
        if not self.targets:
            raise RecordError(f"record {self.name!r}: no targets")
        if not callable(self.evaluate):
            raise RecordError(f"record {self.name!r}: evaluate must be callable")
        ids = [t.id for t in self.targets]
        unknown = [k for k in (self.weights or {}) if k not in ids]
        if unknown:
            raise RecordError(f"record {self.name!r}: weights name {unknown}, not among the "
                              f"targets {ids}")

    @property
    def n_samples(self) -> int:
        return len(self.targets)

    def to_dict(self) -> dict:
        fn = self.evaluate
        ref = f"{fn.__module__}:{fn.__qualname__}" if "<" not in fn.__qualname__ else None
        return {"kind": "targets", "name": self.name, "evaluate": ref, "weights": self.weights,
                "targets": [dict(id=t.id, published=t.published, tolerance=t.tolerance,
                                 check=t.check) for t in self.targets]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "TargetRecord":
        from analysis.fitting import Target
        from analysis.identify.model import resolve
        if not d.get("evaluate"):
            raise RecordError(f"record {d['name']!r}: its evaluate function was not a "
                              "module-level function and cannot be restored")
        return cls(d["name"], [Target(**t) for t in d["targets"]], resolve(d["evaluate"]),
                   d.get("weights"))


def record_from_dict(d: Mapping):
    """A record from its :meth:`to_dict` (any kind)."""
    kinds = {"time": TimeRecord, "frequency": FrequencyRecord, "targets": TargetRecord}
    return kinds[d["kind"]].from_dict(d)
