"""Command line: ``drake-actuators reproduce [paper|all] --out DIR [--full] [--no-figures]
[--jobs N] [--resume]``, ``drake-actuators benchmark [KEYS...] --out DIR [--list]
[--subject MODULE:FUNCTION ...]``, ``drake-actuators list`` and
``drake-actuators index [--write] [--times REPORT_JSON]``.

Start-up is part of speed (DESIGN.md): ``--help`` and ``list`` import neither pydrake,
python-control, scipy, matplotlib nor the paper modules. ``list`` reads the static claim index
(:mod:`analysis.reproduce.claims_index`, generated from the registry by ``index --write``); only
``reproduce`` and ``index`` import the paper modules.
"""

from __future__ import annotations

import argparse
import os
import sys


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-actuators",
                                     description="Compliant-actuator models on Drake.")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the papers' claims and write the report")
    rep.add_argument("paper", nargs="?", default="all",
                     help="paper key or 'all' (default); 'drake-actuators list' shows the keys")
    rep.add_argument("--out", default="report", help="output folder (default ./report)")
    rep.add_argument("--full", action="store_true", help="full resolution for long sweeps")
    rep.add_argument("--no-figures", action="store_true", help="skip figures and extra tables")
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.add_argument("--jobs", type=int, default=None,
                     help="worker processes, one paper each (default: one per core; 1: all in "
                          "this process)")
    rep.add_argument("--resume", action="store_true",
                     help="reuse the papers finished by an earlier (e.g. interrupted) run into "
                          "the same --out with the same code and options, run only the rest "
                          "(default: run everything)")
    ben = sub.add_parser("benchmark", help="the cross-actuator benchmark table and figures of "
                                           "the subjects KEYS (default: all)")
    ben.add_argument("keys", nargs="*", help="subject keys (--list shows them); default: all")
    ben.add_argument("--out", default="benchmark", help="output folder (default ./benchmark)")
    ben.add_argument("--list", action="store_true", help="list the subject keys and stop")
    ben.add_argument("--subject", action="append", default=[], metavar="MODULE:FUNCTION",
                     help="your own subject: FUNCTION() of MODULE (importable) returns an "
                          "analysis.benchmark.Subject, or registers one with register_subject; "
                          "repeatable")
    lst = sub.add_parser("list", help="list the papers, their claims and last measured run times")
    lst.add_argument("--summary", action="store_true",
                     help="one line per paper: its key, claims and last measured run time")
    idx = sub.add_parser("index", help="check (or --write) the static claim index that 'list' "
                                       "reads, against the registry")
    idx.add_argument("--write", action="store_true",
                     help="regenerate analysis/reproduce/claims_index.py from the registry")
    idx.add_argument("--times", metavar="REPORT_JSON",
                     help="with --write: take the per-paper run times from this report.json "
                          "(default: keep the index's current run times)")
    idx.add_argument("--note", default="",
                     help="with --times: appended to the run times' source (e.g. the machine load)")
    return parser


def _list(summary: bool = False) -> int:
    from analysis.reproduce.registry import PAPERS
    try:
        from analysis.reproduce import claims_index as ci
        index, source, other = ci.INDEX, ci.RUN_TIMES_SOURCE, ci.OTHER_RUN_TIMES_S
    except ImportError:
        index, source, other = {}, "", {}
    total = 0
    for key, cite in PAPERS.items():
        entry = index.get(key)
        if summary and entry is not None:
            t = entry.get("run_time_s")
            print(f"{key}: {len(entry['claims'])} claims, last run "
                  + (f"{t:.0f} s" if t is not None else "unknown"))
        elif not summary:
            print(f"{key}: {cite}")
        if entry is None:  # the index is stale: the registry is the truth (slow path)
            print(f"warning: {key} is not in the static claim index; importing its module "
                  "(run 'drake-actuators index --write')", file=sys.stderr)
            from analysis.reproduce.registry import claims_for
            claims = [dict(id=c.id, where=c.where, quantity=c.quantity,
                           published=c.published_text(), unit=c.unit) for c in claims_for(key)]
            entry = dict(claims=claims, run_time_s=None)
        claims, t = entry["claims"], entry.get("run_time_s")
        total += len(claims)
        if summary:
            continue
        print(f"    {len(claims)} claims; last measured run time "
              + (f"{t:.0f} s" if t is not None else "unknown"))
        for c in claims:
            print(f"    {c['id']}: {c['quantity']} ({c['where']}) = {c['published']} {c['unit']}")
    print(f"{total} claims in {len(PAPERS)} papers"
          + "".join(f"; {k} section {v:.0f} s" for k, v in other.items())
          + (f". Run times from {source}" if source else ""))
    return 0


def _index(args) -> int:
    from analysis.reproduce import registry
    path = os.path.join(os.path.dirname(registry.__file__), "claims_index.py")
    index = registry.claim_index()
    try:
        from analysis.reproduce import claims_index as ci
        old, times = ci.INDEX, {**{k: v.get("run_time_s") for k, v in ci.INDEX.items()},
                                **ci.OTHER_RUN_TIMES_S}
        source = ci.RUN_TIMES_SOURCE
    except ImportError:
        old, times, source = {}, {}, "not measured"
    if not args.write:
        stale = sorted(k for k in set(index) | set(old)
                       if index.get(k) != (old.get(k) or {}).get("claims"))
        if stale:
            print(f"{path} is stale for {', '.join(stale)}: run 'drake-actuators index --write'")
            return 1
        print(f"{path} is up to date ({sum(map(len, index.values()))} claims)")
        return 0
    if args.times:
        new_times, source = registry.run_times_from_report(args.times)
        times.update(new_times)
        if args.note:
            source = f"{source}; {args.note}"
    times = {k: v for k, v in times.items() if v is not None}
    with open(path, "w") as f:
        f.write(registry.render_claims_index(index, times, source))
    print(f"wrote {path} ({sum(map(len, index.values()))} claims)")
    return 0


def _benchmark(parser, args) -> int:
    """``drake-actuators benchmark``: the linear metrics and the shared task of the selected
    subjects, written to ``--out`` (``benchmark.md``, ``benchmark.json``, ``benchmark_task.md``,
    ``benchmark_task.json`` and the figures) only when all of them are computed: they are made in
    a folder of this run beside the old ones and moved in at the end, so an interrupted or
    failed run leaves the previous complete output readable."""
    import importlib
    import json
    import shutil
    import tempfile

    import matplotlib
    matplotlib.use("Agg")
    from analysis.benchmark import (Subject, benchmark_figures, builtin_subjects,
                                    register_subject, run_benchmark, run_task, write_table)
    from analysis.benchmark.tables import write_task_table
    subjects = builtin_subjects()
    for spec in args.subject:
        module, _, name = spec.partition(":")
        if not module or not name:
            parser.error(f"--subject {spec!r} is not allowed: must be MODULE:FUNCTION")
        try:
            fn = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError) as err:
            parser.error(f"--subject {spec!r}: {err}")
        before = set(subjects)
        made = fn()
        if isinstance(made, Subject) and made.key not in subjects:
            register_subject(made)
        added = sorted(set(subjects) - before)
        if not added:
            parser.error(f"--subject {spec!r}: {name}() neither returned a new Subject nor "
                         "registered one")
        if args.keys:                  # a named selection includes the user's subjects
            args.keys += [k for k in added if k not in args.keys]
    if args.list:
        for key, s in subjects.items():
            print(f"{key}: {s.label}")
        return 0
    keys = args.keys or list(subjects)
    unknown = [k for k in keys if k not in subjects]
    if unknown:
        parser.error(f"unknown benchmark subject(s) {unknown}: choose from {sorted(subjects)}")
    _check_out(parser, args.out)
    work = tempfile.mkdtemp(prefix=".benchmark-run.", dir=args.out)
    try:
        rows = []
        for i, key in enumerate(keys, 1):
            print(f"[{i}/{len(keys)}] {key}: linear metrics", flush=True)
            rows += run_benchmark([key])
        table = write_table(rows, os.path.join(work, "benchmark.md"),
                            os.path.join(work, "benchmark.json"))
        figures = benchmark_figures(rows, work)
        task_keys = [k for k in keys if subjects[k].task is not None]
        task_rows = []
        for i, key in enumerate(task_keys, 1):
            print(f"[{i}/{len(task_keys)}] {key}: shared torque task", flush=True)
            task_rows += run_task([key])
        with open(os.path.join(work, "benchmark_task.json"), "w") as f:
            json.dump(dict(rows=task_rows), f, indent=1, default=float)
        with open(os.path.join(work, "benchmark_task.md"), "w") as f:
            f.write(write_task_table(task_rows) + "\n")
        for name in sorted(os.listdir(work)):
            os.replace(os.path.join(work, name), os.path.join(args.out, name))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(table)
    print(f"wrote {args.out}/benchmark.md, benchmark.json, benchmark_task.md, "
          f"benchmark_task.json and {len(figures)} figures ({len(rows)} subjects)")
    return 0


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command == "list":
        return _list(args.summary)
    if args.command == "benchmark":
        return _benchmark(parser, args)
    if args.command == "index":
        return _index(args)

    from analysis.reproduce.registry import PAPERS
    if args.paper != "all" and args.paper not in PAPERS:
        parser.error(f"unknown paper {args.paper!r}: choose 'all' or one of {sorted(PAPERS)}")
    if args.jobs is not None and args.jobs < 1:
        parser.error(f"--jobs {args.jobs} is not allowed: must be >= 1")
    _check_out(parser, args.out)          # before any work: a bad folder fails in one line
    import json
    import signal

    import matplotlib
    matplotlib.use("Agg")
    from analysis.reproduce.report import run, sigterm_as_interrupt

    # SIGTERM ends the run like Ctrl-C: the rows so far are written, marked interrupted
    previous = signal.signal(signal.SIGTERM, sigterm_as_interrupt)
    try:
        rows = run(args.paper, args.out, full=args.full, figures=not args.no_figures,
                   progress=not args.quiet, jobs=args.jobs, resume=args.resume)
    finally:
        signal.signal(signal.SIGTERM, previous)
    counts = {}
    for r in rows:
        counts[r.verdict] = counts.get(r.verdict, 0) + 1
    with open(os.path.join(args.out, "report.json")) as f:
        data = json.load(f)
    interrupted, resumed = data.get("interrupted", False), data.get("resumed") or []
    print(f"wrote {args.out}/report.md and report.json"
          + (" (interrupted: only the rows done; rerun with --resume to continue)"
             if interrupted else "")
          + (f" (resumed: {', '.join(resumed)} from the cache)" if resumed else "") + ": "
          + ", ".join(f"{n} {v}" for v, n in counts.items()))
    return 130 if interrupted else 0


def _check_out(parser, out: str) -> None:
    """The output folder exists or can be created, and is writable."""
    try:
        os.makedirs(out, exist_ok=True)
        probe = os.path.join(out, f".write_test.{os.getpid()}")
        with open(probe, "w"):
            pass
        os.remove(probe)
    except OSError as err:
        parser.error(f"--out {out!r} is not a writable folder: {err.strerror or err}")


if __name__ == "__main__":
    sys.exit(main())
