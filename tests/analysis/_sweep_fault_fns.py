"""Grid functions for tests/analysis/test_sweep_faults.py: top-level (picklable), no pydrake."""

import os
import time


def behave(point):
    """``{"i": i}`` -> ``i * i``; ``"sleep"``: sleep that many seconds first (ignoring SIGALRM
    only through Python's own sleep); ``"exit"``: os._exit(1); ``"segv"``: kill itself with
    SIGSEGV; ``"hold"``: a busy loop of that many seconds in Python."""
    if point.get("exit"):
        os._exit(1)
    if point.get("segv"):
        import signal
        os.kill(os.getpid(), signal.SIGSEGV)
    if point.get("sleep"):
        time.sleep(point["sleep"])
    return point["i"] * point["i"]


def swallow_everything(point):
    """Sleep in a loop that catches every Exception (a timeout must still stop it)."""
    end = time.monotonic() + point["sleep"]
    while time.monotonic() < end:
        try:
            time.sleep(0.01)
        except Exception:  # noqa: BLE001 - the point of the test
            pass
    return point["i"]
