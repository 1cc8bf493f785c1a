"""Task functions for tests/analysis/test_pool.py: top-level (picklable), no pydrake."""

import os
import time


class Unpicklable(Exception):
    """An exception that cannot be rebuilt from its pickle (its __init__ needs two arguments)."""

    def __init__(self, a, b):
        super().__init__(f"{a} and {b}")


def task(item):
    """``i`` -> ``i * i``; ``"raise"`` -> ValueError; ``"exit"`` -> os._exit(3);
    ``"odd"`` -> Unpicklable; ``("sleep", s)`` -> sleeps s seconds, returns s."""
    if item == "raise":
        raise ValueError("task asked to raise")
    if item == "exit":
        os._exit(3)
    if item == "odd":
        raise Unpicklable(1, 2)
    if isinstance(item, tuple):
        time.sleep(item[1])
        return item[1]
    time.sleep(0.05)
    return item * item


def nested(n):
    """A task that starts a pool of its own (its workers are grandchildren of the caller)."""
    from analysis.pool import run_tasks
    return [r.value() for r in run_tasks(task, [("sleep", 60.0)] * n, max_workers=n)]
