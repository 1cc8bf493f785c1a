"""The reproduce CLI under faults: a bad --out fails before any work, SIGTERM ends the run like
Ctrl-C (rows done so far written, marked interrupted, exit code 130), an old report in the
folder never survives a new run."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from analysis.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("make_bad", ["file", "missing_parent_file"])
def test_bad_out_is_one_line_and_exit_2(tmp_path, capsys, make_bad):
    f = tmp_path / "a_file"
    f.write_text("x")
    out = f if make_bad == "file" else f / "sub"
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "leal_junior_2016", "--out", str(out)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--out" in err and "not a writable folder" in err


def test_sigterm_writes_the_rows_done_marks_interrupted_and_exits_130(tmp_path):
    out, marker = tmp_path / "report", tmp_path / "started"
    out.mkdir()
    (out / "report.md").write_text("an old, complete-looking report")
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from analysis.reproduce import registry, report
        n = [0]
        def slow(c, ws):
            n[0] += 1
            open({str(marker)!r}, "w").close()
            if n[0] > 2:
                time.sleep(60)
            return registry.Row(c, registry.Outcome(c.published), "reproduced")
        report.evaluate = slow
        from analysis.cli import main
        sys.exit(main(["reproduce", "leal_junior_2016", "--out", {str(out)!r}, "--quiet",
                       "--no-figures", "--jobs", "1"]))
    """))
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.Popen([sys.executable, str(script)], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not marker.exists() and time.time() - t0 < 120:
        time.sleep(0.1)
    assert marker.exists(), p.communicate(timeout=5)
    assert not (out / "report.md").exists()          # the old report is gone at the start
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "interrupted" in stdout
    data = json.loads((out / "report.json").read_text())
    assert data["interrupted"] is True and len(data["rows"]) == 2
    assert "**Interrupted**" in (out / "report.md").read_text()
    assert not list(out.glob("*.tmp"))                # written through a temporary + rename
