"""SIGKILL of ``reproduce all --jobs 2``: its worker processes (and theirs) end with it, and
nothing more is written to ``--out`` (issue 26 item 3, issue 29: the report runs on the pool of
:mod:`analysis.pool`, whose workers die with their parent)."""

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import psutil
import pytest

from tests.analysis._pool_fns import marked

ROOT = Path(__file__).resolve().parents[2]


def _marked(marker):
    return marked("REPORT_KILL_MARKER", marker)


def _snapshot(folder):
    """(path, size, mtime) of every file under ``folder``."""
    out = set()
    for base, _, files in os.walk(folder):
        for name in files:
            try:
                st = os.stat(os.path.join(base, name))
            except FileNotFoundError:
                continue
            out.add((os.path.join(base, name), st.st_size, st.st_mtime_ns))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process table")
def test_sigkill_of_reproduce_all_leaves_no_worker_and_no_more_writes(tmp_path):
    marker, out = uuid.uuid4().hex, tmp_path / "rep"
    env = dict(os.environ, DRAKE_ACTUATORS_FAST="1", MPLBACKEND="Agg", REPORT_KILL_MARKER=marker,
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "analysis.cli", "reproduce", "all", "--jobs",
                             "2", "--out", str(out), "--quiet"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        cli = psutil.Process(proc.pid)
        deadline = time.monotonic() + 180
        while len([c for c in cli.children() if c.status() != psutil.STATUS_ZOMBIE]) < 2:
            assert proc.poll() is None, proc.communicate()[1][-3000:]
            assert time.monotonic() < deadline, "the two workers did not start in 180 s"
            time.sleep(0.1)
        time.sleep(1.0)  # the workers are computing (their own sweep pools may be starting)
        workers = [p for p in _marked(marker) if p.pid != proc.pid]
        assert len(workers) >= 2
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 5
        while _marked(marker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _marked(marker), f"alive 5 s after the CLI was killed: {_marked(marker)}"
        before = _snapshot(out)
        time.sleep(2.0)
        assert _snapshot(out) == before, "files of --out changed after its workers ended"
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
        for p in _marked(marker):  # the test failed: do not leave them running
            p.kill()
