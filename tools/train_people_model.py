"""Train the people detector's boosted-trees model and write pointloc/humans/models/people.json.

Chapter 6, issue 15. The training candidates come from two sources:

- **studio frames** (:data:`STUDIO_SETS`): single ``people`` frames of seeds that no evaluation
  uses (5000-5999; ``people-d435`` is seed 0 sequences, the chapter's hold-outs are seeds
  7700-7759, 500-539 and 8800-8859), rendered with the cluttered rooms (``clutter=True``:
  bookshelves, plants, coats, chairs, cabinets, lamps, a robot) through the Kinect v1 model of
  real records (``kinect1-real``) and the D435, and plain D435 rooms. Every head sub-cluster
  of the grid chain is a candidate; the one nearest a true person (within 0.4 m) is a person
  (:func:`pointloc.humans.evaluate.label_candidates`); people not *expected* (less than 30 %
  visible, head hidden, beyond 6 m) weigh 0;
- **real frames** (``--real DIR``, the shared ``uc3m-people`` and ``depth-no-people``): every
  candidate labelled by :func:`pointloc.humans.evaluate.label_real_candidates` from the image
  boxes (-1, neither, left out); on ``depth-no-people`` every candidate is a thing. Real
  candidates weigh :data:`REAL_WEIGHT`.

``--loso`` scores the real frames **leave one scene out**: for each real scene
(:func:`pointloc.humans.evaluate.scene_of`; each ``depth-no-people`` frame is a scene) a model
is trained on the studio and the other scenes and the held-out scene's frames are scored with
it (:func:`pointloc.humans.evaluate.score_real_frame`); only these numbers are quoted for the
real sets. The shipped model is then trained on everything.

Usage::

    python tools/train_people_model.py [--cache DIR] [--real DIR] [--loso] [--out PATH]
                                       [--workers N] [--render-only] [--cached-only] [--no-write]
                                       [--dump FILE.pkl]

Rendered frames are cached in ``--cache`` (default ``/tmp/pointloc-people-train``, in a
subfolder named by :func:`studio_fingerprint`; one pickle of ``(depth, intrinsics, truth)`` a frame, about 2 s a frame to render on one core), so that a
retraining after a change of the measures only reruns the chain (about 0.1 s a frame). The fit
(scikit-learn's ``GradientBoostingClassifier``, exported to the kernel's trees by
:func:`pointloc.humans.boost.from_sklearn`) is deterministic (:data:`SKLEARN_SEED`).
"""
from __future__ import annotations

import argparse
import os
import pickle
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

#: Fit settings (scikit-learn GradientBoostingClassifier; threshold_p is the probability that
#: the detector's ``accept`` 0.5 stands for).
SETTINGS = dict(n_trees=300, depth=4, learning_rate=0.05, min_leaf=5, subsample=1.0, threshold_p=0.4)

#: Seed of scikit-learn's fit.
SKLEARN_SEED = 0

#: Studio training sets: (sensor, clutter, first seed, last seed).
STUDIO_SETS: tuple[tuple[str, bool, int, int], ...] = (
    ("kinect1-real", True, 5000, 5179),
    ("d435", True, 5300, 5399),
    ("d435", False, 5500, 5857),
)

#: Weight of a real candidate against a studio candidate's 1 (the real frames are few, and
#: they are what the detector must get right).
REAL_WEIGHT = 1.0

#: The TUM frame of depth-no-people: intrinsics and depth scale (its README).
_TUM = ((525.0, 525.0, 319.5, 239.5), 0.0002)


def studio_fingerprint() -> str:
    """First 12 hex digits of the SHA-1 of the studio's sources (``pointloc/studio/**.py``, by
    path): the cache's subfolder, so that frames rendered by an older studio are never taken
    for the current one's."""
    import hashlib

    import pointloc.studio

    root = Path(pointloc.studio.__file__).resolve().parent
    h = hashlib.sha1()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def studio_frame(sensor: str, clutter: bool, seed: int, cache: Path) -> tuple[Any, Any, dict[str, Any]]:
    """(depth, intrinsics, truth) of one studio training frame, from ``cache`` or rendered into it."""
    path = cache / f"{sensor}-{'clutter' if clutter else 'room'}-{seed}.pkl"
    if path.exists():
        with open(path, "rb") as fh:
            return pickle.load(fh)
    from pointloc.studio.scenes import people

    s = people.generate(seed, sensor=sensor, with_color=False, clutter=clutter)
    frame = (s.depth, s.intrinsics, s.truth)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(frame, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, path)
    return frame


def _detector(intrinsics: Any) -> Any:
    from pointloc.humans import PeopleConfig, PeopleDetector

    # the measures do not depend on the classifier: the rules will do while collecting them
    return PeopleDetector(intrinsics, PeopleConfig().replace(classifier={"kind": "rules"}))


def studio_candidates(job: tuple[str, bool, int, str, bool]) -> tuple[list[dict[str, float]], Any, Any, Any, Any]:
    """(feature dicts, labels (N,), weights (N,), floor positions (N, 3), truth) of one studio
    frame's candidates."""
    from pointloc.humans.evaluate import label_candidates

    sensor, clutter, seed, cache, render_only = job
    depth, intr, truth = studio_frame(sensor, clutter, seed, Path(cache))
    if render_only:
        return [], np.zeros(0), np.zeros(0), np.zeros((0, 3)), truth
    r = _detector(intr).detect(depth)
    cands = r.people + r.rejected
    lab, exp = label_candidates(cands, truth)
    w = np.where((lab == 1) & ~exp, 0.0, 1.0)
    pos = np.array([c.floor_position_m for c in cands], float).reshape(-1, 3)
    return [dict(c.features) for c in cands], np.asarray(lab, np.float64), w, pos, truth


@dataclass
class RealFrame:
    """One real frame's candidates: the detection (rules), labels (1, 0, -1), truth, scene."""

    name: str
    scene: str
    detection: Any
    labels: Any
    truth: dict[str, Any] | None
    intrinsics: Any
    depth: Any = field(repr=False, default=None)


def real_frames(root: Path) -> list[RealFrame]:
    """The candidates of the real frames under ``root`` (``uc3m-people``, ``depth-no-people``)."""
    from pointloc.humans.evaluate import label_real_candidates, scene_of
    from pointloc.recordings import read_cloud_frame, read_depth_frame, read_sample_folder

    out = []
    uc = root / "uc3m-people"
    for d in sorted(x for x in uc.iterdir() if x.is_dir()) if uc.is_dir() else []:
        fr = read_sample_folder(d)
        r = _detector(fr.intrinsics).detect(fr.depth)
        cands = r.people + r.rejected
        lab = label_real_candidates(cands, fr.truth, fr.intrinsics) if cands else np.zeros(0, np.int64)
        out.append(RealFrame(d.name, scene_of(d.name), r, lab, fr.truth, fr.intrinsics, fr.depth))
    empty = root / "depth-no-people"
    if empty.is_dir():
        frames = [read_cloud_frame(empty / "office1.pcd"), read_cloud_frame(empty / "laptop_on_carpet.pcd"),
                  read_depth_frame(empty / "TUM_depth.png", *_TUM)]
        for fr in frames:
            det = _detector(fr.intrinsics)
            r = det.detect(fr.depth) if fr.depth is not None else det.detect_points(fr.points)
            n = len(r.people) + len(r.rejected)
            name = "no-people-" + Path(fr.source).stem
            out.append(RealFrame(name, name, r, np.zeros(n, np.int64), None, fr.intrinsics))
    return out


def _real_xyw(frames: list[RealFrame], inputs: tuple[str, ...]) -> tuple[Any, Any, Any]:
    from pointloc.humans.boost import feature_matrix

    feats, y = [], []
    for f in frames:
        for c, lab in zip(f.detection.people + f.detection.rejected, f.labels):
            if lab >= 0:
                feats.append(dict(c.features))
                y.append(float(lab))
    X = feature_matrix(feats, inputs) if feats else np.zeros((0, len(inputs)))
    return X, np.array(y), np.full(len(y), REAL_WEIGHT)


def fit(X: Any, y: Any, w: Any, inputs: tuple[str, ...]) -> Any:
    """The boosted trees fitted to (X, y, w) (scikit-learn, exported to the kernel's trees)."""
    from sklearn.ensemble import GradientBoostingClassifier

    from pointloc.humans.boost import from_sklearn

    clf = GradientBoostingClassifier(n_estimators=SETTINGS["n_trees"], max_depth=SETTINGS["depth"],
                                     learning_rate=SETTINGS["learning_rate"], subsample=SETTINGS["subsample"],
                                     min_samples_leaf=SETTINGS["min_leaf"], random_state=SKLEARN_SEED)
    clf.fit(np.where(np.isfinite(X), X, -1.0), y, sample_weight=w)
    return from_sklearn(clf, inputs, SETTINGS["threshold_p"])


def rescore(frame: RealFrame, model: Any) -> Any:
    """The frame's score (FrameScore) with ``model`` deciding its candidates."""
    from pointloc.humans.boost import feature_matrix
    from pointloc.humans.classify import probabilities
    from pointloc.humans.evaluate import FrameScore, describe_candidate, score_real_frame

    det = frame.detection
    cands = det.people + det.rejected
    p = probabilities(model, feature_matrix([c.features for c in cands], model.inputs), "numpy") if cands else []
    people, rejected = [], []
    for c, q in zip(cands, p):
        c2 = replace(c, confidence=float(q))
        (people if q >= 0.5 else rejected).append(c2)
    d2 = replace(det, people=people, rejected=rejected)
    if frame.truth is None:
        return FrameScore(expected=0, detected=len(people), name=frame.name, status=det.status, fp=len(people),
                          false_people=[describe_candidate(c) for c in people])
    return score_real_frame(d2, frame.truth, frame.intrinsics, name=frame.name, depth=frame.depth)


def loso(Xs: Any, ys: Any, ws: Any, frames: list[RealFrame], inputs: tuple[str, ...]) -> list[dict[str, Any]]:
    """Leave-one-scene-out scores of the real frames, one dict a scene: ``scene``, ``frames``,
    ``to_find``, ``found``, ``false``, ``misses`` (frame, person, cause, the best rejected
    candidate's p) and ``false_people`` (frame, pixel, height, p)."""
    out = []
    for s in sorted({f.scene for f in frames}):
        train = [f for f in frames if f.scene != s]
        Xr, yr, wr = _real_xyw(train, inputs)
        model = fit(np.vstack([Xs, Xr]), np.concatenate([ys, yr]), np.concatenate([ws, wr]), inputs)
        scores = [rescore(f, model) for f in frames if f.scene == s]
        row = {"scene": s, "frames": len(scores), "to_find": sum(sc.expected for sc in scores),
               "found": sum(sc.tp for sc in scores), "false": sum(sc.fp for sc in scores),
               "misses": [{"frame": sc.name, "person": m["person"], "cause": m["cause"],
                           "p": m.get("candidate", {}).get("p")} for sc in scores for m in sc.misses],
               "false_people": [{"frame": sc.name, "uv": q.get("uv"), "height_m": q["height_m"], "p": q["p"]}
                                for sc in scores for q in sc.false_people]}
        out.append(row)
        print(f"LOSO {s}: found {row['found']}/{row['to_find']}, {row['false']} false", file=sys.stderr)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", default="/tmp/pointloc-people-train", help="rendered studio frames (pickles)")
    ap.add_argument("--real", default=str(ROOT.parent / "shared" / "data"), help="the shared data ('' for none)")
    ap.add_argument("--out", default=str(ROOT / "pointloc" / "humans" / "models" / "people.json"))
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--loso", action="store_true", help="score the real frames leave one scene out")
    ap.add_argument("--render-only", action="store_true", help="fill the cache, train nothing")
    ap.add_argument("--no-write", action="store_true", help="do not write the model")
    ap.add_argument("--cached-only", action="store_true", help="use only the studio frames already in the cache")
    ap.add_argument("--dump", default="", help="also pickle the studio candidates (for tools/people_cv.py)")
    a = ap.parse_args(argv)
    cache = Path(a.cache) / studio_fingerprint()
    cache.mkdir(parents=True, exist_ok=True)
    from tqdm import tqdm

    from pointloc.humans.boost import feature_matrix, model_json
    from pointloc.humans.groups import MODEL_INPUTS as INPUTS

    jobs = [(sen, clu, s, str(cache), a.render_only) for sen, clu, lo, hi in STUDIO_SETS for s in range(lo, hi + 1)
            if not a.cached_only or (cache / f"{sen}-{'clutter' if clu else 'room'}-{s}.pkl").exists()]
    feats, labels, weights, seeds, pos, truths = [], [], [], [], [], {}
    with ProcessPoolExecutor(a.workers) as ex:
        for job, (f, lab, w, q, truth) in zip(jobs, tqdm(ex.map(studio_candidates, jobs, chunksize=4),
                                                          total=len(jobs), file=sys.stderr, desc="studio frames")):
            feats += f
            labels.append(lab)
            weights.append(w)
            seeds += [job[2]] * len(f)
            pos.append(q)
            truths[job[2]] = truth
    if a.render_only:
        return 0
    if a.dump:  # the studio candidates, for tools/people_cv.py
        with open(a.dump, "wb") as fh:
            pickle.dump({"seed": np.array(seeds), "features": feats, "label": np.concatenate(labels),
                         "weight": np.concatenate(weights), "position": np.concatenate(pos), "truth": truths}, fh)
    Xs = feature_matrix(feats, INPUTS)
    ys, ws = np.concatenate(labels), np.concatenate(weights)
    print(f"{len(jobs)} studio frames, {len(ys)} candidates, {int((ys * ws).sum())} expected people",
          file=sys.stderr)
    frames = real_frames(Path(a.real)) if a.real else []
    Xr, yr, wr = _real_xyw(frames, INPUTS)
    print(f"{len(frames)} real frames, {len(yr)} labelled candidates, {int(yr.sum())} people", file=sys.stderr)
    validation: list[dict[str, Any]] = []
    if a.loso and frames:
        validation = loso(Xs, ys, ws, frames, INPUTS)
        for row in validation:
            for m in row["misses"]:
                print(f"  miss {m['frame']} person {m['person']} ({m['cause']}, p {m['p']})", file=sys.stderr)
            for q in row["false_people"]:
                print(f"  false {q['frame']}: {q}", file=sys.stderr)
    if a.no_write:
        return 0
    model = fit(np.vstack([Xs, Xr]), np.concatenate([ys, yr]), np.concatenate([ws, wr]), INPUTS)
    training = {
        "tool": "tools/train_people_model.py",
        "fit": f"sklearn.ensemble.GradientBoostingClassifier (random_state={SKLEARN_SEED})",
        "settings": SETTINGS,
        "data": {
            "studio": [{"scene": "people", "sensor": sen, "clutter": clu, "seeds": [lo, hi]}
                       for sen, clu, lo, hi in STUDIO_SETS],
            "studio_candidates": int(len(ys)), "studio_expected_people": int((ys * ws).sum()),
            "real": sorted({f.scene for f in frames}), "real_frames": len(frames),
            "real_candidates": int(len(yr)), "real_people": int(yr.sum()), "real_weight": REAL_WEIGHT,
            "single_frames": True,
        },
        "labels": "studio: pointloc.humans.evaluate.label_candidates (nearest candidate within 0.4 m of a true "
                  "person; people not expected weigh 0); real: pointloc.humans.evaluate.label_real_candidates "
                  "(image boxes; -1 left out), depth-no-people all 0",
        "validation": {"rule": "real sets leave one scene out: trained on the studio and the other real scenes, "
                                "scored on the held-out scene (pointloc.humans.evaluate.score_real_frame)",
                       "scenes": validation},
    }
    from pointloc.camera import atomic_write_text

    atomic_write_text(Path(a.out), model_json(model, training))
    print(f"wrote {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
