"""analysis.sweep under faults: a point past its timeout, a point that kills its worker process,
two writers on one results file, a lock file left by a dead process (issue 16).

The grid functions are in tests/analysis/_sweep_fault_fns.py (picklable, no pydrake import).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from analysis.sweep import SweepLockedError, load_results, point_key, sweep
from tests.analysis import _sweep_fault_fns as fns
from tests.analysis._spawn import spawn_sweep



def records(path):
    """key -> (result, error type or None), read back from the file."""
    return {k: (r["result"], r["error"] and r["error"]["type"])
            for k, r in load_results(path).items()}


def quiet_sweep(*args, **kwargs):
    """sweep() with its 'n of m points raised' RuntimeWarning checked and swallowed."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = sweep(*args, **kwargs)
    return out, [str(w.message) for w in caught]


def test_a_hung_point_is_a_timeout_error_under_its_own_key_and_the_sweep_goes_on(tmp_path):
    grid = [{"i": 0}, {"i": 1, "sleep": 60}, {"i": 2}, {"i": 3}, {"i": 4}]
    out = tmp_path / "hang.jsonl"
    t0 = time.monotonic()
    results, msgs = quiet_sweep(fns.behave, grid, out, max_workers=2, progress=False,
                                timeout=0.5)
    elapsed = time.monotonic() - t0
    assert elapsed < 5, "the hung point was not stopped"
    assert results == [0, None, 4, 9, 16]
    got = records(out)
    assert got == {point_key(p): (p["i"] ** 2, None) for p in grid if "sleep" not in p} | {
        point_key(grid[1]): (None, "TimeoutError")}
    rec = load_results(out)[point_key(grid[1])]
    assert "timeout = 0.5 s" in rec["error"]["message"] and "was killed" in rec["error"]["message"]
    assert 0.5 <= rec["seconds"] < 3
    assert any("1 of 5 points raised" in m and "TimeoutError" in m for m in msgs)
    # not re-run on resume; with retry_errors and a longer timeout it completes
    assert quiet_sweep(fns.behave, grid, out, progress=False, timeout=0.5)[0] == results
    fixed = [dict(p, sleep=0.01) if "sleep" in p else p for p in grid]
    assert sweep(fns.behave, fixed, tmp_path / "fixed.jsonl", progress=False,
                 timeout=5) == [0, 1, 4, 9, 16]


def test_timeout_serial_and_with_an_executor_passed_in(tmp_path):
    grid = [{"i": 0}, {"i": 1, "sleep": 30}, {"i": 2}]
    # serial: SIGALRM stops the point even if fn catches every Exception
    t0 = time.monotonic()
    r, _ = quiet_sweep(fns.swallow_everything, [{"i": 7, "sleep": 30}, {"i": 8, "sleep": 0}],
                       tmp_path / "serial.jsonl", executor="serial", progress=False, timeout=0.3)
    assert r == [None, 8] and time.monotonic() - t0 < 3
    assert records(tmp_path / "serial.jsonl")[point_key({"i": 7, "sleep": 30})] == \
        (None, "TimeoutError")
    # a thread pool cannot stop the thread: the point is abandoned and recorded
    pool = ThreadPoolExecutor(max_workers=2)
    try:
        t0 = time.monotonic()
        r, _ = quiet_sweep(fns.behave, [dict(p, sleep=2.0) if "sleep" in p else p for p in grid],
                           tmp_path / "threads.jsonl", executor=pool, progress=False,
                           timeout=0.4)
        assert time.monotonic() - t0 < 1.5
        assert r == [0, None, 4]
        err = load_results(tmp_path / "threads.jsonl")[point_key({"i": 1, "sleep": 2.0})]["error"]
        assert err["type"] == "TimeoutError" and "abandoned" in err["message"]
    finally:
        pool.shutdown(wait=True)
    assert len(load_results(tmp_path / "threads.jsonl")) == 3  # the late result was dropped


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), True, "10", [1]])
def test_bad_timeout_is_refused_before_anything_runs(tmp_path, bad):
    with pytest.raises(ValueError, match=r"timeout = .* is not allowed: must be None .* > 0"):
        sweep(fns.behave, [{"i": 0}], tmp_path / "t.jsonl", progress=False, timeout=bad)
    assert not (tmp_path / "t.jsonl").exists()


def test_a_point_that_kills_its_worker_is_its_own_error_and_a_rerun_completes(tmp_path):
    first = [{"i": 0}, {"i": 1, "exit": True}, {"i": 2}, {"i": 3, "segv": True}, {"i": 4}]
    out = tmp_path / "die.jsonl"
    results, msgs = quiet_sweep(fns.behave, first, out, max_workers=2, progress=False)
    assert results == [0, None, 4, None, 16]
    got = load_results(out)
    assert {k: r["error"] and r["error"]["type"] for k, r in got.items()} == {
        point_key(first[0]): None, point_key(first[1]): "WorkerDied",
        point_key(first[2]): None, point_key(first[3]): "WorkerDied",
        point_key(first[4]): None}
    assert "exit code 1" in got[point_key(first[1])]["error"]["message"]
    assert "SIGSEGV" in got[point_key(first[3])]["error"]["message"]
    assert any("2 of 5 points raised" in m for m in msgs)
    # a rerun over a larger grid runs only the new points and completes
    grid = first + [{"i": i} for i in range(5, 9)]
    results, _ = quiet_sweep(fns.behave, grid, out, max_workers=2, progress=False)
    assert results == [0, None, 4, None, 16, 25, 36, 49, 64]
    assert len(Path(out).read_text().splitlines()) == 9  # each point once
    # one worker: the dying point is still named, not the one after it
    one = tmp_path / "one.jsonl"
    results, _ = quiet_sweep(fns.behave, [{"i": 5}, {"i": 6, "exit": True}, {"i": 7}], one,
                             max_workers=1, progress=False)
    assert results == [25, None, 49]
    assert records(one)[point_key({"i": 6, "exit": True})] == (None, "WorkerDied")


def _start_holder(out, n=40, sleep=0.1):
    """A sweep in a subprocess, slow enough to be holding the lock for a few seconds."""
    proc = spawn_sweep("tests.analysis._sweep_fault_fns", "behave", n, sleep, out, max_workers=1)
    lock = Path(str(out) + ".lock")
    lines_before = out.read_bytes().count(b"\n") if out.exists() else 0
    deadline = time.monotonic() + 30
    while not (out.exists() and out.read_bytes().count(b"\n") > lines_before):
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the subprocess wrote nothing"
        time.sleep(0.01)
    assert lock.read_text().split()[0] == str(proc.pid)  # it holds the lock while it writes
    return proc


def test_a_second_writer_is_refused_naming_the_file_and_the_holders_pid(tmp_path):
    out = tmp_path / "shared.jsonl"
    proc = _start_holder(out)
    try:
        before = out.read_bytes()
        with pytest.raises(SweepLockedError) as info:
            sweep(fns.behave, [{"i": 100}], out, progress=False)
        msg = str(info.value)
        assert str(out) in msg and f"process {proc.pid}" in msg and f"{out}.lock" in msg
        assert out.read_bytes().startswith(before)  # nothing written, nothing truncated
        assert point_key({"i": 100}) not in out.read_text()
    finally:
        proc.terminate()
        proc.wait()
        proc.stderr.close()
    # in one process: a second sweep (another thread) on the same file is refused too
    inner = tmp_path / "inner.jsonl"
    errors = []

    def second():
        try:
            sweep(fns.behave, [{"i": 1}], inner, executor="serial", progress=False)
        except SweepLockedError as exc:
            errors.append(str(exc))

    started = threading.Event()

    def slow(point):
        started.set()
        time.sleep(0.5)
        return 0

    t = threading.Thread(target=lambda: started.wait(5) and second())
    t.start()
    assert sweep(slow, [{"i": 0}], inner, executor="serial", progress=False) == [0]
    t.join()
    assert len(errors) == 1 and f"pid {os.getpid()}" in errors[0] and str(inner) in errors[0]
    assert not Path(f"{inner}.lock").exists()  # removed at the end


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path):
    out = tmp_path / "stale.jsonl"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    Path(f"{out}.lock").write_text(f"{dead.pid} somehost\n")
    assert sweep(fns.behave, [{"i": 2}, {"i": 3}], out, progress=False) == [4, 9]
    assert not Path(f"{out}.lock").exists()
    # a sweep SIGKILLed while it held the lock: the lock file stays, a rerun takes it over and
    # resumes
    proc = _start_holder(out, n=30, sleep=0.05)
    proc.kill()
    proc.wait()
    proc.stderr.close()
    assert Path(f"{out}.lock").read_text().split()[0] == str(proc.pid)
    grid = [{"i": i, "sleep": 0.05} for i in range(30)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the kill may have cut the last line
        results = sweep(fns.behave, grid, out, max_workers=2, progress=False)
    assert results == [i * i for i in range(30)]
    assert len(load_results(out)) == 32
    assert not Path(f"{out}.lock").exists()
    assert all(json.loads(s)["error"] is None for s in out.read_text().splitlines())


def _children(pid):
    """Pids whose parent is ``pid`` (Linux /proc)."""
    out = []
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(name))
    return out


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_a_killed_sweep_leaves_no_worker_running_and_a_rerun_completes(tmp_path, sig):
    """Only the sweep's own process is signalled (not its group): its workers notice that the
    parent is gone and exit; the rerun takes over the lock and computes only what is missing."""
    out = tmp_path / "killed.jsonl"
    proc = _start_holder(out, n=30, sleep=0.1)
    workers = _children(proc.pid)
    assert workers, "no worker processes found"
    proc.send_signal(getattr(signal, sig))
    proc.wait()
    proc.stderr.close()
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not any(_alive(w) for w in workers), "a worker outlived its sweep"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the kill may have cut the last line
        done = set(load_results(out))
        results = sweep(fns.behave, [{"i": i, "sleep": 0.1} for i in range(30)], out,
                        max_workers=2, progress=False)
    assert 1 <= len(done) < 30
    assert results == [i * i for i in range(30)]
    assert len(load_results(out)) == 30 and not Path(f"{out}.lock").exists()
