"""Build the studio's bundled datasets into ``data/`` (studio layer, chapter 0).

:data:`BUNDLED` lists the datasets shipped with the repository -- which family, which seeds and
parameters, which image format -- and :func:`build_bundled` renders them into
``data/<name>/<NNNN>/`` sample folders (:func:`pointloc.datasets.write_stereo_sample` /
:func:`pointloc.datasets.write_depth_sample`) and then writes ``data/MANIFEST.sha256``
(:func:`pointloc.datasets.write_manifest`). :func:`build_family` writes ``count`` samples of one
family for ``pointloc data build FAMILY --seed S --count N --out DIR``.

Everything is deterministic: the same call writes the same bytes (scene seeds, sensor-noise
seeds, PNG and JPEG encoders and sorted JSON are all fixed), so ``pointloc data verify`` can
check a rebuilt ``data/`` against the committed manifest.

Image format. The stereo datasets are stored as JPEG (quality 92, 95 for the calibration
targets): real USB webcams stream MJPEG, and PNG of noisy 640x480 images would take 0.5 MB per
image (the repository keeps ``data/`` under 25 MB). Depth frames are always 16-bit PNG
(lossless, exact millimetres); their aligned colour images are JPEG (quality 90) for the same
reason (a RealSense colour stream is commonly MJPEG too).

Notebook: ``notebooks/00-studio.ipynb``; docs: ``docs/chapters/00-studio.md``.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._fs import check_output_dir, folder_lock
from ..datasets import (
    MANIFEST_NAME,
    DepthSample,
    StereoSample,
    data_dir,
    write_depth_sample,
    write_manifest,
    write_stereo_sample,
)
from ..errors import DataFileError, InputError

__all__ = [
    "BundledSpec",
    "BUNDLED",
    "BundledBuild",
    "RIG_SEED",
    "build_bundled",
    "build_family",
    "write_sample",
    "sample_folder_name",
    "describe_bundled",
    "SWEEP_DISTANCES_M",
    "SWEEP_GAPS_M",
]

#: Seed of the webcam rig shared by every bundled stereo dataset: the chessboard views calibrate
#: the very pair that filmed the cube and the pointing trials (the report calibrated once).
RIG_SEED = 2009


@dataclass(frozen=True)
class BundledSpec:
    """One bundled dataset.

    Attributes
    ----------
    family : str
        Studio family (:data:`pointloc.studio.FAMILIES`).
    make_samples : callable
        Returns the list of ``generate`` keyword dicts (each with its ``seed``), one per sample,
        in storage order. A callable so that a family's module is imported only when built.
    image_format : {"png", "jpg"}
        Format of the colour images.
    jpeg_quality : int
        JPEG quality when ``image_format == "jpg"``.
    description : str
        What the dataset is for.
    """

    family: str
    make_samples: Callable[[], list[dict[str, Any]]]
    image_format: Literal["png", "jpg"] = "jpg"
    jpeg_quality: int = 92
    description: str = ""

    def samples(self) -> list[dict[str, Any]]:
        """The ``generate`` keyword dicts of the samples (with ``seed``)."""
        return [dict(d) for d in self.make_samples()]


def _cube_samples() -> list[dict[str, Any]]:
    # Ten views of the cube turned and moved on the table 0.40 m from the rig, as one would
    # calibrate with a small target: from two views a 57 mm cube (~130 px) cannot pin the focal
    # length to 1 % under 0.3 px corner noise (Cramer-Rao bound ~1.6 %); ten views can.
    return [{"seed": 11 + i, "rig_seed": RIG_SEED, "distance_m": 0.40} for i in range(10)]


def _chessboard_samples() -> list[dict[str, Any]]:
    return [{"seed": 100 + i, "rig_seed": RIG_SEED} for i in range(15)]


def _pointing30_samples() -> list[dict[str, Any]]:
    return [{"seed": 3000 + i, "rig_seed": RIG_SEED} for i in range(30)]


#: Target distances (m) of the distance sweep.
SWEEP_DISTANCES_M: tuple[float, ...] = tuple(round(0.4 + 0.2 * i, 2) for i in range(14))
#: Object gaps (m) of the spacing sweep, and trials per gap.
SWEEP_GAPS_M: tuple[float, ...] = tuple(round(0.02 * i, 2) for i in range(1, 9))
SWEEP_TRIALS_PER_GAP = 3


def _sweep_samples() -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for i, d in enumerate(SWEEP_DISTANCES_M):
        out.append({"seed": 4000 + i, "rig_seed": RIG_SEED, "target_distance_m": d, "sweep": "distance"})
    k = 0
    for g in SWEEP_GAPS_M:
        for _ in range(SWEEP_TRIALS_PER_GAP):
            out.append({"seed": 4100 + k, "rig_seed": RIG_SEED, "row_gap_m": g, "sweep": "spacing"})
            k += 1
    return out


def _people_samples() -> list[dict[str, Any]]:
    from .scenes import people

    return list(people.sequence_params())


#: The datasets shipped in ``data/`` (name -> spec), in build order.
BUNDLED: dict[str, BundledSpec] = {
    "cube-stereo": BundledSpec("cube", _cube_samples, "jpg", 95,
                               "Rubik's cube in ten poses seen by the webcam pair, sticker-corner truth."),
    "chessboard-stereo": BundledSpec("chessboard", _chessboard_samples, "jpg", 95,
                                     "15 chessboard views by one rig (rig_seed fixed) for calibration."),
    "pointing-30": BundledSpec("pointing", _pointing30_samples, "jpg", 92,
                               "The report's 30 pointing trials (one calibrated rig)."),
    "pointing-sweep": BundledSpec("pointing", _sweep_samples, "jpg", 92,
                                  "Target distance 0.4-3.0 m (14 steps) and object gap 2-16 cm "
                                  "(8 gaps x 3 trials)."),
    "people-d435": BundledSpec("people", _people_samples, "jpg", 90,
                               "RealSense D435 depth sequences of people and distractors."),
}


def sample_folder_name(index: int) -> str:
    """Folder name of the ``index``-th sample of a dataset (``0000``, ``0001``...)."""
    return f"{int(index):04d}"


def write_sample(folder: str | os.PathLike[str], sample: StereoSample | DepthSample,
                 image_format: Literal["png", "jpg"] = "png", jpeg_quality: int = 92) -> Path:
    """Write a generated sample (stereo or depth) into ``folder``; returns the folder.

    Stereo samples also get the floor plane under the rig in ``rig.json`` (``floor`` [a, b, c,
    d], left camera frame, unit normal up): the truth's ``floor``, else derived from its
    ``world2left``.
    """
    if isinstance(sample, StereoSample):
        # the floor under the rig is part of the set-up's calibration (camera height and tilt)
        floor = _floor_of(sample.truth)
        extra = {"floor": floor} if floor is not None else None
        return write_stereo_sample(folder, sample.left, sample.right, sample.rig, sample.truth,
                                   image_format=image_format, jpeg_quality=jpeg_quality, rig_extra=extra)
    if isinstance(sample, DepthSample):
        depth = sample.depth
        return write_depth_sample(folder, depth, sample.color, sample.intrinsics, sample.truth,
                                  color_format=image_format, jpeg_quality=jpeg_quality)
    raise InputError(f"cannot write a sample of type {type(sample).__name__}")


def _floor_of(truth: dict[str, Any]) -> list[float] | None:
    """The floor plane [a, b, c, d] in the left camera frame (unit normal up): the truth's
    ``floor``, or derived from its ``world2left`` (studio floor: world y = 0, up = -y)."""
    if truth.get("floor") is not None:
        return [float(v) for v in truth["floor"]]
    w2l = truth.get("world2left")
    if not isinstance(w2l, dict) or "R" not in w2l or "t" not in w2l:
        return None
    R = np.asarray(w2l["R"], float)
    t = np.asarray(w2l["t"], float)
    n = R @ np.array([0.0, -1.0, 0.0])
    return [*(float(v) for v in n), float(-n @ t)]


def _generate(job: tuple[str, dict[str, Any]]) -> StereoSample | DepthSample:
    """Worker: one sample of ``family`` from its keyword dict (which holds ``seed``)."""
    from . import generate

    family, kw = job
    kw = dict(kw)
    seed = kw.pop("seed")
    sample = generate(family, seed, **kw)
    sample.truth = dict(sample.truth)
    sample.truth["studio"] = {"family": family, "seed": int(seed), "params": _jsonable(kw)}
    return sample


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _write_complete(folder: Path, sample: StereoSample | DepthSample, image_format: Literal["png", "jpg"],
                    jpeg_quality: int) -> Path:
    """Write a sample into a temporary sibling folder and rename it into place when complete,
    so an interrupted build never leaves half a sample (a replaced sample is swapped whole)."""
    tmp = folder.with_name(f".{folder.name}.tmp{os.getpid()}")
    old = folder.with_name(f".{folder.name}.old{os.getpid()}")
    try:
        if tmp.exists():
            shutil.rmtree(tmp)
        write_sample(tmp, sample, image_format, jpeg_quality)
        if folder.exists():
            os.replace(folder, old)
        os.replace(tmp, folder)
    except OSError as e:
        raise DataFileError(folder, f"cannot write the sample ({e.strerror or e})") from None
    finally:
        for t in (tmp, old):
            if t.exists():
                shutil.rmtree(t, ignore_errors=True)
    return folder


def _clean_unfinished(root: Path) -> None:
    """Remove the temporary folders an interrupted (killed) build left in ``root``."""
    if not root.is_dir():
        return
    for p in root.iterdir():
        if p.is_dir() and p.name.startswith(".") and (".tmp" in p.name or ".old" in p.name
                                                       or p.name.endswith(".building")):
            shutil.rmtree(p, ignore_errors=True)


def _run(jobs: list[tuple[str, dict[str, Any]]], folders: list[Path], image_format: Literal["png", "jpg"],
         jpeg_quality: int, workers: int, progress: bool, desc: str) -> list[Path]:
    from tqdm import tqdm

    out: list[Path] = []
    bar = tqdm(total=len(jobs), desc=desc, unit="sample", file=sys.stderr, disable=not progress)
    try:
        if workers <= 1 or len(jobs) <= 1:
            for job, folder in zip(jobs, folders):
                out.append(_write_complete(folder, _generate(job), image_format, jpeg_quality))
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for sample, folder in zip(pool.map(_generate, jobs), folders):
                    out.append(_write_complete(folder, sample, image_format, jpeg_quality))
                    bar.update(1)
    finally:
        bar.close()
    return out


def _check_out(out: Path, force: bool) -> None:
    """The output folder can be written, and is empty or a pointloc build (or ``force``)."""
    check_output_dir(out, "--out")
    ours = (out / MANIFEST_NAME).is_file() or (out / ".pointloc.lock").is_file()
    if out.is_dir() and not force and not ours:
        if any(not p.name.startswith(".") for p in out.iterdir()):
            raise DataFileError(out, "the folder is not empty and is not a pointloc build (no MANIFEST.sha256); "
                                     "choose an empty folder or use --force to write into it")


def _default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def build_family(family: str, seed: int, count: int, out_dir: str | os.PathLike[str],
                 image_format: Literal["png", "jpg"] = "png", jpeg_quality: int = 92,
                 progress: bool = False, workers: int = 1, force: bool = False, **params: Any) -> list[Path]:
    """Write ``count`` samples of ``family`` with seeds ``seed, seed + 1, ...``.

    Each sample is written into a temporary folder and renamed into place when complete; the
    folder is locked while the build runs (a second build into it is refused), and gets a
    ``MANIFEST.sha256`` of its sample folders (checked by ``pointloc data verify DIR``).

    Parameters
    ----------
    family : str
        Studio family (``"cube"``, ``"chessboard"``, ``"pointing"``, ``"people"``).
    seed : int
        Seed of the first sample.
    count : int
        Number of samples (>= 1).
    out_dir : path-like
        Folder receiving ``0000/``, ``0001/``... (created).
    image_format : {"png", "jpg"}
        Format of the colour images.
    jpeg_quality : int
        JPEG quality (``image_format="jpg"``).
    progress : bool
        Show a tqdm progress bar on stderr.
    workers : int
        Worker processes rendering in parallel (results do not depend on it).
    force : bool
        Write into a non-empty folder that is not a pointloc build (refused otherwise).
    **params
        Passed to the family's ``generate``.

    Returns
    -------
    list of Path
        The sample folders written.

    Raises
    ------
    DataFileError
        The folder cannot be written, is a file, is locked by another build, or is a
        non-empty foreign folder (without ``force``); checked before any rendering.
    """
    from . import FAMILIES

    if family not in FAMILIES:
        raise InputError(f"unknown studio family {family!r}; known: {', '.join(FAMILIES)}")
    if int(count) < 1:
        raise InputError(f"count must be >= 1, got {count}")
    if image_format not in ("png", "jpg"):
        raise InputError(f"image_format must be png or jpg, got {image_format!r}")
    out = Path(out_dir)
    _check_out(out, force)
    jobs = [(family, {"seed": int(seed) + i, **params}) for i in range(int(count))]
    folders = [out / sample_folder_name(i) for i in range(int(count))]
    with folder_lock(out):
        _clean_unfinished(out)
        try:
            paths = _run(jobs, folders, image_format, jpeg_quality, workers, progress, family)
        finally:  # after Ctrl-C too: the manifest lists the complete samples
            write_manifest(out, folders=sorted(p.name for p in out.iterdir()
                                               if p.is_dir() and _SAMPLE_NAME.match(p.name)))
    return paths


_SAMPLE_NAME = re.compile(r"^[0-9]{4,}$")


@dataclass
class BundledBuild:
    """What :func:`build_bundled` did.

    Attributes
    ----------
    root : Path
        The folder of the datasets.
    samples : list of Path
        Every sample folder rendered, in order (under ``root`` once swapped in).
    replaced : list of str
        Datasets whose folder was replaced by the new build.
    kept : list of str
        Datasets of the committed ``data/`` kept because the new build matches them (equal, or
        within the tolerances of :func:`pointloc.datasets.compare_file`).
    problems : list of str
        Files of the new build that differ from the committed ones beyond tolerance (their
        datasets were kept as committed unless ``rewrite_manifest``).
    manifest_rewritten : bool
        Whether ``root/MANIFEST.sha256`` was written.
    """

    root: Path
    samples: list[Path] = field(default_factory=list)
    replaced: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    manifest_rewritten: bool = False


def build_bundled(out_dir: str | os.PathLike[str] | None = None, names: Sequence[str] | None = None,
                  progress: bool = True, workers: int | None = None, rewrite_manifest: bool = False,
                  force: bool = False) -> BundledBuild:
    """Render the bundled datasets of :data:`BUNDLED`.

    Each dataset is built in a temporary sibling folder. Into another folder (``out_dir``) it is
    then swapped in as a whole (no stale sample survives) and ``out_dir/MANIFEST.sha256`` is
    written; ``pointloc data verify OUT`` then compares it with the committed data. Into the
    repository's ``data/`` (the default) the committed manifest is never rewritten silently:
    a dataset whose new build is byte-identical is swapped in; one that matches within the
    stated tolerances (another CPU's rounding) keeps its committed files; one that differs
    beyond them keeps its committed files too and is reported in ``problems`` -- unless
    ``rewrite_manifest``, which swaps the new build in and rewrites the manifest (a deliberate
    change of the studio).

    Parameters
    ----------
    out_dir : path-like, optional
        Root folder (default :func:`pointloc.datasets.data_dir`, the repository's ``data/``).
    names : sequence of str, optional
        Datasets to build (default: all of :data:`BUNDLED`).
    progress : bool
        Show a tqdm progress bar per dataset on stderr.
    workers : int, optional
        Worker processes (default: up to 2, the CPU count); the bytes written do not depend on it.
    rewrite_manifest : bool
        Into ``data/``: replace datasets that differ and rewrite the committed manifest.
    force : bool
        Into another folder: write into a non-empty folder that is not a pointloc build.

    Returns
    -------
    BundledBuild

    Raises
    ------
    DataFileError
        The folder cannot be written or is locked by another build (checked before rendering).
    """
    from ..datasets import compare_file, read_manifest

    root = Path(out_dir) if out_dir is not None else data_dir()
    todo = list(BUNDLED) if names is None else list(names)
    unknown = [n for n in todo if n not in BUNDLED]
    if unknown:
        raise InputError(f"unknown bundled dataset(s) {', '.join(unknown)}; known: {', '.join(BUNDLED)}")
    committed = root.resolve() == data_dir().resolve()
    if committed:
        check_output_dir(root, "data folder")
    else:
        _check_out(root, force)
    nw = _default_workers() if workers is None else max(1, int(workers))
    res = BundledBuild(root)
    with folder_lock(root):
        _clean_unfinished(root)  # leftovers of an interrupted build
        manifest = read_manifest(root) if committed else {}
        for name in todo:
            spec = BUNDLED[name]
            kws = spec.samples()
            final = root / name
            tmp = root / f".{name}.building"
            jobs = [(spec.family, kw) for kw in kws]
            folders = [tmp / sample_folder_name(i) for i in range(len(kws))]
            try:
                _run(jobs, folders, spec.image_format, spec.jpeg_quality, nw, progress, name)
                swap = not committed or rewrite_manifest
                if not swap:
                    bad, same = _compare_built(tmp, final, name, manifest, compare_file)
                    swap = same
                    res.problems += bad
                    if not same and not bad:
                        res.kept.append(name)
                if swap:
                    if final.exists():
                        shutil.rmtree(final)
                    os.replace(tmp, final)
                    res.replaced.append(name)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
            res.samples.extend(final / sample_folder_name(i) for i in range(len(kws)))
        if not committed or (rewrite_manifest and res.replaced):
            write_manifest(root)
            res.manifest_rewritten = True
    return res


def _compare_built(tmp: Path, final: Path, name: str, manifest: dict[str, str],
                   compare: Callable[[Path, Path], str | None]) -> tuple[list[str], bool]:
    """Problems of the build ``tmp`` against the committed dataset ``final``; and whether every
    file is byte-identical to the committed manifest (then the swap changes nothing)."""
    from ..datasets import _sha256

    rels = sorted(k[len(name) + 1:] for k in manifest if k.startswith(f"{name}/"))
    if not rels:
        return [f"{final}: not in the committed manifest; build with --rewrite-manifest to add it"], False
    built = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if p.is_file())
    problems = [f"{final / r}: the new build has no such file" for r in sorted(set(rels) - set(built))]
    problems += [f"{final / r}: the new build adds this file" for r in sorted(set(built) - set(rels))]
    same = not problems
    for r in sorted(set(rels) & set(built)):
        if _sha256(tmp / r) == manifest[f"{name}/{r}"]:
            continue
        same = False
        ref = final / r
        if not ref.is_file() or _sha256(ref) != manifest[f"{name}/{r}"]:
            problems.append(f"{ref}: the committed file is missing or changed (see `pointloc data verify`)")
            continue
        bad = compare(tmp / r, ref)
        if bad:
            problems.append(f"{ref}: the new build differs beyond tolerance: {bad}")
    return problems, same


def _range(values: list[float], fmt: str = ".2f", unit: str = "") -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    return f"{min(v):{fmt}}-{max(v):{fmt}}{unit}"


def describe_bundled(root: str | os.PathLike[str] | None = None) -> list[dict[str, Any]]:
    """What each bundled dataset under ``root`` holds, read from its ``truth.json`` files.

    Parameters
    ----------
    root : path-like, optional
        Folder of the datasets (default :func:`pointloc.datasets.data_dir`).

    Returns
    -------
    list of dict
        One row per dataset of :data:`BUNDLED`, in order: ``name``, ``family``, ``samples``
        (folders present), ``size_mb`` (all its files), ``image_format`` and ``content`` (a
        one-line summary of the ground truth: distances in metres, sizes in pixels).
        Datasets not built give ``samples == 0``.
    """
    base = Path(root) if root is not None else data_dir()
    rows: list[dict[str, Any]] = []
    for name, spec in BUNDLED.items():
        folder = base / name
        dirs = sorted(p for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
        size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) if folder.is_dir() else 0
        truths = [json.loads((d / "truth.json").read_text(encoding="utf-8")) for d in dirs
                  if (d / "truth.json").is_file()]
        content = "-"
        if truths and spec.family == "pointing":
            dist = [t["target_distance_m"] for t in truths]
            face = [t["face_box"][2] for t in truths]
            arms = [t["person"]["arm"] for t in truths]
            content = (f"target {_range(dist, unit=' m')}, face box {_range(face, '.0f', ' px')} wide, "
                       f"{arms.count('right')} right / {arms.count('left')} left arms")
            sweeps = [t.get("sweep") for t in truths]
            if any(sweeps):
                nd = sum(1 for x in sweeps if x == "distance")
                gaps = sorted({t["sweep_value"] for t in truths if t.get("sweep") == "spacing"})
                content = (f"{nd} distances {_range([t['sweep_value'] for t in truths if t.get('sweep') == 'distance'], '.1f', ' m')}; "
                           f"{len(sweeps) - nd} rows with gaps {_range([100 * g for g in gaps], '.0f', ' cm')}")
        elif truths and spec.family == "cube":
            content = f"{len(truths[0]['world_points_m'])} sticker corners per view"
        elif truths and spec.family == "chessboard":
            dist = [float(np.linalg.norm(t["board2left"]["t"])) for t in truths]
            content = f"pattern {truths[0]['pattern'][0]}x{truths[0]['pattern'][1]}, board at {_range(dist, unit=' m')}"
        elif truths and spec.family == "people":
            n = [len(t.get("people", [])) for t in truths]
            seqs = {t.get("sequence") for t in truths}
            content = f"{len(seqs)} sequences, {_range(n, 'd')} people per frame"
        rows.append({"name": name, "family": spec.family, "samples": len(dirs), "size_mb": size / 1e6,
                     "image_format": spec.image_format, "content": content})
    return rows
