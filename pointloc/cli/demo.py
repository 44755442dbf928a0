"""``pointloc demo``: the main job on the bundled data, figures to a folder, a summary table."""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    p = sub.add_parser("demo", help="run the main pipelines on the bundled data and write figures",
                       description="Run the package's main jobs on the bundled data, write labelled "
                       "figures to --out and print a summary table.")
    p.add_argument("--out", type=Path, default=Path("pointloc-demo"), help="output folder (default ./pointloc-demo)")
    p.add_argument("--trial", type=int, default=1, help="pointing-30 trial for the mission (default 1)")
    p.add_argument("--people-frame", type=int, default=30,
                   help="first of three people-d435 frames for the detector (default 30)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..demo import run_demo

    res = run_demo(args.out, trial=args.trial, people_frame=args.people_frame)
    if args.json:
        print(json.dumps({"out": str(res.out_dir), "figures": [str(f) for f in res.figures],
                          "datasets": res.datasets, "results": dict(res.rows), "seconds": res.seconds}, indent=2))
    else:
        print(res.table())
    return 0
