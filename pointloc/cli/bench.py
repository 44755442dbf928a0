"""``pointloc bench``: speed tables (one core), each beside a peer measured in the same run."""
from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def register(sub: Any) -> None:
    from ..bench import SECTIONS

    p = sub.add_parser("bench", help="benchmarks: printed tables of per-stage times",
                       description="Run the benchmarks on one core and print a table per section: "
                       + ", ".join(f"{k} ({v[0]})" for k, v in SECTIONS.items()))
    p.add_argument("sections", nargs="*",
                   help=f"sections to run (default all): {', '.join(SECTIONS)}")
    p.add_argument("--quick", action="store_true", help="fewer frames and repeats (a smoke run)")
    p.add_argument("--json", action="store_true", help="print the tables as JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..bench import SECTIONS, format_table, run_bench
    from ..errors import InputError

    unknown = [s for s in args.sections if s not in SECTIONS]
    if unknown:
        raise InputError(f"unknown bench section(s) {', '.join(unknown)}; known: {', '.join(SECTIONS)}")
    secs = run_bench(args.sections or None, quick=args.quick,
                     progress=lambda m: print(m, file=sys.stderr, flush=True))
    if args.json:
        print(json.dumps([{"name": s.name, "title": s.title, "seconds": s.seconds, "rows": s.rows} for s in secs], indent=2))
        return 0
    for s in secs:
        print(f"== {s.title} ==")
        print(format_table(s.rows))
        print()
    return 0
