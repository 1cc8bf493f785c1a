"""Start a sweep in a subprocess, for the tests that kill or race one."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def spawn_sweep(module, fn, n, sleep, out, max_workers, **popen):
    """``sweep(fn, [{"i": i, "sleep": sleep} for i in range(n)], out, max_workers=...)`` in a
    subprocess (``fn`` named in ``module``, run from the repository root); the ``Popen``, its
    stderr piped (``popen``: further ``Popen`` arguments)."""
    code = ("import sys\nfrom analysis.sweep import sweep\n"
            f"from {module} import {fn}\n"
            f"sweep({fn}, [{{'i': i, 'sleep': {sleep}}} for i in range({n})], sys.argv[1], "
            f"max_workers={max_workers}, progress=False)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-c", code, str(out)], cwd=ROOT, env=env,
                            stderr=subprocess.PIPE, **popen)
