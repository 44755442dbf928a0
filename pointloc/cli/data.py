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

    pv = dsub.add_parser(
        "verify", help="check bundled files against data/MANIFEST.sha256, or any built folder",
        description="NAME: a studio dataset's files against the committed data/MANIFEST.sha256 "
        "(default: every one). DIR: any built folder -- every sample complete and readable, every "
        "file against the folder's manifest, and bundled datasets rebuilt there (`data build --out "
        "DIR`) against the committed data within tolerance: images 99.9 %% of pixels within 2 "
        "levels, numbers 1e-6 relative, pixel counts 1 %% + 2.")
    pv.add_argument("name", nargs="?", metavar="NAME|DIR", help="a studio dataset or a folder (default: all of data/)")
    pv.set_defaults(func=_verify)

    pb = dsub.add_parser(
        "build",
        help="regenerate the bundled datasets, or write fresh samples of a scene family",
        description="Without FAMILY: rebuild the bundled studio datasets. Into data/ (default) the "
        "committed manifest is never rewritten silently: identical or in-tolerance rebuilds keep the "
        "committed files, other differences are reported (exit 1) unless --rewrite-manifest. With "
        "--out DIR they are written to DIR (then `data verify DIR` compares them with the committed "
        "data). With FAMILY (cube, chessboard, pointing, people): write COUNT fresh samples from SEED "
        "to OUT, one sub-folder per sample.",
    )
    pb.add_argument("family", nargs="?", help="scene family: cube, chessboard, pointing, people")
    pb.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    pb.add_argument("--count", type=int, default=1, help="number of samples (default 1)")
    pb.add_argument("--out", type=Path, help="output folder (required with FAMILY)")
    pb.add_argument("--format", choices=["png", "jpg"], default="png", help="image format (default png)")
    pb.add_argument("--only", nargs="*", help="bundled datasets to rebuild (default: all)")
    pb.add_argument("--force", action="store_true", help="write into a non-empty folder that is not a pointloc build")
    pb.add_argument("--rewrite-manifest", action="store_true",
                    help="into data/: replace datasets that differ and rewrite the committed manifest")
    pb.add_argument("--no-progress", action="store_true", help="no progress bar")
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
    if args.name and args.name not in datasets.REGISTRY and (Path(args.name).is_dir() or "/" in args.name):
        return _verify_folder(Path(args.name))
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


def _verify_folder(folder: Path) -> int:
    problems, notes = datasets.verify_folder(folder)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"{len(problems)} problem(s) in {folder}", file=sys.stderr)
        return 1
    print(f"{folder}: " + "; ".join(notes))
    return 0


def _build(args: argparse.Namespace) -> int:
    from ..studio import FAMILIES

    if args.family:
        if args.family not in FAMILIES:
            raise InputError(f"unknown scene family {args.family!r}; known: {', '.join(FAMILIES)}")
        if args.out is None:
            raise InputError("--out is required when a FAMILY is given")
        if args.count < 1:
            raise InputError(f"--count must be at least 1, got {args.count}")
    elif args.force and args.out is None:
        raise InputError("--force applies to --out folders; data/ is never overwritten by force (see --rewrite-manifest)")
    if args.rewrite_manifest and (args.family or args.out is not None):
        raise InputError("--rewrite-manifest applies to the bundled data in data/ only (no FAMILY, no --out)")
    from ..studio import build as studio_build

    progress = not args.no_progress
    if args.family:
        paths = studio_build.build_family(args.family, args.seed, args.count, args.out, image_format=args.format,
                                          progress=progress, force=args.force)
        print(f"wrote {len(paths)} {args.family} sample(s) to {args.out}")
        return 0
    res = studio_build.build_bundled(args.out, names=args.only or None, progress=progress,
                                     rewrite_manifest=args.rewrite_manifest, force=args.force)
    if args.out is not None:
        print(f"built {len(res.samples)} sample(s) in {res.root}; compare with the committed data: "
              f"pointloc data verify {res.root}")
        return 0
    for name in res.replaced:
        print(f"{name}: {'rebuilt (manifest rewritten)' if res.manifest_rewritten else 'rebuilt byte for byte'}")
    for name in res.kept:
        print(f"{name}: rebuilt within tolerance of the committed files; the committed files are kept")
    for p in res.problems:
        print(p, file=sys.stderr)
    if res.problems:
        print(f"{len(res.problems)} file(s) differ from the committed data beyond tolerance; data/ is kept as "
              "committed (--rewrite-manifest replaces it)", file=sys.stderr)
        return 1
    return 0


def _fetch(args: argparse.Namespace) -> int:
    folder = datasets.fetch(args.name, progress=sys.stderr.isatty())
    print(f"{args.name}: {folder}")
    return 0
