"""Cross-validate the people model on its training candidates and say where its misses come from.

Chapter 6. Reads the candidates that ``tools/train_people_model.py --dump FILE.pkl`` writes
(every grid-chain candidate of the training seeds with its measures, label, weight and floor
position, and the frames' truth), so nothing is generated again and no hold-out is touched.

What it prints, with the fit settings of ``train_people_model.SETTINGS``:

1. Two-fold cross-validation split by seed parity: frame-level precision, recall, exact count
   and distractor frames at several acceptance probabilities
   (:func:`pointloc.humans.evaluate.score_frame` on the accepted candidates' floor positions),
   and the oracle recall (every candidate accepted).
2. The misses at the model's acceptance probability by cause
   (:func:`pointloc.humans.evaluate.explain_misses`: rejected by the model, merged, no
   candidate), split into people in touching groups and people standing alone, and the miss
   rate by distance and by visible fraction.
3. A learning curve: one quarter of the seeds (seed % 4 == 0) held out, the model fitted on a
   third, two thirds and all of the remaining seeds.

Usage::

    python tools/train_people_model.py --cache ... --dump /tmp/people_dump.pkl
    python tools/people_cv.py /tmp/people_dump.pkl [--thresholds 0.3,0.4,0.5] [--no-curve]

The fits take about 15 s each on one core of this machine (five fits in all).
"""
from __future__ import annotations

import argparse
import collections
import pickle
import sys
import types
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _fit_settings() -> dict[str, Any]:
    from train_people_model import SETTINGS

    return {k: v for k, v in SETTINGS.items() if k in ("n_trees", "depth", "learning_rate", "min_leaf")}


def load_dump(path: str) -> dict[str, Any]:
    """The dump as arrays: ``seed`` (N,), ``X`` (N, F) model inputs, ``y``, ``w``, ``P`` (N, 3), ``truth``."""
    from pointloc.humans.boost import feature_matrix
    from pointloc.humans.groups import MODEL_INPUTS

    with open(path, "rb") as fh:
        d = pickle.load(fh)
    return {"seed": np.asarray(d["seed"]), "X": feature_matrix(d["features"], MODEL_INPUTS),
            "y": np.asarray(d["label"]), "w": np.asarray(d["weight"], float),
            "P": np.asarray(d["position"], float).reshape(-1, 3), "truth": d["truth"]}


def _probability(model: Any, X: NDArray[np.float64]) -> NDArray[np.float64]:
    return 1.0 / (1.0 + np.exp(-np.clip(model.decision(X), -50.0, 50.0)))


def cross_validated(D: dict[str, Any]) -> NDArray[np.float64]:
    """Acceptance probability (N,) of every candidate from the fold that did not train on its seed."""
    from pointloc.humans.boost import fit_boosted_trees
    from pointloc.humans.groups import MODEL_INPUTS

    prob = np.zeros(len(D["y"]))
    for k in (0, 1):
        tr = D["seed"] % 2 != k
        m = fit_boosted_trees(D["X"][tr], D["y"][tr], MODEL_INPUTS, D["w"][tr], **_fit_settings())
        prob[~tr] = _probability(m, D["X"][~tr])
    return prob


def _frames(D: dict[str, Any], accept: NDArray[np.bool_], seeds: Sequence[int]) -> list[Any]:
    """Per frame: (truth, accepted Person list, rejected Person list)."""
    from pointloc.humans.detector import Person

    out = []
    for s in seeds:
        idx = np.flatnonzero(D["seed"] == s)
        mk = [Person(D["P"][i], D["P"][i], D["P"][i], 0.0, 0) for i in idx]
        acc = [p for p, i in zip(mk, idx) if accept[i]]
        rej = [p for p, i in zip(mk, idx) if not accept[i]]
        out.append((D["truth"][s], acc, rej))
    return out


def summary(D: dict[str, Any], accept: NDArray[np.bool_], seeds: Sequence[int]) -> dict[str, Any]:
    """:func:`pointloc.humans.evaluate.summarize` of the frames ``seeds`` with the accepted candidates."""
    from pointloc.humans.evaluate import score_frame, summarize

    return summarize([score_frame(acc, truth) for truth, acc, _ in _frames(D, accept, seeds)])


def miss_table(D: dict[str, Any], accept: NDArray[np.bool_]) -> dict[str, Any]:
    """Misses by cause (and touching group or not), by distance and by visible fraction."""
    from pointloc.humans.evaluate import _ground_range, expected_people, explain_misses

    causes: collections.Counter[tuple[str, bool]] = collections.Counter()
    missed: list[tuple[float, float]] = []
    everyone: list[tuple[float, float]] = []
    groups = collections.Counter()
    for truth, acc, rej in _frames(D, accept, sorted(D["truth"])):
        for m in explain_misses(types.SimpleNamespace(people=acc, rejected=rej), truth):
            causes[(m["cause"], m["group"] is not None)] += 1
            missed.append((m["range_m"], m["visible_fraction"]))
        for t, e in zip(truth.get("people", []), expected_people(truth)):
            if e:
                everyone.append((_ground_range(t["floor_position_m"], truth["floor"]), float(t["visible_fraction"])))
                groups[t.get("group") is not None] += 1
    return {"causes": causes, "missed": np.array(missed).reshape(-1, 2), "all": np.array(everyone).reshape(-1, 2),
            "expected_in_groups": groups[True], "expected_alone": groups[False]}


def _rate_rows(missed: NDArray[np.float64], everyone: NDArray[np.float64], col: int,
               edges: Sequence[float], unit: str) -> list[str]:
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        n = int(np.sum((everyone[:, col] >= lo) & (everyone[:, col] < hi)))
        k = int(np.sum((missed[:, col] >= lo) & (missed[:, col] < hi)))
        rows.append(f"  {lo:.1f}-{hi:.1f} {unit}: {k:4d} of {n:5d} missed ({k / max(n, 1):.1%})")
    return rows


def learning_curve(D: dict[str, Any], threshold: float,
                   fractions: Sequence[float] = (1 / 3, 2 / 3, 1.0)) -> list[tuple[int, dict[str, Any]]]:
    """(training frames, summary on the held-out quarter) for growing shares of the other seeds."""
    from pointloc.humans.boost import fit_boosted_trees
    from pointloc.humans.groups import MODEL_INPUTS

    test_seeds = sorted(s for s in D["truth"] if s % 4 == 0)
    train_seeds = np.array(sorted(s for s in D["truth"] if s % 4 != 0))
    out = []
    for f in fractions:
        use = train_seeds[: int(round(len(train_seeds) * f))]
        tr = np.isin(D["seed"], use)
        m = fit_boosted_trees(D["X"][tr], D["y"][tr], MODEL_INPUTS, D["w"][tr], **_fit_settings())
        out.append((len(use), summary(D, _probability(m, D["X"]) >= threshold, test_seeds)))
    return out


def _line(s: dict[str, Any]) -> str:
    return (f"precision {s['precision']:.3f}  recall {s['recall']:.3f}  exact {s['count_exact']:.3f}  "
            f"distractor frames {s['distractor_frames']:.3f}")


def main(argv: list[str] | None = None) -> int:
    from train_people_model import SETTINGS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump", help="pickle written by train_people_model.py --dump")
    ap.add_argument("--thresholds", default="0.3,0.4,0.5", help="acceptance probabilities to print")
    ap.add_argument("--no-curve", action="store_true", help="skip the learning curve")
    a = ap.parse_args(argv)
    D = load_dump(a.dump)
    seeds = sorted(D["truth"])
    th0 = float(SETTINGS["threshold_p"])
    print(f"{len(seeds)} frames (seeds {seeds[0]}-{seeds[-1]}), {len(D['y'])} candidates")
    prob = cross_validated(D)
    print("two-fold cross-validation (seed parity):")
    for th in sorted({float(t) for t in a.thresholds.split(",")} | {th0}):
        print(f"  p >= {th:.2f}: {_line(summary(D, prob >= th, seeds))}")
    oracle = summary(D, np.ones(len(prob), bool), seeds)
    print(f"  every candidate accepted: recall {oracle['recall']:.3f}")
    t = miss_table(D, prob >= th0)
    n_miss = sum(t["causes"].values())
    print(f"misses at p >= {th0:.2f}: {n_miss} of {len(t['all'])} expected people "
          f"({t['expected_in_groups']} of them in touching groups)")
    for cause in ("rejected", "merged", "no candidate"):
        g, s = t["causes"][(cause, True)], t["causes"][(cause, False)]
        print(f"  {cause:13s} {g + s:4d}  (in groups {g}, alone {s})")
    print("by distance:")
    print("\n".join(_rate_rows(t["missed"], t["all"], 0, (0, 2, 3, 4, 5, 5.5, 6.01), "m")))
    print("by visible fraction:")
    print("\n".join(_rate_rows(t["missed"], t["all"], 1, (0.3, 0.5, 0.7, 0.9, 1.001), "")))
    if not a.no_curve:
        print("learning curve (seeds % 4 == 0 held out):")
        for n, s in learning_curve(D, th0):
            print(f"  {n:5d} training frames: {_line(s)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
