"""analysis.sweep: parallel, resumable parameter sweeps written to a JSON-lines file.

The grid functions live in tests/analysis/_sweep_fns.py (picklable, no pydrake import). Calls are
counted by marker files (one per call, in the directory named by SWEEP_TEST_MARKERS), so "not
recomputed" is checked across processes.
"""

import json
import os
import signal
import threading
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from analysis.sweep import SweepError, grid_product, load_results, point_key, sweep
from tests.analysis import _sweep_fns as fns
from tests.analysis._spawn import spawn_sweep


@pytest.fixture
def markers(tmp_path, monkeypatch):
    d = tmp_path / "markers"
    d.mkdir()
    monkeypatch.setenv(fns.MARKERS, str(d))
    return d


def lines(path):
    return [json.loads(s) for s in Path(path).read_text().splitlines() if s.strip()]


def assert_one_line_per_point(path, grid):
    recs = lines(path)
    keys = [r["key"] for r in recs]
    assert len(keys) == len(set(keys)), "a point was written twice"
    assert set(keys) == {point_key(p) for p in grid}
    for r in recs:
        assert set(r) == {"key", "params", "result", "error", "seconds"}
        assert r["params"] == json.loads(r["key"])
        assert r["seconds"] >= 0
    return recs


def test_grid_product_order_fixed_values_and_edge_cases():
    g = grid_product(a=[1, 2], b=np.array([0.5, 1.5]), name="CEA")
    assert g == [{"a": 1, "b": 0.5, "name": "CEA"}, {"a": 1, "b": 1.5, "name": "CEA"},
                 {"a": 2, "b": 0.5, "name": "CEA"}, {"a": 2, "b": 1.5, "name": "CEA"}]
    assert grid_product() == [{}]
    assert grid_product(a=[], b=[1]) == []
    assert grid_product(a=range(3)) == [{"a": 0}, {"a": 1}, {"a": 2}]


def test_process_pool_results_equal_a_serial_loop_one_line_per_point(tmp_path):
    grid = grid_product(i=range(9))
    out = tmp_path / "new" / "dir" / "run.jsonl"  # parent directories are created
    results = sweep(fns.marked, grid, out, max_workers=2, progress=False)
    loop = [json.loads(json.dumps(fns.marked(p))) for p in grid]
    assert results == loop == [fns.expected(i) for i in range(9)]
    recs = assert_one_line_per_point(out, grid)
    assert all(r["error"] is None for r in recs)
    by_key = load_results(out)
    assert [by_key[point_key(p)]["result"] for p in grid] == loop
    # an identical serial sweep gives identical results
    assert sweep(fns.marked, grid, tmp_path / "serial.jsonl", executor="serial",
                 progress=False) == results


def test_duplicate_points_run_once_and_returned_at_each_position(tmp_path, markers):
    grid = [{"i": 0}, {"i": 1}, {"i": 0}, {"i": 2}, {"i": 1}]
    out = tmp_path / "dup.jsonl"
    r = sweep(fns.marked, grid, out, executor="serial", progress=False)
    assert r == [fns.expected(i) for i in (0, 1, 0, 2, 1)]
    assert fns.calls(markers) == 3
    assert len(assert_one_line_per_point(out, grid)) == 3


def test_resume_after_sigkill_loses_and_duplicates_nothing(tmp_path, markers):
    """A sweep in a subprocess (2 worker processes) is SIGKILLed with its workers part-way; the
    re-run computes only the missing points and the result equals an uninterrupted run."""
    n, sleep = 12, 0.15
    grid = [{"i": i, "sleep": sleep} for i in range(n)]
    out = tmp_path / "crash.jsonl"
    proc = spawn_sweep("tests.analysis._sweep_fns", "marked", n, sleep, out, max_workers=2,
                       start_new_session=True)
    deadline = time.monotonic() + 60
    try:
        while not (out.exists() and out.read_bytes().count(b"\n") >= 4):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the subprocess wrote nothing"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes
        proc.wait()
        proc.stderr.close()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the kill may have cut the last line
        before = set(load_results(out))
    assert 4 <= len(before) < n
    calls_before = fns.calls(markers)

    results = sweep(fns.marked, grid, out, max_workers=2, progress=False)

    with ThreadPoolExecutor(max_workers=n) as pool:  # the uninterrupted run
        clean = sweep(fns.marked, grid, tmp_path / "clean.jsonl", executor=pool, progress=False)
    assert results == clean == [fns.expected(i) for i in range(n)]
    recs = assert_one_line_per_point(out, grid)
    assert all(r["error"] is None for r in recs)
    for p in grid:
        c = fns.calls(markers, p["i"])
        if point_key(p) in before:
            assert c == 2, f"completed point {p} was recomputed"  # once killed run, once clean run
        else:
            assert 2 <= c <= 3  # at most the points that were running at the kill ran twice
    # only the points running at the kill (at most one per worker) were computed twice
    assert fns.calls(markers) - calls_before == (n - len(before)) + n
    assert calls_before - len(before) <= 2


def test_keyboard_interrupt_cancels_keeps_written_and_resumes(tmp_path, markers, monkeypatch):
    grid = [{"i": i, "sleep": 0.2} for i in range(20)]
    out = tmp_path / "ki.jsonl"
    old = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in an interactive run
    try:
        timer = threading.Timer(0.7, os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            sweep(fns.marked, grid, out, max_workers=2, progress=False)
        elapsed = time.monotonic() - t0
        timer.join()
    finally:
        signal.signal(signal.SIGINT, old)
    assert elapsed < 2.0, "pending points were not cancelled / workers not stopped"
    written = load_results(out)
    assert 1 <= len(written) < len(grid)
    assert all(r["result"] == fns.expected(r["params"]["i"]) for r in written.values())
    r = sweep(fns.marked, grid, out, max_workers=2, progress=False)
    assert r == [fns.expected(i) for i in range(20)]
    assert_one_line_per_point(out, grid)
    for p in grid:
        if point_key(p) in written:
            assert fns.calls(markers, p["i"]) == 1


def test_keyboard_interrupt_inside_fn_serial(tmp_path, markers):
    grid = grid_product(i=range(6))
    out = tmp_path / "ki_serial.jsonl"
    with pytest.raises(KeyboardInterrupt):
        sweep(fns.interrupt_at_3, grid, out, executor="serial", progress=False)
    assert sorted(r["params"]["i"] for r in load_results(out).values()) == [0, 1, 2]
    assert sweep(fns.marked, grid, out, executor="serial", progress=False) == \
        [fns.expected(i) for i in range(6)]
    assert [fns.calls(markers, i) for i in range(6)] == [1, 1, 1, 1, 1, 1]
    assert_one_line_per_point(out, grid)


def test_errors_recorded_not_rerun_unless_retry_errors(tmp_path, markers):
    grid = grid_product(i=range(4))
    out = tmp_path / "err.jsonl"
    with ThreadPoolExecutor(2) as pool:
        with pytest.warns(RuntimeWarning, match=r"2 of 4 points raised.*ValueError: odd point 1"):
            r = sweep(fns.fail_odd, grid, out, executor=pool, progress=False)
    assert r == [fns.expected(0), None, fns.expected(2), None]
    rec = load_results(out)[point_key({"i": 3})]
    assert rec["result"] is None
    assert rec["error"]["type"] == "ValueError" and rec["error"]["message"] == "odd point 3"
    assert "Traceback" in rec["error"]["traceback"] and "fail_odd" in rec["error"]["traceback"]
    assert fns.calls(markers) == 4
    with pytest.warns(RuntimeWarning):
        assert sweep(fns.fail_odd, grid, out, executor="serial", progress=False) == r
    assert fns.calls(markers) == 4  # nothing re-run, failures included
    # retry: only the failed points run again; the new record supersedes the old line
    r2 = sweep(fns.marked, grid, out, executor="serial", progress=False, retry_errors=True)
    assert r2 == [fns.expected(i) for i in range(4)]
    assert [fns.calls(markers, i) for i in range(4)] == [1, 2, 1, 2]
    assert len(lines(out)) == 6
    assert all(rec["error"] is None for rec in load_results(out).values())


def test_unserialisable_result_is_a_recorded_error(tmp_path):
    out = tmp_path / "obj.jsonl"
    with pytest.warns(RuntimeWarning, match="not JSON serialisable"):
        assert sweep(fns.unserialisable, [{"i": 0}], out, executor="serial",
                     progress=False) == [None]
    err = load_results(out)[point_key({"i": 0})]["error"]
    assert err["type"] == "TypeError" and "not JSON serialisable" in err["message"]


def test_truncated_last_line_is_ignored_with_a_warning_and_repaired(tmp_path, markers):
    grid = grid_product(i=range(5))
    out = tmp_path / "trunc.jsonl"
    sweep(fns.marked, grid[:4], out, executor="serial", progress=False)
    data = out.read_bytes()
    out.write_bytes(data[:-25])  # a crash in the middle of writing the 4th record
    with pytest.warns(RuntimeWarning, match="incomplete last line 4"):
        assert sorted(r["params"]["i"] for r in load_results(out).values()) == [0, 1, 2]
    with pytest.warns(RuntimeWarning, match="incomplete last line"):
        r = sweep(fns.marked, grid, out, executor="serial", progress=False)
    assert r == [fns.expected(i) for i in range(5)]
    assert [fns.calls(markers, i) for i in range(5)] == [1, 1, 1, 2, 1]
    assert_one_line_per_point(out, grid)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(load_results(out)) == 5  # the file is clean again
    # a valid last line without its newline is kept, and the next record starts on a new line
    out.write_bytes(out.read_bytes().rstrip(b"\n"))
    sweep(fns.marked, grid_product(i=range(6)), out, executor="serial", progress=False)
    assert_one_line_per_point(out, grid_product(i=range(6)))
    # damage anywhere else is not a crash: refuse to guess
    text = out.read_text().splitlines()
    out.write_text("\n".join([text[0], "{oops", *text[1:]]) + "\n")
    with pytest.raises(ValueError, match="line 2 is not a sweep record"):
        load_results(out)


def test_thread_pool_passed_in_is_used_and_not_shut_down(tmp_path):
    grid = grid_product(a=[1.0, 2.0, 3.0], b=[0.5, -2.0])
    with ThreadPoolExecutor(max_workers=3) as pool:
        r = sweep(fns.scaled, grid, tmp_path / "t.jsonl", executor=pool, progress=False)
        assert pool.submit(fns.scaled, {"a": 2, "b": 3}).result() == 6  # still usable
    assert r == [p["a"] * p["b"] for p in grid]


def test_dask_local_cluster_executor(tmp_path):
    # processes=False keeps this test fast (worker processes take ~10 s to start on 2 cores); the
    # same test with processes=True passes too.
    distributed = pytest.importorskip("distributed")
    grid = grid_product(i=range(8))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        out = tmp_path / "dask.jsonl"
        r = sweep(fns.marked, grid, out, executor=client.get_executor(), progress=False)
        assert r == [fns.expected(i) for i in range(8)]
        assert_one_line_per_point(out, grid)
        # a Client is accepted as well; nothing left to run
        assert sweep(fns.marked, grid, out, executor=client, progress=False) == r
        assert client.status == "running"  # not shut down by sweep


def test_grid_validation_errors_name_the_point(tmp_path):
    out = tmp_path / "bad.jsonl"
    with pytest.raises(TypeError, match=r"grid point 1 is not JSON serialisable: \{'f': <object"):
        sweep(fns.scaled, [{"a": 1, "b": 2}, {"f": object()}], out, executor="serial")
    with pytest.raises(TypeError, match="grid point 0 is not a dict"):
        sweep(fns.scaled, [(1, 2)], out, executor="serial")
    with pytest.raises(TypeError, match="key.point. must return a str"):
        sweep(fns.scaled, [{"a": 1, "b": 2}], out, executor="serial", key=lambda p: p["a"])
    with pytest.raises(ValueError, match="executor"):
        sweep(fns.scaled, [{"a": 1, "b": 2}], out, executor="threads")
    with pytest.raises(TypeError, match="cannot be pickled"):
        sweep(lambda p: 0, [{"a": 1}], out, progress=False)
    assert not out.exists() or out.read_text() == ""  # nothing ran
    # an unpicklable fn is fine in-process
    assert sweep(lambda p: p["a"] + 1, [{"a": 1}], out, executor="serial", progress=False) == [2]


def test_numpy_values_custom_key_and_foreign_records(tmp_path, markers):
    out = tmp_path / "shared.jsonl"
    # another sweep's records in the same file: its keys simply do not match, and stay
    sweep(fns.scaled, grid_product(a=[1, 2], b=[3]), out, executor="serial", progress=False)
    grid = [{"i": np.int64(i), "w": np.float64(0.5)} for i in range(3)]
    assert point_key(grid[1]) == point_key({"i": 1, "w": 0.5})
    r = sweep(fns.marked, grid, out, executor="serial", progress=False)
    assert r == [fns.expected(i) for i in range(3)]
    assert len(load_results(out)) == 5
    # a custom key: here the parameter "w" does not change the result, so leave it out of the key
    keyed = tmp_path / "keyed.jsonl"
    key = lambda p: f"i={int(p['i'])}"  # noqa: E731
    sweep(fns.marked, grid, keyed, executor="serial", progress=False, key=key)
    r2 = sweep(fns.marked, [{"i": 1, "w": 9.0}], keyed, executor="serial", progress=False, key=key)
    assert r2 == [fns.expected(1)]
    assert fns.calls(markers, 1) == 2  # once per file, not again for the custom-key re-run
    assert set(load_results(keyed)) == {"i=0", "i=1", "i=2"}


def test_a_dying_worker_of_a_process_pool_passed_in_stops_the_sweep_with_sweep_error(tmp_path):
    # (the default pool records such a point as its own error: tests/analysis/test_sweep_faults.py)
    grid = [{"i": i} for i in range(6)] + [{"i": 99, "exit": True}]
    out = tmp_path / "die.jsonl"
    with ProcessPoolExecutor(max_workers=1) as pool:
        with pytest.raises(SweepError, match="re-run to resume"):
            sweep(fns.exit_if_asked, grid, out, executor=pool, progress=False)
    saved = load_results(out)
    assert set(saved) == {point_key(p) for p in grid[:6]}  # everything before the crash is kept
