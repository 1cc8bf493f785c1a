"""analysis.pool.run_tasks: the sweep's process pool for any list of tasks (issue 26 item 3).

Every task is reported (completion order, pickled results); a task that raises or kills its
worker is reported under its own item while the others finish; the workers die with their
parent, also when it is SIGKILLed in the middle of a task, grandchildren included.
"""

import importlib
import os
import signal
import subprocess
import sys
import textwrap
import time
import uuid
from pathlib import Path

import psutil
import pytest

from analysis.pool import PoolError, TaskError, TaskResult, run_tasks
from tests.analysis import _pool_fns as fns

ROOT = Path(__file__).resolve().parents[2]


def test_every_task_is_reported_with_its_result_in_completion_order():
    seen = []
    done = run_tasks(fns.task, [("sleep", 0.6), 2, 3, 4], max_workers=2, on_result=seen.append)
    assert seen == done and all(isinstance(r, TaskResult) for r in done)
    assert done[-1].index == 0, "the long task should finish last"
    by_index = sorted(done, key=lambda r: r.index)
    assert [r.value() for r in by_index] == [0.6, 4, 9, 16]
    assert [r.item for r in by_index] == [("sleep", 0.6), 2, 3, 4]
    assert all(r.ok and r.error is None and r.seconds > 0 for r in done)
    assert run_tasks(fns.task, []) == []


def test_a_task_that_raises_and_a_worker_that_dies_are_reported_under_their_own_task():
    items = [1, "raise", 2, "exit", 3, "odd", 4]
    done = {r.index: r for r in run_tasks(fns.task, items, max_workers=2)}
    assert sorted(done) == list(range(len(items)))
    assert [done[i].value() for i in (0, 2, 4, 6)] == [1, 4, 9, 16]  # the others finished
    raised = done[1]
    assert raised.error["type"] == "ValueError" and "task asked to raise" in \
        raised.error["traceback"]
    with pytest.raises(ValueError, match="task asked to raise") as info:
        raised.value()  # the task's own exception, its worker traceback as the cause
    assert isinstance(info.value.__cause__, TaskError)
    assert "Traceback" in str(info.value.__cause__)
    died = done[3]
    assert died.error["type"] == "WorkerDied" and "exit code 3" in died.error["message"]
    assert died.result is None and died.exception is None
    with pytest.raises(TaskError, match="WorkerDied"):
        died.value()
    odd = done[5]  # raised an exception that cannot be sent back: its error dict is kept
    assert odd.error["type"] == "Unpicklable" and odd.exception is None
    with pytest.raises(TaskError, match="Unpicklable: 1 and 2"):
        odd.value()


def test_timeout_bad_arguments_and_errors_of_the_callback():
    done = run_tasks(fns.task, [("sleep", 30.0), 5], max_workers=2, timeout=1.0)
    by_index = {r.index: r for r in done}
    assert by_index[0].error["type"] == "TimeoutError" and by_index[1].value() == 25
    with pytest.raises(TypeError, match="cannot be pickled"):
        run_tasks(lambda x: x, [1])
    with pytest.raises(TypeError, match="item 1"):
        run_tasks(fns.task, [1, lambda: 0])
    with pytest.raises(ValueError, match="max_workers"):
        run_tasks(fns.task, [1], max_workers=0)
    with pytest.raises(ValueError, match="timeout"):
        run_tasks(fns.task, [1], timeout=float("nan"))

    def stop(r):
        raise KeyboardInterrupt  # e.g. Ctrl-C while the caller handles a result

    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_tasks(fns.task, [1, ("sleep", 60.0)], max_workers=2, on_result=stop)
    assert time.monotonic() - t0 < 20, "the running task was not stopped"
    assert not [c for c in psutil.Process().children() if c.status() != psutil.STATUS_ZOMBIE]
    assert issubclass(PoolError, RuntimeError)


def test_the_sweep_runs_on_the_same_pool():
    sweep_module = importlib.import_module("analysis.sweep")
    assert sweep_module.pool_run is importlib.import_module("analysis.pool").pool_run


def marked(marker):
    return fns.marked("POOL_TEST_MARKER", marker)


def wait_for(predicate, seconds, proc=None):
    deadline = time.monotonic() + seconds
    while not predicate():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the process ended early: {proc.communicate()}")
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process table")
def test_sigkill_of_the_parent_ends_workers_and_their_own_workers_at_once():
    """A parent SIGKILLed while its workers (each running a pool of its own) are in the middle
    of a 60 s task: no process of the tree is alive 5 s later."""
    marker = uuid.uuid4().hex
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT)!r})
        from analysis.pool import run_tasks
        from tests.analysis import _pool_fns as fns
        run_tasks(fns.nested, [2, 2], max_workers=2)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE,
                            env=dict(os.environ, POOL_TEST_MARKER=marker))
    # the parent, 2 workers, 2 x 2 grandchildren
    assert wait_for(lambda: len(marked(marker)) == 7, 60, proc), marked(marker)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    assert wait_for(lambda: not marked(marker), 5), f"still running: {marked(marker)}"
