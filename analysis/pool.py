"""The process pool of :func:`analysis.sweep.sweep`, the report and every other parallel run.

:func:`run_tasks` calls ``fn(item)`` for each item in worker processes of this pool and returns
one :class:`TaskResult` per item in the order they finish::

    from analysis.pool import run_tasks

    for r in run_tasks(simulate_one, ["cea", "sea", "pa"], max_workers=2):
        print(r.item, r.value())          # value(): the result, or the task's exception raised

What the pool guarantees, and a ``concurrent.futures.ProcessPoolExecutor`` does not:

- **A worker that dies is reported under its own task** (``error["type"] == "WorkerDied"``,
  with the exit code or signal: a crash in native code, ``os._exit``, the out-of-memory killer);
  a new worker takes over and the other tasks go on. An exception raised by ``fn`` is likewise
  that task's error (with its traceback), not the end of the pool.
- **A task past** ``timeout`` is stopped by killing its worker (SIGTERM, SIGKILL 2 s later), even
  one hung in native code, and recorded as a ``TimeoutError``.
- **Workers die with their parent**: on Linux every worker asks the kernel for SIGKILL when the
  process that started it ends (``prctl(PR_SET_PDEATHSIG)``), so a parent killed by SIGKILL
  leaves no worker computing (nor writing files) behind it, whatever the worker is doing -- also
  the workers of a pool started inside a worker (the report's papers run sweeps). Elsewhere a
  worker exits when it next talks to its dead parent, and a watch thread checks the parent
  every half second.
- Ctrl-C (or an exception in the caller's ``on_result``) stops the workers at once; the tasks
  that finished were already handed to ``on_result``.

One worker runs one task at a time; the workers are started with the platform's default start
method ("fork" on Linux), so ``fn`` and the items must be picklable (top-level functions; Drake
objects are not: build them inside ``fn``). Results come back pickled.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterable
from typing import Any, Callable

__all__ = ["run_tasks", "TaskResult", "TaskError", "PoolError"]


class PoolError(RuntimeError):
    """The pool failed, not ``fn``: a worker process could not start, a task could not be sent."""


class TaskError(RuntimeError):
    """A task failed without an exception of its own to re-raise: its worker died, it ran past
    the timeout, or its exception could not be sent back. ``error`` is the task's error dict."""

    def __init__(self, message, error=None):
        super().__init__(message)
        self.error = error


# ----------------------------------------------------------------------------------------------
# what a task gives back: {"result", "error", "seconds"}
# ----------------------------------------------------------------------------------------------

def _failure(exc: BaseException, t0: float, tb: str | None = None) -> dict:
    return {"result": None,
            "error": {"type": type(exc).__name__, "message": str(exc),
                      "traceback": tb if tb is not None else traceback.format_exc()},
            "seconds": time.perf_counter() - t0}


def _error(type_name: str, message: str, seconds: float) -> dict:
    """A failure recorded by the pool itself (no traceback in fn: a timeout, a dead worker)."""
    return {"result": None,
            "error": {"type": type_name, "message": message,
                      "traceback": f"{type_name}: {message}\n"},
            "seconds": seconds}


def _run_pickled(fn: Callable, item) -> dict:
    """Run ``fn(item)`` in a worker: the result pickled (bytes), or the error with the exception
    itself pickled in ``"exception"`` when it can be; never raises an Exception."""
    t0 = time.perf_counter()
    try:
        result = fn(item)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - that task's error (SystemExit: a
        out = _failure(exc, t0)             # Drake assertion); KeyboardInterrupt passes
        try:
            out["exception"] = pickle.dumps(exc, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # noqa: BLE001 - the error dict still says what happened
            pass
        return out
    try:
        data = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # noqa: BLE001 - PicklingError, TypeError, AttributeError
        text = repr(result)
        text = text if len(text) <= 200 else text[:200] + "..."
        err = TypeError(f"fn returned a value that cannot be pickled ({exc}): {text}")
        return _failure(err, t0, tb=f"TypeError: {err}\n")
    return {"result": data, "error": None, "seconds": time.perf_counter() - t0}


# ----------------------------------------------------------------------------------------------
# the worker side
# ----------------------------------------------------------------------------------------------

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent(parent_pid: int) -> None:
    """End this worker when the process that started it ends, however it ends (SIGKILL too):
    Linux's parent-death signal; elsewhere a daemon thread that polls the parent pid."""
    armed = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl
            armed = False
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:  # pragma: no cover - not Linux
        def watch():
            while os.getppid() == parent_pid:
                time.sleep(0.5)
            os._exit(1)
        threading.Thread(target=watch, name="pool-parent-watch", daemon=True).start()


def _worker_main(conn, fn, inherited=(), runner=_run_pickled, parent_pid=None):
    """A worker process: runs one task at a time, sent by the parent as ``(key, item)``, as
    ``runner(fn, item)``; replies ``("done", key, out)``. The parent alone handles Ctrl-C;
    SIGTERM (the parent stopping this worker) ends it at once, whatever the parent's handler
    was; the parent's death ends it too (:func:`_die_with_parent`). ``inherited``: the parent's
    ends of the workers' pipes, copied here by fork; closed, so that this worker (and the
    others) see end-of-file when the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent_pid is not None:
        _die_with_parent(parent_pid)
    for c in inherited:
        c.close()
    try:
        conn.send(("ready", os.getpid()))
        while True:
            msg = conn.recv()
            if msg is None:
                return
            k, item = msg
            try:
                out = runner(fn, item)
            except KeyboardInterrupt:  # raised by fn itself: stop the run, as in the parent
                conn.send(("interrupt", k, None))
                return
            conn.send(("done", k, out))
    except (EOFError, OSError):  # the parent is gone (killed): nothing to report to, exit
        return


# ----------------------------------------------------------------------------------------------
# the parent side
# ----------------------------------------------------------------------------------------------

_STOP_GRACE = 2.0  # s from SIGTERM to SIGKILL when a worker of the pool is stopped


def _exit_text(code) -> str:
    if code is None:
        return "it did not exit"
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def check_picklable(fn, hint: str) -> None:
    """TypeError (ending with ``hint``) if ``fn`` cannot be pickled for a worker process."""
    try:
        pickle.dumps(fn)
    except Exception as exc:  # noqa: BLE001 - PicklingError, AttributeError, TypeError
        raise TypeError(f"fn {fn!r} cannot be pickled for a process pool ({exc}); {hint}") \
            from None


class _Worker:
    """One process of the pool and the task it runs (``key``, ``started``)."""

    def __init__(self, ctx, fn, others=(), runner=_run_pickled):
        self.conn, child = ctx.Pipe(duplex=True)
        # a forked worker gets copies of the parent's pipe ends (its own and the other
        # workers'): it closes them, or no worker would see end-of-file when the parent dies
        inherited = [self.conn, *(w.conn for w in others if not w.conn.closed)] \
            if ctx.get_start_method() == "fork" else []
        self.proc = ctx.Process(target=_worker_main,
                                args=(child, fn, inherited, runner, os.getpid()),
                                name="pool-worker")
        self.proc.start()
        child.close()
        self.ready = False
        self.key = None
        self.started = None  # time.monotonic() and time.perf_counter() at the send
        self.t0 = None

    def send(self, k, item):
        self.conn.send((k, item))
        self.key, self.started, self.t0 = k, time.monotonic(), time.perf_counter()

    def receive(self):
        """``("done", key, out)``, ``("interrupt", key, None)``, ``("dead", None, exit code)``
        or None (still running)."""
        while True:
            try:
                if not self.conn.poll():
                    break
                msg = self.conn.recv()
            except (EOFError, OSError):
                return "dead", None, self.exit_code()
            if msg[0] == "ready":
                self.ready = True
                continue
            return msg
        if not self.proc.is_alive():
            return "dead", None, self.exit_code()
        return None

    def exit_code(self):
        self.proc.join(timeout=_STOP_GRACE)
        return self.proc.exitcode

    def stop(self):
        """SIGTERM, then SIGKILL if it is still there after the grace time."""
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=_STOP_GRACE)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join(timeout=_STOP_GRACE)
        self.conn.close()


class WorkerStartError(PoolError):
    """A worker died before it could take a task (``exit``: how it ended)."""

    def __init__(self, exit_text):
        super().__init__(f"a worker process of the pool died before it could take a task "
                         f"({exit_text}): can fn be unpickled in a new process?")
        self.exit = exit_text


def pool_run(fn, todo, item_of, max_workers=None, timeout=None, runner=_run_pickled,
             noun="task", debug="run it in this process to debug it", started=None):
    """The pool's one loop: a generator of ``(key, out)`` for each key of ``todo`` in the order
    the tasks finish, ``out = runner(fn, item_of(key))`` run in a worker (``{"result", "error",
    "seconds"}``), or the pool's own ``WorkerDied`` / ``TimeoutError`` error for that key.

    ``noun`` and ``debug`` word the pool's error messages (``"point"``, how to debug it);
    ``started()`` is called once the first workers are started (before it, nothing may start a
    thread that a fork would copy). Raises :class:`WorkerStartError` if a worker dies before it
    could take a task and KeyboardInterrupt if ``fn`` raised it in a worker. Closing the
    generator (or an exception, Ctrl-C) stops every worker (the tasks running are lost).
    """
    ctx = multiprocessing.get_context()
    n = min(max_workers or os.cpu_count() or 1, len(todo))
    queue = iter(todo)
    workers: list[_Worker] = []

    def assign(w):
        k = next(queue, None)
        if k is not None:
            w.send(k, item_of(k))

    def take(w):
        k = w.key
        w.key = w.started = w.t0 = None
        return k

    try:
        for _ in range(n):
            workers.append(_Worker(ctx, fn, workers, runner))
            assign(workers[-1])
        if started is not None:
            started()
        while True:
            busy = [w for w in workers if w.key is not None]
            if not busy:
                break
            wait_s = None
            if timeout is not None:
                wait_s = max(0.0, min(w.started for w in busy) + timeout - time.monotonic())
            multiprocessing.connection.wait([w.conn for w in busy] + [w.proc.sentinel
                                                                      for w in busy], wait_s)
            for i, w in enumerate(workers):
                if w.key is None:
                    continue
                msg = w.receive()
                if msg is not None and msg[0] == "done":
                    yield take(w), msg[2]
                    assign(w)
                elif msg is not None and msg[0] == "interrupt":
                    raise KeyboardInterrupt
                elif msg is not None:  # died
                    w.stop()
                    if not w.ready:
                        raise WorkerStartError(_exit_text(msg[2]))
                    out = _error(
                        "WorkerDied", f"the worker process (pid {w.proc.pid}) running this {noun} "
                        f"died without returning a result: {_exit_text(msg[2])} (a crash in "
                        f"native code, os._exit, the out-of-memory killer, ...); {debug}",
                        time.perf_counter() - w.t0)
                    k = take(w)
                    workers[i] = _Worker(ctx, fn, workers, runner)
                    yield k, out
                    assign(workers[i])
                elif timeout is not None and time.monotonic() - w.started >= timeout:
                    seconds = time.perf_counter() - w.t0
                    w.stop()
                    out = _error(
                        "TimeoutError", f"the {noun} ran longer than timeout = {timeout:g} s "
                        f"(stopped after {seconds:.3g} s; its worker process, pid {w.proc.pid}, "
                        "was killed)", seconds)
                    k = take(w)
                    workers[i] = _Worker(ctx, fn, workers, runner)
                    yield k, out
                    assign(workers[i])
        for w in workers:  # normal end: ask them to exit
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in workers:
            w.proc.join(timeout=_STOP_GRACE)
    finally:
        for w in workers:  # Ctrl-C, an error, the generator closed: stop what runs
            w.stop()


# ----------------------------------------------------------------------------------------------
# the public entry point
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass
class TaskResult:
    """One finished task of :func:`run_tasks`.

    Attributes
    ----------
    index : int
        The item's position in ``items``.
    item
        The item itself.
    result
        What ``fn(item)`` returned (None if it failed).
    error : dict or None
        None, or ``{"type", "message", "traceback"}``: the exception ``fn`` raised (its
        traceback in the worker), ``"WorkerDied"`` (the worker process ended without a result;
        the message gives the exit code or signal) or ``"TimeoutError"``.
    seconds : float
        Wall time of the task [s].
    exception : BaseException or None
        The exception ``fn`` raised, sent back from the worker (None if it could not be pickled,
        or if the task did not raise).
    """

    index: int
    item: Any
    result: Any = None
    error: dict | None = None
    seconds: float = math.nan
    exception: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    def value(self):
        """The result; or raise the task's exception (its worker traceback as ``__cause__``), or
        :class:`TaskError` when there is none to raise (a dead worker, a timeout)."""
        if self.error is None:
            return self.result
        err = self.error
        remote = TaskError(f"task {self.index} ({_short(self.item)}) failed in its worker:\n"
                           f"{err.get('traceback') or ''}", err)
        if self.exception is not None:
            raise self.exception from remote
        raise TaskError(f"task {self.index} ({_short(self.item)}): {err.get('type')}: "
                        f"{err.get('message')}", err)


def _short(item) -> str:
    text = repr(item)
    return text if len(text) <= 80 else text[:80] + "..."


def run_tasks(fn: Callable[[Any], Any], items: Iterable, max_workers: int | None = None, *,
              timeout: float | None = None,
              on_result: Callable[[TaskResult], Any] | None = None) -> list[TaskResult]:
    """Run ``fn(item)`` for every item in the pool's worker processes (see the module docstring).

    Parameters
    ----------
    fn : callable
        ``fn(item) -> result``; picklable (a top-level function), as are the items and results.
    items : iterable
        The tasks' arguments, sent to the workers in this order.
    max_workers : int, optional
        Worker processes (default ``os.cpu_count()``, never more than the items).
    timeout : float, keyword-only, optional
        Wall-clock limit of one task [s]: a task past it is stopped (its worker killed) and
        reported with a ``"TimeoutError"`` error.
    on_result : callable, keyword-only, optional
        Called with each :class:`TaskResult` as it finishes, in this process; an exception it
        raises (or Ctrl-C while it runs) stops the pool and propagates.

    Returns
    -------
    list of TaskResult
        One per item, in the order they finished (``sorted(..., key=lambda r: r.index)`` for the
        items' order). A task that raised, killed its worker or timed out is reported in its own
        TaskResult (``error``); the others run on. :meth:`TaskResult.value` returns the result
        or raises.

    Raises
    ------
    TypeError
        If ``fn`` or an item cannot be pickled (before anything runs).
    PoolError
        If a worker process dies before it can take a task (``fn`` cannot be unpickled in it).
    KeyboardInterrupt
        Ctrl-C, or ``fn`` raised it: the workers are stopped first.
    """
    items = list(items)
    if max_workers is not None and (isinstance(max_workers, bool)
                                    or not isinstance(max_workers, int) or max_workers < 1):
        raise ValueError(f"max_workers = {max_workers!r} must be an integer >= 1")
    if timeout is not None and not (isinstance(timeout, (int, float))
                                    and not isinstance(timeout, bool)
                                    and math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"timeout = {timeout!r} [s] must be None or a finite number > 0")
    if not items:
        return []
    check_picklable(fn, "define it at the top level of a module")
    for i, item in enumerate(items):
        try:
            pickle.dumps(item)
        except Exception as exc:  # noqa: BLE001
            raise TypeError(f"item {i} ({_short(item)}) cannot be pickled for a process pool "
                            f"({exc})") from None
    done = []
    run = pool_run(fn, range(len(items)), items.__getitem__, max_workers, timeout)
    try:
        for i, out in run:
            r = TaskResult(i, items[i], error=out["error"], seconds=out["seconds"])
            if out["error"] is None:
                r.result = pickle.loads(out["result"])
            elif out.get("exception") is not None:
                try:
                    r.exception = pickle.loads(out["exception"])
                except Exception:  # noqa: BLE001 - the error dict is still there
                    pass
            done.append(r)
            if on_result is not None:
                on_result(r)
    finally:
        run.close()  # stops the workers if we leave early
    return done
