# Over 800 lines: 272 are docstrings (the sweep API and its faults); the pool is analysis/pool.py.
"""Parameter sweeps: run a function over a grid of points, in parallel, resumable after a crash.

:func:`sweep` calls ``fn(point)`` for every point of a grid (a dict of parameters per point, see
:func:`grid_product`) on an executor -- a process pool by default -- and appends each finished
point to a JSON-lines file as soon as it finishes, one line per point::

    {"key": "...", "params": {...}, "result": ..., "error": null, "seconds": 0.42}

Every line is flushed and ``fsync``-ed before the next one is written, so a crash (power cut, out of
memory, SIGKILL) or a Ctrl-C loses at most the points that were running. Running the same sweep
again with the same ``out_path`` skips every point whose key is already in the file and runs only
the rest, so the file ends with each point exactly once. :func:`load_results` reads the file back.

Faults: ``timeout=`` limits each point's wall time (a point past it is recorded as a
``TimeoutError`` and the sweep goes on); with the default pool a point that kills its worker
process (a segfault, ``os._exit``) is recorded as ``WorkerDied`` under its own key and a new
worker takes over; ``<out_path>.lock`` keeps a second sweep off the same file
(:class:`SweepLockedError` names the holder's pid; a lock left by a dead process is taken over).
The default pool is :mod:`analysis.pool`'s (:func:`analysis.pool.run_tasks` runs any list of tasks
on it, without a results file): its workers die with the sweep's process, even by SIGKILL.

Drake Diagrams, Systems, Contexts and Simulators cannot be pickled: ``fn`` must be a top-level
(importable) function that takes plain parameters and builds its diagram inside the worker, e.g.::

    # my_study.py -- fn at module level, so a process pool pickles it by reference
    def peak_force(point):
        diagram = build_my_arm(actuator=point["actuator"], covering_stiffness=point["k"])
        r = simulate(diagram, 3.0, inputs=..., log=["contact_force"])
        return {"mif": max_abs(r["contact_force"])}

    # (``build_my_arm`` stands for any diagram builder; the diagram is built in the worker)
    results = sweep(peak_force, grid_product(actuator=["CEA", "SEA"], k=np.linspace(5e3, 5e4, 10)),
                    "out/mif_vs_k.jsonl")              # grid order: CEA k0..k9, then SEA k0..k9

The returned :class:`SweepResult` is the list of results in grid order that also knows each
point's parameters: ``results.to_dataframe()`` gives a pandas DataFrame with one row per point and
one column per parameter and per scalar metric (``actuator``, ``k``, ``mif``), and
:func:`analysis.plots.sweep_plot` draws a metric against one or two parameters::

    frame = results.to_dataframe()      # pandas: pip install "drake-actuators[pandas]"
    fig = sweep_plot(results, "mif", x="k", by="actuator")   # one line per actuator
"""

from __future__ import annotations

import concurrent.futures as cf
import errno
import itertools
import json
import math
import os
import signal
import socket
import threading
import time
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Callable

from analysis.pool import WorkerStartError, _error, _failure, check_picklable, pool_run

__all__ = ["sweep", "grid_product", "load_results", "point_key", "SweepResult", "SweepError",
           "SweepLockedError", "SERIAL"]

SERIAL = "serial"
"""Value of ``executor`` that runs the points one after the other in the calling process."""


class SweepError(RuntimeError):
    """The executor failed, not ``fn``: a worker process died, a point could not be sent, ...

    The points finished before the failure are in the results file; re-running the sweep resumes.
    """


class SweepLockedError(SweepError):
    """Another live process is writing the same results file (its lock file is held)."""


# ----------------------------------------------------------------------------------------------
# JSON helpers
# ----------------------------------------------------------------------------------------------

def _json_default(obj):
    """``json`` fallback: numpy scalars and arrays become Python numbers and (nested) lists."""
    if type(obj).__module__ == "numpy" and hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"Object of type {type(obj).__name__} is not JSON serializable")


def _dumps(obj, sort_keys=False) -> str:
    return json.dumps(obj, default=_json_default, sort_keys=sort_keys, separators=(",", ":"))


def point_key(point: Mapping) -> str:
    """Default key of a grid point: its canonical JSON (keys sorted, no spaces).

    Two points get the same key exactly when they hold the same parameters with the same values
    (``1`` and ``1.0`` are different values; numpy scalars count as the Python number they hold).
    """
    return _dumps(dict(point), sort_keys=True)


def _canonical_point(index: int, point) -> str:
    """Canonical JSON of a grid point, or a TypeError naming the point."""
    if not isinstance(point, Mapping):
        raise TypeError(f"grid point {index} is not a dict of parameters: {point!r}")
    names = [k for k in point if not isinstance(k, str)]
    if names:
        raise TypeError(f"grid point {index} {point!r}: parameter names must be strings, got "
                        f"{names!r}")
    try:
        return _dumps(dict(point), sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"grid point {index} is not JSON serialisable: {point!r} ({exc}). Parameter values "
            "must be numbers, strings, booleans, None, or lists/dicts of them (numpy scalars and "
            "arrays are converted); pass a name or an index instead of an object") from None


# ----------------------------------------------------------------------------------------------
# the worker side
# ----------------------------------------------------------------------------------------------

def _run_point(fn: Callable, point: Mapping) -> dict:
    """Run ``fn(point)`` and return ``{"result", "error", "seconds"}``; never raises an Exception.

    The result goes through JSON here, in the worker, so what the caller gets is exactly what a
    resumed sweep reads back from the file (tuples become lists, numpy values Python ones).
    """
    t0 = time.perf_counter()
    try:
        result = fn(point)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - recorded for that point (SystemExit:
        return _failure(exc, t0)            # a Drake assertion); KeyboardInterrupt passes
    try:
        result = json.loads(_dumps(result))
    except (TypeError, ValueError) as exc:
        text = repr(result)
        text = text if len(text) <= 200 else text[:200] + "..."
        err = TypeError(f"fn returned a value that is not JSON serialisable ({exc}): {text}")
        return _failure(err, t0, tb=f"TypeError: {err}\n")
    return {"result": result, "error": None, "seconds": time.perf_counter() - t0}


class _PointTimeout(BaseException):
    """Raised by SIGALRM in a serial sweep when a point exceeds its timeout (a BaseException,
    so ``except Exception`` in fn does not swallow it)."""


def _run_point_serial(fn: Callable, point: Mapping, timeout: float | None) -> dict:
    """:func:`_run_point` in this process; with a timeout, an interval timer (SIGALRM) stops
    the point. Python code is interrupted at its next bytecode; a call stuck in native code is
    interrupted only when it returns to Python."""
    if timeout is None:
        return _run_point(fn, point)

    def on_alarm(signum, frame):
        raise _PointTimeout

    t0 = time.perf_counter()
    old = signal.signal(signal.SIGALRM, on_alarm)
    try:
        try:
            signal.setitimer(signal.ITIMER_REAL, timeout)
            out = _run_point(fn, point)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except _PointTimeout:
        seconds = time.perf_counter() - t0
        out = _error("TimeoutError", f"the point ran longer than timeout = {timeout:g} s "
                     f"(stopped after {seconds:.3g} s)", seconds)
    finally:
        signal.signal(signal.SIGALRM, old)
    return out


# ----------------------------------------------------------------------------------------------
# the results file
# ----------------------------------------------------------------------------------------------

def _parse(data: bytes, source) -> tuple[dict, int | None]:
    """Records of a results file by key (a later line wins), and the byte offset of an unreadable
    last line (a crash while writing it) or None."""
    records: dict[str, dict] = {}
    lines = data.split(b"\n")
    offsets = list(itertools.accumulate((len(line) + 1 for line in lines), initial=0))
    last = max((i for i, line in enumerate(lines) if line.strip()), default=-1)
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            if not (isinstance(rec, dict) and isinstance(rec.get("key"), str)):
                raise ValueError("not a sweep record (a JSON object with a string 'key')")
        except ValueError as exc:  # json.JSONDecodeError and UnicodeDecodeError are ValueErrors
            if i == last:
                warnings.warn(f"{source}: ignoring an incomplete last line {i + 1} (a crash while "
                              f"it was written?): {line[:80]!r}", RuntimeWarning, stacklevel=3)
                return records, offsets[i]
            raise ValueError(f"{source}: line {i + 1} is not a sweep record ({exc}): "
                             f"{line[:80]!r}") from None
        records[rec["key"]] = rec
    return records, None


def load_results(out_path: str | os.PathLike) -> dict[str, dict]:
    """Read a results file written by :func:`sweep`.

    Parameters
    ----------
    out_path : str or os.PathLike
        The JSON-lines file.

    Returns
    -------
    dict
        key -> record ``{"key", "params", "result", "error", "seconds"}``, in file order. If a key
        occurs more than once (a point re-run with ``retry_errors=True``) the later line wins.
        ``error`` is None or ``{"type", "message", "traceback"}``.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If a line other than the last is not a sweep record. An unreadable *last* line (a crash
        while it was being written) is ignored with a RuntimeWarning.
    """
    path = Path(out_path)
    records, _ = _parse(path.read_bytes(), path)
    return records


class _ResultsLog:
    """The results file opened for appending; repairs an incomplete last line on opening."""

    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        # unbuffered, so each record goes to the OS in whole write() calls, then fsync
        self._f = open(path, "a+b", buffering=0)
        try:
            self._f.seek(0)
            data = self._f.read()
            self.records, bad = _parse(data, path)
            if bad is not None:  # drop the partial line, or the next record would be glued to it
                self._f.truncate(bad)
            elif data and not data.endswith(b"\n"):
                self._write(b"\n")
        except BaseException:
            self._f.close()
            raise

    def _write(self, payload: bytes):
        view = memoryview(payload)
        while view:
            n = self._f.write(view)
            view = view[n:]
        os.fsync(self._f.fileno())

    def append(self, record: dict):
        self._write((_dumps(record) + "\n").encode("ascii"))
        self.records[record["key"]] = record

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


_LOCKED_HERE: set[str] = set()  # results files this process holds the lock of
_LOCKED_HERE_GUARD = threading.Lock()


def _describe_holder(text: str) -> str:
    pid, _, host = text.strip().partition(" ")
    if not pid.isdigit():
        return "another process (it has not written its pid yet)"
    return f"process {pid}" + (f" on {host}" if host and host != socket.gethostname() else "")


class _WriterLock:
    """``<results file>.lock``: one writer per results file.

    The lock is a POSIX record lock (``fcntl.lockf``) on the lock file, which the OS releases
    when its process ends however it ends (SIGKILL, a crash), so a lock file left by a dead
    process is simply taken over; the holder's pid and host are written in the file for the
    error message. Record locks are per process and not inherited by forked workers; within
    one process a set of the locked paths does the same job. The lock file is removed when the
    sweep ends.
    """

    def __init__(self, results: Path):
        self.path = results.with_name(results.name + ".lock")
        self.results = results
        self.fd = None
        self._key = os.path.realpath(results)
        with _LOCKED_HERE_GUARD:
            if self._key in _LOCKED_HERE:
                raise SweepLockedError(
                    f"{results} is already being written by another sweep in this process "
                    f"(pid {os.getpid()}, lock file {self.path}): run one sweep per results file "
                    "at a time")
            _LOCKED_HERE.add(self._key)
        try:
            self._acquire()
        except BaseException:
            with _LOCKED_HERE_GUARD:
                _LOCKED_HERE.discard(self._key)
            raise

    def _acquire(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            warnings.warn(f"sweep: no file locking on this platform; {self.results} is not "
                          "protected against a second writer", RuntimeWarning, stacklevel=4)
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(20):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = os.pread(fd, 200, 0).decode("ascii", "replace")
                os.close(fd)
                if isinstance(exc, BlockingIOError) or exc.errno in (errno.EACCES,
                                                                     errno.EAGAIN):
                    raise SweepLockedError(
                        f"{self.results} is being written by another sweep: "
                        f"{_describe_holder(holder)} holds the lock file {self.path}. Run one "
                        "sweep per results file at a time: wait for that one to finish (or stop "
                        "it) and re-run, which resumes; a lock left by a process that has died is "
                        "taken over automatically") from None
                warnings.warn(f"sweep: cannot lock {self.path} ({exc}); {self.results} is not "
                              "protected against a second writer", RuntimeWarning, stacklevel=4)
                return
            try:  # the file we locked may have been removed by a holder that just finished
                same = os.path.samestat(os.stat(self.path), os.fstat(fd))
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()} {socket.gethostname()}\n".encode("ascii", "replace"),
                      0)
            self.fd = fd
            return
        raise SweepError(f"could not lock {self.path}: it was replaced 20 times in a row")

    def release(self):
        if self.fd is not None:
            try:  # remove while still locked, so a process waiting on this file retries
                os.unlink(self.path)
            except FileNotFoundError:
                pass
            os.close(self.fd)  # releases the record lock
            self.fd = None
        with _LOCKED_HERE_GUARD:
            _LOCKED_HERE.discard(self._key)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


# ----------------------------------------------------------------------------------------------
# the result
# ----------------------------------------------------------------------------------------------

_SCALARS = (bool, int, float, str, type(None))


def _flat_metrics(result) -> dict | None:
    """``{column path: value}`` of one result: a dict's entries (nested dicts flattened to
    ``"outer.inner"``), a non-dict result as ``"result"``. None for a failed point (no result)."""
    if result is None:
        return None
    if not isinstance(result, dict):
        return {"result": result}
    flat = {}

    def walk(d, prefix):
        for name, value in d.items():
            path = f"{prefix}{name}"
            if isinstance(value, dict):
                walk(value, path + ".")
            else:
                flat[path] = value

    walk(result, "")
    return flat


class SweepResult(list):
    """What :func:`sweep` returns: the list of results in grid order, one per grid position
    (duplicates included, None where ``fn`` failed), that also knows each position's point.

    It is a ``list`` (compares equal to a plain list of the same results, indexes, iterates and
    JSON-serialises as one); the attributes below describe the positions as :func:`sweep`
    returned them, so :meth:`to_dataframe` refuses a list whose length was changed since.

    Attributes
    ----------
    points : list of dict
        The parameters of each grid position, in the point's own order, as written to the results
        file (read back from JSON: numpy values are Python numbers, tuples are lists).
    errors : list of (dict or None)
        None, or ``{"type", "message", "traceback"}`` for a point whose run failed.
    seconds : list of float
        Wall time of ``fn`` at each position [s] (of the run recorded in the file, which may be
        an earlier sweep's).
    """

    def __init__(self, results=(), points=(), errors=None, seconds=None):
        super().__init__(results)
        self.points = [dict(p) for p in points]
        self.errors = list(errors) if errors is not None else [None] * len(self.points)
        self.seconds = list(seconds) if seconds is not None else [math.nan] * len(self.points)
        if not len(self.points) == len(self.errors) == len(self.seconds) == len(self):
            raise ValueError(f"SweepResult: {len(self)} results, {len(self.points)} points, "
                             f"{len(self.errors)} errors and {len(self.seconds)} times: one of "
                             "each per grid position")

    @property
    def parameters(self) -> list[str]:
        """The parameter names of the points, in order of first appearance."""
        return list(dict.fromkeys(name for p in self.points for name in p))

    def to_dataframe(self, *, meta: bool = False):
        """The sweep as a pandas DataFrame: one row per grid position, one column per parameter
        and per scalar metric.

        Requires pandas (``pip install "drake-actuators[pandas]"``); it is imported here, not by
        :mod:`analysis.sweep`.

        Parameters
        ----------
        meta : bool, keyword-only
            Add the columns ``"error"`` (missing, or ``"<type>: <message>"`` of a failed point) and
            ``"seconds"`` (wall time of ``fn`` [s]).

        Returns
        -------
        pandas.DataFrame
            Index: the grid position (named ``"point"``). Columns: the parameters (every name of
            the points, in order of first appearance; a fixed parameter gives a constant column),
            then the metrics: each entry of a dict result whose values are scalars (numbers,
            strings, booleans, None), nested dicts flattened to ``"outer.inner"``, or
            ``"result"`` for results that are scalars themselves. A metric whose name is also a
            parameter's is called ``"result.<name>"``. Non-scalar values (lists, arrays) are left
            out: they are in the list itself and in :func:`load_results`. A failed point, and a
            metric that is None or missing, is NaN (pandas' missing value).
            ``frame.attrs["parameters"]`` and ``frame.attrs["metrics"]`` list the two kinds of
            column.

        Raises
        ------
        ImportError
            If pandas is not installed.
        ValueError
            If the list's length was changed since :func:`sweep` returned it, or (with ``meta``)
            a parameter is called ``"error"`` or ``"seconds"``.
        """
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("SweepResult.to_dataframe() needs pandas, which drake-actuators "
                              "does not install by default: pip install "
                              "\"drake-actuators[pandas]\" (or pip install pandas)") from exc
        if len(self) != len(self.points):
            raise ValueError(f"SweepResult: {len(self)} results for {len(self.points)} points: "
                             "the list was changed after sweep() returned it")
        params = self.parameters
        flat = [_flat_metrics(r) for r in self]
        paths = list(dict.fromkeys(k for f in flat if f is not None for k in f))
        scalar = [k for k in paths
                  if all(f is None or isinstance(f.get(k), _SCALARS) for f in flat)]
        names = {k: (f"result.{k}" if k in params else k) for k in scalar}
        columns = {p: [pt.get(p) for pt in self.points] for p in params}
        for k in scalar:
            columns[names[k]] = [math.nan if f is None or f.get(k) is None else f[k] for f in flat]
        if meta:
            taken = [c for c in ("error", "seconds") if c in params]
            if taken:
                raise ValueError(f"to_dataframe(meta=True): the parameters {taken} would be "
                                 "overwritten by the meta columns 'error' and 'seconds'")
            columns["error"] = [None if e is None else f"{e.get('type')}: {e.get('message')}"
                                for e in self.errors]
            columns["seconds"] = list(self.seconds)
        frame = pd.DataFrame(columns, index=pd.RangeIndex(len(self), name="point"))
        frame.attrs["parameters"] = params
        frame.attrs["metrics"] = [names[k] for k in scalar]
        return frame


# ----------------------------------------------------------------------------------------------
# the sweep
# ----------------------------------------------------------------------------------------------

def grid_product(**axes: Any) -> list[dict]:
    """Cartesian product of parameter axes, as a list of points (dicts).

    ``grid_product(a=[1, 2], b=["x", "y"])`` gives ``[{"a": 1, "b": "x"}, {"a": 1, "b": "y"},
    {"a": 2, "b": "x"}, {"a": 2, "b": "y"}]``: the first axis varies slowest (``itertools.product``
    order). A value that is a string or not iterable is a fixed parameter (an axis of one value);
    numpy arrays are iterated. An empty axis gives an empty grid; no axes give ``[{}]``.
    """
    names = list(axes)
    values = []
    for name in names:
        v = axes[name]
        if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, Iterable):
            v = [v]
        values.append(list(v))
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _n_workers(executor, max_workers):
    if max_workers is not None:
        return max_workers
    return getattr(executor, "_max_workers", None)  # ProcessPool/ThreadPoolExecutor


def _check_timeout(timeout, executor):
    if timeout is None:
        return None
    ok = not isinstance(timeout, (bool, str, bytes))
    if ok:
        try:
            t = float(timeout)
        except (TypeError, ValueError):
            ok = False
        else:
            ok = math.isfinite(t) and t > 0
    if not ok:
        raise ValueError(f"sweep(): timeout = {timeout!r} [s] is not allowed: must be None (no "
                         "limit) or a finite number of seconds > 0")
    if executor == SERIAL and threading.current_thread() is not threading.main_thread():
        raise ValueError(f"sweep(): timeout with executor={SERIAL!r} needs the main thread (it "
                         "uses SIGALRM); use a process pool (executor=None) in other threads")
    return t


def sweep(fn: Callable[[dict], Any], grid: Iterable[Mapping], out_path: str | os.PathLike,
          executor: Any = None,
          progress: bool = True, max_workers: int | None = None,
          key: Callable[[Mapping], str] | None = None, *, retry_errors: bool = False,
          timeout: float | None = None) -> SweepResult:
    """Run ``fn`` on every point of ``grid`` in parallel, appending each result to ``out_path`` as
    it finishes; a re-run skips what is done.

    Parameters
    ----------
    fn : callable
        ``fn(point) -> result`` with ``point`` a dict of parameters and ``result`` JSON-serialisable
        (a dict, a number, a list, ...; numpy scalars and arrays are converted to Python numbers
        and lists, NaN and inf are written as ``NaN``/``Infinity`` which Python's json reads back).
        For a process executor (the default) ``fn`` must be picklable: a function defined at the
        top level of a module (or of the ``__main__`` script/notebook with the default "fork"
        start method on Linux), not a lambda or a closure. **Drake objects (Diagrams, Systems,
        Contexts, Simulators) are not picklable: fn must build its diagram inside the worker**
        from plain parameters; pass names/numbers in the grid, not systems.
    grid : iterable of dict
        The points; each must be JSON-serialisable (numbers, strings, booleans, None, lists/dicts
        of them; numpy values are converted), else a TypeError names the point. Use
        :func:`grid_product` for a Cartesian product. A point that occurs more than once (same key)
        is run once and its result returned at each position.
    out_path : str or os.PathLike
        JSON-lines results file, created with its parent directories if missing. Each finished point
        is appended as one line ``{"key", "params", "result", "error", "seconds"}`` (``seconds``:
        wall time of fn) and flushed and fsync-ed at once, so a crash loses at most the running
        points. Points whose key is already in the file are not run again; records of other keys
        (e.g. another sweep's) are left alone. Use one file per ``fn``: the key identifies the
        parameters, not the function, so results of a changed ``fn`` would be reused. While the
        sweep runs it holds ``<out_path>.lock`` (see Notes).
    executor : None, "serial", or concurrent.futures.Executor
        None: the sweep's own pool of ``max_workers`` (default ``os.cpu_count()``, never more
        than the points to run) worker processes, started with the platform's default start
        method, each running one point at a time, so that a point that kills its process or runs
        past ``timeout`` is known and recorded (see Notes); the workers are stopped at the end.
        ``"serial"``: run in the calling process, in grid order (for debugging, for unpicklable
        fns, and for a clean traceback from a debugger). Any other executor
        (``ThreadPoolExecutor``, a ``ProcessPoolExecutor`` with your own ``mp_context``, a
        ``dask.distributed`` ``Client.get_executor()`` -- a ``Client`` itself is accepted too) is
        used as given and is *not* shut down.
    progress : bool
        Show a tqdm progress bar (points done of the unique points, errors so far).
    max_workers : int, optional
        Processes of the default pool. With an executor passed in, at most ``2 * max_workers``
        points are submitted at a time (default: twice the pool size for the standard pools,
        everything at once for other executors such as dask's).
    key : callable, optional
        ``key(point) -> str``, a stable id of a point (the same across runs and processes).
        Default :func:`point_key`: the canonical JSON of the sorted parameters.
    retry_errors : bool, keyword-only
        Re-run points whose recorded run raised, timed out or killed its worker. By default they
        are not re-run on resume.
    timeout : float or None, keyword-only
        Wall-clock limit of one point [s], a finite number > 0; default None: no limit (a
        simulation in ``fn`` has its own budgets, see :func:`simulation.simulator.simulate`). A
        point that runs longer is recorded as an error of type ``"TimeoutError"`` and the sweep
        goes on. How it is stopped depends on the executor: the default pool kills the worker
        process (SIGTERM, SIGKILL 2 s later) and starts a new one, so anything works, even a
        point hung in native code; ``"serial"`` interrupts fn with SIGALRM (main thread only;
        native code is interrupted when it returns to Python); with an executor passed in the
        point is abandoned, not stopped -- it keeps its thread or worker until it returns and its
        late result is dropped -- and the time counts from when the executor reports the point
        running, which for a ``ProcessPoolExecutor`` can include a little queueing.

    Returns
    -------
    SweepResult
        The results in grid order (one per grid position, duplicates included), as read back from
        JSON; None for a point whose fn raised. A ``list`` that also holds each position's
        parameters, error and time: :meth:`SweepResult.to_dataframe` makes a pandas DataFrame of
        it (parameters and scalar metrics as columns), :func:`analysis.plots.sweep_plot` a figure.

    Raises
    ------
    SweepLockedError
        Another live process (or another sweep in this process) is writing ``out_path``; the
        message names its pid and the lock file. Nothing was run or written.

    Notes
    -----
    Errors and interruptions:

    - An exception raised by ``fn`` (or a result that is not JSON-serialisable) does not stop the
      sweep: it is recorded for that point as ``"error": {"type", "message", "traceback"}`` (the
      traceback as a string) with ``"result": null``, a RuntimeWarning at the end counts the failed
      points, and the point is **not re-run on resume unless** ``retry_errors=True`` (the new record
      is appended and supersedes the old line in :func:`load_results`).
    - A point that runs past ``timeout`` is recorded the same way with type ``"TimeoutError"``.
    - With the default pool, a point whose worker process dies (a crash in native code, a
      segfault, ``os._exit``, the out-of-memory killer) is recorded under its own key with type
      ``"WorkerDied"`` and a message giving the exit code or signal; a new worker takes over and
      the sweep goes on. A worker that dies before it could take a point (e.g. fn cannot be
      unpickled under the "spawn" start method) stops the sweep with :class:`SweepError`.
    - Ctrl-C (KeyboardInterrupt): the points not yet started are cancelled, the finished ones are
      written, the workers of the default pool are terminated (the points they were running are
      lost and run again on resume), and KeyboardInterrupt is re-raised. With an executor passed
      in, points already running there finish in the background and their results are dropped.
    - A failure of an executor passed in (a ``ProcessPoolExecutor`` whose worker died, fn not
      picklable by the executor, ...) stops the sweep with :class:`SweepError` after writing what
      finished, naming the points that were in flight (such an executor does not say which one
      killed it); re-run to resume, with the default pool to find the point. A
      ProcessPoolExecutor, and the default pool, are checked up front: an fn that cannot be
      pickled raises TypeError before anything runs.

    One writer per ``out_path``: the sweep holds a lock on ``<out_path>.lock`` (a POSIX record
    lock, released by the OS when its process ends, with the holder's pid and host written
    inside) from before it reads the file until it returns. A second sweep on the same file, from
    another process or this one, raises :class:`SweepLockedError` naming the holder's pid; a lock
    file left by a process that died (SIGKILL, a crash) is taken over. The lock file is removed
    at the end.
    """
    points = list(grid)
    keyfn = point_key if key is None else key
    keys: list[str] = []
    positions: list[dict] = []  # the canonical params of each grid position
    unique: dict[str, tuple[Mapping, dict]] = {}  # key -> (point, canonical params), grid order
    for i, point in enumerate(points):
        canonical = _canonical_point(i, point)
        k = canonical if key is None else keyfn(point)
        if not isinstance(k, str):
            raise TypeError(f"key(point) must return a str, got {type(k).__name__} {k!r} for grid "
                            f"point {i} {point!r}")
        keys.append(k)
        params = json.loads(canonical)  # keys sorted: back in the point's own order
        positions.append({name: params[name] for name in point})
        if k not in unique:
            unique[k] = (point, params)

    if isinstance(executor, str):
        if executor != SERIAL:
            raise ValueError(f"executor = {executor!r}: use None (process pool), {SERIAL!r} or a "
                             "concurrent.futures.Executor")
    elif executor is not None:
        if not isinstance(executor, cf.Executor) and hasattr(executor, "get_executor"):
            executor = executor.get_executor()  # a dask.distributed Client
        if not callable(getattr(executor, "submit", None)):
            raise TypeError(f"executor must be None, {SERIAL!r} or a concurrent.futures.Executor, "
                            f"got {type(executor).__name__}")
    if max_workers is not None and (isinstance(max_workers, bool)
                                    or not isinstance(max_workers, int) or max_workers < 1):
        raise ValueError(f"max_workers = {max_workers!r} must be an integer >= 1")
    timeout = _check_timeout(timeout, executor)

    path = Path(out_path)
    with _WriterLock(path), _ResultsLog(path) as log:
        todo = [k for k in unique if k not in log.records
                or (retry_errors and log.records[k].get("error") is not None)]
        if todo:
            if executor == SERIAL:
                _run_serial(fn, unique, todo, log, progress, timeout)
            elif executor is None:
                _run_own_pool(fn, unique, todo, log, progress, max_workers, timeout)
            else:
                _run_parallel(fn, unique, todo, log, progress, executor, max_workers, timeout)
        records = log.records

    failed = [k for k in unique if records[k].get("error") is not None]
    if failed:
        err = records[failed[0]]["error"]
        warnings.warn(f"sweep: {len(failed)} of {len(unique)} points raised (first {failed[0]}: "
                      f"{err.get('type')}: {err.get('message')}); their result is None, the error "
                      f"and traceback are recorded in {path}, and they are not re-run unless "
                      "retry_errors=True", RuntimeWarning, stacklevel=2)
    return SweepResult([records[k].get("result") for k in keys],
                       points=positions,
                       errors=[records[k].get("error") for k in keys],
                       seconds=[records[k].get("seconds", math.nan) for k in keys])


def _record(k, params, out):
    return {"key": k, "params": params, "result": out["result"], "error": out["error"],
            "seconds": out["seconds"]}


def _progress_bar(log, unique, todo, progress):
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread: the default pool forks new workers meanwhile

    return Bar(total=len(unique), initial=len(unique) - len(todo), desc=f"sweep {log.path.name}",
               unit="point", disable=not progress, dynamic_ncols=True)


class _Counter:
    def __init__(self, bar):
        self.bar, self.errors = bar, 0

    def done(self, record):
        if record["error"] is not None:
            self.errors += 1
            self.bar.set_postfix(errors=self.errors, refresh=False)
        self.bar.update(1)


def _run_serial(fn, unique, todo, log, progress, timeout):
    bar = _progress_bar(log, unique, todo, progress)
    count = _Counter(bar)
    try:
        for k in todo:
            point, params = unique[k]
            rec = _record(k, params, _run_point_serial(fn, point, timeout))
            log.append(rec)
            count.done(rec)
    finally:
        bar.close()


def _check_picklable(fn):
    check_picklable(fn, f"define it at the top level of a module, or use executor={SERIAL!r}")


def _run_own_pool(fn, unique, todo, log, progress, max_workers, timeout):
    """The default executor: the pool of :mod:`analysis.pool` (worker processes that run one
    point each at a time, so that a point that kills its worker, or runs past ``timeout``, is
    recorded under its own key; workers that die with this process)."""
    _check_picklable(fn)
    bar = count = None

    def started():  # after the first fork, before tqdm draws anything
        nonlocal bar, count
        bar = _progress_bar(log, unique, todo, progress)
        count = _Counter(bar)

    run = pool_run(fn, todo, lambda k: unique[k][0], max_workers, timeout, runner=_run_point,
                   noun="point", debug=f"run the point with executor={SERIAL!r} to debug it",
                   started=started)
    try:
        for k, out in run:
            rec = _record(k, unique[k][1], out)
            log.append(rec)
            count.done(rec)
    except WorkerStartError as exc:
        raise SweepError(
            f"a worker process of the sweep died before it could take a point ({exc.exit}): "
            f"can fn be unpickled in a new process? {len(log.records)} points are saved in "
            f"{log.path}; re-run to resume (executor={SERIAL!r} runs fn in this process)") \
            from None
    finally:
        run.close()  # Ctrl-C or an error: the points running are lost (re-run on resume)
        if bar is not None:
            bar.close()


def _run_parallel(fn, unique, todo, log, progress, executor, max_workers, timeout):
    """An executor passed in by the caller (not shut down here)."""
    if isinstance(executor, cf.ProcessPoolExecutor):
        _check_picklable(fn)
    n = _n_workers(executor, max_workers)
    window = 2 * n if n else len(todo)

    pending: dict[cf.Future, str] = {}
    started: dict[cf.Future, tuple[float, float]] = {}  # first seen running: monotonic, perf
    queue = iter(todo)
    bar = count = None

    def fill():
        while len(pending) < window:
            k = next(queue, None)
            if k is None:
                return
            pending[executor.submit(_run_point, fn, unique[k][0])] = k

    def write(k, out):
        rec = _record(k, unique[k][1], out)
        log.append(rec)
        count.done(rec)

    def wait():
        if timeout is None:
            return cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)[0]
        now = time.monotonic()
        for fut in pending:
            if fut not in started and (fut.running() or fut.done()):
                started[fut] = (now, time.perf_counter())
        ends = [started[f][0] + timeout for f in pending if f in started]
        wait_s = min(ends) - now if ends else math.inf
        if len(ends) < len(pending):
            wait_s = min(wait_s, 0.05)  # poll for points that start running
        done = cf.wait(list(pending), timeout=max(0.0, wait_s),
                       return_when=cf.FIRST_COMPLETED)[0]
        now = time.monotonic()
        for fut in list(pending):
            if fut not in done and fut in started and now - started[fut][0] >= timeout:
                k = pending.pop(fut)
                fut.cancel()
                seconds = time.perf_counter() - started.pop(fut)[1]
                write(k, _error("TimeoutError", f"the point ran longer than timeout = "
                                f"{timeout:g} s (abandoned after {seconds:.3g} s: the executor "
                                "passed in cannot stop it, its late result is dropped)", seconds))
        return done

    try:
        fill()  # before tqdm draws anything
        bar = _progress_bar(log, unique, todo, progress)
        count = _Counter(bar)
        while pending:
            done = wait()
            for fut in done:
                if fut not in pending:
                    continue
                k = pending[fut]
                if fut.cancelled():
                    raise SweepError(f"point {k} was cancelled by the executor (was it shut "
                                     "down?)")
                exc = fut.exception()
                if isinstance(exc, KeyboardInterrupt):
                    raise KeyboardInterrupt from exc
                if exc is not None:
                    flight = list(pending.values())
                    names = ", ".join(flight[:5]) + (", ..." if len(flight) > 5 else "")
                    raise SweepError(
                        f"the executor failed: {type(exc).__name__}: {exc}, with "
                        f"{len(flight)} point(s) in flight ({names}); it does not say which "
                        f"point caused it. {len(log.records)} points are saved in {log.path}; "
                        "re-run to resume (the default pool, executor=None, records a point "
                        "that kills its worker as that point's error)") from exc
                del pending[fut]
                started.pop(fut, None)
                write(k, fut.result())
            fill()
    except BaseException:
        for fut in pending:
            fut.cancel()
        if count is not None:  # keep whatever finished meanwhile
            for fut, k in list(pending.items()):
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    try:
                        write(k, fut.result())
                    except Exception:  # noqa: BLE001 - do not mask the original exception
                        pass
        raise
    finally:
        if bar is not None:
            bar.close()
