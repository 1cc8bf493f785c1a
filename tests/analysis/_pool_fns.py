"""Task functions for tests/analysis/test_pool.py (top-level: picklable; no pydrake), and the
process-table helper of the SIGKILL tests (test_pool.py, test_report_kill.py)."""

import os
import threading
import time


class Unpicklable(Exception):
    """An exception that cannot be sent back from a worker (it holds a lock)."""

    def __init__(self, message):
        super().__init__(message)
        self.lock = threading.Lock()


def task(item):
    """``i`` -> ``i * i``; ``"raise"`` -> ValueError; ``"exit"`` -> os._exit(3);
    ``"odd"`` -> Unpicklable; ``("sleep", s)`` -> sleeps s seconds, returns s."""
    if item == "raise":
        raise ValueError("task asked to raise")
    if item == "exit":
        os._exit(3)
    if item == "odd":
        raise Unpicklable("1 and 2")
    if isinstance(item, tuple):
        time.sleep(item[1])
        return item[1]
    time.sleep(0.05)
    return item * item


def nested(n):
    """A task that starts a pool of its own (its workers are grandchildren of the caller)."""
    from analysis.pool import run_tasks
    return [r.value() for r in run_tasks(task, [("sleep", 60.0)] * n, max_workers=n)]


def marked(name, marker):
    """The live (not zombie) processes whose environment holds ``name=marker`` (psutil)."""
    import psutil
    found = []
    for p in psutil.process_iter():
        try:
            if p.environ().get(name) == marker and p.status() != psutil.STATUS_ZOMBIE:
                found.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            pass
    return found
