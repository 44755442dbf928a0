"""``pointloc data``: list, verify, build and fetch datasets."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .. import datasets
from ..errors import DatasetError, InputError


def register(sub: Any) -> None:
    p = sub.add_parser("data", help="list, verify, build or fetch datasets",
                       description="Datasets: the studio's bundled data, package data, downloads.")
    dsub = p.add_subparsers(dest="data_command", metavar="ACTION")
    p.set_defaults(func=lambda a: (p.print_help(), 0)[1])

    pl = dsub.add_parser("list", help="every dataset, where it is, its licence")
    pl.add_argument("--json", action="store_true", help="machine-readable output")
    pl.set_defaults(func=_list)

    pv = dsub.add_parser("verify", help="check bundled files against data/MANIFEST.sha256")
    pv.add_argument("name", nargs="?", help="one studio dataset (default: all)")
    pv.set_defaults(func=_verify)

    pb = dsub.add_parser(
        "build",
        help="regenerate the bundled datasets, or write fresh samples of a scene family",
        description="Without FAMILY: rebuild every bundled studio dataset into data/ (deterministic, "
        "byte for byte) and rewrite the manifest. With FAMILY (cube, chessboard, pointing, people): "
        "write COUNT fresh samples from SEED to OUT, one sub-folder per sample.",
    )
    pb.add_argument("family", nargs="?", help="scene family: cube, chessboard, pointing, people")
    pb.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    pb.add_argument("--count", type=int, default=1, help="number of samples (default 1)")
    pb.add_argument("--out", type=Path, help="output folder (required with FAMILY)")
    pb.add_argument("--format", choices=["png", "jpg"], default="png", help="image format (default png)")
    pb.add_argument("--only", nargs="*", help="bundled datasets to rebuild (default: all)")
    pb.set_defaults(func=_build)

    pf = dsub.add_parser("fetch", help="download a 'download' dataset into $POINTLOC_DATA_DIR")
    pf.add_argument("name")
    pf.set_defaults(func=_fetch)


def _list(args: argparse.Namespace) -> int:
    rows = [
        {"name": d.name, "kind": d.kind, "available": d.available(), "location": d.location(),
         "licence": d.licence, "description": d.description}
        for d in datasets.list_datasets()
    ]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    w = max(len(r["name"]) for r in rows)
    print(f"{'name':<{w}}  {'kind':<8}  {'here':<4}  location")
    for r in rows:
        print(f"{r['name']:<{w}}  {r['kind']:<8}  {'yes' if r['available'] else 'no':<4}  {r['location']}")
        print(f"{'':<{w}}  {'':<8}  {'':<4}  {r['description']}")
        print(f"{'':<{w}}  {'':<8}  {'':<4}  licence: {r['licence']}")
    return 0


def _verify(args: argparse.Namespace) -> int:
    if args.name:
        entry = datasets.info(args.name)
        if entry.kind != "studio":
            raise DatasetError(f"{args.name} is {entry.kind} data, not bundled; nothing to verify")
    problems = datasets.verify(args.name)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"{len(problems)} problem(s) in {datasets.data_dir()}", file=sys.stderr)
        return 1
    n = len(datasets.read_manifest())
    print(f"all {n} manifest files match in {datasets.data_dir()}" if not args.name
          else f"{args.name}: every file matches the manifest")
    return 0


def _build(args: argparse.Namespace) -> int:
    if args.family:
        if args.out is None:
            raise InputError("--out is required when a FAMILY is given")
        if args.count < 1:
            raise InputError(f"--count must be at least 1, got {args.count}")
    from ..studio import build as studio_build

    if args.family:
        paths = studio_build.build_family(args.family, args.seed, args.count, args.out, image_format=args.format)
        print(f"wrote {len(paths)} {args.family} sample(s) to {args.out}")
        return 0
    paths = studio_build.build_bundled(names=args.only or None)
    print(f"built {len(paths)} sample(s) in {datasets.data_dir()}; manifest rewritten")
    return 0


def _fetch(args: argparse.Namespace) -> int:
    folder = datasets.fetch(args.name)
    print(f"{args.name}: {folder}")
    return 0
