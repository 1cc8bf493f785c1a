"""Parameter sweeps: run a function over a grid of points, in parallel, resumable after a crash.

:func:`sweep` calls ``fn(point)`` for every point of a grid (a dict of parameters per point, see
:func:`grid_product`) on an executor -- a process pool by default -- and appends each finished
point to a JSON-lines file as soon as it finishes, one line per point::

    {"key": "...", "params": {...}, "result": ..., "error": null, "seconds": 0.42}

Every line is flushed and ``fsync``-ed before the next one is written, so a crash (power cut, out of
memory, SIGKILL) or a Ctrl-C loses at most the points that were running. Running the same sweep
again with the same ``out_path`` skips every point whose key is already in the file and runs only
the rest, so the file ends with each point exactly once. :func:`load_results` reads the file back.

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
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import os
import pickle
import signal
import time
import traceback
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Callable

__all__ = ["sweep", "grid_product", "load_results", "point_key", "SweepError", "SERIAL"]

SERIAL = "serial"
"""Value of ``executor`` that runs the points one after the other in the calling process."""


class SweepError(RuntimeError):
    """The executor failed, not ``fn``: a worker process died, a point could not be sent, ...

    The points finished before the failure are in the results file; re-running the sweep resumes.
    """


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

def _failure(exc: BaseException, t0: float, tb: str | None = None) -> dict:
    return {"result": None,
            "error": {"type": type(exc).__name__, "message": str(exc),
                      "traceback": tb if tb is not None else traceback.format_exc()},
            "seconds": time.perf_counter() - t0}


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


def _ignore_sigint():
    """Initializer of the default pool: Ctrl-C is handled by the parent, which stops the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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


def load_results(out_path) -> dict[str, dict]:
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


# ----------------------------------------------------------------------------------------------
# the sweep
# ----------------------------------------------------------------------------------------------

def grid_product(**axes) -> list[dict]:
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


def _stop_pool(pool: cf.ProcessPoolExecutor):
    """Cancel what is queued and terminate the workers of a pool we own (points still running are
    lost and re-run on resume)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass
    for p in procs:
        try:
            p.join(timeout=5)
        except Exception:  # noqa: BLE001
            pass


def sweep(fn: Callable[[dict], Any], grid: Iterable[Mapping], out_path, executor=None,
          progress: bool = True, max_workers: int | None = None,
          key: Callable[[Mapping], str] | None = None, *, retry_errors: bool = False) -> list:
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
        pool on Linux), not a lambda or a closure. **Drake objects (Diagrams, Systems, Contexts,
        Simulators) are not picklable: fn must build its diagram inside the worker** from plain
        parameters; pass names/numbers in the grid, not systems.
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
        parameters, not the function, so results of a changed ``fn`` would be reused.
    executor : None, "serial", or concurrent.futures.Executor
        None: a ``ProcessPoolExecutor`` with ``max_workers`` (default ``os.cpu_count()``, never more
        than the points to run) processes, with the platform's default start method; it is shut
        down at the end. ``"serial"``: run in the calling process, in grid order (for debugging,
        for unpicklable fns, and for a clean traceback from a debugger). Any other executor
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
        Re-run points whose recorded run raised. By default they are not re-run on resume.

    Returns
    -------
    list
        The results in grid order (one per grid position, duplicates included), as read back from
        JSON; None for a point whose fn raised.

    Notes
    -----
    Errors and interruptions:

    - An exception raised by ``fn`` (or a result that is not JSON-serialisable) does not stop the
      sweep: it is recorded for that point as ``"error": {"type", "message", "traceback"}`` (the
      traceback as a string) with ``"result": null``, a RuntimeWarning at the end counts the failed
      points, and the point is **not re-run on resume unless** ``retry_errors=True`` (the new record
      is appended and supersedes the old line in :func:`load_results`).
    - Ctrl-C (KeyboardInterrupt): the points not yet started are cancelled, the finished ones are
      written, the workers of the default pool are terminated (the points they were running are
      lost and run again on resume), and KeyboardInterrupt is re-raised. With an executor passed
      in, points already running there finish in the background and their results are dropped.
    - A failure of the executor itself (a worker process killed or crashing in native code, fn not
      picklable by the executor, ...) stops the sweep with :class:`SweepError` after writing what
      finished; re-run to resume, and use ``executor="serial"`` to find a point that kills its
      worker. A ProcessPoolExecutor is checked up front: an fn that cannot be pickled raises
      TypeError before anything runs.

    One sweep at a time per ``out_path``: two processes appending to the same file are not
    coordinated.
    """
    points = list(grid)
    keyfn = point_key if key is None else key
    keys: list[str] = []
    unique: dict[str, tuple[Mapping, dict]] = {}  # key -> (point, canonical params), grid order
    for i, point in enumerate(points):
        canonical = _canonical_point(i, point)
        k = canonical if key is None else keyfn(point)
        if not isinstance(k, str):
            raise TypeError(f"key(point) must return a str, got {type(k).__name__} {k!r} for grid "
                            f"point {i} {point!r}")
        keys.append(k)
        if k not in unique:
            unique[k] = (point, json.loads(canonical))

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

    path = Path(out_path)
    with _ResultsLog(path) as log:
        todo = [k for k in unique if k not in log.records
                or (retry_errors and log.records[k].get("error") is not None)]
        if todo:
            if executor == SERIAL:
                _run_serial(fn, unique, todo, log, progress)
            else:
                _run_parallel(fn, unique, todo, log, progress, executor, max_workers)
        records = log.records

    failed = [k for k in unique if records[k].get("error") is not None]
    if failed:
        err = records[failed[0]]["error"]
        warnings.warn(f"sweep: {len(failed)} of {len(unique)} points raised (first {failed[0]}: "
                      f"{err.get('type')}: {err.get('message')}); their result is None, the error "
                      f"and traceback are recorded in {path}, and they are not re-run unless "
                      "retry_errors=True", RuntimeWarning, stacklevel=2)
    return [records[k].get("result") for k in keys]


def _record(k, params, out):
    return {"key": k, "params": params, "result": out["result"], "error": out["error"],
            "seconds": out["seconds"]}


def _progress_bar(log, unique, todo, progress):
    from tqdm import tqdm
    return tqdm(total=len(unique), initial=len(unique) - len(todo), desc=f"sweep {log.path.name}",
                unit="point", disable=not progress, dynamic_ncols=True)


class _Counter:
    def __init__(self, bar):
        self.bar, self.errors = bar, 0

    def done(self, record):
        if record["error"] is not None:
            self.errors += 1
            self.bar.set_postfix(errors=self.errors, refresh=False)
        self.bar.update(1)


def _run_serial(fn, unique, todo, log, progress):
    bar = _progress_bar(log, unique, todo, progress)
    count = _Counter(bar)
    try:
        for k in todo:
            point, params = unique[k]
            rec = _record(k, params, _run_point(fn, point))
            log.append(rec)
            count.done(rec)
    finally:
        bar.close()


def _run_parallel(fn, unique, todo, log, progress, executor, max_workers):
    own = executor is None
    if own:
        workers = min(max_workers or os.cpu_count() or 1, len(todo))
        executor = cf.ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    if isinstance(executor, cf.ProcessPoolExecutor):
        try:
            pickle.dumps(fn)
        except Exception as exc:  # noqa: BLE001 - PicklingError, AttributeError, TypeError
            if own:
                executor.shutdown()
            raise TypeError(f"fn {fn!r} cannot be pickled for a process pool ({exc}); define it "
                            f"at the top level of a module, or use executor={SERIAL!r}") from None
    n = _n_workers(executor, max_workers)
    window = 2 * n if n else len(todo)

    pending: dict[cf.Future, str] = {}
    queue = iter(todo)
    bar = count = None

    def fill():
        while len(pending) < window:
            k = next(queue, None)
            if k is None:
                return
            pending[executor.submit(_run_point, fn, unique[k][0])] = k

    def write(fut, k):
        rec = _record(k, unique[k][1], fut.result())
        log.append(rec)
        count.done(rec)

    try:
        fill()  # before tqdm starts its monitor thread: the default pool forks here
        bar = _progress_bar(log, unique, todo, progress)
        count = _Counter(bar)
        while pending:
            done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
            for fut in done:
                k = pending[fut]
                if fut.cancelled():
                    raise SweepError(f"point {k} was cancelled by the executor (was it shut "
                                     "down?)")
                exc = fut.exception()
                if isinstance(exc, KeyboardInterrupt):
                    raise KeyboardInterrupt from exc
                if exc is not None:
                    raise SweepError(
                        f"the executor failed on point {k}: {type(exc).__name__}: {exc}. "
                        f"{len(log.records)} points are saved in {log.path}; re-run to resume "
                        f"(executor={SERIAL!r} finds a point that kills its worker)") from exc
                del pending[fut]
                write(fut, k)
            fill()
    except BaseException:
        for fut in pending:
            fut.cancel()
        if count is not None:  # keep whatever finished meanwhile
            for fut, k in list(pending.items()):
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    try:
                        write(fut, k)
                    except Exception:  # noqa: BLE001 - do not mask the original exception
                        pass
        if own:
            _stop_pool(executor)
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True)
