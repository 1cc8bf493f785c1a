"""Run the registered claims and write ``report.md``, ``report.json`` and the figures.

``drake-actuators reproduce [paper|all] --out DIR`` calls :func:`run`. Rows run in registry
order with a progress bar; Ctrl-C stops cleanly and the rows done so far are still written
(marked ``interrupted`` in the JSON).
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from analysis.reproduce.registry import PAPERS, VERDICTS, claims_for, evaluate, paper_modules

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


def run(paper: str = "all", out_dir: str = "report", full: bool = False, figures: bool = True,
        progress: bool = True) -> list:
    """Evaluate the claims of ``paper`` (a key of :data:`PAPERS` or ``"all"``); write the report.

    Returns the list of :class:`~analysis.reproduce.registry.Row`.
    """
    claims = claims_for(paper)
    os.makedirs(out_dir, exist_ok=True)
    mods = _paper_modules(paper)
    workspaces = {m.PAPER: m.Workspace(out_dir=out_dir, full=full) for m in mods}
    rows, interrupted = [], False
    t0 = time.perf_counter()
    try:
        from tqdm import tqdm
        it = tqdm(claims, desc="claims", unit="row", disable=not progress)
    except ImportError:  # pragma: no cover
        it = claims
    extra = {}
    # Wall time per paper (its claims plus its figures and tables; "benchmark" for the benchmark
    # section), kept in report.json as ``elapsed_by_paper_s`` for the static claim index.
    by_paper = {}

    def _timed(key, fn, *args):
        t = time.perf_counter()
        try:
            return fn(*args)
        finally:
            by_paper[key] = by_paper.get(key, 0.0) + time.perf_counter() - t

    try:
        for c in it:
            rows.append(_timed(c.paper, evaluate, c, workspaces[c.paper]))
        if figures:
            for m in mods:
                extra[m.PAPER] = _timed(m.PAPER, m.write_figures_and_tables,
                                        workspaces[m.PAPER], out_dir)
            if paper == "all":
                from analysis.benchmark import report_section
                extra["benchmark"] = _timed("benchmark", report_section, out_dir)
    except KeyboardInterrupt:
        interrupted = True
    elapsed = time.perf_counter() - t0
    # the keys whose time is complete: all, or after Ctrl-C those whose figures were written
    # (a paper's figures come after all its claims)
    complete = list(by_paper) if not interrupted else [k for k in extra if k in by_paper]
    write_markdown(rows, os.path.join(out_dir, "report.md"), extra, elapsed, interrupted)
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(_jsonable(dict(rows=[r.to_dict() for r in rows], interrupted=interrupted,
                                 elapsed_s=elapsed, elapsed_by_paper_s=by_paper,
                                 elapsed_complete=complete,
                                 figures=figures, full_resolution=full,
                                 extra={k: v.get("json", {}) for k, v in extra.items()})),
                  f, indent=1)
    return rows


def write_markdown(rows, path, extra=None, elapsed=None, interrupted=False):
    extra = extra or {}
    counts = {v: sum(r.verdict == v for r in rows) for v in VERDICTS}
    lines = ["# drake-actuators reproduction report", ""]
    if interrupted:
        lines += ["**Interrupted**: only the rows below were run.", ""]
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
        for r in (r for r in rows if r.claim.paper == key):
            c = r.claim
            text = r.error or (r.outcome.explanation if r.outcome else "")
            lines.append(f"- **{c.id}** ({r.verdict}; computed as: {c.how or '-'})"
                         + (f": {text}" if text else ""))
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
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
