"""Run the registered claims and write ``report.md``, ``report.json`` and the figures.

``drake-actuators reproduce [paper|all] --out DIR [--jobs N]`` calls :func:`run`. The report is
one list of named tasks, run by one code path: each paper (its claims, then its figures and
tables) and, for ``all``, the report sections of :data:`SECTIONS` (the benchmark's). With one
job they run in this process in registry order with a progress bar per claim; with more (the
default: one per core) on the process pool of :mod:`analysis.pool` (the sweep's: a worker that
dies is reported under its task, and the workers die with this process, even by SIGKILL),
longest first, and the rows are put back in registry order. Each paper's claims share one
workspace (its cached simulations) either way, so the numbers do not depend on the number of
jobs. Ctrl-C (or SIGTERM through the CLI) stops cleanly and the rows done so far are still
written (marked ``interrupted`` in the JSON).

Row cache: every finished task (a paper's rows with its figures and tables, or the benchmark
section) is written at once to ``DIR/.report-cache/<task>.pkl`` (atomically: a temporary file
and a rename) under a key made of the code version (a hash of every file of the
``drake_actuators``, ``diagrams`` and ``analysis`` packages, and the versions of Python, drake,
numpy, scipy and python-control), the options (``full``, ``figures``) and the task's claim ids.
``run(resume=True)`` (``reproduce --resume``) reuses a task whose cached key matches and whose
figure files are still in ``DIR``, and runs the rest, so a rerun after an interruption continues
where it stopped with the same rows; its ``report.json`` lists the reused tasks in ``resumed``.
Without ``--resume`` (the default) everything is computed again and the cache of the tasks run
is replaced.
"""

from __future__ import annotations

from collections import Counter

import functools
import hashlib
import json
import math
import os
import pickle
import re
import sys
import time
import warnings

import numpy as np

from analysis.benchmark import report_section
from analysis.pool import run_tasks
from analysis.reproduce.registry import (PAPERS, VERDICTS, Row, claims_for, evaluate,
                                         paper_modules)

__all__ = ["run", "write_markdown"]


def _fmt(x):
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    return f"{x:.4g}"


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


def _paper_modules(paper):
    return paper_modules(paper)


#: Measured run time order of the report's tasks (longest first), for scheduling the pool:
#: benchmark ~170-190 s, arm_safety ~130-155, penzlin_2019 ~90, leal_junior_2016 ~57-59,
#: prehydra ~39, calanca_sel ~22 (the idle-machine reports at bea1632 and after). On two workers
#: Leal Junior last started at ~245 s and ended the run at ~300 s; started before the two short
#: papers it ends by ~250 s and the run by ~285 s.
_TASK_ORDER = ("benchmark", "arm_safety", "penzlin_2019", "leal_junior_2016", "prehydra",
               "calanca_sel")


CACHE_DIR = ".report-cache"
_CACHE_FORMAT = 1
_code_version_memo = []


def code_version() -> str:
    """A hash of the code that computes the report: every file of the ``drake_actuators``,
    ``diagrams`` and ``analysis`` packages (``__pycache__`` excluded) and the versions of
    Python, drake, numpy, scipy and python-control."""
    if _code_version_memo:
        return _code_version_memo[0]
    from importlib import metadata
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    h = hashlib.sha256(_tree_hash(root, ("drake_actuators", "diagrams", "analysis")).encode())
    for dist in ("drake", "numpy", "scipy", "control"):
        try:
            v = metadata.version(dist)
        except metadata.PackageNotFoundError:
            v = "-"
        h.update(f"{dist}={v}\0".encode())
    h.update(sys.version.encode())
    _code_version_memo.append(h.hexdigest())
    return _code_version_memo[0]


def _tree_hash(root, packages) -> str:
    """sha256 of the relative paths and contents of every file under ``root/<package>``
    (``__pycache__`` excluded), in sorted order."""
    h = hashlib.sha256()
    for pkg in packages:
        for base, dirs, files in os.walk(os.path.join(root, pkg)):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                path = os.path.join(base, name)
                h.update(os.path.relpath(path, root).encode() + b"\0")
                with open(path, "rb") as f:
                    h.update(f.read())
                h.update(b"\0")
    return h.hexdigest()


_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _files_of(result) -> set:
    """The files a task's result refers to: its outcomes' figures and the targets of the
    markdown links in its figures and tables."""
    _, rows, extra, _ = result
    names = {f for _, outcome, _, _ in rows if outcome is not None for f in outcome.figures}
    if extra:
        text = [extra.get("intro") or ""] + list(extra.get("sections") or [])
        names |= {m for t in text if isinstance(t, str) for m in _LINK.findall(t)
                  if "://" not in m and not m.startswith("#")}
    return names


class _RowCache:
    """The finished tasks of a report folder (see the module docstring)."""

    def __init__(self, out_dir, full, figures, resume, claims):
        self.out_dir, self.resume = out_dir, resume
        self.dir = os.path.join(out_dir, CACHE_DIR)
        self.options = dict(format=_CACHE_FORMAT, code=code_version(), full=bool(full),
                            figures=bool(figures))
        self.claim_ids = {}
        for c in claims:
            self.claim_ids.setdefault(c.paper, []).append(c.id)
        self.reused = []

    def _path(self, task):
        return os.path.join(self.dir, f"{task}.pkl")

    def key(self, task) -> str:
        text = json.dumps(dict(self.options, task=task, claims=self.claim_ids.get(task, [])),
                          sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def load(self, task):
        """The cached result of ``task`` if resuming and it is valid for this run, else None."""
        if not self.resume:
            return None
        try:
            with open(self._path(task), "rb") as f:
                entry = pickle.load(f)
            if entry.get("key") != self.key(task):
                return None
            result = entry["result"]
            if result[0] != task or sorted(r[0] for r in result[1]) != \
                    sorted(self.claim_ids.get(task, [])):
                return None
        except FileNotFoundError:
            return None
        except Exception as exc:  # noqa: BLE001 - a damaged entry is recomputed, not fatal
            warnings.warn(f"report cache {self._path(task)} is unreadable ({type(exc).__name__}: "
                          f"{exc}); {task} is run again", RuntimeWarning, stacklevel=2)
            return None
        if not all(os.path.exists(os.path.join(self.out_dir, f)) for f in _files_of(result)):
            return None  # a figure was deleted: run the task again to draw it
        self.reused.append(task)
        return result

    def save(self, result):
        """Write a finished task's result (atomically); a failure only warns."""
        task = result[0]
        try:
            os.makedirs(self.dir, exist_ok=True)
            data = pickle.dumps(dict(key=self.key(task), result=result), protocol=4)
            tmp = f"{self._path(task)}.{os.getpid()}.tmp"
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self._path(task))
        except Exception as exc:  # noqa: BLE001 - the report itself is still written
            warnings.warn(f"report cache: could not save {task} ({type(exc).__name__}: {exc})",
                          RuntimeWarning, stacklevel=2)

    def clear(self, tasks):
        """A run without resume: the old entries of the tasks it runs go first."""
        for task in tasks:
            try:
                os.remove(self._path(task))
            except FileNotFoundError:
                pass


def _benchmark(out_dir, full, figures, on_row=None):
    """The benchmark section (:func:`analysis.benchmark.report_section`): no claims."""
    return [], report_section(out_dir)


#: The report's sections that are not a paper's claims: name -> task, called as the papers' are
#: (``task(out_dir, full, figures, on_row) -> (rows, section)``); ``reproduce all`` with figures
#: runs them after the papers.
SECTIONS = {"benchmark": _benchmark}


def _paper(key, out_dir, full, figures, on_row=None):
    """One paper's claims, then its figures and tables: ``([(claim id, outcome, verdict,
    error)], section or None)``; ``on_row(row)`` is called after each claim."""
    mod = next(m for m in _paper_modules(key) if m.PAPER == key)
    ws = mod.Workspace(out_dir=out_dir, full=full)
    rows = []
    for c in claims_for(key):
        if c.paper == key:
            r = evaluate(c, ws)
            rows.append((c.id, r.outcome, r.verdict, r.error))
            if on_row is not None:
                on_row(r)
    return rows, (mod.write_figures_and_tables(ws, out_dir) if figures else None)


def _tasks(paper, figures, claims, mods) -> list:
    """The report's tasks, by name, in report order: the papers' (a paper module, or a paper
    with claims), then the sections of :data:`SECTIONS` for ``all`` with figures."""
    keys = [m.PAPER for m in mods]
    keys += [k for k in dict.fromkeys(c.paper for c in claims) if k not in keys]
    if figures and paper == "all":
        keys += list(SECTIONS)
    return keys


def _run_task(key, out_dir, full, figures, on_row=None):
    """One task of the report (a paper, or a section of :data:`SECTIONS`), here or in a worker
    process: ``(key, [(claim id, outcome, verdict, error)], section or None, seconds)``."""
    t = time.perf_counter()
    task = SECTIONS.get(key, functools.partial(_paper, key))
    rows, section = task(out_dir, full, figures, on_row)
    return key, rows, section, time.perf_counter() - t


def _pool_task(args):
    """:func:`_run_task` of ``(key, out_dir, full, figures)`` (a task of the process pool)."""
    return _run_task(*args)


def sigterm_as_interrupt(signum, frame):
    """A signal handler: SIGTERM ends a run as Ctrl-C does (the CLI)."""
    raise KeyboardInterrupt


def _take(result, by_id, done, extra, by_paper):
    """Record one finished task ``(key, rows, extra section, seconds)`` (serial and parallel)."""
    key, rows, ex, seconds = result
    for cid, outcome, verdict, error in rows:
        done[cid] = Row(by_id[cid], outcome, verdict, error)
    if ex is not None:
        extra[key] = ex
    by_paper[key] = seconds


def _bar(progress, **kw):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread: the pool forks new workers meanwhile

    return Bar(disable=not progress, **kw)


def _ordered(extra, keys):
    """The sections of ``extra`` in report order."""
    return {k: extra[k] for k in keys if k in extra}


def _run_tasks(keys, out_dir, full, figures, progress, jobs, claims, cache):
    """Run the report's tasks ``keys`` (report order) with one code path: a task found in the
    cache (``resume``) is taken from it; the others run in this process one after the other
    (``jobs == 1`` or a single task: a progress bar per claim) or on the process pool of
    :mod:`analysis.pool` (longest first, a bar per task). Each finished task goes to the cache
    at once. Ctrl-C / SIGTERM (KeyboardInterrupt) stops the run: the tasks done so far (and,
    in this process, the rows of the running task) are kept and the run is marked interrupted,
    as it is when a worker dies (the other tasks finish).
    Returns ``(rows, sections, seconds by task, interrupted)``."""
    by_id = {c.id: c for c in claims}
    done, extra, by_paper, interrupted = {}, {}, {}, False
    cached = {k: cache.load(k) for k in keys}
    todo = [k for k in keys if cached[k] is None]
    parallel = jobs > 1 and len(keys) > 1
    bar = (_bar(progress, total=len(keys), initial=len(keys) - len(todo), desc="papers",
                unit="task") if parallel
           else _bar(progress, total=len(claims), desc="claims", unit="row"))

    def tick(n):
        if bar is not None:
            bar.update(n)

    for k in keys:
        if cached[k] is not None:
            _take(cached[k], by_id, done, extra, by_paper)
            if not parallel:  # (the task bar starts at the cached tasks)
                tick(len(cached[k][1]))

    def take(result):
        cache.save(result)
        _take(result, by_id, done, extra, by_paper)

    def on_result(r):
        nonlocal interrupted
        if r.error is not None and r.exception is None:  # its worker died (or was killed)
            interrupted = True
            warnings.warn(f"report: the task {r.item[0]} did not finish: {r.error['type']}: "
                          f"{r.error['message']}; its rows are missing, the run is marked "
                          "interrupted", RuntimeWarning, stacklevel=2)
            return
        take(r.value())  # a task that raised: its exception, as in this process
        tick(1)

    def on_row(row):
        done[row.claim.id] = row
        tick(1)

    try:
        if parallel:
            todo.sort(key=lambda k: _TASK_ORDER.index(k) if k in _TASK_ORDER else -1)
            run_tasks(_pool_task, [(k, out_dir, full, figures) for k in todo],
                      max_workers=min(jobs, len(todo)) or 1, on_result=on_result)
        else:
            for k in todo:
                t = time.perf_counter()
                try:
                    take(_run_task(k, out_dir, full, figures, on_row))
                finally:
                    by_paper.setdefault(k, time.perf_counter() - t)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    rows = [done[c.id] for c in claims if c.id in done]
    return rows, _ordered(extra, keys), by_paper, interrupted


def run(paper: str = "all", out_dir: str = "report", full: bool = False, figures: bool = True,
        progress: bool = True, jobs: int | None = None, resume: bool = False) -> list:
    """Evaluate the claims of ``paper`` (a key of :data:`PAPERS` or ``"all"``); write the report.

    ``jobs``: worker processes (default ``os.cpu_count()``); 1 runs everything in this process.
    Papers (and the benchmark section) are the unit of parallel work, so one paper runs
    serially either way. ``resume``: reuse the tasks finished by an earlier run into the same
    ``out_dir`` with the same code and options (the row cache, see the module docstring) and
    run only the rest; by default everything runs. Returns the list of
    :class:`~analysis.reproduce.registry.Row`.
    """
    if jobs is None:
        jobs = os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs = {jobs!r} is not allowed: must be an integer >= 1")
    if not isinstance(resume, bool):
        raise ValueError(f"resume = {resume!r} is not allowed: must be True or False")
    claims = claims_for(paper)
    os.makedirs(out_dir, exist_ok=True)
    # an old report in the folder must not look like the result of this run if it stops early
    for name in ("report.md", "report.json"):
        try:
            os.remove(os.path.join(out_dir, name))
        except FileNotFoundError:
            pass
    mods = _paper_modules(paper)
    missing = [k for k in dict.fromkeys(c.paper for c in claims)
               if k not in {m.PAPER for m in mods}]
    if missing:
        raise KeyError(f"claims of {missing} but no paper module for them")
    t0 = time.perf_counter()
    cache = _RowCache(out_dir, full, figures, resume, claims)
    keys = _tasks(paper, figures, claims, mods)
    if not resume:
        cache.clear(keys)
    rows, extra, by_paper, interrupted = _run_tasks(keys, out_dir, full, figures, progress,
                                                    jobs, claims, cache)
    elapsed = time.perf_counter() - t0
    # the keys whose time is complete: all, or after Ctrl-C those whose figures were written
    # (a paper's figures come after all its claims)
    complete = list(by_paper) if not interrupted else [k for k in extra if k in by_paper]
    write_markdown(rows, os.path.join(out_dir, "report.md"), extra, elapsed, interrupted,
                   resumed=cache.reused)
    data = _jsonable(dict(rows=[r.to_dict() for r in rows], interrupted=interrupted,
                          resumed=cache.reused, elapsed_s=elapsed, elapsed_by_paper_s=by_paper,
                          elapsed_complete=complete, jobs=jobs,
                          figures=figures, full_resolution=full,
                          extra={k: v.get("json", {}) for k, v in extra.items()}))
    _write_atomically(os.path.join(out_dir, "report.json"), json.dumps(data, indent=1))
    return rows


def _write_atomically(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename, so
    a reader never sees a half-written file."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def write_markdown(rows, path, extra=None, elapsed=None, interrupted=False, resumed=()):
    extra = extra or {}
    counts = {v: sum(r.verdict == v for r in rows) for v in VERDICTS}
    lines = ["# drake-actuators reproduction report", ""]
    if interrupted:
        lines += ["**Interrupted**: only the rows below were run.", ""]
    if resumed:
        lines += [f"Resumed: {', '.join(resumed)} taken from the cache of an earlier run in this "
                  "folder (same code and options).", ""]
    lines += ["Verdicts: " + ", ".join(f"{counts[v]} {v}" for v in VERDICTS)
              + (f" (run time {elapsed:.0f} s)" if elapsed is not None else ""), ""]
    for key in dict.fromkeys(r.claim.paper for r in rows):
        lines += [f"## {PAPERS[key]}", ""]
        if key in extra and extra[key].get("intro"):
            lines += [extra[key]["intro"], ""]
        lines += ["| Claim | Where | Quantity | Paper | Ours | Unit | Ratio | Tolerance | Verdict |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r.claim.paper == key):
            c = r.claim
            ours = "error" if r.outcome is None else _fmt(r.outcome.value)
            lines.append(f"| {c.id} | {c.where} | {c.quantity} | {c.published_text()} | {ours} | "
                         f"{c.unit} | {_fmt(r.ratio)} | {c.tolerance_text()} | {r.verdict} |")
        lines += ["", "### Explanations and methods", ""]
        # one explanation per cause: a text shared by several rows is written once, under
        # "Shared explanations", and each of its rows refers to it by number
        paper_rows = [r for r in rows if r.claim.paper == key]
        texts = [r.error or (r.outcome.explanation if r.outcome else "") for r in paper_rows]
        shared = [t for t, n in Counter(t for t in texts if t).items() if n > 1]
        number = {t: k + 1 for k, t in enumerate(dict.fromkeys(t for t in texts if t in shared))}
        for r, text in zip(paper_rows, texts):
            c = r.claim
            ref = (f": see shared explanation E{number[text]}" if text in number
                   else f": {text}" if text else "")
            lines.append(f"- **{c.id}** ({r.verdict}; computed as: {c.how or '-'})" + ref)
        if number:
            lines += ["", "Shared explanations:", ""]
            for text, k in number.items():
                ids = ", ".join(r.claim.id for r, t in zip(paper_rows, texts) if t == text)
                lines.append(f"- **E{k}** ({ids}): {text}")
        lines.append("")
        if key in extra:
            for block in extra[key].get("sections", []):
                lines += [block, ""]
    for key, block in extra.items():
        if key in PAPERS or not block.get("title"):
            continue
        lines += [f"## {block['title']}", ""]
        if block.get("intro"):
            lines += [block["intro"], ""]
        for b in block.get("sections", []):
            lines += [b, ""]
    _write_atomically(path, "\n".join(lines) + "\n")
