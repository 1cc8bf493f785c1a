"""Command line: ``drake-actuators reproduce [paper|all] --out DIR [--full] [--no-figures]``."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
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
    sub.add_parser("list", help="list the papers and their claims")
    args = parser.parse_args(argv)

    import matplotlib
    matplotlib.use("Agg")
    from analysis.reproduce.registry import PAPERS, claims_for
    if args.command == "list":
        for key, cite in PAPERS.items():
            print(f"{key}: {cite}")
            for c in claims_for(key):
                print(f"    {c.id}: {c.quantity} ({c.where}) = {c.published_text()} {c.unit}")
        return 0
    if args.paper != "all" and args.paper not in PAPERS:
        parser.error(f"unknown paper {args.paper!r}: choose 'all' or one of {sorted(PAPERS)}")
    from analysis.reproduce.report import run
    rows = run(args.paper, args.out, full=args.full, figures=not args.no_figures,
               progress=not args.quiet)
    counts = {}
    for r in rows:
        counts[r.verdict] = counts.get(r.verdict, 0) + 1
    print(f"wrote {args.out}/report.md and report.json: "
          + ", ".join(f"{n} {v}" for v, n in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
